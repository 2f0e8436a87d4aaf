"""References: determiners, modifiers, the noun, and what follows it (positions, proximity, qualifiers)."""

from __future__ import annotations

from dataclasses import replace

from c2fspace.reasoning.symbolic.colours import colour_phrases
from c2fspace.reasoning.symbolic.cursor import (
    BARE_DIRECTIONS,
    CAMERA,
    COMPARATIVES,
    CONTAINS_MARKERS,
    CONTAINS_TAILS,
    COUNT_WORDS,
    DETERMINERS,
    EVERYTHING,
    FOLLOW_MODIFIERS,
    GENERIC_HEADS,
    IMAGE_NOUNS,
    IMAGE_SIDES,
    IMAGE_WORDS,
    IN_IMAGE,
    LENGTH_UNITS,
    MARKED_QUALIFIERS,
    NEG_QUAL_MARKERS,
    OPPOSITE,
    POS_BLOCKERS,
    QUAL_MARKERS,
    SIDE_KEY,
    SKIP_MODIFIERS,
    UNMARKED_QUALIFIERS,
    Cursor,
    open_word,
)
from c2fspace.reasoning.symbolic.lexicon import (
    ATTRIBUTE_WORDS,
    COLOURS,
    ORDINALS,
    POSITION_PHRASES,
    PROXIMITY_PHRASES,
    RELATION_PHRASES,
    SIZE_WORDS,
    SUPERLATIVES,
    match_phrase,
    singular,
)
from c2fspace.reasoning.symbolic.query import (
    POSITION_KEYS,
    SELECTOR_KEYS,
    Qualifier,
    Reference,
    Selector,
)

#: nouns for several objects taken together: "the row of blocks" is the blocks
COLLECTIVES = frozenset(
    {"row", "line", "group", "set", "pile", "stack", "cluster", "bunch", "collection", "pair"}
)


class ReferenceParser(Cursor):
    """An object phrase: ``[det] modifiers* NOUN post-modifiers*`` → :class:`Reference`."""

    def _of_the_table(self, k: int) -> int:
        """Length in tokens of "of the table" / "of the picture" at offset ``k`` from the
        cursor, or 0 ("of the tray" names an object: a relation, not a position)."""
        if self.peek(k) != "of" or self.peek(k + 1) != "the":
            return 0
        save = self.i
        self.i += k + 2
        try:
            if self.peek() == "table":
                return 3
            m = self.match(IMAGE_NOUNS)
            return 2 + m[1] if m is not None else 0
        finally:
            self.i = save

    def reference(
        self,
        allow_qualifier: bool = True,
        required: bool = True,
        depth: int = 0,
        bare_open: bool = False,
    ) -> Reference | None:
        """A reference at the current position, or None (or ParseError if ``required``).

        A head noun the lexicon does not list ("the elephant", "the red stapler") is
        read as an object of that label when a determiner or a modifier comes before
        it, or, with ``bare_open``, right after a relation ("left of elephant"): the
        resolver then finds it by its label or says what the scene has.
        """
        start = self.i
        ref = self._reference(allow_qualifier, depth, bare_open)
        if ref is None:
            self.i = start
            if required:
                raise self.fail([], None, "expected an object (such as 'the red mug')")
        return ref

    def _reference(self, allow_qualifier: bool, depth: int, bare_open: bool) -> Reference | None:
        start = self.i
        ident = self._object_id()
        if ident is not None:  # "#5": the object the scene lists as #5
            return Reference("object", text=self.span(start), object_id=ident)
        every = self.match(EVERYTHING)
        if every is not None:  # "far from everything": every object at once
            self.i += every[1]
            # "everything in the tray", "all the objects near the bowl": those only
            q = self._relation_qualifier(depth) if allow_qualifier and depth < 3 else None
            quals = () if q is None else (q,)
            return Reference("object", qualifiers=quals, plural=True, text=self.span(start))
        det = self.match(DETERMINERS)
        self.i += det[1] if det is not None else 0
        # "every block", "each bowl": all of them, though the noun is singular
        plural = det is not None and bool({"every", "each"} & set(self.t[start : self.i]))
        if self.peek() in COLLECTIVES and self.peek(1) == "of" and depth < 3:
            # "the row of blocks", "the pair of bowls": the objects themselves
            save_of = self.i
            self.i += 2
            inner = self.reference(allow_qualifier=allow_qualifier, required=False, depth=depth + 1)
            if inner is not None and inner.plural:
                return replace(inner, text=self.span(start))
            self.i = save_of
        count: int | None = None
        if self.peek() in COUNT_WORDS and self.peek(1) != "times":
            count = int(COUNT_WORDS[str(self.peek())])
            self.i += 1
            plural = True
        color: str | None = None
        attributes: list[str] = []
        selectors: list[Selector] = []
        size: str | None = None
        rank: int | None = None
        proximity: str | None = None
        while True:
            c = self._colour_at(self.i)
            if c is not None and c[1] > 1 and self._noun_follows(c[1]):
                # "the brick red apple": a colour name that starts with a noun
                color = c[0]
                self.i += c[1]
                continue
            if self.match(self.nouns) and not self._modifier_then_noun():
                break
            o = self.take(ORDINALS)
            if o is not None:
                rank = int(o)  # type: ignore[arg-type]
                continue
            tok = self.peek()
            if tok in ("nearest", "closest"):
                self.i += 1
                proximity = "closest"
                continue
            if tok in ("farthest", "furthest"):
                self.i += 1
                proximity = "farthest"
                continue
            if tok in SIZE_WORDS and self.peek(1) == "of" and depth < 3 and self.i > start:
                # "the bigger of the two bears", "the largest of the bowls"
                save_of = self.i
                self.i += 2
                inner = self.reference(allow_qualifier=False, required=False, depth=depth + 1)
                if inner is not None and inner.plural:
                    return Reference(
                        inner.noun,
                        inner.color,
                        inner.attributes,
                        (Selector(SIZE_WORDS[tok], 1), *inner.selectors),
                        inner.qualifiers,
                        False,
                        self.span(start),
                    )
                self.i = save_of
            s = self.match(SUPERLATIVES) or (
                (self.match(ORDINALS) or self.match(PROXIMITY_PHRASES) or None)
                if self.peek(1) == "of"
                else None
            )
            if s is not None and self.peek(s[1]) == "of" and depth < 3 and self.i > start:
                # "the rightmost of the purple blocks", "the second of the mugs"
                save_of = self.i
                self.i += s[1] + 1
                inner = self.reference(allow_qualifier=False, required=False, depth=depth + 1)
                if inner is not None and not inner.plural:
                    inner = None  # "on the left of the mug": a side of it, not a pick
                key = str(s[0])
                if inner is not None and key in POSITION_KEYS:
                    sel = Selector(key, rank or 1)
                elif inner is not None and isinstance(s[0], int):
                    sel = Selector("left", int(s[0]))
                else:
                    sel = None
                if inner is not None and sel is not None:
                    return Reference(
                        inner.noun,
                        inner.color,
                        inner.attributes,
                        (sel, *inner.selectors),
                        inner.qualifiers,
                        False,
                        self.span(start),
                    )
                self.i = save_of
            if s is not None and self._noun_follows(s[1]):
                self.i += s[1]
                selectors.append(Selector(str(s[0]), rank or 1))
                rank = None
                continue
            c = self._colour_at(self.i)
            if c is not None and self._noun_follows(c[1]):
                color = c[0]
                self.i += c[1]
                continue
            if tok in SIZE_WORDS and self._noun_follows(1):
                size = SIZE_WORDS[tok]
                self.i += 1
                continue
            if tok in ATTRIBUTE_WORDS and self._noun_follows(1):
                attributes.append(tok)
                self.i += 1
                continue
            if tok in SKIP_MODIFIERS:
                if self._noun_follows(1):
                    self.i += 1
                    continue
            break
        noun_m = self._noun_at(self.i)
        if noun_m is not None and noun_m[1] == 1 and self._modifier_then_open_noun():
            noun_m = None  # "the glass elephant": "glass" is here an adjective
        if noun_m is None and (bare_open or self.i > start):
            open_m = self._open_noun_at(self.i)
            if open_m is not None:
                mods, noun_m = open_m
                j = self.i
                self.i += len(mods)
                while j < self.i:  # "the red elephant": the colour did not know its noun
                    c = self._colour_at(j)
                    if c is not None and j + c[1] <= self.i:
                        color = c[0]
                        j += c[1]
                        continue
                    tok = self.t[j]
                    if tok in SIZE_WORDS:
                        size = SIZE_WORDS[tok]
                    else:
                        attributes.append(tok)
                    j += 1
        if noun_m is None:
            self.i = start
            return None
        canon, n, is_plural = noun_m
        word = " ".join(self.t[self.i : self.i + n])
        self.i += n
        if self.peek() in GENERIC_HEADS and self._noun_at(self.i + 1) is None:
            self.i += 1  # "the duck toy", "the mug object"
            word = ""  # "the cube(-like) thing": of the cube's kind, not the very label
        # "the tray #1", "object 5": the id the scene lists it by
        object_id = self._object_id(after_noun=canon == "object" and n == 1 and not plural)
        noun_end = self.i
        plural = plural or is_plural
        quals: list[Qualifier] = []
        # post-modifiers
        while True:
            pos = self.position_here()
            rel_here = self.match(RELATION_PHRASES)
            of_table = self._of_the_table(pos[1]) if pos is not None and allow_qualifier else 0
            if pos is not None and of_table:
                # "left of the ball in the middle of the table": which ball, not a part of
                # the table (not for the object to move: "put the ball in the middle of the
                # table" says where it goes)
                self.i += pos[1] + of_table
                selectors.append(Selector(str(pos[0]), rank or 1))
                rank = None
                continue
            if (
                pos is not None
                and self.peek(pos[1]) not in POS_BLOCKERS
                and not (
                    self.peek(pos[1]) in ("left", "right") and self.peek(pos[1] + 1) == "corner"
                )
                and (rel_here is None or rel_here[1] <= pos[1])
                and not (self.peek() == "from" and self._noun_follows(pos[1]))
                # nor "from the bowl to the right yellow block": "the right yellow block"
                and not (self.peek() == "to" and self._noun_follows(pos[1]))
            ):
                # (nor "... of the brick from the left block": "from" starts another object)
                # (not "the ball at the bottom right of the box": that is a relation)
                words = self.t[self.i : self.i + pos[1]]
                if rank is not None and rank < 0 and not {"from", "counting"} & set(words):
                    rank = 1  # "the last block on the right": the one at the right end
                self.i += pos[1]
                selectors.append(Selector(str(pos[0]), rank or 1))
                rank = None
                continue
            if proximity is not None:
                if self.accept("to") or self.accept("from"):
                    pass
                anchor = self.reference(allow_qualifier=False, required=False, depth=depth + 1)
                if anchor is None:
                    self.i = start
                    return None
                selectors.append(Selector(proximity, rank or 1, anchor))
                proximity = None
                rank = None
                continue
            if self.take(IN_IMAGE) is not None:  # "the lowest domino in the image"
                continue
            c = self._colour_at(self.i) if color is None else None
            if c is not None and self.i == noun_end and not self._noun_follows(c[1]):
                # "the ring coloured yellow" (tokenised "the ring yellow")
                color = c[0]
                self.i += c[1]
                continue
            save = self.i
            if self.take(QUAL_MARKERS) is not None and self._colour_at(self.i) is not None:
                # "the lego piece that is purple"
                c = self._colour_at(self.i)
                assert c is not None
                color = c[0]
                self.i += c[1]
                continue
            self.i = save
            if self.take(QUAL_MARKERS) is not None:
                bare = self.match(BARE_DIRECTIONS)
                if bare is not None and self.peek(bare[1]) not in ("of", "than", "from"):
                    # "the bear that is further down": the lowest of them
                    self.i += bare[1]
                    selectors.append(Selector(SIDE_KEY[str(bare[0])], rank or 1))
                    rank = None
                    continue
                at = self.match(POSITION_PHRASES)
                if (
                    at is not None
                    and self.peek(at[1]) not in POS_BLOCKERS
                    and self.peek(at[1]) not in ("than", "from")
                ):
                    # "the bear which is on the right": the rightmost of them
                    self.i += at[1]
                    selectors.append(Selector(str(at[0]), rank or 1))
                    rank = None
                    continue
            self.i = save
            prox = self.match(PROXIMITY_PHRASES)
            if prox is not None:
                side = match_phrase(self.t, self.i + prox[1], IMAGE_SIDES)
                cam = match_phrase(self.t, self.i + prox[1], CAMERA)
                if cam is not None and side is None:
                    # "the bear closest to the camera": the lowest in the picture
                    self.i += prox[1] + cam[1]
                    key = "bottom" if prox[0] == "closest" else "top"
                    selectors.append(Selector(key, rank or 1))
                    rank = None
                    continue
                if side is not None:
                    # "the duck nearest the bottom of the image": an extreme, not a distance
                    self.i += prox[1] + side[1]
                    self.take(IMAGE_WORDS)
                    key = SIDE_KEY[str(side[0])]
                    if prox[0] == "farthest":
                        key = OPPOSITE[key]
                    selectors.append(Selector(key, rank or 1))
                    rank = None
                    continue
            if prox is not None and depth < 3:
                save = self.i
                self.i += prox[1]
                anchor = self.reference(allow_qualifier=False, required=False, depth=depth + 1)
                if anchor is not None:
                    selectors.append(Selector(str(prox[0]), rank or 1, anchor))
                    rank = None
                    continue
                self.i = save
            comp, save = None, self.i
            if allow_qualifier and depth < 3:
                self.take(QUAL_MARKERS)  # "the brick that is nearer the tray"
                comp = self.match(COMPARATIVES)
                if comp is None:
                    self.i = save
            if comp is not None:
                self.i += comp[1]
                anchor = self.reference(allow_qualifier=False, required=False, depth=depth + 1)
                if anchor is not None and self.peek() != "than" and not self._starts_distance():
                    # "the domino nearer the duck": the one closest to it
                    selectors.append(Selector(str(comp[0]), rank or 1, anchor))
                    rank = None
                    continue
                self.i = save
            if allow_qualifier and depth < 3 and canon != "table":
                held = self._contents(depth)
                if held:
                    quals.extend(Qualifier("contains", r) for r in held)
                    continue
                q = self._relation_qualifier(depth)
                if q is not None:
                    quals.append(q)
                    while self._and_also(depth, selectors, quals):
                        pass  # "the ball that is not in the box and is lower"
                    ref = self._finish(
                        start, canon, color, attributes, selectors, size, rank, plural, quals
                    )
                    return replace(ref, count=count, word=word, object_id=object_id)
            break
        if proximity is not None:
            self.i = start
            return None
        ref = self._finish(start, canon, color, attributes, selectors, size, rank, plural, quals)
        return replace(ref, count=count, word=word, object_id=object_id)

    def _object_id(self, after_noun: bool = False) -> int | None:
        """An object id at the current position, read: "#5" (and "no. 5", "number 5",
        "id 5"), or with ``after_noun`` (after "object") a bare "5" that is not a
        factor or a length ("object 5", not "object 3 times ..."); else None."""
        tok = self.peek()
        if tok is not None and tok.startswith("#") and tok[1:].isdigit():
            self.i += 1
            return int(tok[1:])
        n = 0
        if tok in ("number", "no", "id", "nr", "num") and (self.peek(1) or "").isdigit():
            n = 1
        elif not after_noun or not (tok or "").isdigit():
            return None
        value = str(self.peek(n))
        if self.peek(n + 1) in ("times", "x") or self.peek(n + 1) in LENGTH_UNITS:
            return None
        self.i += n + 1
        return int(value)

    def _and_also(self, depth: int, selectors: list[Selector], quals: list[Qualifier]) -> bool:
        """After a relation qualifier, "and is lower" / "and (is) on the left" / "and is
        closest to the duck" / "and is not in the box": one more thing the object is,
        appended to ``selectors`` or ``quals`` (True), else False (position unchanged)."""
        save = self.i
        if not self.accept("and"):
            return False
        self.accept("that") or self.accept("which")
        said_is = self.accept("is") or self.accept("are") or self.accept("sits")
        after_is = self.i
        self.accept("the")
        sup = self.match(SUPERLATIVES)
        if said_is and sup is not None and str(sup[0]) in SELECTOR_KEYS:
            after = self.peek(sup[1])
            if after is None or after in (",", "and", "but", "while"):
                self.i += sup[1]  # "... and is lower", "... and is the leftmost"
                selectors.append(Selector(str(sup[0])))
                return True
        self.i = after_is
        pos = self.position_here()
        if pos is not None and self.peek(pos[1]) not in POS_BLOCKERS:
            self.i += pos[1]  # "... and on the left"
            selectors.append(Selector(str(pos[0])))
            return True
        prox = self.match(PROXIMITY_PHRASES)
        if prox is not None:
            self.i += prox[1]  # "... and closest to the domino"
            anchor = self.reference(allow_qualifier=False, required=False, depth=depth + 1)
            if anchor is not None:
                selectors.append(Selector(str(prox[0]), 1, anchor))
                return True
            self.i = after_is
        q = self._relation_qualifier(depth) if said_is else None
        if q is not None:  # "... and is not in the box", "... and is in the tray"
            quals.append(q)
            return True
        self.i = save
        return False

    def _relation_qualifier(self, depth: int) -> Qualifier | None:
        """A relation that narrows the noun before it ("the mug in the tray", "the
        block that is left of the duck", "the cylinder that isn't in the tray"), or
        None (position unchanged)."""
        save = self.i
        negated = self.take(NEG_QUAL_MARKERS) is not None
        marked = negated or self.take(QUAL_MARKERS) is not None
        rel = self.match(RELATION_PHRASES)
        if negated and rel is not None:
            # "the cylinder that isn't in the tray": the one outside it
            flipped = {"inside": "outside", "outside": "inside"}.get(str(rel[0]))
            rel = (flipped, rel[1]) if flipped else None
        # without "that is", only containment and nearness qualify a noun:
        # "the mug in the tray", "the block next to the duck"; a bare
        # direction after a noun ("the bowl to the left of the plate") is
        # read as the next clause
        allowed = MARKED_QUALIFIERS if marked else UNMARKED_QUALIFIERS
        if rel is not None and rel[0] in allowed:
            self.i += rel[1]
            anchor = self.reference(allow_qualifier=True, required=False, depth=depth + 1)
            if anchor is not None and not self._starts_distance():
                return Qualifier(str(rel[0]), anchor)
        self.i = save
        return None

    def _finish(
        self,
        start: int,
        canon: str,
        color: str | None,
        attributes: list[str],
        selectors: list[Selector],
        size: str | None,
        rank: int | None,
        plural: bool,
        qualifiers: list[Qualifier],
    ) -> Reference:
        sels = list(selectors)
        if rank is not None:
            sels.insert(0, Selector("left", rank))  # "the second mug": counted from the left
        if size is not None:
            sels.append(Selector(size, 1))
        return Reference(
            noun=canon,
            color=color,
            attributes=tuple(attributes),
            selectors=tuple(sels),
            qualifiers=tuple(qualifiers),
            plural=plural,
            text=self.span(start),
        )

    def _contents(self, depth: int) -> list[Reference] | None:
        """ "with the ball in it", "that has a cube on it", "containing the blue and green
        cylinders": the objects a container holds (position unchanged when none)."""
        save = self.i
        if self.take(CONTAINS_MARKERS) is None or self._starts_distance():
            self.i = save
            return None
        listed = self.elliptic_list(depth + 1)
        held = list(listed) if listed else []
        if not held:
            one = self.reference(allow_qualifier=False, required=False, depth=depth + 1)
            while one is not None:
                held.append(one)
                mark = self.i
                if not (self.accept("and") or self.accept(",")):
                    break
                one = self.reference(allow_qualifier=False, required=False, depth=depth + 1)
                if one is None:
                    self.i = mark
        if not held:
            self.i = save
            return None
        self.take(CONTAINS_TAILS)
        return held

    def elliptic_pair(self, depth: int = 0) -> tuple[Reference, Reference] | None:
        """ "the red and green blocks", "the first and the last block": two objects that
        share the noun written once, after the second (position unchanged when not)."""
        start = self.i
        found = self.elliptic_list(depth)
        if found is None or len(found) != 2:
            self.i = start
            return None
        return found[0], found[1]

    def elliptic_list(self, depth: int = 0) -> tuple[Reference, ...] | None:
        """ "the red and green blocks", "the red, green and blue blocks": two or more
        objects that share the noun written once, after the last (position unchanged
        when not). Each earlier part is its modifiers with the determiner and the last
        part's noun."""
        start = self.i
        j = start
        det = match_phrase(self.t, j, DETERMINERS)
        if det is not None:
            j += det[1]
        parts: list[tuple[int, int]] = []  # the modifier runs before the last one
        k = lead = j
        while k < len(self.t):
            if self.t[k] == "," and k > lead:  # "the red, green and blue blocks"
                parts.append((lead, k))
                k = lead = k + 1
                continue
            m = match_phrase(self.t, k, ORDINALS) or match_phrase(self.t, k, SUPERLATIVES)
            n = self._modifier_len(k) or (m[1] if m else 0)
            if not n or any(self._noun_at(k + d) is not None for d in range(n)):
                break  # ("the green apple and the knife": a colour name ending in a noun)
            k += n
        if k == lead or k >= len(self.t) or self.t[k] not in ("and", "or"):
            return None
        parts.append((lead, k))
        self.i = k + 1
        last = self.reference(allow_qualifier=False, required=False, depth=depth + 1)
        if last is None or self.t[k + 1 : self.i] == []:
            self.i = start
            return None
        end = self.i
        noun = last.noun.split()
        tokens = self.t
        firsts: list[Reference] = []
        try:
            for a, b in parts:
                self.t = [*tokens[start:j], *tokens[a:b], *noun]
                self.i = 0
                first = self.reference(allow_qualifier=False, required=False, depth=depth + 1)
                if first is None or self.i != len(self.t):
                    self.t = tokens
                    self.i = start
                    return None
                firsts.append(first)
        finally:
            self.t = tokens
        self.i = end
        if last.plural and not any(f.plural for f in firsts):
            last = replace(last, plural=False)  # "the red and green blocks": one of each
        return (*firsts, last)

    def _noun_at(self, i: int) -> tuple[str, int, bool] | None:
        m = match_phrase(self.t, i, self.nouns)
        best: tuple[str, int, bool] | None = (str(m[0]), m[1], False) if m else None
        # plural: singularise the last word of the phrase
        longest = min(4, len(self.t) - i)
        for n in range(longest, 0, -1):
            last = self.t[i + n - 1]
            sing = singular(last)
            if sing == last:
                continue
            key = tuple(self.t[i : i + n - 1]) + (sing,)
            if key in self.nouns and (best is None or n > best[1]):
                best = (str(self.nouns[key]), n, True)
                break
        return best

    def _open_noun_at(self, i: int) -> tuple[list[str], tuple[str, int, bool]] | None:
        """An unlisted noun at ``i`` after any colour / size / attribute words:
        ``(modifiers, (noun, length, plural))``, the last word singularised."""
        j = i
        while j < len(self.t):
            n = self._modifier_len(j)
            if not n:
                break
            j += n
        k = j
        while k < len(self.t) and open_word(self.t[k]) and self._noun_at(k) is None:
            k += 1
        if k == j:
            return None
        m = k
        while m < len(self.t) and self._modifier_len(m):
            m += self._modifier_len(m)
        known = self._noun_at(m) if m < len(self.t) else None
        if known is not None:
            # "the glossy mug": an unknown adjective, then a known noun; "the ash grey
            # disk": an unknown shade word before a colour and the noun
            return self.t[i:m], known
        words = self.t[j:k]
        last = singular(words[-1])
        noun = " ".join([*words[:-1], last])
        return self.t[i:j], (noun, k - j, last != words[-1])

    def _noun_follows(self, skip: int) -> bool:
        """Whether a noun comes after ``skip`` tokens and any further modifiers."""
        j = self.i + skip
        while j < len(self.t):
            if self._noun_at(j) is not None:
                return True
            tok = self.t[j]
            n = self._modifier_len(j)
            if n:
                j += n
                continue
            m = match_phrase(self.t, j, SUPERLATIVES) or match_phrase(self.t, j, ORDINALS)
            if m is not None:
                j += m[1]
                continue
            if tok in FOLLOW_MODIFIERS:
                j += 1
                continue
            return False
        return False

    def _modifier_then_open_noun(self) -> bool:
        """A noun word used as an adjective before an unlisted noun ("toy elephant")."""
        tok, nxt = self.peek(), self.peek(1)
        if tok is None or nxt is None:
            return False
        is_mod = self._modifier_len(self.i) == 1
        return is_mod and open_word(nxt) and self._noun_at(self.i + 1) is None

    def _modifier_then_noun(self) -> bool:
        """A noun word that is here an adjective ("glass bowl", "orange mug", "toy duck")."""
        tok = self.peek()
        if tok is None:
            return False
        is_mod = self._modifier_len(self.i) == 1
        m = match_phrase(self.t, self.i, self.nouns)
        if not is_mod or m is None or m[1] > 1:
            return False
        return self._noun_follows(1)  # "the square red object": a noun after more modifiers

    def _colour_at(self, j: int) -> tuple[str, int] | None:
        """A colour name at ``j`` (longest CSS4 / XKCD / basic name): ``(colour, length)``.
        A one-word name that is also an attribute ("dark", "pale") stays an attribute."""
        m = match_phrase(self.t, j, colour_phrases())
        if m is None:
            return None
        end = j + m[1]
        if m[1] > 1 and self._noun_at(end - 1) is not None and self._noun_at(end) is None:
            # "the green apple": the colour "green" and the noun, not the shade "green apple"
            shorter = match_phrase(self.t[: end - 1], j, colour_phrases())
            if shorter is None:
                return None
            m = shorter
        if m[1] == 1 and self.t[j] in ATTRIBUTE_WORDS and self.t[j] not in COLOURS:
            return None
        nxt = self.t[j + m[1]] if j + m[1] < len(self.t) else None
        if (
            m[1] == 1
            and self.t[j] not in COLOURS
            and nxt in (None, ",", "and", "or", "but", "while", "please")
            and any(len(k) > 1 and k[0] == self.t[j] for k in self.nouns)
        ):
            return None  # "near the coffee" with a coffee mug: the mug, not the shade
        return str(m[0]), m[1]

    def _modifier_len(self, j: int) -> int:
        """Tokens of a colour, size or attribute word at ``j`` (0 if none)."""
        c = self._colour_at(j)
        if c is not None:
            return c[1]
        tok = self.t[j]
        return 1 if tok in SIZE_WORDS or tok in ATTRIBUTE_WORDS else 0
