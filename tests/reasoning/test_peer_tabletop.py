"""The emulated peer tabletop benchmark (tests/reasoning/peer_tabletop.py): blocks, bowls,
rings and cylinders in a muted peer palette, chains of one to six clauses with their own
wording and synonyms, scored by a checker written from the relations' plain meanings.

The full run (240 tasks, any seed):

    PYTHONPATH=src python tests/reasoning/peer_tabletop.py --n 240 --seed 1 --show 20
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

import peer_tabletop as pt  # noqa: E402

#: successes of Grounder.default() on the 60 tasks of seed 0, with the point taken from
#: the region's footprint-aware placement: 56 / 60 measured after the moved-object
#: placement work ("near X" as the pixels the footprint may cover; task 10, a six-clause
#: chain whose tiny region no footprint fits, lost its point); 57 / 60 after issue 12's
#: third round (colour families, noun levels), 55 / 60 before it, 11 / 60 before the
#: second round. Seed 1's 240 tasks went from 227 to 230 (a footprint that fits nowhere is
#: now placed in its region, not in a far corner).
FLOOR = 56


@pytest.fixture(scope="module")
def tasks() -> list[pt.Task]:
    return pt.make_tasks(60, seed=0)


def test_every_task_is_solvable_by_its_own_spot(tasks: list[pt.Task]) -> None:
    # the spot each task was made from satisfies the checker: no task is impossible
    assert all(pt.judge(t, t.target) == "success" for t in tasks)
    assert sorted({len(t.clauses) for t in tasks}) == [1, 2, 3, 4, 5, 6]


def test_checker_rejects_the_wrong_places(tasks: list[pt.Task]) -> None:
    t = next(t for t in tasks if len(t.clauses) >= 2)
    ref = t.things[t.clauses[0][1][0]]
    assert pt.judge(t, ref.centre) == "overlaps reference"
    assert pt.judge(t, (-5.0, -5.0)) == "off the table"
    assert pt.judge(t, None) == "no point"


def test_grounder_meets_the_floor(tasks: list[pt.Task]) -> None:
    results = pt.evaluate(tasks)
    ok = sum(kind == "success" for _, kind, _ in results)
    assert ok >= FLOOR, pt.report(results, show=10)
