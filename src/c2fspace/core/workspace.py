"""The table in the picture, when nobody says where it is.

A scene without a workspace mask is grounded over the whole image, so on a photo
that shows the floor around the table "far from the bowl" or "the far corner of the
table" can land on the floor. :func:`estimate_table` finds the table as the
connected region of the colour that surrounds the objects, and returns it only when
it is clearly a table seen inside a larger picture; otherwise ``None`` and the whole
image stays the workspace (the generated benchmark's tables fill the frame, so they
are left alone).

The steps, on a copy whose long side is at most :data:`WORK_SIDE` pixels (area
averaging; the mask is scaled back by nearest neighbour: about 8 ms at 640x480):

1. the table's colour: the CIELAB median of a ring of pixels around the objects
   (2 % of the long side wide), where the table shows;
2. the pixels within ``max(12, 1.5 x the ring's 90th-percentile distance)`` of it,
   plus the objects, closed and opened by the ring's width;
3. the connected part holding most of the ring and the objects, its holes filled;
4. kept when it covers between ``min_share`` and ``max_share`` of the image and its
   edge is a real one: the medians just inside and just outside it differ by at
   least ``min_contrast`` (CIELAB ΔE, 1976).

Frames: image uint8 (H, W, 3) RGB and masks bool (H, W), indexed ``[y, x]``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["estimate_table"]

MIN_SHARE = 0.30
MAX_SHARE = 0.97
MIN_CONTRAST = 20.0
#: the long side, pixels, the table is looked for at (the mask is scaled back)
WORK_SIDE = 200


def _lab(image: np.ndarray) -> np.ndarray:
    """uint8 RGB (H, W, 3) -> float32 CIELAB (L in 0-100, a and b centred on 0)."""
    import cv2

    lab = cv2.cvtColor(np.ascontiguousarray(image), cv2.COLOR_RGB2LAB).astype(np.float32)
    lab[..., 0] *= 100.0 / 255.0
    lab[..., 1:] -= 128.0
    return lab


def _fill_holes(mask: np.ndarray) -> np.ndarray:
    """``mask`` with every region of ~mask that does not touch the border added."""
    import cv2

    n, labels = cv2.connectedComponents((~mask).astype(np.uint8), connectivity=4)
    border = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    inner = np.setdiff1d(np.arange(1, n), border)
    return mask | np.isin(labels, inner)


def estimate_table(
    image: np.ndarray,
    object_mask: np.ndarray,
    min_share: float = MIN_SHARE,
    max_share: float = MAX_SHARE,
    min_contrast: float = MIN_CONTRAST,
) -> np.ndarray | None:
    """The table as a bool (H, W) mask, or ``None`` when it is not clearly a part of
    the picture (see the module docstring).

    Args:
        image: uint8 (H, W, 3) RGB.
        object_mask: bool (H, W), the union of the objects on the table.
    """
    import cv2

    image = np.asarray(image)
    obj_full = np.asarray(object_mask, dtype=bool)
    if image.ndim != 3 or image.shape[:2] != obj_full.shape or min(obj_full.shape) < 16:
        return None
    big_h, big_w = obj_full.shape
    scale = min(1.0, WORK_SIDE / max(big_h, big_w))
    if scale < 1.0:  # a table's outline needs no more than ~200 px across
        size = (max(16, round(big_w * scale)), max(16, round(big_h * scale)))
        image = cv2.resize(np.ascontiguousarray(image), size, interpolation=cv2.INTER_AREA)
        obj = cv2.resize(obj_full.astype(np.uint8), size, interpolation=cv2.INTER_NEAREST) > 0
    else:
        obj = obj_full
    h, w = obj.shape
    lab = _lab(image)
    k = max(3, int(0.02 * max(h, w)) | 1)
    kernel = np.ones((k, k), np.uint8)
    ring = cv2.dilate(obj.astype(np.uint8), kernel).astype(bool) & ~obj
    if ring.sum() < 50:  # no objects (or no room around them): the free pixels
        ring = ~obj
    if ring.sum() < 50:
        return None
    ref = np.median(lab[ring], axis=0)
    dist = np.linalg.norm(lab - ref, axis=2)
    threshold = max(12.0, 1.5 * float(np.percentile(dist[ring], 90)))
    similar = ((dist <= threshold) | obj).astype(np.uint8)
    similar = cv2.morphologyEx(similar, cv2.MORPH_CLOSE, kernel)
    similar = cv2.morphologyEx(similar, cv2.MORPH_OPEN, kernel)
    n, parts = cv2.connectedComponents(similar, connectivity=4)
    if n < 2:
        return None
    votes = np.bincount(parts[ring | obj], minlength=n)
    votes[0] = 0
    table = _fill_holes(parts == int(votes.argmax()))
    if not (min_share <= float(table.mean()) <= max_share):
        return None
    outside = ~table
    just_in = table & cv2.dilate(outside.astype(np.uint8), kernel).astype(bool)
    just_out = outside & cv2.dilate(table.astype(np.uint8), kernel).astype(bool)
    if not just_in.any() or not just_out.any():
        return None
    contrast = float(np.linalg.norm(np.median(lab[just_in], 0) - np.median(lab[just_out], 0)))
    if contrast < min_contrast:
        return None
    if table.shape != obj_full.shape:
        table = (
            cv2.resize(table.astype(np.uint8), (big_w, big_h), interpolation=cv2.INTER_NEAREST) > 0
        )
    return table
