"""The best part of a score field, and the ellipses fitted to it.

``best_part`` keeps the connected component of ``score >= tau * max`` with the most
score; ``fit_ellipses`` covers it by second-moment ellipses, splitting a part that
one ellipse covers poorly (a ring around an object for "near") into a few;
``tune_scales`` and ``shrink_off`` adjust them against the part and the pixels they
must not cover. Masks are bool (H, W) indexed ``[y, x]``; ellipse centres are
pixels (x, y).
"""

from __future__ import annotations

import numpy as np

from c2fspace.core.errors import ReasoningError
from c2fspace.core.geometry import Ellipse, fit_ellipse, rasterise_ellipses

__all__ = ["best_part", "placeable", "peak_first", "fit_ellipses", "tune_scales", "shrink_off"]


def best_part(score: np.ndarray, tau: float, keep_share: float = 0.15) -> np.ndarray:
    """bool (H, W): the 8-connected components of ``score >= tau * max`` that hold at
    least ``keep_share`` of the score of the strongest one (a region that objects cut
    in pieces keeps its pieces; specks are dropped)."""
    import cv2

    m = float(score.max(initial=0.0))
    keep = score >= tau * m
    n, labels = cv2.connectedComponents(keep.astype(np.uint8), connectivity=8)
    if n <= 2:
        return keep
    sums = np.bincount(labels.ravel(), weights=score.ravel(), minlength=n)
    sums[0] = -1.0
    good = sums >= keep_share * float(sums.max())
    good[0] = False
    return good[labels]


#: discs of a larger radius (px) open by distance transforms (:func:`placeable`); at
#: 640 x 480 the radius is 10 and the kernel's opening is kept
DISTANCE_OPENING_ABOVE = 12


def placeable(part: np.ndarray, radius: float) -> np.ndarray:
    """The part less its slivers: a morphological opening with a disc of ``radius`` px
    (where an object cannot sit, a person would not mark); the part itself if nothing
    would remain."""
    import cv2

    r = int(round(radius))
    if r < 1:
        return part
    if r > DISTANCE_OPENING_ABOVE:
        # a large disc (a photo of several megapixels): the same opening by two distance
        # transforms, linear in pixels where the kernel's cost grows with its area
        inside = cv2.distanceTransform(part.astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
        core = inside > r
        if not core.any():
            return part
        away = cv2.distanceTransform((~core).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
        opened = (away <= r) & part
    else:
        k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
        opened = cv2.morphologyEx(part.astype(np.uint8), cv2.MORPH_OPEN, k).astype(bool)
    return opened if opened.sum() >= 0.2 * part.sum() else part


def peak_first(ellipses: list[Ellipse], score: np.ndarray) -> list[Ellipse]:
    """Order the ellipses best first (score at the centre times area) and put the best
    one's centre on a whole pixel, so that the centre-smoothed region peaks there."""
    h, w = score.shape

    def value(e: Ellipse) -> float:
        x = min(max(int(round(e.cx)), 0), w - 1)
        y = min(max(int(round(e.cy)), 0), h - 1)
        return float(score[y, x]) * e.area

    order = sorted(ellipses, key=value, reverse=True)
    best = order[0]
    cx = float(min(max(round(best.cx), 0), w - 1))
    cy = float(min(max(round(best.cy), 0), h - 1))
    return [Ellipse(cx, cy, best.a, best.b, best.angle), *order[1:]]


def fit_ellipses(
    part: np.ndarray,
    max_ellipses: int = 6,
    min_iou: float = 0.7,
    forbidden: np.ndarray | None = None,
) -> list[Ellipse]:
    """Ellipses covering a bool (H, W) part: one by second moments, split in two along
    the major axis (recursively, within ``max_ellipses``) while the fit's IoU with the
    part is below ``min_iou`` or it covers more than 1% ``forbidden`` pixels (bool
    (H, W) or None), as the fit of a ring around an object does."""
    if not part.any():
        raise ReasoningError("the best part of the score field is empty")
    return _fit(part, max_ellipses, min_iou, forbidden)


def _fit(
    part: np.ndarray, budget: int, min_iou: float, forbidden: np.ndarray | None
) -> list[Ellipse]:
    e = fit_ellipse(part)
    if budget <= 1 or part.sum() < 50:
        return [e]
    r = rasterise_ellipses([e], part.shape)
    inter = float((r & part).sum())
    iou = inter / float((r | part).sum())
    clash = forbidden is not None and float((r & forbidden).sum()) > 0.01 * float(r.sum())
    if iou >= min_iou and not clash:
        return [e]
    halves = _split(part)
    if halves is None:
        return [e]
    a, b = halves
    na = max(1, budget // 2)
    return _fit(a, na, min_iou, forbidden) + _fit(b, budget - na, min_iou, forbidden)


def tune_scales(
    ellipses: list[Ellipse],
    part: np.ndarray,
    forbidden: np.ndarray | None = None,
    factors: tuple[float, ...] = (0.85, 0.9, 0.95, 1.05, 1.1, 1.15, 1.2),
    sweeps: int = 2,
) -> list[Ellipse]:
    """Rescale each ellipse (about its centre) to raise the IoU of their union with the
    bool (H, W) ``part``: moment fits of bands and arcs are a little off, and the
    union of several overlaps. Coordinate ascent over ``factors``, ``sweeps`` times; a
    scale that puts more than 1% of an ellipse on ``forbidden`` pixels (bool (H, W)) is
    not taken."""
    h, w = part.shape
    target = part.astype(bool)
    n_part = int(target.sum())
    if not ellipses or n_part == 0:
        return list(ellipses)
    grow = max(factors)
    masks: list[tuple[tuple[slice, slice], np.ndarray]] = []

    def local(e: Ellipse) -> tuple[tuple[slice, slice], np.ndarray]:
        r = e.a * grow + 2
        x0, x1 = max(int(e.cx - r), 0), min(int(e.cx + r) + 2, w)
        y0, y1 = max(int(e.cy - r), 0), min(int(e.cy + r) + 2, h)
        if x1 <= x0 or y1 <= y0:
            return (slice(0, 0), slice(0, 0)), np.zeros((0, 0), dtype=bool)
        shifted = Ellipse(e.cx - x0, e.cy - y0, e.a, e.b, e.angle)
        return (slice(y0, y1), slice(x0, x1)), rasterise_ellipses([shifted], (y1 - y0, x1 - x0))

    def iou(ms: list[tuple[tuple[slice, slice], np.ndarray]]) -> float:
        u = np.zeros((h, w), dtype=bool)
        for sl, m in ms:
            if m.size:
                u[sl] |= m
        inter = int((u & target).sum())
        return inter / float(int(u.sum()) + n_part - inter)

    out = list(ellipses)
    masks = [local(e) for e in out]
    best = iou(masks)
    for _ in range(sweeps):
        changed = False
        for i, e in enumerate(list(out)):
            for f in factors:
                cand = e.scaled(f)
                lm = local(cand)
                if forbidden is not None and lm[1].size:
                    if float((forbidden[lm[0]] & lm[1]).sum()) > 0.01 * float(lm[1].sum()):
                        continue
                trial = masks[:i] + [lm] + masks[i + 1 :]
                v = iou(trial)
                if v > best + 1e-4:
                    best, out[i], masks, changed = v, cand, trial, True
            e = out[i]
        if not changed:
            break
    return out


def _split(part: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Split a part in two by 2-means on its pixel coordinates (seeded along the major axis)."""
    ys, xs = np.nonzero(part)
    pts = np.stack([xs, ys], axis=1).astype(np.float64)
    mu = pts.mean(axis=0)
    cov = np.cov((pts - mu).T)
    evals, evecs = np.linalg.eigh(cov)
    axis = evecs[:, 1]
    proj = (pts - mu) @ axis
    lab = proj > 0
    for _ in range(10):
        if lab.all() or not lab.any():
            return None
        c0, c1 = pts[~lab].mean(axis=0), pts[lab].mean(axis=0)
        new = np.linalg.norm(pts - c1, axis=1) < np.linalg.norm(pts - c0, axis=1)
        if (new == lab).all():
            break
        lab = new
    if lab.all() or not lab.any():
        return None
    a = np.zeros_like(part)
    b = np.zeros_like(part)
    a[ys[~lab], xs[~lab]] = True
    b[ys[lab], xs[lab]] = True
    return a, b


def shrink_off(
    ellipses: list[Ellipse], forbidden: np.ndarray, shape: tuple[int, int]
) -> list[Ellipse]:
    """Shrink each ellipse (about its centre, at most 4 times by 15%) while more than 1%
    of it lies on forbidden pixels."""
    out = []
    for e in ellipses:
        for _ in range(4):
            r = rasterise_ellipses([e], shape)
            area = float(r.sum())
            if area == 0 or float((r & forbidden).sum()) <= 0.01 * area:
                break
            if e.b * 0.85 < 1.0:
                break
            e = e.scaled(0.85)
        out.append(e)
    return out
