"""The fresh held-out batches (data/fresh_sentences*.txt, issue 12's rounds since the
third): every line that passes today keeps passing. The batches measure wording first
(docs/symbolic.md, "Held-out sentences"); this keeps what they measured from slipping
back when later rounds change the parser."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from heldout import check, load_items  # noqa: E402

DATA = Path(__file__).parent / "data"

#: Lines (1-based among each file's sentences) that still fail, each for a reason in
#: docs/symbolic.md; the line counts guard against a file that lost lines.
BATCHES: dict[str, tuple[int, frozenset[int]]] = {
    "fresh_sentences.txt": (147, frozenset()),
    "fresh_sentences_b.txt": (71, frozenset()),
    "fresh_sentences_c.txt": (73, frozenset()),
    "fresh_sentences_d.txt": (100, frozenset()),
    "fresh_sentences_e.txt": (74, frozenset({41})),
    "fresh_sentences_f.txt": (51, frozenset({48})),
    "fresh_sentences_g.txt": (79, frozenset()),
    "fresh_sentences_h.txt": (82, frozenset()),
    "fresh_sentences_i.txt": (46, frozenset({3, 33})),
    "fresh_sentences_j.txt": (70, frozenset({8, 69})),
    "fresh_sentences_k.txt": (55, frozenset({45})),
    "fresh_sentences_l.txt": (69, frozenset({7})),
    "fresh_sentences_m.txt": (61, frozenset({30})),
    "fresh_sentences_n.txt": (70, frozenset()),
    "fresh_sentences_o.txt": (70, frozenset()),
    "fresh_sentences_p.txt": (70, frozenset({1, 3, 4, 7, 9, 21, 36, 51, 52})),
    "fresh_sentences_q.txt": (70, frozenset()),
    "fresh_sentences_r.txt": (60, frozenset({50})),
    "fresh_sentences_s.txt": (80, frozenset({58})),
}


def test_every_batch_is_listed() -> None:
    assert sorted(p.name for p in DATA.glob("fresh_sentences*.txt")) == sorted(BATCHES)


@pytest.mark.parametrize("name", sorted(BATCHES))
def test_every_line_that_passed_keeps_passing(name: str) -> None:
    count, known = BATCHES[name]
    items = load_items(DATA / name)
    assert len(items) == count
    broken = []
    for it in items:
        ok, got = check(it)
        if it.line in known:
            continue
        if not ok:
            broken.append(f"{it.line}: {it.text!r}: want {it.expected}, got {got}")
    assert not broken, "\n".join(broken)
