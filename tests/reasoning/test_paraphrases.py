"""The paraphrase rewrites: every rule changes its own example, and the order holds."""

from __future__ import annotations

import pytest

from c2fspace.reasoning.symbolic.lexicon import tokenize
from c2fspace.reasoning.symbolic.paraphrases import REWRITES, rewrite


@pytest.mark.parametrize("rule", REWRITES, ids=[r.example for r in REWRITES])
def test_every_rule_changes_its_example(rule):
    assert rule.apply(rule.example) != rule.example


@pytest.mark.parametrize(
    "text, tokens",
    [
        ("at the bowl's 3 o'clock", "at the bowl is right"),
        ("at 10 o'clock from the bowl", "to the upper left of the bowl"),
        ("at 14 o'clock from the bowl", "at 14 o clock from the bowl"),  # no such hour
        ("the cylinder that is not red", "the notred cylinder"),
        ("the bowl that is red", "the bowl that is red"),
        ("the cylinder that is not in the tray", "the cylinder that is not in the tray"),
        ("the non-metallic cup", "the non metallic cup"),  # not a colour: left alone
        ("set it down right of the box", "set it down right of the box"),
        ("put the mug two times further from the bowl than the domino is",
         "put the mug two times further from the bowl than the domino is"),
        ("start by picking up the duck", "start by pick up the duck"),
        ("swap the mug with the domino", "put the mug in place of the domino"),
    ],
)  # fmt: skip
def test_rewrites_keep_what_they_must_not_touch(text, tokens):
    assert " ".join(tokenize(text)) == tokens


def test_rewrite_is_idempotent_on_grammar_text():
    text = "put the red block left of the green block and above the pink bowl"
    assert rewrite(text) == text
