"""The paper's result figure: the instruction as title, the coarse region in green,
the refined region in red and the ground truth in blue when it is known.

Images are uint8 (H, W, 3) RGB; masks bool (H, W) in the image's pixels, ``[y, x]``.
"""

from __future__ import annotations

import os
import textwrap
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

__all__ = ["COLOURS", "overlay_regions", "result_figure", "save_result_figure", "gallery"]

#: RGB colours of the paper's figures.
COLOURS = {"coarse": (0, 200, 0), "refined": (230, 0, 0), "gt": (0, 90, 255)}


def overlay_regions(
    image: np.ndarray,
    coarse: np.ndarray | None = None,
    refined: np.ndarray | None = None,
    gt: np.ndarray | None = None,
    alpha: float = 0.3,
    outline: int = 3,
) -> np.ndarray:
    """Blend the regions into the image (translucent fill plus an opaque outline).

    Args:
        image: uint8 (H, W, 3) RGB.
        coarse, refined, gt: bool (H, W) masks or None; outlines green, red, blue
            in that order (ground truth on top); the refined region and the ground
            truth are also filled.
        alpha: fill opacity.
        outline: outline width in pixels (0: none).

    Returns:
        uint8 (H, W, 3) RGB.
    """
    import cv2

    out = image.astype(np.float32).copy()
    layers = [("coarse", coarse), ("refined", refined), ("gt", gt)]
    # fills: the ground truth and the refined region, lightly; the coarse region is an outline
    for name, mask in (("gt", gt), ("refined", refined)):
        if mask is None:
            continue
        m = np.asarray(mask, dtype=bool)
        colour = np.asarray(COLOURS[name], dtype=np.float32)
        out[m] = (1 - alpha) * out[m] + alpha * colour
    out_u8 = np.clip(out, 0, 255).astype(np.uint8)
    if outline > 0:
        for name, mask in layers:
            if mask is None:
                continue
            contours, _ = cv2.findContours(
                np.asarray(mask, dtype=np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE
            )
            cv2.drawContours(out_u8, contours, -1, COLOURS[name], outline)
    return out_u8


def result_figure(
    image: np.ndarray,
    instruction: str,
    coarse: np.ndarray | None = None,
    refined: np.ndarray | None = None,
    gt: np.ndarray | None = None,
    subtitle: str | None = None,
):
    """A matplotlib figure like the paper's: title, image, green/red/blue regions, legend."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    h, w = image.shape[:2]
    fig = Figure(figsize=(6.4, 6.4 * h / w + 0.9), dpi=100)
    ax = fig.add_subplot(1, 1, 1)
    ax.imshow(overlay_regions(image, coarse, refined, gt))
    ax.set_axis_off()
    title = _title(instruction)
    if subtitle:
        title += f"\n{subtitle}"
    ax.set_title(title, fontsize=10)
    handles = []
    for name, mask, text in (
        ("coarse", coarse, "coarse (reasoning)"),
        ("refined", refined, "refined"),
        ("gt", gt, "ground truth"),
    ):
        if mask is not None:
            handles.append(Patch(color=np.asarray(COLOURS[name]) / 255.0, label=text))
    if handles:
        ax.legend(
            handles=handles,
            loc="lower center",
            bbox_to_anchor=(0.5, -0.1),
            ncol=3,
            fontsize=8,
            frameon=False,
        )
    fig.tight_layout()
    return fig


_TITLE_WIDTH = 70
_TITLE_LINES = 4


def _title(instruction: str) -> str:
    """The instruction quoted as a title: control characters dropped, wrapped at
    70 characters and cut to 4 lines (an ellipsis marks the cut)."""
    text = "".join(ch if ch.isprintable() else " " for ch in instruction)
    lines = textwrap.wrap(f'"{" ".join(text.split())}"', _TITLE_WIDTH)
    if len(lines) > _TITLE_LINES:
        lines = lines[:_TITLE_LINES]
        lines[-1] = lines[-1][: _TITLE_WIDTH - 1] + "\u2026"
    return "\n".join(lines)


def save_result_figure(path: str | os.PathLike, *args, **kwargs) -> Path:
    """Render :func:`result_figure` to a PNG file and return its path.

    Characters the figure font has no glyph for (emoji, some scripts) are drawn
    as empty boxes, without matplotlib's warning for each."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r"Glyph \d+ .*missing from", category=UserWarning)
        fig = result_figure(*args, **kwargs)
        fig.savefig(path, format="png", metadata={"Software": None})
    return path


def gallery(
    path: str | os.PathLike,
    panels: Sequence[dict],
    columns: int = 3,
) -> Path:
    """A grid of result panels in one PNG.

    Args:
        panels: dicts with ``image`` (uint8 (H, W, 3)), ``title`` and optional
            ``coarse``, ``refined``, ``gt`` bool (H, W) masks.
        columns: panels per row.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    n = max(1, len(panels))
    cols = min(columns, n)
    rows = (n + cols - 1) // cols
    fig = Figure(figsize=(4.2 * cols, 3.9 * rows), dpi=100)
    for i, panel in enumerate(panels):
        ax = fig.add_subplot(rows, cols, i + 1)
        ax.imshow(
            overlay_regions(
                panel["image"], panel.get("coarse"), panel.get("refined"), panel.get("gt")
            )
        )
        ax.set_axis_off()
        ax.set_title("\n".join(textwrap.wrap(panel.get("title", ""), 48)), fontsize=7)
    fig.tight_layout()
    fig.savefig(path, format="png", metadata={"Software": None})
    return path
