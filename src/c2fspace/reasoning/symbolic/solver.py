"""Query → score field over free space → ellipses fitted to its best part.

Every clause becomes a float32 (H, W) field in [0, 1] over image pixels
(indexed ``[y, x]``; points are (x, y), y down); the clauses of a query multiply
(a conjunction). The field is restricted to where the object may go: free table
space, or a container's interior for "inside". The best part is the connected
component of ``field >= tau * max`` with the most score; ellipses are fitted to
it by second moments, splitting a part that one ellipse covers poorly (a ring
around an object for "near") into a few.

Sizes scale with the scene: ``unit`` is the median object diameter, so that
"left of X" is a band beside X at a gap proportional to X's size, "near" a ring
around X, "far" the free space farthest from X but bounded. Distances in a
query ("at twice the distance between A and B") are between object centres in
pixels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from c2fspace.core.errors import ContradictionError, ReasoningError
from c2fspace.core.geometry import Ellipse, elliptical_radius
from c2fspace.core.scene import SceneObject
from c2fspace.reasoning.symbolic.ellipses import (
    best_part,
    fit_ellipses,
    peak_first,
    placeable,
    shrink_off,
    tune_scales,
)
from c2fspace.reasoning.symbolic.fields import (
    _clip,
    _plateau,
)
from c2fspace.reasoning.symbolic.grounding import (
    DIRECTIONS,
    Grounding,
    centre,
    ground_query,
    scene_unit,
)
from c2fspace.reasoning.symbolic.pixel_maps import (
    distance_inside,
    distance_to,
    pixel_grid,
    table_box,
    union_of,
)
from c2fspace.reasoning.symbolic.query import Clause
from c2fspace.reasoning.symbolic.resolve import container_interior, interior_part

__all__ = [
    "Grounding",
    "ground_query",
    "scene_unit",
    "DIRECTIONS",
    "SolverConfig",
    "solve",
    "best_region",
    "score_field",
    "check_intersection",
    "CLAUSE_SUPPORT",
    "fit_ellipses",
]


@dataclass(frozen=True)
class Extents:
    """Sizes of the regions the words mean, in pixels of a 480 px tall (640 x 480) table
    image; they scale with the shorter image side. They follow the region definitions
    of ``docs/benchmark.md`` (a person's reading of the words, written down). For an
    object X: bounding box of width w, height h, size s = max(w, h).

    Attributes:
        gap: clearance between an object and a region beside it.
        depth: (lo, hi) the band beside X reaches clip(s, lo, hi) beyond the gap.
        pad: (lo, hi) the band is wider than X by clip(h / 4, lo, hi) on each side.
        near: (factor, lo, hi) "near" reaches clip(factor s, lo, hi) from X's mask.
        far: depth of "far", back from d*, the largest distance to X of a free pixel
            at least ``far_inset`` inside the border (p*); ``far_radius``: the spot's
            radius around p*.
        outside: (factor, lo, hi) width of the ring just outside a container.
        along: (factor, lo, hi) length of the strip past B, clip(factor |AB|, lo, hi).
        along_half: (factor, lo, hi) its half width, clip(factor s_B, lo, hi).
        target: (factor, lo, hi) radius of the spot at a distance: clip(factor d, lo, hi).
        between: half length of the "between" ellipse, fraction of |AB|.
        between_half: (lo, hi) its half width, clip(half length / 2, lo, hi).
        clearance: free space is at least this far from objects and the image border.
        room: parts of a region narrower than twice this are slivers no object fits in.
        soft: edge width of the hard regions; ``tail`` and ``tail_weight`` give each
            region a faint wide fall-off so that clauses that do not meet still have a
            best compromise.
    """

    gap: float = 6.0
    depth: tuple[float, float] = (50.0, 140.0)
    pad: tuple[float, float] = (8.0, 30.0)
    near: tuple[float, float, float] = (0.6, 35.0, 80.0)
    far: float = 90.0
    far_radius: float = 80.0
    far_inset: float = 30.0
    outside: tuple[float, float, float] = (0.3, 30.0, 60.0)
    along: tuple[float, float, float] = (0.8, 60.0, 150.0)
    along_half: tuple[float, float, float] = (0.4, 20.0, 40.0)
    target: tuple[float, float, float] = (0.2, 22.0, 45.0)
    between: float = 0.3
    between_half: tuple[float, float] = (15.0, 40.0)
    clearance: float = 4.0
    room: float = 10.0
    soft: float = 1.0
    tail: float = 40.0
    tail_weight: float = 0.02


EXTENTS = Extents()


@dataclass(frozen=True)
class SolverConfig:
    """Knobs of one proposal round.

    Attributes:
        tau: the best part is ``field >= tau * max(field)``; higher shrinks the region
            toward its best-scoring part.
        margin: extra clearance from objects, pixels (at 480 px image height).
        max_ellipses: ellipses fitted to the best part at most.
        min_iou: a part one ellipse fits with lower IoU is split.
    """

    tau: float = 0.5
    margin: float = 0.0
    max_ellipses: int = 8
    min_iou: float = 0.6

    def __post_init__(self) -> None:
        if not 0.0 < self.tau < 1.0:
            raise ReasoningError(f"tau must lie in (0, 1), got {self.tau}")
        if self.margin < 0 or self.max_ellipses < 1:
            raise ReasoningError("margin must be >= 0 and max_ellipses >= 1")


@dataclass(eq=False)
class Solution:
    """One proposal: the ellipses, and the field and part they came from."""

    ellipses: list[Ellipse]
    field: np.ndarray
    part: np.ndarray
    allowed: np.ndarray
    notes: list[str] = field(default_factory=list)


def solve(
    g: Grounding, config: SolverConfig | None = None, avoid: np.ndarray | None = None
) -> Solution:
    """Turn a grounded query into ellipses.

    Args:
        g: the grounded query.
        config: this round's knobs.
        avoid: bool (H, W) pixels to keep out of (e.g. where the last proposal overlapped
            an object), or None.
    """
    cfg = config or SolverConfig()
    h, w = g.scene.shape
    s, part, allowed, notes = best_region(g, cfg, avoid)
    # ellipses may spill into the clearance, not onto objects
    blocked = ~allowed_space(g, -EXTENTS.clearance)
    for c in g.query.clauses:  # a container's own walls may be overlapped, not beyond
        if c.relation == "inside":
            holder = np.zeros((h, w), dtype=bool)
            for ref in c.anchors:
                for o in g.of(ref).objects:
                    blocked &= ~o.mask
                    holder |= o.mask | container_interior(o)
            if holder.any():
                blocked |= ~holder
    if avoid is not None:
        blocked |= avoid
    ellipses = fit_ellipses(part, cfg.max_ellipses, cfg.min_iou, blocked)
    ellipses = shrink_off(ellipses, blocked, (h, w))
    ellipses = peak_first(tune_scales(ellipses, part, blocked), s)
    return Solution(ellipses, s, part, allowed, notes)


def best_region(
    g: Grounding, config: SolverConfig | None = None, avoid: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """The query's field on the space the object may use, and its best part.

    Returns:
        ``(score, part, allowed, notes)``: float32 (H, W) the field times the allowed
        space (the field alone when no allowed pixel scores), bool (H, W) its best
        part (``score >= tau * max``, slivers removed), bool (H, W) the allowed
        space (:func:`allowed_space` at ``config.margin``, less ``avoid``), and a
        line for each fallback taken.

    Raises:
        ReasoningError: no pixel of the image satisfies the query.
    """
    cfg = config or SolverConfig()
    h, w = g.scene.shape
    fld = score_field(g)
    allowed = allowed_space(g, cfg.margin)
    if avoid is not None:
        allowed &= ~avoid
    notes: list[str] = []
    s = fld * allowed
    if float(s.max(initial=0.0)) <= 1e-6:
        notes.append("no free space satisfies the query; the best part ignores the clearance")
        s = fld * allowed_space(g, 0.0)
        if float(s.max(initial=0.0)) <= 1e-6:
            s = fld.copy()
            notes.append("the region overlaps objects: nothing else satisfies the query")
    if float(s.max(initial=0.0)) <= 1e-6:
        raise ReasoningError(
            f"no part of the {w}x{h} image satisfies {g.query.describe()!r}; "
            "the relation may point outside the image"
        )
    part = placeable(best_part(s, cfg.tau), EXTENTS.room * _scale(g))
    return s, part, allowed, notes


# ----------------------------------------------------------------------------- fields


#: a clause "holds" at a pixel where its field is at least this (the fields' soft
#: edges fall to 0.5 at a band's edge; 0.05 is far out in their tails)
CLAUSE_SUPPORT = 0.05


def score_field(g: Grounding) -> np.ndarray:
    """The query's score, float32 (H, W) in [0, 1] (1 = best), before free-space masking.

    Raises:
        ContradictionError: the query has several clauses, each holds somewhere, but no
            pixel satisfies all of them (their supports, field >= ``CLAUSE_SUPPORT``,
            do not meet); the message names two clauses that cannot hold together.
    """
    h, w = g.scene.shape
    out = np.ones((h, w), dtype=np.float32)
    fields = [clause_field(g, clause) for clause in g.query.clauses]
    for f in fields:
        out *= f
    if len(fields) > 1:
        if float((out * allowed_space(g, 0.0)).max(initial=0.0)) < 0.5:
            # the bands do not meet in free space: read the chain in plain meanings
            from c2fspace.reasoning.symbolic.plain import relaxed_field

            relaxed = relaxed_field(g, fields)
            if relaxed is not None:
                return relaxed
        check_intersection(g, fields)
    m = float(out.max(initial=0.0))
    return out / m if m > 0 else out


def clauses_meet(g: Grounding) -> bool:
    """Whether the clauses of ``g`` hold together somewhere (see :func:`check_intersection`)."""
    try:
        check_intersection(g, [clause_field(g, c) for c in g.query.clauses])
    except ContradictionError:
        return False
    return True


def check_intersection(g: Grounding, fields: list[np.ndarray]) -> None:
    """Raise :class:`ContradictionError` when the clauses' supports (bool (H, W),
    ``field >= CLAUSE_SUPPORT``) have no common pixel although each has some."""
    supports = [f >= CLAUSE_SUPPORT for f in fields]
    if not all(s.any() for s in supports):
        return  # a clause that holds nowhere: solve() reports it
    common = np.logical_and.reduce(supports)
    if common.any():
        return
    clauses = g.query.clauses
    names = [c.text or c.relation for c in clauses]
    pair: tuple[str, ...] = tuple(names)
    for i in range(len(supports)):
        for j in range(i + 1, len(supports)):
            if not (supports[i] & supports[j]).any():
                pair = (names[i], names[j])
                break
        else:
            continue
        break
    quoted = " and ".join(repr(n) for n in pair)
    raise ContradictionError(
        f"the clauses {quoted} cannot hold together: no place on the table satisfies "
        f"{'both' if len(pair) == 2 else 'all of them'} (understood: {g.query.describe()}); "
        "drop or change one of them",
        clauses=pair,
    )


def clause_field(g: Grounding, clause: Clause) -> np.ndarray:
    """One clause's field, float32 (H, W) in [0, 1]."""
    h, w = g.scene.shape
    rel = clause.relation
    if rel == "between":
        return _between_field(g, clause)
    if rel == "along":
        toward, origin = (g.of(r) for r in clause.anchors)
        pt, po = centre(toward, g.scene), centre(origin, g.scene)
        v = np.array([pt[0] - po[0], pt[1] - po[1]], dtype=np.float64)
        n = float(np.linalg.norm(v))
        if n < 1e-6:
            raise ReasoningError(
                "'along': the two objects share a centre, so there is no direction"
            )
        u = (v[0] / n, v[1] / n)
        dist = g.distance_px(clause)
        k = _scale(g)
        if dist is not None:  # offset along the line: from the object it points past
            return _blob(pt[0] + dist * u[0], pt[1] + dist * u[1], dist, g)
        ex = EXTENTS
        length = _clip(ex.along[0] * n, ex.along[1] * k, ex.along[2] * k)
        fields = []
        for o in toward.objects:
            ys_o, xs_o = np.nonzero(o.mask)
            ox, oy = o.centroid
            e = float(((xs_o - ox) * u[0] + (ys_o - oy) * u[1]).max()) + ex.gap * k
            start = (ox + e * u[0], oy + e * u[1])
            half = _clip(ex.along_half[0] * _size(o), ex.along_half[1] * k, ex.along_half[2] * k)
            fields.append(_strip(start, u, length, half, g))
        return union_of(fields, (h, w))
    if rel == "far" and not any(g.of(r).table for r in clause.anchors):
        # far from all of them at once: the spot farthest from their union
        return _far_field([o for r in clause.anchors for o in g.of(r).objects], g)
    out = np.ones((h, w), dtype=np.float32)
    for ref in clause.anchors:
        r = g.of(ref)
        if r.table:
            out *= _table_field(rel, (h, w), g.scene.workspace)
            continue
        per_obj = [_relation_field(rel, o, g, clause) for o in r.objects]
        if ref.plural:  # "left of the blocks": of all of them
            f = np.ones((h, w), dtype=np.float32)
            for p in per_obj:
                f *= p
        else:  # an ambiguous anchor: any of them
            f = union_of(per_obj, (h, w))
        out *= f
    return out


def _relation_field(rel: str, obj: SceneObject, g: Grounding, clause: Clause) -> np.ndarray:
    ex, k = EXTENTS, _scale(g)
    if rel in DIRECTIONS:
        return _directional(obj, rel, g.distance_px(clause), g, _corner_sides(g, clause, rel))
    if rel == "near" and clause.distance is not None:
        # "as far from X as A is from B": the ring at that distance from X's centre,
        # as wide as the spot at a distance
        dist = g.distance_px(clause)
        assert dist is not None
        xs, ys = pixel_grid(g.scene.shape)
        ox, oy = obj.centroid
        half = _clip(ex.target[0] * dist, ex.target[1] * k, ex.target[2] * k)
        return _region(np.hypot(xs - ox, ys - oy), dist - half, dist + half, g)
    if rel == "near":
        d = distance_to(obj.mask)
        reach = _clip(ex.near[0] * _size(obj), ex.near[1] * k, ex.near[2] * k)
        # the pixels the moved object's footprint may cover, whether or not it is known:
        # the placement (core.placement) keeps the whole footprint inside, so off X
        return _region(d, -np.inf, reach, g)
    if rel == "far":
        return _far_field([obj], g)
    if rel == "inside":  # "in the top left corner of the tray": that part of it
        return _region(_signed_distance(interior_part(obj, clause.part)), -np.inf, 0.0, g)
    if rel == "outside":
        hull = container_interior(obj) | obj.mask
        width = _clip(ex.outside[0] * _size(obj), ex.outside[1] * k, ex.outside[2] * k)
        return _region(_signed_distance(hull), ex.gap * k, ex.gap * k + width, g)
    raise ReasoningError(f"the solver has no field for relation {rel!r}")


def _region(x: np.ndarray, lo: float, hi: float, g: Grounding) -> np.ndarray:
    """float32 (H, W): ~1 where ``lo <= x <= hi`` (sharp edges), plus a faint wide tail."""
    ex, k = EXTENTS, _scale(g)
    hard = _plateau(x, lo, hi, ex.soft * k)
    tail = _plateau(x, lo, hi, ex.tail * k)
    return ((1.0 - ex.tail_weight) * hard + ex.tail_weight * tail).astype(np.float32)


def _far_field(objs: list[SceneObject], g: Grounding) -> np.ndarray:
    """The spot farthest from the objects: p*, the free pixel (``far_inset`` px inside the
    border) with the largest distance d* to their masks; a disc of ``far_radius`` px
    around p*, limited to pixels at least d* - ``far`` px from them."""
    ex, k = EXTENTS, _scale(g)
    h, w = g.scene.shape
    union = np.zeros((h, w), dtype=bool)
    for o in objs:
        union |= o.mask
    d = distance_to(union)
    free = g.scene.free_space_mask(margin=int(round(ex.clearance * k)))
    inset = int(round(ex.far_inset * k))
    inner = np.zeros((h, w), dtype=bool)
    if h > 2 * inset and w > 2 * inset:
        inner[inset : h - inset, inset : w - inset] = True
    cand = free & inner
    if g.scene.workspace is not None:  # "far" stays on the table (all of it if too small)
        table = g.scene.workspace_mask(inset)
        cand &= table if table.any() else g.scene.workspace
    if not cand.any():
        cand = free if free.any() else np.ones((h, w), dtype=bool)
    dd = np.where(cand, d, -1.0)
    y, x = np.unravel_index(int(np.argmax(dd)), dd.shape)
    dstar = float(d[y, x])
    xs, ys = pixel_grid((h, w))
    disc = _region(np.hypot(xs - x, ys - y), -np.inf, ex.far_radius * k, g)
    return disc * _region(d, dstar - ex.far * k, np.inf, g)


def _corner_sides(g: Grounding, clause: Clause, rel: str) -> tuple[str, ...]:
    """The perpendicular sides named for the same object elsewhere in the query: "left of
    X and above X" (or "the upper left of X") is X's upper-left corner, so the left band
    reaches up and the upper band reaches left."""
    if clause.distance is not None:
        return ()
    horizontal = rel in ("left", "right")
    out = []
    for other in g.query.clauses:
        if other is clause or other.distance is not None or other.relation not in DIRECTIONS:
            continue
        if (other.relation in ("left", "right")) == horizontal:
            continue
        if set(other.anchors) == set(clause.anchors):
            out.append(other.relation)
    return tuple(out)


def _directional(
    obj: SceneObject,
    rel: str,
    dist: float | None,
    g: Grounding,
    corner: tuple[str, ...] = (),
) -> np.ndarray:
    """The band beside ``obj`` on side ``rel``: from its bounding box edge plus the gap,
    clip(s, 50, 140) px deep, as wide as the box plus clip(h / 4, 8, 30) px each side
    (at 480 px image height); or, given ``dist``, a spot ``dist`` px from its centre.
    ``corner`` lists perpendicular sides the band also reaches past the box, as deep."""
    h, w = g.scene.shape
    ex, k = EXTENTS, _scale(g)
    u = DIRECTIONS[rel]
    cx, cy = obj.centroid
    if dist is not None:
        return _blob(cx + dist * u[0], cy + dist * u[1], dist, g)
    x0, y0, x1, y1 = obj.bbox
    bw, bh = x1 - x0 + 1, y1 - y0 + 1
    depth = _clip(max(bw, bh), ex.depth[0] * k, ex.depth[1] * k)
    gap = ex.gap * k
    reach = gap + depth
    xs, ys = pixel_grid((h, w))
    if rel in ("left", "right"):
        pad = _clip(bh / 4.0, ex.pad[0] * k, ex.pad[1] * k)
        lo = y0 - (reach if "above" in corner else pad)
        hi = y1 + (reach if "below" in corner else pad)
        across = _region(ys, lo, hi, g)
        if rel == "left":
            along = _region(xs, x0 - reach, x0 - gap, g)
        else:
            along = _region(xs, x1 + gap, x1 + reach, g)
    else:
        pad = _clip(bw / 4.0, ex.pad[0] * k, ex.pad[1] * k)
        lo = x0 - (reach if "left" in corner else pad)
        hi = x1 + (reach if "right" in corner else pad)
        across = _region(xs, lo, hi, g)
        if rel == "above":
            along = _region(ys, y0 - reach, y0 - gap, g)
        else:
            along = _region(ys, y1 + gap, y1 + reach, g)
    return along * across


def _strip(
    start: tuple[float, float], u: tuple[float, float], length: float, half: float, g: Grounding
) -> np.ndarray:
    """A strip from ``start`` (x, y) along unit vector ``u``, ``length`` long, ``half`` wide."""
    h, w = g.scene.shape
    xs, ys = pixel_grid((h, w))
    t = (xs - start[0]) * u[0] + (ys - start[1]) * u[1]
    p = -(xs - start[0]) * u[1] + (ys - start[1]) * u[0]
    return _region(t, 0.0, length, g) * _region(p, -half, half, g)


def _between_field(g: Grounding, clause: Clause) -> np.ndarray:
    """An ellipse at the midpoint of the two centres, along the line joining them; for
    three or more objects, the middle of them all (:func:`_middle_field`)."""
    h, w = g.scene.shape
    objs: list[SceneObject] = []
    for ref in clause.anchors:
        objs += list(g.of(ref).objects)
    edge = table_edge_gap(g, clause)
    if edge is not None:  # "between the plate and the right edge of the table"
        (ax, ay), (bx, by) = edge
    elif len(objs) < 2:
        raise ReasoningError(f"'between' needs two objects, the scene has {len(objs)} for it")
    elif len(objs) > 2:  # "between A, B and C", "among the three balls"
        return _middle_field(objs, g)
    else:
        (ax, ay), (bx, by) = objs[0].centroid, objs[1].centroid
    n = math.hypot(bx - ax, by - ay)
    if n < 1e-6:
        raise ReasoningError(
            f"'between': {objs[0].describe()} touches the table's edge, there is no gap"
            if edge is not None
            else "'between': the two objects share a centre"
        )
    ex, k = EXTENTS, _scale(g)
    half_len = ex.between * n
    half_w = _clip(half_len / 2.0, ex.between_half[0] * k, ex.between_half[1] * k)
    e = Ellipse.normalised(
        (ax + bx) / 2, (ay + by) / 2, half_len, half_w, math.degrees(math.atan2(by - ay, bx - ax))
    )
    r = elliptical_radius(e, (h, w))
    # r = 1 on the boundary; in pixels near it, (r - 1) * half_w is about the distance
    return _region((r - 1.0) * half_w, -np.inf, 0.0, g)


def table_edge_gap(
    g: Grounding, clause: Clause
) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """For "between X and the right edge of the table" (one object and the table): the
    gap's two ends in image pixels (x, y), X's outline where it faces the edge and the
    point of the edge straight across from X's centre; None when no anchor is the table.

    The edge is the table box's side (the workspace's bounding box, else the image's)
    named by the table reference's selector ("left", "right", "top", "bottom"); with no
    side said ("the edge of the table") the side nearest X.

    Raises:
        ReasoningError: the table is not paired with exactly one object.
    """
    tables = [r for r in clause.anchors if g.of(r).table]
    if not tables:
        return None
    objs = [o for r in clause.anchors for o in g.of(r).objects]
    if len(tables) != 1 or len(objs) != 1:
        raise ReasoningError(
            "'between' with the table's edge needs exactly one object on the other side "
            f"(got {len(objs)})"
        )
    x0, y0, tw, th = table_box(g.scene.shape, g.scene.workspace)
    x1, y1 = x0 + tw - 1.0, y0 + th - 1.0
    obj = objs[0]
    ox, oy = obj.centroid
    bx0, by0, bx1, by1 = obj.bbox
    sides = [s.key for s in tables[0].selectors if s.key in ("left", "right", "top", "bottom")]
    gaps = {"left": bx0 - x0, "right": x1 - bx1, "top": by0 - y0, "bottom": y1 - by1}
    side = sides[0] if sides else min(gaps, key=lambda k: gaps[k])
    ends = {
        "left": ((bx0, oy), (x0, oy)),
        "right": ((bx1, oy), (x1, oy)),
        "top": ((ox, by0), (ox, y0)),
        "bottom": ((ox, by1), (ox, y1)),
    }
    (ax, ay), (ex_, ey) = ends[side]
    return (float(ax), float(ay)), (float(ex_), float(ey))


def _middle_field(objs: list[SceneObject], g: Grounding) -> np.ndarray:
    """In the middle of three or more objects: a disc around p*, the point of their
    hull (the convex hull of their centres, widened by ``between_half[0]`` px so that
    objects in a row still have one) that best trades room for closeness to the
    middle: the largest d(p) - |p - c| / 2, where c is the mean of their centres and
    d(p) the distance to the nearest object of the scene other than the one being
    moved (a container's inside is room), capped at ``between_half[1]`` px. Objects in
    a triangle give about c; objects in a row, the gap next to the middle one; an
    object lying at c, the free space beside it. The radius is clip(0.6 d(p*),
    ``between_half``), as wide as the two-object ellipse."""
    import cv2

    ex, k = EXTENTS, _scale(g)
    h, w = g.scene.shape
    centres = np.array([o.centroid for o in objs], dtype=np.float32)
    hull = np.zeros((h, w), dtype=np.uint8)
    outline = cv2.convexHull(centres.reshape(-1, 1, 2))
    cv2.fillConvexPoly(hull, np.rint(outline).astype(np.int32), 1)
    r = max(1, int(round(ex.between_half[0] * k)))
    hull = cv2.dilate(hull, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1,) * 2))
    occupied = np.zeros((h, w), dtype=bool)
    for o in g.scene.objects:
        if o is g.target:  # the object being moved leaves its place (allowed_space)
            continue
        # a tray's or a bowl's inside is room to put things in, its rim is not
        occupied |= o.mask & ~container_interior(o) if o.is_container else o.mask
    room = distance_to(occupied)
    cx, cy = (float(v) for v in centres.mean(axis=0))
    xs, ys = pixel_grid((h, w))
    score = np.minimum(room, ex.between_half[1] * k) - 0.5 * np.hypot(xs - cx, ys - cy)
    py, px = np.unravel_index(int(np.argmax(np.where(hull > 0, score, -np.inf))), score.shape)
    radius = _clip(0.6 * float(room[py, px]), ex.between_half[0] * k, ex.between_half[1] * k)
    return _region(np.hypot(xs - float(px), ys - float(py)), -np.inf, radius, g)


def _table_field(
    rel: str, shape: tuple[int, int], workspace: np.ndarray | None = None
) -> np.ndarray:
    """A part of the table: its left / right / top / bottom third, its middle, or
    (``outside``: "at the edge of the table") the band along its border; of the
    workspace's bounding box when the scene has one (the table inside a floor border),
    else of the image."""
    xs, ys = pixel_grid(shape)
    x0, y0, w, h = table_box(shape, workspace)
    xs, ys = xs - x0, ys - y0
    if rel == "left":
        return np.exp(-0.5 * ((xs - w / 6) / (w / 8)) ** 2 - 0.5 * ((ys - h / 2) / (h / 3)) ** 2)
    if rel == "right":
        return np.exp(
            -0.5 * ((xs - 5 * w / 6) / (w / 8)) ** 2 - 0.5 * ((ys - h / 2) / (h / 3)) ** 2
        )
    if rel == "above":
        return np.exp(-0.5 * ((ys - h / 6) / (h / 8)) ** 2 - 0.5 * ((xs - w / 2) / (w / 3)) ** 2)
    if rel == "below":
        return np.exp(
            -0.5 * ((ys - 5 * h / 6) / (h / 8)) ** 2 - 0.5 * ((xs - w / 2) / (w / 3)) ** 2
        )
    if rel in ("inside", "near"):
        return np.exp(-0.5 * ((xs - w / 2) / (w / 5)) ** 2 - 0.5 * ((ys - h / 2) / (h / 5)) ** 2)
    if rel == "outside":
        # 1 at the border, falling off over an eighth of the shorter side
        border = np.minimum(np.minimum(xs, w - 1 - xs), np.minimum(ys, h - 1 - ys))
        return np.exp(-0.5 * (np.maximum(border, 0.0) / (min(w, h) / 8)) ** 2)
    raise ReasoningError(f"'{rel}' the table is not a place on the table; name an object instead")


def _blob(x: float, y: float, dist: float, g: Grounding) -> np.ndarray:
    """The spot at a distance: a disc around (x, y) of radius clip(0.2 dist, 22, 45) px."""
    ex, k = EXTENTS, _scale(g)
    xs, ys = pixel_grid(g.scene.shape)
    radius = _clip(ex.target[0] * dist, ex.target[1] * k, ex.target[2] * k)
    return _region(np.hypot(xs - x, ys - y), -np.inf, radius, g)


def _scale(g: Grounding) -> float:
    """Pixels per pixel of a 480 px tall image (the extents' frame)."""
    return min(g.scene.shape) / 480.0


def _size(o: SceneObject) -> float:
    """s = max(w, h) of the object's bounding box, pixels."""
    x0, y0, x1, y1 = o.bbox
    return float(max(x1 - x0 + 1, y1 - y0 + 1))


def _signed_distance(mask: np.ndarray) -> np.ndarray:
    """float32 (H, W): distance to ``mask`` outside it, minus the distance to its
    complement inside it."""
    return distance_to(mask) - distance_inside(mask)


# ----------------------------------------------------------------------------- space


def allowed_space(g: Grounding, margin: float) -> np.ndarray:
    """bool (H, W): where the object may go. Free table pixels at least
    ``EXTENTS.clearance + margin`` px (at 480 px image height) from every object (the
    object to move does not count; when it is in the scene, its footprint centred there
    keeps that far from them) and from the image border, plus the interior of
    every "inside" container less the objects in it."""
    import cv2

    scene = g.scene
    k = _scale(g)
    occupied = np.zeros(scene.shape, dtype=bool)
    for o in scene.objects:
        if o is not g.target:
            occupied |= o.mask
    r = int(round((EXTENTS.clearance + margin) * k))
    obstacles = occupied
    if r > 0 and occupied.any():
        kern = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
        obstacles = cv2.dilate(occupied.astype(np.uint8), kern).astype(bool)
    allowed = ~obstacles
    b = max(int(round(EXTENTS.clearance * k)), 0)
    if b > 0:
        allowed[:b] = allowed[-b:] = False
        allowed[:, :b] = allowed[:, -b:] = False
    if scene.workspace is not None:  # the table less a border (all of it if that is empty)
        inner = scene.workspace_mask(b)
        allowed &= inner if inner.any() else scene.workspace
    for c in g.query.clauses:
        if c.relation != "inside":
            continue
        for ref in c.anchors:
            for o in g.of(ref).objects:
                others = occupied & ~o.mask
                if margin > 0 and others.any():
                    rr = max(int(round(margin * k)), 1)
                    kern = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * rr + 1, 2 * rr + 1))
                    others = cv2.dilate(others.astype(np.uint8), kern).astype(bool)
                allowed |= container_interior(o) & ~others
    return allowed & scene.workspace_mask()  # nothing leaves the workspace
