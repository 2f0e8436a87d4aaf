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
]


@pytest.mark.parametrize("text, expected", CASES)
def test_fourth_round_phrasings(text, expected):
    assert program(text, "0004") == canonical(expected)
