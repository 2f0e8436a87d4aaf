"""The moved object: which scene object an instruction puts somewhere.

"Put the red bowl left of the plate" moves the red bowl. :func:`identify_moved_object`
reads the phrase before the relation (the symbolic parser's ``Query.target``; when
the parser cannot read the sentence, the words after the leading verb up to the first
relation phrase) and resolves it against the scene's objects with the symbolic
resolver's own matching (label, synonym, head noun, colour attribute or measured
colour, qualifiers, selectors). The object is identified only when exactly one object
fits and it is not also a reference of the relation ("put the mug left of the mug"
names two mugs); otherwise there is no moved object and nothing changes.

Whatever backend proposes the region, the moved object is no obstacle for its own
placement: the Grounder sets ``Scene.moved``, which ``Scene.obstacle_mask`` and
``Scene.free_space_mask`` leave out.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from c2fspace.core.errors import C2FSpaceError
from c2fspace.core.scene import Scene, SceneObject
from c2fspace.reasoning.symbolic.lexicon import (
    ALONG_PHRASES,
    COLOURS,
    RELATION_PHRASES,
    VERBS,
    match_phrase,
    tokenize,
)
from c2fspace.reasoning.symbolic.parser import parse_instruction
from c2fspace.reasoning.symbolic.query import Query, Reference
from c2fspace.reasoning.symbolic.resolve import resolve_reference, same_noun
from c2fspace.reasoning.symbolic.spelling import read_with_spelling

__all__ = ["MovedObject", "identify_moved_object", "moved_phrase"]


@dataclass(frozen=True, eq=False)
class MovedObject:
    """The object an instruction moves.

    Attributes:
        object: the scene object (one of ``Scene.objects``).
        phrase: the words that name it, normalised ("the red bowl" → "red bowl").
        source: ``"parser"`` (the symbolic parser's target) or ``"phrase"`` (the
            words before the first relation, when the parser could not read the sentence).
    """

    object: SceneObject
    phrase: str
    source: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.object.id,
            "object": self.object.describe(),
            "phrase": self.phrase,
            "source": self.source,
        }


def identify_moved_object(instruction: str, scene: Scene) -> MovedObject | None:
    """The scene object ``instruction`` moves, or ``None`` when it names none on the table.

    ``None`` too when the phrase fits several objects equally (ambiguous) or names an
    object the relation refers to.
    """
    labels = [o.label for o in scene.objects if o.label]
    if not scene.objects:
        return None
    anchors: list[Reference] = []
    source = "parser"
    try:
        query, _ = read_with_spelling(
            lambda text: parse_instruction(text, extra_nouns=labels), instruction, labels
        )
        ref = query.target
        anchors = _anchors(query)
    except C2FSpaceError:
        ref, source = _phrase_reference(instruction, scene), "phrase"
    if ref is None or (ref.noun == "object" and ref.color is None and not ref.selectors):
        return None
    try:
        found = resolve_reference(ref, scene)
    except C2FSpaceError:  # the object to move need not be on the table
        return None
    if found.table or len(found.objects) != 1:
        return None
    obj = found.objects[0]
    for a in anchors:
        try:
            if any(obj is o for o in resolve_reference(a, scene).objects):
                return None
        except C2FSpaceError:
            continue
    return MovedObject(obj, ref.text or ref.noun, source)


def moved_phrase(instruction: str) -> str | None:
    """The words after a leading verb up to the first relation phrase
    ("Put the red bowl left of the plate" → "the red bowl"), or ``None``."""
    tokens = tokenize(instruction)
    words = _phrase_tokens(tokens)
    return " ".join(words) if words else None


def _phrase_tokens(tokens: list[str]) -> list[str]:
    start = next((i for i, t in enumerate(tokens[:4]) if t in VERBS), None)
    if start is None:
        return []
    out: list[str] = []
    for i in range(start + 1, len(tokens)):
        if tokens[i] == "," or match_phrase(tokens, i, RELATION_PHRASES):
            return out
        if match_phrase(tokens, i, ALONG_PHRASES):
            return out
        out.append(tokens[i])
    return []  # no relation: the words cannot be told from its reference


def _phrase_reference(instruction: str, scene: Scene) -> Reference | None:
    """A reference built from the words before the relation: the last word that names a
    scene object (through :func:`same_noun`) is the noun, a colour word its colour."""
    words = _phrase_tokens(tokenize(instruction))
    noun = None
    for w in reversed(words):
        if w != "object" and any(same_noun(o.label, w) is not None for o in scene.objects):
            noun = w
            break
    if noun is None:
        return None
    colour = next((COLOURS[w] for w in words if w in COLOURS), None)
    return Reference(noun=noun, color=colour, text=" ".join(words))


def _anchors(query: Query) -> list[Reference]:
    out: list[Reference] = []
    for c in query.clauses:
        out += list(c.anchors)
        if c.distance is not None:
            out += list(c.distance.between)
    return out
