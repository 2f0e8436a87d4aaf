"""``c2fspace ground``: ground one instruction in one image and write what happened.

The command turns its options into one :class:`~c2fspace.config.GrounderConfig`
(:func:`grounder_config`) and one :class:`GroundInputs`, and calls
:func:`run_ground`, which grounds, scores against ``--gt``, lifts the placement
pose and writes the files through :func:`c2fspace.outputs.write_region`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import typer

from c2fspace.cli import options
from c2fspace.config import GrounderConfig, LoopConfig, RefinerConfig, VLMConfig
from c2fspace.core.errors import ConfigError, MissingDependencyError, SceneError
from c2fspace.core.scene import MAX_IMAGE_PIXELS

__all__ = ["ground", "run_ground", "grounder_config", "GroundInputs", "score_region", "register"]

REASONERS = ("symbolic", "vlm")


@options.vlm_options()
def ground(
    image: Path = typer.Argument(
        ...,
        help="Top-down RGB image of the table (PNG or JPEG, 8 or 16 bit, at most "
        f"{MAX_IMAGE_PIXELS // 1_000_000} Mpx), or a benchmark scene JSON (scenes/<id>.json; "
        "its objects are then used).",
    ),
    instruction: str = typer.Argument(..., help='The spatial instruction, e.g. "left of the mug".'),
    *,
    out: Path = options.out_dir_option(),
    objects: Path | None = typer.Option(
        None,
        "--objects",
        help="Scene JSON in the benchmark format giving the object masks (<id>.json with "
        "<id>.objects.png beside it). Without it and without a scene IMAGE, perception runs.",
    ),
    reasoner: str = typer.Option(
        "symbolic", "--reasoner", help="Coarse reasoner: 'symbolic' (offline) or 'vlm'."
    ),
    model: str = typer.Option(
        VLMConfig.model, "--model", help="VLM model name (with --reasoner vlm)."
    ),
    base_url: str | None = typer.Option(
        None,
        "--base-url",
        help="OpenAI-compatible endpoint (default: OPENAI_BASE_URL, else OpenAI).",
    ),
    cache_dir: Path | None = typer.Option(
        None, "--cache-dir", help="Persistent VLM response cache directory (off by default)."
    ),
    vlm: dict[str, Any],
    max_iterations: int = typer.Option(
        LoopConfig.max_iterations,
        "--max-iterations",
        min=1,
        help="Propose-validate rounds (the paper uses 2).",
    ),
    refine: bool = options.refine_option(),
    weights: Path | None = options.weights_option(),
    gt: Path | None = typer.Option(
        None, "--gt", help="Ground-truth region PNG (0/255); drawn blue and scored."
    ),
    footprint: Path | None = typer.Option(
        None,
        "--footprint",
        help="Footprint mask PNG of the object to place (default: the mask of the object "
        "the instruction moves, when it is in the scene); prints the placement pose.",
    ),
    workspace: Path | None = typer.Option(
        None,
        "--workspace",
        help="Workspace mask PNG (0/255, the image's size): the table or reachable area. "
        "The region and the placement never leave it (default: the scene JSON's "
        "workspace, else the table when the picture clearly shows one inside a larger "
        "view, else the whole image).",
    ),
    whole_image: bool = typer.Option(
        False,
        "--whole-image",
        help="Without a workspace, ground over the whole picture instead of the table found in it.",
    ),
    depth: Path | None = typer.Option(
        None, "--depth", help="Depth image (.npy, metres, (H, W)) to lift the pose to the world."
    ),
    camera: Path | None = typer.Option(
        None, "--camera", help="Camera JSON (intrinsics and extrinsics) for --depth."
    ),
) -> None:
    """Ground INSTRUCTION in IMAGE.

    Writes the coarse mask, the refined mask and probability, every visual prompt
    sent, trace.json, figure.png (coarse green, refined red, ground truth blue) and
    overlay.png.
    """
    config = grounder_config(
        reasoner=reasoner,
        model=model,
        base_url=base_url,
        cache_dir=cache_dir,
        max_iterations=max_iterations,
        refine=refine,
        weights=weights,
        vlm=vlm,
    )
    inputs = GroundInputs(
        image=image,
        instruction=instruction,
        objects=objects,
        gt=gt,
        footprint=footprint,
        depth=depth,
        camera=camera,
        workspace=workspace,
        whole_image=whole_image,
    )
    summary = run_ground(inputs, config, out)
    from rich.console import Console

    console = Console()
    for line in summary["lines"]:
        console.print(line, highlight=False)
    for line in summary["warnings"]:  # the exit code stays 0: the result says what is wrong
        typer.echo(line, err=True)


def grounder_config(
    reasoner: str = "symbolic",
    model: str = VLMConfig.model,
    base_url: str | None = None,
    cache_dir: Path | None = None,
    coordinate_frame: str | None = VLMConfig.coordinate_frame,
    max_iterations: int = LoopConfig.max_iterations,
    refine: bool = RefinerConfig.enabled,
    weights: Path | None = None,
    vlm: dict[str, Any] | None = None,
) -> GrounderConfig:
    """The :class:`GrounderConfig` that ``c2fspace ground``'s options describe.

    ``vlm`` holds further :class:`VLMConfig` fields (the shared VLM options,
    :func:`c2fspace.cli.options.vlm_fields`); its ``coordinate_frame`` wins when given."""
    if reasoner not in REASONERS:
        raise ConfigError(f"--reasoner must be 'symbolic' or 'vlm', got {reasoner!r}")
    fields: dict[str, Any] = {
        "loop": LoopConfig(max_iterations=max_iterations),
        "refiner": RefinerConfig(enabled=refine, weights=weights),
    }
    if reasoner == "vlm":
        extra = dict(vlm or {})
        extra.setdefault("coordinate_frame", coordinate_frame)
        if extra["coordinate_frame"] is None:
            extra["coordinate_frame"] = coordinate_frame
        fields["backend"] = VLMConfig(
            model=model,
            base_url=base_url,
            cache_dir=cache_dir,
            **extra,
        )
    return GrounderConfig(**fields)


@dataclass(frozen=True)
class GroundInputs:
    """What ``c2fspace ground`` grounds and checks against (all paths).

    Attributes:
        image: an RGB image, or a benchmark scene JSON (its objects are then used).
        instruction: the spatial instruction.
        objects: a scene JSON giving the object masks; ``None``: the scene's, else perception.
        gt: a ground-truth region PNG (0/255), scored and drawn blue.
        footprint: a footprint mask PNG of the object to place; ``None``: the moved
            object's own footprint when the instruction names one in the scene.
        depth, camera: a depth image (.npy, metres, (H, W)) and a camera JSON that
            lift the placement to the world; both or neither.
        workspace: a workspace mask PNG (0/255, the image's size); ``None``: the scene
            JSON's workspace, else the table found in the picture, else the whole image.
        whole_image: without a workspace, do not look for the table.
    """

    image: Path
    instruction: str
    objects: Path | None = None
    gt: Path | None = None
    footprint: Path | None = None
    depth: Path | None = None
    camera: Path | None = None
    workspace: Path | None = None
    whole_image: bool = False

    def __post_init__(self) -> None:
        if (self.depth is None) != (self.camera is None):
            raise SceneError("--depth and --camera go together (both are needed to lift the pose)")


def run_ground(
    inputs: GroundInputs,
    config: GrounderConfig,
    out: Path,
    grounder: Any | None = None,
) -> dict[str, Any]:
    """Ground ``inputs`` with the grounder ``config`` describes (or ``grounder``), score
    it against the ground truth, lift the placement pose and write the files under
    ``out``; return a summary ``{"lines", "region", "scores", "out", "warnings"}``
    (``warnings``: one ``c2fspace: warning: ...`` line per reason the region's status
    is not ``validated``, for stderr)."""
    from c2fspace.core.io import ensure_output_dir
    from c2fspace.outputs import check_output_files

    image, instruction = inputs.image, inputs.instruction
    ensure_output_dir(out, "--out")  # before any work: a bad --out fails at once
    check_output_files(out)
    if grounder is None and inputs.objects is None and Path(image).suffix.lower() != ".json":
        _require_perception()  # before loading models: without it masks must be given

    from c2fspace.core.scene import load_image, load_mask, load_scene
    from c2fspace.outputs import write_region
    from c2fspace.pipeline import Grounder, as_objects

    scene = None
    if Path(image).suffix.lower() == ".json":
        scene = load_scene(image)
        img = scene.image
    else:
        img = load_image(image)
    obj_list = None
    if inputs.objects is not None:
        try:
            given = load_scene(inputs.objects, image=img)
        except SceneError as exc:
            raise SceneError(f"--objects: {exc}") from exc
        if not given.objects:
            raise SceneError(
                f"--objects {inputs.objects} lists no objects; give a scene JSON with an "
                '"objects" list, or leave --objects out to detect them'
            )
        obj_list = as_objects(given, img.shape[:2])
    elif scene is not None:
        obj_list = scene.objects
    gt_mask = load_mask(inputs.gt, shape=img.shape[:2]) if inputs.gt is not None else None
    workspace = scene.workspace if scene is not None else None
    if inputs.workspace is not None:
        workspace = load_mask(inputs.workspace, shape=img.shape[:2])
        if not workspace.any():
            raise SceneError(f"--workspace {inputs.workspace} is empty (no pixel above 0)")
    footprint = None
    if inputs.footprint is not None:
        footprint = load_mask(inputs.footprint)
        if not footprint.any():
            raise SceneError(f"--footprint {inputs.footprint} is empty (no pixel above 0)")

    if grounder is None:
        grounder = Grounder.from_config(config)
    if inputs.whole_image and grounder.estimate_workspace:
        import copy

        grounder = copy.copy(grounder)  # a caller's grounder keeps its own setting
        grounder.estimate_workspace = False
    region = grounder.ground(
        img, instruction, objects=obj_list, workspace=workspace, footprint=footprint
    )
    if inputs.depth is not None and region.placement is None:
        raise SceneError(
            "--depth/--camera lift a placement, and there is none: pass --footprint, or "
            "name an object of the scene as the one to move"
        )
    refine = config.refiner.enabled

    out = Path(out)
    coarse_mask = region.coarse.mask if region.coarse is not None else None
    lines = [f"[bold]{instruction}[/bold]"]
    if region.coarse is not None:
        lines.append(
            f"coarse: {len(region.coarse.ellipses)} ellipse(s), {int(coarse_mask.sum())} px"
            f" -> {out / 'coarse_mask.png'}"
        )
    lines.append(
        f"{'refined' if refine else 'region'}: {int(region.mask.sum())} px -> {out / 'mask.png'}"
    )
    lines.append(f"status: {region.status}")
    info = (region.coarse.trace or {}).get("backend_info", {}) if region.coarse else {}
    if info.get("spelling"):  # the reasoner read a typing slip as a known word
        lines.append("understood: " + "; ".join(info["spelling"]))
    extra: dict[str, Any] = {}
    scores: dict[str, Any] = {}
    if gt_mask is not None:
        scores = score_region(region.probability, region.mask, gt_mask)
        if coarse_mask is not None:
            coarse_scores = score_region(region.coarse.smoothed(), coarse_mask, gt_mask)
            scores["coarse_iou"] = coarse_scores["iou"]
            scores["coarse_success"] = coarse_scores["success"]
        extra["scores"] = scores
        lines.append(
            f"vs ground truth: success={scores['success']} IoU={scores['iou']:.3f}"
            + (
                f" (coarse: success={scores['coarse_success']} IoU={scores['coarse_iou']:.3f})"
                if "coarse_iou" in scores
                else ""
            )
        )
    if region.placement is not None:
        report = _placement(region.placement, inputs.depth, inputs.camera)
        extra["placement"] = report
        lines.append(f"placement: {report['text']}")
    subtitle = f"success={scores['success']}  IoU={scores['iou']:.2f}" if scores else None
    files = write_region(
        region, out, img, instruction, refined=refine, gt=gt_mask, extra=extra, subtitle=subtitle
    )
    lines.append(
        f"wrote {files.figure}, {files.trace} and {files.n_prompts} visual prompt(s)"
        f" under {files.prompts}"
    )
    if config.uses_vlm:
        from c2fspace.cli.vlm import usage_line

        coarse_trace = (region.trace or {}).get("coarse") or {}
        usage = coarse_trace.get("usage") or (region.trace or {}).get("usage") or {}
        lines.append(usage_line(usage))
    warnings = [f"c2fspace: warning: {w}" for w in region.warnings]
    if region.status != "validated" and not warnings:
        warnings.append(f"c2fspace: warning: the region is {region.status}")
    return {"lines": lines, "region": region, "scores": scores, "out": out, "warnings": warnings}


PERCEPTION_NEEDED = (
    "object masks are needed: pass --objects SCENE.json (a scene file in the benchmark "
    "format: <id>.json with <id>.objects.png beside it), give a scene JSON as IMAGE, or "
    "install Grounded-SAM with: pip install 'c2fspace[perception]'"
)


def _require_perception() -> None:
    """Raise the one-line 'masks are needed' error when the perception extra is absent."""
    from c2fspace.core.optional import require_package

    try:
        require_package("transformers", extra="perception")
    except MissingDependencyError:
        raise MissingDependencyError(PERCEPTION_NEEDED) from None


def score_region(probability: np.ndarray, mask: np.ndarray, gt: np.ndarray) -> dict[str, Any]:
    """The paper's metrics for one region, through the harness's metric functions."""
    from c2fspace.bench.eval.metrics import evaluate

    m = evaluate(probability, gt, mask=mask)
    return {"success": bool(m.success), "iou": float(m.iou), "point": m.point}


def _placement(placement: Any, depth: Path | None, camera: Path | None) -> dict[str, Any]:
    """The region's placement as JSON (pixels; world with depth + camera) and one line."""
    import math

    from c2fspace.sim.placement import CameraModel, PlacementPose, lift_to_world

    x, y = placement.point
    theta = -math.degrees(placement.yaw)
    pixel = {"x": x, "y": y, "theta": theta, **placement.to_dict()}
    text = (
        f"x={x:.1f} y={y:.1f} px, yaw={placement.yaw:.3f} rad, fits={placement.fits}, "
        f"score={placement.score:.3f}"
        + (f", object #{placement.object_id}" if placement.object_id is not None else "")
    )
    world = None
    if depth is not None and camera is not None:
        from c2fspace.core.io import load_npy

        depth_map = load_npy(depth, "depth")
        pose = PlacementPose(x, y, theta, placement.score)
        world = lift_to_world(pose, depth_map, CameraModel.from_json(camera)).to_dict()
        text += (
            f"; world x={world['x']:.3f} y={world['y']:.3f} z={world['z']:.3f} m,"
            f" yaw={world['yaw']:.3f}"
        )
    return {
        "pixel": pixel,
        "world": world,
        "frames": {
            "pixel": "x right, y down, origin top-left; theta degrees from +x toward +y; "
            "yaw radians counter-clockwise on screen (yaw = -radians(theta))",
            "world": "camera file's world frame, metres, z up; yaw radians about +z",
        },
        "text": text,
    }


def register(app: typer.Typer) -> None:
    """Attach ``c2fspace ground`` to ``app``."""
    app.command("ground")(ground)
