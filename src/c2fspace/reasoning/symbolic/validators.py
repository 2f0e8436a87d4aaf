"""Checks of a proposed region against the query: physical and semantic.

Physical: a region may overlap objects only where the instruction puts the
object inside or on a container (the container itself; not the other objects
in it, and not the object being moved, which leaves its place).

Semantic: each clause is checked on the region's pixels (bool (H, W) mask,
image frame) and, for an anchor that is one of several objects of its kind,
that the region belongs to the chosen instance and not to a distractor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from c2fspace.core.scene import SceneObject
from c2fspace.reasoning.symbolic.grounding import DIRECTIONS, Grounding, centre
from c2fspace.reasoning.symbolic.pixel_maps import distance_to
from c2fspace.reasoning.symbolic.query import Clause
from c2fspace.reasoning.symbolic.resolve import container_interior, interior_part
from c2fspace.reasoning.symbolic.solver import table_edge_gap

__all__ = ["Check", "check_physical", "check_semantic"]

#: Share of the region that may lie on objects it should not touch.
OVERLAP_TOLERANCE = 0.02
#: "in the top left corner of the tray": the share of the region in that part of it
PART_SHARE = 0.6


@dataclass(frozen=True)
class Check:
    """One verdict with its reason (the loop feeds failed reasons back)."""

    passed: bool
    reasons: tuple[str, ...]

    @property
    def reasoning(self) -> str:
        return " ".join(self.reasons)


def check_physical(g: Grounding, mask: np.ndarray, overlap: np.ndarray) -> Check:
    """Whether the region's overlap with objects is allowed by the instruction.

    Args:
        g: the grounded query.
        mask: bool (H, W), the proposed region.
        overlap: bool (H, W), its intersection with the joint object mask.
    """
    area = int(mask.sum())
    if area == 0:
        return Check(False, ("the region is empty; propose an area of free table space.",))
    allowed = np.zeros(mask.shape, dtype=bool)
    hosts: list[SceneObject] = []
    for c in g.query.clauses:
        if c.relation == "inside":
            for ref in c.anchors:
                hosts += list(g.of(ref).objects)
    for o in hosts:
        allowed |= o.mask
    if g.target is not None:
        allowed |= g.target.mask
    bad = overlap & ~allowed
    nbad = int(bad.sum())
    if nbad <= OVERLAP_TOLERANCE * area:
        if overlap.any() and hosts:
            names = ", ".join(o.describe() for o in hosts)
            return Check(
                True,
                (
                    f"the region overlaps only {names}, which the instruction puts the object on or in.",
                ),
            )
        return Check(True, ("the region lies on free table space.",))
    hit = []
    for o in g.scene.objects:
        k = int((bad & o.mask).sum())
        if k:
            hit.append((k, o))
    hit.sort(key=lambda t: -t[0])
    names = ", ".join(f"{o.describe()} ({k} px)" for k, o in hit[:4])
    return Check(
        False,
        (
            f"{nbad} of the region's {area} px ({100 * nbad / area:.0f}%) lie on {names}; "
            "the instruction does not put the object on them, so the object would collide. "
            "Move the region off these objects or shrink it.",
        ),
    )


def check_semantic(g: Grounding, mask: np.ndarray) -> Check:
    """Whether the region satisfies every clause, with the right instance of each anchor."""
    if not mask.any():
        return Check(False, ("the region is empty.",))
    reasons: list[str] = []
    ok = True
    for clause in g.query.clauses:
        passed, why = _check_clause(g, clause, mask)
        ok &= passed
        reasons.append(("pass: " if passed else "fail: ") + f"'{clause.text}': {why}")
        if passed and clause.relation in ("left", "right", "above", "below", "near", "inside"):
            inst_ok, inst_why = _check_instance(g, clause, mask)
            if not inst_ok:
                ok = False
                reasons.append(f"fail: '{clause.text}': {inst_why}")
    return Check(ok, tuple(reasons))


def _on_segment(
    ax: float, ay: float, bx: float, by: float, cx: float, cy: float, unit: float, what: str
) -> tuple[bool, str]:
    """Whether pixel (cx, cy) lies between pixels (ax, ay) and (bx, by): 0.2-0.8 of the
    way along the segment and at most 0.75 ``unit`` px off its line."""
    vx, vy = bx - ax, by - ay
    n2 = max(vx * vx + vy * vy, 1e-9)
    t = ((cx - ax) * vx + (cy - ay) * vy) / n2
    p = abs(-(cx - ax) * vy + (cy - ay) * vx) / math.sqrt(n2)
    good = 0.2 <= t <= 0.8 and p <= 0.75 * unit
    return good, (
        f"the region's centre lies {'' if good else 'not '}between {what} "
        f"(at {t:.2f} of the way, {p:.0f} px off the line joining them)"
    )


def _check_clause(g: Grounding, clause: Clause, mask: np.ndarray) -> tuple[bool, str]:
    ys, xs = np.nonzero(mask)
    cx, cy = float(xs.mean()), float(ys.mean())
    unit = g.unit
    rel = clause.relation
    if rel == "between":
        objs = [o for r in clause.anchors for o in g.of(r).objects]
        edge = table_edge_gap(g, clause)
        if edge is not None:  # "between the plate and the table's right edge"
            (ax, ay), (bx, by) = edge
            return _on_segment(ax, ay, bx, by, cx, cy, unit, "the object and the edge")
        if len(objs) < 2:
            return False, "it needs two objects"
        if len(objs) > 2:  # the middle of several: inside the hull of their centres
            import cv2

            pts = np.array([o.centroid for o in objs], dtype=np.float32).reshape(-1, 1, 2)
            inside = cv2.pointPolygonTest(cv2.convexHull(pts), (cx, cy), True)
            good = inside >= -0.5 * unit
            return bool(good), (
                f"the region's centre lies {'' if good else 'not '}among them "
                f"({inside:.0f} px inside the outline joining their centres)"
            )
        (ax, ay), (bx, by) = objs[0].centroid, objs[1].centroid
        return _on_segment(ax, ay, bx, by, cx, cy, unit, "them")
    if rel == "along":
        toward, origin = (g.of(r) for r in clause.anchors)
        pt, po = centre(toward, g.scene), centre(origin, g.scene)
        vx, vy = pt[0] - po[0], pt[1] - po[1]
        n = math.hypot(vx, vy)
        t = ((cx - po[0]) * vx + (cy - po[1]) * vy) / n
        p = abs(-(cx - po[0]) * vy + (cy - po[1]) * vx) / n
        dist = g.distance_px(clause)
        if dist is not None:  # measured past the object the direction points to
            past = t - n
            good = abs(past - dist) <= 0.3 * dist + 0.5 * unit and p <= 0.75 * unit
            return good, (
                f"the region is {past:.0f} px past {toward.describe()} along the direction "
                f"(asked {dist:.0f}), {p:.0f} px off it"
            )
        good = t > n and p <= 1.0 * unit
        return good, (
            f"the region is {t:.0f} px along the direction (the object it points past is at "
            f"{n:.0f}), {p:.0f} px off it"
        )
    fails = []
    for ref in clause.anchors:
        r = g.of(ref)
        if r.table:
            continue
        for obj in r.objects:
            good, why = _check_relation(g, clause, obj, mask, cx, cy)
            if not good:
                fails.append(f"{obj.describe()}: {why}")
    if fails:
        return False, "; ".join(fails)
    return True, f"the region is {rel} {', '.join(g.of(a).describe() for a in clause.anchors)}"


def _check_relation(
    g: Grounding, clause: Clause, obj: SceneObject, mask: np.ndarray, cx: float, cy: float
) -> tuple[bool, str]:
    unit = g.unit
    rel = clause.relation
    if rel in DIRECTIONS:
        ux, uy = DIRECTIONS[rel]
        ox, oy = obj.centroid
        dist = g.distance_px(clause)
        t = (cx - ox) * ux + (cy - oy) * uy
        p = -(cx - ox) * uy + (cy - oy) * ux
        if dist is not None:
            good = abs(t - dist) <= 0.25 * dist + 0.5 * unit and abs(p) <= 0.75 * unit
            return good, (
                f"the region's centre is {t:.0f} px {rel} of its centre (asked {dist:.0f} px) "
                f"and {abs(p):.0f} px off that line"
            )
        ys, xs = np.nonzero(mask)
        ys_o, xs_o = np.nonzero(obj.mask)
        edge = float(((xs_o - ox) * ux + (ys_o - oy) * uy).max())
        half = float(np.abs(-(xs_o - ox) * uy + (ys_o - oy) * ux).max())
        beyond = float((((xs - ox) * ux + (ys - oy) * uy) > edge - 0.1 * unit).mean())
        good = beyond >= 0.8 and abs(p) <= half + 1.0 * unit
        return good, (
            f"{100 * beyond:.0f}% of the region lies {rel} of its edge, its centre is "
            f"{abs(p):.0f} px off the object's axis (at most {half + unit:.0f})"
        )
    if rel == "near" and clause.distance is not None:  # the ring at a distance
        dist = g.distance_px(clause)
        assert dist is not None
        ys, xs = np.nonzero(mask)
        ox, oy = obj.centroid
        r = float(np.hypot(xs - ox, ys - oy).mean())
        good = abs(r - dist) <= 0.25 * dist + 0.5 * unit
        return good, f"the region is on average {r:.0f} px from its centre (asked {dist:.0f} px)"
    if rel == "near":
        d = distance_to(obj.mask)[mask]
        mean = float(d.mean())
        good = mean <= 1.5 * unit
        return (
            good,
            f"the region is on average {mean:.0f} px from it (near: within {1.5 * unit:.0f})",
        )
    if rel == "far":
        ox, oy = obj.centroid
        d = math.hypot(cx - ox, cy - oy)
        free = g.scene.free_space_mask()
        fys, fxs = np.nonzero(free)
        dmax = float(np.hypot(fxs - ox, fys - oy).max()) if fxs.size else d
        good = d >= 0.5 * dmax
        return good, f"the region's centre is {d:.0f} px from it (far: at least {0.5 * dmax:.0f})"
    if rel == "inside":
        frac = float((container_interior(obj) | obj.mask)[mask].mean())
        if frac < 0.9 or not clause.part:
            return frac >= 0.9, (
                f"{100 * frac:.0f}% of the region lies within it (inside: at least 90%)"
            )
        share = float(interior_part(obj, clause.part)[mask].mean())
        where = " ".join(clause.part)
        return share >= PART_SHARE, (
            f"{100 * frac:.0f}% of the region lies within it, {100 * share:.0f}% in its "
            f"{where} part (at least {100 * PART_SHARE:.0f}%)"
        )
    if rel == "outside":
        frac = 1.0 - float(container_interior(obj)[mask].mean())
        return frac >= 0.95, f"{100 * frac:.0f}% of the region lies outside it (at least 95%)"
    return False, f"no check for relation {rel!r}"


def _check_instance(g: Grounding, clause: Clause, mask: np.ndarray) -> tuple[bool, str]:
    """The region belongs to the chosen instance: it is not clearly nearer a distractor."""
    if clause.distance is not None:
        return True, ""
    for ref in clause.anchors:
        r = g.of(ref)
        if r.table or r.ambiguous or ref.plural:
            continue
        others = [o for o in r.candidates if all(o is not c for c in r.objects)]
        if not others:
            continue
        d_chosen = min(float(distance_to(o.mask)[mask].mean()) for o in r.objects)
        for o in others:
            d_other = float(distance_to(o.mask)[mask].mean())
            if d_other < 0.8 * d_chosen:
                return False, (
                    f"the region lies nearer {o.describe()} ({d_other:.0f} px) than the "
                    f"intended {r.describe()} ({d_chosen:.0f} px); use the right instance"
                )
    return True, ""
