"""Issue 12, batch G (stop 27): what the fresh batch found (data/fresh_sentences_g.txt,
74 / 79 when first run) and the failures listed at the end of stop 26: a hedge before
the verb ("let's try putting"), places offered as alternatives ("... or maybe below
it"), a correction whose new place names the old one's object ("..., no wait, right of
it"), "the lower of the two X", "the X in the middle (of the table)" against "the middle
X", "the X that is not in the box and is lower", "beyond X" with no viewpoint, and a
part of a container's interior ("in the top left corner of the tray")."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

from heldout import program, scene  # noqa: E402

from c2fspace.core.errors import ParseError  # noqa: E402
from c2fspace.reasoning.symbolic import parse_instruction  # noqa: E402
from c2fspace.reasoning.symbolic.backend import read_in_scene  # noqa: E402
from c2fspace.reasoning.symbolic.query import Clause, Reference  # noqa: E402
from c2fspace.reasoning.symbolic.resolve import container_interior, interior_part  # noqa: E402
from c2fspace.reasoning.symbolic.solver import solve  # noqa: E402
from c2fspace.reasoning.symbolic.validators import check_semantic  # noqa: E402


@pytest.mark.parametrize(
    "text",
    [
        "let's try putting the ball just to the right of the tray",
        "try putting it to the right of the tray",
        "let me try placing it right of the tray",
        "we could try putting it right of the tray",
        "perhaps put it right of the tray",
        "i think it should go right of the tray",
    ],
)
def test_a_hedge_before_the_verb_is_filler(text: str) -> None:
    # 0000: the tray is 1
    assert program(text, "0000") == frozenset({"right:1"})


@pytest.mark.parametrize(
    "text",
    [
        "put it left of the plate, or maybe below it",
        "put it left of the plate... or perhaps below the tray",
        "put it left of the plate or else near the ball",
        "put it left of the plate, alternatively below it",
    ],
)
def test_the_first_of_the_places_offered_is_used(text: str) -> None:
    g, _ = read_in_scene(text, scene("0000"))
    assert program(text, "0000") == frozenset({"left:5"})
    assert any("first of the places offered" in n for n in g.query.notes)


@pytest.mark.parametrize(
    ("text", "want"),
    [
        ("put it left of the plate, no wait, right of it", "right:5"),
        ("put it left of the plate. no, right of it", "right:5"),
        ("put it left of the plate, or rather below it", "below:5"),
        ("put the ball left of the plate - actually, on second thought, right of it", "right:5"),
        ("put it left of the plate, scratch that, below it", "below:5"),
        # the new place names its own object: the rewrite drops the old words as before
        ("put it left of the plate, sorry, I mean below the tray", "below:1"),
        ("no wait, put the duck below the tray instead", "below:1"),
    ],
)
def test_a_correction_keeps_what_it_refers_to(text: str, want: str) -> None:
    assert program(text, "0000") == frozenset({want})


def test_a_correction_is_reported_as_taken_back() -> None:
    q = parse_instruction("put it left of the plate, no wait, right of it")
    assert [c.relation for c in q.clauses] == ["right"]
    assert any("taken back" in n and "left of the plate" in n for n in q.notes)


@pytest.mark.parametrize(
    ("text", "want"),
    [
        # 0004: the yellow blocks 5 (upper, left) and 6 (lower, right)
        ("set the domino near the lower of the two yellow blocks", "near:6"),
        ("put it near the upper of the yellow blocks", "near:5"),
        # a side noun still makes it a side of the object
        ("put it next to the top of the domino", "above:7"),
    ],
)
def test_the_lower_of_two_is_a_pick_not_a_side(text: str, want: str) -> None:
    assert program(text, "0004") == frozenset({want})


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        # 0004: balls 2 (in the bowl, top right), 3 (right) and 4 (nearest the middle)
        ("0004", "put it right of the ball in the middle", "right:4"),
        ("0004", "put it right of the ball in the centre", "right:4"),
        ("0004", "put it right of the ball in the middle of the table", "right:4"),
        # "the middle ball" ranks the balls across the picture (7001: 4, 3, 2 by x)
        ("7001", "put it near the middle ball", "near:3"),
        # a row of four blocks (p002): the median one across it
        ("p002", "put it below the middle block", "below:3"),
    ],
)
def test_in_the_middle_is_nearest_the_tables_middle(scene_id: str, text: str, want: str) -> None:
    assert program(text, scene_id) == frozenset({want})


def test_the_middle_of_the_table_after_the_moved_object_still_says_where() -> None:
    assert program("put the ball in the middle of the table", "0000") == frozenset({"inside:T"})
    assert program("put it near the tray on the left of the table", "0000") == frozenset(
        {"near:1", "inside:T.left"}
    )


@pytest.mark.parametrize(
    ("text", "want"),
    [
        # 7001: the balls 3 (top left) and 4 (bottom left) are outside the box 1
        ("put it to the left of the ball that is not in the box and is lower", "left:4"),
        ("put it to the left of the ball that is not in the box and is higher", "left:3"),
        ("put it near the ball that isn't in the box and is closest to the plate", "near:4"),
    ],
)
def test_a_relative_clause_goes_on_after_and(text: str, want: str) -> None:
    assert program(text, "7001") == frozenset({want})


def test_beyond_with_no_viewpoint_is_the_far_side() -> None:
    # from the camera above the robot: away from it, toward the top of the picture
    assert program("place it beyond the plate", "0000") == frozenset({"above:5"})
    assert program("put it past the tray", "0000") == frozenset({"above:1"})
    # a moved object named: past the plate coming from it, as before
    assert program("move the domino past the plate", "0000") == frozenset({"along:5,7"})


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        ("0000", "put it in the top left corner of the tray", "inside:1.above.left"),
        ("0000", "put it in the tray's bottom right corner", "inside:1.below.right"),
        ("0000", "put it into the right half of the tray", "inside:1.right"),
        ("0000", "put it in the left part of the tray", "inside:1.left"),
        ("0000", "put it inside the tray, in the top left corner", "inside:1.above.left"),
        ("0000", "put it in the tray, towards the bottom", "inside:1.below"),
        ("0000", "put it in the tray and to the left of it", "inside:1.left"),
        ("0000", "put it in the tray on the left", "inside:1.left"),
        ("0005", "put it in the bowl on the right", "inside:1.right"),
        ("0004", "put it in the bowl, on its left side", "inside:1.left"),
    ],
)
def test_a_part_of_a_containers_inside(scene_id: str, text: str, want: str) -> None:
    assert program(text, scene_id) == frozenset({want})


@pytest.mark.parametrize(
    ("text", "want"),
    [
        # the table's parts stay the table's
        ("put it in the left part of the table", {"inside:T.left"}),
        ("put it in the top left corner", {"inside:T.above", "inside:T.left"}),
        # another object's place after "in the tray" stays a clause of its own
        ("put it in the tray, near the plate", {"inside:1", "near:5"}),
        # "on the left side of X" is beside it, as before
        ("put it on the left side of the tray", {"left:1"}),
    ],
)
def test_what_is_not_a_part_of_a_container(text: str, want: set[str]) -> None:
    assert program(text, "0000") == frozenset(want)


def test_the_region_lies_in_that_part_of_the_tray() -> None:
    sc = scene("0000")
    tray = next(o for o in sc.objects if o.id == 1)
    inner = container_interior(tray)
    ys, xs = np.nonzero(inner)
    mx, my = (xs.min() + xs.max()) / 2, (ys.min() + ys.max()) / 2
    for text, sx, sy in (
        ("put it in the top left corner of the tray", -1, -1),
        ("put it in the tray's bottom right corner", 1, 1),
    ):
        g, _ = read_in_scene(text, sc)
        region = solve(g).part
        ry, rx = np.nonzero(region)
        assert region.any()
        assert float(inner[region].mean()) > 0.9  # in the tray
        assert np.sign(rx.mean() - mx) == sx and np.sign(ry.mean() - my) == sy
        assert check_semantic(g, region).passed
        # the same region fails the opposite corner's check
        other = (
            text.replace("top left", "bottom right")
            if sx < 0
            else text.replace("bottom right", "top left")
        )
        g2, _ = read_in_scene(other, sc)
        assert not check_semantic(g2, region).passed


def test_interior_part_is_the_quarter_of_the_interior() -> None:
    tray = next(o for o in scene("0000").objects if o.id == 1)
    inner = container_interior(tray)
    quarter = interior_part(tray, ("above", "left"))
    assert quarter.any() and not (quarter & ~inner).any()
    halves = interior_part(tray, ("left",)) | interior_part(tray, ("right",))
    assert (halves == inner).all()
    assert (interior_part(tray, ()) == inner).all()


def test_only_inside_takes_a_part() -> None:
    tray = Reference("tray", text="the tray")
    with pytest.raises(ParseError, match="only 'inside' takes a part"):
        Clause("left", (tray,), part=("above",))
    with pytest.raises(ParseError):
        Clause("inside", (tray,), part=("left", "right"))
    assert Clause("inside", (tray,), part=("above", "left")).to_dict()["part"] == [
        "above",
        "left",
    ]


@pytest.mark.parametrize(
    ("text", "want"),
    [
        # 0000: tray 1, plate 5, ball 6, domino 7
        ("move it toward the plate a bit", {"near:5"}),
        ("slide it over towards the plate", {"near:5"}),
        ("move it away from the tray towards the plate", {"far:1", "near:5"}),
        # with the object to move named, the direction from it as before
        ("move the domino towards the plate", {"along:5,7"}),
        # a "one" phrase after either object of a between pair
        ("put it between the plate and the tray, the grey one", {"between:1,5"}),
        ("put it between the plate and the tray (the grey one)", {"between:1,5"}),
        ("put it between the plate, the blue one, and the tray", {"between:1,5"}),
        # an end or side of the table chosen by an object: the border band near it
        ("put it at the end of the table closest to the domino", {"outside:T", "near:7"}),
        ("put it at the side of the table nearest the domino", {"outside:T", "near:7"}),
        ("put it at the end of the table farthest from the domino", {"outside:T", "far:7"}),
        # a corner said noun first, like "the tray edge"
        ("put it at the tray corner", {"near:1"}),
    ],
)
def test_stop_26_failures_that_read_now(text: str, want: set[str]) -> None:
    assert program(text, "0000") == frozenset(want)


def test_a_one_phrase_that_fits_nothing_is_still_an_error() -> None:
    from c2fspace.core.errors import ObjectNotFoundError

    with pytest.raises(ObjectNotFoundError, match="no red tray"):
        program("put it between the plate and the tray, the red one", "0000")


@pytest.mark.parametrize(
    ("text", "want"),
    [
        # 0000: tray 1, red cylinder 2, plate 5, ball 6, domino 7
        ("put it so that it touches the plate", {"near:5"}),
        ("put it so it just touches the plate", {"near:5"}),
        ("put it anywhere on the table except near the tray", {"far:1"}),
        ("put it anywhere on the table except in the tray", {"outside:1"}),
        ("put it to the plate's immediate left", {"left:5"}),
        ("put it flush against the tray's right side", {"right:1"}),
        ("put it inside the tray's left half", {"inside:1.left"}),
        ("put it in the tray's top left quarter", {"inside:1.above.left"}),
        ("put it on the plate's left half", {"inside:5.left"}),
        ("put it on the left half of the plate", {"inside:5.left"}),
        # a side is still beside it
        ("put it on the tray's left side", {"left:1"}),
        ("put it on the left side of the plate", {"left:5"}),
        ("put it near the red capsule", {"near:2"}),
        ("put it near the black and white ball", {"near:6"}),
        ("put it near the white and black domino", {"near:7"}),
    ],
)
def test_probe_forms(text: str, want: set[str]) -> None:
    assert program(text, "0000") == frozenset(want)


def test_black_and_white_before_a_plural_is_still_two_colours() -> None:
    from c2fspace.core.errors import ObjectNotFoundError

    with pytest.raises(ObjectNotFoundError, match="no black"):
        program("put it between the black and white balls", "0004")


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        # p002, a row: red 1, green 2, blue cube 3, yellow 4 blocks; "block" is 1, 2, 4
        ("p002", "put it right of the block to the right of the green block", {"right:4"}),
        ("0004", "put it below the ball to the left of the domino", {"below:4"}),
        # with one tray the direction is a second place, as before
        ("0000", "put it left of the tray below the plate", {"left:1", "below:5"}),
        # and when it narrows to no single object
        ("0004", "put it below the ball right of the domino", {"below:2+3+4", "right:7"}),
    ],
)
def test_a_direction_right_after_an_anchor_may_say_which(
    scene_id: str, text: str, want: set[str]
) -> None:
    assert program(text, scene_id) == frozenset(want)


def test_the_object_in_a_direction_is_the_one_beside_it_when_clearly_nearer() -> None:
    # p002: red (x 119) and green (x 230) blocks both lie left of the blue cube (x 339)
    assert program("put it below the block that is left of the blue cube", "p002") == frozenset(
        {"below:2"}
    )
    # yellow (x 450): green 220 px and red 331 px away, neither clearly the one beside it
    assert program("put it below the block that is left of the yellow block", "p002") == (
        frozenset({"below:1+2"})
    )


@pytest.mark.parametrize(
    ("text", "want"),
    [
        # 7000: red tray 1 (holds the block 4, the cylinder 6 and the ball 8), jenga 7,
        # duck 9, plate 10
        ("put it adjacent to the wooden plank", {"near:7"}),
        ("put it off to the side of the yellow dish", {"near:10"}),
        ("put it abutting the crate", {"near:1"}),
        # a container word never names a block (box's kindred noun)
        ("put it near the crate", {"near:1"}),
        (
            "move the blue block out of the tray and put it next to the plate",
            {"outside:1", "near:10"},
        ),
        ("take the ball out of the tray and place it left of the duck", {"outside:1", "left:9"}),
        (
            "remove the cylinder from the tray, putting it below the plate",
            {"outside:1", "below:10"},
        ),
        ("take it out of the tray and put it left of the duck", {"outside:1", "left:9"}),
        ("pick up the ball and put it next to the plate", {"near:10"}),
    ],
)
def test_pybullet_table_forms(text: str, want: set[str]) -> None:
    assert program(text, "7000") == frozenset(want)
