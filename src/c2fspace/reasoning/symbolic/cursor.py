"""The parser's cursor over tokens, and the grammar's own word tables.

:class:`Cursor` holds the token list and position and the small matching helpers
every part of the parser uses; the parts (:mod:`.references`, :mod:`.distances`,
:mod:`.clauses`, :mod:`.parser`) are mixins over it. The word tables come from
``words.json`` through :mod:`.words`.
"""

from __future__ import annotations

from c2fspace.core.errors import ParseError
from c2fspace.reasoning.symbolic.lexicon import (
    ALONG_PHRASES,
    ATTRIBUTE_WORDS,
    COLOURS,
    FACTOR_WORDS,
    ORDINALS,
    POSITION_PHRASES,
    PROXIMITY_PHRASES,
    RELATION_PHRASES,
    SIZE_WORDS,
    SUPERLATIVES,
    VERBS,
    match_phrase,
    phrase_table,
)
from c2fspace.reasoning.symbolic.query import (
    Clause,
    Distance,
    Reference,
)
from c2fspace.reasoning.symbolic.words import phrase_table_of, word_map, word_set

POLITE = phrase_table_of("polite")
PRONOUNS = phrase_table_of("pronouns")
FILLERS = phrase_table_of("fillers")
CONJ = phrase_table_of("conjunctions")
DETERMINERS = phrase_table_of("determiners")
COUNT_WORDS: dict[str, int] = word_map("count_words")
NUMBER_WORDS: dict[str, float] = word_map("number_words")
DISTANCE_LEADS = phrase_table_of("distance_leads")
LINKS = phrase_table_of("links")
DISTANCE_NOUNS = word_set("distance_nouns")
QUAL_MARKERS = phrase_table_of("qualifier_markers")
#: "the cylinder *that isn't* in the tray": a negated containment qualifier (outside)
NEG_QUAL_MARKERS = phrase_table_of("negated_qualifier_markers")
POS_BLOCKERS = word_set("position_blockers")
TABLE = Reference("table", text="the table")
TABLE_SIDE: dict[str, str] = word_map("table_sides")
IMAGE_SIDES = phrase_table_of("image_sides")
IN_IMAGE = phrase_table_of("in_image")
WANTS = word_set("wants")
ITS = phrase_table_of("its")
#: "so that the bowl is to its left": the words before the object, and after it
INVERSE_LEADS = phrase_table_of("inverse_leads")
INVERSE_LINKS = phrase_table_of("inverse_links")
PAST = phrase_table_of("past")
PAST_FROM = phrase_table_of("past_from")
SIDE_KEY: dict[str, str] = word_map("side_keys")
OPPOSITE: dict[str, str] = word_map("opposite_sides")
IMAGE_WORDS = phrase_table_of("image_words")
#: "close to the bottom of the image": the picture as the anchor of a side (the table's)
IMAGE_NOUNS = phrase_table((w, True) for w in sorted(word_set("image_nouns")))
UNMARKED_QUALIFIERS = word_set("unmarked_qualifiers")
MARKED_QUALIFIERS = word_set("marked_qualifiers")
#: Phrases that say nothing about the place, skipped where nothing else reads them.
SKIPPABLE = phrase_table_of("skippable")
POSSESSIVE_SIDES = phrase_table_of("possessive_sides")
POSSESSIVE_LEADS = phrase_table_of("possessive_leads")
#: "far from everything": every object at once
EVERYTHING = phrase_table_of("everything")
#: "as far away as possible" without an object: far from every object
FAR_ALONE = phrase_table_of("far_alone")
#: "a little lower" after a clause: a direction from that clause's object
BARE_DIRECTIONS = phrase_table_of("bare_directions")
LENGTH_UNITS = word_set("length_units")
#: "a few", "a couple of", "two" before a length unit: an amount, skipped with the unit
AMOUNTS = phrase_table_of("amounts")
#: "to the opposite end of the table" (without "from X"): far from where the object is.
OPPOSITE_END = phrase_table_of("opposite_end")
#: "left of the plate, or maybe below it": the words that start another choice of place
ALTERNATIVES = phrase_table_of("alternatives")
#: "left of the plate, no wait, right of it": the words that take back what came before
CORRECTIONS = phrase_table_of("corrections")
#: Words that are never read as an unknown object noun ("the edge", "the rest").
NOT_OBJECTS = word_set("not_objects")
#: Words skipped between modifiers and a noun ("the only mug", "the other one").
SKIP_MODIFIERS = word_set("skip_modifiers")
FOLLOW_MODIFIERS = word_set("follow_modifiers")
#: "in the lower left corner": a corner of the table (value "above+left")
TABLE_CORNERS = phrase_table_of("table_corners")
#: "the bowl *with* the ball *in it*", "the tray *that has* a cube": what an object holds
CONTAINS_MARKERS = phrase_table_of("contains_markers")
CONTAINS_TAILS = phrase_table_of("contains_tails")
#: "the duck *toy*", "the mug *object*": a generic word after a noun, skipped
GENERIC_HEADS = word_set("generic_heads")
#: "the domino *nearer* the duck": after an anchor's noun, the one closest to (farthest from)
COMPARATIVES = phrase_table_of("comparatives")
#: "the bear closest to *the camera*": the viewer, at the bottom edge of the picture
CAMERA = phrase_table_of("camera_words")
#: "do not put it near the bowl": a negated relation ("near" → "far")
NEGATIONS = phrase_table_of("negations")
#: "by about the width of the domino": a length in object sizes, not measured
SIZE_NOUNS = word_set("size_nouns")
#: "as far as the two bears are *from each other*": the two objects of a plural phrase
EACH_OTHER = phrase_table(
    (p, True)
    for p in (
        "from each other",
        "from one another",
        "away from each other",
        "away from one another",
        "apart",
        "to each other",
    )
)


def _vocabulary() -> frozenset[str]:
    """Every word the grammar gives a meaning of its own (relations, fillers, modifiers …)."""
    words: set[str] = set()
    for table in (
        RELATION_PHRASES,
        ALONG_PHRASES,
        POSITION_PHRASES,
        PROXIMITY_PHRASES,
        FACTOR_WORDS,
        ORDINALS,
        SUPERLATIVES,
        POLITE,
        ALTERNATIVES,
        CORRECTIONS,
        PRONOUNS,
        FILLERS,
        CONJ,
        DETERMINERS,
        DISTANCE_LEADS,
        LINKS,
        QUAL_MARKERS,
        NEG_QUAL_MARKERS,
        IMAGE_SIDES,
        IN_IMAGE,
        ITS,
        PAST,
        PAST_FROM,
        IMAGE_WORDS,
        TABLE_CORNERS,
        CONTAINS_MARKERS,
        CONTAINS_TAILS,
        AMOUNTS,
        CAMERA,
        NEGATIONS,
        COMPARATIVES,
    ):
        for key in table:
            words.update(key)
    words |= set(VERBS) | set(COLOURS) | set(SIZE_WORDS) | set(ATTRIBUTE_WORDS)
    words |= set(DISTANCE_NOUNS) | set(COUNT_WORDS) | NOT_OBJECTS | GENERIC_HEADS
    words |= word_set("grammar_words")
    return frozenset(words)


VOCABULARY = _vocabulary()


#: English function words: never (part of) an unlisted object noun ("the apple for me")
FUNCTION_WORDS = word_set("function_words")


def open_word(tok: str) -> bool:
    """Whether ``tok`` can be (part of) an object noun the lexicon does not list:
    a word the grammar has no other use for ("elephant", "stapler")."""
    return tok.isalpha() and len(tok) > 1 and tok not in VOCABULARY and tok not in FUNCTION_WORDS


#: the most characters of the instruction an error message quotes
QUOTE_CHARS = 160


def _clip(text: str) -> str:
    """``text`` cut to :data:`QUOTE_CHARS` characters (with "..." when cut)."""
    return text if len(text) <= QUOTE_CHARS else text[: QUOTE_CHARS - 3] + "..."


class Cursor:
    """Tokens, a position in them, and what the clauses parsed so far left behind."""

    def __init__(self, tokens: list[str], nouns: dict[tuple[str, ...], object], text: str):
        self.t = tokens
        self.i = 0
        self.nouns = nouns
        self.text = text
        self.clauses: list[Clause] = []
        self.extra: list[Clause] = []
        self.saw_conj = False
        self.skipped: list[str] = []
        #: "the third object from the right, to its left": the object "its" refers to
        self.topic: Reference | None = None
        #: "the distance between A and B from C": C, of the last distance read
        self.measured_from: Reference | None = None
        #: "left of the plate, no wait, right of it": the object the taken-back clauses
        #: named, which "it" still means
        self.taken_back: Reference | None = None
        #: (position, clauses read, id of the object to move) from which no clause can
        #: start (ClauseParser.clause's filler scan already tried them)
        self.no_clause: set[tuple[int, int, int]] = set()
        #: where the last "with X below it" clause ended: "... and Y above it" goes on
        self.inverse_end = -1

    def end(self) -> bool:
        return self.i >= len(self.t)

    def peek(self, k: int = 0) -> str | None:
        j = self.i + k
        return self.t[j] if j < len(self.t) else None

    def match(self, table: dict[tuple[str, ...], object]) -> tuple[object, int] | None:
        return match_phrase(self.t, self.i, table)

    def take(self, table: dict[tuple[str, ...], object]) -> object | None:
        m = self.match(table)
        if m is None:
            return None
        self.i += m[1]
        return m[0]

    def accept(self, *words: str) -> bool:
        n = len(words)
        if tuple(self.t[self.i : self.i + n]) == words:
            self.i += n
            return True
        return False

    def span(self, start: int) -> str:
        return " ".join(self.t[start : self.i])

    def position_here(self) -> tuple[object, int] | None:
        """The position phrase at the cursor (POSITION_PHRASES: "on the left", "near the
        top"), unless a nearness lead's side word starts an object instead ("near the
        top left ball", "next to the left cup"): then None."""
        pos = self.match(POSITION_PHRASES)
        if pos is None or self.peek() not in ("near", "close", "next", "by"):
            return pos
        save = self.i
        self.i += pos[1] - 1  # from the side word: "left ball", "top left ball"
        try:
            ref = self.reference(allow_qualifier=False, required=False)
            object_follows = ref is not None and self.i > save + pos[1]
        finally:
            self.i = save
        return None if object_follows else pos

    def fail(self, understood: list[Clause], target: Reference | None, what: str) -> ParseError:
        rest = _clip(" ".join(self.t[self.i :]))
        got = _clip(" and ".join(c.text for c in understood)) or "no spatial relation yet"
        tgt = f"object to move: {_clip(target.text)!r}; " if target else ""
        text = _clip(self.text)
        if rest:
            head = f"cannot understand {rest!r} in {text!r} ({what})"
        else:  # every word was read, none says where
            head = f"{what} in {text!r}"
        return ParseError(
            f"{head}; understood so far: "
            f"{tgt}{got}. Say where with a relation (left of, right of, above, below, near, "
            "far from, inside, outside, between A and B, along the direction of A from B) "
            "followed by an object"
        )

    # ------------------------------------------------------------------ implemented by the mixins

    def reference(
        self,
        allow_qualifier: bool = True,
        required: bool = True,
        depth: int = 0,
        bare_open: bool = False,
    ) -> Reference | None:
        raise NotImplementedError

    def elliptic_pair(self, depth: int = 0) -> tuple[Reference, Reference] | None:
        raise NotImplementedError

    def elliptic_list(self, depth: int = 0) -> tuple[Reference, ...] | None:
        raise NotImplementedError

    def distance(self) -> Distance | None:
        raise NotImplementedError

    def ring_clause(self, start: int) -> Clause | None:
        raise NotImplementedError

    def _starts_distance(self) -> bool:
        raise NotImplementedError
