"""``c2fspace bench speed``: cold and warm refinement per image size, and VLM throughput."""

from __future__ import annotations

import json
from pathlib import Path

import typer

__all__ = ["speed", "register"]


def _sizes(text: str) -> list[tuple[int, int]]:
    from c2fspace.core.errors import ConfigError

    out = []
    for part in text.split(","):
        try:
            w, h = (int(v) for v in part.lower().split("x"))
        except ValueError:
            raise ConfigError(f"--sizes wants WxH[,WxH...] such as 640x480, got {part!r}") from None
        if w < 2 or h < 2:
            raise ConfigError(f"--sizes: {part!r} is too small")
        out.append((h, w))
    return out


def speed(
    data: Path | None = typer.Option(
        None,
        "--data",
        help="Benchmark directory whose scenes to time (default: synthetic images).",
    ),
    n: int = typer.Option(5, "--n", help="Images per size."),
    sizes: str = typer.Option(
        "320x240,640x480,1280x960,1920x1440", "--sizes", help="Image sizes, WxH, comma-separated."
    ),
    weights: Path | None = typer.Option(
        None,
        "--weights",
        help="Refiner weights of this tree: a file or a shipped name (default, fast); "
        "--against trees run their own shipped default.",
    ),
    against: list[Path] = typer.Option(
        [],
        "--against",
        help="The src/ directory of another checkout to time the same way, alternating rounds "
        "on the same images (repeatable).",
    ),
    rounds: int = typer.Option(1, "--rounds", help="Alternating rounds per tree."),
    threads: int | None = typer.Option(
        None,
        "--threads",
        help="This tree's refiner threads: torch, BLAS and SLIC row bands (default 1; "
        "--against trees run their own default).",
    ),
    vlm_latency: float | None = typer.Option(
        None,
        "--vlm-latency",
        help="Instead: end-to-end throughput at 1, 4 and 16 workers against a local scripted "
        "OpenAI-compatible server answering after this many seconds.",
    ),
    workers: str = typer.Option("1,4,16", "--workers", help="Worker counts for --vlm-latency."),
    refine_processes: int = typer.Option(
        0,
        "--refine-processes",
        help="With --vlm-latency: refine in this many worker processes, off the client's "
        "GIL (0: in the client process).",
    ),
    out: Path | None = typer.Option(None, "--out", help="Also write the JSON report here."),
) -> None:
    """Time the fine stage cold (uncached) and warm (image prepared) per stage and size, with
    the median peak memory; print a table and the JSON report."""
    from c2fspace.core.errors import ConfigError

    if n < 1 or rounds < 1:
        raise ConfigError("--n and --rounds must be at least 1")
    if threads is not None and threads < 1:
        raise ConfigError(f"--threads must be at least 1, got {threads}")
    for tree in against:
        if not (tree / "c2fspace" / "__init__.py").is_file():
            raise ConfigError(
                f"--against {tree}: no c2fspace package there; pass the src/ directory of "
                "another checkout (the folder that holds c2fspace/)"
            )
    if vlm_latency is not None:
        from c2fspace.bench.eval.throughput import throughput_table, vlm_throughput

        try:
            counts = [int(v) for v in workers.split(",")]
        except ValueError:
            raise ConfigError(f"--workers wants integers such as 1,4,16, got {workers!r}") from None
        if refine_processes < 0:
            raise ConfigError(f"--refine-processes must be at least 0, got {refine_processes}")
        report = vlm_throughput(
            vlm_latency, counts, data=data, weights=weights, processes=refine_processes
        )
        table = throughput_table(report)
    else:
        from c2fspace.bench.eval.speed import speed_report, speed_table

        report = speed_report(
            _sizes(sizes),
            n=n,
            data=data,
            weights=weights,
            against=against,
            rounds=rounds,
            threads=threads,
        )
        table = speed_table(report)
    typer.echo(table, err=True)  # the table for people, the JSON on stdout for tools
    typer.echo(json.dumps(report, indent=2))
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")


def register(app: typer.Typer) -> None:
    """Attach this module's command(s) to ``app``."""
    app.command("speed")(speed)
