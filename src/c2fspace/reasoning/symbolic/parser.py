"""Instruction → :class:`~.query.Query`: a small recursive-descent parser.

Grammar (informally; words come from ``words.json`` through :mod:`.lexicon` and
:mod:`.cursor`; SKIP is a skippable phrase, "would it fit", "as seen from above")::

    instruction := [please] [command] (clause | CONJ | distance | SKIP | command)*
    command     := VERB [up | down] (pronoun | reference) | reference LINK | reference
    clause      := [filler] [distance] RELATION anchors [distance]
                 | [on | at | to ...] reference 's SIDE          ("the mug's left edge")
                 | between reference (and reference | <plural reference>)
                 | ALONG reference from reference | ALONG-FROM reference to reference
                 | PAST reference [from reference]                ("the far side of X")
                 | BARE-DIRECTION          ("a little lower": from the last clause's object)
                 | FAR-ALONE               ("as far as possible": far from everything)
    anchors     := reference (and reference)*
    distance    := [at | by] FACTOR the distance between reference and reference
                 | FACTOR as far as reference is from reference
    reference   := EVERYTHING | [det] (superlative | ordinal) of reference
                 | [det] (ordinal | superlative | colour | size | attribute)* NOUN
                   [position | proximity reference | [that is] RELATION reference]
    NOUN        := a lexicon noun or scene label | an unlisted word run ("elephant",
                   "coffee machine") after a determiner or modifier, or right after a
                   relation: read as an object label, so resolution finds a user's
                   "stapler" or says which objects the scene has

An instruction it cannot read raises :class:`~c2fspace.core.errors.ParseError` that says
which words it did not understand and what it had understood before them.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import replace
from functools import cache

from c2fspace.core.errors import ParseError
from c2fspace.reasoning.symbolic.clauses import MIDDLE_WORDS, ClauseParser
from c2fspace.reasoning.symbolic.cursor import (
    ALTERNATIVES,
    AMOUNTS,
    CONJ,
    CORRECTIONS,
    FILLERS,
    ITS,
    LENGTH_UNITS,
    NEGATIONS,
    POLITE,
    PRONOUNS,
    SIZE_NOUNS,
    SKIPPABLE,
    TABLE,
    TABLE_SIDE,
    WANTS,
)
from c2fspace.reasoning.symbolic.distances import DistanceParser
from c2fspace.reasoning.symbolic.lexicon import (
    ALONG_PHRASES,
    NOUNS,
    POSITION_PHRASES,
    RELATION_PHRASES,
    VERBS,
    match_phrase,
    phrase_table,
    tokenize,
)
from c2fspace.reasoning.symbolic.query import (
    PART_SIDES,
    Clause,
    Distance,
    Qualifier,
    Query,
    Reference,
)
from c2fspace.reasoning.symbolic.references import ReferenceParser

__all__ = ["parse_instruction", "noun_table", "MAX_INSTRUCTION_CHARS"]

#: the longest instruction read (a bound on the work; the HTTP server takes 2000)
MAX_INSTRUCTION_CHARS = 10_000

#: words that say where, so a span holding one is never a remark (:meth:`_Parser._remark`)
_PLACE_WORDS = frozenset(
    "left right above below top bottom upper lower near far close closer next beside between"
    " inside outside behind front under over north south east west middle centre center corner"
    " edge side along past beyond around away toward towards up down in into on onto".split()
)
#: a modal verb is no noun unless a determiner or an adjective leads it ("the red can")
_MODALS = frozenset({"can"})
_NOUN_LEADS = frozenset(
    "the a an this that each every any some red green blue yellow orange purple pink cyan"
    " brown black white gray grey metal tin soda small big large little".split()
)
#: the most words a remark may have
_REMARK_MAX = 8
#: a negated relation's meaning ("not near X": far from X); a negated direction is no place
NEGATED = {"near": "far", "far": "near", "inside": "outside", "outside": "inside"}


def _on_table(c: Clause) -> bool:
    """ "on the table": where everything is, dropped beside another clause; "in the middle
    of the table" says more and is kept."""
    return (
        c.relation == "inside"
        and all(a.noun == "table" for a in c.anchors)
        and not (MIDDLE_WORDS | {"central", "centrally"}) & set(c.text.split())
    )


#: the first word of a table part that may name a part of the container before it
_PART_LEADS = frozenset({"in", "into", "inside", "at", "on", "toward", "towards"})


#: the relations a clause right after an anchor may narrow it by
_NARROWING = frozenset({"left", "right", "above", "below"})


def _narrowed_reading(
    clauses: list[Clause],
    conj_before: list[bool],
    target: Reference | None,
    text: str,
    notes: list[str],
) -> tuple[Reference, Reference, Query] | None:
    """ "right of the block to the right of the green block": the reading where the
    second direction, right after the first clause's one anchor with no "and" or comma,
    says which block (see :attr:`Query.narrowed`); None when no clause is so placed."""
    for i in range(1, len(clauses)):
        prev, c = clauses[i - 1], clauses[i]
        pair = c.relation == "between" and len(c.anchors) == 2
        if (
            i < len(conj_before)
            and not conj_before[i]
            and (c.relation in _NARROWING or pair)
            and c.distance is None
            and not c.part
            and (len(c.anchors) == 1 or pair)
            and all(a.noun != "table" for a in c.anchors)
            and prev.relation not in ("between", "along")
            and prev.distance is None
            and len(prev.anchors) == 1
            and prev.anchors[0].noun != "table"
            and not prev.anchors[0].plural
            and c.text not in prev.text
        ):
            plain = prev.anchors[0]
            second = c.anchors[1] if pair else None  # "the block between A and B"
            qualified = replace(
                plain,
                qualifiers=plain.qualifiers + (Qualifier(c.relation, c.anchors[0], second),),
                text=f"{plain.text} {c.text}",
            )
            kept = [*clauses[: i - 1], replace(prev, anchors=(qualified,)), *clauses[i + 1 :]]
            note = f"read '{c.text}' as which {plain.word or plain.noun} is meant"
            return plain, qualified, Query(tuple(kept), target, text, (*notes, note))
    return None


def _names_part(inside: Clause, c: Clause) -> bool:
    """Whether ``c``, right after ``inside``, names a side of its container: a part of
    the table said without "of the table" ("..., in the top left corner") or a side of
    the container itself ("..., on its left side", "..., towards the bottom of it")."""
    if c.relation not in PART_SIDES or c.distance is not None:
        return False
    words = c.text.split()
    if c.anchors == inside.anchors:
        return True  # inside X and left of X cannot both hold: the left of X's inside
    return (
        c.anchors == (TABLE,)
        and bool(words)
        and words[0] in _PART_LEADS
        and not {"table", "image", "picture", "photo"} & set(words)
    )


def _fold_parts(
    clauses: list[Clause], conj_before: list[bool]
) -> tuple[list[Clause], list[bool], bool]:
    """ "inside the tray, in the top left corner": the table part right after an
    "inside" clause is that part of its container (``Clause.part``); the clauses and
    their conjunction flags with the parts folded in, and whether any was."""
    out: list[Clause] = []
    flags: list[bool] = []
    folded = False
    # (a table part read from the object's own words has no conjunction flag)
    conj_before = [*conj_before, *[True] * (len(clauses) - len(conj_before))]
    i = 0
    while i < len(clauses):
        c = clauses[i]
        j = i + 1
        if (
            c.relation == "inside"
            and not c.part
            and c.distance is None
            and len(c.anchors) == 1
            and c.anchors[0].noun != "table"
        ):
            while (
                j < len(clauses)
                and j - i <= 2
                and _names_part(c, clauses[j])
                and clauses[j].text == clauses[i + 1].text
                and clauses[j].relation not in {x.relation for x in clauses[i + 1 : j]}
            ):
                j += 1
        if j > i + 1:
            part = tuple(x.relation for x in clauses[i + 1 : j])
            try:
                c = replace(c, part=part, text=f"{c.text}, {clauses[i + 1].text}")
            except ParseError:  # "left and right": not one part
                j = i + 1
            else:
                folded = True
        out.append(c)
        flags.append(conj_before[i])
        i = j
    return out, flags, folded


@cache
def _lexicon_nouns() -> dict[tuple[str, ...], object]:
    """The lexicon's part of :func:`noun_table`, built once (do not mutate: shared)."""
    groups: dict[str, set[str]] = {}
    for canon, words in NOUNS.items():
        for w in words:
            groups.setdefault(w, set()).add(canon)
    # a word of one group stands for its canonical noun; a word of several ("bin": a
    # tray or a box) stays itself and the resolver tries every group
    return phrase_table((w, next(iter(c)) if len(c) == 1 else w) for w, c in groups.items())


def noun_table(extra: Iterable[str] = ()) -> dict[tuple[str, ...], object]:
    """Phrase table of nouns → canonical noun; ``extra`` adds scene labels as nouns.

    A new dict each call (the lexicon's part is built once and copied)."""
    table = dict(_lexicon_nouns())
    for label in extra:
        toks = tuple(tokenize(label))
        if toks and toks not in table:
            table[toks] = " ".join(toks)
    return table


def parse_instruction(instruction: str, extra_nouns: Iterable[str] = ()) -> Query:
    """Parse an instruction into a :class:`Query`.

    Args:
        instruction: free text such as "put the spoon to the right of the cupcake at
            twice the distance between the cup and the pizza".
        extra_nouns: more object nouns (e.g. the scene's labels). An unlisted one-word
            label ("stapler") is read without them as well; they are needed for labels
            whose words the grammar already uses ("desk lamp": "desk" is the table).

    Raises:
        ParseError: the instruction has no spatial relation the parser knows, or words
            it cannot place; the message says what was understood.
    """
    if not isinstance(instruction, str) or not instruction.strip():
        raise ParseError("the instruction is empty; say where to put the object")
    if len(instruction) > MAX_INSTRUCTION_CHARS:
        raise ParseError(
            f"the instruction is {len(instruction)} characters long; at most "
            f"{MAX_INSTRUCTION_CHARS} are read (say where to put the object in a sentence or two)"
        )
    tokens = tokenize(instruction)
    if not tokens:
        raise ParseError(f"no words in the instruction {instruction!r}")
    nouns = noun_table(extra_nouns)
    try:
        return _Parser(tokens, nouns, instruction).parse()
    except ParseError:
        terse = _terse_command(tokens, nouns, instruction)
        if terse is None:
            raise
        return terse


def _terse_command(
    tokens: list[str], nouns: dict[tuple[str, ...], object], instruction: str
) -> Query | None:
    """ "mug, left of upper bear", "ball left of plate": an object, then where it goes, with
    no verb (as people type commands), read as "put the mug left of the upper bear"; None
    when the words do not start with an object or the command does not parse either."""
    if tokens[0] in VERBS:
        return None
    probe = _Parser(tokens, nouns, instruction)
    try:
        ref = probe.reference(required=False)
    except ParseError:
        return None
    if ref is None or ref.noun == TABLE.noun or probe.end():
        return None
    rest = tokens[probe.i + (probe.peek() == ",") :]
    try:
        return _Parser(["put", *tokens[: probe.i], *rest], nouns, instruction).parse()
    except ParseError:
        return None


#: "on the side away from X" after a place beside one object: that object's far side
SIDE_AWAY = re.compile(
    r"^(?:on |at |to )?the (?:side|end|part) (?:that is )?(?:away from|farthest from|furthest "
    r"from|opposite(?: to| from)?)\b|^on the far side from\b"
)


def _side_away(clause: Clause, clauses: list[Clause]) -> Clause:
    """ "next to the ball, on the side away from the plate": past the ball from the plate
    (``along``, toward the ball from the plate), not anywhere far from the plate. Only
    right after a clause beside one object; otherwise ``clause`` as it is. (When one of
    the two holds the other, the grounding reads it as far again:
    :func:`.grounding._side_away_reading`.)"""
    if clause.relation != "far" or len(clause.anchors) != 1 or not clauses:
        return clause
    last = clauses[-1]
    if (
        last.relation not in ("near", "left", "right", "above", "below")
        or len(last.anchors) != 1
        or last.anchors[0] == clause.anchors[0]
        or not SIDE_AWAY.match(clause.text)
    ):
        return clause
    return Clause("along", (last.anchors[0], clause.anchors[0]), None, clause.text)


#: words before a measured length: "by about 20 mm", "at roughly 15 cm", "some 5 cm"
_LENGTH_LEADS = frozenset(
    ("by", "at", "about", "roughly", "approximately", "around", "some", "nearly", "maybe")
    + ("perhaps", "like", "just", "only", "exactly", "circa", "approx", "~")
)


class _Parser(ClauseParser, DistanceParser, ReferenceParser):
    """The whole grammar: the top level here, the parts in the mixins."""

    def parse(self) -> Query:
        wants = False
        negated = False
        while True:
            mark = self.i
            if self.take(NEGATIONS) is not None:
                negated = True  # "don't put it near the bowl"
                continue
            if not self.take(POLITE):
                break
            wants |= " ".join(self.t[mark : self.i]) in WANTS
        clauses: list[Clause] = []
        conj_before: list[bool] = []
        # "the tray should be below it": where another object is, seen from the moved one
        inverse = self.subject_inverse_clause()
        target = None if inverse is not None else self._command(wants)
        if inverse is not None:
            clauses = [inverse, *self.extra]
            conj_before = [False] + [True] * len(self.extra)
            self.extra = []
        pending: Distance | None = None
        pending_from: Reference | None = None
        saw_conj = False
        alternative: str | None = None
        while not self.end():
            if clauses and pending is None and self.match(CORRECTIONS):
                # "left of the plate, no wait, right of it": the speaker's last word counts
                mark = self.i
                while self.take(CORRECTIONS) is not None or self.take(CONJ) is not None:
                    pass  # "- actually, on second thought, ..."
                end = self._remark_end(self.i) if self.i > mark else None
                if end is not None:  # "..., no rush", "..., sorry to bother you": a remark
                    self.skipped.append(" ".join(self.t[mark:end]))
                    self.i = end
                    continue
                self.taken_back = clauses[-1].anchors[0] if clauses[-1].anchors else None
                said = " ".join(self.t[mark : self.i])
                taken = "; ".join(c.text for c in clauses)
                self.skipped.append(f"taken back after {said!r}: {taken}")
                clauses, conj_before, saw_conj = [], [], False
                continue
            if clauses and pending is None and self.match(ALTERNATIVES):
                # "left of the plate, or maybe below it": the first place offered is used
                alternative = " ".join(self.t[self.i :])
                self.i = len(self.t)
                break
            if self.take(CONJ):
                saw_conj = True
                continue
            if self._length():
                continue
            d = self.distance()
            if d is not None:
                if (
                    clauses
                    and clauses[-1].distance is None
                    and clauses[-1].relation
                    not in (
                        "between",
                        "inside",
                    )
                ):
                    last = clauses[-1]
                    clauses[-1] = Clause(last.relation, last.anchors, d, f"{last.text}, {d.text}")
                else:
                    pending = d
                    pending_from = self.measured_from
                continue
            self.clauses = clauses
            if self._description(clauses, None, anchors_only=True):
                continue  # "..., the ball is on the right": where an anchor is, not a place
            clause = self.clause(target)
            if clause is not None and clauses and clause.text.startswith(clauses[-1].text + ", "):
                clauses[-1] = clause  # "..., just past B": the same "along" clause restated
                continue
            if clause is None:
                if (
                    self._remark(clauses)
                    or self._skip()
                    or self.take(FILLERS)
                    or self._description(clauses, target)
                ):
                    continue
                if self.peek() in VERBS and (
                    not clauses or target is None or self.peek(1) in ("it", "them")
                ):
                    # ("move the block out of the tray and put it next to the plate": the
                    # second command's pronoun is the same object, both places hold)
                    # "in the photo, place the cup ...": the command after some filler;
                    # "pick up the ball and put it ...": the second verb keeps the object;
                    # "to the right of the domino, please put the cube": the place first
                    target = self._command(False) or target
                    continue
                rel = self.match(RELATION_PHRASES)
                if rel is not None and self.i + rel[1] >= len(self.t):
                    # "put it to the left of": the relation's object is missing
                    said = " ".join(self.t[self.i : self.i + rel[1]])
                    what = f"{said!r} needs an object after it, such as 'the red mug'"
                    raise self.fail(clauses, target, what)
                raise self.fail(clauses, target, "expected a spatial relation")
            if pending is not None and clause.distance is None:
                clause = Clause(
                    clause.relation, clause.anchors, pending, f"{pending.text} {clause.text}"
                )
                pending = None
            clause = _side_away(clause, clauses)
            clauses.append(clause)
            conj_before.append(saw_conj or self.saw_conj)
            self.saw_conj = False
            for extra in self.extra:
                clauses.append(extra)
                conj_before.append(True)
            self.extra = []
            saw_conj = False
        if pending is not None and not clauses and pending_from is not None:
            # "at half the distance between A and B from the domino": the ring around it
            clauses.append(Clause("near", (pending_from,), pending, pending.text))
            pending = None
        if pending is not None:
            if not clauses:
                raise self.fail(clauses, target, "a distance without a relation it measures")
            raise self.fail(
                clauses, target, f"the distance {pending.text!r} has no direction to apply to"
            )
        if not clauses and target is not None and target.selectors:
            # "place the red block on the left": the position names a part of the table
            last = target.selectors[-1]
            if (
                last.anchor is None
                and last.key in TABLE_SIDE
                and target.text.endswith(
                    tuple(" ".join(k) for k, v in POSITION_PHRASES.items() if v == last.key)
                )
            ):
                side = TABLE_SIDE[last.key]
                words = target.text.split()
                target = Reference(
                    target.noun,
                    target.color,
                    target.attributes,
                    target.selectors[:-1],
                    target.qualifiers,
                    target.plural,
                    target.text,
                )
                clauses.append(Clause(side, (TABLE,), None, " ".join(words[-3:])))
        if not clauses:
            raise self.fail(clauses, target, "no spatial relation found")
        notes: list[str] = []
        if len(clauses) > 1 and any(_on_table(c) for c in clauses):
            # "put the cup on the table next to the laptop": the table is where it all is
            keep = [not _on_table(c) for c in clauses]
            clauses = [c for c, k in zip(clauses, keep, strict=True) if k]
            conj_before = [b for b, k in zip(conj_before, keep, strict=True) if k]
        clauses, conj_before, folded = _fold_parts(clauses, conj_before)
        if folded:
            notes.append("read the part of the table after 'inside X' as that part of X")
        outside = {a for c in clauses if c.relation == "outside" for a in c.anchors}
        if outside and any(c.relation == "near" and set(c.anchors) <= outside for c in clauses):
            # "next to the bowl, not inside it": the ring just outside is already near it
            keep = [not (c.relation == "near" and set(c.anchors) <= outside) for c in clauses]
            clauses = [c for c, k in zip(clauses, keep, strict=True) if k]
            conj_before = [b for b, k in zip(conj_before, keep, strict=True) if k]
            notes.append("near X and outside X read as the ring just outside X")
        destination: tuple[Reference | None, list[Clause], list[bool]] | None = None
        if clauses and target is not None and target.selectors:
            # "position the duck at the bottom right, close to the plate": the position
            # may say where it goes (the grounding decides, see Query.destination)
            last = target.selectors[-1]
            side = TABLE_SIDE.get(last.key) if last.anchor is None else None
            phrase = next(
                (
                    " ".join(k)
                    for k, v in POSITION_PHRASES.items()
                    if v == last.key and target.text.endswith(" ".join(k))
                ),
                None,
            )
            if side is not None and phrase is not None:
                plain = replace(
                    target,
                    selectors=target.selectors[:-1],
                    text=target.text[: -len(phrase)].rstrip(),
                )
                destination = (
                    plain,
                    [Clause(side, (TABLE,), None, phrase), *clauses],
                    [True, *conj_before],
                )
        # "move the mug in the tray to the left of the plate": a clause right after the
        # target and followed, without "and", by another clause qualifies the target.
        if (
            target is not None
            and target.noun != "object"
            and len(clauses) >= 2
            and not conj_before[1]
            and clauses[0].relation not in ("between", "along")
            and len(clauses[0].anchors) == 1
        ):
            q = Qualifier(clauses[0].relation, clauses[0].anchors[0])
            if clauses[0].relation != "inside":
                # "put the duck close to the plate in the corner": it may say where it
                # goes ("the mug in the tray" names where the mug is: kept a qualifier)
                destination = (target, list(clauses), list(conj_before))
            target = Reference(
                target.noun,
                target.color,
                target.attributes,
                target.selectors,
                target.qualifiers + (q,),
                target.plural,
                f"{target.text} {clauses[0].text}",
            )
            clauses = clauses[1:]
            notes.append("read the first relation as a qualifier of the object to move")
        if negated:
            clauses = [self._negated(c, target) for c in clauses]
            notes.append("read 'not " + "/".join(NEGATED) + "' as the opposite")
        if alternative is not None:
            notes.append(f"used the first of the places offered; not used: {alternative!r}")
        if self.skipped:
            notes.append("ignored: " + "; ".join(self.skipped))
        other = None
        if destination is not None:
            plain_target, plain_clauses, plain_conj = destination
            if negated:
                plain_clauses = [self._negated(c, plain_target) for c in plain_clauses]
            plain_notes = [*notes, "read every relation as where the object goes"]
            other = Query(
                tuple(plain_clauses),
                plain_target,
                self.text,
                tuple(plain_notes),
                # "put the duck below the block left of the can": which block, too
                narrowed=_narrowed_reading(
                    plain_clauses, plain_conj, plain_target, self.text, plain_notes
                ),
            )
        narrowed = _narrowed_reading(clauses, conj_before, target, self.text, notes)
        return Query(
            tuple(clauses), target, self.text, tuple(notes), destination=other, narrowed=narrowed
        )

    def _negated(self, c: Clause, target: Reference | None) -> Clause:
        """The clause a negated one means ("don't put it near the bowl": far from it)."""
        opposite = NEGATED.get(c.relation)
        if opposite is None:
            raise self.fail(
                [c], target, f"'not {c.relation}' does not say where; say where it should go"
            )
        return Clause(opposite, c.anchors, None, f"not {c.text}")

    def _command(self, wants: bool) -> Reference | None:
        """ "put the red mug ..." / "the cup goes ...": the object to move, if named."""
        target: Reference | None = None
        if self.peek() in VERBS:
            self.i += 1
            self.accept("down") or self.accept("up")
            if self.match(PRONOUNS) and not self._starts_reference():
                self.take(PRONOUNS)
            elif not self._starts_clause() and not self._starts_distance():
                # ("keep the gap between A and B, but ...": a distance, not an object)
                target = self.reference(allow_qualifier=False)
        elif not self._starts_clause() and not self._starts_possessive():
            # ("the tray's near side": a side of the tray, not the tray as the subject)
            # "the cup goes to the right of the box": the subject is the object to move
            save = self.i
            subject = self.reference(allow_qualifier=False, required=False)
            if subject is not None and self.peek() == "," and self.peek(1) in VERBS:
                # "the pink brick, put it above the ball": a topic, then the command
                target = subject
                self.i += 1
            elif (
                subject is not None
                and self.peek() == ","
                and match_phrase(self.t, self.i + 1, ITS) is not None
            ):
                # "the third object from the right, to its left": the object "its" names
                self.topic = subject
                self.i += 1
            elif subject is not None and (self.take_link() or wants):
                # "I want the ball between ...": the wanted object is the one to move
                target = subject
            elif subject is not None and self._skipped_then_clause():
                # "the domino would look nice just above the cup": the subject moves
                target = subject
            elif (
                subject is not None
                and subject.noun != "table"
                and self.i < len(self.t)
                and (self.match(RELATION_PHRASES) or self.match(ALONG_PHRASES))
                and not self._relation_reads_subject()
            ):
                # "ball -> left of box": a bare object, then where it goes
                target = subject
            else:
                self.i = save
        return target

    def _starts_possessive(self) -> bool:
        save = self.i
        try:
            return self.possessive_clause(self.i) is not None
        finally:
            self.i = save
            self.extra = []

    def _relation_reads_subject(self) -> bool:
        """Whether the relation after a subject has no object of its own (then the
        subject was its object, as in "near the mug ...")."""
        save = self.i
        try:
            return self.clause(None) is None
        finally:
            self.i = save
            self.extra = []

    def _skipped_then_clause(self) -> bool:
        """Skippable words ("would look nice", "could go") and then a clause (position
        after the skipped words), or False with the position unchanged."""
        save, n_skipped = self.i, len(self.skipped)
        while self.take(POLITE) is not None or self._skip():
            pass
        if self.i > save and self._starts_clause():
            return True
        self.i = save
        del self.skipped[n_skipped:]
        return False

    def _description(
        self, clauses: list[Clause], target: Reference | None, anchors_only: bool = False
    ) -> bool:
        """ "put the plate below the football. the ball is on the right.": a sentence
        after a place that says where an object already named is ("the X is ..." up to
        the next comma or full stop), skipped; False with the position unchanged. With
        ``anchors_only`` the object must be one a clause names, not the one moved."""
        if not clauses or (self.i > 0 and self.t[self.i - 1] != "," and anchors_only):
            return False
        save = self.i
        try:
            ref = self.reference(allow_qualifier=False, required=False)
        except ParseError:
            ref = None
        named = {a.noun for c in clauses for a in c.anchors}
        if target is not None:
            named.add(target.noun)
        from c2fspace.reasoning.symbolic.resolve import same_noun

        known = ref is not None and any(
            same_noun(ref.noun, n) is not None or same_noun(n, ref.noun) is not None for n in named
        )
        if not known or not (self.accept("is") or self.accept("are")):
            self.i = save
            return False
        end = self.i
        while end < len(self.t) and self.t[end] != ",":
            end += 1
        if end == self.i:
            self.i = save
            return False
        self.skipped.append(" ".join(self.t[save:end]))
        self.i = end
        return True

    def _remark(self, clauses: list[Clause]) -> bool:
        """ "..., so I can reach it", "... mug? ta", "..., no rush", "er, ...": a remark
        between commas (or after the last clause, to the end) that names no place and no
        object, skipped; False with the position unchanged.

        A remark starts after a comma (or at the start, then it must end with one) and
        holds no relation phrase, no direction word (:data:`_PLACE_WORDS`), no number and
        no noun the parser knows (the lexicon's and the scene's labels), so an instruction
        whose words are unknown still fails with what was understood ("left of the mug
        zorp", "... and wobble it")."""
        if self.i > 0 and self.t[self.i - 1] != ",":
            return False
        end = self._remark_end(self.i)
        if end is None or (not clauses and end == len(self.t)):
            return False
        self.skipped.append(" ".join(self.t[self.i : end]))
        self.i = end
        return True

    def _remark_end(self, i: int) -> int | None:
        """Where a remark starting at ``i`` ends (the next comma or the end), or None when
        the words up to there name a place or an object (see :meth:`_remark`)."""
        end = i
        while end < len(self.t) and self.t[end] != ",":
            end += 1
        if end == i or end - i > _REMARK_MAX:
            return None
        for j in range(i, end):
            tok = self.t[j]
            if tok in _PLACE_WORDS or tok[0].isdigit() or tok.startswith("#"):
                return None
            if tok in _MODALS and (j == i or self.t[j - 1] not in _NOUN_LEADS):
                continue  # "so I can reach it", "so the arm can": the verb, not a can
            if match_phrase(self.t, j, RELATION_PHRASES) or self._noun_at(j) is not None:
                return None
        return end

    def _skip(self) -> bool:
        """Skip words that say nothing about the place ("would it fit", "as seen from
        above", "if there is room", a length): the skippable phrases of words.json."""
        m = self.match(SKIPPABLE)
        if m is None:
            return self._length()
        self.skipped.append(" ".join(self.t[self.i : self.i + m[1]]))
        self.i += m[1]
        return True

    def _length(self) -> bool:
        """ "10 cm", "by about 20 mm", "at roughly 15 cm", "4 cm or so", "2 ball widths",
        "a few centimetres": a length the scene has no calibration for, skipped (the
        relation around it is read)."""
        save = self.i
        while self.peek() in _LENGTH_LEADS:
            self.i += 1
        tok = self.peek()
        amount = self.match(AMOUNTS)
        if tok is not None and tok.replace(".", "", 1).isdigit():
            amount = (True, 1)
        if amount is not None:
            for n in (amount[1], amount[1] + 1):
                if self.peek(n) in LENGTH_UNITS:
                    self.i += n + 1
                    if self.peek() == "or" and self.peek(1) in ("so", "thereabouts"):
                        self.i += 2  # "4 cm or so"
                    elif self.peek() in ("away", "apart", "off") and self.peek(1) != "from":
                        self.i += 1  # "about 5 cm away" ("5 cm away from X" is read on)
                    self.skipped.append(" ".join(self.t[save : self.i]))
                    return True
            noun = self._noun_at(self.i + amount[1])
            if noun is not None:
                after = self.i + amount[1] + noun[1]
                if match_phrase(self.t, after, RELATION_PHRASES) is not None:
                    # "one block to the left of the duck": a length in object sizes
                    self.skipped.append(" ".join(self.t[save:after]))
                    self.i = after
                    return True
        # "by about the width of the domino": a length in object sizes
        self.i = save
        while self.peek() in ("by", "about", "roughly", "approximately", "around", "nearly"):
            self.i += 1
        if self._factor() is None:
            self.take(AMOUNTS)
        self.accept("the")
        if self.peek() in SIZE_NOUNS and self.peek(1) == "of":
            self.i += 2
            if self.reference(allow_qualifier=False, required=False) is not None:
                self.skipped.append(" ".join(self.t[save : self.i]))
                return True
        self.i = save
        return False

    def _starts_clause(self) -> bool:
        return (
            bool(self.match(RELATION_PHRASES) or self.match(ALONG_PHRASES) or self.match(FILLERS))
            and not self._starts_reference()
        )

    def _starts_reference(self) -> bool:
        save = self.i
        try:
            ref = self.reference(allow_qualifier=False, required=False)
        finally:
            self.i = save
        return ref is not None
