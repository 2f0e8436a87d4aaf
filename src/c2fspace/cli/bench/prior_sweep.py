"""``c2fspace bench prior-sweep``: noisy-prior vs refine-noisy-prior across prior noise levels."""

from __future__ import annotations

from pathlib import Path

import typer

__all__ = ["prior_sweep_command", "register"]


def prior_sweep_command(
    data: Path = typer.Option(..., "--data", help="Benchmark directory."),
    split: str = typer.Option("val", "--split", help="Split to sweep: train, val or test."),
    levels: str = typer.Option(
        "0,0.25,0.5,0.75,1,1.5",
        "--levels",
        help="Comma-separated noise scales t: 0 is the ground truth's fitted ellipse, "
        "1 the noise the refiner is trained on.",
    ),
    weights: Path | None = typer.Option(
        None, "--weights", help="Refiner weights: a file or a shipped name (default, fast)."
    ),
    seed: int = typer.Option(0, "--seed", help="Seed of the perturbed priors."),
    limit: int | None = typer.Option(None, "--limit", min=1, help="Only the first N samples."),
    out: Path = typer.Option(
        Path("results/prior-sweep"), "--out", help="Folder for prior-sweep.json and .png."
    ),
) -> None:
    """Score noisy-prior and refine-noisy-prior at several prior noise levels: how much
    refinement adds to a coarse region of each quality (a table, a JSON file and a plot)."""
    from rich.console import Console
    from rich.progress import Progress
    from rich.table import Table

    from c2fspace.bench.data.dataset import load_benchmark
    from c2fspace.bench.eval.prior_sweep import SWEEP_FORMAT, prior_sweep, write_sweep
    from c2fspace.core.errors import DatasetError, MethodError

    try:
        ts = [float(t) for t in levels.split(",") if t.strip()]
    except ValueError:
        raise MethodError(f"--levels must be comma-separated numbers, got {levels!r}") from None
    bench = load_benchmark(data)
    samples = bench.split(split)[:limit] if limit else bench.split(split)
    if not samples:
        raise DatasetError(f"{data} has no samples in split {split!r}")
    console = Console(stderr=True)
    with Progress(console=console, transient=True) as bar:
        task = bar.add_task("prior sweep", total=len(samples) * len(ts))
        rows = prior_sweep(samples, ts, weights, seed, lambda: bar.advance(task))
    doc = {
        "format": SWEEP_FORMAT,
        "version": 1,
        "data": str(data),
        "split": split,
        "seed": seed,
        "weights": str(weights) if weights else None,
        "n": len(samples),
        "levels": rows,
    }
    json_path, png_path = write_sweep(doc, out)
    table = Table(title=f"prior noise sweep, {split} ({len(samples)} samples): IoU, success %")
    for col in ("t", "noisy-prior", "refine-noisy-prior", "ratio"):
        table.add_column(col, justify="right")
    for row in rows:
        cells = [
            f"{row[name]['total']['iou']:.3f} / {row[name]['total']['success_rate']:.1f}"
            for name in ("noisy-prior", "refine-noisy-prior")
        ]
        ratio = row["ratio"]["total"]
        table.add_row(f"{row['t']:g}", *cells, "-" if ratio is None else f"{ratio:.2f}x")
    Console().print(table)
    print(f"wrote {json_path} and {png_path}")


def register(app: typer.Typer) -> None:
    """Attach this module's command(s) to ``app``."""
    app.command("prior-sweep")(prior_sweep_command)
