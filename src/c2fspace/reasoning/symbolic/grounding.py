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
from c2fspace.reasoning.symbolic.clauses import INVERSE
from c2fspace.reasoning.symbolic.cursor import SIDE_KEY, TABLE, TABLE_SIDE
from c2fspace.reasoning.symbolic.query import (
    PART_SIDES,
    Clause,
    Qualifier,
    Query,
    Reference,
    Selector,
)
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
    goes instead (:attr:`Query.destination`); likewise the words after a reference
    that name one object of its kind without them say where it goes
    (:func:`anchor_reading`), unless the clauses it makes cannot hold together."""
    query = _narrowed(query, scene)
    query = _narrowed(_destination_reading(query, scene), scene)
    query = _side_away_reading(query, scene)
    split = anchor_reading(query, scene)
    if split is not query:
        g = _ground(split, scene)
        from c2fspace.reasoning.symbolic.solver import clauses_meet  # the solver reads Grounding

        if clauses_meet(g):
            return g
        said = _target_said_by(split, scene)
        if said is not None:
            g = _ground(said, scene)
            if clauses_meet(g):
                return g
    return _ground(query, scene)


def _target_said_by(split: Query, scene: Scene) -> Query | None:
    """ "put the apple that's in the basket beside the banana", two apples, one in the
    basket: when the split clauses cannot hold together, the first one may say which
    object moves (the apple in the basket) and the rest where it goes (beside the
    banana); that reading, or None when the target names one object or the clause does
    not pick one."""
    target = split.target
    if target is None or target.noun in ("object", "table") or len(split.clauses) < 2:
        return None
    first = split.clauses[0]
    if len(first.anchors) != 1 or first.distance is not None or first.part:
        return None
    if first.relation not in ("inside", "near", "left", "right", "above", "below"):
        return None
    try:
        if len(resolve_reference(target, scene).objects) < 2:
            return None
        q = Qualifier(first.relation, first.anchors[0])
        said = replace(
            target, qualifiers=(*target.qualifiers, q), text=f"{target.text} {first.text}"
        )
        if len(resolve_reference(said, scene).objects) != 1:
            return None
    except ObjectNotFoundError:
        return None
    note = f"read {first.text!r} as which {target.word or target.noun} moves"
    return replace(split, clauses=split.clauses[1:], target=said, notes=(*split.notes, note))


#: relations no object can have to itself (a direction, "far", "between" and "along" from
#: itself are a move from where it is: "move the ball halfway to the tray")
_NOT_SELF = frozenset({"inside", "outside", "near"})


def _one_of_the_kind(ref: Reference, target: Reference | None, scene: Scene) -> Resolved | None:
    """ "put the red pen between the blue one and the black one": a "one" with a colour or
    an attribute is of the moved object's kind when objects of that kind fit it (the blue
    pen, not any blue thing); None otherwise (resolved as any object; "the one at the
    top" stays any object, as it did)."""
    if (
        target is None
        or target.noun in ("object", "table")
        or ref.noun != "object"
        or ref.word != "one"
        or not (ref.color or ref.attributes)
    ):
        return None
    try:
        kind = resolve_reference(replace(ref, noun=target.noun, word=target.word), scene)
    except ObjectNotFoundError:
        return None
    return kind if kind.objects else None


def _ground(query: Query, scene: Scene) -> Grounding:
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
                r = _one_of_the_kind(ref, query.target, scene) or resolve_reference(ref, scene)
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
            only = resolved[a].objects
            if (
                mover is not None
                and c.relation in _NOT_SELF
                and len(only) == 1
                and only[0] is mover
            ):
                # "put the tray inside the tray" ("move the mug a bit left" is from where it
                # is, and stays)
                raise ReasoningError(
                    f"{a.text!r} is the object to move itself, so it cannot be "
                    f"{c.relation} {a.text!r}; name another object to place it by"
                )
        if c.distance is not None:
            for r in c.distance.between:
                visit(r)
    target = None
    if named is not None and not any(named is o for v in resolved.values() for o in v.objects):
        target = named
    if moved is not None:
        target = moved
    return Grounding(query, scene, resolved, target, scene_unit(scene))


def _narrowed(query: Query, scene: Scene) -> Query:
    """``query.narrowed``'s query when its plain anchor names several objects of the
    scene and the qualified anchor one ("right of the block to the right of the green
    block" with three blocks), else ``query``."""
    if query.narrowed is None:
        return query
    plain, qualified, other = query.narrowed
    try:
        several = len(resolve_reference(plain, scene).objects) > 1
        one = several and len(resolve_reference(qualified, scene).objects) == 1
    except ObjectNotFoundError:
        return query
    return other if one else query


def _side_away_reading(query: Query, scene: Scene) -> Query:
    """ "near the ball, on the side away from the tray" when the ball is in the tray: the
    ball has no side away from what holds it, so the words mean far from the tray (the
    parser's ``along`` clause back to ``far``); else ``query``."""
    from c2fspace.reasoning.symbolic.parser import SIDE_AWAY
    from c2fspace.reasoning.symbolic.resolve import container_interior

    clauses = list(query.clauses)
    changed = False
    for i, c in enumerate(clauses):
        if c.relation != "along" or not SIDE_AWAY.match(c.text):
            continue
        try:
            toward, origin = (resolve_reference(r, scene).objects for r in c.anchors)
        except ObjectNotFoundError:
            continue

        def holds(outer: SceneObject, inner: SceneObject) -> bool:
            x, y = (int(round(v)) for v in inner.centroid)
            return bool((container_interior(outer) | outer.mask)[y, x])

        if any(holds(b, a) or holds(a, b) for a in toward for b in origin):
            clauses[i] = Clause("far", (c.anchors[1],), None, c.text)
            changed = True
    return replace(query, clauses=tuple(clauses)) if changed else query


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


#: a noun after a side word that names the same side ("on the left side", "... half")
_SIDE_NOUNS = frozenset({"side", "half", "part", "end", "area", "section", "portion"})
#: the words after a noun that say which side ("on the left", "towards the top"), as
#: selector keys (TABLE_SIDE turns a key into its relation)
_SIDE_WORDS = {
    "left": "left",
    "right": "right",
    "top": "top",
    "bottom": "bottom",
    "front": "bottom",
    "back": "top",
}


def anchor_reading(query: Query, scene: Scene) -> Query:
    """``query`` with each reference whose trailing words cannot be there to tell
    objects apart read as saying where the object goes.

    - A position after a reference ("next to the plate on the left", "below the
      plate towards the left") with one plate in the scene: the plate's side
      (``near(plate) and left(plate)``), when that side is across the relation
      (left/right of "below", any side of "near"); otherwise it still picks the plate.
    - A relation after a container ("in the tray next to the red block") with one
      tray: where in it (``inside(tray) and near(red block)``).
    - A relation after a reference that no object satisfies ("in the bowl on top of
      the ball" when no bowl is on the ball) with one object of its kind without it:
      a second clause (``inside(bowl) and inside(ball)``).
    - A corner after one of several objects ("below the ball in the top left corner"):
      the one nearest that corner, not the table's corner.

    Frames: none (references only); the scene is read for the objects' kinds.
    """
    clauses: list[Clause] = []
    merged = _corner_of_anchor(list(query.clauses), scene)
    changed = merged is not None
    for c in merged if merged is not None else query.clauses:
        extra = _split_anchor(c, scene) if len(c.anchors) == 1 and c.distance is None else None
        if extra is None:
            clauses.append(c)
        else:
            clauses.extend(extra)
            changed = True
    if not changed:
        return query
    return replace(query, clauses=tuple(clauses), destination=None)


def _corner_of_anchor(clauses: list[Clause], scene: Scene) -> list[Clause] | None:
    """ "below the ball in the top left corner" with several balls: the ball nearest that
    corner (the corner's two table clauses become the ball's selectors), else None."""
    for i in range(len(clauses) - 2):
        c, a, b = clauses[i], clauses[i + 1], clauses[i + 2]
        if len(c.anchors) != 1 or c.anchors[0].noun == "table" or c.anchors[0].plural:
            continue
        if not all(len(x.anchors) == 1 and x.anchors[0].noun == "table" for x in (a, b)):
            continue
        keys = {SIDE_KEY.get(a.relation), SIDE_KEY.get(b.relation)}
        if a.text != b.text or not (keys & {"top", "bottom"} and keys & {"left", "right"}):
            continue
        ref = c.anchors[0]
        if ref.selectors:
            continue
        try:
            if len(resolve_reference(ref, scene).objects) < 2:
                continue
        except ObjectNotFoundError:
            continue
        v, h = sorted(keys, key=lambda k: k in ("left", "right"))  # (vertical, horizontal)
        picked = replace(
            ref, selectors=(Selector(v), Selector(h)), text=f"{ref.text} {a.text}".strip()
        )
        return [*clauses[:i], replace(c, anchors=(picked,)), *clauses[i + 3 :]]
    return None


#: the last word of "of the table" / "of the picture" after a position
_TABLE_WORDS = frozenset({"table", "image", "picture", "photo", "frame", "scene", "view"})
#: "the tray in the middle", "... in the centre": a middle position's last word
_MIDDLE_TAILS = (["middle"], ["centre"], ["center"])


def _plain(ref: Reference) -> Reference:
    """``ref`` without its selectors and the words after its noun."""
    words = ref.text.split()
    head = words.index(ref.word) if ref.word in words else len(words) - 1
    return replace(ref, selectors=(), text=" ".join(words[: head + 1]))


def _unique(ref: Reference, scene: Scene) -> bool:
    try:
        r = resolve_reference(ref, scene)
    except ObjectNotFoundError:
        return False
    return len(r.objects) == 1 and not r.ambiguous and not r.table


def _split_anchor(c: Clause, scene: Scene) -> list[Clause] | None:
    """The two clauses one clause's reference says (see :func:`anchor_reading`), or None."""
    ref = c.anchors[0]
    if ref.plural or ref.count is not None or ref.noun == "table":
        return None
    if len(ref.selectors) == 1 and not ref.qualifiers:
        sel = ref.selectors[0]
        words = ref.text.split()
        head = words.index(ref.word) if ref.word in words else -1
        tail = words[head + 1 :] if head >= 0 else []
        if len(tail) > 1 and tail[-1] in _SIDE_NOUNS and tail[-2] in _SIDE_WORDS:
            tail = tail[:-1]  # "in the red tray on the left side": its left
        # "near the tray in the middle (of the table)", "... on the left of the picture":
        # with one tray, that part of the table
        of_table = len(tail) > 3 and tail[-3:-1] == ["of", "the"] and tail[-1] in _TABLE_WORDS
        key = _SIDE_WORDS.get(tail[-4 if of_table else -1]) if tail else None
        if key is None and sel.key == "central" and (of_table or tail[-1:] in _MIDDLE_TAILS):
            if sel.anchor is not None or sel.rank != 1 or not _unique(_plain(ref), scene):
                return None
            plain = _plain(ref)
            return [replace(c, anchors=(plain,)), Clause("inside", (TABLE,), None, " ".join(tail))]
        side = TABLE_SIDE.get(key) if key is not None else None
        if (
            c.relation == "inside"
            and side in PART_SIDES
            and not of_table
            and sel.anchor is None
            and sel.rank == 1
            and sel.key == key
            and not c.part
            and _unique(_plain(ref), scene)
        ):
            # "in the tray on the left" with one tray: the left part of the tray
            return [replace(c, anchors=(_plain(ref),), part=(side,))]
        if (
            side is None
            or sel.anchor is not None
            or sel.rank != 1
            or sel.key != key
            or c.relation not in INVERSE  # near or a direction
            or (side in (c.relation, INVERSE[c.relation]) and not of_table)
        ):
            return None
        plain = _plain(ref)
        if not _unique(plain, scene):
            return None
        at = TABLE if of_table else plain  # the table's side, or the object's own
        return [replace(c, anchors=(plain,)), Clause(side, (at,), None, " ".join(tail))]
    if len(ref.qualifiers) == 1 and not ref.selectors and c.relation == "inside":
        # only a container's: "left of the cup on the plate" is the cup on the plate
        q = ref.qualifiers[0]
        words = ref.text.split()
        head = words.index(ref.word) if ref.word in words else len(words) - 1
        plain = replace(ref, qualifiers=(), text=" ".join(words[: head + 1]))
        if not _unique(plain, scene) or not _unique(q.anchor, scene):
            return None
        try:
            resolve_reference(ref, scene)
            holds = True
        except ObjectNotFoundError:
            holds = False
        # where in it ("in the tray next to the block", which the tray is), or on what
        # in it ("in the bowl on top of the ball", which no bowl is)
        if (q.relation in INVERSE) if holds else (q.relation == "inside"):
            tail = " ".join(words[head + 1 :])
            return [replace(c, anchors=(plain,)), Clause(q.relation, (q.anchor,), None, tail)]
    return None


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
