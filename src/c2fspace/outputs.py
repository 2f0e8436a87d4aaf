"""Writing a grounded :class:`~c2fspace.core.region.Region` to a folder.

    files = write_region(region, out_dir, image, instruction, refined=True, gt=gt_mask)

The files (every mask bool (H, W) as a 0/255 PNG, pixels ``[y, x]`` of the
original image, origin top-left, y down):

- ``coarse_mask.png``: the coarse stage's union of ellipses (when there is one);
- ``mask.png``: the region's mask; ``probability.png`` (0-255) and
  ``probability.npy`` (float32 (H, W) in [0, 1]): its probability map;
- ``prompts/``: every visual prompt the loop sent, named as in the trace
  (``round0-propose.png`` ...), plus any image array found in the trace
  (``prompt-NN-<key>.png``, replaced in the JSON by its file name);
- ``trace.json``: the JSON trace, with the region's ``status``, ``warnings`` and
  ``placement`` (point, yaw, fits, score, object id) and the caller's ``extra``
  entries (scores, the placement lifted to the world) merged in at the top level;
- ``overlay.png`` and ``figure.png``: the image with the coarse region green, the
  refined red and the ground truth blue (the figure titled with the instruction).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from c2fspace.core.figure import overlay_regions, save_result_figure
from c2fspace.core.io import to_jsonable
from c2fspace.core.region import Region
from c2fspace.core.scene import save_png
from c2fspace.reasoning.loop import save_visual_prompts

__all__ = ["RegionFiles", "write_region", "extract_images"]


@dataclass(frozen=True)
class RegionFiles:
    """Where :func:`write_region` wrote each file (``coarse_mask`` None without a coarse stage)."""

    out: Path
    coarse_mask: Path | None
    mask: Path
    probability_png: Path
    probability_npy: Path
    prompts: Path
    n_prompts: int
    trace: Path
    overlay: Path
    figure: Path


def write_region(
    region: Region,
    out: str | Path,
    image: np.ndarray,
    instruction: str,
    *,
    refined: bool = True,
    gt: np.ndarray | None = None,
    extra: dict[str, Any] | None = None,
    subtitle: str | None = None,
) -> RegionFiles:
    """Write ``region``'s masks, probability, visual prompts, trace and figure under ``out``.

    Args:
        region: the grounded region (its ``coarse`` holds the coarse mask and prompts).
        out: the folder (created).
        image: uint8 (H, W, 3) RGB, the image the region was grounded in.
        instruction: the instruction (the figure's title).
        refined: the region came from the refiner (drawn red); ``False``: reasoning
            only, drawn as the coarse region alone.
        gt: bool (H, W) ground truth, drawn blue; ``None``: none.
        extra: JSON-safe entries added to the trace (e.g. ``scores``, ``placement``).
        subtitle: a line under the figure's title.
    """
    out = Path(out)
    check_output_files(out)
    out.mkdir(parents=True, exist_ok=True)
    coarse = region.coarse
    coarse_mask = coarse.mask if coarse is not None else None
    refined_mask = region.mask if refined else None
    coarse_path = None
    if coarse_mask is not None:
        coarse_path = out / "coarse_mask.png"
        save_png(coarse_path, coarse_mask)
    save_png(out / "mask.png", region.mask)
    save_png(out / "probability.png", np.round(region.probability * 255).astype(np.uint8))
    np.save(out / "probability.npy", region.probability)
    prompts = out / "prompts"
    if prompts.is_dir():  # an earlier run's prompts would be counted (and shown) as this one's
        for old in prompts.glob("*.png"):
            old.unlink()
    trace = extract_images(region.trace, prompts)
    trace["status"], trace["warnings"] = region.status, list(region.warnings)
    if coarse is not None and coarse.visual_prompts:
        save_visual_prompts(coarse.visual_prompts, prompts)
    if region.placement is not None:  # the footprint-aware point and yaw (pixels)
        trace["placement"] = region.placement.to_dict()
    trace.update(extra or {})
    (out / "trace.json").write_text(
        json.dumps(to_jsonable(trace), indent=1, sort_keys=True) + "\n", encoding="utf-8"
    )
    save_png(out / "overlay.png", overlay_regions(image, coarse_mask, refined_mask, gt))
    save_result_figure(
        out / "figure.png", image, instruction, coarse_mask, refined_mask, gt, subtitle
    )
    n_prompts = len(list(prompts.glob("*.png"))) if prompts.is_dir() else 0
    return RegionFiles(
        out=out,
        coarse_mask=coarse_path,
        mask=out / "mask.png",
        probability_png=out / "probability.png",
        probability_npy=out / "probability.npy",
        prompts=prompts,
        n_prompts=n_prompts,
        trace=out / "trace.json",
        overlay=out / "overlay.png",
        figure=out / "figure.png",
    )


#: the files :func:`write_region` writes under its folder
REGION_FILES = (
    "coarse_mask.png",
    "mask.png",
    "probability.png",
    "probability.npy",
    "trace.json",
    "overlay.png",
    "figure.png",
)


def check_output_files(out: str | Path) -> None:
    """Raise :class:`~c2fspace.core.errors.ConfigError` when a file :func:`write_region`
    writes under ``out`` cannot be, because a folder has its name (checked before any
    work, so that nothing is left half-written), or ``prompts`` is a file."""
    from c2fspace.core.errors import ConfigError

    out = Path(out)
    taken = [n for n in REGION_FILES if (out / n).is_dir()]
    if (out / "prompts").exists() and not (out / "prompts").is_dir():
        taken.append("prompts")
    if taken:
        raise ConfigError(
            f"--out {out} already holds {', '.join(taken)} of another kind (a folder where a "
            "file goes, or a file named prompts); choose another folder or remove them"
        )


def extract_images(trace: Any, directory: Path) -> Any:
    """Copy ``trace`` with every image array saved as PNG under ``directory``.

    uint8 (H, W, 3) arrays are written as ``prompt-NN.png`` in the order they
    appear and replaced by their file name; other arrays become lists (or, over 64
    values, their shape and dtype). Returns the JSON-ready trace.
    """
    counter = [0]

    def walk(node: Any, key: str) -> Any:
        if isinstance(node, np.ndarray):
            if node.dtype == np.uint8 and node.ndim == 3 and node.shape[2] in (3, 4):
                directory.mkdir(parents=True, exist_ok=True)
                name = f"prompt-{counter[0]:02d}{('-' + key) if key else ''}.png"
                counter[0] += 1
                save_png(directory / name, node[..., :3])
                return f"prompts/{name}"
            if node.size > 64:
                return {"array_shape": list(node.shape), "dtype": str(node.dtype)}
            return node.tolist()
        if isinstance(node, dict):
            return {str(k): walk(v, _safe(str(k))) for k, v in node.items()}
        if isinstance(node, list | tuple):
            return [walk(v, key) for v in node]
        return node

    return walk(trace, "")


def _safe(key: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in key)[:32]
