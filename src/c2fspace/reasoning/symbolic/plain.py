"""The relations' plain meanings, for chains whose bounded regions do not meet.

The solver's regions are bounded: "left of X" is a band beside X, "near X" a ring
around it, "far from X" a spot at the farthest free place. A chain of clauses
("left of the bowl, above the ring and far from the can") often has no pixel in all
of its bands although every clause holds somewhere together with the others in
its plain meaning: left of X is anywhere left of X's box (x < x0), above X anywhere
above it, near X within twice its near reach, far from X at least half as far from
it as the farthest free pixel, between A and B anywhere in the convex hull of the two. :func:`relaxed_field` scores the pixels where every
plain meaning holds, preferring those inside or near more of the bands; the solver uses it
only when the bands do not meet in the free space.

Pixels are (x, y), origin top-left, y down; fields float32 (H, W) indexed ``[y, x]``.
"""

from __future__ import annotations

import numpy as np

from c2fspace.core.scene import SceneObject
from c2fspace.reasoning.symbolic.grounding import DIRECTIONS, Grounding
from c2fspace.reasoning.symbolic.pixel_maps import distance_to, pixel_grid, table_box
from c2fspace.reasoning.symbolic.query import Clause, Reference

__all__ = [
    "plain_support",
    "relaxed_field",
    "BAND_REACH",
    "BAND_FLOOR",
    "FAR_SHARE",
    "FAR_DIAGONAL",
]

#: plainly far from X: at least this share of the largest distance from X in free space
FAR_SHARE = 0.5
#: ... and its centre at least this share of the table's diagonal away (a third of the
#: table: "far" from an object in the middle is not just beyond its neighbours)
FAR_DIAGONAL = 0.35
#: the preference for pixels near a clause's band decays over this many pixels (at 480 px)
BAND_REACH = 80.0
#: ... down to this share of its score inside the band
BAND_FLOOR = 0.4


def plain_support(g: Grounding, clause: Clause, strict: np.ndarray) -> np.ndarray:
    """float32 (H, W) in [0, 1]: about 1 where ``clause`` holds in its plain meaning.

    ``strict`` is the clause's own field (the solver's band); relations without a
    plainer meaning (inside, distances, the table's parts) keep it, cut at 0.5.
    """
    from c2fspace.reasoning.symbolic import solver as s

    h, w = g.scene.shape
    rel = clause.relation
    hard = (strict >= 0.5).astype(np.float32)
    if clause.distance is not None or any(g.of(r).table for r in clause.anchors):
        return hard
    if rel == "between":
        objs = [o for r in clause.anchors for o in g.of(r).objects]
        if len(objs) < 2:
            return hard
        import cv2

        pts = np.concatenate([np.argwhere(o.mask)[:, ::-1] for o in objs]).astype(np.int32)
        hull = np.zeros((h, w), dtype=np.uint8)
        cv2.fillConvexPoly(hull, cv2.convexHull(pts), 1)
        return np.maximum(hard, hull.astype(np.float32))
    if rel not in DIRECTIONS and rel not in ("near", "far"):
        return hard
    k = s._scale(g)
    xs, ys = pixel_grid((h, w))
    soft = s.EXTENTS.soft * k
    gap = s.EXTENTS.gap * k
    out = np.ones((h, w), dtype=np.float32)
    for ref in clause.anchors:
        per = []
        for o in g.of(ref).objects:
            x0, y0, x1, y1 = o.bbox
            if rel == "left":
                f = s._plateau(xs, -np.inf, x0 - gap, soft) * np.ones_like(ys)
            elif rel == "right":
                f = s._plateau(xs, x1 + gap, np.inf, soft) * np.ones_like(ys)
            elif rel == "above":
                f = s._plateau(ys, -np.inf, y0 - gap, soft) * np.ones_like(xs)
            elif rel == "below":
                f = s._plateau(ys, y1 + gap, np.inf, soft) * np.ones_like(xs)
            elif rel == "near":
                reach = _near_reach(o, g)
                lo = 0.5 * s._size(g.target) + gap if g.target is not None else -np.inf
                f = s._plateau(distance_to(o.mask), lo, max(2.0 * reach, lo + reach), soft)
            else:  # far: at least FAR_SHARE as far as the farthest free pixel, and
                # FAR_DIAGONAL of the table's diagonal from its centre
                d = distance_to(o.mask)
                free = s.allowed_space(g, 0.0)
                dstar = float(d[free].max()) if free.any() else float(d.max())
                f = s._plateau(d, FAR_SHARE * dstar, np.inf, soft)
                cx, cy = o.centroid
                span = FAR_DIAGONAL * _table_diagonal(g)
                f = f * s._plateau(np.hypot(xs - cx, ys - cy), span, np.inf, soft)
            per.append(f.astype(np.float32))
        if not per:
            continue
        f = per[0]
        for p in per[1:]:
            f = f * p if ref.plural else np.maximum(f, p)
        out *= f
    return out


def _table_diagonal(g: Grounding) -> float:
    """The diagonal of the table's box (the workspace's, else the image's), pixels."""
    _, _, w, h = table_box(g.scene.shape, g.scene.workspace)
    return float(np.hypot(w, h))


def _near_reach(o: SceneObject, g: Grounding) -> float:
    """The solver's near reach of ``o``, pixels: plainly near is within twice it."""
    from c2fspace.reasoning.symbolic import solver as s

    ex, k = s.EXTENTS, s._scale(g)
    return float(s._clip(ex.near[0] * s._size(o), ex.near[1] * k, ex.near[2] * k))


def _far_within_the_rest(
    g: Grounding, supports: list[np.ndarray], allowed: np.ndarray
) -> np.ndarray | None:
    """The plain meanings again, with "far from X" as far as the other clauses allow:
    at least ``FAR_SHARE`` of the largest distance from X among the free pixels where
    every other clause holds plainly ("on the right side of the table, away from the
    block" when the block is on the right too: the part of the right side farthest
    from it), and never within twice X's near reach, where X is plainly near.
    float32 (H, W) in [0, 1], or None (no far clause, or still nowhere)."""
    from c2fspace.reasoning.symbolic import solver as s

    clauses = list(g.query.clauses)
    far = [i for i, c in enumerate(clauses) if c.relation == "far" and c.distance is None]
    if not far or len(far) == len(clauses):
        return None
    rest = np.ones(supports[0].shape, dtype=np.float32)
    for i, support in enumerate(supports):
        if i not in far:
            rest *= support
    room = allowed & (rest >= 0.5)
    if not room.any():
        return None
    soft = s.EXTENTS.soft * s._scale(g)
    span = FAR_DIAGONAL * _table_diagonal(g)
    out = rest
    for i in far:
        for ref in clauses[i].anchors:
            objs = g.of(ref).objects
            if not objs:
                continue
            d = _distance_from(g, ref)
            dstar = float(d[room].max())
            # never nearer than plainly near is far (twice the near reach): "near the tray
            # and far from the tray" stays a contradiction
            floor = max(2.0 * _near_reach(o, g) for o in objs)
            lo = max(FAR_SHARE * dstar, floor)
            out = out * s._plateau(d, lo, np.inf, soft).astype(np.float32)
            # and a third of the table from X's centre wherever the rest allows it: only
            # the share of the largest distance is relaxed, not the table's measure
            cd = _centre_distance_from(g, ref)
            if (room & (cd >= span)).any():
                out = out * s._plateau(cd, span, np.inf, soft).astype(np.float32)
    if float((out * allowed).max(initial=0.0)) < 0.5:
        return None
    return out


def _distance_from(g: Grounding, ref: Reference) -> np.ndarray:
    """float32 (H, W): each pixel's distance to the objects ``ref`` names (to the nearest
    of them for a plural, "far from the blocks"; to the farthest for an ambiguous one,
    which may be any of them). ``ref`` must name at least one object."""
    masks = [distance_to(o.mask) for o in g.of(ref).objects]
    return np.minimum.reduce(masks) if ref.plural else np.maximum.reduce(masks)


def _centre_distance_from(g: Grounding, ref: Reference) -> np.ndarray:
    """float32 (H, W): each pixel's distance to the centres of the objects ``ref`` names,
    nearest for a plural and farthest for an ambiguous one, as :func:`_distance_from`."""
    xs, ys = pixel_grid(g.scene.shape)
    ds = [
        np.hypot(xs - cx, ys - cy).astype(np.float32)
        for cx, cy in (o.centroid for o in g.of(ref).objects)
    ]
    return np.minimum.reduce(ds) if ref.plural else np.maximum.reduce(ds)


def _farther(g: Grounding, clause: Clause, room: np.ndarray) -> np.ndarray | None:
    """float32 (H, W) in [0, 1] for a plain "far from X" clause: the distance from its
    anchors (:func:`_distance_from`, the nearest anchor) over its largest value in
    ``room`` (bool (H, W)), capped at 1; None for any other clause or an empty room."""
    if clause.relation != "far" or clause.distance is not None or not room.any():
        return None
    ds = [_distance_from(g, r) for r in clause.anchors if g.of(r).objects]
    if not ds:
        return None
    d = np.minimum.reduce(ds)
    top = float(d[room].max())
    if top <= 0.0:
        return None
    return np.minimum(d / top, 1.0).astype(np.float32)


def relaxed_field(g: Grounding, fields: list[np.ndarray]) -> np.ndarray | None:
    """float32 (H, W): where every clause holds in its plain meaning, the product of the
    closeness to each clause's band, BAND_FLOOR + (1 - BAND_FLOOR) exp(-distance /
    BAND_REACH), normalised to max 1
    over free space; None when no free pixel has every plain meaning (the chain is a
    contradiction even read plainly)."""

    from c2fspace.reasoning.symbolic import solver as s

    allowed = s.allowed_space(g, 0.0)
    reach = BAND_REACH * s._scale(g)
    supports = [plain_support(g, c, f) for c, f in zip(g.query.clauses, fields, strict=True)]
    plain = np.prod(supports, axis=0, dtype=np.float32)
    if float((plain * allowed).max(initial=0.0)) < 0.5:
        plain = _far_within_the_rest(g, supports, allowed)
        if plain is None:
            return None
    room = allowed & (plain >= 0.5)
    near = np.ones(fields[0].shape, dtype=np.float32)
    farthers = []
    for c, f in zip(g.query.clauses, fields, strict=True):
        farther = _farther(g, c, room)
        if farther is not None:
            farthers.append(farther)
            continue
        band = f >= 0.5
        if band.any():
            near *= BAND_FLOOR + (1.0 - BAND_FLOOR) * np.exp(-distance_to(band) / reach)
    for farther in farthers:
        # far's band is one spot, maybe across the table from the rest: among the pixels
        # where the chain holds plainly, the farther the better
        near *= BAND_FLOOR + (1.0 - BAND_FLOOR) * farther
    out = plain * near
    m = float((out * allowed).max(initial=0.0))
    if m <= 0.0:
        return None
    return np.minimum(out / m, 1.0).astype(np.float32)
