"""Score the held-out instructions (``data/heldout_sentences.txt``) against the parser.

Each line is ``scene | instruction | program`` (format in the file's header). An
instruction passes when it parses, every reference resolves in its scene, and the
grounded program (relations, anchor object ids, distances) equals the intended one as
a set of clauses; a ``!`` line passes when the parser or the resolver rejects it.

    python tests/reasoning/heldout.py [--show]   # pass rate on the odd and even lines
    python tests/reasoning/heldout.py --fresh [--show]   # the same for fresh_sentences.txt
    python tests/reasoning/heldout.py --fresh-b [--show]  # ... and fresh_sentences_b.txt
    python tests/reasoning/heldout.py --fresh-c [--show]  # ... and fresh_sentences_c.txt
    python tests/reasoning/heldout.py --fresh-d [--show]  # ... and fresh_sentences_d.txt
    python tests/reasoning/heldout.py --fresh-e [--show]  # ... and fresh_sentences_e.txt
    python tests/reasoning/heldout.py --fresh-f [--show]  # ... and fresh_sentences_f.txt
    python tests/reasoning/heldout.py --fresh-g [--show]  # ... and fresh_sentences_g.txt
    python tests/reasoning/heldout.py --fresh-h [--show]  # ... and fresh_sentences_h.txt
    python tests/reasoning/heldout.py --fresh-i [--show]  # ... and fresh_sentences_i.txt
    python tests/reasoning/heldout.py --fresh-j [--show]  # ... and fresh_sentences_j.txt
    python tests/reasoning/heldout.py --fresh-k [--show]  # ... and fresh_sentences_k.txt
    python tests/reasoning/heldout.py --fresh-l [--show]  # ... and fresh_sentences_l.txt
    python tests/reasoning/heldout.py --fresh-m [--show]  # ... and fresh_sentences_m.txt
    python tests/reasoning/heldout.py --fresh-n [--show]  # ... and fresh_sentences_n.txt
    python tests/reasoning/heldout.py --fresh-o [--show]  # ... and fresh_sentences_o.txt
    python tests/reasoning/heldout.py --fresh-p [--show]  # ... and fresh_sentences_p.txt
    python tests/reasoning/heldout.py --fresh-q [--show]  # ... and fresh_sentences_q.txt
    python tests/reasoning/heldout.py --fresh-r [--show]  # ... and fresh_sentences_r.txt
    python tests/reasoning/heldout.py --fresh-s [--show]  # ... and fresh_sentences_s.txt
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from c2fspace.core.errors import C2FSpaceError
from c2fspace.core.scene import load_scene
from c2fspace.reasoning.symbolic.backend import read_in_scene

DATA = Path(__file__).parent / "data" / "heldout_sentences.txt"
FRESH = Path(__file__).parent / "data" / "fresh_sentences.txt"
FRESH_B = Path(__file__).parent / "data" / "fresh_sentences_b.txt"
FRESH_C = Path(__file__).parent / "data" / "fresh_sentences_c.txt"
FRESH_D = Path(__file__).parent / "data" / "fresh_sentences_d.txt"
FRESH_E = Path(__file__).parent / "data" / "fresh_sentences_e.txt"
FRESH_F = Path(__file__).parent / "data" / "fresh_sentences_f.txt"
FRESH_G = Path(__file__).parent / "data" / "fresh_sentences_g.txt"
FRESH_H = Path(__file__).parent / "data" / "fresh_sentences_h.txt"
FRESH_I = Path(__file__).parent / "data" / "fresh_sentences_i.txt"
FRESH_J = Path(__file__).parent / "data" / "fresh_sentences_j.txt"
FRESH_K = Path(__file__).parent / "data" / "fresh_sentences_k.txt"
FRESH_L = Path(__file__).parent / "data" / "fresh_sentences_l.txt"
FRESH_M = Path(__file__).parent / "data" / "fresh_sentences_m.txt"
FRESH_N = Path(__file__).parent / "data" / "fresh_sentences_n.txt"
FRESH_O = Path(__file__).parent / "data" / "fresh_sentences_o.txt"
FRESH_P = Path(__file__).parent / "data" / "fresh_sentences_p.txt"
FRESH_Q = Path(__file__).parent / "data" / "fresh_sentences_q.txt"
FRESH_R = Path(__file__).parent / "data" / "fresh_sentences_r.txt"
FRESH_S = Path(__file__).parent / "data" / "fresh_sentences_s.txt"
#: copies of generated scenes, and the fresh set's own (write_fresh_scenes.py)
SCENES = Path(__file__).parent / "data" / "heldout_scenes"
FRESH_SCENES = Path(__file__).parent / "data" / "fresh_scenes"
_SIDE = {"top": "above", "bottom": "below", "left": "left", "right": "right"}
_DIRS = ("left", "right", "above", "below")


@dataclass(frozen=True)
class Item:
    line: int  # 1-based among the sentence lines: odd lines tune, even lines test
    scene: str
    text: str
    expected: str


def load_items(path: Path = DATA) -> list[Item]:
    out: list[Item] = []
    for raw in path.read_text().splitlines():
        if not raw.strip() or raw.startswith("#"):
            continue
        scene, text, expected = (p.strip() for p in raw.split("|"))
        out.append(Item(len(out) + 1, scene, text, expected))
    return out


#: relations whose field with several anchors is the product of one field per anchor
#: (solver.clause_field), the same as one clause per anchor: "near:2,7" = "near:2 ; near:7"
_PER_ANCHOR = ("near", "left", "right", "above", "below")


def _per_anchor(clause: str) -> list[str]:
    rel, _, anchors = clause.partition(":")
    if rel in _PER_ANCHOR and "@" not in anchors and "," in anchors:
        return [f"{rel}:{a}" for a in anchors.split(",")]
    return [clause]


def _id_key(name: str) -> tuple[int, str]:
    return (int(name), "") if name.isdigit() else (1 << 30, name)


def _group(anchor: str) -> str:
    """A group anchor "6+2+1" with its members sorted by id: "1+2+6"."""
    return "+".join(sorted(anchor.split("+"), key=_id_key))


def canonical(expected: str) -> frozenset[str] | None:
    if expected == "!":
        return None
    out = set()
    for c in expected.split(";"):
        c = c.strip()
        rel, _, rest = c.partition(":")
        anchors, _, dist = rest.partition("@")
        if rel == "between":
            anchors = ",".join(sorted(_group(a) for a in anchors.split(",")))
        if dist:
            f, _, pair = dist.partition("(")
            a, b = sorted(pair.rstrip(")").split(","))
            dist = f"{float(f):g}({a},{b})"
        out.update(_per_anchor(f"{rel}:{anchors}" + (f"@{dist}" if dist else "")))
    # "next to the plate but not on it" written "near:10 ; outside:10": outside X is the
    # ring just outside X already (docs/symbolic.md), one clause
    out -= {f"near:{c.partition(':')[2]}" for c in out if c.startswith("outside:")}
    return frozenset(out)


@cache
def scene(scene_id: str):
    for folder in (SCENES, FRESH_SCENES):
        path = folder / f"scene-{scene_id}.json"
        if path.is_file():
            return load_scene(path)
    raise FileNotFoundError(f"no scene-{scene_id}.json in {SCENES} or {FRESH_SCENES}")


def program(text: str, scene_id: str) -> frozenset[str]:
    """The grounded program of ``text`` in scene ``scene_id`` (raises on a failed parse)."""
    sc = scene(scene_id)
    g, _ = read_in_scene(text, sc)  # as the reasoner reads it (scene nouns, typing slips)
    n_all = len(sc.objects)

    def anchor(ref) -> str:
        r = g.of(ref)
        if r.table:
            keys = [_SIDE[s.key] for s in ref.selectors if s.key in _SIDE]
            return "T." + keys[0] if keys else "T"
        ids = sorted(o.id for o in r.objects)
        return "*" if len(ids) == n_all and n_all > 1 else "+".join(map(str, ids))

    out = set()
    for c in g.query.clauses:
        rel, names = c.relation, [anchor(a) for a in c.anchors]
        if len(names) == 1 and names[0] == "T" and rel in _DIRS:
            rel, names = "inside", [f"T.{rel}"]  # "on the left" = the left of the table
        if rel == "near" and names[0].startswith("T.") and c.distance is None:
            rel = "inside"  # "close to the bottom of the image": that part of the table
        if rel == "between":
            ids = [n for name in names for n in name.split("+")]
            # three or more objects are one set ("between A, B and C", "among the two
            # bears and the mug": the solver's middle of them all), the set sorted
            names = ["+".join(sorted(ids, key=_id_key))] if len(ids) >= 3 else sorted(names)
        if c.part:  # "in the top left corner of the tray": inside:1.above.left
            names = [f"{n}.{'.'.join(sorted(c.part))}" for n in names]
        s = f"{rel}:{','.join(names)}"
        if c.distance is not None:
            one, two = c.distance.between
            if one == two and len(g.of(one).objects) == 2:  # "the two bears ... each other"
                a, b = sorted(str(o.id) for o in g.of(one).objects)
            else:
                a, b = sorted(anchor(r) for r in c.distance.between)
            s += f"@{c.distance.factor:g}({a},{b})"
        out.update(_per_anchor(s))
    return frozenset(out)


def check(item: Item) -> tuple[bool, str]:
    """(passed, what the parser produced or why it failed)."""
    want = canonical(item.expected)
    try:
        got = program(item.text, item.scene)
    except C2FSpaceError as exc:
        return want is None, f"{type(exc).__name__}: {str(exc)[:160]}"
    return got == want, " ; ".join(sorted(got))


def main(argv: list[str]) -> int:
    named = {
        "--fresh": FRESH,
        "--fresh-b": FRESH_B,
        "--fresh-c": FRESH_C,
        "--fresh-d": FRESH_D,
        "--fresh-e": FRESH_E,
        "--fresh-f": FRESH_F,
        "--fresh-g": FRESH_G,
        "--fresh-h": FRESH_H,
        "--fresh-i": FRESH_I,
        "--fresh-j": FRESH_J,
        "--fresh-k": FRESH_K,
        "--fresh-l": FRESH_L,
        "--fresh-m": FRESH_M,
        "--fresh-n": FRESH_N,
        "--fresh-o": FRESH_O,
        "--fresh-p": FRESH_P,
        "--fresh-q": FRESH_Q,
        "--fresh-r": FRESH_R,
        "--fresh-s": FRESH_S,
    }
    path = next((p for a, p in named.items() if a in argv), DATA)
    items = load_items(path)
    res = {"odd": [0, 0], "even": [0, 0]}
    for it in items:
        ok, why = check(it)
        half = "odd" if it.line % 2 else "even"
        res[half][0] += ok
        res[half][1] += 1
        if not ok and "--show" in argv:
            print(
                f"FAIL [{half} {it.line}] {it.scene} | {it.text} | want {it.expected} | got {why}"
            )
    for half, (k, n) in res.items():
        print(f"{half} half: {k}/{n} = {100.0 * k / n:.1f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
