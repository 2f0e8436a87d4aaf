"""The typed query the parser returns and the solver reads.

A :class:`Query` is the object to move (``target``, informational) and a
conjunction of :class:`Clause` s, each a relation to one or more
:class:`Reference` s, optionally at a :class:`Distance` (a multiple of the
distance between two other objects' centres, in pixels once resolved).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from c2fspace.core.errors import ParseError
from c2fspace.reasoning.symbolic.lexicon import RELATIONS

__all__ = ["Reference", "Selector", "Qualifier", "Distance", "Clause", "Query"]

#: the sides of an object's interior a place inside it can keep to (Clause.part)
PART_SIDES = ("left", "right", "above", "below")

#: the selectors that rank by place in the picture ("the leftmost", "the one in the middle")
POSITION_KEYS = ("left", "right", "top", "bottom", "middle", "central")

SELECTOR_KEYS = (
    *POSITION_KEYS,
    "largest",
    "smallest",
    "closest",
    "farthest",
    "isolated",
)


@dataclass(frozen=True)
class Selector:
    """Picks instances by rank: "the leftmost" = ``Selector("left", 1)``, "the second
    from the right" = ``Selector("right", 2)``, "the last from the left" =
    ``Selector("left", -1)``, "closest to the duck" = ``Selector("closest", 1, duck)``,
    "the lone domino" = ``Selector("isolated")`` (the farthest from every other object)."""

    key: str
    rank: int = 1
    anchor: Reference | None = None

    def __post_init__(self) -> None:
        if self.key not in SELECTOR_KEYS:
            raise ParseError(f"unknown selector {self.key!r}; expected one of {SELECTOR_KEYS}")
        if self.rank == 0:
            raise ParseError("a selector's rank counts from 1 (or from -1 for the last)")
        if (self.key in ("closest", "farthest")) != (self.anchor is not None):
            raise ParseError(
                f"selector {self.key!r} needs an anchor exactly when it is closest/farthest"
            )

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"key": self.key, "rank": self.rank}
        if self.anchor is not None:
            d["anchor"] = self.anchor.to_dict()
        return d


#: qualifier relations that are no clause's: "the bowl *with the ball in it*" (the
#: anchor is inside the object)
QUALIFIER_ONLY = ("contains",)


@dataclass(frozen=True)
class Qualifier:
    """A relative qualifier of a reference: "the mug *inside the tray*", "the bowl *with
    the ball in it*" (``contains``), "the block *between the green one and the yellow
    one*" (``between``: ``anchor`` and ``second``)."""

    relation: str
    anchor: Reference
    second: Reference | None = None

    def __post_init__(self) -> None:
        if (self.relation == "between") != (self.second is not None):
            raise ParseError("a 'between' qualifier needs exactly two objects (anchor, second)")
        if self.relation in QUALIFIER_ONLY or self.relation == "between":
            return
        if self.relation not in RELATIONS or self.relation == "along":
            raise ParseError(f"a reference cannot be qualified by {self.relation!r}")

    def to_dict(self) -> dict[str, Any]:
        d = {"relation": self.relation, "anchor": self.anchor.to_dict()}
        if self.second is not None:
            d["second"] = self.second.to_dict()
        return d


@dataclass(frozen=True)
class Reference:
    """A phrase that names scene objects.

    Attributes:
        noun: canonical noun (a key of ``lexicon.NOUNS`` or a scene label), or
            ``"object"`` for "the red one", "the thing".
        color: canonical colour or None.
        attributes: other adjectives ("plastic"), kept lower-case.
        selectors: ranking choices, applied in order after the filters.
        qualifiers: relative qualifiers, applied as filters.
        plural: the phrase named several ("the two mugs", "the blocks").
        text: the words as written (normalised tokens joined by spaces).
        count: how many it named, when it said ("the two balls on the left": the two
            leftmost); a hint to the resolver, not part of the program (:meth:`to_dict`).
        word: the noun as written ("cube" for the canonical "block"); a hint to the
            resolver (a scene label that is the very word wins over its synonyms), not
            part of the program.
        object_id: the scene object's id when the phrase gave it ("tray #1", "#5",
            "object 5": the ids the scene's listings and error messages show).
        alternative: the other name of "the box or crate" ("crate"), resolved when this
            one names nothing in the scene; a hint, not part of the program.
    """

    noun: str
    color: str | None = None
    attributes: tuple[str, ...] = ()
    selectors: tuple[Selector, ...] = ()
    qualifiers: tuple[Qualifier, ...] = ()
    plural: bool = False
    text: str = ""
    count: int | None = None
    word: str = field(default="", compare=False)
    object_id: int | None = None
    alternative: Reference | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if not self.noun:
            raise ParseError("a reference needs a noun")

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"noun": self.noun}
        if self.color:
            d["color"] = self.color
        if self.object_id is not None:
            d["object_id"] = self.object_id
        if self.attributes:
            d["attributes"] = list(self.attributes)
        if self.selectors:
            d["selectors"] = [s.to_dict() for s in self.selectors]
        if self.qualifiers:
            d["qualifiers"] = [q.to_dict() for q in self.qualifiers]
        if self.plural:
            d["plural"] = True
        return d

    def phrases(self) -> list[str]:
        """This phrase and those nested in it, in reading order."""
        out = [self.text or self.noun]
        for s in self.selectors:
            if s.anchor is not None:
                out += s.anchor.phrases()
        for q in self.qualifiers:
            out += q.anchor.phrases()
        return out


@dataclass(frozen=True)
class Distance:
    """``factor`` times the distance between the centres of ``between[0]`` and ``between[1]``."""

    factor: float
    between: tuple[Reference, Reference]
    text: str = ""

    def __post_init__(self) -> None:
        if not self.factor > 0:
            raise ParseError(f"a distance factor must be positive, got {self.factor}")
        if len(self.between) != 2:
            raise ParseError("a distance is measured between exactly two objects")

    def to_dict(self) -> dict[str, Any]:
        return {"factor": self.factor, "between": [r.to_dict() for r in self.between]}


@dataclass(frozen=True)
class Clause:
    """One spatial expression.

    Attributes:
        relation: one of ``lexicon.RELATIONS``.
        anchors: the references; "between" has two (or one plural), "along" has
            two: ``(toward, origin)``, the direction pointing from origin to toward.
        distance: for directional relations, the centre-to-centre distance.
        text: the words of this segment.
        part: for "inside" only, the sides of the anchor's interior that the place keeps
            to, as direction relations in image axes ("in the top left corner of the
            tray": ``("above", "left")``); empty: anywhere inside.
    """

    relation: str
    anchors: tuple[Reference, ...]
    distance: Distance | None = None
    text: str = ""
    part: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.relation not in RELATIONS:
            raise ParseError(f"unknown relation {self.relation!r}; expected one of {RELATIONS}")
        if not self.anchors:
            raise ParseError(f"relation {self.relation!r} needs a reference object")
        if self.relation == "along" and len(self.anchors) != 2:
            raise ParseError('"along" needs two objects: the direction of A from B')
        if self.part and (
            self.relation != "inside"
            or not set(self.part) <= set(PART_SIDES)
            or {"left", "right"} <= set(self.part)
            or {"above", "below"} <= set(self.part)
        ):
            raise ParseError(
                f"a part {self.part!r} of {self.relation!r}: only 'inside' takes a part, "
                f"at most one of left/right and one of above/below"
            )

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "relation": self.relation,
            "anchors": [a.to_dict() for a in self.anchors],
        }
        if self.distance is not None:
            d["distance"] = self.distance.to_dict()
        if self.part:
            d["part"] = list(self.part)
        return d


@dataclass(frozen=True)
class Query:
    """A parsed instruction: what to move (``target``, may be None for "it") and where.

    ``destination`` is the other reading of an instruction whose first relation or
    position the parser took as describing the object to move ("put the duck close to
    the plate in the corner", "position the duck at the bottom right, close to the
    plate"): there they say where it goes. :func:`.grounding.ground_query` takes it
    when the object to move is the only one of its kind without them, so that the
    words could not have been there to tell it apart. Not part of the program.

    ``narrowed`` is the other reading of a direction right after an anchor, with no
    "and" or comma between ("right of the block to the right of the green block"):
    the direction says which block (a qualifier of the anchor) instead of a second
    place; ``(plain, qualified, query)``, the anchor without and with it and the query
    that reads it so. The grounding takes it when the plain anchor names several
    objects and the qualified one names one. Not part of the program.
    """

    clauses: tuple[Clause, ...]
    target: Reference | None = None
    text: str = ""
    notes: tuple[str, ...] = field(default=())
    destination: Query | None = field(default=None, compare=False)
    narrowed: tuple[Reference, Reference, Query] | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if not self.clauses:
            raise ParseError("a query needs at least one spatial relation")

    def to_dict(self) -> dict[str, Any]:
        return {
            "target": self.target.to_dict() if self.target else None,
            "clauses": [c.to_dict() for c in self.clauses],
        }

    @property
    def relations(self) -> tuple[str, ...]:
        return tuple(c.relation for c in self.clauses)

    @property
    def distances(self) -> tuple[Distance, ...]:
        return tuple(c.distance for c in self.clauses if c.distance is not None)

    def object_phrases(self) -> tuple[str, ...]:
        """Every object phrase in reading order, the target first."""
        out: list[str] = []
        if self.target is not None:
            out += self.target.phrases()
        for c in self.clauses:
            for a in c.anchors:
                out += a.phrases()
            if c.distance is not None:
                for r in c.distance.between:
                    out += r.phrases()
        return tuple(out)

    def describe(self) -> str:
        """A short paraphrase, for error messages: what the parser understood."""
        parts = []
        for c in self.clauses:
            names = ", ".join(a.text or a.noun for a in c.anchors)
            part = f", its {' '.join(c.part)} part" if c.part else ""
            s = f"{c.relation}({names}{part})"
            if c.distance is not None:
                d = c.distance
                s += f" at {d.factor:g} x dist({d.between[0].text}, {d.between[1].text})"
            parts.append(s)
        tgt = f"move {self.target.text}: " if self.target else ""
        return tgt + " and ".join(parts)
