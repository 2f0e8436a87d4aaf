"""Issue 12, batches D and E (stop 26): what the fresh batches found
(data/fresh_sentences_d.txt, 97 / 100 when first run; data/fresh_sentences_e.txt, 65 /
74): a pronoun for the object a distance is measured from, a qualifier after
"everything", the harness reading sentences as the reasoner does, a topic or a place
before the command, a sentence that opens with where another object is seen from the
moved one, "left of" after a link that ends in "left", "nearer (to) X than Y", and
"with the two bears on either side"."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from heldout import program  # noqa: E402

from c2fspace.core.errors import ParseError  # noqa: E402
from c2fspace.reasoning.symbolic import parse_instruction  # noqa: E402


@pytest.mark.parametrize(
    ("text", "want"),
    [
        # 0000: plate 5, domino 7, tray 1
        ("put it at the same distance from the plate as the domino is from it", "near:5@1(5,7)"),
        ("put it as far from the plate as the domino is from that one", "near:5@1(5,7)"),
        ("put it left of the plate, as far as the domino is from it", "left:5@1(5,7)"),
        ("put it left of the plate, twice as far as the domino is from it", "left:5@2(5,7)"),
        ("put it left of the plate at the same distance as the domino is from it", "left:5@1(5,7)"),
        # a named object is still read as named
        ("put it left of the plate, as far as the domino is from the tray", "left:5@1(1,7)"),
    ],
)
def test_it_after_a_distance_is_the_object_measured_from(text: str, want: str) -> None:
    assert program(text, "0000") == frozenset({want})


def test_a_pronoun_with_nothing_before_it_is_still_an_error() -> None:
    with pytest.raises(ParseError):
        parse_instruction("put it as far as the domino is from it")


@pytest.mark.parametrize(
    ("text", "want"),
    [
        # 7000: the tray 1 holds the block 4, the cylinder 6 and the ball 8
        ("put it far away from everything in the tray", "far:4+6+8"),
        ("put it far from all the things in the tray", "far:4+6+8"),
        ("put it far from the objects in the tray", "far:4+6+8"),
        ("put it far from everything", "far:*"),
        # the orange brick 3 is the only object near the duck 9
        ("put it far from everything near the duck", "far:3"),
    ],
)
def test_everything_takes_a_qualifier(text: str, want: str) -> None:
    assert program(text, "7000") == frozenset({want})


def test_the_harness_reads_a_typing_slip_as_the_reasoner_does() -> None:
    # "rigth": one swap from "right"; the reasoner reads it only when the sentence fails
    assert program("place the block to the rigth of the bowl", "0004") == frozenset({"right:1"})


@pytest.mark.parametrize(
    ("scene", "text", "want"),
    [
        # a place before the command, a topic before it
        ("0000", "to the right of the domino, please put the cube", {"right:7"}),
        ("0000", "left of the plate, put it", {"left:5"}),
        ("0004", "the pink brick, put it above the leftmost ball", {"above:4"}),
        # where another object is, seen from the moved one
        ("0010", "the tray should be below it", {"above:1"}),
        ("0010", "the tray should be to its left", {"right:1"}),
        ("0010", "the tray should be left of it", {"right:1"}),
        # "should be left" is a link only when no "of" follows
        ("0010", "the mug should be left of the tray", {"left:1"}),
        ("0010", "the mug is left of the tray", {"left:1"}),
        ("0010", "the mug should be left next to the tray", {"near:1"}),
        # comparatives with "nearer"
        ("7003", "put it nearer the plate than the box", {"near:4"}),
        (
            "7003",
            "put it on the right of the box, nearer to the plate than to the box",
            {"right:1", "near:4"},
        ),
        # either side
        ("0005", "put it with the two bears on both sides of it", {"between:2+3"}),
        ("0005", "put it so that the teddies are on either side", {"between:2+3"}),
        ("0005", "place it with the teddies one on each side", {"between:2+3"}),
        ("0005", "put it so that the block in the bowl is to its right", {"left:4"}),
    ],
)
def test_batch_e_forms(scene: str, text: str, want: set[str]) -> None:
    assert program(text, scene) == frozenset(want)


def test_the_subject_still_moves_when_no_pronoun_follows() -> None:
    q = parse_instruction("the cup goes to the left of the plate")
    assert q.target is not None and q.target.noun == "mug"
    q = parse_instruction("the tray should be below it")
    assert q.target is None


@pytest.mark.parametrize(
    ("text", "want"),
    [
        # scene-0000 lists "gray tray #1, ..., blue plate #5, ..., white domino #7"
        ("put it left of tray #1", {"left:1"}),
        ("put it left of #5", {"left:5"}),
        ("put it left of object 5", {"left:5"}),
        ("put it left of number 5", {"left:5"}),
        ("put it between #5 and #7", {"between:5,7"}),
        ("left of the white domino #7", {"left:7"}),
        ("put it left of the container #1", {"left:1"}),
        ("put it 2 cm left of #5", {"left:5"}),
        # an id with a qualifier that holds for it
        ("put it left of the cylinder #3 in the tray", {"left:3"}),
        # a number that is a factor is not an id
        (
            "put it left of the block 3 times the distance between the plate and the tray",
            {"left:8@3(1,5)"},
        ),
    ],
)
def test_objects_by_the_ids_the_scene_lists(text: str, want: set[str]) -> None:
    assert program(text, "0000") == frozenset(want)


@pytest.mark.parametrize(
    ("text", "why"),
    [
        ("put it left of #12", "no object #12"),
        ("put it left of the plate #1", "#1 is gray tray #1, not a plate"),
        ("put it left of the red tray #1", "not red"),
        (
            "put it left of the cylinder #2 in the tray",
            "#2 is red cylinder #2, not inside the tray",
        ),
    ],
)
def test_an_id_that_does_not_fit_is_an_error_that_says_why(text: str, why: str) -> None:
    from c2fspace.core.errors import ObjectNotFoundError

    with pytest.raises(ObjectNotFoundError, match=why):
        program(text, "0000")


@pytest.mark.parametrize(
    ("text", "want"),
    [
        ("Put it to the left of the tray (the grey one)", {"left:1"}),
        ("put it to the left of the plate (the blue one), please", {"left:5"}),
        ("put it left of the tray - the grey one", {"left:1"}),
        ("put it left of the cylinder, the green one, and above the plate", {"left:4", "above:5"}),
        ("put it to the lefthand side of the plate", {"left:5"}),
    ],
)
def test_a_one_phrase_after_an_object_narrows_it(text: str, want: set[str]) -> None:
    assert program(text, "0000") == frozenset(want)


@pytest.mark.parametrize(
    ("scene", "text", "want"),
    [
        # parts of the table said without "of the table"
        ("p002", "put it in the left half", {"inside:T.left"}),
        ("p002", "put it anywhere on the left half", {"inside:T.left"}),
        ("p002", "put it in the top half", {"inside:T.above"}),
        ("p002", "put it near the top", {"inside:T.above"}),
        ("p002", "put it near the center", {"inside:T"}),
        (
            "p002",
            "put it in the lower half, right of the cyan cylinder",
            {"inside:T.below", "right:7"},
        ),
        # a side of an object after "near / close to the"
        ("p002", "put it near the top of the cube", {"above:3"}),
        ("p002", "put it close to the bottom of the white bowl", {"below:6"}),
        ("p002", "put it near the left of the cube", {"left:3"}),
        # every / each: all of them, the cube among the blocks
        ("p002", "put it left of every block", {"left:1+2+3+4"}),
        ("p002", "put it left of each block", {"left:1+2+3+4"}),
        ("0004", "put it far from every ball", {"far:2+3+4"}),
        # collectives
        ("p002", "put it below the row of blocks", {"below:1+2+3+4"}),
        ("p002", "put it between the pair of bowls", {"between:5+6"}),
        # the way from one object to another
        ("0000", "put it halfway to the plate from the ball", {"between:5,6"}),
        ("0000", "put it halfway from the ball to the plate", {"between:5,6"}),
        ("0000", "put it in the nearest free spot to the ball", {"near:6"}),
        # an object's edge said noun first, the picture's edge
        ("0000", "put it on the tray edge", {"near:1"}),
        ("0000", "put it by the tray rim", {"near:1"}),
        ("0000", "place it close to the image border", {"outside:T"}),
        ("0000", "put it on the table edge", {"outside:T"}),
        # the side of an object away from another: past it on the line from the other
        ("7000", "put it on the side of the ball away from the plate", {"along:8,10"}),
    ],
)
def test_sweep_forms(scene: str, text: str, want: set[str]) -> None:
    assert program(text, scene) == frozenset(want)


def test_a_trailing_colour_may_be_the_outer_objects() -> None:
    # scene-0000: the tray (grey) holds the blue cylinder 3 and the green cylinder 4
    assert program("put it to the left of the thing in the tray that is green", "0000") == {
        "left:4"
    }
    assert program("put it to the left of the cylinder in the tray that is blue", "0000") == {
        "left:3"
    }
    # only when the inner reading fails, and the outer one holds: the red cylinder is
    # not in the tray, and no tray is green
    from c2fspace.core.errors import ObjectNotFoundError

    with pytest.raises(ObjectNotFoundError, match="no red tray"):
        program("put it left of the cylinder in the tray that is red", "0000")
    with pytest.raises(ObjectNotFoundError, match="no green tray"):
        program("put it left of the tray that is green", "0000")
