"""Paraphrase rewrites: everyday forms of an instruction turned into the grammar's.

The tokenizer (:func:`.lexicon.tokenize`) runs :func:`rewrite` on the folded,
lower-cased text before it splits it into words. Each rule of :data:`REWRITES` is a
regular expression, its replacement and an example it must change (the tests run
every example), applied in order: clock directions and negated colours first, then
the phrase rules, then the spelling of hyphens, signs and possessives the word
tables expect. A rule only moves words into a form the parser reads; it never
decides what a sentence means on its own ("where the domino is" becomes "in place
of the domino", which the parser reads as ``inside``).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["Rewrite", "REWRITES", "rewrite"]

#: a noun phrase: a determiner and one to four words ("the pink bowl")
NP = r"((?:the|a) (?:[a-z]+ ){0,3}?[a-z]+)"

#: clock directions seen from above, 12 o'clock at the top of the picture
_CLOCK = {
    12: "top", 1: "upper right", 2: "upper right", 3: "right", 4: "lower right",
    5: "lower right", 6: "bottom", 7: "lower left", 8: "lower left", 9: "left",
    10: "upper left", 11: "upper left", 0: "top",
}  # fmt: skip
_CLOCK_WORDS = r"(\d{1,2}) ?o ?'? ?clock(?: position| direction| side| spot| point)?"
_GERUND_BASE = {"putt": "put", "sett": "set", "dropp": "drop", "grabb": "grab"}
_GERUND_E = ("plac", "mov", "relocat", "leav", "slid", "nudg", "tak")


@dataclass(frozen=True)
class Rewrite:
    """One rule: ``pattern`` (compiled) replaced by ``replacement`` (a template or a
    function of the match); ``example`` is a text the rule changes."""

    pattern: re.Pattern[str]
    replacement: str | Callable[[re.Match[str]], str]
    example: str

    def apply(self, text: str) -> str:
        return self.pattern.sub(self.replacement, text)


def _rule(pattern: str, replacement: str | Callable[[re.Match[str]], str], example: str):
    return Rewrite(re.compile(pattern), replacement, example)


def _clock_possessive(m: re.Match[str]) -> str:
    side = _CLOCK.get(int(m.group(2)))
    return f"{m.group(1)}'s {side}" if side else m.group(0)


def _clock_plain(m: re.Match[str]) -> str:
    side = _CLOCK.get(int(m.group(1)))
    return f"to the {side} of" if side else m.group(0)


def _colour_list(words: str) -> list[str] | None:
    from c2fspace.reasoning.symbolic.colours import is_colour_word

    names = [w for w in re.split(r" (?:or|nor|and) ", words.strip()) if w]
    return names if names and all(is_colour_word(w) for w in names) else None


def _negated_after_noun(m: re.Match[str]) -> str:
    """ "cylinder except the green one" -> "notgreen cylinder" (colour words only)."""
    names = _colour_list(m.group(2))
    if names is None:
        return m.group(0)
    return " ".join("not" + n for n in names) + " " + m.group(1)


def _negated_that(m: re.Match[str]) -> str:
    """ "cylinder that is not red" -> "notred cylinder"; "bowl that is red" unchanged."""
    if not re.search(r"\bnot\b|n't|nt\b", m.group(0)):
        return m.group(0)
    return _negated_after_noun(m)


def _non_colour(m: re.Match[str]) -> str:
    return "not" + m.group(1) if _colour_list(m.group(1)) else m.group(0)


def _base_verb(m: re.Match[str]) -> str:
    """The verb of a gerund stem: "putt" -> "put", "plac" -> "place", "mov" -> "move"."""
    stem = m.group(1)
    if stem in _GERUND_BASE:
        return _GERUND_BASE[stem]
    return stem + "e" if stem in _GERUND_E else stem


REWRITES: tuple[Rewrite, ...] = (
    # clock directions as sides
    _rule(r"(\w)'s " + _CLOCK_WORDS, _clock_possessive, "at the bowl's 3 o'clock"),
    _rule(
        r"\b(?:(?:at|to|on|in) )?(?:the |a )?" + _CLOCK_WORDS + r" (?:of|from|relative to)\b",
        _clock_plain,
        "at 10 o'clock from the bowl",
    ),
    # negated colours as not<colour> adjectives before the noun (the resolver's filter)
    _rule(
        r"\b([a-z]+) (?:that|which) (?:is|are|is not|are not|isn't|aren't|isnt|arent)"
        r"(?: not)? ((?:[a-z]+)(?: (?:or|nor|and) [a-z]+)*)\b(?! (?:of|to|from|than|the)\b)",
        _negated_that,
        "the cylinder which isn't blue or green",
    ),
    _rule(
        r"\b([a-z]+) (?:except|except for|other than|but not|apart from|besides) (?:the |a )?"
        r"([a-z]+(?: (?:or|and) [a-z]+)*) ones?\b",
        _negated_after_noun,
        "any cylinder except the green one",
    ),
    _rule(r"\bnon[- ]([a-z]+)\b", _non_colour, "the non-red cylinders"),
    # "a hand's width left of": a short length, like "a little"
    _rule(
        r"\ban? (?:hand|palm|finger|thumb)(?:'?s)? ?(?:width|breadth)s?\b",
        "a little",
        "a hand's width left of the bowl",
    ),
    # "at the very top of": the top
    _rule(
        r"\bthe very (?=(?:top|bottom|left|right|front|back|middle|centre|center|edge|end|"
        r"corner|far|near|side)\b)",
        "the ",
        "at the very top of the table",
    ),
    # questions: "where should the domino go? to the left of the tray"
    _rule(
        r"^\W*where (?:should|can|could|would|do|does|will|shall) (?:i |we |you )?"
        r"(?:put |place |set |move )?(.+?)(?: go| be put| be placed| be set| be moved)?\s*\?",
        r"put \1 ",
        "where should the domino go? to the left of the tray",
    ),
    _rule(
        r"^\W*is there (?:enough |any |some )?(?:room|space) (?:for|to put) ",
        "put ",
        "is there room for the domino right of the plate?",
    ),
    # "as close to the tray as possible": as close as possible to the tray
    _rule(
        r"\bas (close|near) to (.+?) as (possible|you can)\b",
        r"as \1 as \3 to \2",
        "as close to the tray as possible",
    ),
    # "a third of the way from the plate to the ball": between them
    _rule(
        r"\b(?:a |one )?(?:third|quarter|half|\d+ ?/ ?\d+)(?: of the way| way) from (.+?) to ",
        r"between \1 and ",
        "1/3 of the way from the plate to the ball",
    ),
    # "left of the box and the bowl is below it", "... with the bowl below it": the
    # bowl's place says where the moved object goes (an inverse clause)
    _rule(
        r",? and " + NP + r" (is|are|sits|lies|should be|must be|ends up) (?=.*\bit\b)",
        r", so that \1 \2 ",
        "left of the box and the bowl is below it",
    ),
    _rule(
        r"(?<=[a-z]) with " + NP + r" (?=(?:(?:to|on|at) its [a-z]+|(?:just |directly |right )?"
        r"(?:below|above|under|behind|beside|over|in front of|next to|(?:to the )?(?:left|right)"
        r" of) it)\b)",
        r", so that \1 is ",
        "left of the box with the bowl below it",
    ),
    # "further from the box than the bowl is": far from the box ("two times further
    # from ... than ..." is a distance, left alone)
    _rule(
        r"(?<!times )(?<!twice )(?<!half )\b(?:further|farther|more distant) (?:away )?from "
        + NP
        + r" than "
        + NP
        + r" (?:is|are)\b",
        r"far from \1",
        "further from the box than the bowl is",
    ),
    _rule(
        r"(?<!times )(?<!twice )(?<!half )\b(?:closer|nearer) to "
        + NP
        + r" than "
        + NP
        + r" (?:is|are)\b",
        r"near \1",
        "closer to the box than the bowl is",
    ),  # fmt: skip
    # gerunds after "would you mind", "start by": the verb
    _rule(
        r"\b(putt|plac|mov|sett|position|dropp|slid|shift|relocat|leav|lay|pick|set|"
        r"push|nudg|stick|tuck|grabb|tak)ing\b",
        _base_verb,
        "start by picking up the duck",
    ),
    # "let's have the duck sit left of ...", "make the duck end up below ...": put it
    _rule(
        r"\b(?:have|make|let|get) " + NP + r" (?:sit|be|go|stand|rest|end up|lie|stay|"
        r"be placed|be put|be moved)\b",
        r"put \1",
        "make the duck end up below the lego",
    ),
    # "to the right of the tray's right edge": right of the tray
    _rule(
        r"\b(of|from|than) " + NP + r"'s (?:left|right|top|bottom|far|near|front|back|upper|"
        r"lower)(?: hand)? (?:edge|side|end|border|rim)\b",
        r"\1 \2",
        "to the right of the tray's right edge",
    ),
    # "towards the left edge of the table": that edge of the table, not left of the object
    _rule(
        r"\btowards? the (left|right|top|bottom|upper|lower|far|near|front|back) (edge|side|"
        r"end|border|half|part)( of the (?:table|tabletop|desk|workspace))",
        r"near the \1 \2\3",
        "towards the left edge of the table",
    ),
    # "hand me the mug and put it ...": pick the mug up
    _rule(r"\b(?:hand|give|pass) (?:me|us) ", "pick up ", "hand me the mug and put it"),
    _rule(r"\b(grab|get|fetch|bring|find) (?:me|us) ", r"\1 ", "grab me the mug"),
    # "put the mug where the domino is", "swap the mug with the domino": in its place
    _rule(
        r"\bwhere ((?:the|that|this) (?:[a-z]+ ){0,3}?[a-z]+) (?:is|sits|lies|stands|was)"
        r"(?: (?:now|currently|right now|at the moment|before))?(?=\s*(?:$|[,.;!?]))",
        r"in place of \1",
        "put the mug where the domino is",
    ),
    _rule(
        r"^(\W*(?:please |can you |could you )?)(?:swap|switch|exchange) (.+?) (?:with|and) "
        r"((?:the|that|this) .+)$",
        r"\1put \2 in place of \3",
        "swap the mug with the domino",
    ),
    # hyphenated and run-together forms
    _rule(r"\b(left|right|top|bottom|upper|lower)-most\b", r"\1most", "the left-most cup"),
    _rule(r"\b(left|right)-hand\b", r"\1 hand", "on its right-hand side"),
    # "up-right of", "down-left from": a diagonal ("set it down right of": not one)
    _rule(r"\bup-(left|right)\b", r"upper \1", "diagonally up-right from the block"),
    _rule(r"\bdown-(left|right)\b", r"lower \1", "down-left of the block"),
    # run-together compass and corner words: "southwest", "upperleft", "topright"
    _rule(r"\b(north|south)(east|west)", r"\1 \2", "to the southwest of the ball"),
    _rule(r"\b(upper|lower|top|bottom)(left|right)\b", r"\1 \2", "topleft of the ball"),
    # "the ring-shaped object", "a cube-like thing": the ring object, the cube thing
    _rule(
        r"\b([a-z]+)[- ](?:shaped|like|looking) (object|thing|item|piece|one)\b",
        r"\1 \2",
        "near the ring-shaped object",
    ),
    # "left-ish", "leftish": the direction
    _rule(
        r"\b(left|right|top|bottom|upper|lower|north|south|east|west)-?ish\b",
        r"\1",
        "put it left-ish of the bowl",
    ),
    # "whichever lego brick is closer to ...": the lego brick that is closer to ...
    _rule(r"\bwhichever of (?:the |these |those )?", "whichever ", "whichever of the bricks"),
    _rule(
        r"\bwhichever((?: [a-z]+){1,4}?) (is|are)\b",
        r"the\1 that \2",
        "whichever brick is closer",
    ),
    _rule(r"\bwhichever\b", "the", "next to whichever"),
    # "2x", "x2": times; "by -3 times": a sign, kept
    _rule(r"(\d+(?:\.\d+)?)\s*x\b", r"\1 times", "2x as far"),
    _rule(r"\bx\s*(\d+(?:\.\d+)?)\b", r"\1 times", "x2 the distance"),
    _rule(r"(?<![\w.])-\s*(?=\d)", " minus ", "by -3 times"),
    _rule(r"-", " ", "teddy-bear"),
    _rule(r";", " , ", "left of the ring; above the cube"),  # a clause boundary
    _rule(r"\b(colou?red|tinted|hued)\b", " ", "the rose coloured bowl"),
    _rule(r"(\w)'s\b", r"\1 is", "the mug's left"),
)


def rewrite(text: str) -> str:
    """``text`` (lower case, folded) with every rule of :data:`REWRITES` applied in order."""
    for rule in REWRITES:
        text = rule.apply(text)
    return text
