"""Typing slips are read as the known word one edit away, only when the sentence fails."""

from __future__ import annotations

import numpy as np
import pytest

from c2fspace.core.errors import ObjectNotFoundError, ParseError
from c2fspace.core.scene import Scene, SceneObject
from c2fspace.reasoning.symbolic.backend import SymbolicBackend
from c2fspace.reasoning.symbolic.spelling import correct_spelling, read_with_spelling

LABELS = ["tray", "plate", "bowl", "cup"]


@pytest.mark.parametrize(
    "typed, read",
    [
        ("rigth", "right"),  # swapped
        ("trya", "tray"),  # swapped, not "try" (a letter dropped)
        ("lef", "left"),  # a letter left out, not "let"
        ("nxt", "next"),
        ("bhind", "behind"),
        ("neer", "near"),  # a vowel for a vowel, not "never"
        ("bellow", "below"),  # a letter too many, not "yellow" (the first letter)
        ("abvoe", "above"),
        ("betwen", "between"),
        ("gren", "green"),
        ("bwol", "bowl"),  # a scene label
    ],
)
def test_a_slip_is_read_as_the_known_word(typed, read):
    fixed, made = correct_spelling(f"put it {typed} the thing", LABELS)
    assert fixed == f"put it {read} the thing"
    assert [(c.typed, c.read) for c in made] == [(typed, read)]


def test_known_words_plurals_short_words_and_ties_are_left_alone():
    text = "put it between the cups, by the platte, xq of it"
    fixed, made = correct_spelling(text, LABELS)
    # "cups" is a plural the parser reads, "platte" is as near "plate" as "platter",
    # "xq" is too short to guess
    assert fixed == text and made == ()


def _scene() -> Scene:
    h, w = 120, 200
    image = np.full((h, w, 3), 200, np.uint8)
    objects = []
    for k, (label, colour, x0) in enumerate(
        [
            ("tray", (128, 128, 128), 20),
            ("cylinder", (220, 30, 30), 90),
            ("cylinder", (30, 30, 220), 150),
        ]
    ):
        mask = np.zeros((h, w), bool)
        mask[50:80, x0 : x0 + 30] = True
        image[mask] = colour
        objects.append(SceneObject(mask=mask, label=label, id=k + 1))
    return Scene(image=image, objects=objects)


def test_the_reasoner_reads_a_slip_only_when_the_sentence_fails():
    scene = _scene()
    backend = SymbolicBackend()
    g = backend.ground(scene, "put it rigth of the trya")
    assert [c.relation for c in g.query.clauses] == ["right"]
    assert [o.id for o in g.of(g.query.clauses[0].anchors[0]).objects] == [1]
    assert backend.describe()["spelling"] == ["read 'rigth' as 'right'", "read 'trya' as 'tray'"]
    # a slip that hides a colour leaves the reference ambiguous: the fix is taken
    g = backend.ground(scene, "put it left of the blu cylinder")
    assert [o.id for o in g.of(g.query.clauses[0].anchors[0]).objects] == [3]
    assert backend.describe()["spelling"] == ["read 'blu' as 'blue'"]
    # a sentence that reads as written is not changed
    backend.ground(scene, "put it left of the tray")
    assert "spelling" not in backend.describe()


def test_a_sentence_that_still_fails_keeps_its_first_error():
    scene = _scene()
    backend = SymbolicBackend()
    with pytest.raises(ObjectNotFoundError, match="trya"):
        backend.ground(scene, "put it right of the trya and the pinguin")  # one fix is not enough

    def never(text: str) -> None:
        raise ParseError(f"cannot read {text!r}")

    with pytest.raises(ParseError, match="qqqq zzzz"):
        read_with_spelling(never, "qqqq zzzz")


@pytest.mark.parametrize(
    "text, relation, anchor",
    [
        ("put it closer to the tray than to the red cylinder", "near", 1),
        ("place it closer to the tray than it is to the red cylinder", "near", 1),
        ("put it straight above the tray", "above", 1),
        ("put it towards the left of the tray", "left", 1),
        ("put it toward the right side of the red cylinder", "right", 2),
    ],
)
def test_comparatives_and_modifiers(text, relation, anchor):
    g = SymbolicBackend().ground(_scene(), text)
    assert [c.relation for c in g.query.clauses] == [relation]
    assert [o.id for o in g.of(g.query.clauses[0].anchors[0]).objects] == [anchor]


def test_accents_and_full_width_letters_read_as_their_plain_letters():
    from c2fspace.reasoning.symbolic.lexicon import tokenize

    assert tokenize("put it left of the ţray") == ["put", "it", "left", "of", "the", "tray"]
    assert tokenize("PUT IT ŁEFT OF THE TRAY")[2] == "left"
    assert tokenize("ｐｕｔ ｉｔ ｌｅｆｔ of the mug’s rim")[:3] == ["put", "it", "left"]
    g = SymbolicBackend().ground(_scene(), "put it on the ţray’s right")
    assert [c.relation for c in g.query.clauses] == ["right"]
    assert [o.id for o in g.of(g.query.clauses[0].anchors[0]).objects] == [1]
