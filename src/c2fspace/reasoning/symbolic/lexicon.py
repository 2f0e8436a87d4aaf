"""The words the symbolic parser knows: relations, object nouns, colours, qualifiers.

The tables themselves are data (``words.json``, read by :mod:`.words`); this module
names them and holds the tokenizer and the phrase matcher. Every table maps a phrase (a tuple of lower-case tokens) to its meaning, so that
the parser can take the longest phrase that matches at a position. Words are
written for the language people use to place things on a table seen from above:
"above" is toward the top of the image (smaller y), "below" toward the bottom.
"""

from __future__ import annotations

import re
import unicodedata
from collections.abc import Iterable
from functools import lru_cache

from c2fspace.core.vocabulary import RELATIONS as _SHARED_RELATIONS
from c2fspace.reasoning.symbolic.words import phrase_table_of, word_groups, word_map, word_set

__all__ = [
    "RELATIONS",
    "RELATION_PHRASES",
    "ALONG_PHRASES",
    "NOUNS",
    "CATEGORIES",
    "COLOURS",
    "SIZE_WORDS",
    "ATTRIBUTE_WORDS",
    "ORDINALS",
    "SUPERLATIVES",
    "FACTOR_WORDS",
    "VERBS",
    "tokenize",
    "phrase_table",
    "match_phrase",
    "singular",
]

#: The relations a parsed clause can have: the shared :data:`c2fspace.core.vocabulary.RELATIONS`
#: and "between" (which the benchmark records as "near").
RELATIONS: tuple[str, ...] = (*_SHARED_RELATIONS, "between")


#: letters that Unicode does not decompose into a base letter and a mark
_LETTER_FOLDS = str.maketrans(
    {
        "ł": "l",
        "Ł": "L",
        "ø": "o",
        "Ø": "O",
        "đ": "d",
        "Đ": "D",
        "ß": "ss",
        "æ": "ae",
        "Æ": "AE",
        "œ": "oe",
        "Œ": "OE",
        "ı": "i",
        "\u2019": "'",
        "\u2018": "'",
        "\u02bc": "'",
    }
)


def _fold(text: str) -> str:
    """``text`` with accents dropped and compatibility forms unified ("ţray" → "tray",
    full-width "ｌｅｆｔ" → "left", "café" → "cafe"), so that a word typed with a
    foreign keyboard or pasted from a document reads as its plain letters."""
    t = unicodedata.normalize("NFKD", text.translate(_LETTER_FOLDS))
    return "".join(c for c in t if not unicodedata.combining(c))


def tokenize(text: str) -> list[str]:
    """Lower-case word tokens, numbers (``1.5``), object ids (``#5``) and commas (a
    semicolon is a comma); other punctuation dropped.

    Everyday forms are rewritten first into the grammar's (:mod:`.paraphrases`:
    "left-most" → "leftmost", "southwest" → "south west", "2x" → "2 times",
    "at the bowl's 3 o'clock" → "at the bowl's right", ...).
    """
    return list(_tokens(text))


@lru_cache(maxsize=8192)
def _tokens(text: str) -> tuple[str, ...]:
    """:func:`tokenize`, cached: the ~100 paraphrase rules cost about 0.15 ms a text, and
    the same labels and table words are tokenised again for every reference and scene."""
    from c2fspace.reasoning.symbolic.paraphrases import rewrite

    # "pleeease", "sooo close": a letter held is the letter (no English word has three)
    t = rewrite(re.sub(r"([a-z])\1{2,}", r"\1", _fold(text).lower()))
    # "#5": an object id as the scene's listings write it (a token of its own)
    tokens = re.findall(r"#\d+|\d+(?:\.\d+)?|[a-z]+|,", t)
    while tokens and tokens[-1] == ",":  # "left of the mug!": the end says nothing
        tokens.pop()
    return tuple(tokens)


def phrase_table(entries: Iterable[tuple[str, object]]) -> dict[tuple[str, ...], object]:
    """Build a phrase table from ``("words of the phrase", value)`` pairs."""
    out: dict[tuple[str, ...], object] = {}
    for phrase, value in entries:
        out[tuple(phrase.split())] = value
    return out


def match_phrase(
    tokens: list[str], i: int, table: dict[tuple[str, ...], object]
) -> tuple[object, int] | None:
    """The longest phrase of ``table`` that starts at ``tokens[i]``: ``(value, length)``."""
    longest = _max_len(table)
    for n in range(min(longest, len(tokens) - i), 0, -1):
        key = tuple(tokens[i : i + n])
        if key in table:
            return table[key], n
    return None


_LEN_CACHE: dict[int, tuple[dict[tuple[str, ...], object], int]] = {}
_LEN_CACHE_SIZE = 64


def _max_len(table: dict[tuple[str, ...], object]) -> int:
    """The longest phrase of ``table``, cached per table object (the cache holds the
    table, so that a freed table's id reused by another never reads its length)."""
    key = id(table)
    hit = _LEN_CACHE.get(key)
    if hit is not None and hit[0] is table and hit[1] >= 1:
        _LEN_CACHE[key] = _LEN_CACHE.pop(key)  # most recently used last
        return hit[1]
    n = max((len(k) for k in table), default=1)
    if len(_LEN_CACHE) >= _LEN_CACHE_SIZE:  # drop the least recently used
        _LEN_CACHE.pop(next(iter(_LEN_CACHE)))
    _LEN_CACHE[key] = (table, n)
    return n


#: Spatial relation phrases → one of :data:`RELATIONS` (or ``"above+left"`` for a
#: diagonal). "next to", "beside" … are near; "in", "on" (a dish, a tray) are
#: inside; "behind" / "in front of" follow the robot's view from the bottom edge of
#: the image (behind = toward the top).
RELATION_PHRASES = phrase_table_of("relations")

#: Phrases of "along": the value says the order of the two references.
#: ``"to_from"``: "in the direction of A from B" (A, then B); ``"from_to"``:
#: "in the direction from B to A" (B, then A). Either way the direction points
#: from B toward A.
ALONG_PHRASES = phrase_table_of("along")

#: Canonical noun → the words that name it (plurals are derived by :func:`singular`).
#: Synonyms are grouped so that "cup" finds a mug and "cube" a block.
NOUNS: dict[str, tuple[str, ...]] = word_groups("nouns")

#: Category words (hypernyms) → the canonical nouns they cover ("fruit": apple, pear …).
#: Each is added to the groups it covers, so it names any of them (a word of several
#: groups stays itself and the resolver tries every group).
CATEGORIES: dict[str, tuple[str, ...]] = word_groups("categories")
for _word, _members in CATEGORIES.items():
    for _m in _members:
        NOUNS[_m] = (*NOUNS.get(_m, (_m,)), _word)

#: Colour words → canonical colour (as the scene files spell them).
COLOURS: dict[str, str] = word_map("colours")

#: Size adjectives: ``"largest"`` / ``"smallest"`` pick one instance by area.
SIZE_WORDS: dict[str, str] = word_map("sizes")

#: Adjectives kept as attributes; they filter only where objects carry them.
ATTRIBUTE_WORDS = word_set("attributes")

#: Ordinal words → rank (1 first, -1 last).
ORDINALS = phrase_table_of("ordinals")

#: Superlatives before a noun: key the instances are ranked by.
SUPERLATIVES = phrase_table_of("superlatives")

#: Position phrases after a noun or an ordinal: "on the left", "from the top".
POSITION_PHRASES = phrase_table_of("positions")

#: "closest to X" / "farthest from X" after a noun: rank instances by distance to X.
PROXIMITY_PHRASES = phrase_table_of("proximity")

#: Multiplier words of a distance expression → factor.
FACTOR_WORDS = phrase_table_of("factors")

#: Leading verbs: the object after them is what is moved (the query's target).
VERBS = word_set("verbs")


def singular(word: str) -> str:
    """Crude English singular for nouns ("mugs" → "mug", "boxes" → "box")."""
    if len(word) <= 3 or word.endswith("ss"):
        return word
    if word.endswith("ies"):
        return word[:-3] + "y"
    if word.endswith(("xes", "ches", "shes", "sses")):
        return word[:-2]
    if word.endswith("oes"):
        return word[:-2]
    if word.endswith("s") and not word.endswith("us"):
        return word[:-1]
    return word
