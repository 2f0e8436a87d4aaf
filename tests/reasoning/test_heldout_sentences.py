"""The held-out instructions (data/heldout_sentences.txt): written apart from the parser
and its robustness set, before the fixes of issue 12's second round; odd lines were the
tuning half, even lines the test half (see tests/reasoning/heldout.py)."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from heldout import Item, check, load_items  # noqa: E402

#: Lines (1-based among the sentences) that still fail, each for a reason in docs/symbolic.md.
KNOWN_FAILURES = frozenset({18})
#: The test half's pass count after the spelling round (101 of 102; 100 after the third
#: round, 98 after the second, 78 before it).
EVEN_FLOOR = 101

ITEMS = load_items()


def test_the_list_is_as_measured():
    assert len(ITEMS) == 205
    assert sum(1 for it in ITEMS if it.line % 2 == 0) == 102


def test_every_sentence_that_passed_keeps_passing():
    broken = []
    for it in ITEMS:
        if it.line in KNOWN_FAILURES:
            continue
        ok, got = check(it)
        if not ok:
            broken.append(f"{it.line}: {it.text!r}: want {it.expected}, got {got}")
    assert not broken, "\n".join(broken)


def test_even_half_floor():
    even = [it for it in ITEMS if it.line % 2 == 0]
    assert sum(check(it)[0] for it in even) >= EVEN_FLOOR


def test_the_checker_tells_a_wrong_program_and_a_wrong_rejection():
    assert check(Item(1, "0000", "put it to the left of the plate", "left:5"))[0]
    assert not check(Item(1, "0000", "put it to the left of the plate", "right:5"))[0]
    assert not check(Item(1, "0000", "put it to the left of the plate", "!"))[0]
    assert check(Item(1, "0000", "put it left of the red block", "!"))[0]
    assert not check(Item(1, "0000", "put it left of the leftmost cylinder", "left:3"))[0]
