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


#: clock directions seen from above, 12 o'clock at the top of the picture
_CLOCK = {
    12: "top", 1: "upper right", 2: "upper right", 3: "right", 4: "lower right",
    5: "lower right", 6: "bottom", 7: "lower left", 8: "lower left", 9: "left",
    10: "upper left", 11: "upper left", 0: "top",
}  # fmt: skip
_CLOCK_WORDS = r"(\d{1,2}) ?o ?'? ?clock(?: position| direction| side| spot| point)?"


def _clock_directions(t: str) -> str:
    """Clock directions as sides: "at the bowl's 3 o'clock" -> "at the bowl's right",
    "at 10 o'clock from the bowl" -> "to the upper left of the bowl" (hours outside
    0-12 are left alone)."""

    def word(m: re.Match[str], group: int) -> str | None:
        return _CLOCK.get(int(m.group(group)))

    def possessive(m: re.Match[str]) -> str:
        w = word(m, 2)
        return f"{m.group(1)}'s {w}" if w else m.group(0)

    def plain(m: re.Match[str]) -> str:
        w = word(m, 1)
        return f"to the {w} of" if w else m.group(0)

    t = re.sub(r"(\w)'s " + _CLOCK_WORDS, possessive, t)
    return re.sub(
        r"\b(?:(?:at|to|on|in) )?(?:the |a )?" + _CLOCK_WORDS + r" (?:of|from|relative to)\b",
        plain,
        t,
    )


def _is_colour(word: str) -> bool:
    """A colour word of the lexicon or of the named-colour table ("red", "teal")."""
    if word in COLOURS:
        return True
    from c2fspace.reasoning.symbolic.colours import name_families

    return name_families(word) is not None


def _negated_colours(t: str) -> str:
    """Negated colours as ``not<colour>`` adjectives before the noun, which the resolver
    reads as "none of that colour": "the cylinder that is not red" -> "the notred
    cylinder", "the cylinder which isn't blue or green" -> "the notblue notgreen
    cylinder", "any cylinder except the green one" -> "any notgreen cylinder",
    "the non-red cylinders" -> "the notred cylinders". Only colour words are moved."""

    def listed(words: str) -> list[str] | None:
        names = [w for w in re.split(r" (?:or|nor|and) ", words.strip()) if w]
        return names if names and all(_is_colour(w) for w in names) else None

    def after_noun(m: re.Match[str]) -> str:
        names = listed(m.group(2))
        if names is None:
            return m.group(0)
        return " ".join("not" + n for n in names) + " " + m.group(1)

    t = re.sub(
        r"\b([a-z]+) (?:that|which) (?:is|are|is not|are not|isn't|aren't|isnt|arent)"
        r"(?: not)? ((?:[a-z]+)(?: (?:or|nor|and) [a-z]+)*)\b(?! (?:of|to|from|than|the)\b)",
        lambda m: after_noun(m) if re.search(r"\bnot\b|n't|nt\b", m.group(0)) else m.group(0),
        t,
    )
    t = re.sub(
        r"\b([a-z]+) (?:except|except for|other than|but not|apart from|besides) (?:the |a )?"
        r"([a-z]+(?: (?:or|and) [a-z]+)*) ones?\b",
        after_noun,
        t,
    )
    return re.sub(
        r"\bnon[- ]([a-z]+)\b",
        lambda m: "not" + m.group(1) if _is_colour(m.group(1)) else m.group(0),
        t,
    )


_GERUND_BASE = {"putt": "put", "sett": "set", "dropp": "drop", "grabb": "grab"}


def _base_verb(m: re.Match[str]) -> str:
    """The verb of a gerund stem: "putt" -> "put", "plac" -> "place", "mov" -> "move"."""
    stem = m.group(1)
    if stem in _GERUND_BASE:
        return _GERUND_BASE[stem]
    if stem in ("plac", "mov", "relocat", "leav", "slid", "nudg", "tak"):
        return stem + "e"
    return stem


def tokenize(text: str) -> list[str]:
    """Lower-case word tokens, numbers (``1.5``) and commas (a semicolon is a comma);
    other punctuation dropped.

    Hyphenated and run-together forms are unified first ("left-most" → "leftmost",
    "teddy-bear" → "teddy bear", "southwest" → "south west", "2x" → "2 times").
    """
    t = _fold(text).lower()
    t = _clock_directions(t)
    t = _negated_colours(t)
    # "a hand's width left of": a short length, like "a little"
    t = re.sub(r"\ban? (?:hand|palm|finger|thumb)(?:'?s)? ?(?:width|breadth)s?\b", "a little", t)
    # "at the very top of": the top
    t = re.sub(
        r"\bthe very (?=(?:top|bottom|left|right|front|back|middle|centre|center|edge|end|"
        r"corner|far|near|side)\b)",
        "the ",
        t,
    )
    # questions: "where should the domino go? to the left of the tray", "is there room
    # for the domino right of the plate?"
    t = re.sub(
        r"^\W*where (?:should|can|could|would|do|does|will|shall) (?:i |we |you )?"
        r"(?:put |place |set |move )?(.+?)(?: go| be put| be placed| be set| be moved)?\s*\?",
        r"put \1 ",
        t,
    )
    t = re.sub(r"^\W*is there (?:enough |any |some )?(?:room|space) (?:for|to put) ", "put ", t)
    # "as close to the tray as possible": as close as possible to the tray
    t = re.sub(r"\bas (close|near) to (.+?) as (possible|you can)\b", r"as \1 as \3 to \2", t)
    # "a third of the way from the plate to the ball": between them
    t = re.sub(
        r"\b(?:a |one )?(?:third|quarter|half|\d+ ?/ ?\d+)(?: of the way| way) from (.+?) to ",
        r"between \1 and ",
        t,
    )
    # "left of the box and the bowl is below it", "left of the box with the bowl below
    # it": the bowl's place says where the moved object goes (an inverse clause)
    np_ = r"((?:the|a) (?:[a-z]+ ){0,3}?[a-z]+)"
    t = re.sub(
        r",? and " + np_ + r" (is|are|sits|lies|should be|must be|ends up) (?=.*\bit\b)",
        r", so that \1 \2 ",
        t,
    )
    t = re.sub(
        r"(?<=[a-z]) with " + np_ + r" (?=(?:(?:to|on|at) its [a-z]+|(?:just |directly |right )?"
        r"(?:below|above|under|behind|beside|over|in front of|next to|(?:to the )?(?:left|right)"
        r" of) it)\b)",
        r", so that \1 is ",
        t,
    )
    # "further from the box than the bowl is": far from the box; "closer to the box than
    # the bowl is": near it
    t = re.sub(
        r"(?<!times )(?<!twice )(?<!half )\b(?:further|farther|more distant) (?:away )?from "
        + np_
        + r" than "
        + np_
        + r" (?:is|are)\b",
        r"far from \1",
        t,
    )
    t = re.sub(
        r"(?<!times )(?<!twice )(?<!half )\b(?:closer|nearer) to "
        + np_
        + r" than "
        + np_
        + r" (?:is|are)\b",
        r"near \1",
        t,
    )
    # gerunds after "would you mind", "start by": the verb ("start by picking up the duck")
    t = re.sub(
        r"\b(putt|plac|mov|sett|position|dropp|slid|shift|relocat|leav|lay|pick|set|"
        r"push|nudg|stick|tuck|grabb|tak)ing\b",
        _base_verb,
        t,
    )
    # "let's have the duck sit left of ...", "make the duck end up below ...": put it
    t = re.sub(
        r"\b(?:have|make|let|get) " + np_ + r" (?:sit|be|go|stand|rest|end up|lie|stay|"
        r"be placed|be put|be moved)\b",
        r"put \1",
        t,
    )
    # "to the right of the tray's right edge": right of the tray
    t = re.sub(
        r"\b(of|from|than) " + np_ + r"'s (?:left|right|top|bottom|far|near|front|back|upper|"
        r"lower)(?: hand)? (?:edge|side|end|border|rim)\b",
        r"\1 \2",
        t,
    )
    # "towards the left edge of the table": that edge of the table, not left of the object
    t = re.sub(
        r"\btowards? the (left|right|top|bottom|upper|lower|far|near|front|back) (edge|side|"
        r"end|border|half|part)( of the (?:table|tabletop|desk|workspace))",
        r"near the \1 \2\3",
        t,
    )
    # "hand me the mug and put it ...": pick the mug up
    t = re.sub(r"\b(?:hand|give|pass) (?:me|us) ", "pick up ", t)
    t = re.sub(r"\b(grab|get|fetch|bring|find) (?:me|us) ", r"\1 ", t)
    # "put the mug where the domino is", "swap the mug with the domino": in its place
    t = re.sub(
        r"\bwhere ((?:the|that|this) (?:[a-z]+ ){0,3}?[a-z]+) (?:is|sits|lies|stands|was)"
        r"(?: (?:now|currently|right now|at the moment|before))?(?=\s*(?:$|[,.;!?]))",
        r"in place of \1",
        t,
    )
    t = re.sub(
        r"^(\W*(?:please |can you |could you )?)(?:swap|switch|exchange) (.+?) (?:with|and) "
        r"((?:the|that|this) .+)$",
        r"\1put \2 in place of \3",
        t,
    )
    t = re.sub(r"\b(left|right|top|bottom|upper|lower)-most\b", r"\1most", t)
    t = re.sub(r"\b(left|right)-hand\b", r"\1 hand", t)
    # "up-right of", "down-left from": a diagonal ("set it down right of": not one)
    t = re.sub(r"\bup-(left|right)\b", r"upper \1", t)
    t = re.sub(r"\bdown-(left|right)\b", r"lower \1", t)
    # run-together compass and corner words: "southwest", "upperleft", "topright"
    t = re.sub(r"\b(north|south)(east|west)", r"\1 \2", t)
    t = re.sub(r"\b(upper|lower|top|bottom)(left|right)\b", r"\1 \2", t)
    # "the ring-shaped object", "a cube-like thing": the ring object, the cube thing
    t = re.sub(
        r"\b([a-z]+)[- ](?:shaped|like|looking) (object|thing|item|piece|one)\b", r"\1 \2", t
    )
    # "left-ish", "leftish": the direction
    t = re.sub(r"\b(left|right|top|bottom|upper|lower|north|south|east|west)-?ish\b", r"\1", t)
    # "whichever lego brick is closer to ...": the lego brick that is closer to ...
    t = re.sub(r"\bwhichever of (?:the |these |those )?", "whichever ", t)
    t = re.sub(r"\bwhichever((?: [a-z]+){1,4}?) (is|are)\b", r"the\1 that \2", t)
    t = re.sub(r"\bwhichever\b", "the", t)
    t = re.sub(r"(\d+(?:\.\d+)?)\s*x\b", r"\1 times", t)
    t = re.sub(r"\bx\s*(\d+(?:\.\d+)?)\b", r"\1 times", t)
    t = re.sub(r"(?<![\w.])-\s*(?=\d)", " minus ", t)  # "by -3 times": a sign, kept
    t = t.replace("-", " ")
    t = t.replace(";", " , ")  # "left of the ring; above the cube": a clause boundary
    t = re.sub(r"\b(colou?red|tinted|hued)\b", " ", t)
    t = re.sub(r"(\w)'s\b", r"\1 is", t)
    return re.findall(r"\d+(?:\.\d+)?|[a-z]+|,", t)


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
