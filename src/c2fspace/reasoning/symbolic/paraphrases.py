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
#: a noun phrase of adjectives and nouns only ("the pink bowl", not "the mug between the duck")
NP_WORDS = (
    r"((?:the|a) (?:(?!(?:the|a|an|and|or|between|of|to|from|with|in|on|at|by|near|next)\b)"
    r"[a-z]+ ){0,3}?[a-z]+)"
)
#: a noun phrase that ends the part a rule rewrites: as long as it can be, up to the end,
#: a punctuation mark or a word that starts another part ("the blue cube and ...")
NP_END = (
    r"((?:the|a) (?:[a-z]+ ){0,3}[a-z]+)(?=\s*(?:$|[,.;!?]|(?:and|but|while|so|then|with|"
    r"without|to|on|in|at|near|next|beside|above|below|under|left|right|which|that|where|"
    r"just|about|please|if|for|from|than|of)\b))"
)

#: a position adjective as the side a position phrase names ("the upper two": on the top)
_POSITION_SIDE = {
    "upper": "top", "lower": "bottom", "leftmost": "left", "rightmost": "right",
    "topmost": "top", "bottommost": "bottom",
}  # fmt: skip
#: "right below the bowl": its lower right
_VERTICAL_OF = {"under": "below", "beneath": "below", "over": "above"}
#: "double" and "triple" as the grammar's factors ("twice", "three times")
_TIMES = {"double": "twice", "triple": "three times", "thrice": "three times"}
#: clock directions seen from above, 12 o'clock at the top of the picture
_CLOCK = {
    12: "top", 1: "upper right", 2: "upper right", 3: "right", 4: "lower right",
    5: "lower right", 6: "bottom", 7: "lower left", 8: "lower left", 9: "left",
    10: "upper left", 11: "upper left", 0: "top",
}  # fmt: skip
_CLOCK_WORDS = r"(\d{1,2}) ?o ?'? ?clock(?: position| direction| side| spot| point)?"
_GERUND_BASE = {"putt": "put", "sett": "set", "dropp": "drop", "grabb": "grab"}
_GERUND_E = ("plac", "mov", "relocat", "leav", "slid", "nudg", "tak")


#: a direction word after "level with X, on its ..." or "past X going ...", as a relation
_SIDE_OF = {
    "left": "to the left of", "right": "to the right of", "top": "above", "bottom": "below",
    "up": "above", "down": "below", "upper": "above", "lower": "below", "higher": "above",
    "above": "above", "below": "below", "upward": "above", "downward": "below",
}  # fmt: skip
#: the half of the table a direction from its middle names ("below the middle": the bottom)
_HALF_OF = {
    "below": "bottom", "under": "bottom", "beneath": "bottom", "underneath": "bottom",
    "above": "top", "over": "top", "left": "left", "right": "right",
}  # fmt: skip
#: "level with", "in line with", "lined up with": the same row (or column) as an object
_ALIGNED = (
    r"(?:so (?:that )?it (?:is |lines up |sits )?)?"
    r"(?:(?:roughly|about|approximately|exactly|directly|right|more or less|perfectly) )?"
    r"(?:(?:vertically|horizontally) )?"
    r"(?:level|in line|in a line|aligned|lined up|lines up|line up|even|flush|in the same row|"
    r"in the same line)(?: (?:vertically|horizontally))? with "
)
#: "at the same height as", "on the same row as"
_SAME = (
    r"(?:(?:at|on|in) )?(?:(?:roughly|about|approximately|exactly|more or less) )?(?:the )?"
    r"same (?:height|level|row|line|vertical position|horizontal position|column|y|x) as "
)


#: "it" / "them" as the object of a relation ("right of it", "next to them", "to its right")
_ANCHOR_PRONOUN = (
    r"(?:of|to|from|near|below|above|under|beneath|beside|by|than|behind|past|over|with|"
    r"under|around|left|right) (?:it|them)\b|\b(?:to|on|at|by|along) its\b"
)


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


def _abbreviation_rule() -> Rewrite:
    """Text-speak and short forms (words.json ``abbreviations``: "pls", "abv", "b/w",
    "rhs", "nxt") spelled out, each a whole word."""
    from c2fspace.reasoning.symbolic.words import word_map

    table = {str(k): str(v) for k, v in word_map("abbreviations").items()}
    words = "|".join(re.escape(k) for k in sorted(table, key=len, reverse=True))
    return Rewrite(
        re.compile(r"(?<![\w/&.])(?:" + words + r")(?![\w/&])"),
        lambda m: table[m.group(0)],
        "put the duck abv the plate pls",
    )


def _appositive_colour(m: re.Match[str]) -> str:
    """ "the cylinder, which is red" -> "the cylinder red" (read as "the cylinder coloured
    red"); left alone when the word is no colour."""
    return " " + m.group(1) if _colour_list(m.group(1)) else m.group(0)


def _other_than(m: re.Match[str]) -> str:
    """ "put the mug next to the yellow object other than the mug": the object to move is
    never one of the objects a reference names, so the exclusion is dropped when it names
    a noun said before it; otherwise kept (and it does not parse: said so)."""
    head = m.group(1).split()[-1]
    before = m.string[: m.start()]
    return "" if re.search(r"\b" + re.escape(head) + r"\b", before) else m.group(0)


#: a measured gap at most this many centimetres is "near" ("5 cm away from the bowl");
#: the scene has no scale, so a longer one keeps its "away from" (far)
_NEAR_CM = 10.0
_CM_PER = {"mm": 0.1, "millimet": 0.1, "cm": 1.0, "centimet": 1.0, "inch": 2.54}
_SMALL_AMOUNTS = {"a few": 3.0, "a couple of": 2.0, "a couple": 2.0, "one": 1.0, "two": 2.0,
                  "three": 3.0, "four": 4.0, "five": 5.0, "a": 1.0, "an": 1.0}  # fmt: skip


def _measured_from(m: re.Match[str]) -> str:
    amount, unit = m.group(1), m.group(2)
    value = float(amount) if amount[0].isdigit() else _SMALL_AMOUNTS[amount]
    per = next(v for k, v in _CM_PER.items() if unit.startswith(k))
    near = value * per <= _NEAR_CM
    return f"{amount} {unit} " + ("near" if near else m.group(0).split(unit, 1)[1].strip())


_ORDINAL_WORDS = (
    "zeroth first second third fourth fifth sixth seventh eighth ninth tenth eleventh twelfth "
    "thirteenth fourteenth fifteenth sixteenth seventeenth eighteenth nineteenth twentieth"
).split()


def _ordinal_word(m: re.Match[str]) -> str:
    n = int(m.group(1))
    return _ORDINAL_WORDS[n] if 0 < n < len(_ORDINAL_WORDS) else m.group(0)


#: a side word as the relation toward it ("the tray's top edge": above the tray)
_SIDE_RELATION = {
    "left": "left of", "right": "right of", "top": "above", "upper": "above", "back": "above",
    "far": "above", "bottom": "below", "lower": "below", "front": "below", "near": "below",
}  # fmt: skip
#: a motion word as the relation toward it ("nudge the mug down": below where it is)
_MOTION_RELATION = {
    "left": "left of", "right": "right of", "up": "above", "upward": "above",
    "upwards": "above", "down": "below", "downward": "below", "downwards": "below",
}  # fmt: skip
_SHIFT_VERBS = r"(?:move|shift|nudge|slide|push|scoot|bump|budge|inch|drag)"
_SHIFT_AMOUNT = (
    r"(?:further|farther|a (?:little|bit|tad|touch|smidge)(?: bit)?(?: more)?|slightly|somewhat|"
    r"(?:\d+(?:\.\d+)?|one|two|three|four|five|a few|a couple of) ?(?:[a-z]+[- ])?"
    r"(?:lengths?|widths?|cms?|mm|inch(?:es)?|centimet(?:re|er)s?|millimet(?:re|er)s?))"
)


def _shift(m: re.Match[str]) -> str:
    """ "move the duck two duck lengths to the right": right of where the duck is."""
    verb, obj, amount, way = m.group(1), m.group(2), m.group(3), m.group(4) or m.group(5)
    if amount is None and verb in ("move", "push", "slide", "drag"):
        return m.group(0)  # "move the duck to the right" may be the table's right
    return f"{verb} {obj} {_MOTION_RELATION[way]} {obj}"


def _edge_side(relation: str, side: str, rest: str) -> str:
    """ "above" + "top" (of the tray): "above the tray"; "off" + "left": "left of the
    tray"; a relation across the side ("above the left edge") keeps both."""
    toward = _SIDE_RELATION[side]
    same = {"above": "above", "over": "above", "below": "below", "under": "below"}
    same |= {"beneath": "below", "left of": "left of", "right of": "right of"}
    if relation in ("off", "just off", "outside", "beyond", "past"):
        return f"{toward} {rest}".rstrip() + " "[: not rest]
    if same.get(relation) == toward:
        return f"{toward} {rest}".rstrip() + " "[: not rest]
    return f"{relation} {rest} and {toward} {rest}" if rest else f"{relation} the {side} side of "


def _side_of(m: re.Match[str]) -> str:
    """ "level with the bowl, on its right" -> "to the right of the bowl"."""
    return f"{_SIDE_OF[m.group(2)]} {m.group(1)}"


_V_WORD = {"up": "above", "above": "above", "upper": "above", "top": "above"}


def _diagonal_from(m: re.Match[str]) -> str:
    """ "kitty-corner from the plate, down and to the left" -> "below and to the left of
    the plate"."""
    v, h = (m.group(2), m.group(3)) if m.group(2) else (m.group(5), m.group(4))
    return f"{_V_WORD.get(v, 'below')} and to the {h} of {m.group(1)}"


_SIDE_OF_EDGE = {"front": "below", "near": "below", "bottom": "below", "lower": "below",
                 "back": "above", "far": "above", "top": "above", "upper": "above",
                 "rear": "above", "left": "to the left of", "right": "to the right of"}  # fmt: skip
_HEADING = {"left": "to the left of", "right": "to the right of", "up": "above", "down": "below"}
_BACK = {"left": "to the right of", "right": "to the left of", "up": "below", "down": "above"}


def _then_from(m: re.Match[str]) -> str:
    """ "go to the mug, then shift a little to its left" -> "put it a little to the left of
    the mug"; "..., then keep going until you reach the front edge of the table" -> "put it
    below the mug and near the front edge of the table"; "..., then drift slightly down and
    to the right" -> "put it slightly down and to the right of the domino"."""
    np, rest = m.group(1), m.group(2).strip()
    edge = re.match(
        r"(?:down |up |on |forward )?until you (?:reach|hit|get to|arrive at) the (front|near|bottom|"
        r"lower|back|far|top|upper|rear|left|right)(?: hand)? (edge|border|end|side)( of the table)?",
        rest,
    )
    if edge:
        side = _SIDE_OF_EDGE[edge.group(1)]
        return f"put it {side} {np} and near the {edge.group(1)} {edge.group(2)} of the table"
    if re.search(r"\bits\b", rest):
        rest = re.sub(
            r"\bits (left|right|top|bottom|front|back)(?: hand)?(?: side)?",
            lambda k: f"the {k.group(1)} of {np}",
            rest,
        )
        return f"put it {rest}"
    if re.search(r"\b(?:left|right|up|down|above|below|upward|downward)$", rest):
        return f"put it {rest} of {np}"
    return m.group(0)


def _heading_past(m: re.Match[str]) -> str:
    """ "starting from the tray, head right and stop before you reach the block" -> "to the
    right of the tray and to the left of the block" (short of it); "... until you have
    passed the bear" -> "to the right of the bear"."""
    start, way, how, end = m.group(1), m.group(2), m.group(3), m.group(4)
    if how.startswith(("before", "short")):
        return f"{_HEADING[way]} {start} and {_BACK[way]} {end}"
    return f"{_HEADING[way]} {end}"  # past the second, so past the first on the way


REWRITES: tuple[Rewrite, ...] = (
    _abbreviation_rule(),
    # "have the robot place it ...", "make the arm put the cup ...": the command itself
    _rule(
        r"\b(?:have|make|let|get|ask|instruct|command) (?:the |your |our )?(?:robot(?: arm)?|arm|"
        r"gripper|manipulator)(?: to)? (?=[a-z])",
        "",
        "have the robot place it below the plate",
    ),
    # "er, would you ...", "umm put it ...", "uh, left of the mug": hesitations say nothing
    _rule(
        r"(?<![\d.])\b(?:u+h*m+|u+h+|e+r+m*|e+h+m+|h+m+|a+h+|o+h+)\b,?",
        " ",
        "er, would you put the mug behind the can",
    ),
    # "put it comma left of the duck period": punctuation said aloud (a transcript)
    _rule(
        r"\b(?:comma|period|full stop|question mark|exclamation (?:mark|point)|semicolon|new ?line)\b",
        " , ",
        "put it comma left of the duck period",
    ),
    # "target: near domino", "goal: left of the tray": a label before the place
    _rule(
        r"^\s*(?:target|goal|destination|task|command|instruction|location|spot|position|where|"
        r"place|region)\s*:\s*",
        "",
        "target: near domino",
    ),
    # "duck -> W of plate", "N of the mug": a compass point by its letter
    _rule(
        r"\b([nsew])(?= of\b)",
        lambda m: {"n": "north", "s": "south", "e": "east", "w": "west"}[m.group(1)],
        "duck -> w of plate",
    ),
    # "uh put the duck next to the the mug", "to the to the right": a word said twice
    # (not a shade word: "light light blue" is a colour of its own)
    _rule(
        r"\b(?!(?:light|dark|pale|deep|very|far|really|bright)\b)([a-z]+(?: [a-z]+)?)(?: \1\b)+",
        r"\1",
        "next to the the mug",
    ),
    # "at left side from the tray", "near from the bowl", "more down from the domino":
    # the words a learner of English may use
    _rule(
        r"\b(?:at|on|to|in) (?:the )?(left|right) side from\b", r"to the \1 of", "at left side from"
    ),
    _rule(r"\b(near|close|next) from\b", r"\1 to", "put the block near from the bowl"),
    _rule(
        r"\bmore (down|lower|up|higher|left|right) (?:from|than|of)\b",
        lambda m: {"down": "below", "lower": "below", "up": "above", "higher": "above"}.get(
            m.group(1), f"to the {m.group(1)} of"
        ),
        "put it more down from the domino",
    ),
    _rule(r"\b(in|at|into) (middle|centre|center) of\b", r"\1 the \2 of", "in middle of two bowl"),
    # "closer to the front edge than the mug": that side of the mug
    _rule(
        r"\b(?:closer|nearer) to the (front|near|bottom|back|far|rear|top|left|right)(?: hand)?"
        r"(?: edge| side| end| border)?(?: of the (?:table|tabletop|desk))? than\b",
        lambda m: {
            "front": "below",
            "near": "below",
            "bottom": "below",
            "back": "above",
            "far": "above",
            "rear": "above",
            "top": "above",
        }.get(  # fmt: skip
            m.group(1), f"to the {m.group(1)} of"
        ),
        "put it closer to the front edge than the mug",
    ),
    # "away from me, past the domino": past it, seen from the camera (above it)
    _rule(
        r"\baway from (?:me|us|the camera|the viewer|the robot),? (?=(?:just )?(?:past|beyond)\b)",
        "",
        "place it away from me, past the domino",
    ),
    # "..., with it also below the bowl": the same object, more places
    _rule(
        r",? with it (?:also |being |sitting |staying |still |lying )*(?=[a-z])",
        " , and ",
        "between the rings, with it also below the bowl",
    ),
    # "Locate some free space to the left of the bowl", "Point to an empty spot in front
    # of the domino", "Identify a vacant area between A and B": the question a point or
    # region benchmark asks, a place for something
    _rule(
        r"^\s*(?:please |now |can you |could you |kindly )?(?:locate|identify|find|mark|pinpoint|"
        r"indicate|show(?: me)?|point (?:to|at|out)|highlight|select|choose|detect|predict|give me"
        r"|output|return|determine|specify|suggest|circle|outline|segment)(?: me)? (?!(?:a |an |the |"
        r"some )?(?:good |nice |free )?(?:spot|place|space|room|position|location) for )"
        r"(?:(?:some|a|an|the|any|one)\s)?(?:(?:free|vacant|empty|open|clear|unoccupied|available|"
        r"blank|bare|uncluttered|unused|suitable|good|possible)\s)*(?:table\s)?(?:space|area|spot|"
        r"region|location|place|patch|point|position|zone|section|surface|room)"
        r"(?: of (?:the )?(?:table|tabletop))?(?: on the (?:table|tabletop))?"
        r"(?: (?:that|which) (?:lies|is|sits))?\b",
        "put it",
        "locate some free space to the left of the red bowl",
    ),
    # "... and is free of objects", "... where an object could go": what any place is
    _rule(
        r",?\s*(?:(?:and |that |which )?(?:is |are )?(?:free of|clear of|empty of) (?:objects|"
        r"clutter|obstacles|other objects|anything)|where (?:an object|something|an item|it|one|"
        r"the object|a thing) (?:could|can|might|would|will) (?:go|fit|be placed|be put|be set))"
        r"\s*(?=$|[,.!?])",
        "",
        "find a region behind the tray and is free of objects",
    ),
    # "the bowl that is further to the right": the one on the right
    _rule(
        r"\b(?:that|which)(?: is|'s) (?:further|farther|more) (?:to the )?(left|right|up|down)\b",
        lambda m: "on the " + {"up": "top", "down": "bottom"}.get(m.group(1), m.group(1)),
        "put it right of the bowl that is further to the right",
    ),
    # "the ball nearest the left yellow block": the leftmost yellow block
    _rule(
        r"\b(nearest|closest|nearest to|closest to|nearer to|closer to) the (left|right|upper|lower|"
        r"top|bottom) (?!(?:of|side|edge|end|hand|half|part|corner|border|one of)\b)(?=[a-z])",
        lambda m: (
            f"{m.group(1)} the "
            + {
                "left": "leftmost",
                "right": "rightmost",
                "upper": "topmost",
                "top": "topmost",
                "lower": "bottommost",
                "bottom": "bottommost",
            }[  # fmt: skip
                m.group(2)
            ]
            + " "
        ),
        "below the ball nearest the left yellow block",
    ),
    # "go to the mug, then shift a little to its left", "go over to the domino, then drift
    # slightly down and to the right": that side of it
    _rule(
        r"\b(?:go|move|head|walk|travel|make your way|get|drive|navigate)(?: over| across| up| down)?"
        r" (?:to|toward|towards) "
        + NP
        + r",? (?:and )?(?:then )?(?:shift|move|go|drift|slide|step|"
        r"nudge|head|veer|edge|keep going|continue)(?: it)?(?: a bit| a little| slightly)? (.+)$",
        _then_from,
        "go to the yellow mug, then shift a little to its left",
    ),
    # "starting from the tray, head right and stop before you reach the jenga block": right
    # of the tray and short of the block
    _rule(
        r"\b(?:starting |start |begin |beginning )?(?:from|at) "
        + NP
        + r",? (?:and )?(?:head|go|move|"
        r"travel|walk|keep moving|keep going|continue)(?: to the)? (left|right|up|down)(?:wards?)?"
        r" (?:and )?(?:stop |keep going |go )?(before you reach|before reaching|short of|until you"
        r" (?:have )?pass(?:ed)?|past|beyond) " + NP_END,
        _heading_past,
        "starting from the tray, head right and stop before you reach the jenga block",
    ),
    # "from the cylinder, head up toward the cube and stop halfway": between them
    _rule(
        r"\b(?:starting |start |begin |beginning |go |walk |move |head |travel )?(?:from|at) "
        + NP
        + r",?(?: (?:and )?(?:head|go|move|walk|travel|drive))?(?: up| down| over| across)? (?:to|"
        r"toward|towards|near) ((?:the|a) (?:[a-z]+ ){0,5}?[a-z]+) and stop (?:halfway|midway|half way|in the"
        r" middle)(?: there| along| between)?\b",
        r"between \1 and \2",
        "walk from the duck over to the tray and stop midway",
    ),
    # "start at the jenga block and keep moving in the direction of the duck"
    _rule(
        r"\b(?:start|begin|starting|beginning) (?:at|from) "
        + NP
        + r",? and (?:keep moving|keep going"
        r"|move|go|head|continue)(?: on)? (?:in the direction of|toward|towards) " + NP_END,
        r"in the direction of \2 from \1",
        "start at the jenga block and keep moving in the direction of the duck",
    ),
    # "head toward the top-left corner of the table and stop short of the edge": that corner
    _rule(
        r"\b(?:head|go|move|drive|travel)(?: over)? (?:toward|towards|to|into) the ((?:top|bottom|"
        r"upper|lower|back|front|far|near|rear)[- ](?:left|right))(?: hand)? corner( of the "
        r"(?:table|tabletop))?(?:,? and stop (?:short of|before(?: you reach)?) (?:the|its) "
        r"(?:edge|border|end))?",
        r"in the \1 corner of the table",
        "head toward the top-left corner of the table and stop short of the edge",
    ),
    # "id like the ball closer to ...": "I'd" typed without its apostrophe
    _rule(r"^\s*id (?=(?:like|love|prefer|want|rather)\b)", "i d ", "id like the football closer"),
    # "lay the domino flat on the plate", "stand it upright next to the mug": how it lies,
    # not where ("the flat plate" keeps its adjective)
    _rule(
        r"\b(?:flat|upright|sideways|lengthwise|face up|face down|on its side|standing up) "
        r"(?=(?:on|onto|in|into|inside|next to|near|beside|by|between|to the|left of|right of|"
        r"above|below|behind|under|over|in front of)\b)",
        "",
        "lay the domino flat on the purple plate",
    ),
    # "not to far from it": "too"
    _rule(r"\bnot to (far|close|near)\b", r"not too \1", "not to far from it"),
    # "don't let it get near the notebook": away from it
    _rule(
        r"\b(?:(?:but|and) )?(?:don'?t|do not|never) let it (?:get |go |come |be |end up )?"
        r"(?:too )?(near|close to|next to|near to)\b",
        "and far from",
        "put the mug in front of the mouse but don't let it get near the notebook",
    ),
    # "the domino that's off on its own to the right": the lone one (where it is said too)
    _rule(
        r"\bthe ([a-z]+) (?:that|which)(?:'s| is) (?:off |sitting |standing |lying |set )?(?:on its"
        r" own|by itself|all (?:on its own|alone|by itself)|alone|apart from the others|apart)"
        r"(?: (?:to|on|at|over) the (?:right|left|top|bottom|far right|far left))?\b",
        r"the lone \1",
        "put it just left of the domino that's off on its own to the right",
    ),
    # "the container you drink from", "the thing you eat off", "the one with a beak": an
    # object said by what it is for or what it has
    _rule(
        r"\b(?:the|a) (?:thing|container|object|one|item|vessel)(?: that| which)? (?:you |we |people"
        r" )?(?:drink|sip) (?:from|out of)\b",
        "the cup",
        "put it behind the container you drink from",
    ),
    _rule(
        r"\b(?:the|a) (?:thing|object|one|item|dish)(?: that| which)? (?:you |we |people )?eat"
        r" (?:off|from|on|out of)(?: of)?\b",
        "the plate",
        "put it near the thing you eat off",
    ),
    _rule(
        r"\b(?:the|a) (?:thing|object|one|item)(s?)(?: that| which)? (?:you |we |people )?(?:write|"
        r"draw|scribble) with\b",
        r"the pen\1",
        "put it to the right of the things you write with",
    ),
    _rule(
        r"\b(?:the|a) (?:thing|object|one|item|toy|animal)(?: that| which)? (?:with|has|having) (?:a"
        r" )?(beak|bill|feathers|dots|spots|pips|handle|studs)\b",
        lambda m: {
            "beak": "the duck",
            "bill": "the duck",
            "feathers": "the duck",
            "dots": "the domino",
            "spots": "the domino",
            "pips": "the domino",
            "handle": "the mug",
            "studs": "the lego brick",
        }[m.group(1)],  # fmt: skip
        "put it right of the thing with a beak",
    ),
    # "whatever's sitting closest to the mug", "whichever thing is nearest the bowl": the
    # object nearest it
    _rule(
        r"\b(?:whatever|whichever (?:thing|object|item|one))(?: is|'s)?(?: sitting| lying| standing|"
        r" placed)? (closest|nearest)(?: to)?\b",
        r"the object \1 to",
        "put it left of whatever's sitting closest to the mug",
    ),
    # "the tray item", "the bowl objects": the ones in it
    _rule(
        r"\bthe (tray|bowl|box|crate|basket|plate) (item|object|thing|one|piece)(s?)\b",
        r"the \2\3 in the \1",
        "put it next to the tray item that's closest to the duck",
    ),
    # "the ball that's second nearest the duck", "the second-closest of the four blocks to
    # the bowl": that rank by distance
    _rule(
        r"\bthe ([a-z]+) (?:that|which)(?: is|'s) (second|third|fourth|2nd|3rd|4th) (nearest|closest|"
        r"farthest|furthest)(?: to)? ",
        r"the \2 \3 \1 to ",
        "the ball that's second nearest the duck",
    ),
    _rule(
        r"\bthe (second|third|fourth|2nd|3rd|4th)[- ](nearest|closest|farthest|furthest) of the "
        r"(?:two |three |four |five |six )?([a-z]+?)(?:es|s)? (?:to|from) ",
        r"the \1 \2 \3 to ",
        "below the second-closest of the four blocks to the white bowl",
    ),
    # "somewhere that isn't close to any of the balls": away from them
    _rule(
        r"\b(?:somewhere|anywhere|a spot|a place)(?: that| which)? (?:is not|isn'?t|is n't|'s not)"
        r" (?:close to|near|next to|beside|by|near to)\b",
        "far from",
        "put it somewhere that isn't close to any of the balls",
    ),
    # "below the blue cube instead of above it": the place said first
    _rule(
        r",? (?:instead of|rather than|and not|not) (?:(?:to|on) the )?(?:above|below|under|over|"
        r"left|right|behind|in front)(?: of)? (?:it|them)\b",
        "",
        "put it below the blue cube instead of above it",
    ),
    # "would you be so good as to", "I'd be ever so grateful if you'd": a polite frame
    _rule(
        r"\b(?:would you be so good as to|be so good as to|would you be good enough to|be a dear and|"
        r"(?:i'?d|i would|we'?d|we would) be (?:ever so |so |very |most |really )?(?:grateful|"
        r"thankful|obliged) if you(?:'?d| would| could| can)?)(?=\s)",
        "please",
        "i'd be ever so grateful if you'd set it beneath the domino",
    ),
    # "kinda close to the box", "sorta left of it": a hedge on the relation
    _rule(
        r"\b(?:kinda|sorta|kind of|sort of)\b(?! (?:the|a|an|this|that)\b)",
        " ",
        "kinda close to it",
    ),
    # "i'd really like", "i really want": the wish itself
    _rule(
        r"\breally (?=(?:like|want|need|love|prefer|appreciate)\b)",
        "",
        "i'd really like the block next to the domino",
    ),
    # "as far as you possibly can from": as far as you can
    _rule(
        r"\b(as (?:far|far away|close|near) as (?:you |it |we )?)possibly ",
        r"\1",
        "as far as you possibly can",
    ),
    # "the left rear corner", "the right front corner": the side words in either order
    _rule(
        r"\b(left|right) (back|rear|front|far|near|top|bottom|upper|lower)(?= (?:hand )?(?:corner|"
        r"quadrant|quarter)s?\b)",
        r"\2 \1",
        "in the left rear corner of the table",
    ),
    # "the empty bottom-left corner", "the free left side": the part itself
    _rule(
        r"\b(?:empty|emptier|free|open|clear|vacant|unoccupied|uncluttered) (?=(?:(?:top|bottom|"
        r"upper|lower|left|right|back|rear|front|far|near|north|south|east|west)[- ]?){1,2}(?:hand )?"
        r"(?:corner|side|edge|end|part|half|area|quadrant|quarter)\b)",
        "",
        "put it in the empty bottom-left corner of the table",
    ),
    # "on the empty side of the table" (no side named): where nothing is, away from it all
    # ("the empty area of the table" is any free space: its middle)
    _rule(
        r"\b(?:on|at|to|in|into|onto|toward|towards|over on|over at|over to) the (?:empty|emptier|"
        r"emptiest|free|freer|open|clear|clearer|uncluttered|vacant|unoccupied|less cluttered|least"
        r" cluttered|less crowded|least crowded|quiet|quieter) (?:side|half|end|corner)(?: of the (?:table|tabletop|desk|workspace)\b|\s*(?=$|[,.!?]))",
        "far from everything",
        "set it down on the empty side of the table",
    ),
    # "on the left-hand side of the table": the left side ("hand" adds nothing)
    _rule(
        r"\b(left|right)(?:[- ]?hand(?:ed)?) (side|edge|end|half|part|corner|border)\b",
        r"\1 \2",
        "the yellow block on the left-hand side of the table",
    ),
    # "put it closest to the camera", "as near to me as possible": the front of the table
    # (the bottom of the picture; "closer to the camera than X" is below X)
    _rule(
        r"\b(it|them|down|is|be|goes|sits|ends up) (?:as )?(?:close|closest|nearest|near|closer|"
        r"nearer)(?: as possible)? to (?:the camera|me|the viewer|us)(?: as possible)?\b"
        r"(?! than)(?! from)",
        r"\1 near the front edge of the table",
        "put it closest to the camera",
    ),
    # "the duck placed to the left side of the plate": to the left of it
    _rule(
        r"\bto the (left|right) side of (?=(?:the|a|an|this|that) )(?!(?:the|a) (?:table|"
        r"tabletop|image|picture|photo|frame)\b)",
        r"to the \1 of ",
        "the duck placed to the left side of the plate",
    ),
    # "toward the back right", "the front left corner": the camera looks down, the back
    # is the top of the picture
    _rule(
        r"\b(back|rear|front)[- ](left|right)\b",
        lambda m: ("top " if m.group(1) in ("back", "rear") else "bottom ") + m.group(2),
        "put it toward the back right",
    ),
    # "near the edge", "along the border": the table's ("of the table" left unsaid)
    _rule(
        r"\b(?<!table )(?<!tray )(?<!bowl )(?<!box )(?<!plate )"
        r"(the (?:(?:near|nearest|closest|far|farthest|furthest|left|right|top|bottom|upper|lower|"
        r"front|back) )?(?:edge|edges|border|perimeter|boundary))\b(?! of\b)(?!'s)",
        r"\1 of the table",
        "put it near the edge",
    ),
    # "the black and white ball" (a checkered ball, a dotted domino): a white thing with
    # black on it, one object (a plural noun after it is two colours of a pair:
    # "between the black and white cylinders")
    _rule(
        r"\b(?:black(?: and |-and-| ?& ?|/)white|white(?: and |-and-| ?& ?|/)black) "
        r"(?=(?:soccer |foot |checkered |chequered |spotted |dotted )?(?:[a-z]*[^s\W]|[a-z]*ss)\b"
        r"(?! (?:and|or)\b))",
        "white ",
        "put it near the black and white ball",
    ),
    # "not on the left of the mug but on its right": a correction of the side (only where
    # the second place names the same object; "not near the bowl but by the mug" keeps both)
    _rule(
        r"\bnot ((?:on|to|at|in|into|near|next|beside|by|above|below|under|left|right|behind|"
        r"over|inside|outside|close)\b(?:(?!\bbut\b).){3,80}?),? but (?:rather |instead |"
        r"actually )?(?=(?:on|to|at|by|along|in|near|next|beside|above|below|under|left|right|"
        r"behind|over|close)\b.*\b(?:its?|them)\b)",
        r"\1, no wait, ",
        "put it not on the left of the mug but on its right",
    ),
    # "put it below the mug, no wait, put it right of the tray": the speaker's last word
    # counts. Where the new place names the old one's object ("..., no wait, right of it")
    # the parser takes the old clauses back itself (cursor.CORRECTIONS) and keeps "it".
    _rule(
        r"^.*\b(?:no wait|wait no|wait|no actually|actually no|actually|sorry|i mean|"
        r"scratch that|correction|on second thought|on second thoughts|change of plans?)"
        r"\s*[,.;:!]+\s*(?=[a-z])(?!.*\b" + _ANCHOR_PRONOUN + r")"
        r"|^.*[.,;!?]\s*no\s*[,.;:!]+\s*(?=[a-z])(?!.*\b" + _ANCHOR_PRONOUN + r")",
        "",
        "no wait, put the duck below the tray instead",
    ),
    # "in the photo, ...", "i think ...", "ideally ...": a frame or an opinion first
    _rule(
        r"^(\W*)(?:(?:(?:in|on) (?:the|this) (?:photo|picture|image|frame|scene|view|shot)|"
        r"i think|i guess|i suppose|i feel like|i reckon|i believe|honestly|ideally|"
        r"basically|maybe|perhaps|probably|hmm+|um+|uh+|well|alright|okay|ok)\b\s*[,:]?\s+)+",
        r"\1",
        "in the photo, the duck should go left of the tray",
    ),
    # "below and slightly left of the mug": the hedge inside a direction pair
    _rule(
        r"\b(and|but) (?:slightly|a bit|a little|a touch|somewhat|just) (?=(?:to the )?"
        r"(?:left|right)\b|above\b|below\b|under\b|over\b)",
        r"\1 ",
        "the lego should sit below and slightly left of the mug",
    ),
    # "as far down as possible": the very bottom (of the table, or of the object before)
    _rule(
        r"\bas (far down|low|far up|high|far left|far to the left|far right|far to the right|"
        r"far forward|far back)(?: as (?:possible|you can|it goes|it can go|you are able))\b",
        lambda m: {
            "far down": "at the very bottom",
            "low": "at the very bottom",
            "far forward": "at the very bottom",
            "far up": "at the very top",
            "high": "at the very top",
            "far back": "at the very top",
            "far left": "at the far left",
            "far to the left": "at the far left",
            "far right": "at the far right",
            "far to the right": "at the far right",
        }[m.group(1)],
        "put the mug below the tray, as far down as possible",
    ),
    # "the bear that isn't at the top": the other one, at the bottom
    _rule(
        r"\b(?:that|which) (?:is not|isn'?t|is n't|isn t) (on|at|to) the (top|bottom|left|right)\b",
        lambda m: (
            f"{m.group(1)} the "
            + {"top": "bottom", "bottom": "top", "left": "right", "right": "left"}[m.group(2)]
        ),
        "put the mug next to the bear that isn't at the top",
    ),
    # "opposite the domino across the table": opposite it
    _rule(
        r"\b(opposite(?: to)? (?:the|a) (?:[a-z]+ ){0,3}?[a-z]+) across the (?:table|desk|room)\b",
        r"\1",
        "put the mug opposite the domino across the table",
    ),
    # "right of the mug by roughly one mug width": a length, which is not measured
    _rule(
        r",?\s*\bby (?:roughly |about |around |approximately |some |just )?(?:one|a|an|two|"
        r"three|half a|\d+(?:\.\d+)?) (?:[a-z]+[- ])?(?:widths?|lengths?|sizes?|diameters?)\b",
        "",
        "place the domino right of the mug by roughly one mug width",
    ),
    # "left of the tray, roughly halfway to the image border": a length, not measured
    _rule(
        r",?\s*\b(?:roughly |about |around |approximately )?(?:halfway|half way|part way|"
        r"partway|midway) (?:to|towards?) the (?:image |picture |photo |table )?(?:border|edge|"
        r"side|end)\b",
        "",
        "set the ball down to the left of the tray, roughly halfway to the image border",
    ),
    # "move the ball halfway to the tray": between where the ball is and the tray
    _rule(
        r"^(.*?\b(?:put|place|move|set|slide|push|bring|drop|shift|nudge|take) "
        r"(the (?:[a-z]+ ){0,3}?[a-z]+)) (?:roughly |about |around |approximately )?(?:halfway|"
        r"half way|midway|mid way) (?:to|towards?|between (?:it|itself) and) (?=(?:the|a) )",
        lambda m: f"{m.group(1)} halfway between {m.group(2)} and ",
        "move the ball halfway to the tray",
    ),
    # "to my left of the domino": the picture's left (the camera looks down from the front)
    _rule(
        r"\b(to|on|at) my (left|right)\b",
        r"\1 the \2",
        "put the jenga block to my left of the domino",
    ),
    # "the ball's current spot": the ball, where it is
    _rule(
        r"'s (?:current|present|original|old|starting) (?:spot|position|place|location)\b",
        "",
        "beside the red cylinder on the side nearest the ball's current spot",
    ),
    # "on the side away from the camera": the far side (the camera looks from the front)
    _rule(
        r"\bon the side (?:that is |which is )?(?:facing )?(away from|turned away from|"
        r"facing|nearest|closest to|nearer|closer to|towards?) (?:the camera|me|us|the viewer|"
        r"the robot)\b",
        lambda m: "on the far side" if "away" in m.group(1) else "on the near side",
        "put the domino next to the plate, but on the side away from the camera",
    ),
    # "right in front of the tray, centred": the relation's own centre line
    _rule(
        r",?\s*\b(?:nicely |roughly |more or less |perfectly )?(?:centred|centered)"
        r"(?: on it| with it| under it| above it)?\s*[.!]?\s*$",
        "",
        "position the ball right in front of the tray, centred",
    ),
    # "snugly between", "neatly beside": how, not where
    _rule(
        r"\b(?:snugly|neatly|carefully|gently|nicely|tightly|squarely|softly|safely|firmly)"
        r" (?=[a-z])",
        "",
        "place the domino snugly between the green and blue cylinders",
    ),
    # "near where the red and blue cylinders are": near them
    _rule(
        r"\b(near|next to|close to|by|beside|around) where ((?:the|a) (?:[a-z]+ ){0,6}?[a-z]+) "
        r"(?:are|is|sit|sits|lie|lies|stand|stands)\b",
        r"\1 \2",
        "put the ball near where the red and blue cylinders are",
    ),
    # "just left of center": of the table's centre
    _rule(
        r"\b(left|right) of (?:the )?(?:center|centre|middle)"
        r"(?=\s*(?:$|[,.;:!?]|(?:and|but|please|then|so)\b))",
        r"\1 of the centre of the table",
        "put the domino just left of center",
    ),
    # "the domino that's all by itself": the lone domino
    _rule(
        r"\b" + NP_WORDS + r" (?:(?:that|which)(?: is|'s| s| sits| stands| lies) )?"
        r"(?:all |off |out )?(?:by itself|on its own|alone|isolated|apart from the others|away "
        r"from the others|apart from the rest|away from the rest|separate from the others|"
        r"not (?:next to|near|beside|with|close to|by) (?:the )?(?:others|other ones|rest))"
        r"(?=\s*(?:$|[,.;:!?]|(?:and|but|then|please|so|on|at|in|towards?)\b))",
        lambda m: re.sub(r"^(the|a) ", r"\1 lone ", m.group(1)),
        "put the lego near the domino that's all by itself",
    ),
    # "where the two bowls meet": between them
    _rule(
        r"\b(?:roughly |about )?where (the (?:[a-z]+ ){0,3}?[a-z]+) (?:meet|touch|come together|"
        r"join|nearly touch|almost touch)\b",
        r"between \1",
        "put the lego roughly where the two bowls meet",
    ),
    # "line the duck up with the plate": in line with it
    _rule(
        r"\bline (the (?:[a-z]+ ){0,3}?[a-z]+|it) up (?=with )",
        r"put \1 in line ",
        "line the duck up with the plate",
    ),
    # "tuck the duck in next to the block": the particle says nothing of where
    _rule(
        r"\b(?:tuck|slot|fit|squeeze|slip|pop|stick|nestle) (the (?:[a-z]+ ){0,3}?[a-z]+|it) "
        r"(?:in|away|down) (?=(?:next|beside|between|by|near|close|right|left|above|below|under|"
        r"behind|in front|alongside|against)\b)",
        r"put \1 ",
        "tuck the duck in next to the jenga block",
    ),
    # "on the empty side of the table", "the middle of the empty space": the open area
    _rule(
        r"\b(?:on|at|in|to|into) the (?:emptiest|empty|free|open|clear|uncluttered|less "
        r"cluttered|least cluttered) (?:side|part|half|end|area|bit|region)(?: of the "
        r"(?:table|tabletop|desk|workspace))?(?! of)\b"
        r"|\bin the (?:middle|centre|center) of the (?:empty|free|open|clear) (?:space|area|spot|"
        r"region|part)\b",
        "in an open area",
        "put the duck on the empty side of the table",
    ),
    # "near but not on the plate": near it (the object stays off it anyway)
    _rule(
        r"\b(near|next to|close to|beside|by|against) but not (?:on|in|inside|touching|onto|"
        r"on top of) (?=(?:the|a|it) )",
        r"\1 ",
        "put the duck near but not on the plate",
    ),
    # "..., so that it doesn't block the plate": the object keeps off the others anyway
    _rule(
        r",?\s*\bso (?:that )?it (?:doesn'?t|does not|does n't|won'?t|will not|wo n't|isn'?t|"
        r"is not) (?:block|cover|touch|hide|obstruct|bump|hit|get in the way of|overlap|"
        r"blocking|covering|touching|in the way of) (?:the|a|any) (?:[a-z]+ ){0,3}?[a-z]+"
        r"\s*[.!]?\s*$",
        "",
        "put the duck next to the tray so that it doesn't block the plate",
    ),
    # "... below the tray instead": a trailing "instead" says nothing of where
    _rule(r",?\s*\binstead\s*[.!]?\s*$", "", "put the duck below the tray instead"),
    # "is there space ... ? put it there": the question says where
    _rule(
        r"\?\s*(?:if so,? |then |so |ok,? |okay,? )?(?:please )?(?:put|place|set|move|drop) "
        r"(?:it|that|this) there\b[.!]?\s*$",
        "",
        "is there space for the duck to the right of the cylinder? put it there",
    ),
    # "next 2 the plate": next to it
    _rule(
        r"\b(next|close|closer|near|nearer|up|over) 2 (?=(?:the|a|it|that|this)\b)",
        r"\1 to ",
        "plz put the duck next 2 the plate",
    ),
    # "1. pick up the duck 2. place it ...": steps numbered in a list
    _rule(
        r"(?:^|(?<=[\s,;:]))(?:step )?\d{1,2}[.):] +(?=[a-z])",
        " , ",
        "1. pick up the duck 2. place it right of the plate",
    ),
    # "the duck, next to the plate": the object to move, then where
    _rule(
        r"^\W*" + NP + r" ?[,:] +(?=(?:(?:just|right|directly|somewhere|a bit|a little) )?"
        r"(?:next|near|close|left|right|above|below|under|beneath|behind|in front|on|in|inside|"
        r"into|between|beside|by|to|far|at|toward|towards)\b)",
        r"put \1 ",
        "the duck, next to the plate",
    ),
    # "the lego: bottom right corner": the object to move, then a part of the table
    _rule(
        r"^\W*" + NP + r" ?[,:] +(?:the )?(?=(?:top|bottom|upper|lower|left|right|middle|centre|"
        r"center|far|near) )",
        r"put \1 at the ",
        "the lego: bottom right corner",
    ),
    # "tray, left side": the left side of the tray
    _rule(
        r"^\W*(?:the )?((?:[a-z]+ ){0,2}?[a-z]+) ?[,:] +(?:on |at |to )?(?:the |its )?(left|right|"
        r"top|bottom|far|near|front|back|upper|lower)(?: hand)? (side|end|edge|part)\W*$",
        r"on the \2 \3 of the \1",
        "tray, left side",
    ),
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
    # "a hand's width from the mug", "two finger widths away from it": a short gap, near
    _rule(
        r"\b(?:an?|one|two|a couple of) (?:hand|palm|finger|thumb)(?:'?s)? ?(?:width|breadth)s?"
        r" (?:(?:away|off|apart) )?from\b",
        "near",
        "put the block a hand's width from the mug",
    ),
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
    # "lines up with the domino vertically, above it": the axis said after the object
    _rule(
        r"\b(" + _ALIGNED + NP_WORDS + r") (?:vertically|horizontally)\b",
        r"\1",
        "put it so that it lines up with the domino vertically, above it",
    ),
    # "level with the bowl, on its right", "at the same height as the bowl but further
    # left", "in line with the ring, above it": the side named after the alignment
    _rule(
        r"\b(?:" + _ALIGNED + "|" + _SAME + ")" + NP + r",? (?:(?:and|but|just|directly|right|"
        r"only) )*(?:(?:on|to|at) )?its (left|right|top|bottom)(?: hand)?(?: side)?\b",
        _side_of,
        "level with the bowl, on its right",
    ),
    _rule(
        r"\b(?:" + _ALIGNED + "|" + _SAME + ")" + NP + r"(?:,|(?= (?:and|but|just|directly|"
        r"right|only|slightly|somewhat|a bit|a little|further|farther|more|over|to|on) )) "
        r"(?:(?:and|but|just|directly|right|only|slightly|somewhat|a bit|a little|a little bit|"
        r"further|farther|more|over) )*(?:(?:to|on|over to) the )?(left|right|higher|lower|up|down"
        r"|above|below)\b"
        r"(?! of (?!it\b|that\b|them\b))(?: (?:of|than) (?:it|that|them))?",
        _side_of,
        "at the same height as the bowl but further left",
    ),
    _rule(
        r"\b" + _ALIGNED + NP + r",? (?:(?:and|but|just|directly|right|slightly|a bit|a little)"
        r" )*((?:to the )?(?:left|right) of|above|below|under|underneath|beneath|over|behind|"
        r"in front of|next to|beside) (?:it|them)\b",
        r"\2 \1",
        "in line with the cylinder, above it",
    ),
    # "in line with the bowl and the domino": on the line through them, past the second
    _rule(
        r"\b" + _ALIGNED + NP + r" and " + NP_END,
        r"on the other side of \2 from \1",
        "in line with the bowl and the domino",
    ),
    # "level with the bowl", "at the same height as the bowl" with no side: beside it
    _rule(
        r"\b(?:" + _ALIGNED + "|" + _SAME + ")" + r"(?=(?:the|a) )",
        "beside ",
        "put it level with the bowl",
    ),
    # "just past the plate going right": to the right of the plate
    _rule(
        r"\b(?:just |a bit |a little |slightly )?(?:past|beyond) " + NP + r",? (?:going|heading|"
        r"moving|travelling|traveling|toward|towards|in the direction of) (?:the )?"
        r"(left|right|up|down|top|bottom|upward|downward)s?\b(?! of\b)(?: side| direction)?",
        _side_of,
        "just past the plate going right",
    ),
    # "on the side of the ball away from the plate": past the ball on the line from the
    # plate ("next to the ball, on the side away from the tray" stays near the ball and
    # far from the tray: the ball may lie in the tray)
    _rule(
        r"\b(?:(?:on|at|to|by) )?the (?:side|edge|part) of (?!the (?:table|tabletop|desk|"
        r"workspace|image|picture|photo)\b)" + NP + r",? (?:that is |which is |that |which )?"
        r"(?:facing |faces |turned |pointing |looking )?away from " + NP_END,
        r"past \1 from \2",
        "on the side of the ball away from the plate",
    ),
    # "on the side of the bowl facing the mug", "on the mug's side of the bowl": between
    # them, close to the bowl
    _rule(
        r"\b(?:(?:on|at|to|by) )?the (?:side|edge|part) of (?!the (?:table|tabletop|desk|"
        r"workspace|image|picture|photo)\b)" + NP + r",? (?:that is |which is |that"
        r" |which )?(?:facing|faces|face|nearest|nearest to|closest to|closer to|nearer to|"
        r"nearer|toward|towards|pointing at|pointing to|pointing toward|pointing towards|"
        r"looking at|turned to|turned toward|turned towards) " + NP_END,
        r"between \1 and \2 and close to \1",
        "on the side of the bowl facing the mug",
    ),
    _rule(
        r"\b(?:(?:on|at|to|by) )" + NP + r"'s side of " + NP_END,
        r"between \2 and \1 and close to \2",
        "put it on the mug's side of the bowl",
    ),
    # "close to the image border": the edge of the table the picture shows
    _rule(
        r"\bthe (?:image|picture|photo|photograph|frame|camera view)(?:'s)? (?:edge|border)s?\b"
        r"(?! of\b)",
        "the edge of the table",
        "place it close to the image border",
    ),
    # "on the tray edge", "by the bowl rim": the edge of that object
    _rule(
        r"\bthe (?!(?:left|right|top|bottom|near|far|front|back|upper|lower|outer|inner|north|"
        r"south|east|west|northern|southern|eastern|western|nearest|closest|farthest|furthest|"
        r"very|same|other|opposite|long|short|sharp|cutting|leading|image|picture|photo|"
        r"photograph|frame|camera|table|tabletop|desk|workspace|screen|view|empty|free|open|"
        r"vacant|clear|unoccupied|remaining|middle|centre|center)\b)([a-z]+) (edge|rim|"
        r"border|lip|corner)s?\b(?! of\b)",
        r"the \2 of the \1",
        "put it on the tray edge",
    ),
    # "halfway to the plate from the ball", "half of the way from the ball to the plate":
    # between them
    _rule(
        r"\b(?:about |roughly |around |approximately )?(?:halfway|half way|midway|mid way|"
        r"partway|part way|half of the way|part of the way) (?:to|towards?) " + NP + r" from ",
        lambda m: f"halfway between {m.group(1)} and ",
        "put it halfway to the plate from the ball",
    ),
    _rule(
        r"\b(?:about |roughly |around |approximately )?(?:halfway|half way|midway|mid way|"
        r"partway|part way|half of the way|part of the way) from " + NP + r" (?:to|towards?) ",
        lambda m: f"halfway between {m.group(1)} and ",
        "put it halfway from the ball to the plate",
    ),
    # "in the nearest free spot to the ball": near it
    _rule(
        r"\b(?:in |at |on |into )?(?:the |a )?(?:nearest|closest) (?:free |empty |open |clear |"
        r"available |vacant )?(?:spot|place|space|area|position|location|gap) (?:to|from) ",
        "near ",
        "put it in the nearest free spot to the ball",
    ),
    # "midway along the line from the plate to the ball": between them
    _rule(
        r"\b(?:(?:midway|halfway|partway|part way) (?:along|on) the (?:straight )?(?:line|path|"
        r"way|segment) (?:from|between|joining|connecting) " + NP + r" (?:to|and) |(?:along|on) "
        r"the (?:straight )?(?:line|path|segment) (?:between|joining|connecting) " + NP + " and )",
        lambda m: f"between {m.group(1) or m.group(2)} and ",
        "midway along the line from the plate to the ball",
    ),
    # "below the middle of the table": its bottom half
    _rule(
        r"\b(?:just |somewhere |anywhere )?(below|under|beneath|underneath|above|over|left of|"
        r"right of|to the left of|to the right of) the (?:middle|centre|center) (?:line )?of the "
        r"(?:table|tabletop|desk|image|picture|photo)\b",
        lambda m: (
            f"in the {_HALF_OF[m.group(1).removeprefix('to the ').removesuffix(' of')]}"
            " half of the table"
        ),
        "put the lego brick below the middle of the table",
    ),
    # "the centre of the image": the middle of the table
    _rule(
        r"\b(centre|center|middle) of the (?:image|picture|photo|photograph|frame|view|scene|"
        r"screen)\b",
        r"\1 of the table",
        "at the center of the image",
    ),
    # "the empty corner at the bottom right": the bottom right corner
    _rule(
        r"\bthe (?:(?:empty|free|open|vacant|clear|unused) )?corner (?:at|in|on|of) the "
        r"(top|bottom|upper|lower) (left|right)\b(?: corner)?",
        r"the \1 \2 corner",
        "move the duck to the empty corner at the bottom right",
    ),
    # ", about the same height" after a direction: level with its object, which "left of"
    # already is
    _rule(
        r",? (?:at )?(?:(?:about|roughly|approximately|more or less) )?(?:at )?(?:the )?same (?:height"
        r"|level|row)(?: as (?:it|that|them))?(?=\s*(?:$|[.;!?]))",
        "",
        "put the ball left of the box, about the same height",
    ),
    # "halfway along the top edge": the top edge of the table
    _rule(
        r"\b(?:halfway|midway|in the middle|at the middle|in the centre|in the center) (?:along|of)"
        r" the (top|bottom|left|right|upper|lower|far|near|front|back) (edge|side|border)"
        r"(?! of (?!the (?:table|tabletop|desk)\b))(?: of the (?:table|tabletop|desk))?",
        r"at the \1 \2 of the table",
        "put the plate halfway along the top edge",
    ),
    # "on the side facing the plate": the side closest to it
    _rule(
        r"\bon the side (?:that is |which is )?(?:facing|that faces|which faces|toward|towards|"
        r"turned to|turned toward|turned towards) (?=(?:the|a) )",
        "on the side closest to ",
        "just outside the box on the side facing the plate",
    ),
    # "outside the box on the side closest to the plate": which side of the box, not
    # which box (a clause of its own)
    _rule(
        r"(?<=[a-z]) on the side (?=(?:that is |which is )?(?:closest|nearest|nearer|closer)\b)",
        ", on the side ",
        "just outside the box on the side closest to the plate",
    ),
    # "at the bottom right": that corner of the table ("the bottom right of the tray" and
    # "close to the bottom left ball", where a noun follows, kept)
    _rule(
        r"\b(at|in|on|to|into|toward|towards) the (top|bottom|upper|lower) (left|right)"
        r"(?=\s*(?:$|[,.;:!?)]|(?:and|but|while|so|then|close|near|next|beside|by|please|"
        r"just|right|where|if|or|with|without|away|from|again|instead|too)\b))",
        r"\1 the \2 \3 corner",
        "position the duck at the bottom right, close to the plate",
    ),
    # "the corner furthest from the tray": the table's border band, far from the tray
    _rule(
        r"\b(?:(?:at|on|along|to|toward|towards|by|in|into) )?the (?:(?:outer|opposite) )?"
        r"(?:(?:edge|border|rim|corner|boundary)(?: of the (?:table|tabletop|desk|workspace))?|"
        r"(?:side|end) of the (?:table|tabletop|desk|workspace)) "
        r"(?:that is |which is )?(?:furthest from|farthest from|furthest away from|farthest away "
        r"from|away from) (?!the (?:camera|robot|viewer|observer)\b)" + NP_END,
        r"outside the table and far from \1",
        "place the ball in the corner furthest from the tray",
    ),
    # "the edge of the table nearest the ball", "the corner near the plate": the band
    # along the table's border ("outside" the table), near the ball
    _rule(
        r"\b(?:(?:at|on|along|to|toward|towards|by|in|into) )?the (?:(?:outer|closest|nearest) )?"
        r"(?:(?:edge|border|rim|corner|boundary)(?: of the (?:table|tabletop|desk|workspace))?|"
        r"(?:end|side) of the (?:table|tabletop|desk|workspace)) "
        r"(?:that is |which is )?(?:nearest to|nearest|closest to|closest|near to|near|next to|"
        r"by|beside|nearer to|nearer|closer to) (?!the (?:camera|robot|viewer|observer)\b)"
        + NP_END,
        r"outside the table and near \1",
        "put the domino at the edge of the table nearest the ball",
    ),
    _rule(
        r"\b(?:(?:at|on|along|to|toward|towards|by|near|close to) )?the (?:outer )?(?:edge|"
        r"edges|border|rim|perimeter|boundary) of the (?:table|tabletop|desk|workspace)\b|"
        r"\b(?:at|on|along|to|toward|towards|by|near|close to) the (?:table|tabletop|desk) ?(?:'s )?"
        r"(?:edge|border|rim)\b(?! (?:closest|nearest|near|nearer|closer|farthest|furthest|"
        r"facing|toward|towards)(?: to)? (?:me|us|you|the camera|the robot|the viewer)\b)",
        "outside the table",
        "put the domino near the edge of the table",
    ),
    _rule(
        r"\boutside the table (?:that is |which is )?(?:closest to|nearest to|nearest|closest|"
        r"near to|near|nearer to|closer to|by|next to|beside) (?=(?:the|a) )",
        "outside the table and near ",
        "outside the table near the ball",
    ),
    # "the table edge closest to me": the bottom of the picture (the camera's side)
    _rule(
        r"\bthe (?:table |tabletop |desk )?(edge|side|end|border)(?: of the (?:table|tabletop|desk))?"
        r" (?:that is |which is )?(closest|nearest|nearer|closer|farthest|furthest|further|farther)"
        r"(?: to| from)? (?:me|us|you|the camera|the viewer|the robot)\b",
        lambda m: (
            "the "
            + ("bottom" if m.group(2) in ("closest", "nearest", "nearer", "closer") else "top")
            + f" {m.group(1)} of the table"
        ),
        "put the domino at the table edge closest to me",
    ),
    # "so the tray is between it and the plate": on the other side of the tray
    _rule(
        r"\bso (?:that )?" + NP + r" (?:is|sits|lies|ends up|stands|will be|would be) (?:right |"
        r"directly |exactly )?(?:in )?between (?:it|them) and " + NP_END,
        r"on the other side of \1 from \2",
        "put the duck so the tray is between it and the plate",
    ),
    # "a little way from the tray": near it; "a long way from": far from it
    _rule(
        r"\ba (?:little|short|small|tiny|wee) (?:way|bit|distance) (?:away )?from\b",
        "near",
        "put the duck a little way from the tray",
    ),
    _rule(
        r"\b(?:a (?:long|good|fair) way|a long distance|a good distance) (?:away )?from\b",
        "far from",
        "a good way from the tray",
    ),
    # "where there is the most free space": the open area of the table
    _rule(
        r"\b(?:where|wherever) there (?:is|s) (?:the )?(?:most|more|lots of|plenty of|a lot of)"
        r" (?:free |empty |open )?(?:space|room)\b",
        "in an open area",
        "put the duck where there is the most free space",
    ),
    # "near whatever is in the tray": the objects in it
    _rule(
        r"\bwhatever (?:is|sits|lies|stands|s) (?=(?:in|on|inside|on top of|next to|near|beside)"
        r" )",
        "the things ",
        "put the duck near whatever is in the tray",
    ),
    # "drop it off next to the plate": drop it
    _rule(
        r"\b(drop|drops|set|sets) ((?:it|them|this|that|(?:the|a) (?:[a-z]+ ){0,2}?[a-z]+) )off"
        r"\b(?! (?:the|a|of)\b)",
        r"\1 \2",
        "grab the duck and drop it off right next to the plate",
    ),
    # "between the duck and whichever domino is nearer to it": the domino nearest the duck
    _rule(
        r"\b"
        + NP_WORDS
        + r" and (?:whichever|the) ((?:[a-z]+ ){0,2}?[a-z]+) (?:(?:that |which )?(?:is|are|"
        r"s) )?(nearer|closer|nearest|closest|farther|further|farthest|furthest) (?:to |from )?"
        r"(?:it|them)\b",
        lambda m: (
            f"{m.group(1)} and the {m.group(2)} "
            + ("nearest to" if m.group(3)[0] in "nc" else "farthest from")
            + f" {m.group(1)}"
        ),
        "between the duck and whichever domino is nearer to it",
    ),
    # "the duck's neighbour": the object nearest to the duck
    _rule(
        r"\b" + NP + r"'s (?:nearest |closest |next )?(?:neighbou?r|neighbou?ring object)\b",
        r"the object nearest to \1",
        "right of the duck's neighbour",
    ),
    # "the yellow object other than the mug" when the mug is the object being moved
    _rule(
        r"(?<=[a-z]) (?:other than|besides|apart from|except for|except|but not) ((?:the|a|an) "
        r"(?:[a-z]+ ){0,2}?[a-z]+)(?=\s*(?:$|[,.;!?]))",
        _other_than,
        "put the mug next to the yellow object other than the mug",
    ),
    # "avoiding the domino", "without touching the tray", "it must not touch the tray",
    # "make sure it does not touch the tray", "don't let it touch the tray": every region
    # keeps off the scene's objects already (the free space, the footprint's placement),
    # so these add nothing; read as "far" they would send the object across the table
    # ("left of the plate and avoid the domino" moved 340 px from the plate's side)
    _rule(
        r",? (?:(?:and|but|while) )?(?:(?:please )?(?:make sure|making sure|ensure|ensuring|"
        r"be sure|check) (?:that )?it (?:does not|doesn't|doesnt|won't|will not|is not|isn't) "
        r"|(?:do not|don't|dont|never) let it |it (?:must|should|shall|may|can) (?:not|never) "
        r"|it (?:mustn't|shouldn't|can't|cannot) |(?:without|not|never) (?:it )?)"
        r"(?:touch|touching|touches|hit|hitting|bump into|bumping into|contact|contacting|"
        r"collide with|colliding with|knock|knocking|knock over|knocking over|overlap|"
        r"overlapping) " + NP_WORDS + r"(?=\s*(?:$|[,.;!?]|and\b|but\b))"
        r"|,? (?:(?:and|but|while) )?(?:avoid|avoiding|steer clear of|steering clear of|"
        r"keep clear of|keeping clear of|staying clear of|stay clear of) "
        + NP_WORDS
        + r"(?=\s*(?:$|[,.;!?]|and\b|but\b))",
        "",
        "put the duck near the plate, avoiding the domino",
    ),
    # "the ring with the purple colour", "the block of a dark red colour", "the bowl in a
    # pink shade": the colour as an adjective (read as "the ring coloured purple")
    _rule(
        r" (?:with|of|in|having|that has|which has) (?:a |the |an )?([a-z]+(?: [a-z]+)?) "
        r"(?:colou?r|colou?ring|hue|shade|tint|tone|finish|paint)\b",
        _appositive_colour,
        "put it near the ring with the purple colour",
    ),
    # "the cylinder, which is red": the red cylinder
    _rule(
        r" ?, (?:which|that) (?:is|are) ([a-z]+(?: (?:or|and) [a-z]+)?)(?=\s*(?:$|[,.;!?]))",
        _appositive_colour,
        "put the mug below the cylinder, which is red",
    ),
    # "find a spot for the duck close to the plate": put the duck there
    _rule(
        r"\b(?:find|pick|choose|get) (?:a |some |the )?(?:good |nice |free )?(?:spot|place|space|"
        r"room|position|location) for ",
        "put ",
        "could you find a spot for the duck close to the plate?",
    ),
    # "anywhere on the table except near the tray": far from it
    _rule(
        r"\b(?:anywhere|somewhere|any place|anyplace|wherever)(?: (?:on|in) the (?:table|desk|"
        r"tabletop|workspace|picture|image))? (?:but|except|other than|apart from|besides|not) "
        r"(?:near|next to|close to|by|beside|around|right by|anywhere near) (?=(?:the|a) )",
        "far from ",
        "put the duck anywhere on the table except near the tray",
    ),
    # "anywhere but the tray": off it
    _rule(
        r"\b(?:anywhere|somewhere|any place|anyplace|wherever)(?: (?:on|in) the (?:table|desk|"
        r"tabletop|workspace|picture|image))? (?:but|except|other than|apart from"
        r"|besides|not) (?:on |in |inside |into |onto )?(?=(?:the|a) )",
        "outside ",
        "put the duck anywhere but the tray",
    ),
    # "below the jenga block's right side", "below the right end of the block": below
    # it and to its right; "left of the bowl's top side": left of it and above it
    _rule(
        r"\b(below|under|beneath|underneath|above|over) (?:(the (?:[a-z]+ ){0,3}?[a-z]+) ?'s "
        r"(left|right)(?:[- ]hand)?|the (left|right)(?:[- ]hand)? (?:side|end|half|part|edge) of "
        r"(the (?:[a-z]+ ){0,3}?[a-z]+)(?=\s*(?:$|[,.;!?]|(?:and|but|while|near|next|so)\b)))"
        r"(?: side| end| half| part| edge)?\b",
        lambda m: (
            f"{m.group(1)} {m.group(2) or m.group(5)} and to the "
            f"{m.group(3) or m.group(4)} of {m.group(2) or m.group(5)}"
        ),
        "put it below the jenga block's right side",
    ),
    _rule(
        r"\b((?:to the )?(?:left|right) of) (?:(the (?:[a-z]+ ){0,3}?[a-z]+) ?'s "
        r"(top|bottom|upper|lower)|the (top|bottom|upper|lower) (?:side|end|half|part|edge) of "
        r"(the (?:[a-z]+ ){0,3}?[a-z]+)(?=\s*(?:$|[,.;!?]|(?:and|but|while|near|next|so)\b)))"
        r"(?: side| end| half| part| edge)?\b",
        lambda m: (
            f"{m.group(1)} {m.group(2) or m.group(5)} and "
            f"{_SIDE_OF[m.group(3) or m.group(4)]} {m.group(2) or m.group(5)}"
        ),
        "put it left of the bowl's top side",
    ),
    # "left-above the ring", "right-below the bowl": the diagonal, vertical side first
    # ("right below the bowl" is directly below it)
    _rule(
        r"\b(left(?=[- ])|right(?=-))[- ](above|below|under|beneath|over)(?: of)? (?=(?:the|a) )",
        lambda m: f"{_VERTICAL_OF.get(m.group(2), m.group(2))} {m.group(1)} of ",
        "put it left-above the ring",
    ),
    # "up and to the left from the ring": of it
    _rule(
        r"\b((?:up|down|above|below) and (?:to the )?(?:left|right)) from (?=(?:the|a) )",
        r"\1 of ",
        "put it up and to the left from the ring",
    ),
    # "towards the north-west of the ring": to it
    _rule(
        r"\btowards? the (?=(?:north|south|east|west)(?:[- ]?(?:east|west))? of\b)",
        "to the ",
        "put it towards the north-west of the ring",
    ),
    # "the left two dominoes", "the top three balls": the two dominoes on the left
    _rule(
        r"\bthe (left|right|top|bottom|upper|lower|leftmost|rightmost|topmost|bottommost) "
        r"(two|three|four|five|2|3|4|5) ([a-z]+s)\b",
        lambda m: (
            f"the {m.group(2)} {m.group(3)} on the {_POSITION_SIDE.get(m.group(1), m.group(1))}"
        ),
        "put it between the left two dominoes",
    ),
    # "the rightmost one among the blocks", "the biggest one of the bowls": of them
    _rule(
        r"\b([a-z]+most|first|second|third|last|biggest|largest|smallest|tallest|nearest|"
        r"closest|farthest|furthest|highest|lowest|top|bottom|left|right|upper|lower) "
        r"(?:one )?(?:among|amongst|out of|from among|of) (?:all )?(the|these|those) ",
        r"\1 of \2 ",
        "put it left of the rightmost one among the blocks",
    ),
    # "left of the cylinder, which is below the cube": what the cylinder is (not a second
    # place); the comma dropped, the clause reads as the cylinder's qualifier
    _rule(
        r" ?, (?=(?:which|that) (?:is|are|sits|lies|stands) (?:(?:just|directly|right) )?"
        r"(?:(?:to the |on the )?(?:left|right) of|above|below|under|beneath|behind|in front of|"
        r"next to|beside|near|inside|in|on) )",
        " ",
        "put it left of the cylinder, which is below the blue cube",
    ),
    # "the item located at the bottom right", "the ball that is in the top left corner":
    # the position phrase right after the noun (a relative clause wants a relation)
    _rule(
        r"\b(?:that is|which is|that's|that sits|that lies|located|positioned|situated|"
        r"sitting|lying|placed|found) (?=(?:at|in|on|over|towards?) the (?:(?:top|bottom|upper|"
        r"lower|far|near) )?(?:top|bottom|upper|lower|left|right|middle|centre|center)"
        r"(?: (?:corner|side|edge|part|half|end|area|section|row))?\b(?! of\b)(?!-))",
        "",
        "put it near the item located at the bottom right",
    ),
    # "the block (that is) second from the left": the ordinal before the noun
    _rule(
        r"\b(the) ((?:(?!(?:that|which|is|of|and|to)\b)[a-z]+ ){0,2}?[a-z]+),? "
        r"(?:(?:that|which) is |that's |which's )?"
        r"(first|second|third|fourth|fifth|sixth|last|next to last|second to last|"
        r"\d+(?:st|nd|rd|th)) (?:one )?((?:counting )?from the (?:left|right|top|bottom))\b",
        r"\1 \3 \2 \4",
        "put it beside the block that is second from the left",
    ),
    # "on the left relative to the bowl", "to the left with respect to the cylinder",
    # "above, relative to the plate": a side and the object it is taken from
    _rule(
        r"\b(left|right|top|bottom|north|south|east|west|front|back)((?:[ -]hand)?(?: side)?)"
        r",? (?:relative to|with respect to|in relation to|compared to|compared with|"
        r"with reference to|in reference to|wrt|w\.r\.t\.?) ",
        r"\1\2 of ",
        "put it on the left relative to the white bowl",
    ),
    _rule(
        r"\b(above|below|under|beneath|underneath|over|behind|higher|lower),? "
        r"(?:relative to|with respect to|in relation to|compared to|compared with|"
        r"with reference to|in reference to|wrt|w\.r\.t\.?) ",
        lambda m: m.group(1) + (" than " if m.group(1) in ("higher", "lower") else " "),
        "put it above, relative to the plate",
    ),
    # "remove the cylinder from the tray, putting it below the plate": out of the tray
    _rule(
        r"\b(?:remove|take|lift|pull|get) (it|them|(?:the|a) (?:[a-z]+ ){0,3}?[a-z]+) "
        r"(?:out of|from|off of|off) (?=(?:the|a) )",
        r"move \1 out of ",
        "remove the cylinder from the tray, putting it below the plate",
    ),
    # "so that it touches the plate", "so it just touches the plate": touching it
    _rule(
        r"\b(?:so (?:that )?)?it (?:just |barely |lightly )?(?:touches|touch|is touching|rests "
        r"against|leans against|is resting against|is leaning against|abuts|is flush against)"
        r"(?= (?:the|a) )",
        "touching",
        "put it so that it touches the plate",
    ),
    # "the plate's immediate left": the plate's left
    _rule(
        r"'s (?:immediate|direct|exact|very|nearest) (?=(?:left|right|top|bottom|front|back|"
        r"upper|lower|far|near)\b)",
        "'s ",
        "put it to the plate's immediate left",
    ),
    # "avoid the tray and put the duck ...": every placement keeps off the objects
    _rule(
        r"^\W*(?:avoid|stay away from|keep away from|keep clear of|steer clear of|mind) "
        + NP
        + r" ?(?:,|and|then|, and|and then) ",
        "",
        "avoid the tray and put the duck near the plate",
    ),
    # "left of the plate rather than right of it", "... instead of the left": the side
    # asked for already says it
    _rule(
        r",? (?:rather than|instead of|and not|but not) (?:to the |on the |at the |in the |the )?"
        r"(?:left|"
        r"right|above|below|top|bottom|under|over|behind|in front)(?: hand)?(?: side)?(?: of"
        r" (?:it|them|that|(?:the|a) (?:[a-z]+ ){0,3}?[a-z]+))?(?=\s*(?:$|[,.;!?]))",
        "",
        "put the duck left of the plate rather than right of it",
    ),
    # "but not between the plate and the domino": outside the gap (dropped: the other
    # clauses' regions seldom reach into it)
    _rule(
        r",? (?:but |and )?not (?:in )?between " + NP + r" and " + NP_END,
        "",
        "next to the plate but not between the plate and the domino",
    ),
    # "where it won't be in the way (of the tray)": out of the way
    _rule(
        r"\b(?:where|so that|so) it(?:'s| is)? (?:won'?t|won t|will not|wouldn'?t|wouldn t|would "
        r"not|doesn'?t|doesn t|does not|isn'?t|isn t|is not|not) (?:be )?(?:in the way|get in "
        r"the way|block anything|obstruct anything)(?: of " + NP + r")?",
        "out of the way",
        "place the duck where it won't be in the way of the tray",
    ),
    # "the far left side of the table": its left side
    _rule(
        r"\bthe far (left|right)((?: hand)? (?:side|end|edge|part|half)) of the (table|"
        r"tabletop|desk|image|picture|photo)\b",
        r"the \1\2 of the \3",
        "shift the lego over to the far left side of the table",
    ),
    # "near the bottom edge": of the table (an object's edge says whose)
    _rule(
        r"\b(near|at|along|by|on|to|toward|towards|close to|against) the (top|bottom|left|right|"
        r"far|near|front|back|upper|lower) (edge|border)\b(?! of\b)",
        r"\1 the \2 \3 of the table",
        "put the lego near the bottom edge, under the domino",
    ),
    # "off to the left of": to the left of
    _rule(r"\boff (?=to the )", "", "off to the left of everything"),
    # ", leaving a small gap": how the object is placed, not where
    _rule(
        r",? (?:leaving|leave|with|keeping|keep) (?:a |some )?(?:(?:small|little|tiny|bit of|"
        r"bit of a|slight|narrow) )?(?:gap|space|room|clearance|margin)(?: between (?:them|it and"
        r" (?:it|them)))?(?=\s*(?:$|[,.;!?]))",
        "",
        "right above the cube, leaving a small gap",
    ),
    # "2x", "x2": times (before the comparatives: "2x further from X than A is" is a
    # distance)
    _rule(r"(\d+(?:\.\d+)?)\s*x\b", r"\1 times", "2x as far"),
    _rule(r"\bx\s*(\d+(?:\.\d+)?)\b", r"\1 times", "x2 the distance"),
    # distances said other ways: "the bowl-to-domino distance", "the distance separating
    # A and B", "as far apart as the bears", "spaced like the two bears", "the same
    # distance the bears are apart", "so that its distance to X equals the distance from A
    # to B", "the same distance away as A is from it"
    _rule(
        r"\bthe ([a-z]+(?: [a-z]+)?)[- ]to[- ](?:the )?([a-z]+(?: [a-z]+)?) (distance|gap|spacing|"
        r"separation)\b",
        r"the \3 between the \1 and the \2",
        "by an amount equal to the bowl-to-domino distance",
    ),
    _rule(
        r"\b(distance|gap|spacing|separation|space) (?:that |which )?(?:separating|separates|"
        r"dividing|divides|that is between|which is between) " + NP + r" (?:and|from) ",
        r"\1 between \2 and ",
        "at the distance separating the bowl and the domino",
    ),
    _rule(
        r"\b(?:(?:by|at|with) )?(?:the same distance|the same gap|as far|as much|the distance)"
        r" (?:as |that )?" + NP + r" (?:are|is) (?:apart|from each other|from one another)\b",
        r"at the distance between \1",
        "below the domino by the same distance the bears are apart",
    ),
    _rule(
        r"\b(?:spaced|separated|apart) (?:like|as|the same as|as far as|as much as) " + NP_END,
        r"at the distance between \1",
        "above the domino, spaced like the two bears",
    ),
    _rule(
        r"\bso (?:that )?its (?:distance|gap) (?:to|from) " + NP + r" (?:equals|is equal to|is the"
        r" same as|matches|is) the (?:distance|gap) (?:from|between) "
        + NP
        + r" (?:to|and) "
        + NP_END,
        r"as far from \1 as \2 is from \3",
        "so that its distance to the domino equals the distance from the bowl to the block",
    ),
    _rule(
        r"\b(of|from|to|by|near|beside) "
        + NP
        + r",? (?:at )?the same distance (?:away )?as "
        + NP
        + r" (is|are) from (?:it|them)\b",
        r"\1 \2, at the same distance as \3 \4 from \2",
        "right of the upper bear, the same distance away as the lower bear is from it",
    ),
    # "the same distance from the plate as the domino is from the tray": as far from
    _rule(
        r"\b(?:(?:at|by|with) )?(?:the )?same (?:distance|gap) (?:away )?(?:from|to) "
        + NP
        + r" as "
        + NP
        + r" (is|are) (from|to) (?=(?:the|a) )",
        r"as far from \1 as \2 \3 from ",
        "put it the same distance from the plate as the domino is from the tray",
    ),
    # "the same distance from the duck as the lower domino is": as far from the duck
    _rule(
        r"\b(?:(?:at|by|with) )?(?:the )?same (?:distance|gap) (?:away )?(?:from|to) "
        + NP
        + r" as "
        + NP
        + r" (is|are)\b(?! from| to| away)",
        r"as far from \1 as \2 \3",
        "put the cylinder the same distance from the duck as the lower domino is",
    ),
    # "as far from the plate as from the domino", "as close to X as to Y": equidistant
    _rule(
        r"\bas (?:far|close|near) (?:away )?(?:from|to) "
        + NP
        + r",? as (?:from|to) (?=(?:the|a) )",
        r"equidistant from \1 and ",
        "put it as far from the plate as from the domino",
    ),
    # "at double the distance from the plate that the domino is": twice as far from it
    _rule(
        r"\b(?:(?:at|by|with) )?(double|twice|triple|thrice|half|(?:\d+(?:\.\d+)?|two|three|four|"
        r"five|one and a half) times) the distance (?:away )?from "
        + NP
        + r" (?:that|as|which) "
        + NP
        + r" (is|are)\b(?! from)",
        lambda m: (
            f"{_TIMES.get(m.group(1), m.group(1))} as far from {m.group(2)} as "
            f"{m.group(3)} {m.group(4)}"
        ),
        "put it at double the distance from the plate that the domino is",
    ),
    # "by the same distance as the jenga block is to its right": from it
    _rule(
        r"\b((?:by|at|with) (?:the same distance|the same gap|as much) as "
        + NP
        + r" (?:is|are)) (?:to|on) (?:its|their) (?:left|right|top|bottom|side)"
        r"(?: side)?\b",
        r"\1 from it",
        "put it left of the domino by the same distance as the jenga block is to its right",
    ),
    # ", separated from it by twice the distance between A and B": at that distance
    _rule(
        r",? (?:separated|spaced|set apart|offset|kept apart|apart) (?:from (?:it|them) )?by "
        r"(?=(?:twice|double|triple|half|the|a|\d|one|two|three|four|five)\b)",
        " at ",
        "right of the plate, separated from it by twice the distance between the tray and the "
        "domino",
    ),
    # "the domino-jenga distance": between them
    _rule(
        r"\bthe ([a-z]+)-([a-z]+) (distance|gap|spacing|separation)\b",
        r"the \3 between the \1 and the \2",
        "at double the domino-jenga distance",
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
    # "let's have the duck above the domino" (no verb: "... sit left of" is the rule
    # before): put it there
    _rule(
        r"^(\W*)(?:let's |lets |let us |please |can you |could you |i'd like to |i want to )?"
        r"have (?=(?:the|a|an|it|that|this) )",
        r"\1put ",
        "let's have the duck above the upper domino",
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
    # "towards the bottom of the picture": towards the bottom (the table's, or after a
    # clause beside one object that object's side); "... of the image from the peg" is
    # a direction from the peg and stays
    _rule(
        r"\b(towards?) the (left|right|top|bottom|front|back)(?: (?:side|part|half|area))? "
        r"of the (?:picture|image|photo|photograph|frame|view|screen|shot|scene)\b(?! from)"
        r"|\b(towards?) the (left|right|top|bottom|front|back) of the (?:table|tabletop|desk|"
        r"workspace)\b(?! from)",
        lambda m: f"{m.group(1) or m.group(3)} the {m.group(2) or m.group(4)}",
        "towards the bottom of the picture",
    ),
    # "so that the bowl is between it and the domino": beyond the bowl, seen from the
    # domino
    _rule(
        r"\b(?:(?:so|such) (?:that )?|in such a way that |with |where |so as to have )"
        + NP_WORDS
        + r" (?:is |sits |lies |stands |ends up |comes )?(?:right |directly |exactly )?"
        r"(?:in )?between (?:it|them) and " + NP_WORDS + r"(?=\s*(?:$|[,.;!?]|and\b|but\b))",
        r"on the opposite side of \1 from \2",
        "so that the bowl is between it and the domino",
    ),
    # "at the far right edge": the table's right edge
    _rule(
        r"\b(?:at|on|along|by|to|against) the (?:far |very |extreme )?(left|right|top|bottom) "
        r"(?:hand )?(edge|border)\b(?! of)",
        r"near the \1 \2 of the table",
        "put the lego at the far right edge",
    ),
    # "hand me the mug and put it ...": pick the mug up
    _rule(r"\b(?:hand|give|pass) (?:me|us) ", "pick up ", "hand me the mug and put it"),
    _rule(r"\b(grab|get|fetch|bring|find) (?:me|us) ", r"\1 ", "grab me the mug"),
    # "the plate should have the duck on its left": put the duck to the plate's left
    _rule(
        r"^(\W*)"
        + NP
        + r" (?:should|must|needs to|has to|will|ought to)? ?(?:have|has|get|gets) "
        + NP
        + r" (?:on|to|at) (?:its|their) (left|right|top|bottom|front|back|far|near)"
        r"(?:[- ]hand)?(?: side)?\b",
        lambda m: f"{m.group(1)}put {m.group(3)} on {m.group(2)}'s {m.group(4)}",
        "the plate should have the duck on its left",
    ),
    # "left of where the plate is": of the plate (a relation before it: the object's place)
    _rule(
        r"\b(of|from|to|near|beside|by|than|above|below|under|behind|between|and) where "
        r"((?:the|that|this) (?:[a-z]+ ){0,6}?[a-z]+) (?:is|sits|lies|stands|are)"
        r"(?: (?:now|currently|right now|at the moment))?\b",
        r"\1 \2",
        "put the duck left of where the plate is",
    ),
    # "put the mug where the domino is", "swap the mug with the domino": in its place
    _rule(
        r"\bwhere ((?:the|that|this) (?:[a-z]+ ){0,6}?[a-z]+) (?:is|sits|lies|stands|was)"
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
        r"\b(left|right|top|bottom|upper|lower|north|south|east|west|close|near|far|middle|"
        r"centre|center)-?ish\b",
        r"\1",
        "put it left-ish of the bowl",
    ),
    # "the 2nd block", "the 3rd ball from the right": ordinals in digits
    _rule(r"\b(\d{1,2}) ?(?:st|nd|rd|th)\b", _ordinal_word, "the 2nd cylinder from the left"),
    # "whichever lego brick is closer to ...": the lego brick that is closer to ...
    _rule(r"\bwhichever of (?:the |these |those )?", "whichever ", "whichever of the bricks"),
    _rule(
        r"\bwhichever((?: [a-z]+){1,4}?) (is|are)\b",
        r"the\1 that \2",
        "whichever brick is closer",
    ),
    _rule(r"\bwhichever\b", "the", "next to whichever"),
    # "put the lego in the bowl that is closer to it", "... the bowl nearest it": nearest
    # the object being moved (named after the verb)
    _rule(
        r"^(.*?\b(?:put|place|move|set|drop|slide|push|bring|take|pop|stick|shift) "
        r"(the (?:[a-z]+ ){0,3}?[a-z]+)) (.*?[a-z]) (?:(?:(?:that|which)"
        r" (?:is|are) |(?:is|are) )(closest|nearest|closer|nearer)(?: to (?:it|itself))?|"
        r"(closest|nearest|closer|nearer) to (?:it|itself))(?=\s*(?:$|[,.;!?]))",
        lambda m: (
            f"{m.group(1)} {m.group(3)} "
            + ("closest" if (m.group(4) or m.group(5)) in ("closest", "closer") else "nearest")
            + f" to {m.group(2)}"
        ),
        "put the lego in whichever bowl is closer to it",
    ),
    # "by -3 times": a sign, kept
    _rule(r"(?<![\w.])-\s*(?=\d)", " minus ", "by -3 times"),
    # "about 5 cm away from the bowl", "2 inches from the domino": a short measured gap
    # is near (the length itself is skipped: the scene has no scale)
    _rule(
        r"\b(\d+(?:\.\d+)?|a few|a couple(?: of)?|one|two|three|four|five|an|a) ?"
        r"(mm|millimet(?:re|er)s?|cms?|centimet(?:re|er)s?|inch(?:es)?)"
        r" (?:(?:away|off|apart) )?from\b",
        _measured_from,
        "about 5 cm away from the bowl",
    ),
    # "inside the triangle formed by the cylinders", "at the centre of the square made by
    # the blocks": the middle of those objects
    _rule(
        r"\b(?:(?:inside|within|in|into|to) |(?:at|in|to|into) the (?:very )?(?:centre|center|"
        r"middle) of )(?:the|a) (?:triangle|square|rectangle|quadrilateral|diamond|polygon|"
        r"shape|area|space|region|circle|ring|gap|outline|figure) (?:that is |which is )?"
        r"(?:formed|made|enclosed|defined|bounded|outlined|marked|created|framed|spanned) by ",
        "in the middle of ",
        "put it inside the triangle formed by the cylinders",
    ),
    # "move the duck two duck lengths to the right", "nudge the mug down a little": from
    # where the object is now (a bare side after "move" alone stays the table's side)
    _rule(
        rf"^(.*?\b{_SHIFT_VERBS}) (the (?:[a-z]+ ){{0,3}}?[a-z]+) (?:({_SHIFT_AMOUNT}) )?"
        r"(?:(?:to|towards|toward) the (left|right)|(left|right|up|upwards?|down|downwards?))"
        r"(?: a (?:little|bit|tad|touch)(?: bit)?| slightly| somewhat)?(?=\s*(?:$|[,.!?]|please))",
        _shift,
        "move the duck two duck lengths to the right",
    ),
    # "above the tray's top edge", "just off the left side of the tray": that side of it
    _rule(
        r"\b(above|over|below|under|beneath|left of|right of|beyond|past|off|outside|just off) "
        r"the ((?:[a-z]+ ){0,2}?[a-z]+)(?:'s| is) (left|right|top|bottom|upper|lower)(?: hand)? "
        r"(?:edge|side|end|border|rim)\b",
        lambda m: _edge_side(m.group(1), m.group(3), f"the {m.group(2)}"),
        "put it above the tray's top edge",
    ),
    _rule(
        r"\b(above|over|below|under|beneath|left of|right of|beyond|past|off|outside|just off) "
        r"the (left|right|top|bottom|upper|lower)(?: hand)? (?:edge|side|end|border|rim) of "
        r"(?!the (?:table|tabletop|image|picture|photo|frame)\b)(?=(?:the|a) )",
        lambda m: _edge_side(m.group(1), m.group(2), ""),
        "put it just off the left side of the tray",
    ),
    # "on the bowl's left, near its edge": near it
    _rule(
        r"\b(near|by|along|at|close to|next to|beside) its (?:edge|rim|border|side|outline)\b",
        r"\1 it",
        "on the bowl's left, near its edge",
    ),
    # "outside the tray, near its bottom edge": below it
    _rule(
        r"\b(?:near|by|along|at|close to|next to|beside) its (left|right|top|bottom|upper|lower)"
        r"(?: hand)? (?:edge|side|end|border|rim)\b",
        lambda m: f"{_SIDE_RELATION[m.group(1)]} it",
        "outside the tray, near its bottom edge",
    ),
    # "near none of the bowls", "next to neither bowl": far from them
    _rule(
        r"\b(?:near|next to|close to|beside|by) (?:none of|neither(?: of)?) (?:the )?",
        "far from the ",
        "put it near none of the bowls",
    ),
    # "on the same side of the bowl as the domino": beside the bowl, toward the domino
    _rule(
        rf"\b(?:on|at|to) the same side of {NP_WORDS} as {NP_END}",
        r"near \1 and between \1 and \2",
        "put it on the same side of the bowl as the domino",
    ),
    # "..., on the same side" (of what, unsaid): nothing to read
    _rule(r",? (?:on|at) the same side\s*(?=$|[.!?])", "", "above the mug, on the same side"),
    # "kitty-corner from the plate, down and to the left": the diagonal it names
    _rule(
        r"\b(?:(?:kitty|catty|cater)[- ]?corner(?:ed)?|diagonally|diagonal)(?: across)? (?:from|to) "
        + NP_WORDS
        + r",? (?:going |heading |toward the |towards the |to the |on the )?(?:(up|down|above|"
        r"below|upper|lower|top|bottom)(?: and | )(?:to the )?(left|right)|(left|right)(?: and | )"
        r"(up|down|above|below|upper|lower|top|bottom))\b",
        _diagonal_from,
        "put it kitty-corner from the plate, down and to the left",
    ),
    # "diagonally to the right of the plate": to its right (which diagonal is unsaid)
    _rule(
        r"\bdiagonally (?=(?:to|on) the (?:left|right) (?:side )?of\b)",
        "",
        "put it diagonally to the right of the plate",
    ),
    # "due east of the domino", "directly north of": the compass point itself
    _rule(r"\bdue (north|south|east|west)", r"\1", "put it due east of the domino"),
    # "the thing that looks like a duck", "the object shaped like a ball": a duck, a ball
    _rule(
        r"\b(?:the|a) (?:thing|object|item|toy|one|shape)(?: that| which)? (?:looks|look|looking|"
        r"is shaped|shaped|resembles|resembling)(?: like| as)? (?:a|an|the) ",
        "the ",
        "put it right of the thing that looks like a duck",
    ),
    # "put it in the tray, top left (corner)": that corner of the container
    _rule(
        r"\b((?:in|on|into|onto|inside) (?:the|a) (?:[a-z]+ ){0,2}?[a-z]+),? (?:in the |at the |"
        r"on the |toward the |towards the )?(top|bottom|upper|lower) ?(left|right)(?: hand)?"
        r"(?: corner| part| side| area| quarter)?\s*(?=$|[.!?])",
        r"\1 in the \2 \3",
        "put it on the tray, top left",
    ),
    _rule(r"-", " ", "teddy-bear"),
    _rule(r";", " , ", "left of the ring; above the cube"),  # a clause boundary
    # "... the purple mug? ta", "left of the plate. thanks!": a sentence's end is a boundary
    _rule(r"[?!]+|\.(?=\s|$)", " , ", "put it besides the mug? ta"),
    _rule(r"\b(colou?red|tinted|hued)\b", " ", "the rose coloured bowl"),
    _rule(r"(\w)'s\b", r"\1 is", "the mug's left"),
)


def rewrite(text: str) -> str:
    """``text`` (lower case, folded) with every rule of :data:`REWRITES` applied in order."""
    for rule in REWRITES:
        text = rule.apply(text)
    return text
