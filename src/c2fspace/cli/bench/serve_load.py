"""``c2fspace bench serve-load``: a bounded load test of ``c2fspace serve`` on loopback."""

from __future__ import annotations

from pathlib import Path

import typer

__all__ = ["serve_load", "register"]


def serve_load(
    requests: int = typer.Option(200, "--requests", help="Timed requests to send."),
    concurrency: int = typer.Option(8, "--concurrency", help="Client threads sending at once."),
    workers: int = typer.Option(2, "--workers", help="The server's grounding threads."),
    scenes: int = typer.Option(4, "--scenes", help="Generated scenes the requests cycle over."),
    seed: int = typer.Option(0, "--seed", help="Generator seed of the scenes."),
    weights: Path | None = typer.Option(
        None, "--weights", help="Refiner weights: a file or a shipped name (default, fast)."
    ),
    timeout: float = typer.Option(600.0, "--timeout", help="Seconds the whole run may take."),
    out: Path | None = typer.Option(None, "--out", help="Also write the report here as JSON."),
) -> None:
    """Start the server on 127.0.0.1 in a child process, send REQUESTS from CONCURRENCY
    threads, check every answer against its request and the library, stop the server and
    print requests/s, p50/p95 latency, errors and the library's in-process latency."""
    from c2fspace.serve.load import format_report, run_serve_load

    report = run_serve_load(
        requests=requests,
        concurrency=concurrency,
        workers=workers,
        scenes=scenes,
        seed=seed,
        weights=weights,
        timeout_s=timeout,
        out=out,
    )
    typer.echo(format_report(report))
    if report.errors:
        raise typer.Exit(1)


def register(app: typer.Typer) -> None:
    """Attach this module's command(s) to ``app``."""
    app.command("serve-load")(serve_load)
