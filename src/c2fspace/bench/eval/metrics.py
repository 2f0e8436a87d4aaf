"""The paper's metrics: success rate and IoU, per category, Total, mean ± std over repeats.

Exact definitions (also in docs/formats.md#metrics):

- **Placement point** of a probability map ``p`` (float32 (H, W), [0, 1]): the
  pixel of maximum probability. Pixels within :data:`TIE_TOLERANCE` of the
  maximum all count as maxima; when there are several (a tie), the point is the
  centroid of that argmax set, so that for a binary map (a mask given as a
  probability) the point *is* the centroid of the predicted mask. The centroid
  is rounded to the nearest pixel. A **constant** map (every pixel equal,
  including all zeros) expresses no preference and has no placement point.
- **Success**: the placement point lies inside the ground-truth mask. A map with
  no placement point is a failure.
- **Mask-centroid success** (secondary, recorded per sample): the centroid of the
  evaluated mask lies inside the ground truth; an empty mask is a failure.
- **Evaluated mask**: the method's own mask when it gives one, otherwise
  :func:`c2fspace.core.masks.otsu_mask` of ``p`` (its edge cases, a constant map
  and NaN, are stated there).
- **IoU**: :func:`c2fspace.core.masks.iou` of the evaluated mask and the ground
  truth (an empty prediction scores 0; two empty masks, never the case in a
  valid benchmark, score 1). Point methods (``kind="points"``) report no IoU.
- **Placement success** (``bench run --score placement``, samples that name a
  moved object by id in ``moved_object``): the moved object's footprint (its
  ``footprint`` outline from the scene file, else its visible mask), rotated by
  the placement's yaw and put with its centroid on the placement point, lies
  wholly inside the ground truth (every pixel; pixels beyond the image are
  outside) and off every other object except those the ground truth stands on
  or in (an object covering at least 30 % of the ground truth: the tray of
  "inside the tray"). The placement is the method's own (``Prediction.placement``)
  or, for a method that gives none, the footprint search of
  :func:`c2fspace.core.placement.place_footprint` on its map and mask. The
  ground truth's own slack for the footprint is recorded beside it
  (``gt_slack_px``, :func:`c2fspace.core.placement.footprint_slack`). A sample
  without a moved object keeps the region success above.
- **Aggregation**: per category, the success rate (%) is the mean success of
  its samples and IoU the mean IoU; **Total** is the mean of the three category
  values (not the mean over samples). A sample whose method failed counts as a
  failure with IoU 0. Repeats give mean and population std (``ddof=0``) of each
  number over repeats.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from c2fspace.bench.data.dataset import CATEGORIES
from c2fspace.core.errors import GeometryError
from c2fspace.core.masks import check_mask, check_probability, iou, otsu_mask
from c2fspace.core.placement import (
    footprint_fit,
    footprint_slack,
    object_footprint,
    obstacle_mask,
    place_footprint,
    placed_footprint,
)
from c2fspace.core.region import Placement, Region
from c2fspace.core.scene import Scene

__all__ = [
    "TIE_TOLERANCE",
    "SampleMetrics",
    "placement_point",
    "point_in_mask",
    "evaluate",
    "evaluate_placement",
    "SLACK_BANDS",
    "placement_by_slack",
    "category_table",
    "mean_std_over_repeats",
]

TIE_TOLERANCE = 1e-6
"""Probabilities within this of the maximum are ties (float maps rarely tie exactly)."""


@dataclass(frozen=True)
class SampleMetrics:
    """The metrics of one prediction.

    Attributes:
        success: the placement point lies inside the ground truth.
        iou: IoU of the evaluated mask and the ground truth; ``None`` for point methods.
        point: the placement point ``(x, y)`` in pixels, or ``None`` for a constant map.
        centroid_success: the evaluated mask's centroid lies inside the ground truth.
        mask_area: pixels in the evaluated mask.
    """

    success: bool
    iou: float | None
    point: tuple[int, int] | None
    centroid_success: bool
    mask_area: int

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["point"] = list(self.point) if self.point is not None else None
        return d


def _as_map(probability: np.ndarray) -> np.ndarray:
    return check_probability(probability, "probability map", unit_interval=False)


def placement_point(probability: np.ndarray) -> tuple[int, int] | None:
    """The placement point ``(x, y)`` of a probability map (H, W), or ``None`` if constant.

    Maxima within :data:`TIE_TOLERANCE` tie; the point is their centroid,
    rounded to the nearest pixel with ``numpy.rint`` (half to even).
    """
    p = _as_map(probability)
    hi, lo = float(p.max()), float(p.min())
    if hi - lo <= TIE_TOLERANCE:
        return None
    ys, xs = np.nonzero(p >= hi - TIE_TOLERANCE)
    if xs.size == 1:
        return int(xs[0]), int(ys[0])
    return int(np.rint(xs.mean())), int(np.rint(ys.mean()))


def point_in_mask(point: tuple[int, int] | None, mask: np.ndarray) -> bool:
    """Whether pixel ``(x, y)`` lies inside a bool (H, W) mask (``None`` or outside: False)."""
    if point is None:
        return False
    x, y = point
    h, w = mask.shape
    return 0 <= x < w and 0 <= y < h and bool(mask[y, x])


def evaluate(
    probability: np.ndarray,
    gt: np.ndarray,
    mask: np.ndarray | None = None,
    kind: str = "region",
) -> SampleMetrics:
    """Score one prediction against its ground truth.

    Args:
        probability: float (H, W) in [0, 1], image pixels.
        gt: bool (H, W), the ground-truth region.
        mask: bool (H, W), the method's own binary region; ``None``: Otsu of ``probability``.
        kind: ``"region"`` or ``"points"`` (points: IoU is ``None``).
    """
    p = _as_map(probability)
    g = check_mask(gt, p.shape, "ground-truth mask")
    m = otsu_mask(p) if mask is None else check_mask(mask, p.shape, "predicted mask")
    point = placement_point(p)
    ys, xs = np.nonzero(m)
    centroid = (int(np.rint(xs.mean())), int(np.rint(ys.mean()))) if xs.size else None
    return SampleMetrics(
        success=point_in_mask(point, g),
        iou=None if kind == "points" else iou(m, g),
        point=point,
        centroid_success=point_in_mask(centroid, g),
        mask_area=int(xs.size),
    )


def evaluate_placement(
    placement: Placement | None,
    scene: Scene,
    moved_id: int,
    gt: np.ndarray,
    probability: np.ndarray | None = None,
    mask: np.ndarray | None = None,
) -> dict[str, Any]:
    """Score where a method puts the moved object (see the module docstring).

    Args:
        placement: the method's placement, or None (then the footprint search runs on
            ``probability`` / ``mask``, float (H, W) and bool (H, W)).
        scene: the sample's scene; ``moved_id`` the moved object's id in it.
        gt: bool (H, W), the ground-truth region.

    Returns:
        ``{"success", "source" ("method" | "harness" | None), "point", "yaw",
        "inside_share" (footprint share inside the ground truth), "on_objects_px",
        "gt_slack_px"}``; ``gt_slack_px`` is the room the ground truth itself leaves
        (:func:`~c2fspace.core.placement.footprint_slack` of the footprint in the ground
        truth off the other objects: 0 when the footprint fits it only touching its
        edge, ``None`` when it fits nowhere).
    """
    g = check_mask(gt, scene.shape, "ground-truth mask")
    moved = scene.object_by_id(moved_id)
    fp = object_footprint(moved)
    gt_obstacles = obstacle_mask(g, scene.objects, moved)
    slack = footprint_slack(fp, g & ~gt_obstacles)
    source = "method" if placement is not None else None
    if placement is None and probability is not None:
        p = check_probability(probability, "probability map")
        m = otsu_mask(p) if mask is None else check_mask(mask, p.shape, "predicted mask")
        placement = place_footprint(
            Region(probability=p, mask=m), fp, obstacles=obstacle_mask(m, scene.objects, moved)
        )
        source = "harness" if placement is not None else None
    if placement is None:
        return {
            "success": False,
            "source": None,
            "point": None,
            "yaw": None,
            "inside_share": 0.0,
            "on_objects_px": None,
            "gt_slack_px": slack,
        }
    inside_share, inside = footprint_fit(fp, placement.point, placement.yaw, g)
    placed = placed_footprint(fp, placement, scene.shape)
    on_objects = int((placed & gt_obstacles).sum())
    return {
        "success": bool(inside and on_objects == 0),
        "source": source,
        "point": [float(placement.point[0]), float(placement.point[1])],
        "yaw": float(placement.yaw),
        "inside_share": float(inside_share),
        "on_objects_px": on_objects,
        "gt_slack_px": slack,
    }


#: Bands of ``gt_slack_px`` (lower bounds, px) in which :func:`placement_by_slack` counts.
SLACK_BANDS: tuple[int, ...] = (0, 2, 4, 8)


def placement_by_slack(
    records: Iterable[Mapping[str, Any]], bands: Sequence[int] = SLACK_BANDS
) -> list[dict[str, Any]]:
    """Placement successes per band of the ground truth's slack (``gt_slack_px``).

    ``records`` are per-sample records of ``--score placement`` runs; those without a
    ``placement`` (no moved object, or a failed sample) are skipped, and a sample whose
    ground truth fits the footprint nowhere goes in a ``"none"`` band. Returns one
    ``{"band" ("0-1 px", ..., "8+ px", "none"), "n", "success"}`` per non-empty band,
    in order.
    """
    edges = sorted(int(b) for b in bands)
    names = [
        f"{lo}-{hi - 1} px" if hi - 1 > lo else f"{lo} px"
        for lo, hi in zip(edges, edges[1:], strict=False)
    ] + [f"{edges[-1]}+ px"]
    counts = {name: [0, 0] for name in [*names, "none"]}
    for rec in records:
        placed = rec.get("placement")
        if not isinstance(placed, Mapping):
            continue
        slack = placed.get("gt_slack_px")
        if slack is None:
            name = "none"
        else:
            k = max((i for i, lo in enumerate(edges) if slack >= lo), default=0)
            name = names[k]
        counts[name][0] += 1
        counts[name][1] += int(bool(placed.get("success")))
    return [{"band": k, "n": n, "success": ok} for k, (n, ok) in counts.items() if n]


def category_table(
    records: Iterable[Mapping[str, Any]], categories: Sequence[str] = CATEGORIES
) -> dict[str, dict[str, Any]]:
    """Aggregate per-sample records of one run into per-category and Total numbers.

    Each record needs ``category``, ``status`` (``"ok"`` or ``"failed"``) and, when
    ok, ``success`` (bool) and ``iou`` (float or None). Failed samples count as
    unsuccessful with IoU 0.

    Returns ``{category: {"n", "failed", "success_rate", "iou"}, ..., "total": {...}}``
    with ``success_rate`` in percent and ``iou`` in [0, 1] (``None`` where no
    sample has an IoU, e.g. point methods, or a category has no samples). Total
    is the mean over the categories that have samples.
    """
    buckets: dict[str, list[Mapping[str, Any]]] = {c: [] for c in categories}
    for r in records:
        buckets.setdefault(r["category"], []).append(r)
    table: dict[str, dict[str, Any]] = {}
    for cat, rs in buckets.items():
        ok = [r for r in rs if r.get("status") == "ok"]
        succ = [r.get("status") == "ok" and bool(r["success"]) for r in rs]
        # a point method has no IoU: then the category has none either
        no_iou = any(r.get("iou") is None for r in ok)
        ious = [0.0 if r.get("status") != "ok" or no_iou else float(r["iou"]) for r in rs]
        table[cat] = {
            "n": len(rs),
            "failed": len(rs) - len(ok),
            "success_rate": 100.0 * float(np.mean(succ)) if rs else None,
            "iou": None if (not rs or no_iou) else float(np.mean(ious)),
        }
    present = [table[c] for c in table if table[c]["n"] > 0]
    sr = [t["success_rate"] for t in present]
    io = [t["iou"] for t in present if t["iou"] is not None]
    table["total"] = {
        "n": sum(t["n"] for t in present),
        "failed": sum(t["failed"] for t in present),
        "success_rate": float(np.mean(sr)) if sr else None,
        "iou": float(np.mean(io)) if io and len(io) == len(present) else None,
    }
    return table


def mean_std_over_repeats(
    tables: Sequence[Mapping[str, Mapping[str, Any]]],
) -> dict[str, dict[str, Any]]:
    """Mean and population std (ddof=0) of every category's numbers over repeats.

    ``tables`` are :func:`category_table` outputs, one per repeat. Returns
    ``{category: {"n", "failed", "success_rate": {"mean", "std"}, "iou": {...}}}``;
    a number that is ``None`` in any repeat is ``None``.
    """
    if not tables:
        raise GeometryError("mean_std_over_repeats needs at least one repeat")
    out: dict[str, dict[str, Any]] = {}
    for cat in tables[0]:
        entry: dict[str, Any] = {
            "n": tables[0][cat]["n"],
            "failed": sum(int(t[cat]["failed"]) for t in tables),
            "repeats": len(tables),
        }
        for key in ("success_rate", "iou"):
            vals = [t[cat][key] for t in tables]
            if any(v is None for v in vals):
                entry[key] = None
            else:
                arr = np.asarray(vals, dtype=np.float64)
                entry[key] = {"mean": float(arr.mean()), "std": float(arr.std(ddof=0))}
        out[cat] = entry
    return out
