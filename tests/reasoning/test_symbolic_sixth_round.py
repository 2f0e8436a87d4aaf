"""Phrasings added in the sixth round (issue 12): alignment ("level with", "in line
with", "at the same height as"), "past X going right", "the side of X facing Y",
"the edge of the table nearest X" (the table's border band), "at the bottom right",
"so the tray is between it and the plate", qualifiers that name a position ("the bear
which is on the right"), a label that is the very word ("the cube" among blocks), and
a relation after the object to move that says where it goes when the object is the
only one of its kind."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

from heldout import canonical, program, scene  # noqa: E402

# scene 0005: bowl #1, teddy bears #2 (top) #3 (bottom right), block #4, domino #5, mug #6
SCENE_0005 = [
    ("put the mug level with the domino, to its left", "left:5"),
    ("place the mug at the same height as the domino but further left", "left:5"),
    ("put the mug in line with the bowl and the domino", "along:5,1"),
    ("put the domino on the side of the bowl facing the mug", "between:1,6 ; near:1"),
    ("put the domino on the mug's side of the bowl", "between:1,6 ; near:1"),
    ("put the mug at the center of the image", "inside:T"),
    ("put the mug off to the left of everything", "left:*"),
    ("put the mug left of the bear which is on the right", "left:3"),
    ("put the mug left of the bear that is on the right", "left:3"),
    ("put the domino at the edge of the table closest to the mug", "outside:T ; near:6"),
    # distances said other ways
    ("put the mug below the domino by the same distance the bears are apart", "below:5@1(2,3)"),
    (
        "put the mug right of the bowl, at the distance separating the bowl and the domino",
        "right:1@1(1,5)",
    ),
    (
        "put the mug so that its distance to the domino equals the distance from the bowl to "
        "the block",
        "near:5@1(1,4)",
    ),
    (
        "place the mug right of the upper bear, the same distance away as the lower bear is "
        "from it",
        "right:2@1(2,3)",
    ),
    ("put the mug above the domino, spaced like the two bears", "above:5@1(2,3)"),
    ("put the mug 2x further from the bowl than the block is", "near:1@2(1,4)"),
    (
        "put the mug to the right of the bowl by an amount equal to the bowl-to-domino distance",
        "right:1@1(1,5)",
    ),
]

# scene p002: blocks #1 red #2 green #4 yellow, blue cube #3, bowls #5 pink #6 white,
# cyan cylinder #7, brown ring #8
SCENE_P002 = [
    ("place the ring level with the yellow block, on its right", "right:4"),
    ("set the cylinder at the same height as the pink bowl", "near:5"),
    ("position the ring roughly in line with the cylinder, above it", "above:7"),
    ("put the red block in line with the green block and the blue cube", "along:3,2"),
    ("put the cylinder just past the yellow block going right", "right:4"),
    ("move the ring to the side of the white bowl facing the yellow block", "between:4,6 ; near:6"),
    ("put the ring midway along the line from the red block to the yellow block", "between:1,4"),
    ("put the ring on the line between the red block and the yellow block", "between:1,4"),
    ("place the ring right above the cube, leaving a small gap", "above:3"),
    # the very label wins over its synonyms; a rank or a plural still counts them all
    ("place the ring above the cube", "above:3"),
    ("put the ring next to the blocks", "near:1+2+3+4"),
    ("put the ring left of the block", "left:1+2+4"),
    ("put it near the cube-like thing", "near:1+2+3+4"),
]

# scene 7000: tray #1, lego bricks #2 #3, block #4, domino #5, cylinder #6, jenga block
# #7, soccer ball #8, duck #9, plate #10
SCENE_7000 = [
    ("put the duck at the edge of the table nearest the ball", "outside:T ; near:8"),
    ("put the duck in the corner near the plate", "outside:T ; near:10"),
    ("put the duck near the edge of the table", "outside:T"),
    ("put the duck on the table edge near the domino", "outside:T ; near:5"),
    ("put the duck at the top left", "inside:T.above ; inside:T.left"),
    ("position the duck at the bottom right, close to the plate",
     "inside:T.below ; inside:T.right ; near:10"),
    # the only duck: "close to the plate" says where it goes, not which duck
    ("put the duck close to the plate in the bottom right corner",
     "inside:T.below ; inside:T.right ; near:10"),
    ("put the duck next to the ball to the left of the plate", "near:8 ; left:10"),
    ("put the duck so the tray is between it and the plate", "along:1,10"),
    ("put the duck near whatever is in the tray", "near:4+6+8"),
    ("grab the rubber duck and drop it off right next to the plate", "near:10"),
    ("put the duck a little way from the tray", "near:1"),
    ("put the duck a good way from the tray", "far:1"),
    ("put the duck where there is the most free space", "inside:T"),
]  # fmt: skip

# scene 7002: bowls #1 green #2 purple, dominoes #3 #4 #5, lego brick #6, cylinder #7,
# jenga block #8
SCENE_7002 = [
    ("put the lego brick below the middle of the table", "inside:T.below"),
    ("put the lego brick just above the center of the image", "inside:T.above"),
    ("put the lego brick in the middle of the dominoes", "between:3+4+5"),
    ("put the lego brick in the centre of the two bowls", "between:1+2"),
    ("put it in the middle of the green bowl", "inside:1"),
]

# scene 7001: box #1, soccer balls #2 (by the box) #3 (top left) #4 (left), domino #5,
# duck #6, plate #7; scene 7003: box #1, cylinder #2 (in the box), soccer ball #3, plate #4
SCENE_7001 = [
    ("put the duck in line with the two left balls, further down", "below:3+4"),
    ("move the duck to the empty corner at the bottom right", "inside:T.below ; inside:T.right"),
    ("put the duck just outside the box on the side facing the plate", "outside:1 ; near:7"),
    ("put the duck next to the box on the side closest to the plate", "near:1 ; near:7"),
]
SCENE_7003 = [
    ("put the ball left of the box, about the same height", "left:1"),
    ("put the plate halfway along the top edge", "inside:T.above"),
    ("put the plate so that it lines up with the ball, below it", "below:3"),
]

# scene 0010: tray #1, blocks #2 blue #3 red (in the tray), dominoes #4 #5, red cylinder
# #6, green lego brick #7, duck #8, yellow mug #9
SCENE_0010 = [
    ("put the mug between the duck and whichever domino is nearer to it", "between:5,8"),
    ("put the mug between the duck and the domino closest to it", "between:5,8"),
    ("put the mug right of the duck's neighbour", "right:5"),
    ("put the mug next to the yellow object other than the mug", "near:8"),
    ("put the mug below the cylinder, which is red", "below:6"),
]

# scene 0004: red bowl #1 (with ball #2), soccer balls #3 #4, yellow blocks #5 #6,
# domino #7, pink lego brick #8
SCENE_0004 = [
    ("the lego: bottom right corner", "inside:T.below ; inside:T.right"),
    ("shift the lego over to the far left side of the table", "inside:T.left"),
    ("put the lego near the bottom edge, under the domino", "below:7 ; inside:T.below"),
]

# a side after a clause beside one object is that object's side (scene 7000)
SIDES_AFTER = [
    ("put it in front of the tray, on the left side", "below:1 ; left:1"),
    ("put the duck next to the plate, on the left side", "near:10 ; left:10"),
    # the left side of the tray's inside since stop 27 (it was the table's left side,
    # which need not meet the tray at all; test_symbolic_ninth_round.py)
    ("put the duck in the tray, on the left side", "inside:1.left"),
    ("put the duck on the left side", "inside:T.left"),
]

# negations, hedges and questions (scene 7000)
HEDGED = [
    ("put the duck next to the plate but not between the plate and the domino", "near:10"),
    ("put the duck anywhere but the tray", "outside:1"),
    ("avoid the tray and put the duck near the plate", "near:10"),
    ("put the duck left of the plate rather than right of it", "left:10"),
    ("put the duck on the right of the plate instead of the left", "right:10"),
    ("place the duck where it won't be in the way of the tray", "far:*"),
    ("could you find a spot for the duck close to the plate?", "near:10"),
    ("any chance you could put the duck by the plate?", "near:10"),
    ("is it possible to put the duck above the plate?", "above:10"),
    ("what about putting the duck next to the domino?", "near:5"),
    # "piece" as a word for any object: the wooden (brown) one is the jenga block
    ("put the duck next to the wooden piece", "near:7"),
    ("put the duck near the purple piece", "near:2"),
]

# short forms and telegraphic instructions (scene 7000)
TELEGRAPHIC = [
    ("tray, left side", "left:1"),
    ("the duck, next to the plate", "near:10"),
    ("1. pick up the duck 2. place it right of the plate", "right:10"),
    ("put the duck left of tray pls", "left:1"),
    ("plz put the duck next 2 the plate", "near:10"),
    ("put the duck to the l.h.s. of the tray", "left:1"),
    ("put the duck to the rhs of the plate", "right:10"),
    ("put the duck abv the plate", "above:10"),
    ("put the duck b/w the plate and the domino", "between:5,10"),
    ("put the duck btwn the plate and the domino", "between:5,10"),
    ("put the duck nxt to the plate", "near:10"),
    ("I'd put the duck to the right of the ball, if I were you", "right:8"),
]

ALL = (
    [("0005", t, e) for t, e in SCENE_0005]
    + [("p002", t, e) for t, e in SCENE_P002]
    + [("7000", t, e) for t, e in SCENE_7000]
    + [("7002", t, e) for t, e in SCENE_7002]
    + [("7000", t, e) for t, e in TELEGRAPHIC]
    + [("7000", t, e) for t, e in HEDGED]
    + [("0010", t, e) for t, e in SCENE_0010]
    + [("0004", t, e) for t, e in SCENE_0004]
    + [("7000", t, e) for t, e in SIDES_AFTER]
    + [("7001", t, e) for t, e in SCENE_7001]
    + [("7003", t, e) for t, e in SCENE_7003]
)


@pytest.mark.parametrize("scene_id, text, expected", ALL)
def test_sixth_round_phrasings(scene_id, text, expected):
    assert program(text, scene_id) == canonical(expected)


def test_a_lego_brick_of_two_keeps_its_qualifier():
    # two lego bricks: "next to the ball" may tell them apart, so it stays a qualifier
    # of the object to move and only "left of the plate" says where it goes
    assert program("move the lego brick next to the ball to the left of the plate", "7000") == (
        canonical("left:10")
    )


def test_the_edge_nearest_an_object_lies_on_that_edge():
    from c2fspace.reasoning.symbolic.grounding import ground_query
    from c2fspace.reasoning.symbolic.parser import parse_instruction
    from c2fspace.reasoning.symbolic.solver import score_field

    sc = scene("7000")
    ball = next(o for o in sc.objects if o.label == "soccer ball")  # (386, 310): bottom nearest
    g = ground_query(
        parse_instruction("put the duck at the edge of the table nearest the ball"), sc
    )
    ys, xs = np.nonzero(score_field(g) >= 0.5)
    assert ys.mean() > ball.centroid[1] + 20  # below the ball, toward the bottom edge
    assert abs(xs.mean() - ball.centroid[0]) < 60


@pytest.mark.parametrize(
    "text",
    [
        # a generated moved-object instruction the "past X going right" rule once broke
        "Place the purple cylinder along the direction from the yellow lego brick to the round "
        "peg furthest to the left, just past the round peg furthest to the left.",
        "next to the plate on the side closest to the ball",
        "put it below the ball on the far left",
        "put it in the top right-hand corner of the table",
    ],
)
def test_rules_leave_these_as_they_were(text):
    from c2fspace.reasoning.symbolic.lexicon import _fold
    from c2fspace.reasoning.symbolic.paraphrases import REWRITES

    folded = _fold(text).lower()
    new_rules = [r for r in REWRITES if r.example in SIXTH_ROUND_EXAMPLES]
    for rule in new_rules:
        assert rule.apply(folded) == folded, rule.example


SIXTH_ROUND_EXAMPLES = {
    "level with the bowl, on its right",
    "at the same height as the bowl but further left",
    "in line with the cylinder, above it",
    "in line with the bowl and the domino",
    "put it level with the bowl",
    "just past the plate going right",
    "on the side of the bowl facing the mug",
    "put it on the mug's side of the bowl",
    "midway along the line from the plate to the ball",
    "position the duck at the bottom right, close to the plate",
    "put the domino at the edge of the table nearest the ball",
    "put the domino near the edge of the table",
}


def test_a_long_run_of_fillers_still_reads():
    # the parser remembers where no clause can start, so each filler is tried once
    # (before, 300 "please" took 8 s: every position was scanned again to the end)
    text = "put the duck left of the tray" + " please" * 300
    assert program(text, "7000") == canonical("left:1")
    assert program("put the duck" + " please" * 300 + " left of the tray", "7000") == (
        canonical("left:1")
    )
