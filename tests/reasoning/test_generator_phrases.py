"""Every relation phrasing of the benchmark generator (bench/data/language.py), in each of
its commands, still reads as its relation: new phrases of the parser must not take over
the generator's forms ("toward the bottom of the image from X" is below X, not the
image's bottom; in "Set it down right of X" the "down" belongs to the verb)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from c2fspace.bench.data.language import COMMANDS, RELATION_PHRASES

sys.path.insert(0, str(Path(__file__).parent))

from heldout import canonical, program  # noqa: E402

CASES = [(rel, form) for rel, forms in RELATION_PHRASES.items() for form in forms]


@pytest.mark.parametrize("relation, form", CASES)
def test_the_generators_phrasing_reads_as_its_relation(relation, form):
    # scene 0004: bowl #1
    text = "put the domino " + form.format(ref="the bowl")
    assert program(text, "0004") == canonical(f"{relation}:1"), text


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_keeps_every_relation(command):
    for relation, forms in RELATION_PHRASES.items():
        for form in forms:
            e = form.format(ref="the bowl")
            text = command.format(e=e, E=e[:1].upper() + e[1:])
            assert program(text, "0004") == canonical(f"{relation}:1"), text
