"""``c2fspace serve``: the HTTP service robots call and the web page people try.

The command turns its options into one :class:`~c2fspace.serve.ServeSettings` (with
the :class:`~c2fspace.config.GrounderConfig` that ``c2fspace ground``'s options
describe) and calls :func:`c2fspace.serve.serve`, which blocks until Ctrl-C.
"""

from __future__ import annotations

from pathlib import Path

import typer

from c2fspace.cli import options
from c2fspace.config import LoopConfig, RefinerConfig, VLMConfig
from c2fspace.serve.settings import DEFAULT_HOST, DEFAULT_PORT, TOKEN_ENV, ServeSettings

__all__ = ["serve", "register"]


def serve(
    host: str = typer.Option(
        DEFAULT_HOST,
        "--host",
        help="Address to listen on (loopback by default: this machine only).",
    ),
    port: int = typer.Option(DEFAULT_PORT, "--port", help="TCP port."),
    reasoner: str = typer.Option("symbolic", "--reasoner", help="symbolic (offline) or vlm."),
    model: str = typer.Option(
        VLMConfig.model, "--vlm-model", help="VLM model name (--reasoner vlm)."
    ),
    base_url: str | None = typer.Option(
        None, "--vlm-base-url", help="OpenAI-compatible endpoint (default: OPENAI_BASE_URL)."
    ),
    cache_dir: Path | None = typer.Option(None, "--vlm-cache", help="VLM response cache folder."),
    coordinate_frame: str = typer.Option(
        VLMConfig.coordinate_frame, "--coordinate-frame", help="The frame the VLM answers in."
    ),
    max_iterations: int = typer.Option(
        LoopConfig.max_iterations, "--max-iterations", help="Propose-validate rounds."
    ),
    refine: bool = typer.Option(
        RefinerConfig.enabled, "--refine/--no-refine", help="Run the superpixel refiner."
    ),
    weights: Path | None = options.weights_option(),
    refine_processes: int = typer.Option(
        RefinerConfig.processes,
        "--refine-processes",
        help="Refine in this many worker processes, off the server's GIL (0: in the server "
        "process; each worker loads torch and the weights).",
    ),
    workers: int = typer.Option(ServeSettings.workers, "--workers", help="Grounding threads."),
    queue: int = typer.Option(
        ServeSettings.queue, "--queue", help="Requests that may wait for a worker (then 503)."
    ),
    token: str | None = typer.Option(
        None, "--token", help=f"Bearer token for every route but /healthz (default: ${TOKEN_ENV})."
    ),
    max_body_bytes: int = typer.Option(
        ServeSettings.max_body_bytes, "--max-body-bytes", help="Request size limit (413 above)."
    ),
    max_pixels: int = typer.Option(
        ServeSettings.max_pixels, "--max-pixels", help="Image pixel limit, W x H (413 above)."
    ),
    timeout: float = typer.Option(
        ServeSettings.timeout_s, "--timeout", help="Seconds per request (504 after)."
    ),
    cors_origin: list[str] = typer.Option(
        [], "--cors-origin", help="Allow this origin by CORS (repeatable; default: CORS off)."
    ),
    perception: bool = typer.Option(
        True,
        "--perception/--no-perception",
        help="Run perception when a request has no objects (when the perception extra is installed).",
    ),
    samples: bool = typer.Option(
        True, "--samples/--no-samples", help="Serve generated samples to the page (sim extra)."
    ),
    log_level: str = typer.Option(
        "info",
        "--log-level",
        help="uvicorn's log level: critical, error, warning, info, debug, trace.",
    ),
) -> None:
    """Serve the grounding API (/v1/ground, /v1/ground_many, /v1/info, /healthz, /docs) and
    the web page (/) until Ctrl-C."""
    import dataclasses
    import os

    from c2fspace.cli.ground import grounder_config
    from c2fspace.serve import serve as run
    from c2fspace.serve.run import check_serve

    check_serve(host, port, log_level)  # before the banner and the weights

    config = grounder_config(
        reasoner, model, base_url, cache_dir, coordinate_frame, max_iterations, refine, weights
    )
    if refine_processes:
        config = dataclasses.replace(
            config, refiner=dataclasses.replace(config.refiner, processes=refine_processes)
        )
    settings = ServeSettings(
        host=host,
        port=port,
        grounder=config,
        workers=workers,
        queue=queue,
        token=token if token is not None else os.environ.get(TOKEN_ENV) or None,
        max_body_bytes=max_body_bytes,
        max_pixels=max_pixels,
        timeout_s=timeout,
        cors_origins=tuple(cors_origin),
        perception=None if perception else False,
        samples=samples,
    )
    typer.echo(
        f"c2fspace serve: http://{host}:{port}/  (API docs at /docs; Ctrl-C stops)", err=True
    )
    run(settings, log_level=log_level)


def register(app: typer.Typer) -> None:
    """Attach this module's command(s) to ``app``."""
    app.command("serve")(serve)
