"""Clauses: a relation and its anchors, "past B from A", "along the direction of A from B"."""

from __future__ import annotations

from dataclasses import replace

from c2fspace.core.errors import ParseError
from c2fspace.reasoning.symbolic.cursor import (
    BARE_DIRECTIONS,
    CONJ,
    FAR_ALONE,
    FILLERS,
    IMAGE_NOUNS,
    IMAGE_SIDES,
    IMAGE_WORDS,
    INVERSE_LEADS,
    INVERSE_LINKS,
    ITS,
    LINKS,
    OPPOSITE_END,
    PAST,
    PAST_FROM,
    POS_BLOCKERS,
    POSSESSIVE_LEADS,
    POSSESSIVE_SIDES,
    SIDE_KEY,
    TABLE,
    TABLE_CORNERS,
    TABLE_SIDE,
    Cursor,
)
from c2fspace.reasoning.symbolic.lexicon import (
    ALONG_PHRASES,
    RELATION_PHRASES,
    match_phrase,
)
from c2fspace.reasoning.symbolic.query import (
    PART_SIDES,
    Clause,
    Distance,
    Reference,
    Selector,
)

#: "between the plate and the edge of the table" (tokenised "outside the table"), "the
#: table edge", "the nearest edge of the table": the table's side nearest the object
_NEAREST_TABLE_EDGE = tuple(
    tuple(f"{lead} {noun}".split())
    for noun in ("table", "tabletop")
    for lead in (
        "outside the", "the nearest edge of the", "the closest edge of the",
        "the nearest side of the", "the closest side of the", "the edge of the",
    )
) + tuple(
    ("the", noun, *tail)
    for noun in ("table", "tabletop")
    for tail in (("edge",), ("border",), ("is", "edge"), ("is", "border"))
)  # fmt: skip
#: the verbs after a subject: "A, B is ..." starts a sentence about B, no list of A and B
_PREDICATES = frozenset({"is", "are", "sits", "sit", "lies", "lie", "stands", "stand"})
#: "in the middle of A and B": between them
MIDDLE_WORDS = frozenset({"middle", "centre", "center", "midpoint"})
#: "in / inside / into / within the left half of X": a part of X's interior
IN_WORDS = frozenset({"in", "inside", "into", "within"})
#: the part nouns that lie within an object after "on" too ("on the plate's left half")
INNER_NOUNS = frozenset({"half", "quarter", "section", "portion", "area", "part"})
#: the nouns that name a part of an object's interior ("the top left corner of the tray")
PART_NOUNS = frozenset(
    {"corner", "part", "half", "section", "area", "portion", "region", "quarter", "side", "end"}
)
#: "at the corner of X": near X (but no one place of the table)
EDGE_WORDS = frozenset({"corner", "edge", "rim", "border", "perimeter", "side"})


#: the relation of the moved object to X when X has that relation to the moved object
INVERSE = {"left": "right", "right": "left", "above": "below", "below": "above", "near": "near"}
#: the four directions
DIRECTIONS = ("left", "right", "above", "below")
#: the first words of a bare direction that say "more than now" ("further right", "a bit
#: lower", "slightly higher"), which with no clause before it move the object from where
#: it is ("to the left" alone stays the table's left)
SHIFT_STARTS = ("further", "farther", "more", "a", "slightly", "lower", "higher", "down", "up")


class ClauseParser(Cursor):
    """One clause: a relation and its anchors (with an optional distance)."""

    def clause(self, target: Reference | None) -> Clause | None:
        begin = start = self.i
        # positions from which no clause can start in this state (the filler scan below
        # already tried them): the parser retries after each filler word, so without
        # this a long run of fillers ("please please ...") costs quadratic time
        state = (len(self.clauses), id(target))
        if (begin, *state) in self.no_clause:
            return None
        visited = [begin]
        while True:
            ring = self.ring_clause(start)
            if ring is not None:
                return ring
            inverse = self.inverse_clause(start)
            if inverse is not None:
                return inverse
            d = self.distance()
            end = self.match(OPPOSITE_END)
            if end is not None and target is not None and self.peek(end[1]) not in ("from", "away"):
                # "move the mug to the other end of the table": far from where it is now
                self.i += end[1]
                return Clause("far", (target,), d, self.span(start))
            if d is None:
                c = self.possessive_clause(start)
                if c is not None:
                    return c
            past = self.match(PAST)
            longer = self.match(RELATION_PHRASES)
            if past is not None and (longer is None or longer[1] <= past[1]):
                c = self.past_clause(start, d, target)
                if c is not None:
                    return c
            its = self.match(ITS)
            earlier = self.taken_back if self.taken_back is not None else self.topic
            if its is not None and (self.clauses or earlier is not None):
                # "below the mug and to its right": the previous clause's object (or the
                # one a correction took back: "left of the mug, no wait, to its right";
                # or the object named first: "the third object from the right, to its left")
                self.i += its[1]
                anchor = self.clauses[-1].anchors[0] if self.clauses else earlier
                assert anchor is not None
                return Clause(str(its[0]), (anchor,), d or self.distance(), self.span(start))
            corner = self.match(TABLE_CORNERS)
            if corner is not None and d is None:
                after = self.i + corner[1]
                img = match_phrase(self.t, after, IMAGE_WORDS)
                if img is not None or (
                    self.peek(corner[1]) not in (*POS_BLOCKERS, "of", "from")
                    and self._noun_at(after) is None  # "the bottom left ball": a ball
                ):
                    # "in the lower left corner (of the table)": that corner of the table
                    self.i = after + (img[1] if img is not None else 0)
                    first, second = str(corner[0]).split("+")
                    text = self.span(start)
                    self.extra.append(Clause(second, (TABLE,), None, text))
                    return Clause(first, (TABLE,), None, text)
            rel = self.match(RELATION_PHRASES)
            along = self.match(ALONG_PHRASES)
            if along is not None and (rel is None or along[1] >= rel[1]):
                c = self.along(start, along, target, d)
                if c is not None:
                    return c
            elif along is not None and self.peek() in ("toward", "towards"):
                # "toward the bottom of the image from the peg" is a direction from the
                # peg; "towards the left of the tray" (no start) the tray's left
                save = self.i
                try:
                    c = self.along(start, along, target, d)
                except ParseError:
                    c = None
                if c is not None:
                    return c
                self.i = save
            if rel is not None:
                c = self.relation_clause(start, rel, d)
                if c is not None:
                    return c
            if d is not None:
                self.i = begin
                return None
            bare = self.match(BARE_DIRECTIONS)
            if (
                bare is not None
                and self.clauses
                and self.peek(bare[1]) not in ("of", "than", "from", "side", "hand", "edge")
            ):
                # "right of the box, a little lower": lower than the box
                self.i += bare[1]
                last = self.clauses[-1]
                if last.relation in ("between", "along"):
                    # "halfway between A and B, slightly to the left": a nudge of a place
                    # between two objects, which no side of either one says; the place
                    # stands as it is (the same clause, restated)
                    self.skipped.append(self.span(start))
                    text = f"{last.text}, {self.span(start)}"
                    return Clause(last.relation, last.anchors, last.distance, text, last.part)
                return Clause(str(bare[0]), (last.anchors[0],), None, self.span(start))
            if (
                bare is not None
                and not self.clauses
                and target is not None
                and target.noun != "table"
                and self.peek() in SHIFT_STARTS
                and self.peek(bare[1]) not in ("of", "than", "from", "side", "hand", "edge")
            ):
                # "put the domino further right", "nudge the duck a bit lower": from where
                # it is now
                self.i += bare[1]
                return Clause(str(bare[0]), (target,), None, self.span(start))
            alone = self.match(FAR_ALONE)
            if (
                alone is not None
                and not self.clauses
                and self.peek(alone[1]) not in ("from", "away", "of", "than")
            ):
                # "as far away as possible" with no object: far from every object
                self.i += alone[1]
                everything = Reference("object", plural=True, text="everything")
                return Clause("far", (everything,), None, self.span(start))
            pos = self.position_here()
            if pos is not None and self.peek(pos[1]) not in POS_BLOCKERS:
                # "put it on the left": the left part of the table; after a clause beside
                # one object ("in front of the tray, on the left side") that object's side
                self.i += pos[1]
                side = TABLE_SIDE[str(pos[0])]
                last = self.clauses[-1] if self.clauses else None
                if (
                    last is not None
                    and side in DIRECTIONS
                    and last.relation in ("near", *DIRECTIONS)
                    and side not in (last.relation, INVERSE[last.relation])
                    and len(last.anchors) == 1
                    and last.anchors[0].noun != "table"
                ):
                    return Clause(side, last.anchors, None, self.span(start))
                return Clause(side, (TABLE,), None, self.span(start))
            # a filler word ("somewhere", "the area") before the relation
            save = self.i
            if self.match(CONJ) is not None:
                self.saw_conj = True
            if self.take(FILLERS) is None or self.end():
                self.i = begin
                self.no_clause.update((v, *state) for v in visited)
                return None
            if self.i == save:
                return None
            start = self.i  # the segment's words start after the filler
            visited.append(start)

    def inverse_clause(self, start: int) -> Clause | None:
        """ "so that the bowl is to its left", "with the bowl on its right", "where the
        bowl is to the left of it": the moved object is on the *other* side of the bowl
        (right of it, left of it). None (the cursor unchanged) when the words are not that."""
        save = self.i
        # "with the ring below it and the tub above it": the lead said once for both
        goes_on = self.inverse_end >= 0 and all(
            w in (",", "and", "also") for w in self.t[self.inverse_end : self.i]
        )
        if (self.take(INVERSE_LEADS) is None and not goes_on) or self.peek() in ("it", "its", None):
            self.i = save
            return None
        after_lead = self.i
        # the object without qualifiers first: "with the two bears on both sides of it"
        # ("on both sides" is the side, not where the bears are), then with them
        for qualified in (False, True):
            self.i = after_lead
            try:
                ref = self.reference(allow_qualifier=qualified, required=False)
            except ParseError:  # not a reference here: not this form
                ref = None
            if ref is None or ref.noun == "table":
                continue
            self.take(INVERSE_LINKS)
            clause = self._inverse_side(start, save, ref)
            if clause is not None:
                self.inverse_end = self.i
                return clause
        self.i = save
        return None

    def subject_inverse_clause(self) -> Clause | None:
        """ "the tray should be below it", "the mug is to its left": a sentence that
        opens with where another object is *relative to the moved one* (above it: the
        moved object goes below the tray). None (the cursor unchanged) otherwise."""
        save = self.i
        try:
            ref = self.reference(allow_qualifier=False, required=False)
        except ParseError:
            ref = None
        if ref is None or ref.noun == "table":
            self.i = save
            return None
        if not self.take_link() and self.take(INVERSE_LINKS) is None:
            self.i = save
            return None
        return self._inverse_side(save, save, ref)

    def take_link(self) -> bool:
        """Read a link after the subject ("goes", "should be", "should be left"); "left"
        followed by "of" is the relation, not the verb ("the mug should be left of
        the tray": "should be" is the link)."""
        m = self.match(LINKS)
        if m is None:
            return False
        n = m[1]
        if self.t[self.i + n - 1] == "left" and self.peek(n) == "of":
            shorter = match_phrase(self.t[: self.i + n - 1], self.i, LINKS)
            if shorter is None:
                return False
            n = shorter[1]
        self.i += n
        return True

    def _inverse_side(self, start: int, save: int, ref: Reference) -> Clause | None:
        """After "<lead> X is": "to its left" / "to the left of it", read as the
        moved object's side of X (the other one); None (the cursor at ``save``)."""
        if ref.plural and self._either_side():
            # "with the two bowls on either side of it": between them
            self.saw_conj = True
            return Clause("between", (ref,), None, self.span(start))
        relation: str | None = None
        its = self.match(ITS)
        if its is not None:  # "to its left"
            self.i += its[1]
            relation = str(its[0])
        else:
            rel = self.match(RELATION_PHRASES)
            if rel is not None and self.peek(rel[1]) == "it":  # "to the left of it"
                self.i += rel[1] + 1
                relation = str(rel[0])
        parts = relation.split("+") if relation else []
        if not parts or any(p not in INVERSE for p in parts):
            self.i = save
            return None
        text = self.span(start)
        self.saw_conj = True  # the lead word ("so that", "with") joins it like "and"
        for part in parts[1:]:
            self.extra.append(Clause(INVERSE[part], (ref,), None, text))
        return Clause(INVERSE[parts[0]], (ref,), None, text)

    def _apposition(self, ref: Reference) -> Reference | None:
        """ "the tray (the grey one)", "the plate, the blue one", "the block - the one on
        the left": ``ref`` narrowed by a "one" phrase right after it (brackets and
        dashes are dropped by the tokeniser); None (the cursor unchanged) otherwise."""
        save = self.i
        self.accept(",")
        try:
            one = self.reference(required=False)
        except ParseError:
            one = None
        if one is None or one.noun != "object" or one.word != "one" or ref.noun == "table":
            self.i = save
            return None
        return replace(
            ref,
            color=one.color or ref.color,
            attributes=ref.attributes + one.attributes,
            selectors=ref.selectors + one.selectors,
            qualifiers=ref.qualifiers + one.qualifiers,
            text=f"{ref.text} ({one.text})",
        )

    def _either_side(self) -> bool:
        """Read "on either side (of it)", "on both sides of it", "one on each side";
        False with the cursor unchanged when the words are not that."""
        save = self.i
        self.accept("one")
        self.accept("on") or self.accept("at")
        if self.peek() in ("either", "each", "both") and self.peek(1) in ("side", "sides"):
            self.i += 2
            self.accept("of", "it")
            return True
        self.i = save
        return False

    def possessive_clause(self, start: int) -> Clause | None:
        """ "on the mug's left (-hand edge)", "at the can's far side", "the box's upper
        right": a side of an object named with a possessive (tokenised "mug is left")."""
        save = self.i
        lead = self.take(POSSESSIVE_LEADS)
        lead_words = self.t[save : self.i] if lead is not None else []
        ref = self.reference(allow_qualifier=False, required=False)
        if ref is None or not self.accept("is"):
            self.i = save
            return None
        side = self.match(POSSESSIVE_SIDES)
        if side is None or self.peek(side[1]) in ("of", "from", "than"):
            self.i = save
            return None
        side_words = self.t[self.i : self.i + side[1]]
        self.i += side[1]
        first, *rest = str(side[0]).split("+")
        text = self.span(start)
        parts = (first, *rest)
        inner = bool(lead_words[:1]) and (
            (lead_words[0] in IN_WORDS and bool(PART_NOUNS & set(side_words)))
            or (lead_words[0] in ("on", "onto") and bool(INNER_NOUNS & set(side_words)))
        )
        if inner and set(parts) <= set(PART_SIDES) and ref.noun != "table":
            # "in the tray's bottom right corner", "on the plate's left half": that part of
            # the object's inside or top
            return Clause("inside", (ref,), self.distance(), text, part=parts)
        for rel in rest:
            self.extra.append(Clause(rel, (ref,), None, text))
        return Clause(first, (ref,), self.distance(), text)

    def past_clause(
        self, start: int, d: Distance | None, target: Reference | None
    ) -> Clause | None:
        """ "past B (in the direction from A to B | on the line from A | continuing from A)":
        along (B, A); without A it restates an earlier "along" clause."""
        save = self.i
        m = self.match(PAST)
        if m is None:
            return None
        far_side = (
            "side" in self.t[self.i : self.i + m[1]] and "far" in self.t[self.i : self.i + m[1]]
        )
        self.i += m[1]
        toward = self.reference(required=False)
        if toward is None:
            self.i = save
            return None
        origin: Reference | None = None
        mark = self.i
        self.accept(",")
        if self.take(PAST_FROM) is not None:
            origin = self.reference(required=False)
            if origin is not None and (
                self.accept("to")
                or self.accept("towards")
                or self.accept("toward")
                or self.accept("through")
            ):
                # "in the direction from A to B": the second names B again
                self.reference(required=False)
        if origin is None:
            self.i = mark
        if d is None:
            d = self.distance()
        if origin is None:
            prev = self.clauses[-1] if self.clauses else None
            if far_side and not (prev is not None and prev.relation == "along"):
                # "on the far side of the bowl": away from the camera, toward the top
                return Clause("above", (toward,), d, self.span(start))
            if prev is not None and prev.relation == "along":
                return Clause(
                    "along", prev.anchors, prev.distance or d, f"{prev.text}, {self.span(start)}"
                )
            if target is None:
                # "place it beyond the plate": from where the camera (and the robot
                # under it) looks, the far side, toward the top of the picture
                return Clause("above", (toward,), d, self.span(start))
            origin = target
        return Clause("along", (toward, origin), d, self.span(start))

    def inner_part_clause(
        self, start: int, words: list[str], sides: str, d: Distance | None
    ) -> Clause | None:
        """ "in the top left corner of the tray", "on the left half of the plate": a part
        of the object's interior (``Clause.part``), when ``words`` (the phrase read) open
        with "in" and name a part (or with "on" and a half, a quarter ...) and the object
        is not the table; the cursor is after the phrase. None (cursor unchanged)
        otherwise."""
        parts = tuple(sides.split("+"))
        inner = bool(words) and (
            (words[0] in IN_WORDS and bool(PART_NOUNS & set(words)))
            or (words[0] in ("on", "onto") and bool(INNER_NOUNS & set(words)))
        )
        if not inner or not set(parts) <= set(PART_SIDES):
            return None
        save = self.i
        ref = self.reference(required=False)
        if ref is None or ref.noun == "table":
            self.i = save
            return None
        return Clause("inside", (ref,), d, self.span(start), part=parts)

    def relation_clause(
        self, start: int, rel: tuple[object, int], d: Distance | None
    ) -> Clause | None:
        save = self.i
        relation = str(rel[0])
        self.i += rel[1]
        inner = self.inner_part_clause(start, self.t[save : self.i], relation, d)
        if inner is not None:
            return inner
        self.i = save
        self.i += rel[1]
        rel_end = self.i
        skip = 0
        while self.peek(skip) in (",", "and", "but", "yet", "also"):
            skip += 1
        if skip and "and" in self.t[self.i : self.i + skip] or skip >= 2:
            pass
        else:
            skip = 0
        if skip and relation not in ("between",):
            # "below and to the left of the mug", "close to, but left of, the cup": two
            # relations to one object
            second = match_phrase(self.t, self.i + skip, RELATION_PHRASES)
            if second is not None and second[0] not in ("between",):
                self.i += skip
                c = self.relation_clause(self.i, second, d)
                if c is not None:
                    for part in str(rel[0]).split("+"):
                        self.extra.append(Clause(part, c.anchors, None, self.span(start)))
                    return c
                self.i = save + rel[1]
        if "+" in relation:  # "upper left of X": above X and left of X
            first, second = relation.split("+", 1)
            self.i = save
            c = self.relation_clause(start, (first, rel[1]), d)
            if c is not None:
                self.extra.append(Clause(second, c.anchors, None, c.text))
            return c
        if (
            self.peek() in ("it", "them")
            and (self.clauses or self.taken_back is not None)
            and relation != "between"
        ):
            # "next to the bowl, not inside it": the object of the previous clause (or of
            # the one taken back: "left of the plate, no wait, right of it")
            self.i += 1
            anchor = self.clauses[-1].anchors[0] if self.clauses else self.taken_back
            return Clause(relation, (anchor,), None, self.span(start))
        if relation == "between":
            listed = self.elliptic_list()
            if listed is not None:  # "between the red and green blocks"
                return Clause("between", listed, None, self.span(start))
            a = self._table_edge() or self.reference(required=False, bare_open=True)
            if a is None:
                self.i = save
                return None
            a = self._apposition(a) or a  # "between the plate, the blue one, and the tray"
            middle = self._listed_between()  # "between the duck, the jenga block and ..."
            mark = self.i
            if self.peek() == "," and self.peek(1) in ("and", "to"):
                self.i += 1
            joined = self.accept("and") or self.accept("to") or self.accept("towards")
            if joined and a.plural and (self.match(RELATION_PHRASES) or self.match(FILLERS)):
                self.i = mark  # "between the two bears and to the right of the bowl"
                joined = False
            if joined:
                # "between the plate and the right edge of the table": that edge
                b = self._table_edge() or self.reference(bare_open=True)
                b = self._apposition(b) or b  # "... and the tray, the grey one"
                anchors: tuple[Reference, ...] = (a, *middle, b)
            elif middle:
                anchors = (a, *middle)
            elif a.plural:
                anchors = (a,)
            else:
                raise self.fail([], None, f'"between {a.text}" needs a second object ("and ...")')
            return Clause("between", anchors, None, self.span(start))
        if self.peek() == "," and self.peek(1) not in (None, "and", "but"):
            self.i += 1  # "close to, but left of, the cup"
        if relation in ("left", "right", "above", "below") and self.peek() in ("the", "this"):
            img = match_phrase(self.t, self.i + 1, IMAGE_NOUNS)
            if img is not None:
                # "close to the bottom of the image": that side of the picture (the table)
                self.i += 1 + img[1]
                return Clause(relation, (TABLE,), None, self.span(start))
        part = self._table_part(near_only=relation not in ("near", "inside"))
        if part is not None:
            # "near the bottom of the image", "above the bottom edge of the table", "along
            # the table's left edge": that part of the table
            return Clause(part, (TABLE,), None, self.span(start))
        pair = self.elliptic_list()
        first = pair[0] if pair else self.reference(required=False, bare_open=True)
        if first is None or (
            first.noun == "table" and relation == "near" and EDGE_WORDS & set(self.t[save:rel_end])
        ):
            # ("at the edge of the table": which edge is not said)
            self.i = save
            return None
        anchors_list = [first] if pair is None else list(pair)
        while True:
            mark = self.i
            same = self._apposition(anchors_list[-1])
            if same is not None:  # "the tray (the grey one)": the same object, said again
                anchors_list[-1] = same
                continue
            either = self.peek() == "or" or self.t[self.i : self.i + 2] == [",", "or"]
            comma = self.peek() == ","
            if self.accept("and") or self.accept("or") or self.accept(","):
                self.accept("also")
                self.accept("or")
                if self.match(RELATION_PHRASES) or self.match(ALONG_PHRASES):
                    self.i = mark
                    break
                if self._starts_distance():
                    self.i = mark
                    break
                nxt = self.reference(required=False)
                if nxt is None or (comma and self.peek() in _PREDICATES):
                    # ("below the football, the ball is on the right": a new sentence)
                    self.i = mark
                    break
                if either:  # "the box or crate", "the ring or the cylinder on the right"
                    anchors_list[-1] = _either(anchors_list[-1], nxt)
                    continue
                anchors_list.append(nxt)
            else:
                break
        words = set(self.t[save : save + rel[1]])
        if relation == "near" and self.peek() == "than" and words & {"closer", "nearer"}:
            # "closer to the plate than to the tray": near the plate; the second object
            # only says which way the comparison goes
            mark = self.i
            self.i += 1
            if self.peek() == "it" and self.peek(1) == "is":
                self.i += 2  # "... than it is to the tray"
            self.accept("to") or self.accept("from")
            if self.reference(required=False) is None:
                self.i = mark
        if d is None:
            d = self.distance()
        if (
            relation == "inside"
            and words & MIDDLE_WORDS
            and (len(anchors_list) >= 2 or (len(anchors_list) == 1 and anchors_list[0].plural))
        ):
            # "in the middle of the ring and the disk", "in the centre of the two bowls",
            # "in the middle of the duck, the block and the domino": between them
            return Clause("between", tuple(anchors_list), d, self.span(start))
        return Clause(relation, tuple(anchors_list), d, self.span(start))

    def _table_edge(self) -> Reference | None:
        """ "the right edge of the table", "the table's bottom edge", "the bottom of the
        table": the table with that side as its selector (an anchor of "between"); None
        (position unchanged) when the words are not an edge or side of the table."""
        start = self.i
        side = self._table_part(near_only=False)  # "the bottom of the table" too
        if side is not None and side in SIDE_KEY:
            return replace(TABLE, selectors=(Selector(SIDE_KEY[side]),), text=self.span(start))
        self.i = start
        for words in _NEAREST_TABLE_EDGE:  # "the edge of the table": the side nearest
            if tuple(self.t[start : start + len(words)]) == words:
                self.i = start + len(words)
                return replace(TABLE, text=self.span(start))
        return None

    def _listed_between(self) -> list[Reference]:
        """After the first object of "between A, B and C": the objects listed after a
        comma before the last one ("B"), each followed by a comma or "and"; the position
        after the last one taken (unchanged when none)."""
        found: list[Reference] = []
        while self.peek() == "," and self.peek(1) not in (None, "and", "to", "but"):
            mark = self.i
            self.i += 1
            nxt = self.reference(required=False, bare_open=True)
            if nxt is None or self.peek() not in (",", "and"):
                self.i = mark
                break
            found.append(self._apposition(nxt) or nxt)
        return found

    def _table_part(self, near_only: bool) -> str | None:
        """ "the bottom (edge) of the image / table", "the table's left edge": the side of
        the table it names ("below", "left" ...), the position after it; None (position
        unchanged) when the words are not that. With ``near_only`` (after a direction:
        "above the bottom edge of the table") only an edge, side, end or border counts,
        not a bare side ("left of the top of the table" is not read)."""
        save = self.i
        side = self.match(IMAGE_SIDES)
        if side is not None:
            j = self.i + side[1]
            edge = any(w in ("edge", "side", "end", "border") for w in self.t[self.i : j])
            if self.t[j : j + 1] == ["of"] and self.t[j + 1 : j + 2] in (["the"], ["this"]):
                img = match_phrase(self.t, j + 2, IMAGE_NOUNS)
                if img is None and self.t[j + 2 : j + 3] in (["table"], ["tabletop"]):
                    img = (True, 1)
                if img is not None and (edge or not near_only):
                    self.i = j + 2 + img[1]
                    return str(side[0])
        if self.accept("the") and (self.accept("table") or self.accept("tabletop")):
            if self.accept("is"):  # "the table's left edge" (tokenised "table is left edge")
                own = self.match(POSSESSIVE_SIDES)
                if own is not None and "+" not in str(own[0]):
                    self.i += own[1]
                    return str(own[0])
        self.i = save
        return None

    def along(
        self, start: int, along: tuple[object, int], target: Reference | None, d: Distance | None
    ) -> Clause | None:
        save = self.i
        order = str(along[0])
        self.i += along[1]
        side = self.take(IMAGE_SIDES) if order == "to_from" else None
        if side is not None and not (self.match(IMAGE_WORDS) or self.peek() == "from"):
            self.i = save + along[1]  # "toward the top mug": a reference, not a side
            side = None
        if side is not None:
            # "toward the top of the image from the domino": a direction of the image
            self.take(IMAGE_WORDS)
            origin: Reference | None = None
            if self.accept("from") or self.accept("starting", "from"):
                origin = self.reference()
            elif target is not None:
                origin = target
            if origin is None:
                raise self.fail([], target, f'"toward the {side} side" needs a start ("from ...")')
            if d is None:
                d = self.distance()
            return Clause(str(side), (origin,), d, self.span(start))
        first = self.reference(required=False)
        if first is None:
            self.i = save
            return None
        second: Reference | None = None
        if order == "to_from":
            self.accept("as", "seen") or self.accept("as", "viewed") or self.accept("starting")
            if self.accept("from") or self.accept("away", "from"):
                second = self.reference()
            toward, origin = first, second
        else:
            if (
                self.accept("to")
                or self.accept("toward")
                or self.accept("towards")
                or self.accept("through")
                or self.accept("via")
                or self.accept("in", "the", "direction", "of")
            ):
                second = self.reference()
            elif self.end() or self.match(CONJ):
                pass
            else:
                self.i = save
                return None
            toward, origin = second, first
        if toward is None:
            self.i = save
            return None
        if origin is None:
            if target is None:
                # "move it towards the plate": closer to it (where "it" is now is not known
                # here; a named object to move gives the direction instead)
                if d is None:
                    d = self.distance()
                return Clause("near", (toward,), d, self.span(start))
            origin = target
        if d is None:
            d = self.distance()
        return Clause("along", (toward, origin), d, self.span(start))


def _either(first: Reference, second: Reference) -> Reference:
    """ "the box or crate", "the cube or block closest to the bowl": two names for the
    object meant. The first is read, with the ranking and qualifiers written after the
    second when it has none of its own (they close the whole phrase); the second is
    its ``alternative``, resolved when the first names nothing in the scene."""
    if not first.selectors and not first.qualifiers:
        first = replace(first, selectors=second.selectors, qualifiers=second.qualifiers)
    return replace(first, alternative=second, text=f"{first.text} or {second.text}")
