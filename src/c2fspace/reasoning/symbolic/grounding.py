"""A query grounded in a scene: every reference resolved to its objects.

:func:`ground_query` resolves each reference once; :class:`Grounding` carries them
with the scene and its length unit (pixels) to the solver and the validators.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from c2fspace.core.errors import ObjectNotFoundError, ReasoningError
from c2fspace.core.scene import Scene, SceneObject
from c2fspace.reasoning.symbolic.query import Clause, Query, Reference
from c2fspace.reasoning.symbolic.resolve import Resolved, resolve_reference

__all__ = ["DIRECTIONS", "Grounding", "ground_query", "scene_unit", "centre"]

DIRECTIONS: dict[str, tuple[float, float]] = {
    "left": (-1.0, 0.0),
    "right": (1.0, 0.0),
    "above": (0.0, -1.0),
    "below": (0.0, 1.0),
}


@dataclass(eq=False)
class Grounding:
    """A query with every reference resolved against one scene.

    Attributes:
        query: the parsed instruction.
        scene: the scene it was resolved in.
        resolved: each reference (by value) → its :class:`Resolved` objects.
        target: the object to move when it is in the scene (its pixels count as free).
        unit: the scene's size unit in pixels (median object diameter).
    """

    query: Query
    scene: Scene
    resolved: dict[Reference, Resolved]
    target: SceneObject | None
    unit: float

    def of(self, ref: Reference) -> Resolved:
        return self.resolved[ref]

    def distance_px(self, clause: Clause) -> float | None:
        """The clause's distance in pixels (factor x centre-to-centre), or None."""
        d = clause.distance
        if d is None:
            return None
        a, b = (self.of(r) for r in d.between)
        if d.between[0] == d.between[1]:  # "between the two blocks": one plural phrase
            if len(a.objects) < 2:
                raise ReasoningError(
                    f"'{d.text}' needs two objects, the scene has {len(a.objects)} for it"
                )
            (ax, ay), (bx, by) = a.objects[0].centroid, a.objects[1].centroid
            return float(d.factor * math.hypot(ax - bx, ay - by))
        pa, pb = centre(a, self.scene), centre(b, self.scene)
        return float(d.factor * math.hypot(pa[0] - pb[0], pa[1] - pb[1]))

    def ambiguities(self) -> list[dict[str, Any]]:
        """The references that named several objects equally well (not plural): each
        ``{"phrase", "candidates" (object descriptions), "used"}``; the solver uses all
        of them (the region may lie beside any), the validators judge against each."""
        out = []
        for ref, r in self.resolved.items():
            if r.ambiguous:
                out.append(
                    {
                        "phrase": ref.text or ref.noun,
                        "candidates": [o.describe() for o in r.objects],
                        "used": "any of them",
                    }
                )
        return out

    def to_dict(self) -> dict:
        d = {
            "query": self.query.to_dict(),
            "understood": self.query.describe(),
            "resolved": {r.text or r.noun: v.describe() for r, v in self.resolved.items()},
            "unit_px": round(self.unit, 2),
        }
        ambiguous = self.ambiguities()
        if ambiguous:
            d["ambiguous"] = ambiguous
        return d


def ground_query(query: Query, scene: Scene) -> Grounding:
    """Resolve every reference of ``query`` in ``scene`` (raises ObjectNotFoundError).

    The object to move is never one of several objects a reference names: in "put
    the duck next to the yellow thing" the yellow thing is the other yellow object,
    and "the lego bricks" are the ones not being moved. A reference that names only
    the moved object, or every object ("far from everything"), keeps it.

    When the parser read a relation or a position as describing the object to move
    and the scene has only one object of its kind without it, the words say where it
    goes instead (:attr:`Query.destination`)."""
    query = _destination_reading(query, scene)
    moved = scene.moved  # identified by the Grounder (reasoning.moved_object)
    named = None
    if query.target is not None:
        try:
            t = resolve_reference(query.target, scene)
            named = t.objects[0] if len(t.objects) == 1 else None
        except Exception:  # the object to move need not be on the table
            named = None
    mover = moved if moved is not None else named
    resolved: dict[Reference, Resolved] = {}

    def visit(ref: Reference) -> None:
        if ref not in resolved:
            try:
                r = resolve_reference(ref, scene)
            except ObjectNotFoundError as exc:
                raise ObjectNotFoundError(f"{exc}; understood: {query.describe()}") from exc
            if (
                mover is not None
                and 1 < len(r.objects) < len(scene.objects)  # "everything" stays whole
                and any(o is mover for o in r.objects)
            ):
                r = replace(r, objects=tuple(o for o in r.objects if o is not mover))
            resolved[ref] = r

    for c in query.clauses:
        for a in c.anchors:
            visit(a)
        if c.distance is not None:
            for r in c.distance.between:
                visit(r)
    target = None
    if named is not None and not any(named is o for v in resolved.values() for o in v.objects):
        target = named
    if moved is not None:
        target = moved
    return Grounding(query, scene, resolved, target, scene_unit(scene))


def _destination_reading(query: Query, scene: Scene) -> Query:
    """``query.destination`` when its object to move names one object of the scene
    without the words the parser gave it, else ``query``."""
    other = query.destination
    if other is None or other.target is None:
        return query
    try:
        plain = resolve_reference(other.target, scene)
    except ObjectNotFoundError:
        return query
    return other if len(plain.objects) == 1 else query


def scene_unit(scene: Scene) -> float:
    """The scene's length unit in pixels: the geometric mean of the median object
    diameter and 70 px per 480 px of the shorter image side (a table-top object seen
    from a metre above), so that one odd object size does not stretch every region."""
    ref = 70.0 * min(scene.shape) / 480.0
    areas = [o.area for o in scene.objects if o.area > 0]
    if not areas:
        return ref
    diam = float(2.0 * math.sqrt(float(np.median(areas)) / math.pi))
    return float(math.sqrt(diam * ref))


def centre(r: Resolved, scene: Scene) -> tuple[float, float]:
    """Pixel (x, y) centre of a resolved reference (mean of its objects' centroids;
    the image centre for the table)."""
    if r.table:
        return scene.width / 2.0, scene.height / 2.0
    cs = np.array([o.centroid for o in r.objects], dtype=np.float64)
    return float(cs[:, 0].mean()), float(cs[:, 1].mean())
