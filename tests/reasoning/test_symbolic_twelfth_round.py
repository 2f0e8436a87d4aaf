"""Issue 12, stop 30: the misses of batch L (data/fresh_sentences_l.txt, 56 / 69 when
first run): run-together words and typed contractions ("infront", "thats"), a compass
point as a side of an object ("the plate's west", "due east of"), "kitty-corner from X,
down and to the left", a table edge as the second anchor of "between", a container's
corner after a comma ("on the tray, top left"), "the thing that looks like a duck", and a
correction of the side ("not on the left of the mug but on its right", "no wait, to its
right")."""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

from heldout import program, scene  # noqa: E402

from c2fspace.core.errors import ReasoningError  # noqa: E402
from c2fspace.pipeline import Grounder  # noqa: E402
from c2fspace.reasoning.symbolic.backend import read_in_scene  # noqa: E402
from c2fspace.reasoning.symbolic.solver import best_region, table_edge_gap  # noqa: E402
from c2fspace.reasoning.symbolic.validators import check_semantic  # noqa: E402


def _centre(mask: np.ndarray) -> np.ndarray:
    ys, xs = np.nonzero(mask)
    return np.array([xs.mean(), ys.mean()])


# ----------------------------------------------------------------------------- words


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        # 0000: tray 1, red cylinder 2, blue 3 and green 4 (in the tray), plate 5, ball 6,
        # domino 7, jenga block 8
        ("0000", "put it infront of the domino", {"below:7"}),
        ("0000", "put it inbetween the plate and the domino", {"between:5,7"}),
        ("0004", "put it just above the yellow block thats on the right", {"above:6"}),
        ("0000", "dont put it near the tray", {"far:1"}),
        ("0000", "put it to the plate's west", {"left:5"}),
        ("0000", "put it at the plate's north", {"above:5"}),
        ("0004", "put it due east of the domino", {"right:7"}),
        ("0000", "put it kitty-corner from the plate, down and to the left", {"below:5", "left:5"}),
        ("0000", "put it diagonally from the plate, left and up", {"above:5", "left:5"}),
        ("0000", "put it diagonally to the right of the plate", {"right:5"}),
        ("7000", "put it to the right of the thing that looks like a duck", {"right:9"}),
        ("0010", "put it on the tray, top left", {"inside:1.above.left"}),
        ("0000", "put it so that it lines up with the domino vertically, above it", {"above:7"}),
        ("0000", "put it in line with the plate horizontally, to its left", {"left:5"}),
        ("0010", "put it in the tray, bottom right corner", {"inside:1.below.right"}),
    ],
)
def test_typed_words_compass_sides_and_corners(scene_id: str, text: str, want: set[str]) -> None:
    assert program(text, scene_id) == want


@pytest.mark.parametrize(
    ("text", "want"),
    [
        # 0005: bowl 1, bears 2 (top) and 3, block 4, domino 5, mug 6
        ("put it not on the left of the mug but on its right", {"right:6"}),
        ("put it not to the left of the mug but rather to the right of it", {"right:6"}),
        ("put it on the left of the mug, no wait, to its right", {"right:6"}),
        ("put it below the mug, sorry, on its right", {"right:6"}),
        # a second object keeps the negation as a constraint of its own
        ("put it not near the bowl but next to the mug", {"far:1", "near:6"}),
    ],
)
def test_a_correction_of_the_side(text: str, want: set[str]) -> None:
    assert program(text, "0005") == want


# ----------------------------------------------------------------------------- table edge


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        ("0000", "put it between the plate and the right edge of the table", {"between:5,T.right"}),
        ("0000", "put it between the plate and the table's right edge", {"between:5,T.right"}),
        ("0010", "put it between the left edge of the table and the duck", {"between:8,T.left"}),
        (
            "7003",
            "put it between the plate and the bottom edge of the table",
            {"between:4,T.below"},
        ),
        ("0000", "put it between the domino and the bottom of the table", {"between:7,T.below"}),
        (
            "0010",
            "put it in the gap between the duck and the left side of the table",
            {"between:8,T.left"},
        ),
        # no side said: the side nearest the object
        ("0000", "put it between the domino and the edge of the table", {"between:7,T"}),
        ("0000", "put it between the plate and the table edge", {"between:5,T"}),
    ],
)
def test_a_table_edge_as_an_anchor_of_between(scene_id: str, text: str, want: set[str]) -> None:
    assert program(text, scene_id) == want


@pytest.mark.parametrize(
    ("scene_id", "text", "obj_id", "side"),
    [
        ("0000", "put it between the plate and the right edge of the table", 5, "right"),
        ("0010", "put it between the duck and the left edge of the table", 8, "left"),
        ("7003", "put it between the plate and the bottom edge of the table", 4, "bottom"),
        ("0000", "put it between the domino and the edge of the table", 7, "bottom"),
    ],
)
def test_the_region_lies_in_the_gap_between_the_object_and_the_edge(
    scene_id: str, text: str, obj_id: int, side: str
) -> None:
    sc = scene(scene_id)
    g, _ = read_in_scene(text, sc)
    part = best_region(g)[1]
    x, y = _centre(part)
    x0, y0, x1, y1 = sc.object_by_id(obj_id).bbox
    h, w = sc.shape
    if side == "right":
        assert x1 < x < w and abs(y - (y0 + y1) / 2) < 40
    elif side == "left":
        assert 0 < x < x0 and abs(y - (y0 + y1) / 2) < 40
    else:
        assert y1 < y < h and abs(x - (x0 + x1) / 2) < 40
    assert not (part & sc.object_by_id(obj_id).mask).any()
    assert check_semantic(g, part).passed


def test_the_semantic_check_of_a_gap_to_the_edge_rejects_the_far_side() -> None:
    sc = scene("0000")
    g, _ = read_in_scene("put it between the plate and the right edge of the table", sc)
    (ax, ay), (bx, by) = table_edge_gap(g, g.query.clauses[0])
    assert bx == sc.shape[1] - 1 and ax < bx and ay == by
    wrong = np.zeros(sc.shape, dtype=bool)
    wrong[100:130, 300:330] = True  # left of the plate
    assert not check_semantic(g, wrong).passed


def test_the_table_edge_needs_exactly_one_object() -> None:
    sc = scene("0000")
    g, _ = read_in_scene("put it between the plate and the right edge of the table", sc)
    clause = g.query.clauses[0]
    edge = next(r for r in clause.anchors if g.of(r).table)
    with pytest.raises(ReasoningError, match="exactly one object"):
        table_edge_gap(g, replace(clause, anchors=(edge, edge)))


def test_a_plural_before_the_edge_is_between_them_and_at_the_edge() -> None:
    # "between the yellow blocks and the right edge": between the two, at the table's right
    text = "put it between the yellow blocks and the right edge of the table"
    assert program(text, "0004") == {"between:5+6", "inside:T.right"}


# ----------------------------------------------------------------------------- batch M


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        # p001: cylinder 6 and disk 7; "disc" is the disk's own word, not the cylinder's
        ("p001", "put it left of the disc", {"left:7"}),
        ("p001", "put it left of the disk", {"left:7"}),
        ("p001", "put it above the grey oval", {"above:7"}),
        # "in the middle of the table" says more than "on the table": it is kept
        (
            "0000",
            "put the ball in the middle of the table but not in the tray",
            {"inside:T", "outside:1"},
        ),
        ("0000", "put the ball on the table next to the domino", {"near:7"}),
    ],
)
def test_spelling_variants_shapes_and_the_middle_of_the_table(
    scene_id: str, text: str, want: set[str]
) -> None:
    assert program(text, scene_id) == want


def test_the_middle_of_the_table_outside_the_tray_is_off_the_tray() -> None:
    sc = scene("0000")  # the tray lies in the middle of the table
    g, _ = read_in_scene("put the ball in the middle of the table but not in the tray", sc)
    part = best_region(g)[1]
    tray = sc.object_by_id(1)
    assert part.any() and not (part & tray.mask).any()
    x, y = _centre(part)
    assert np.hypot(x - 320, y - 240) < 200


# ----------------------------------------------------------------------------- plain far


def test_far_relaxed_by_the_rest_of_a_chain_keeps_a_third_of_the_table() -> None:
    """A six-clause peer task whose bands do not meet: "far from the grey dish" is
    relaxed to what the other clauses allow, but never below a third of the table's
    diagonal from the dish where the rest still leaves room (its plain meaning)."""
    import peer_tabletop as pt

    task = pt.make_tasks(35, 1)[34]
    assert task.instruction.startswith("put the brown ring in between the brown bowl")
    # the coarse stage's own reading, with the moved brown ring identified by the Grounder
    part = Grounder.default(refine=False).ground(task.scene, task.instruction).coarse.support
    assert part is not None and part.any()
    ys, xs = np.nonzero(part)
    held = [
        all(
            pt.holds(rel, [task.things[i] for i in ids], (x, y), task.table)
            for rel, ids in task.clauses
        )
        for x, y in zip(xs[::7], ys[::7], strict=True)
    ]
    assert np.mean(held) >= 0.8


def test_an_object_against_the_edge_leaves_no_gap_and_says_so() -> None:
    from c2fspace.core.scene import Scene, SceneObject
    from c2fspace.reasoning.symbolic.solver import clause_field

    mask = np.zeros((100, 140), dtype=bool)
    mask[40:60, 120:140] = True  # flush with the image's right border
    sc = Scene(image=np.zeros((100, 140, 3), np.uint8), objects=[SceneObject(mask, "block", id=1)])
    g, _ = read_in_scene("put it between the block and the right edge of the table", sc)
    with pytest.raises(ReasoningError, match="touches the table's edge"):
        clause_field(g, g.query.clauses[0])
