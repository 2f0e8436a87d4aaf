"""Pixel maps the symbolic solver and validators build fields from: the coordinate grid,
distance transforms of a bool (H, W) mask (indexed ``[y, x]``) and the union of fields."""

from __future__ import annotations

import numpy as np

__all__ = ["pixel_grid", "table_box", "distance_to", "distance_inside", "union_of"]


def pixel_grid(shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """float32 (1, W) x and (H, 1) y pixel coordinates, to broadcast over an (H, W) image."""
    h, w = shape
    xs = np.arange(w, dtype=np.float32)[None, :]
    ys = np.arange(h, dtype=np.float32)[:, None]
    return xs, ys


def table_box(
    shape: tuple[int, int], workspace: np.ndarray | None = None
) -> tuple[float, float, float, float]:
    """The table's box in image pixels, ``(x0, y0, w, h)``: the bounding box of the bool
    (H, W) ``workspace`` when it has a pixel, else the whole (H, W) image."""
    if workspace is not None and workspace.any():
        rows = np.nonzero(workspace.any(axis=1))[0]
        cols = np.nonzero(workspace.any(axis=0))[0]
        x0, y0 = float(cols[0]), float(rows[0])
        return x0, y0, float(cols[-1] - cols[0] + 1), float(rows[-1] - rows[0] + 1)
    return 0.0, 0.0, float(shape[1]), float(shape[0])


def distance_to(mask: np.ndarray) -> np.ndarray:
    """float32 (H, W): Euclidean distance of each pixel to the nearest ``mask`` pixel."""
    import cv2

    if not mask.any():
        return np.full(mask.shape, 1e6, dtype=np.float32)
    return cv2.distanceTransform((~mask).astype(np.uint8), cv2.DIST_L2, 5)


def distance_inside(mask: np.ndarray) -> np.ndarray:
    """float32 (H, W): distance of each ``mask`` pixel to the nearest pixel outside it (0 outside)."""
    import cv2

    return cv2.distanceTransform(mask.astype(np.uint8), cv2.DIST_L2, 5)


def union_of(fields: list[np.ndarray], shape: tuple[int, int]) -> np.ndarray:
    """float32 (H, W): the pixelwise maximum of ``fields`` (zeros when there are none)."""
    if not fields:
        return np.zeros(shape, dtype=np.float32)
    out = fields[0].copy()
    for f in fields[1:]:
        np.maximum(out, f, out=out)
    return out
