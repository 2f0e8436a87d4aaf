"""Phrasings added after the third round (issue 12): the clause that names the other
object first ("so that the bowl is to its left"), "among", "near the middle of",
"towards the bottom of", "to end up", "in the space to the left of"."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from heldout import canonical, program  # noqa: E402

# scene 0004: bowl #1, soccer balls #2-#4, yellow blocks #5 #6, domino #7, lego brick #8
CASES = [
    ("position it so that the bowl is to its left", "right:1"),
    ("place it such that the bowl is on its right", "left:1"),
    ("put it where the bowl is to the left of it", "right:1"),
    ("place the domino with the bowl to its right", "left:1"),
    ("put it so the lego sits above it", "below:8"),
    ("put it with the bowl behind it", "below:1"),
    ("put it so that it is left of the bowl", "left:1"),  # the old form still reads
    ("I want the domino to end up left of the bowl", "left:1"),
    ("put it in the space to the left of the bowl", "left:1"),
    ("put it towards the bottom of the table", "inside:T.below"),
    ("put it near the middle of the table", "inside:T"),
    ("put it close to the centre of the table", "inside:T"),
    ("put it among the balls", "between:2+3+4"),
    ("put it closer to the bowl than to the lego", "near:1"),
    ("Let's put the domino to the left of the bowl.", "left:1"),
    ("First pick up the domino. Then place it left of the bowl.", "left:1"),
    ("put it at equal distance to the bowl and the lego", "between:1,8"),
    ("put it equally far from the bowl and the lego", "between:1,8"),
    ("put it a tad to the left of the bowl", "left:1"),
    ("put it just a smidge above the bowl", "above:1"),
    ("put it left-ish of the bowl", "left:1"),
    ("put it way to the right of the bowl", "right:1"),
    ("put it somewhat near the bowl", "near:1"),
    ("put it at least 50 px away from the bowl", "far:1"),
    ("put it within a few cm of the bowl", "near:1"),
    ("put it adjacent and to the right of the bowl", "near:1 ; right:1"),
    ("put it at the left of the bowl, i.e. west of it", "left:1"),
]

# scene 0005: bowl #1, teddy bears #2 (the bigger) and #3, block #4, domino #5, mug #6
SIZE_CASES = [
    ("put it below the smaller of the two bears", "below:3"),
    ("put it below the bigger of the two bears", "below:2"),
    ("put it below the larger of the bears", "below:2"),
]

# scene p001 (pixels only): bowl #1, container #2, blocks #3 #9, cube #4, rings #5 #8,
# cylinder #6, disk #7
SHAPE_CASES = [
    ("put it near the coin", "near:6+7"),
    ("put it next to the rectangle", "near:3+4+9"),
    ("put it near the prism", "near:3+4+9"),
    ("put it near the bracelet", "near:5+8"),
    ("put it near the ring-shaped object", "near:5+8"),
    ("put it near the cube-like thing", "near:3+4+9"),
]

ALL = (
    [("0004", t, e) for t, e in CASES]
    + [("0005", t, e) for t, e in SIZE_CASES]
    + [("p001", t, e) for t, e in SHAPE_CASES]
)


@pytest.mark.parametrize("scene, text, expected", ALL)
def test_fourth_round_phrasings(scene, text, expected):
    assert program(text, scene) == canonical(expected)
