"""Typing slips: a word the parser does not know, read as the known word one edit away.

People type instructions fast: "put it rigth of the tray", "lef of the plate",
"between the trya and the bowl". The parser only reads words of its tables
(``words.json``), the named-colour tables and the scene's labels, so one slip makes
the whole sentence fail. :func:`correct_spelling` rewrites every *unknown* word of
three letters or more that lies one Damerau-Levenshtein edit (a letter dropped,
added, changed, or two neighbours swapped) from exactly one known word of three
letters or more; a word with no such neighbour, or several equally near, is left
as it is. Relation, direction and object words come first, then the likeliest
slip (:func:`_edits`): "trya" → "tray", "lef" → "left", "neer" → "near", "bellow" →
"below".

The symbolic reasoner asks for a correction only after the sentence as written
failed to parse or to resolve, and keeps it only if the corrected sentence reads:
a sentence that reads as written is never changed (:func:`read_with_spelling`).
"""

from __future__ import annotations

import re
import string
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from functools import cache
from typing import Any, TypeVar

from c2fspace.core.errors import C2FSpaceError
from c2fspace.reasoning.symbolic.lexicon import tokenize

__all__ = ["Correction", "known_words", "correct_spelling", "read_with_spelling"]

T = TypeVar("T")
_WORD = re.compile(r"[A-Za-z]+")
_LETTERS = string.ascii_lowercase
MIN_LEN = 3
#: words longer than this are not corrected: no known word is near them, and the one-edit
#: neighbours of a word cost memory in the square of its length
MAX_LEN = 32


@dataclass(frozen=True)
class Correction:
    """One word read as another: ``typed`` → ``read``."""

    typed: str
    read: str

    def __str__(self) -> str:
        return f"read {self.typed!r} as {self.read!r}"


def _strings(value: Any) -> Iterable[str]:
    """Every string in a JSON value (keys included), recursively."""
    if isinstance(value, str):
        yield value
    elif isinstance(value, dict):
        for k, v in value.items():
            yield str(k)
            yield from _strings(v)
    elif isinstance(value, list | tuple):
        for v in value:
            yield from _strings(v)


def _words_of(texts: Iterable[str]) -> set[str]:
    """The letter tokens of ``texts`` (template slots such as ``{side}`` are not words)."""
    return {
        t
        for text in texts
        for piece in re.split(r"[{}]", text)
        for t in tokenize(piece)
        if t.isalpha()
    }


@cache
def _table_words() -> frozenset[str]:
    """The tokens of every phrase in ``words.json`` and of every named colour."""
    from c2fspace.reasoning.symbolic.colours import colour_phrases
    from c2fspace.reasoning.symbolic.words import load_words

    words = _words_of(_strings(load_words()))
    for phrase in colour_phrases():
        words.update(phrase)
    return frozenset(words)


def known_words(labels: Iterable[str] = ()) -> frozenset[str]:
    """The words the parser knows: its tables', the colour names' and ``labels``'."""
    extra = _words_of(labels)
    base = _table_words()
    return base | extra if extra else base


_VOWELS = frozenset("aeiou")


def _edits(word: str) -> dict[str, float]:
    """Every string one edit from ``word``, with the edit's cost (lower: likelier).

    A swap of neighbours, a letter left out or one too many cost 1; a mistyped letter
    1.2, or 0.8 for a vowel typed for another vowel ("neer" → "near"); any edit of the
    first letter costs 1 more (people rarely miss the first letter)."""
    out: dict[str, float] = {}

    def add(w: str, cost: float, at: int) -> None:
        cost += 1.0 if at == 0 else 0.0
        if w != word and cost < out.get(w, float("inf")):
            out[w] = cost

    for i in range(len(word) - 1):  # two neighbours swapped
        add(word[:i] + word[i + 1] + word[i] + word[i + 2 :], 1.0, i)
    for i in range(len(word) + 1):  # a letter left out
        for c in _LETTERS:
            add(word[:i] + c + word[i:], 1.0, i)
    for i in range(len(word)):
        add(word[:i] + word[i + 1 :], 1.0, i)  # a letter typed twice or stray
        for c in _LETTERS:  # a letter mistyped
            vowels = word[i] in _VOWELS and c in _VOWELS
            add(word[:i] + c + word[i + 1 :], 0.8 if vowels else 1.2, i)
    return out


def _nearest(word: str, known: frozenset[str], core: frozenset[str]) -> str | None:
    """The known word an edit away from ``word``, or None.

    A relation word, a direction or an object word (``core``) wins over the rest;
    among those the cheapest edit (:func:`_edits`) decides, and a tie is no guess."""
    found = {w: c for w, c in _edits(word).items() if len(w) >= MIN_LEN and w in known}
    for pool in ({w: c for w, c in found.items() if w in core}, found):
        if pool:
            best = min(pool.values())
            top = [w for w, c in pool.items() if c == best]
            return top[0] if len(top) == 1 else None
    return None


@cache
def _table_core() -> frozenset[str]:
    """Words of the relation and object tables (see :func:`_nearest`)."""
    from c2fspace.reasoning.symbolic.words import load_words

    data = load_words()
    names = ("relations", "along", "proximity", "bare_directions", "nouns", "colours")
    return frozenset(_words_of(t for name in names for t in _strings(data.get(name, []))))


def _plural_of_known(word: str, known: frozenset[str]) -> bool:
    """``word`` is a plural the parser reads ("cups", "boxes"): not a slip."""
    return word.endswith("s") and (
        word[:-1] in known or (word.endswith("es") and word[:-2] in known)
    )


def correct_spelling(text: str, labels: Iterable[str] = ()) -> tuple[str, tuple[Correction, ...]]:
    """``text`` with each unknown word of 3+ letters replaced by the single known word
    one edit away (see the module docstring), and the corrections made (empty: none)."""
    labels = list(labels)
    known = known_words(labels)
    core = _table_core() | _words_of(labels)
    made: list[Correction] = []

    def fix(m: re.Match[str]) -> str:
        typed = m.group(0)
        low = typed.lower()
        if len(low) < MIN_LEN or len(low) > MAX_LEN or low in known or _plural_of_known(low, known):
            return typed  # (a run of letters longer than any word is no slip of one)
        read = _nearest(low, known, core)
        if read is None:
            return typed
        made.append(Correction(low, read))
        return read

    out = _WORD.sub(fix, text)
    return out, tuple(made)


def read_with_spelling(
    read: Callable[[str], T],
    text: str,
    labels: Iterable[str] = (),
    doubtful: Callable[[T], bool] | None = None,
) -> tuple[T, tuple[Correction, ...]]:
    """``read(text)``; when that raises a :class:`~c2fspace.core.errors.C2FSpaceError`
    (or its value is ``doubtful``, e.g. a reference left ambiguous because a slip
    hid its colour: "the blu cylinder"), ``read`` of the spelling-corrected text if
    any word was corrected and it reads (and is not doubtful); else the first error
    is raised again, or the first value kept. Returns the value and the corrections
    used."""
    try:
        value = read(text)
    except C2FSpaceError as first:
        fixed, made = correct_spelling(text, labels)
        if not made:
            raise
        try:
            return read(fixed), made
        except C2FSpaceError:
            raise first from None
    if doubtful is None or not doubtful(value):
        return value, ()
    fixed, made = correct_spelling(text, labels)
    if made:
        try:
            better = read(fixed)
        except C2FSpaceError:
            return value, ()
        if not doubtful(better):
            return better, made
    return value, ()
