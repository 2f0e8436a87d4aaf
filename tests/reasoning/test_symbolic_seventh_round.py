"""Phrasings added in the seventh round (issue 12): words after a reference that cannot
be there to tell objects apart say where the object goes ("next to the plate towards
the left" with one plate, "in the tray next to the ball" with one tray, "in the bowl on
top of the ball" when no bowl is on the ball); "towards the bottom (of the picture)"
alone or after a clause; "on its far side"; "so that the tray is between it and the
plate"."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from heldout import canonical, program, scene  # noqa: E402

# scene 7000: tray #1 (holding block #4, cylinder #6 and soccer ball #8), lego bricks
# #2 (top) #3 (left), domino #5, jenga block #7, duck #9, plate #10 (right)
SCENE_7000 = [
    # a position after the one plate: the plate's side, across the relation
    ("put the duck next to the plate towards the left", "near:10 ; left:10"),
    ("put the duck below the plate on the left", "below:10 ; left:10"),
    ("put the duck next to the plate at the top", "near:10 ; above:10"),
    # verbs with particles, the open part of the table, hedged contact
    ("line the duck up with the plate", "near:10"),
    ("tuck the duck in next to the jenga block", "near:7"),
    # (stop 31: "the empty side" is away from everything, as batch N's author read it)
    ("put the duck on the empty side of the table", "far:*"),
    ("put the duck near but not on the plate", "near:10"),
    ("put the duck next to the tray so that it doesn't block the plate", "near:1"),
    # ... but it still picks one of two lego bricks, and "leftmost" stays a rank
    ("put the duck left of the lego brick on the right", "left:2"),
    ("put the duck below the leftmost plate", "below:10"),
    # a relation after the one tray: where in it
    ("put the duck in the tray next to the ball", "inside:1 ; near:8"),
    # no tray is on the ball: on the ball in the tray
    ("put the duck in the tray on top of the ball", "inside:1 ; inside:8"),
    # the plate is too far from the tray's inside for both: the tray (next to the plate)
    ("put the duck in the tray next to the plate", "inside:1"),
    # towards a side of the picture or the table, alone or after a clause
    ("put the duck towards the bottom of the picture", "inside:T.below"),
    ("put the duck towards the left", "inside:T.left"),
    ("put the duck over to the right", "inside:T.right"),
    ("put the duck next to the plate, towards the bottom of the picture", "near:10 ; below:10"),
    ("put the duck next to the plate towards the left of the table", "near:10 ; left:10"),
    ("put the duck toward the bottom of the image from the plate", "below:10"),
    # its sides
    ("put the duck next to the plate on its far side", "near:10 ; above:10"),
    ("put the duck beside the tray by its lower edge", "near:1 ; below:1"),
    # the tray between it and the plate: beyond the tray, seen from the plate
    ("place the duck such that the tray is between it and the plate", "along:1,10"),
    ("put the duck with the tray between it and the plate", "along:1,10"),
]


# scene 7001: orange box #1 holding soccer ball #2 (416, 309); soccer balls #3 (154, 113)
# and #4 (111, 336); domino #5, duck #6, plate #7 (212, 394)
SCENE_7001 = [
    # a corner after one of several balls: the ball nearest that corner
    ("set the domino below the ball in the top left corner", "below:3"),
    ("put the duck next to the ball at the bottom right", "near:2"),
    ("put the duck near the top left ball", "near:3"),
    # ... while after the one plate or the one domino it stays the table's corner
    (
        "put the duck below the plate in the bottom left corner",
        "below:7 ; inside:T.below ; inside:T.left",
    ),
    # a corner word before a noun is the noun's ("the bottom-left ball"), not the table's
    ("put the duck close to the bottom-left ball", "near:4"),
    ("put the duck close to the bottom left ball but not touching it", "near:4"),
    ("put the duck at the bottom right", "inside:T.below ; inside:T.right"),
    # "at" an object: beside it
    ("put the duck at the box", "near:1"),
    ("put the duck at the plate", "near:7"),
]

# scene 0010: tray #1 (holding red block #3), blue block #2, dominoes #4 (lower) #5,
# red cylinder #6, lego brick #7, duck #8, mug #9
SCENE_0010 = [
    # a frame, an opinion or a correction first; a trailing "instead"
    ("in the photo, the duck should go left of the tray", "left:1"),
    ("i think the lego would look nice just above the blue block", "above:2"),
    ("ideally the mug ends up somewhere left of the lego brick", "left:7"),
    ("no wait, put the duck below the tray instead", "below:1"),
    ("put the duck left of the mug, no wait, right of the mug", "right:9"),
    ("let's have the duck above the upper domino", "above:5"),
    ("the lego should sit below and slightly left of the mug", "below:9 ; left:9"),
    ("is there space for the duck to the right of the cylinder? put it there", "right:6"),
    ("put the mug as low as possible", "inside:T.below"),
    ("put the mug below the tray, as far down as possible", "below:1 ; inside:T.below"),
]

# scene 0005: bowl #1, teddy bears #2 (top) #3 (bottom right), block #4, domino #5, mug #6
SCENE_0005 = [
    ("put the mug next to the bear that isn't at the top", "near:3"),
    ("put the mug opposite the domino across the table", "far:5"),
    ("place the domino right of the mug by roughly one mug width", "right:6"),
    # a shift with no object: from where the object is now
    ("put the domino further right", "right:5"),
    ("nudge the mug a little to the left", "left:6"),
    ("put the mug a bit higher", "above:6"),
    # ... but "to the left" alone is the table's left
    ("put the mug to the left", "inside:T.left"),
]

# scene 0004: red bowl #1 holding ball #2; balls #3 #4; yellow blocks #5 (left) #6 (right);
# domino #7; lego brick #8
SCENE_0004 = [
    # "to the right" before a noun is the noun's ("the right yellow block")
    ("put the lego brick halfway from the bowl to the right yellow block", "between:1,6"),
    ("put the lego at the far right edge", "inside:T.right"),
    ("put the lego next to the bowl, on the left side", "near:1 ; left:1"),
]

# scene p001 (labels only, colours in pixels): brown bowl #1, orange container #2, teal
# block #3, blue cube #4, pink ring #5, green cylinder #6, grey disk #7, yellow ring #8,
# red block #9
SCENE_P001 = [
    # a plural of one bowl takes the container too (a broader label of the same kind)
    ("put the yellow circle between the two bowls", "between:1+2"),
    ("put the ring between the bowls", "between:1+2"),
    ("put the ring near the rings", "near:5+8"),
    # "..., no, ...": the correction counts
    ("put the teal block nearest to the orange container... no, next to the brown bowl", "near:1"),
]

# scene 0000: tray #1, cylinders #2 red #3 blue #4 green, plate #5, soccer ball #6,
# domino #7, jenga block #8
SCENE_0000 = [
    ("set the ball down to the left of the tray, roughly halfway to the image border", "left:1"),
    ("put the jenga block to my left of the domino", "left:7"),
    # halfway from where it is: between the ball and the tray
    ("move the ball halfway to the tray", "between:1,6"),
    ("put the ball halfway between itself and the tray", "between:1,6"),
    ("put the ball halfway between the plate and the tray", "between:1,5"),
    (
        "position the jenga block right next to the domino, towards the bottom of the picture",
        "near:7 ; below:7",
    ),
    # the camera's side, a centred relation, an adverb of manner, "near where X are"
    ("put the domino next to the plate, but on the side away from the camera", "near:5 ; above:5"),
    ("position the ball right in front of the tray, centred", "below:1"),
    ("place the domino snugly between the tray and the plate", "between:1,5"),
    ("put the ball near where the plate is", "near:5"),
    ("put the domino just left of center", "inside:T.left"),
    # the table's border far from an object
    ("place the ball in the corner furthest from the tray", "outside:T ; far:1"),
    ("put the ball on the side of the table away from the tray", "outside:T ; far:1"),
]

# scene 7002: bowls #1 green (279, 165) #2 purple (402, 98), dominoes #3 #4 #5, lego
# brick #6 (480, 397), cylinder #7, jenga block #8
SCENE_7002 = [
    # "closer to it": to the object being moved
    ("put the lego in whichever bowl is closer to it", "inside:1"),
    ("put the lego in the bowl closest to it", "inside:1"),
    ("put the lego next to whichever domino is nearer to it", "near:5"),
    ("put the lego roughly where the two bowls meet", "between:1+2"),
    # the lone one: farthest from every other object (the domino on the right)
    ("put the lego near the domino that's all by itself", "near:5"),
    ("put the lego left of the domino on its own", "left:5"),
    ("put the lego above the isolated domino", "above:5"),
]

ALL = (
    [("7000", t, e) for t, e in SCENE_7000]
    + [("7001", t, e) for t, e in SCENE_7001]
    + [("0010", t, e) for t, e in SCENE_0010]
    + [("0005", t, e) for t, e in SCENE_0005]
    + [("0004", t, e) for t, e in SCENE_0004]
    + [("p001", t, e) for t, e in SCENE_P001]
    + [("0000", t, e) for t, e in SCENE_0000]
    + [("7002", t, e) for t, e in SCENE_7002]
)


@pytest.mark.parametrize("scene_id, text, expected", ALL)
def test_seventh_round_phrasings(scene_id, text, expected):
    assert program(text, scene_id) == canonical(expected)


def test_an_unmet_qualifier_that_says_where_is_still_reported():
    # "the domino in the tray": no domino is in it, and "left of" is no container's
    from c2fspace.core.errors import ObjectNotFoundError

    with pytest.raises(ObjectNotFoundError, match="no domino inside the tray"):
        program("put the duck left of the domino in the tray", "7000")


def test_far_in_a_chain_is_as_far_as_the_other_clauses_allow():
    # the jenga block (541, 303) is on the right: the right side's part farthest from it,
    # not a contradiction with the farthest spot on the whole table (the top left)
    import numpy as np

    from c2fspace.reasoning.symbolic.grounding import ground_query
    from c2fspace.reasoning.symbolic.parser import parse_instruction
    from c2fspace.reasoning.symbolic.solver import score_field

    sc = scene("0000")
    text = "put the ball somewhere on the right side of the table, away from the jenga block"
    ys, xs = np.nonzero(score_field(ground_query(parse_instruction(text), sc)) >= 0.5)
    assert xs.min() > sc.width / 2
    assert np.hypot(xs - 541, ys - 303).min() > 120
