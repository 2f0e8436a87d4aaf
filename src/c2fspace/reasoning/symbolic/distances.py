"""Distance clauses: "at twice the distance between A and B", "as far as A is from B",
and the ring "(twice) as far from X as A is (from B)"."""

from __future__ import annotations

from c2fspace.core.errors import ParseError
from c2fspace.reasoning.symbolic.cursor import (
    DISTANCE_LEADS,
    DISTANCE_NOUNS,
    EACH_OTHER,
    NUMBER_WORDS,
    PAST,
    Cursor,
)
from c2fspace.reasoning.symbolic.lexicon import (
    FACTOR_WORDS,
    RELATION_PHRASES,
)
from c2fspace.reasoning.symbolic.query import (
    Clause,
    Distance,
    Reference,
)


class DistanceParser(Cursor):
    """A distance after or before a relation; ``None`` (position unchanged) when there is none."""

    def _starts_distance(self) -> bool:
        save = self.i
        try:
            return self.distance() is not None
        finally:
            self.i = save

    def distance(self) -> Distance | None:
        start = self.i
        led = self.take(DISTANCE_LEADS) is not None
        factor = self._factor()
        had_factor = factor is not None
        if factor is None:
            factor = 1.0
        self.accept("of")
        # "twice as far (away) as A is from B" / "as far as the distance between A and B"
        mark = self.i
        if self.accept("as", "far") or self.accept("as", "much"):
            self.accept("away")
            self.accept("from", "it")
            if self.accept("as"):
                if self._distance_noun():
                    pair = self._pair()
                    if pair is not None:
                        self.accept("away")
                        return Distance(factor, pair, self.span(start))
                a = self.reference(required=False)
                if a is not None:
                    self.accept("is") or self.accept("are")
                    if a.plural and self.take(EACH_OTHER) is not None:
                        return Distance(factor, (a, a), self.span(start))
                    self.accept("away")
                    if self.accept("from") or self.accept("to"):
                        n = self._pronoun()
                        if n:
                            # "left of the plate, as far as the domino is from it": the
                            # clause's anchor, read once the clause is (the caller asks again)
                            b = self._last_anchor()
                            if b is None:
                                self.i = start
                                return None
                            self.i += n
                        else:
                            b = self.reference()
                        return Distance(factor, (a, b), self.span(start))
                    if self.clauses and self.clauses[-1].relation not in ("between", "along"):
                        # "left of the bowl, as far from it as the domino is": from the bowl
                        b = self.clauses[-1].anchors[0]
                        return Distance(factor, (a, b), self.span(start))
            self.i = mark
        gap_nouns = DISTANCE_NOUNS - {"space"}  # "the space between": a place
        plain = (
            (self.peek() == "the" and self.peek(1) in gap_nouns)
            or (self.peek() == "the" and self.peek(1) == "same" and self.peek(2) in gap_nouns)
            or self.peek() == "distance"
        )
        if (led or had_factor or plain) and self._distance_noun():
            pair = self._pair()
            if pair is not None:
                self.accept("away")
                self.accept("from", "it")
                self._restated_reference()
                return Distance(factor, pair, self.span(start))
        self.i = start
        return None

    def ring_clause(self, start: int) -> Clause | None:
        """ "(twice / half) as far from X as A is (from B)": near X at factor x |AB| (B is
        X when not named), a ring around X; "as far below X as A is from B": the spot
        that far below X. ``None`` (position unchanged) when the words are not that."""
        save = self.i
        led = self.accept("at") or self.accept("by")
        factor = self._factor()
        if led or factor is not None:
            # "at double the distance from X as A is (from B)": the ring around X
            mark = self.i
            self.accept("the") or self.accept("a")
            self.accept("same")
            if self.peek() in DISTANCE_NOUNS and (
                self.accept(self.peek(), "from") or self.accept(self.peek(), "away", "from")
            ):
                self.i -= 1
                return self._ring_from(start, save, 1.0 if factor is None else factor, "near")
            self.i = mark
        if not led and factor is not None and (self.accept("further") or self.accept("farther")):
            # "two times further from the bowl than the domino is": the ring around it
            self.accept("away")
            return self._ring_from(start, save, factor, "near")
        if led or not self.accept("as", "far"):
            self.i = save
            return None
        self.accept("away")
        relation = "near"
        rel = self.match(RELATION_PHRASES)
        if rel is not None and rel[0] in ("left", "right", "above", "below"):
            self.i += rel[1]
            relation = str(rel[0])
        elif not self.accept("from"):
            self.i = save
            return None
        return self._ring_from(start, save, factor, relation, skip_from=True)

    def _ring_from(
        self, start: int, save: int, factor: float | None, relation: str, skip_from: bool = False
    ) -> Clause | None:
        """``from X as A is (from B)`` after "as far" (``skip_from``: "from" already read)."""
        if not skip_from and not self.accept("from"):
            self.i = save
            return None
        x = self.reference(required=False)
        if x is None or not (self.accept("as") or self.accept("than")):
            self.i = save
            return None
        a = self.reference(required=False)
        if a is None:
            self.i = save
            return None
        self.accept("is") or self.accept("are")
        b = x
        if a.plural and self.take(EACH_OTHER) is not None:
            b = a  # "as the two bears are from each other": the plural phrase's two objects
        else:
            self.accept("away")
            if self.accept("from") or self.accept("to"):
                # "as far from the plate as the domino is from it": from the plate
                n = self._pronoun()
                self.i += n
                b = x if n else self.reference()
        d = Distance(1.0 if factor is None else factor, (a, b), self.span(save))
        return Clause(relation, (x,), d, self.span(start))

    def _last_anchor(self) -> Reference | None:
        """The anchor of the clause before ("left of the bowl, as far as the domino is
        from it": the bowl), or None."""
        if self.clauses and self.clauses[-1].relation not in ("between", "along"):
            return self.clauses[-1].anchors[0]
        return None

    def _pronoun(self) -> int:
        """The length of a pronoun for an object named before ("it", "that one") at
        the current position, 0 when there is none (position unchanged)."""
        if self.peek() == "it":
            return 1
        if self.peek() in ("that", "this") and self.peek(1) == "one":
            return 2
        return 0

    def _restated_reference(self) -> None:
        """ "... the distance between A and B past / beyond / from C": C is the object the
        clause measures from (:attr:`measured_from`; without a clause, the ring's
        centre)."""
        save = self.i
        self.measured_from = None
        if self.take(PAST) is not None or self.accept("from"):
            ref = self.reference(allow_qualifier=False, required=False)
            if ref is not None:
                self.measured_from = ref
                return
        self.i = save

    def _factor(self) -> float | None:
        if self.peek() in ("minus", "negative"):
            save = self.i
            self.i += 1
            v = self._factor()
            if v is not None:
                raise ParseError(
                    f"a distance factor must be positive, not -{v:g} ({self.span(save)!r}); "
                    "say how many times the distance (e.g. 'twice', 'half', '3 times')"
                )
            self.i = save
            return None
        v = self.take(FACTOR_WORDS)
        if v is not None:
            return float(v)  # type: ignore[arg-type]
        tok = self.peek()
        if tok is not None and tok.replace(".", "", 1).isdigit() and self.peek(1) == "times":
            self.i += 2
            return float(tok)
        if tok in NUMBER_WORDS and self.peek(1) == "times":
            self.i += 2
            return float(NUMBER_WORDS[tok])
        return None

    def _distance_noun(self) -> bool:
        save = self.i
        self.accept("the") or self.accept("a")
        self.accept("same")
        if self.peek() in DISTANCE_NOUNS:
            self.i += 1
            return True
        self.i = save
        return False

    def _pair(self) -> tuple[Reference, Reference] | None:
        save = self.i
        if self.accept("as"):
            # "the same distance as A is from B"
            a = self.reference(required=False)
            if a is not None:
                self.accept("is") or self.accept("are")
                if a.plural and self.take(EACH_OTHER) is not None:
                    return (a, a)
                self.accept("away")
                if self.accept("from") or self.accept("to"):
                    n = self._pronoun()
                    b = self._last_anchor() if n else self.reference(required=False)
                    if b is not None:
                        self.i += n
                        return (a, b)
            self.i = save
            self.accept("as")
        if not (self.accept("between") or self.accept("from") or self.accept("of")):
            self.i = save
            return None
        pair = self.elliptic_pair()
        if pair is not None:  # "the distance between the red and green blocks"
            return pair
        a = self.reference(required=False)
        if a is None:
            self.i = save
            return None
        if self.accept("and") or self.accept("to") or self.accept("from"):
            b = self.reference()
            return (a, b)
        if a.plural:  # "the distance between the two blocks"
            return (a, a)
        self.i = save
        return None
