"""The parser's word tables are data (words.json) read by a small typed loader."""

from __future__ import annotations

import pytest

from c2fspace.reasoning.symbolic import words
from c2fspace.reasoning.symbolic.lexicon import RELATION_PHRASES
from c2fspace.reasoning.symbolic.words import WordTableError, expand_part


def test_template_part_expands_every_slot_combination() -> None:
    part = {
        "forms": ["{v} {h} of"],
        "slots": {"v": {"upper": "above", "lower": "below"}, "h": {"left": "left"}},
        "value": "{v}+{h}",
    }
    table = expand_part(part)
    assert table[("upper", "left", "of")] == "above+left"
    assert table[("lower", "left", "of")] == "below+left"
    assert len(table) == 2


def test_value_naming_a_slot_the_form_lacks_is_an_error() -> None:
    part = {"forms": ["{h} of"], "slots": {"v": {"upper": "above"}, "h": {"left": "left"}}}
    with pytest.raises(WordTableError, match="uses slot"):
        expand_part({**part, "value": "{v}+{h}"})


def test_relations_come_from_data() -> None:
    assert RELATION_PHRASES[("to", "the", "left", "of")] == "left"
    assert RELATION_PHRASES[("north", "west", "of")] == "above+left"
    assert words.word_set("verbs") >= {"put", "place", "move"}


def test_missing_table_names_what_there_is() -> None:
    with pytest.raises(WordTableError, match="has no table 'nope'"):
        words.phrase_table_of("nope")


def test_category_members_are_canonical_nouns_or_new_words() -> None:
    # a member that is another noun's synonym ("cup" for mug, "can" for cylinder) would
    # become a noun of its own and hide that synonym
    from c2fspace.reasoning.symbolic.words import load_words

    data = load_words()
    synonym_of = {
        word: noun for noun, words in data["nouns"].items() for word in words if word != noun
    }
    clashes = {
        (category, member, synonym_of[member])
        for category, members in data["categories"].items()
        for member in members
        if member in synonym_of and member not in data["nouns"]
    }
    assert not clashes, sorted(clashes)
