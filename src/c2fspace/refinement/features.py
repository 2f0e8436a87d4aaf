"""Node features of the superpixel graph and the pseudo-logits of a coarse region.

Every reduction is vectorised over pixels and superpixels (``np.bincount`` and
``ufunc.reduceat`` on the pixels sorted by superpixel); there is no Python loop
over either. Superpixels are numbered ``0 .. N-1`` (see :mod:`.superpixels`).

Node feature layout, float32 (N, 20)::

    0-2  grayscale mean, min, max within the superpixel          [0, 1]
    3-5  centre-distance smoothed coarse map mean, min, max      [0, 1]
    6    mean elliptical radius to the nearest ellipse, min(r, 3) / 3   [0, 1]
    7-8  centroid x / W, y / H                                   [0, 1]
    9    the instruction's needs-distance flag                    {0, 1}
    10   object occupancy: share of the superpixel's pixels on an object  [0, 1]
    11   distance from the centroid to the nearest object pixel / max(H, W)  [0, 1]
    12   object-mask flag: 1 when the joint object mask was given   {0, 1}
    13-14  signed gap from the centroid to the reference object's bounding box,
           x and y (0 inside its span; negative left of / above it) / S   [-1, 1]
    15   distance from the centroid to the reference object's pixels / S   [0, 1]
    16-17  the coarse region's centre as in 13-14 (the same for every node)  [-1, 1]
    18-19  the reference object's box width and height / S (the same for every node)  [0, 1]

``S = max(H, W) / 4``. The *reference object* is the object (a connected
component of the joint mask) nearest the coarse region's centre (the smoothed
map's weighted centroid), the object the proposal is most likely placed
relative to.

Feature 6 is ours, beyond the paper's list: the smoothed map is 0 everywhere
outside the ellipses, so without it a superpixel just outside a too-small
proposal cannot tell that it is close. Features 10-12 are ours too: the joint
object mask (the one the physical validator reads) tells the network which
superpixels are occupied, and 13-19 give every node its place in the frame of
the reference object, where "a band left of it" or "a ring around it" is a
simple shape (a message-passing network cannot measure such offsets from
grayscale statistics alone). Without a mask 10-19 are all 0 (flag 0).
Weights trained without them have ``node_features == 10``
(:data:`BASE_NODE_FEATURES`) and get the first ten columns only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from c2fspace.core.errors import RefinementError
from c2fspace.core.geometry import Ellipse
from c2fspace.core.region import CoarseRegion
from c2fspace.refinement.superpixels import SuperpixelIndex

__all__ = [
    "BASE_NODE_FEATURES",
    "NODE_FEATURES",
    "OBJECT_FEATURES",
    "REFERENCE_FEATURES",
    "ObjectLayout",
    "object_layout",
    "reference_features",
    "RADIUS_CAP",
    "coarse_maps",
    "image_features",
    "coarse_features",
    "coarse_features_dense",
    "node_features",
    "object_features",
    "pseudo_logits",
    "superpixel_targets",
]

BASE_NODE_FEATURES = 10
OBJECT_FEATURES = 3
REFERENCE_FEATURES = 7
NODE_FEATURES = BASE_NODE_FEATURES + OBJECT_FEATURES + REFERENCE_FEATURES
#: columns of the reference features that change sign under a horizontal / vertical flip
FLIP_X_COLUMNS = (13, 16)
FLIP_Y_COLUMNS = (14, 17)
PSEUDO_CLIP = (0.01, 0.99)
RADIUS_CAP = 3.0


def coarse_maps(
    coarse: CoarseRegion, floor: float = 0.05, shape: tuple[int, int] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The centre-distance smoothed map and the nearest-ellipse radius, float32 (h, w) each.

    ``radius`` is the smallest normalised elliptical radius over the ellipses
    (1 on a boundary) where it is at most :data:`RADIUS_CAP`, and ``inf`` beyond
    (the features cap it there, so it is only computed inside each ellipse's
    box scaled by the cap: the same values, in a fraction of the pixels). The
    smoothed map equals ``coarse.smoothed(floor)``: the union's maximum of
    ``1 - (1 - floor) * r`` is reached at the smallest ``r``. ``shape`` is the
    working resolution (h, w) (default: the coarse region's own (H, W)); the maps
    are then sampled at the working pixels' centres mapped into the image,
    ``X = (x + 0.5) * W / w - 0.5`` (the centres area averaging uses).
    """
    full = coarse.shape
    shape = full if shape is None else (int(shape[0]), int(shape[1]))
    radius = np.full(shape, np.inf, dtype=np.float32)
    for e in coarse.ellipses:
        box = _cap_box(e, full, shape, RADIUS_CAP)
        if box is None:
            continue
        rows, cols = box
        r = _radius_in(e, full, shape, rows, cols)
        np.minimum(radius[rows, cols], r, out=radius[rows, cols])
    smoothed = np.zeros(shape, dtype=np.float32)
    inside = radius <= 1.0
    smoothed[inside] = (1.0 - (1.0 - floor) * radius[inside]).astype(np.float32)
    return smoothed, radius


def _cap_box(
    ellipse: Ellipse, full: tuple[int, int], shape: tuple[int, int], k: float
) -> tuple[slice, slice] | None:
    """The rows and columns of the (h, w) grid ``shape`` that can hold a radius up to
    ``k`` of ``ellipse`` (in the (H, W) image ``full``), with a pixel to spare; ``None``
    when the box misses the grid."""
    (big_h, big_w), (h, w) = full, shape
    theta = math.radians(ellipse.angle)
    c, s = math.cos(theta), math.sin(theta)
    half_x = k * math.hypot(ellipse.a * c, ellipse.b * s)
    half_y = k * math.hypot(ellipse.a * s, ellipse.b * c)

    def span(centre: float, half: float, n: int, big_n: int) -> slice:
        # image coordinate X of working index x: (x + 0.5) * big_n / n - 0.5
        lo = (centre - half + 0.5) * n / big_n - 0.5
        hi = (centre + half + 0.5) * n / big_n - 0.5
        return slice(max(0, math.floor(lo) - 1), min(n, math.ceil(hi) + 2))

    cols = span(ellipse.cx, half_x, w, big_w)
    rows = span(ellipse.cy, half_y, h, big_h)
    if cols.start >= cols.stop or rows.start >= rows.stop:
        return None
    return rows, cols


def _radius_in(
    ellipse: Ellipse, full: tuple[int, int], shape: tuple[int, int], rows: slice, cols: slice
) -> np.ndarray:
    """The elliptical radius on ``[rows, cols]`` of the (h, w) grid: bit for bit that
    part of :func:`elliptical_radius` (at ``shape == full``) or of the working grid's
    samples of it."""
    theta = math.radians(ellipse.angle)
    c, s = math.cos(theta), math.sin(theta)
    if shape == full:  # as elliptical_radius computes it
        xs = np.arange(cols.start, cols.stop, dtype=np.float32) - np.float32(ellipse.cx)
        ys = np.arange(rows.start, rows.stop, dtype=np.float32) - np.float32(ellipse.cy)
    else:
        (big_h, big_w), (h, w) = full, shape
        x = np.arange(cols.start, cols.stop)
        y = np.arange(rows.start, rows.stop)
        xs = ((x + 0.5) * (big_w / w) - 0.5 - ellipse.cx).astype(np.float32)
        ys = ((y + 0.5) * (big_h / h) - 0.5 - ellipse.cy).astype(np.float32)
    u = xs[None, :] * c + ys[:, None] * s
    v = -xs[None, :] * s + ys[:, None] * c
    return np.sqrt((u / ellipse.a) ** 2 + (v / ellipse.b) ** 2).astype(np.float32)


def image_features(index: SuperpixelIndex, gray: np.ndarray) -> np.ndarray:
    """The instruction-independent node features: float32 (N, 5).

    Args:
        index: the superpixels of the image.
        gray: float32 (H, W) grayscale in [0, 1].

    Columns: grayscale mean, min, max; centroid x / W, y / H.
    """
    h, w = index.shape
    stats = index.stats(gray)
    centroids = index.centroids() / np.array([max(w - 1, 1), max(h - 1, 1)], dtype=np.float32)
    return np.concatenate([stats, centroids], axis=1).astype(np.float32)


def coarse_features(index: SuperpixelIndex, smoothed: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """The coarse region's node features, float32 (N, 4): the smoothed map's mean,
    min and max per superpixel and the mean capped radius ``min(r, 3) / 3``.

    ``smoothed`` and ``radius`` are float32 (h, w) maps of :func:`coarse_maps` on the
    superpixels' grid. The smoothed map is 0 wherever ``r > 1`` and the capped radius 1
    wherever ``r >= 3``, so only the pixels below the cap are read (2-10 % inside the
    ellipses, 5-45 % below the cap at 640x480): the same values as the per-pixel
    statistics (:func:`coarse_features_dense`; sums in float64 in another order);
    6.2 -> 4.3 ms on the five benchmark scenes at 640x480 (median of 150 calls each).
    """
    if smoothed.shape != index.shape or radius.shape != index.shape:
        raise RefinementError(
            f"maps {smoothed.shape} / {radius.shape} differ from labels {index.shape}"
        )
    n, counts = index.n, index.counts
    flat_r = radius.ravel()
    near = np.flatnonzero(flat_r < RADIUS_CAP)
    near_labels = index.flat[near]
    capped_near = flat_r[near] / np.float32(RADIUS_CAP)  # float32, as min(r, 3) / 3
    near_counts = np.bincount(near_labels, minlength=n)
    capped_sum = np.bincount(near_labels, weights=capped_near, minlength=n) + (counts - near_counts)
    inside = near[flat_r[near] <= 1.0]
    labels_in = index.flat[inside]
    values_in = smoothed.ravel()[inside]
    out = np.zeros((n, 4), dtype=np.float32)
    out[:, 0] = np.bincount(labels_in, weights=values_in, minlength=n) / counts
    if labels_in.size:
        order = np.argsort(labels_in.astype(np.uint16) if n <= 2**16 else labels_in, kind="stable")
        grouped_labels, grouped = labels_in[order], values_in[order]
        starts = np.flatnonzero(np.r_[True, grouped_labels[1:] != grouped_labels[:-1]])
        present = grouped_labels[starts]
        # the minimum over a superpixel is 0 unless every pixel of it is inside
        whole = np.bincount(labels_in, minlength=n)[present] == counts[present]
        out[present, 1] = np.where(whole, np.minimum.reduceat(grouped, starts), 0.0)
        out[present, 2] = np.maximum.reduceat(grouped, starts)
    out[:, 3] = capped_sum / counts
    return out


def coarse_features_dense(
    index: SuperpixelIndex, smoothed: np.ndarray, radius: np.ndarray
) -> np.ndarray:
    """:func:`coarse_features` from every pixel (the definition; the tests compare)."""
    capped = np.minimum(radius, RADIUS_CAP) / RADIUS_CAP
    return np.concatenate([index.stats(smoothed), index.mean(capped)[:, None]], axis=1)


def object_features(index: SuperpixelIndex, object_mask: np.ndarray | None) -> np.ndarray:
    """The joint object mask's node features, float32 (N, 3) (columns 10-12 of the layout).

    Args:
        index: the superpixels of the image.
        object_mask: bool (H, W) union of the objects' masks, or ``None`` (all
            three columns 0: the flag says the mask is missing).

    Columns: occupancy (mean of the mask in the superpixel); Euclidean distance
    from the superpixel's centroid pixel (rounded) to the nearest object pixel
    over ``max(H, W)``, clipped to 1 (1 when there are no objects); the flag 1.
    """
    from scipy.ndimage import distance_transform_edt

    if object_mask is None:
        return np.zeros((index.n, OBJECT_FEATURES), dtype=np.float32)
    mask = np.asarray(object_mask, dtype=bool)
    if mask.shape != index.shape:
        raise RefinementError(
            f"object mask shape {mask.shape} differs from the image's {index.shape}"
        )
    h, w = index.shape
    occupancy = index.fraction(mask)
    if mask.any():
        dist = distance_transform_edt(~mask)
        cent = np.rint(index.centroids()).astype(np.int64)
        xs = np.clip(cent[:, 0], 0, w - 1)
        ys = np.clip(cent[:, 1], 0, h - 1)
        distance = np.minimum(dist[ys, xs] / max(h, w), 1.0)
    else:
        distance = np.ones(index.n)
    flag = np.ones(index.n)
    return np.stack([occupancy, distance, flag], axis=1).astype(np.float32)


@dataclass(frozen=True)
class ObjectLayout:
    """The objects of an image as the reference features need them.

    Attributes:
        labels: int32 (H, W) connected component of the joint mask per pixel
            (0: table, 1..K: objects).
        boxes: int64 (K + 1, 4) bounding box x0, y0, x1, y1 (inclusive) per
            component, row 0 unused.
        nearest: int32 (H, W) the component of the nearest object pixel to each pixel.
        feats: float32 (N, 3) :func:`object_features` of the mask.
    """

    labels: np.ndarray
    boxes: np.ndarray
    nearest: np.ndarray
    feats: np.ndarray

    @property
    def n_objects(self) -> int:
        return len(self.boxes) - 1


def object_layout(index: SuperpixelIndex, object_mask: np.ndarray) -> ObjectLayout:
    """Components, boxes and nearest-object map of a bool (H, W) joint object mask."""
    import cv2
    from scipy.ndimage import distance_transform_edt

    mask = np.asarray(object_mask, dtype=bool)
    feats = object_features(index, mask)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    boxes = np.zeros((n, 4), dtype=np.int64)
    boxes[:, 0], boxes[:, 1] = stats[:, 0], stats[:, 1]
    boxes[:, 2] = stats[:, 0] + stats[:, 2] - 1
    boxes[:, 3] = stats[:, 1] + stats[:, 3] - 1
    if n > 1:
        _, (iy, ix) = distance_transform_edt(~mask, return_indices=True)
        nearest = labels[iy, ix].astype(np.int32)
    else:
        nearest = np.zeros(mask.shape, dtype=np.int32)
    return ObjectLayout(labels.astype(np.int32), boxes, nearest, feats)


def _box_gap(v: np.ndarray, lo: float, hi: float, scale: float) -> np.ndarray:
    """Signed distance of coordinates ``v`` outside ``[lo, hi]`` (0 inside) / scale, in [-1, 1]."""
    gap = np.where(v < lo, v - lo, np.where(v > hi, v - hi, 0.0))
    return np.clip(gap / scale, -1.0, 1.0)


def reference_features(
    index: SuperpixelIndex, layout: ObjectLayout | None, smoothed: np.ndarray
) -> np.ndarray:
    """Node features in the frame of the reference object: float32 (N, 7), columns 13-19.

    Args:
        index: the superpixels of the image.
        layout: :func:`object_layout` of the joint object mask, or ``None`` (zeros).
        smoothed: float32 (H, W) the coarse region's centre-distance smoothed map;
            its weighted centroid picks the reference object.

    Columns: the signed x and y gaps from each superpixel's centroid to the
    reference object's box, the distance to its nearest pixel (all over
    ``S = max(H, W) / 4``, clipped), the coarse centre's x and y gaps, and the
    box's width and height over ``S`` (clipped to 1).
    """
    out = np.zeros((index.n, REFERENCE_FEATURES), dtype=np.float32)
    weight = float(smoothed.sum())
    if layout is None or layout.n_objects == 0 or weight <= 0:
        return out
    import cv2

    h, w = index.shape
    scale = max(h, w) / 4.0
    col = smoothed.sum(axis=0, dtype=np.float64)
    row = smoothed.sum(axis=1, dtype=np.float64)
    cx = float(col @ np.arange(w) / weight)
    cy = float(row @ np.arange(h) / weight)
    k = int(layout.nearest[min(int(round(cy)), h - 1), min(int(round(cx)), w - 1)])
    x0, y0, x1, y1 = (float(v) for v in layout.boxes[k])
    cent = index.centroids().astype(np.float64)
    out[:, 0] = _box_gap(cent[:, 0], x0, x1, scale)
    out[:, 1] = _box_gap(cent[:, 1], y0, y1, scale)
    ref = (layout.labels == k).astype(np.uint8)
    contours, _ = cv2.findContours(ref, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    edge = np.concatenate([c.reshape(-1, 2) for c in contours]).astype(np.float64)
    dist = np.sqrt(((cent[:, None, :] - edge[None, :, :]) ** 2).sum(-1)).min(axis=1)
    pix = np.rint(cent).astype(np.int64)
    inside = ref[np.clip(pix[:, 1], 0, h - 1), np.clip(pix[:, 0], 0, w - 1)] > 0
    out[:, 2] = np.minimum(np.where(inside, 0.0, dist) / scale, 1.0)
    out[:, 3] = _box_gap(np.array([cx]), x0, x1, scale)[0]
    out[:, 4] = _box_gap(np.array([cy]), y0, y1, scale)[0]
    out[:, 5] = min((x1 - x0 + 1) / scale, 1.0)
    out[:, 6] = min((y1 - y0 + 1) / scale, 1.0)
    return out


def node_features(
    image_feats: np.ndarray,
    coarse_feats: np.ndarray,
    needs_distance: bool,
    object_feats: np.ndarray | None = None,
) -> np.ndarray:
    """Assemble the node features (layout in the module docstring).

    Without ``object_feats`` the result is the (N, 10) layout of the weights
    trained without the object features; with them (N, 10: :func:`object_features`
    then :func:`reference_features`), it is (N, 20).
    """
    image_feats = np.asarray(image_feats, dtype=np.float32)
    coarse_feats = np.asarray(coarse_feats, dtype=np.float32)
    if image_feats.ndim != 2 or image_feats.shape[1] != 5:
        raise RefinementError(f"image features must be (N, 5), got {image_feats.shape}")
    if coarse_feats.shape != (image_feats.shape[0], 4):
        raise RefinementError(
            f"coarse features must be ({image_feats.shape[0]}, 4), got {coarse_feats.shape}"
        )
    flag = np.full((image_feats.shape[0], 1), float(bool(needs_distance)), dtype=np.float32)
    parts = [image_feats[:, :3], coarse_feats, image_feats[:, 3:5], flag]
    if object_feats is not None:
        object_feats = np.asarray(object_feats, dtype=np.float32)
        width = OBJECT_FEATURES + REFERENCE_FEATURES
        if object_feats.shape != (image_feats.shape[0], width):
            raise RefinementError(
                f"object features must be ({image_feats.shape[0]}, {width}), "
                f"got {object_feats.shape}"
            )
        parts.append(object_feats)
    return np.concatenate(parts, axis=1).astype(np.float32)


def pseudo_logits(smoothed_mean: np.ndarray) -> np.ndarray:
    """The coarse region's pseudo-logits l~ per superpixel: float32 (N,).

    ``smoothed_mean`` is the superpixel mean of the centre-distance smoothed
    coarse map; it is clipped to [0.01, 0.99] and passed through the logit.
    """
    p = np.clip(np.asarray(smoothed_mean, dtype=np.float32), *PSEUDO_CLIP)
    return np.log(p / (1.0 - p)).astype(np.float32)


def superpixel_targets(index: SuperpixelIndex, gt_mask: np.ndarray) -> np.ndarray:
    """Training labels: 1.0 for a superpixel lying mostly (> half) inside the ground truth."""
    return (index.fraction(gt_mask) > 0.5).astype(np.float32)
