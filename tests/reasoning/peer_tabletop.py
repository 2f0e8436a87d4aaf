"""An emulation of a peer tabletop benchmark: its scenes, instructions and checker.

Written apart from the parser, the solver and ``bench/data/language.py``, in the
spirit of Ravens / CLIPort / VIMA-style tasks ("place the red block to the left of the
blue bowl and above the green ring"): top-down pictures of a table with blocks, bowls,
rings and cylinders in a Tableau-like peer palette, an instruction generator with its
own wording and synonyms (1 to 6 clauses), and a success checker written from the
relations' plain meanings.

Frames: pixels (x, y), origin top-left, y down; masks bool (H, W) indexed ``[y, x]``.

A task is made by picking a free spot for the moved object's footprint first and
then only relations that hold there, so every task can be solved. A prediction is a
point: the region's placement point when set, else the most probable pixel (the one
nearest the centroid of the pixels within 2 % of the maximum).

    PYTHONPATH=src python tests/reasoning/peer_tabletop.py [--n 240] [--seed 0] [--show 20]
    PYTHONPATH=src python tests/reasoning/peer_tabletop.py --programs [--n 240] [--seed 0]

``--programs`` checks only the language (seconds, no refiner): whether each task's
parsed program, grounded in its scene, names the task's own clauses and objects.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections import Counter, defaultdict
from dataclasses import dataclass, field

import cv2
import numpy as np

from c2fspace.core.errors import C2FSpaceError, ObjectNotFoundError, ParseError
from c2fspace.core.scene import Scene, SceneObject

#: The peer palette (Tableau 10, as tabletop benchmarks use it), RGB.
PALETTE: dict[str, tuple[int, int, int]] = {
    "blue": (78, 121, 167),
    "red": (255, 87, 89),
    "green": (89, 169, 79),
    "orange": (242, 142, 43),
    "yellow": (237, 201, 72),
    "purple": (176, 122, 161),
    "pink": (255, 157, 167),
    "cyan": (118, 183, 178),
    "brown": (156, 117, 95),
    "white": (255, 255, 255),
    "gray": (186, 176, 172),
}
#: The words an instruction may use for each colour (the first is the palette name).
COLOUR_WORDS: dict[str, tuple[str, ...]] = {
    "red": ("red", "red", "crimson", "scarlet"),
    "blue": ("blue", "blue", "navy"),
    "green": ("green", "green", "lime"),
    "yellow": ("yellow", "yellow", "golden"),
    "orange": ("orange",),
    "purple": ("purple", "purple", "violet"),
    "pink": ("pink",),
    "cyan": ("cyan", "cyan", "teal"),
    "brown": ("brown",),
    "white": ("white",),
    "gray": ("gray", "grey"),
}
KINDS = ("block", "bowl", "ring", "cylinder")
#: How a scene file names each kind.
LABELS: dict[str, tuple[str, ...]] = {
    "block": ("block", "block", "cube"),
    "bowl": ("bowl", "bowl", "container"),
    "ring": ("ring",),
    "cylinder": ("cylinder", "cylinder", "disk"),
}
#: The words an instruction may use for each kind.
NOUNS: dict[str, tuple[str, ...]] = {
    "block": ("block", "block", "cube", "box"),
    "bowl": ("bowl", "bowl", "dish", "container"),
    "ring": ("ring", "ring", "hoop", "torus", "donut"),
    "cylinder": ("cylinder", "cylinder", "can", "tube", "column"),
}
TEMPLATES: dict[str, tuple[str, ...]] = {
    "left": (
        "to the left of {a}",
        "left of {a}",
        "on the left side of {a}",
        "to the left side of {a}",
    ),
    "right": (
        "to the right of {a}",
        "right of {a}",
        "on the right side of {a}",
        "to the right side of {a}",
    ),
    "above": ("above {a}", "above {a}", "further up than {a}", "on the upper side of {a}"),
    "below": ("below {a}", "below {a}", "underneath {a}", "further down than {a}"),
    "above-left": (
        "above and to the left of {a}",
        "to the upper left of {a}",
        "up and left of {a}",
        "diagonally above-left of {a}",
    ),
    "above-right": (
        "above and to the right of {a}",
        "to the upper right of {a}",
        "up and right of {a}",
        "diagonally above-right of {a}",
    ),
    "below-left": (
        "below and to the left of {a}",
        "to the lower left of {a}",
        "down and left of {a}",
        "diagonally below-left of {a}",
    ),
    "below-right": (
        "below and to the right of {a}",
        "to the lower right of {a}",
        "down and right of {a}",
        "diagonally below-right of {a}",
    ),
    "near": (
        "near {a}",
        "next to {a}",
        "close to {a}",
        "beside {a}",
        "close by {a}",
        "in the vicinity of {a}",
    ),
    "far": ("far from {a}", "far away from {a}", "far from {a}", "a long way from {a}"),
    "between": (
        "between {a} and {b}",
        "in between {a} and {b}",
        "midway between {a} and {b}",
        "between {a} and {b}",
    ),
}
VERBS = (
    "put the {m}",
    "place the {m}",
    "move the {m}",
    "set the {m}",
    "pick up the {m} and place it",
    "pick the {m} and put it",
    "position the {m}",
    "put the {m}",
)
JOINS = (" and ", ", ", ", and ", " while ", " but also ", " and also ", ", then ")
RELATIONS = tuple(TEMPLATES)

# checker constants, in the relations' plain meanings
NEAR_SIZES = 1.5  # near: the point within 1.5 reference sizes of the reference's box
FAR_FRACTION = 0.35  # far: farther than 35 % of the table diagonal from the reference's centre
OVERLAP_SHARE = 0.05  # the footprint may overlap a reference by at most 5 % of its pixels


@dataclass
class Thing:
    kind: str
    colour: str
    centre: tuple[float, float]
    size: float  # half width in pixels
    mask: np.ndarray


@dataclass
class Task:
    scene: Scene
    things: list[Thing]
    moved: int  # index into things
    clauses: list[tuple[str, tuple[int, ...]]]  # (relation, reference indices)
    instruction: str
    table: np.ndarray  # bool (H, W)
    target: tuple[float, float]  # the spot the task was made from
    meta: dict = field(default_factory=dict)


# ---------------------------------------------------------------------------- scenes
def _draw(kind: str, img: np.ndarray, c: tuple[int, int], r: int, rgb, angle: float) -> np.ndarray:
    """Draw one object into ``img`` (RGB, in place); its mask, bool (H, W)."""
    h, w = img.shape[:2]
    m = np.zeros((h, w), np.uint8)
    col = tuple(int(v) for v in rgb)
    dark = tuple(int(v * 0.6) for v in rgb)
    if kind == "block":
        box = cv2.boxPoints(((c[0], c[1]), (2 * r, 2 * r), angle)).astype(np.int32)
        cv2.fillPoly(m, [box], 1)
        cv2.fillPoly(img, [box], col)
        cv2.polylines(img, [box], True, dark, 1)
    elif kind == "bowl":
        cv2.circle(m, c, r, 1, -1)
        cv2.circle(img, c, r, dark, -1)
        cv2.circle(img, c, max(1, int(r * 0.75)), col, -1)
    elif kind == "ring":
        cv2.circle(m, c, r, 1, -1)
        cv2.circle(m, c, max(1, int(r * 0.5)), 0, -1)
        img[m.astype(bool)] = col  # the hole keeps the table's colour
    else:  # cylinder: a filled circle or an ellipse (seen slightly from an angle)
        axes = (r, int(r * (0.75 if angle > 45 else 1.0)))
        cv2.ellipse(m, c, axes, angle, 0, 360, 1, -1)
        cv2.ellipse(img, c, axes, angle, 0, 360, col, -1)
        cv2.ellipse(img, c, axes, angle, 0, 360, dark, 1)
    return m.astype(bool)


def make_scene(rng: np.random.Generator) -> tuple[Scene, list[Thing], np.ndarray]:
    """A table picture with 3 to 8 objects of distinct (colour, kind)."""
    h, w = [(480, 640), (240, 320), (360, 480), (400, 400), (300, 500)][rng.integers(5)]
    img = np.empty((h, w, 3), np.uint8)
    img[:] = (60, 60, 70)  # floor
    mx, my = int(w * rng.uniform(0.04, 0.12)), int(h * rng.uniform(0.04, 0.12))
    table = np.zeros((h, w), bool)
    table[my : h - my, mx : w - mx] = True
    img[table] = (rng.integers(150, 175), rng.integers(130, 150), rng.integers(100, 120))
    cv2.rectangle(img, (mx, my), (w - mx - 1, h - my - 1), (90, 70, 50), 2)
    n = int(rng.integers(3, 9))
    pairs = [(k, c) for k in KINDS for c in PALETTE]
    rng.shuffle(pairs)
    things: list[Thing] = []
    occupied = np.zeros((h, w), bool)
    base = min(h, w)
    for kind, colour in pairs:
        if len(things) == n:
            break
        r = int(base * rng.uniform(0.045, 0.075))
        for _ in range(60):
            cx = int(rng.integers(mx + r + 3, w - mx - r - 3))
            cy = int(rng.integers(my + r + 3, h - my - r - 3))
            grown = cv2.dilate(occupied.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
            probe = np.zeros((h, w), np.uint8)
            cv2.circle(probe, (cx, cy), int(r * 1.45), 1, -1)
            if (probe.astype(bool) & grown).any():
                continue
            mask = _draw(kind, img, (cx, cy), r, PALETTE[colour], float(rng.uniform(0, 90)))
            occupied |= mask
            things.append(Thing(kind, colour, (float(cx), float(cy)), float(r), mask))
            break
    with_colour = bool(rng.random() < 0.5)
    objects = []
    for i, t in enumerate(things):
        label = LABELS[t.kind][rng.integers(len(LABELS[t.kind]))]
        attrs = {"color": t.colour} if with_colour else {}
        if t.kind == "bowl":
            attrs["container"] = True
        objects.append(SceneObject(mask=t.mask, label=label, attributes=attrs, id=i + 1))
    workspace = table.copy() if rng.random() < 0.75 else None
    scene = Scene(
        image=img,
        objects=objects,
        id=None,
        workspace=workspace,
        meta={"with_colour": with_colour, "workspace": workspace is not None},
    )
    return scene, things, table


# ---------------------------------------------------------------------------- checker
def footprint_at(thing: Thing, point: tuple[float, float]) -> np.ndarray:
    """The moved object's mask shifted so its centre lies at ``point``; bool (H, W)."""
    h, w = thing.mask.shape
    dx, dy = int(round(point[0] - thing.centre[0])), int(round(point[1] - thing.centre[1]))
    out = np.zeros((h, w), bool)
    ys, xs = np.nonzero(thing.mask)
    ys, xs = ys + dy, xs + dx
    ok = (ys >= 0) & (ys < h) & (xs >= 0) & (xs < w)
    out[ys[ok], xs[ok]] = True
    return out


def _bbox(t: Thing) -> tuple[int, int, int, int]:
    ys, xs = np.nonzero(t.mask)
    return int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())


def holds(rel: str, refs: list[Thing], p: tuple[float, float], table: np.ndarray) -> bool:
    """Whether relation ``rel`` to ``refs`` holds at point ``p`` (plain meanings)."""
    x, y = p
    if rel == "between":
        pts = np.concatenate([np.argwhere(r.mask)[:, ::-1] for r in refs]).astype(np.float32)
        hull = cv2.convexHull(pts)
        return cv2.pointPolygonTest(hull, (float(x), float(y)), False) > 0
    r = refs[0]
    x0, y0, x1, y1 = _bbox(r)
    if rel in ("near", "far"):
        dx = max(x0 - x, 0.0, x - x1)
        dy = max(y0 - y, 0.0, y - y1)
        if rel == "near":
            return math.hypot(dx, dy) <= NEAR_SIZES * max(x1 - x0, y1 - y0)
        ys, xs = np.nonzero(table)
        diag = math.hypot(xs.max() - xs.min(), ys.max() - ys.min())
        return math.hypot(x - r.centre[0], y - r.centre[1]) >= FAR_FRACTION * diag
    ok = True
    if "left" in rel:
        ok &= x < x0
    if "right" in rel:
        ok &= x > x1
    if "above" in rel:
        ok &= y < y0
    if "below" in rel:
        ok &= y > y1
    return bool(ok)


def judge(task: Task, p: tuple[float, float] | None) -> str:
    """``"success"``, ``"off the table"``, ``"overlaps reference"`` or ``"wrong place"``."""
    if p is None:
        return "no point"
    h, w = task.table.shape
    xi, yi = int(round(p[0])), int(round(p[1]))
    if not (0 <= xi < w and 0 <= yi < h) or not task.table[yi, xi]:
        return "off the table"
    fp = footprint_at(task.things[task.moved], p)
    refs = {i for _, ids in task.clauses for i in ids}
    area = max(1, int(fp.sum()))
    for i in refs:
        if (fp & task.things[i].mask).sum() > OVERLAP_SHARE * area:
            return "overlaps reference"
    for rel, ids in task.clauses:
        if not holds(rel, [task.things[i] for i in ids], p, task.table):
            return "wrong place"
    return "success"


# ---------------------------------------------------------------------------- tasks
def _true_clauses(things, moved, p, table):
    out = []
    others = [i for i in range(len(things)) if i != moved]
    for i in others:
        for rel in RELATIONS:
            if rel != "between" and holds(rel, [things[i]], p, table):
                out.append((rel, (i,)))
    for a in others:
        for b in others:
            if a < b and holds("between", [things[a], things[b]], p, table):
                out.append(("between", (a, b)))
    return out


def _name(t: Thing, things: list[Thing], rng) -> str:
    noun = NOUNS[t.kind][rng.integers(len(NOUNS[t.kind]))]
    same_kind = sum(1 for o in things if o.kind == t.kind)
    if same_kind == 1 and rng.random() < 0.2:
        return f"the {noun}"
    words = COLOUR_WORDS[t.colour]
    return f"the {words[rng.integers(len(words))]} {noun}"


def make_task(rng: np.random.Generator, n_clauses: int) -> Task | None:
    scene, things, table = make_scene(rng)
    if len(things) < 3:
        return None
    moved = int(rng.integers(len(things)))
    m = things[moved]
    others = np.zeros(table.shape, bool)
    for i, t in enumerate(things):
        if i != moved:
            others |= t.mask
    ys, xs = np.nonzero(table)
    for _ in range(200):
        if rng.random() < 0.4:  # often close to some object
            t = things[[i for i in range(len(things)) if i != moved][rng.integers(len(things) - 1)]]
            ang = rng.uniform(0, 2 * np.pi)
            d = t.size + m.size + rng.uniform(4, 2.0 * t.size)
            p = (t.centre[0] + d * np.cos(ang), t.centre[1] + d * np.sin(ang))
        else:
            k = rng.integers(xs.size)
            p = (float(xs[k]), float(ys[k]))
        fp = footprint_at(m, p)
        if fp.sum() < 0.95 * m.mask.sum() or (fp & ~table).any() or (fp & others).any():
            continue
        cands = _true_clauses(things, moved, p, table)
        if len(cands) < n_clauses:
            continue
        # prefer variety: one clause per reference first, mix of relations
        rng.shuffle(cands)
        chosen, used = [], set()
        for c in cands:
            if len(chosen) < n_clauses and c[1] not in used:
                chosen.append(c)
                used.add(c[1])
        for c in cands:
            if len(chosen) < n_clauses and c not in chosen:
                chosen.append(c)
        parts = []
        for rel, ids in chosen:
            tmpl = TEMPLATES[rel][rng.integers(len(TEMPLATES[rel]))]
            names = [_name(things[i], things, rng) for i in ids]
            parts.append(tmpl.format(a=names[0], b=names[-1]))
        text = VERBS[rng.integers(len(VERBS))].format(m=_name(m, things, rng).removeprefix("the "))
        text += " " + parts[0]
        for part in parts[1:]:
            text += JOINS[rng.integers(len(JOINS))] + part
        return Task(scene, things, moved, chosen, text, table, (float(p[0]), float(p[1])))
    return None


def make_tasks(n: int, seed: int = 0) -> list[Task]:
    """``n`` tasks, chain lengths 1..6 in turn, from one seed."""
    rng = np.random.default_rng(seed)
    out: list[Task] = []
    while len(out) < n:
        k = 1 + len(out) % 6
        t = make_task(rng, k)
        if t is not None:
            out.append(t)
    return out


# ---------------------------------------------------------------------------- running
def predicted_point(region) -> tuple[float, float] | None:
    """The placement point when the region has one, else the most probable pixel."""
    pl = getattr(region, "placement", None)
    if pl is not None:
        return float(pl.point[0]), float(pl.point[1])
    prob = np.asarray(region.probability, dtype=np.float32)
    if not np.isfinite(prob).all() or prob.max() <= 0:
        return None
    top = prob >= prob.max() * 0.98
    ys, xs = np.nonzero(top)
    cx, cy = xs.mean(), ys.mean()
    k = int(np.argmin((xs - cx) ** 2 + (ys - cy) ** 2))
    return float(xs[k]), float(ys[k])


def run_task(grounder, task: Task) -> tuple[str, str]:
    """(kind, detail): kind is success / a failure kind / an error's class name."""
    try:
        region = grounder.ground(task.scene, task.instruction)
    except ParseError as e:
        return "ParseError", str(e)
    except ObjectNotFoundError as e:
        return "ObjectNotFoundError", str(e)
    except C2FSpaceError as e:
        return type(e).__name__, str(e)
    p = predicted_point(region)
    return judge(task, p), f"point {None if p is None else (round(p[0]), round(p[1]))}"


def evaluate(tasks: list[Task], grounder=None) -> list[tuple[Task, str, str]]:
    if grounder is None:
        from c2fspace.pipeline import Grounder

        grounder = Grounder.default()
    return [(t, *run_task(grounder, t)) for t in tasks]


def intended_program(task: Task) -> frozenset[str]:
    """The task's clauses as ``relation:ids`` strings (a diagonal is its two relations;
    ids are the scene's object ids)."""
    out = set()
    for rel, ids in task.clauses:
        names = ",".join(str(i + 1) for i in sorted(ids))
        for part in rel.split("-"):
            out.add(f"{part}:{names}")
    return frozenset(out)


def parsed_program(task: Task) -> frozenset[str]:
    """The symbolic parser's program for the task, grounded in its scene (raises a
    C2FSpaceError when it does not parse or resolve)."""
    from c2fspace.reasoning.symbolic import parse_instruction
    from c2fspace.reasoning.symbolic.solver import ground_query

    g = ground_query(parse_instruction(task.instruction), task.scene)
    out = set()
    for c in g.query.clauses:
        ids = sorted(o.id for a in c.anchors for o in g.of(a).objects)
        out.add(f"{c.relation}:{','.join(map(str, ids))}")
    return frozenset(out)


def check_programs(tasks: list[Task], show: int = 0) -> str:
    """How many tasks the parser reads as intended (the language alone)."""
    ok, lines = 0, []
    for t in tasks:
        want = intended_program(t)
        try:
            got = parsed_program(t)
            why = " ; ".join(sorted(got))
        except C2FSpaceError as e:
            got, why = None, f"{type(e).__name__}: {str(e)[:150]}"
        if got == want:
            ok += 1
        elif len(lines) < show:
            lines.append(
                f"  {t.instruction!r}\n    want {' ; '.join(sorted(want))}\n    got  {why}"
            )
    head = f"programs as intended: {ok}/{len(tasks)} = {100 * ok / len(tasks):.1f} %"
    return "\n".join([head, *lines])


def report(results, show: int = 0) -> str:
    lines = []
    by_len, by_rel, kinds = defaultdict(list), defaultdict(list), Counter()
    for t, kind, _ in results:
        ok = kind == "success"
        by_len[len(t.clauses)].append(ok)
        for rel in {r for r, _ in t.clauses}:
            by_rel[rel].append(ok)
        kinds[kind] += 1
    n = len(results)
    s = sum(k == "success" for _, k, _ in results)
    lines.append(f"success {s}/{n} = {100 * s / n:.1f} %")
    lines.append(
        "by chain length: "
        + ", ".join(f"{k}: {100 * np.mean(v):.0f} % ({len(v)})" for k, v in sorted(by_len.items()))
    )
    lines.append(
        "by relation (tasks using it): "
        + ", ".join(f"{k}: {100 * np.mean(v):.0f} % ({len(v)})" for k, v in sorted(by_rel.items()))
    )
    ws = defaultdict(list)
    for t, kind, _ in results:
        ws[("workspace" if t.scene.workspace is not None else "no workspace")].append(
            kind == "success"
        )
    lines.append(
        "by scene: " + ", ".join(f"{k}: {100 * np.mean(v):.0f} % ({len(v)})" for k, v in ws.items())
    )
    lines.append("outcomes: " + ", ".join(f"{k} {v}" for k, v in kinds.most_common()))
    shown = 0
    for t, kind, detail in results:
        if kind != "success" and shown < show:
            shown += 1
            cl = "; ".join(
                f"{r}:{','.join(t.things[i].colour + ' ' + t.things[i].kind for i in ids)}"
                for r, ids in t.clauses
            )
            lines.append(f"  [{kind}] {t.instruction!r} | {cl} | {detail[:160]}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=240)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--show", type=int, default=0, help="print this many failures")
    ap.add_argument("--programs", action="store_true", help="check only the parsed programs")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    if a.programs:
        print(check_programs(make_tasks(a.n, a.seed), a.show))
        print(f"({time.perf_counter() - t0:.1f} s)")
        return 0
    results = evaluate(make_tasks(a.n, a.seed))
    print(report(results, a.show))
    print(f"({time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
