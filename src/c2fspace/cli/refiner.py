"""``c2fspace refiner``: train the superpixel refiner."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from c2fspace.cli.help import HELP_SETTINGS
from c2fspace.refinement.features import BASE_NODE_FEATURES
from c2fspace.training.config import train_defaults

_D = train_defaults()  # TrainConfig's defaults (torch-free): the options show them

__all__ = ["app", "train"]

app = typer.Typer(
    help="Train and inspect the superpixel refiner.",
    no_args_is_help=True,
    rich_markup_mode=None,
    context_settings=HELP_SETTINGS,
)


@app.command("train")
def train(
    data: Path = typer.Option(
        ..., "--data", help="Benchmark directory (its train and val splits are used)."
    ),
    out: Path = typer.Option(
        ..., "--out", help="Weights file to write (a .json spec is written beside it)."
    ),
    epochs: int = typer.Option(_D["epochs"], "--epochs", help="Passes over the training examples."),
    seed: int = typer.Option(
        _D["seed"], "--seed", help="Seed of the priors, the initialisation and the batch order."
    ),
    batch_size: int = typer.Option(
        _D["batch_size"], "--batch-size", help="Graphs per optimisation step."
    ),
    lr: float = typer.Option(_D["lr"], "--lr", help="Peak learning rate (one-cycle schedule)."),
    priors: int = typer.Option(
        _D["priors_per_sample"], "--priors", help="Coarse priors made per training sample."
    ),
    epoch_priors: int = typer.Option(
        _D["epoch_priors"], "--epoch-priors", help="Priors per training sample drawn each epoch."
    ),
    alpha: float = typer.Option(
        _D["alpha"], "--alpha", help="Pseudo-logit weight during training."
    ),
    alphas: str = typer.Option(
        ",".join(f"{a:g}" for a in _D["alphas"]),
        "--alphas",
        help="Comma-separated alphas compared on val IoU.",
    ),
    focal_gamma: float = typer.Option(
        _D["focal_gamma"], "--focal-gamma", help="Focal loss focusing exponent."
    ),
    iou_loss: float = typer.Option(
        _D["iou_loss"],
        "--iou-loss",
        help="Weight of a soft pixel-IoU loss added to the focal loss.",
    ),
    layers: int = typer.Option(_D["model"].layers, "--layers", help="GPS layers."),
    hidden: int = typer.Option(_D["model"].hidden, "--hidden", help="Hidden width."),
    object_features: bool = typer.Option(
        _D["model"].node_features != BASE_NODE_FEATURES,
        "--object-features/--no-object-features",
        help="Give the network the joint object mask's node features and the "
        "reference-object frame (20 node features instead of 10; see docs/model_card.md).",
    ),
    superpixels: str = typer.Option(
        _D["superpixels"].method,
        "--superpixels",
        help="SLIC implementation: skimage (the default weights) or opencv (the fast "
        "weights; needs opencv-contrib-python-headless).",
    ),
    slic_iterations: int | None = typer.Option(
        None,
        "--slic-iterations",
        help="SLIC iterations (default: 5 for skimage, 2 for opencv).",
    ),
    slic_ruler: float | None = typer.Option(
        None,
        "--slic-ruler",
        help="OpenCV SLIC's smoothness against the 0-255 gray levels (default: 20; "
        "--superpixels opencv only).",
    ),
    slic_window: float | None = typer.Option(
        None,
        "--slic-window",
        help="scikit-image SLIC's search half-width in grid steps, in (0, 2]: 2 is "
        "scikit-image's own, the default 1.6 scans 0.64 of it (--superpixels skimage only).",
    ),
    threads: int = typer.Option(
        _D["threads"], "--threads", help="torch CPU threads (1: robust on a busy 2-core machine)."
    ),
    max_samples: int | None = typer.Option(
        _D["max_samples"], "--max-samples", help="Cap samples per split (quick runs)."
    ),
) -> None:
    """Train the GPS refiner; select the checkpoint and alpha on validation IoU."""
    from rich.console import Console

    from c2fspace.core.errors import RefinementError
    from c2fspace.refinement.features import BASE_NODE_FEATURES, NODE_FEATURES
    from c2fspace.refinement.model import GPSConfig
    from c2fspace.refinement.superpixels import SuperpixelConfig
    from c2fspace.training.train import TrainConfig, train_refiner

    try:
        alpha_values = tuple(float(a) for a in alphas.split(",") if a.strip())
    except ValueError:
        raise RefinementError(f"--alphas must be comma-separated numbers, got {alphas!r}") from None
    console = Console(stderr=True)
    config = TrainConfig(
        data=data,
        out=out,
        epochs=epochs,
        seed=seed,
        batch_size=batch_size,
        lr=lr,
        priors_per_sample=priors,
        epoch_priors=epoch_priors,
        focal_gamma=focal_gamma,
        iou_loss=iou_loss,
        alpha=alpha,
        alphas=alpha_values,
        threads=threads,
        max_samples=max_samples,
        superpixels=SuperpixelConfig.for_method(
            superpixels, slic_iterations, slic_ruler, slic_window
        ),
        model=GPSConfig(
            hidden=hidden,
            layers=layers,
            node_features=NODE_FEATURES if object_features else BASE_NODE_FEATURES,
        ),
    )
    from c2fspace.reasoning.loop import CoarseReasoner
    from c2fspace.reasoning.symbolic import SymbolicBackend

    result = train_refiner(config, log=console.log, reasoner=CoarseReasoner(SymbolicBackend()))
    summary = {
        "weights": str(out),
        "alpha": result.spec.alpha,
        "selected_epoch": result.spec.meta["selected_epoch"],
        "val": result.spec.meta["val"],
        "train_seconds": round(result.seconds, 1),
    }
    print(json.dumps(summary, indent=2))
