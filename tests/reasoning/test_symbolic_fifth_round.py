"""Phrasings added in the fifth round (issue 12): "opposite" and "across from",
run-together compass words, "whichever ... is nearer", comparatives after "that is",
clock directions, "where the domino is" / "swap", free-space places, "a hand's width",
"hand me ...", and the moved object kept out of the references that name several
objects ("the yellow thing" when the duck itself is yellow)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from heldout import canonical, program  # noqa: E402

# scene 7000: tray #1, lego bricks #2 (purple) #3 (orange), block #4, domino #5,
# cylinder #6, jenga block #7, soccer ball #8, yellow duck #9, yellow plate #10
SCENE_7000 = [
    ("put the duck opposite the plate", "far:10"),
    ("put the duck diagonally opposite the plate", "far:10"),
    ("put the duck across from the plate", "far:10"),
    ("put the duck kitty-corner from the plate", "far:10"),
    ("place the duck to the southwest of the ball", "left:8 ; below:8"),
    ("place the duck northeast of the ball", "right:8 ; above:8"),
    ("put the duck topleft of the ball", "left:8 ; above:8"),
    ("place the duck in the southeastern corner of the table", "inside:T.below ; inside:T.right"),
    ("put the duck next to whichever lego brick is closer to the tray", "near:2"),
    ("put the duck next to whichever of the two lego bricks is nearer to the tray", "near:2"),
    ("put the duck next to the lego brick that is nearer the tray", "near:2"),
    ("put the duck next to the lego brick that is further from the tray", "near:3"),
    ("put the duck next to the yellow thing", "near:10"),
    ("move the duck as far away as possible", "far:*"),  # everything stays whole
    # a filler this round's edits had dropped from words.json (restored)
    ("position the duck close to the ball but not too close", "near:8"),
    ("start by picking up the duck, then put it left of the tray", "left:1"),
    ("would you mind placing the duck above the plate", "above:10"),
    ("I'd appreciate it if you could move the duck above the plate.", "above:10"),
    ("Let's have the duck sit to the left of the blue block.", "left:4"),
    ("Make the duck end up below the orange lego.", "below:3"),
    ("Move the toy duck towards the left edge of the table.", "inside:T.left"),
    ("Put the duck immediately to the right of the tray's right edge.", "right:1"),
    ("Put the duck near the ball, on the side away from the tray.", "near:8 ; far:1"),
    ("Place the duck in the region left of the tray and above the ball.", "left:1 ; above:8"),
    ("Put the duck where it would be left of the cylinder.", "left:6"),
    ("Put the duck a short distance above the domino.", "above:5"),
]

# scene 0005: bowl #1, teddy bears #2 #3, block #4, domino #5, mug #6
SCENE_0005 = [
    ("place the mug at the very top of the table", "inside:T.above"),
    ("put the mug where the domino is", "inside:5"),
    ("put the mug in place of the domino", "inside:5"),
    ("swap the mug with the domino", "inside:5"),
    ("put the mug to the left of the bowl, not too far", "left:1"),
    ("put the mug about a hand's width left of the bowl", "left:1"),
    ("put the mug at the 3 o'clock position of the bowl", "right:1"),
    ("put the mug to the bowl's 9 o'clock", "left:1"),
    ("put the mug at 12 o'clock from the bowl", "above:1"),
    ("put the mug at the bowl's 4 o'clock", "below:1 ; right:1"),
    ("place the mug in the empty area of the table", "inside:T"),
    ("put the mug in an open area", "inside:T"),
    ("put the mug in the free space", "inside:T"),
    ("put the mug diagonally up-right from the block", "above:4 ; right:4"),
    ("put the mug down-left of the block", "below:4 ; left:4"),
    # "set it down" is the verb, not a direction (the generator writes it)
    ("set it down to the left of the block", "left:4"),
    ("set it down right of the domino and on the left of the bowl", "right:5 ; left:1"),
    ("hand me the mug and put it left of the bowl", "left:1"),
    ("grab me the mug and put it left of the bowl", "left:1"),
    ("put the mug on the bowl's right hand side", "right:1"),
]

# scene 0000: tray #1, cylinders #2 (red) #3 (blue) #4 (green), plate #5, ball #6,
# domino #7, jenga block #8
SCENE_0000 = [
    ("Where should the domino go? To the left of the tray.", "left:1"),
    ("is there room for the domino right of the plate?", "right:5"),
    ("put the domino roughly 1/3 of the way from the plate to the ball", "between:5,6"),
    ("put the domino as close to the tray as possible", "near:1"),
    ("put the domino as close as possible to the tray without being in it", "near:1"),
    ("put the domino at the nearest edge of the table", "inside:T.below"),
    ("put the domino near me", "inside:T.below"),
    ("put the domino towards the camera", "inside:T.below"),
    ("put the domino away from the camera", "inside:T.above"),
    ("put the domino further back than the tray", "above:1"),
    # negated colours: the objects of the noun that the colour does not name
    ("put the domino by the cylinder that is not red", "near:3+4"),
    ("put the domino near the cylinder which isn't blue or green", "near:2"),
    ("put the domino near the non-red cylinders", "near:3+4"),
    ("put the domino near any cylinder except the green one", "near:2+3"),
    ("put the domino left of the cylinder that isn't red or blue", "left:4"),
    # shape adjectives from the masks' outlines (no attribute says them)
    ("put the domino near the round white thing", "near:6"),
    ("put the domino near the round object", "near:2+3+4+5+6"),
    ("put the domino near the rectangular thing", "near:1+8"),
    (
        "put the domino left of the tray, then below the plate, and finally right of the ball",
        "left:1 ; below:5 ; right:6",
    ),
]

# scene p002 (peer palette): blocks #1 red #2 green #4 yellow, blue cube #3, bowls #5 pink
# #6 white, cyan cylinder #7, brown ring #8
SCENE_P002 = [
    # an inverse clause after a first one: both hold (before, the first was read as a
    # qualifier of the red block)
    (
        "place the red block left of the green block so the pink bowl is below it",
        "left:2 ; above:5",
    ),
    ("place the red block left of the green block with the pink bowl below it", "left:2 ; above:5"),
    (
        "place the red block left of the green block and the pink bowl is below it",
        "left:2 ; above:5",
    ),
    ("put the red block further from the green block than the yellow block is", "far:2"),
    ("put the red block closer to the pink bowl than the white bowl is", "near:5"),
    ("put the red block above the blue die", "above:3"),
]

ALL = (
    [("7000", t, e) for t, e in SCENE_7000]
    + [("0005", t, e) for t, e in SCENE_0005]
    + [("0000", t, e) for t, e in SCENE_0000]
    + [("p002", t, e) for t, e in SCENE_P002]
)


@pytest.mark.parametrize("scene, text, expected", ALL)
def test_fifth_round_phrasings(scene, text, expected):
    assert program(text, scene) == canonical(expected)
