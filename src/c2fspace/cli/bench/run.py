"""``c2fspace bench run``: run a method on a split, store and score each prediction."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer

from c2fspace.cli import options
from c2fspace.cli import vlm as vlm_cli
from c2fspace.cli.bench.report import print_table
from c2fspace.core.errors import MethodError

__all__ = ["bench_run", "register"]


@options.vlm_options()
def bench_run(
    *,
    data: Path = options.data_option(),
    method: str = typer.Option(
        ..., "--method", "-m", help="Registered method name, e.g. uniform-free, reference-disc."
    ),
    out: Path = typer.Option(
        Path("results"), "--out", help="Results root; the method writes under OUT/<method>/."
    ),
    split: str = typer.Option("test", "--split", help="Split to run: train, val, test or all."),
    repeats: int = typer.Option(1, "--repeats", min=1, help="Repeats (the paper uses 2)."),
    limit: int | None = options.limit_option(),
    retry_failed: bool = typer.Option(
        True,
        "--retry-failed/--keep-failed",
        help="Rerun samples that failed in an earlier run, or keep their failure.",
    ),
    vlm_model: str | None = typer.Option(
        None, "--vlm-model", help="VLM model name for VLM-backed methods (e.g. o4-mini)."
    ),
    base_url: str | None = typer.Option(
        None, "--base-url", help="OpenAI-compatible endpoint (default: $OPENAI_BASE_URL)."
    ),
    cache_dir: Path | None = typer.Option(
        None, "--cache-dir", help="Persistent VLM response cache folder."
    ),
    replay_only: bool = options.replay_only_option(),
    vlm: dict[str, Any],
    weights: Path | None = options.weights_option(),
    seed: int = typer.Option(0, "--seed", help="Seed for methods with randomness."),
    progress: bool = typer.Option(True, "--progress/--no-progress", help="Show a progress bar."),
    points: int = typer.Option(
        1,
        "--points",
        min=1,
        help="Points per instruction scored by an imported dataset's published rule "
        "(Where2Place, RefSpatial): 1 = the placement point, K = the K most probable pixels.",
    ),
    perceive: bool = typer.Option(
        False,
        "--perceive",
        help="Find the objects of scenes that have none (imported photographs) with "
        "Grounded-SAM first and write them beside the scene (needs c2fspace[perception]).",
    ),
    score: str = typer.Option(
        "region",
        "--score",
        help="What success means. 'region': the map's most probable point lies in the "
        "ground truth (the paper's). 'placement': for samples that name a moved object "
        "(moved_object in samples.jsonl), its footprint at the placement point and yaw "
        "lies wholly inside the ground truth and off other objects; other samples keep "
        "the region score (docs/formats.md#metrics).",
    ),
) -> None:
    """Run a method on every sample of a split; store and score each prediction; print the table.

    Resumes an interrupted run in the same OUT without redoing finished samples.
    """
    from c2fspace.bench.eval.harness import run
    from c2fspace.bench.methods.registry import MethodOptions

    vlm_cli.use_api_key(vlm.pop("api_key"))  # never written into run.json
    options = MethodOptions(
        vlm_model=vlm_model,
        base_url=base_url,
        cache_dir=cache_dir,
        replay_only=replay_only,
        coordinate_frame=vlm.pop("coordinate_frame"),
        vlm=vlm,
        weights=weights,
        seed=seed,
    )
    try:
        result = run(
            method,
            data,
            out,
            split=split,
            repeats=repeats,
            options=options,
            retry_failed=retry_failed,
            limit=limit,
            progress=progress,
            points=points,
            perceive=perceive,
            score=score,
        )
    except KeyboardInterrupt:
        stored = stored_records(Path(out))
        typer.echo(
            f"c2fspace: interrupted; {stored} finished sample(s) are stored under {out}; "
            "rerun the same command to resume",
            err=True,
        )
        raise typer.Exit(130) from None
    total = result.summary["categories"]["total"]
    failed, n = total["failed"], total["n"] * result.summary["repeats"]
    first = first_error(result.repeats)
    if failed and failed >= n:
        raise MethodError(
            f"all {n} sample run(s) of {result.name} failed; first error: {first}; "
            f"records in {result.directory}"
        )
    print_table([result.summary])
    if score == "placement":
        echo_slack_bands(result.repeats)
    if failed:
        typer.echo(
            f"{failed} of {n} sample run(s) failed (counted as misses); first error: {first}; "
            f"see 'error' in {result.directory}/repeat-*/results.json",
            err=True,
        )
    typer.echo(f"results: {result.directory}")


def echo_slack_bands(repeat_docs: list[dict]) -> None:
    """One line: placement successes by how much room the ground truth leaves."""
    from c2fspace.bench.eval.metrics import placement_by_slack

    bands = placement_by_slack(rec for doc in repeat_docs for rec in doc.get("samples", []))
    if bands:
        parts = ", ".join(
            f"{b['band']}: {b['success']}/{b['n']} ({100 * b['success'] / b['n']:.0f} %)"
            for b in bands
        )
        typer.echo(f"placement success by the ground truth's slack for the footprint: {parts}")
    else:
        typer.echo(
            "no scored sample names a moved object (moved_object in samples.jsonl): "
            "every sample kept the region score",
            err=True,
        )


def first_error(repeat_docs: list[dict]) -> str | None:
    """``"<id>: <error>"`` of the first failed sample record, or ``None``."""
    for doc in repeat_docs:
        for rec in doc.get("samples", []):
            if rec.get("status") != "ok":
                return f"{rec.get('id')}: {rec.get('error')}"
    return None


def stored_records(out: Path) -> int:
    """How many finished sample records (``record.json``) lie under the results root ``out``."""
    found = out.glob("*/repeat-*/samples/*/record.json")
    return sum(1 for p in found if not p.parent.name.startswith("."))  # not a temporary


def register(app: typer.Typer) -> None:
    """Attach this module's command(s) to ``app``."""
    app.command("run")(bench_run)
