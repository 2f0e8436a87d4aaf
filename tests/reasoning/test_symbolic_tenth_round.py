"""Issue 12, stop 28: forms found by probing after batch H (data/fresh_sentences_h.txt,
82 / 82 when first run): a side "relative to" an object, "forward of", an ordinal after
the noun, a colour "with the purple colour", shade names on a generic label, alignment
words, "avoiding X", the table's edge left unsaid, a direction qualifier's straight
neighbour, position phrases after a relative pronoun, an appositive "which is below X",
more distance forms, and "far" in a chain that is read in plain meanings."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

from heldout import program, scene  # noqa: E402

from c2fspace.reasoning.symbolic.backend import read_in_scene  # noqa: E402
from c2fspace.reasoning.symbolic.solver import best_region  # noqa: E402


@pytest.mark.parametrize(
    ("text", "want"),
    [
        # p002: blocks in a row at y ~ 240: red 1, green 2, blue cube 3, yellow 4; pink
        # bowl 5 (top left), white bowl 6 (top right), cyan cylinder 7, brown ring 8
        ("put it on the left relative to the white bowl", {"left:6"}),
        ("put it to the left with respect to the cyan cylinder", {"left:7"}),
        ("put it above, relative to the pink bowl", {"above:5"}),
        ("place it lower compared to the ring", {"below:8"}),
        ("move it forward of the cylinder", {"below:7"}),
        ("put it toward the viewer from the cylinder", {"below:7"}),
        ("put it beside the block that is second from the left", {"near:2"}),
        ("put it beside the block which is third from the right", {"near:2"}),
        ("put it left of the rightmost one among the blocks", {"left:4"}),
        ("put it near the item located at the bottom right", {"near:8"}),
        ("put it near the item that is at the bottom right corner", {"near:8"}),
        # an appositive says what the object is, not a second place
        ("put it left of the cylinder, which is below the blue cube", {"left:7"}),
        # a corner after the only ring stays the table's corner too (the ring is there:
        # left of it within that corner holds for both readings)
        (
            "put it left of the ring, which is in the bottom right",
            {"left:8", "inside:T.below", "inside:T.right"},
        ),
        # the pink bowl is up and to the left of the green block, the red block straight left
        ("put it to the right of the thing that is left of the green block", {"right:1"}),
        ("put it to the right of the thing just left of the green block", {"right:1"}),
    ],
)
def test_probe_forms_p002(text: str, want: set[str]) -> None:
    assert program(text, "p002") == frozenset(want)


@pytest.mark.parametrize(
    ("text", "want"),
    [
        # p001: no colour attributes (pixels only): brown bowl 1, orange container 2,
        # teal block 3, blue cube 4, mauve ring 5, green cylinder 6, grey disk 7, yellow
        # ring 8, red block 9
        ("put it near the ring with the purple colour", {"near:5"}),
        ("put it near the block of a dark red colour", {"near:9"}),
        ("put it left of the cube in a blue shade", {"left:4"}),
        # a shade name that fits the object labelled with the noun: that one, before a
        # broader label nearer in shade (the orange "container")
        ("put it next to the tan bowl", {"near:1"}),
        ("put it next to the chocolate bowl", {"near:1"}),
        # the container is the orange one, and a basic word still picks it
        ("put it next to the orange bowl", {"near:2"}),
        ("put it next to the amber bowl", {"near:2"}),
    ],
)
def test_probe_forms_p001(text: str, want: set[str]) -> None:
    assert program(text, "p001") == frozenset(want)


@pytest.mark.parametrize(
    ("text", "want"),
    [
        # 7000: tray 1, jenga 7, duck 9, domino 5, plate 10
        ("Put the duck vertically aligned with the plate, above it.", {"above:10"}),
        ("put the duck aligned horizontally with the domino, to its left", {"left:5"}),
        # objects are always kept off: "avoid X" and "must not touch X" add no place
        ("Put the duck near the plate without touching the tray.", {"near:10"}),
        ("Put the duck near the plate, it must not touch the tray.", {"near:10"}),
        ("put the duck left of the plate and don't let it touch the domino", {"left:10"}),
        (
            "Put the duck to the left of the plate. Make sure it does not touch the tray.",
            {"left:10"},
        ),
        ("put it left of the plate, steering clear of the domino", {"left:10"}),
        ("put the duck next to the plate but not touching it", {"near:10"}),
        # the edge with no owner is the table's
        ("put it near the edge", {"outside:T"}),
        ("put the duck to the left of the plate, near the edge", {"left:10", "outside:T"}),
    ],
)
def test_probe_forms_7000(text: str, want: set[str]) -> None:
    assert program(text, "7000") == frozenset(want)


def test_avoiding_an_object_does_not_move_the_region_across_the_table() -> None:
    sc = scene("7000")
    plain, _ = read_in_scene("put the duck left of the plate", sc)
    avoid, _ = read_in_scene("put the duck left of the plate and avoid the domino", sc)
    a, b = best_region(plain)[1], best_region(avoid)[1]
    assert np.array_equal(a, b)


@pytest.mark.parametrize(
    ("text", "want"),
    [
        # 0000: tray 1, plate 5, domino 7, jenga block 8
        ("put it at double the distance from the plate that the domino is", {"near:5@2(5,7)"}),
        (
            "put it to the right of the domino at double the domino-jenga distance",
            {"right:7@2(7,8)"},
        ),
        (
            "put it left of the domino by the same distance as the jenga block is to its right",
            {"left:7@1(7,8)"},
        ),
        ("put it as far from the plate as from the domino", {"between:5,7"}),
        ("put it as close to the tray as to the domino", {"between:1,7"}),
        (
            "put it the same distance from the plate as the domino is from the tray",
            {"near:5@1(1,7)"},
        ),
        (
            "put the ball right of the plate, separated from it by twice the distance between "
            "the tray and the domino",
            {"right:5@2(1,7)"},
        ),
    ],
)
def test_distance_forms(text: str, want: set[str]) -> None:
    assert program(text, "0000") == frozenset(want)


@pytest.fixture(scope="module")
def peer_tasks():
    import peer_tabletop as pt

    return pt.make_tasks(59, seed=1)


@pytest.mark.parametrize("index", [34, 58])
def test_far_in_a_plainly_read_chain(peer_tasks, index: int) -> None:
    # two chains of the emulated peer benchmark (seed 1) whose bands do not meet, read in
    # plain meanings: task 34 ("... far away from the red column, and a long way from the
    # grey dish") picked a spot beside the other bands, 216 px from the red cylinder (the
    # farther-the-better ramp moves it); task 58 ("far away from the teal bowl but also
    # left of the brown cylinder ...") one 0.34 of the table's diagonal from the bowl
    # (FAR_DIAGONAL keeps it 0.35 away)
    import peer_tabletop as pt

    t = peer_tasks[index]
    g, _ = read_in_scene(t.instruction, t.scene)
    score = best_region(g)[0]
    y, x = np.unravel_index(int(np.argmax(score)), score.shape)
    failed = [
        rel
        for rel, ids in t.clauses
        if not pt.holds(rel, [t.things[i] for i in ids], (x, y), t.table)
    ]
    assert not failed, f"task {index} at {(x, y)}: {failed}"


@pytest.mark.parametrize(
    ("text", "want"),
    [
        # 7002: green bowl 1, purple bowl 2, jenga block 8, blue lego 6
        ("put it below the jenga block's right side", {"below:8", "right:8"}),
        ("put it below the right side of the jenga block", {"below:8", "right:8"}),
        ("put it below the jenga block's right-hand side", {"below:8", "right:8"}),
        ("put it right of the bottom end of the jenga block", {"right:8", "below:8"}),
        ("put it left of the green bowl's top side", {"left:1", "above:1"}),
        (
            "put it below the jenga block's right side and near the blue lego",
            {"below:8", "right:8", "near:6"},
        ),
    ],
)
def test_a_side_of_an_object_after_a_perpendicular_relation(text: str, want: set[str]) -> None:
    assert program(text, "7002") == frozenset(want)


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        # 7002: dominoes 3 (left, middle height), 4 (left, top), 5 (alone on the right)
        ("7002", "put it near the domino that is by itself on the right", {"near:5"}),
        ("7002", "put it near the domino that is not next to the others", {"near:5"}),
        ("7002", "put it between the left two dominoes", {"between:3+4"}),
        # 0005: bears 2 (top) and 3 (bottom), domino 5
        ("0005", "put it near the plush toy on the bottom", {"near:3"}),
        ("0005", "put it near the bear at the back", {"near:2"}),
        ("0005", "put it on the top of the domino", {"inside:5"}),
    ],
)
def test_positions_and_lone_objects(scene_id: str, text: str, want: set[str]) -> None:
    assert program(text, scene_id) == frozenset(want)


@pytest.mark.parametrize(
    ("text", "want"),
    [
        ("put it toward the back right", {"inside:T.above", "inside:T.right"}),
        ("put it in the front-left corner of the table", {"inside:T.below", "inside:T.left"}),
        ("put it on the far left", {"inside:T.left"}),
    ],
)
def test_back_and_front_corners(text: str, want: set[str]) -> None:
    assert program(text, "7001") == frozenset(want)


def test_an_object_at_the_back_left() -> None:
    # 7001: balls 2 (in the box, lower right), 3 (top left), 4 (bottom left)
    assert program("put it near the ball at the back left", "7001") == frozenset({"near:3"})


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        ("0000", "can u put it rite next to the jenga block", {"near:8"}),
        ("0000", "put it rt of the plate", {"right:5"}),
        ("7000", "put it in the red tray on the left side", {"inside:1.left"}),
        ("7000", "put it in the tray on the left half", {"inside:1.left"}),
        ("7000", "put it next to the plate on the left side", {"near:10", "left:10"}),
    ],
)
def test_batch_i_misses(scene_id: str, text: str, want: set[str]) -> None:
    assert program(text, scene_id) == frozenset(want)


@pytest.mark.parametrize(
    ("text", "want"),
    [
        ("put it NW of the ring", {"above:8", "left:8"}),
        ("put it to the SE of the pink bowl", {"below:5", "right:5"}),
        ("put it left-above the ring", {"above:8", "left:8"}),
        ("put it right-below the pink bowl", {"below:5", "right:5"}),
        # "right" before a direction with a space is "directly"
        ("put it right below the pink bowl", {"below:5"}),
        ("put it right above the ring", {"above:8"}),
        ("put it up and to the left from the ring", {"above:8", "left:8"}),
        ("put it towards the north-west of the ring", {"above:8", "left:8"}),
        ("put it near the cyan pipe", {"near:7"}),
        ("put it near the cyan barrel", {"near:7"}),
    ],
)
def test_diagonals_and_cylinder_words(text: str, want: set[str]) -> None:
    assert program(text, "p002") == frozenset(want)


@pytest.mark.parametrize(
    ("text", "want"),
    [
        # 7000: tray 1, domino 5, duck 9, plate 10
        ("Hey, can you place the duck somewhere around the plate's left?", {"left:10"}),
        ("put it around the plate's right side", {"right:10"}),
        ("Put the duck left of where the plate is.", {"left:10"}),
        ("Put the duck where the plate is.", {"inside:10"}),
        ("put it between where the duck is and where the plate is", {"between:10,9"}),
        ("The plate should have the duck on its left.", {"left:10"}),
        ("the tray has to have the duck at its right side", {"right:1"}),
    ],
)
def test_the_place_said_from_the_anchor(text: str, want: set[str]) -> None:
    assert program(text, "7000") == frozenset(want)


@pytest.mark.parametrize(
    ("text", "want"),
    [
        # 0010: dominoes 4 and 5, duck 8, mug 9
        ("put it flanked by the duck and the mug", {"between:8,9"}),
        # three objects are one set (the middle of them all; stop 29)
        ("put it surrounded by the dominoes and the duck", {"between:4+5+8"}),
        ("put it wedged between the duck and the mug", {"between:8,9"}),
    ],
)
def test_between_words(text: str, want: set[str]) -> None:
    assert program(text, "0010") == frozenset(want)


def _food_scene():
    """p001's pixels and masks with food and tableware labels (a scene from another
    domain): bowl 1, pizza 2, cupcake 3, cup 4, donut 5, spoon 6, plate 7, banana 8,
    apple 9."""
    from dataclasses import replace

    sc = scene("p001")
    labels = {
        1: "bowl", 2: "pizza", 3: "cupcake", 4: "cup", 5: "donut", 6: "spoon", 7: "plate",
        8: "banana", 9: "apple",
    }  # fmt: skip
    return replace(sc, objects=[replace(o, label=labels[o.id]) for o in sc.objects])


@pytest.mark.parametrize(
    ("text", "ids"),
    [
        ("put the spoon near the pastry", [{3, 5}, {3}]),
        ("put it left of the sweets", [{3, 5}]),
        ("put the spoon near the fruit on the right", [{8}]),
        ("put it next to the baked good", [{3, 5}, {3}]),
    ],
)
def test_category_words_for_food(text: str, ids: list[set[int]]) -> None:
    g, _ = read_in_scene(text, _food_scene())
    (clause,) = g.query.clauses
    got = {o.id for o in g.of(clause.anchors[0]).objects}
    assert got in ids


def test_the_paper_example_in_a_food_scene() -> None:
    g, _ = read_in_scene(
        "place the spoon to the right of the cupcake at twice the distance between the cup "
        "and the pizza",
        _food_scene(),
    )
    (clause,) = g.query.clauses
    assert clause.relation == "right"
    assert [o.id for o in g.of(clause.anchors[0]).objects] == [3]
    assert clause.distance is not None and clause.distance.factor == 2.0
