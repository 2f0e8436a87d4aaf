"""Issue 12, stop 29: the misses of batch J (data/fresh_sentences_j.txt, 51 / 70 when
first run): three or more objects for "between" and "in the middle of", a colour list
before one noun, measured lengths around a relation, "X or Y" as two names of one object,
an ordinal after a comma, a second sentence describing an object, "left-hand side", "on
the same side of X as Y", and the robot as the sentence's subject. Also the refiner's
guard against a coarse region smaller than a superpixel."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

from heldout import program, scene  # noqa: E402

from c2fspace.core.errors import ObjectNotFoundError  # noqa: E402
from c2fspace.core.geometry import Ellipse, rasterise_ellipses  # noqa: E402
from c2fspace.core.region import CoarseRegion  # noqa: E402
from c2fspace.reasoning.symbolic.backend import read_in_scene  # noqa: E402
from c2fspace.reasoning.symbolic.solver import best_region  # noqa: E402
from c2fspace.reasoning.symbolic.validators import check_semantic  # noqa: E402
from c2fspace.refinement.refiner import ANCHOR_GROWTH, anchored_selection  # noqa: E402
from c2fspace.refinement.superpixels import SuperpixelIndex  # noqa: E402

# ----------------------------------------------------------------------------- between three


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        # 0000: tray 1, red cylinder 2, blue 3 and green 4 (in the tray), plate 5, ball 6
        ("0000", "put it between the ball, the red can and the tray", {"between:1+2+6"}),
        ("0000", "put it between the ball, the red can, and the tray", {"between:1+2+6"}),
        (
            "0000",
            "set it down in the centre of the ball, the red can and the tray",
            {"between:1+2+6"},
        ),
        (
            "0000",
            "put it in the middle of the domino, the plate and the jenga block",
            {"between:5+7+8"},
        ),
        ("0000", "place it in the space between the three cylinders", {"between:2+3+4"}),
        # p002: blocks red 1, green 2, blue cube 3, yellow 4
        ("p002", "put it between the red, green and blue blocks", {"between:1+2+3"}),
        ("p002", "put it among the red, green, blue and yellow blocks", {"between:1+2+3+4"}),
        # a shape made by the objects is their middle
        (
            "0000",
            "put it at the centre of the triangle formed by the three cylinders",
            {"between:2+3+4"},
        ),
        ("p002", "place it within the area enclosed by the four blocks", {"between:1+2+3+4"}),
        # two still make the two-object ellipse
        ("p002", "put it between the red and green blocks", {"between:1,2"}),
        ("0005", "put the mug in the middle of the two teddies and the domino", {"between:2+3+5"}),
    ],
)
def test_three_or_more_objects_between(scene_id: str, text: str, want: set[str]) -> None:
    assert program(text, scene_id) == frozenset(want)


def _centre(mask: np.ndarray) -> np.ndarray:
    ys, xs = np.nonzero(mask)
    return np.array([xs.mean(), ys.mean()])


def test_the_middle_of_a_triangle_is_near_its_centre() -> None:
    sc = scene("7003")  # black box 1, ball 3 (top right), orange plate 4 (bottom right)
    g, _ = read_in_scene("put it halfway between the black box, the ball and the plate", sc)
    part = best_region(g)[1]
    centres = np.array([sc.object_by_id(i).centroid for i in (1, 3, 4)])
    assert np.linalg.norm(_centre(part) - centres.mean(axis=0)) < 40
    for i in (1, 3, 4):
        assert not (part & sc.object_by_id(i).mask).any()


def test_objects_in_a_row_put_the_middle_in_a_gap_not_on_the_middle_one() -> None:
    sc = scene("p002")
    g, _ = read_in_scene("put it between the red, green and blue blocks", sc)
    part = best_region(g)[1]
    x, y = _centre(part)
    red, green, blue = (sc.object_by_id(i) for i in (1, 2, 3))
    assert red.centroid[0] < x < blue.centroid[0]
    assert abs(y - green.centroid[1]) < 30
    assert not (part & green.mask).any()
    assert abs(x - green.centroid[0]) > 30  # beside the green block, in a gap


def test_the_semantic_check_of_the_middle_of_three() -> None:
    sc = scene("7003")
    g, _ = read_in_scene("put it between the black box, the ball and the plate", sc)
    part = best_region(g)[1]
    assert check_semantic(g, part).passed
    corner = np.zeros_like(part)
    corner[440:470, 10:40] = True  # bottom left, outside the three centres' outline
    assert not check_semantic(g, corner).passed


# ----------------------------------------------------------------------------- lengths


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        ("0000", "The robot should put the ball 10 cm to the left of the domino.", {"left:7"}),
        ("0010", "put it right of the duck by about 20 mm", {"right:8"}),
        ("7000", "put it to the left of the plate, at roughly 15 cm", {"left:10"}),
        ("p002", "put it below the cube, 4 cm or so", {"below:3"}),
        ("0010", "put it right of the duck, about 20 mm away", {"right:8"}),
        # a short measured gap from an object is near it; a long one keeps "away from"
        ("0004", "put it about 5 cm away from the bowl", {"near:1"}),
        ("0004", "put it 2 inches from the domino", {"near:7"}),
        ("0004", "put it a few centimetres away from the bowl", {"near:1"}),
        ("0004", "put it 40 cm away from the bowl", {"far:1"}),
    ],
)
def test_measured_lengths_keep_the_relation(scene_id: str, text: str, want: set[str]) -> None:
    assert program(text, scene_id) == frozenset(want)


# ----------------------------------------------------------------------------- references


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        # 7002: green bowl 1, purple bowl 2; 7003: black box 1
        ("7002", "put it in the purple bowl or dish", {"inside:2"}),
        ("7003", "place the ball inside the box or crate", {"inside:1"}),
        ("0010", "put the block by the mug or the cup", {"near:9"}),
        # the ranking written after the second name closes the whole phrase
        ("p002", "put it near the cube or block closest to the pink bowl", {"near:1"}),
        # the second name is used when the first names nothing here (0000 has no bear)
        ("0000", "put it left of the teddy bear or the plate", {"left:5"}),
        # a colour and an ordinal after a comma: the green block is the second block
        ("p002", "place it above the green block, second from the left", {"above:2"}),
        ("0004", "put it above the yellow block, second from the right", {"above:5"}),
        (
            "0004",
            "put the brick next to the yellow cube on the left hand side of the table",
            {"near:5"},
        ),
        ("0004", "put it next to the yellow block on the left-hand side", {"near:5"}),
    ],
)
def test_names_and_rankings(scene_id: str, text: str, want: set[str]) -> None:
    assert program(text, scene_id) == frozenset(want)


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        # batch K's misses: digits for ordinals, "-ish" after a relation word
        ("0000", "put it next to the 2nd cylinder from the left", {"near:3"}),
        ("0004", "place it right by the 1st yellow block from the left", {"near:5"}),
        ("7001", "place the duck left of the 3rd ball from the right", {"left:4"}),
        ("p002", "place it left of the 4th block from the left", {"left:4"}),
        ("0000", "put it close-ish to the red can", {"near:2"}),
        ("0000", "put it nearish the red can", {"near:2"}),
    ],
)
def test_digit_ordinals_and_ish(scene_id: str, text: str, want: set[str]) -> None:
    assert program(text, scene_id) == frozenset(want)


@pytest.mark.parametrize(
    ("text", "want"),
    [
        # p002: pink bowl 5, white bowl 6, cyan cylinder 7
        ("put it near none of the bowls", {"far:5+6"}),
        ("put it next to neither bowl", {"far:5+6"}),
        # a nudge after a place between two objects keeps that place (no side of either)
        (
            "put the ring halfway between the pink bowl and the cyan cylinder, slightly to the left",
            {"between:5,7"},
        ),
        ("put it right of the cylinder, a little lower", {"right:7", "below:7"}),
    ],
)
def test_none_of_and_a_nudge_after_between(text: str, want: set[str]) -> None:
    assert program(text, "p002") == frozenset(want)


@pytest.mark.parametrize(
    ("text", "want"),
    [
        # 7000: ball 8 in the tray, plate 10 to its right, duck 9 to its left
        ("put it next to the ball, on the side away from the plate", {"near:8", "along:8,10"}),
        ("put it next to the ball on the far side from the plate", {"near:8", "along:8,10"}),
        ("put it beside the ball, on the side farthest from the duck", {"near:8", "along:8,9"}),
        # without a place beside an object first it is still far from it
        ("put it on the side away from the plate", {"far:10"}),
        # the ball stands in the tray: no side of it is away from the tray (far, as before)
        ("put the duck near the ball, on the side away from the tray", {"near:8", "far:1"}),
        ("put it next to the tray, on the side away from the ball", {"near:1", "far:8"}),
        ("put it next to the ball, far from the plate", {"near:8", "far:10"}),
    ],
)
def test_the_side_away_from_an_object_after_a_place_beside_another(
    text: str, want: set[str]
) -> None:
    assert program(text, "7000") == frozenset(want)


def test_an_ordinal_after_a_comma_that_does_not_fit_the_colour_is_an_error() -> None:
    # the yellow block is the rightmost block of p002, not the second from the right
    with pytest.raises(ObjectNotFoundError):
        program("place it above the yellow block, second from the right", "p002")


def test_two_names_that_name_nothing_are_an_error() -> None:
    with pytest.raises(ObjectNotFoundError, match="the scene has"):
        program("put it left of the teddy bear or the duck", "0000")


# ----------------------------------------------------------------------------- sentences


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        ("7003", "put the plate below the football. the ball is on the right.", {"below:3"}),
        ("0000", "grab the domino. put it next to the plate.", {"near:5"}),
        (
            "7003",
            "put it below the football. it should be left of the plate",
            {"below:3", "left:4"},
        ),
        (
            "0005",
            "put it below the domino and above the mug, on the same side",
            {"below:5", "above:6"},
        ),
        ("0005", "put it on the same side of the bowl as the domino", {"near:1", "between:1,5"}),
        ("0000", "robot, put the ball left of the plate", {"left:5"}),
        ("0000", "have the robot place it below the plate", {"below:5"}),
        ("0000", "make the arm put the ball left of the plate", {"left:5"}),
    ],
)
def test_sentences_around_the_place(scene_id: str, text: str, want: set[str]) -> None:
    assert program(text, scene_id) == frozenset(want)


def test_a_sentence_about_another_object_is_still_an_error() -> None:
    from c2fspace.core.errors import ParseError

    with pytest.raises(ParseError, match="understood so far"):
        program("put it below the plate. the ball is left of the tray", "0000")


# ----------------------------------------------------------------------------- refiner guard


def _grid_index(h: int = 60, w: int = 80, cell: int = 10) -> SuperpixelIndex:
    ys, xs = np.mgrid[0:h, 0:w]
    labels = (ys // cell) * (w // cell) + xs // cell
    return SuperpixelIndex.from_labels(labels.astype(np.int64))


def _coarse(e: Ellipse, shape: tuple[int, int]) -> tuple[CoarseRegion, np.ndarray]:
    from c2fspace.refinement.features import coarse_maps

    c = CoarseRegion(ellipses=[e], mask=rasterise_ellipses([e], shape))
    return c, coarse_maps(c)[1]


def test_a_selection_that_swallows_the_table_falls_back_to_the_coarse_superpixels() -> None:
    index = _grid_index()
    coarse, radius = _coarse(Ellipse(35.0, 25.0, 3.0, 1.0, 0.0), index.shape)
    everything = np.ones(index.n, dtype=bool)
    chosen, replaced = anchored_selection(everything, index, coarse, radius)
    assert replaced
    assert chosen[index.labels[25, 35]]
    assert 1 <= chosen.sum() <= 2
    # a selection near the region's size is kept as it is
    near = np.zeros(index.n, dtype=bool)
    near[index.labels[25, 35]] = True
    near[index.labels[25, 45]] = True
    kept, replaced = anchored_selection(near, index, coarse, radius)
    assert not replaced and (kept == near).all()


def test_an_ellipse_thinner_than_a_pixel_still_anchors_its_superpixel() -> None:
    index = _grid_index()
    coarse, radius = _coarse(Ellipse(12.0, 47.0, 0.4, 0.2, 0.0), index.shape)
    chosen, replaced = anchored_selection(np.ones(index.n, bool), index, coarse, radius)
    assert replaced and chosen.sum() == 1 and chosen[index.labels[47, 12]]


def test_the_growth_limit_is_a_multiple_of_the_region() -> None:
    index = _grid_index()
    coarse, radius = _coarse(Ellipse(40.0, 30.0, 12.0, 8.0, 0.0), index.shape)
    area = float((radius <= 1).sum())
    n_ok = int(ANCHOR_GROWTH * area // 100)  # whole 10 x 10 superpixels within the limit
    some = np.zeros(index.n, dtype=bool)
    some[:n_ok] = True
    assert not anchored_selection(some, index, coarse, radius)[1]
    assert anchored_selection(np.ones(index.n, bool), index, coarse, radius)[1]


@pytest.mark.parametrize(
    ("text", "want"),
    [
        # 0010: tray 1, red block 3 (in it), duck 8, mug 9
        ("put it above the tray's top edge", {"above:1"}),
        ("put it above the top edge of the tray", {"above:1"}),
        ("put it just off the tray's left side", {"left:1"}),
        ("put it just off the left side of the tray", {"left:1"}),
        ("put it above the left edge of the tray", {"above:1", "left:1"}),
        ("put it outside the tray, near its bottom edge", {"outside:1", "below:1"}),
        ("put it on the tray's left, near its edge", {"left:1", "near:1"}),
        # the table's edges keep their own reading
        ("put it above the bottom edge of the table", {"inside:T.below"}),
    ],
)
def test_a_side_or_edge_of_an_object_after_a_relation(text: str, want: set[str]) -> None:
    assert program(text, "0010") == frozenset(want)


@pytest.mark.parametrize(
    ("text", "want"),
    [
        ("move the duck two duck-lengths to the right", {"right:8"}),
        ("move the red block 3 cm to the left, please", {"left:3"}),
        ("move the duck further to the right", {"right:8"}),
        ("move the duck a bit up", {"above:8"}),
        ("nudge the mug down a little", {"below:9"}),
        ("shift the duck left", {"left:8"}),
        # "move X to the right" with no amount may mean the table's right, as before
        ("move the duck to the right", {"inside:T.right"}),
    ],
)
def test_a_shift_from_where_the_object_is(text: str, want: set[str]) -> None:
    assert program(text, "0010") == frozenset(want)


@pytest.mark.parametrize(
    "text", ["put it to the left of", "put it next to", "put it left of the plate and near"]
)
def test_a_relation_without_its_object_says_so(text: str) -> None:
    from c2fspace.core.errors import ParseError

    with pytest.raises(ParseError, match="needs an object after it"):
        program(text, "0000")


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        # 0005: bowl 1, domino 5, mug 6; 7000: plate 10
        ("0005", "put it NNE of the domino", {"above:5", "right:5"}),
        ("0005", "put it closest to the camera", {"inside:T.below"}),
        ("0005", "put it as close to me as possible", {"inside:T.below"}),
        # after a noun it still picks that object (the lower bear)
        ("0005", "put it next to the bear closest to the camera", {"near:3"}),
        ("0005", "put it toward me from the bowl", {"below:1"}),
        ("0005", "put it nearer to me than the mug", {"below:6"}),
        ("7000", "i'd like the duck placed to the left side of the plate", {"left:10"}),
        ("7000", "put it to the left side of the table", {"inside:T.left"}),
    ],
)
def test_viewer_words_and_compass_points(scene_id: str, text: str, want: set[str]) -> None:
    assert program(text, scene_id) == frozenset(want)
