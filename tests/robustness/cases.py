"""The robustness cases: bad or edge inputs to the ``c2fspace`` command, each with
the exit status and the one-line message it must give.

Plain data and file-making functions (numpy, PIL, json; no c2fspace import), so
the same table can be run against another checkout of the code. A case's
``argv`` may name ``{bench}`` (a pristine demo benchmark, never modified),
``{scene}`` (its first scene JSON), ``{tmp}`` (the case's own empty folder) and
``{b}`` (``{tmp}/b``, a copy of the benchmark that ``setup`` may damage).
``expect`` is a regex searched in the one line the command prints on stderr
(``rc`` != 0) or in its stdout (``rc`` == 0).
"""

from __future__ import annotations

import json
import re
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image


@dataclass(frozen=True)
class Case:
    id: str
    group: str
    argv: tuple[str, ...]
    rc: int
    expect: str
    setup: Callable[[Path, Path], None] | None = None
    check: Callable[[Path], bool] | None = None  # a further check of what was written

    def args(self, bench: Path, tmp: Path) -> list[str]:
        scene = bench / "scenes" / "scene-0000.json"
        return [
            a.format(bench=bench, scene=scene, tmp=tmp, b=tmp / "b", objects=tmp / "obj.json")
            for a in self.argv
        ]


# ------------------------------------------------------------------ file makers


def copy_bench(bench: Path, tmp: Path) -> Path:
    shutil.copytree(bench, tmp / "b")
    return tmp / "b"


def _image(bench: Path) -> Image.Image:
    return Image.open(bench / "scenes" / "scene-0000.png").convert("RGB")


def write(name: str, data: bytes | str) -> Callable[[Path, Path], None]:
    def setup(tmp: Path, bench: Path) -> None:
        p = tmp / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data if isinstance(data, bytes) else data.encode())

    return setup


def image_as(name: str, convert: Callable[[Image.Image], Image.Image]) -> Callable:
    def setup(tmp: Path, bench: Path) -> None:
        convert(_image(bench)).save(tmp / name)

    return setup


def _to16(im: Image.Image) -> Image.Image:
    a = np.asarray(im.convert("L"), dtype=np.uint16) * 257
    return Image.fromarray(a)


def truncated_png(tmp: Path, bench: Path) -> None:
    data = (bench / "scenes" / "scene-0000.png").read_bytes()
    (tmp / "img.png").write_bytes(data[: len(data) // 3])


def huge_png(tmp: Path, bench: Path) -> None:
    Image.new("1", (10_001, 10_000)).save(tmp / "img.png")


def scene_with(objects: object, *, label_image: str = "copy") -> Callable:
    """A scene JSON ``{tmp}/obj.json`` with ``objects`` (the demo's label image beside it)."""

    def setup(tmp: Path, bench: Path) -> None:
        src = bench / "scenes"
        doc = json.loads((src / "scene-0000.json").read_text())
        doc["objects"] = objects(doc["objects"]) if callable(objects) else objects
        (tmp / "obj.json").write_text(json.dumps(doc))
        shutil.copy(src / "scene-0000.png", tmp / "obj.png")
        labels = tmp / "obj.objects.png"
        if label_image == "copy":
            shutil.copy(src / "scene-0000.objects.png", labels)
        elif label_image == "corrupt":
            labels.write_bytes(b"\x89PNG\r\n\x1a\n garbage")
        elif label_image == "small":
            Image.fromarray(np.zeros((10, 10), np.uint16)).save(labels)
        elif label_image == "rgb":
            Image.new("RGB", (640, 480)).save(labels)

    return setup


def _remove(name: str) -> Callable[[Path, Path], None]:
    return lambda tmp, bench: (tmp / name).unlink()


def _edit_json(name: str, change: Callable[[dict], None]) -> Callable[[Path, Path], None]:
    def setup(tmp: Path, bench: Path) -> None:
        doc = json.loads((tmp / name).read_text())
        change(doc)
        (tmp / name).write_text(json.dumps(doc))

    return setup


def _pop(key: str) -> Callable[[dict], None]:
    return lambda doc: doc.pop(key)


def _set(i: int, key: str, value: object) -> Callable:
    def change(objs: list) -> list:
        objs[i][key] = value
        return objs

    return change


def _drop(key: str) -> Callable:
    def change(objs: list) -> list:
        for o in objs:
            o.pop(key, None)
        return objs

    return change


def _dup(objs: list) -> list:
    objs[1]["id"] = objs[0]["id"]
    return objs


def samples_edit(change: Callable[[list[dict]], list[dict] | str]) -> Callable:
    """Copy the benchmark to ``{b}`` and rewrite its samples.jsonl with ``change``."""

    def setup(tmp: Path, bench: Path) -> None:
        b = copy_bench(bench, tmp)
        lines = [json.loads(x) for x in (b / "samples.jsonl").read_text().splitlines()]
        new = change(lines)
        text = new if isinstance(new, str) else "".join(json.dumps(x) + "\n" for x in new)
        (b / "samples.jsonl").write_text(text)

    return setup


def field(key: str, value: object, index: int = 0) -> Callable:
    def change(lines: list[dict]) -> list[dict]:
        if value is _DELETE:
            lines[index].pop(key)
        else:
            lines[index][key] = value
        return lines

    return samples_edit(change)


_DELETE = object()


def bench_edit(fn: Callable[[Path], None]) -> Callable:
    def setup(tmp: Path, bench: Path) -> None:
        fn(copy_bench(bench, tmp))

    return setup


def _corrupt_scenes(b: Path) -> None:
    for p in (b / "scenes").glob("scene-*[0-9].png"):
        p.write_bytes(b"not a png")


def _gibberish(lines: list[dict]) -> list[dict]:
    for x in lines:
        x["instruction"] = "asdf qwerty"
    return lines


def _small_mask(b: Path) -> None:
    Image.fromarray(np.zeros((8, 8), np.uint8)).save(b / "masks" / "test-0000.png")


def weights_file(kind: str) -> Callable:
    def setup(tmp: Path, bench: Path) -> None:
        p = tmp / "w.pt"
        if kind == "empty":
            p.write_bytes(b"")
        elif kind == "garbage":
            p.write_bytes(b"\x00garbage" * 100)
        elif kind == "text":
            p.write_text("weights")
        elif kind == "dir":
            p.mkdir()
        else:
            import torch

            package = Path(__import__("c2fspace").__file__).parent
            shipped = sorted(package.rglob("default.pt"))
            doc = torch.load(shipped[0], map_location="cpu", weights_only=False)
            if kind == "no-spec":
                doc = {k: v for k, v in doc.items() if k != "spec"}
            elif kind == "no-state":
                doc = {k: v for k, v in doc.items() if k != "state"}
            elif kind == "nan" and isinstance(doc.get("state"), dict):
                doc["state"] = {k: v * float("nan") for k, v in doc["state"].items()}
            elif kind == "shape" and isinstance(doc.get("spec"), dict):
                model = dict(doc["spec"]["model"])
                model["hidden"] = int(model["hidden"]) * 2
                doc["spec"] = dict(doc["spec"], model=model)
            elif kind == "list":
                doc = [1, 2, 3]
            torch.save(doc, p)

    return setup


def results_with(change: Callable[[dict], None] | None, text: str | None = None) -> Callable:
    """``{tmp}/res/m/summary.json``: a real summary (from a ``bench run`` of the demo
    benchmark into ``{bench}/../results``) changed by ``change``, or ``text``."""

    def setup(tmp: Path, bench: Path) -> None:
        src = bench.parent / "results" / "uniform-free"
        dst = tmp / "res" / "uniform-free"
        shutil.copytree(src, dst)
        path = dst / "summary.json"
        if text is not None:
            path.write_text(text)
            return
        doc = json.loads(path.read_text())
        change(doc)
        path.write_text(json.dumps(doc))

    return setup


def _set_path(*keys_value: object) -> Callable[[dict], None]:
    *keys, value = keys_value

    def change(doc: dict) -> None:
        d = doc
        for k in keys[:-1]:
            d = d[k]
        d[keys[-1]] = value

    return change


def a_file(name: str) -> Callable:
    return write(name, "I am a file\n")


def not_bench(tmp: Path, bench: Path) -> None:
    (tmp / "mine").mkdir()
    (tmp / "mine" / "thesis.tex").write_text("precious")


def _exists(rel: str) -> Callable[[Path], bool]:
    return lambda tmp: (tmp / rel).exists()


def _intact(rel: str) -> Callable[[Path], bool]:
    return lambda tmp: (tmp / rel).is_file() and (tmp / rel).read_text() != ""


# ------------------------------------------------------------------ the table

G = ("ground",)
OBJ = ("--objects", "{objects}")
FAST = ("--no-refine", "--out", "{tmp}/out")
RUN = ("bench", "run", "--method", "uniform-free", "--no-progress", "--out", "{tmp}/res")
ERR = r"."  # any one-line message

CASES: list[Case] = []


def case(id, group, argv, rc, expect, setup=None, check=None) -> None:  # noqa: A002
    CASES.append(Case(id, group, tuple(argv), rc, expect, setup, check))


def _img_case(id, setup, rc, expect, check=None, name="img.png"):  # noqa: A002
    both = _both(scene_with(lambda o: o), setup)
    case(
        id,
        "images",
        (*G, f"{{tmp}}/{name}", "left of the tray", *OBJ, *FAST),
        rc,
        expect,
        both,
        check,
    )


def _both(*setups: Callable) -> Callable:
    def setup(tmp: Path, bench: Path) -> None:
        for s in setups:
            if s is not None:
                s(tmp, bench)

    return setup


# images ---------------------------------------------------------------------
OK_OUT = _exists("out/mask.png")
_img_case("image-missing", None, 1, r"not found|No such file|does not exist")
_img_case("image-empty", write("img.png", b""), 1, r"cannot read image|empty|not an image")
_img_case(
    "image-folder",
    lambda tmp, bench: (tmp / "img.png").mkdir(),
    1,
    r"is a folder, not an image",
)
_img_case("image-text", write("img.png", "hello"), 1, r"cannot read image")
_img_case("image-truncated", truncated_png, 1, r"cannot read image|truncated")
_img_case("image-over-limit", huge_png, 1, r"100 Mpx limit")
_img_case("image-16bit-gray", image_as("img.png", _to16), 0, r"wrote", OK_OUT)
_img_case("image-rgba", image_as("img.png", lambda i: i.convert("RGBA")), 0, r"wrote", OK_OUT)
_img_case("image-gray", image_as("img.png", lambda i: i.convert("L")), 0, r"wrote", OK_OUT)
_img_case("image-palette", image_as("img.png", lambda i: i.convert("P")), 0, r"wrote", OK_OUT)
_img_case("image-1bit", image_as("img.png", lambda i: i.convert("1")), 0, r"wrote", OK_OUT)
_img_case("image-jpeg", image_as("img.jpg", lambda i: i), 0, r"wrote", OK_OUT, name="img.jpg")
_img_case(
    "image-cmyk-jpeg",
    image_as("img.jpg", lambda i: i.convert("CMYK")),
    0,
    r"wrote",
    OK_OUT,
    name="img.jpg",
)
_img_case("image-wrong-size", image_as("img.png", lambda i: i.resize((320, 240))), 1, r"\(H, W\)")
_img_case("image-tiny", image_as("img.png", lambda i: i.resize((1, 1))), 1, r"\(H, W\)")
_img_case("image-is-dir", lambda t, b: (t / "img.png").mkdir(), 1, ERR)
_img_case("image-under-file", a_file("f"), 1, ERR, name="f/img.png")
_img_case("image-json-garbage", write("img.json", "{not json"), 1, r"JSON|json", name="img.json")
_img_case("image-json-list", write("img.json", "[1, 2]"), 1, r"scene|object", name="img.json")

# instructions ----------------------------------------------------------------
for iid, text, rc, expect in [
    ("empty", "", 1, r"non-empty"),
    ("blank", "   ", 1, r"non-empty"),
    ("tab-newline", "\t\n", 1, r"non-empty"),
    ("gibberish", "asdf qwerty", 1, r"asdf|understand|relation"),
    ("cjk", "左边的托盘", 1, r"words|understand|relation"),
    ("emoji", "🍕🍕", 1, r"words|understand|relation"),
    ("punctuation", "?!.,;", 1, r"words|understand|relation"),
    ("unknown-object", "left of the giraffe", 1, r"giraffe"),
    ("unknown-object-2", "near the spaceship", 1, r"spaceship"),
    ("relation-only", "to the left of", 1, r"."),
    ("object-only", "the tray", 1, r"relation|understand|where"),
    ("left", "left of the tray", 0, r"wrote"),
    ("inside", "inside the tray", 0, r"wrote"),
    ("between", "between the plate and the tray", 0, r"wrote"),
    ("far", "far from the soccer ball", 0, r"wrote"),
    ("above", "above the red cylinder", 0, r"wrote"),
    ("upper-case", "LEFT OF THE TRAY", 0, r"wrote"),
    ("long", "left of the tray " * 300, 0, r"wrote"),
    ("emoji-inside", "put it \U0001f449 left of the tray \U0001f37d", 0, r"wrote"),
    ("control-character", "left of\x01 the tray", 0, r"wrote"),
]:
    case(f"instruction-{iid}", "instructions", (*G, "{scene}", text, *FAST), rc, expect)

# scene files (--objects) -------------------------------------------------------
_A = lambda o: o  # noqa: E731
for sid, setup, rc, expect in [
    ("ok", scene_with(_A), 0, r"wrote"),
    ("missing", None, 1, r"not found|No such file"),
    ("invalid-json", write("obj.json", "{oops"), 1, r"JSON"),
    ("empty-file", write("obj.json", ""), 1, r"JSON|empty"),
    ("list", write("obj.json", "[]"), 1, r"object|scene"),
    ("objects-not-list", scene_with({"a": 1}), 1, r"objects"),
    ("id-zero", scene_with(_set(0, "id", 0)), 1, r"id"),
    ("id-string", scene_with(_set(0, "id", "abc")), 1, r"id"),
    ("id-null", scene_with(_set(0, "id", None)), 1, r"id"),
    ("id-true", scene_with(_set(0, "id", True)), 1, r"id"),
    ("id-float", scene_with(_set(0, "id", 1.5)), 1, r"id"),
    ("id-negative", scene_with(_set(0, "id", -3)), 1, r"id"),
    ("id-huge", scene_with(_set(0, "id", 70000)), 1, r"id"),
    ("id-duplicate", scene_with(_dup), 1, r"id|duplicate|twice"),
    ("color-list", scene_with(_set(0, "color", [255, 0, 0])), 1, r"colo"),
    ("label-number", scene_with(_set(0, "label", 5)), 1, r"label"),
    ("no-ids", scene_with(_drop("id")), 1, r"id"),
    ("labels-corrupt", scene_with(_A, label_image="corrupt"), 1, r"label|objects.png|cannot read"),
    ("labels-wrong-size", scene_with(_A, label_image="small"), 1, r"size|shape|\(H, W\)"),
    ("labels-rgb", scene_with(_A, label_image="rgb"), 1, r"label|channel|RGB|uint16|single"),
    ("labels-missing", scene_with(_A, label_image="none"), 1, r"not found|missing|objects.png"),
    ("no-image-beside", _both(scene_with(_A), _remove("obj.png")), 0, r"wrote"),
    (
        "no-objects-key",
        _both(scene_with(_A), _edit_json("obj.json", _pop("objects"))),
        1,
        r"lists no objects",
    ),
    ("objects-empty", scene_with([]), 1, r"lists no objects"),
]:
    case(
        f"scene-{sid}",
        "scene files",
        (*G, "{bench}/scenes/scene-0000.png", "left of the tray", *OBJ, *FAST),
        rc,
        expect,
        setup,
    )

# the scene JSON given as IMAGE
for sid, setup, rc, expect in [
    ("as-image-id-zero", scene_with(_set(0, "id", 0)), 1, r"id"),
    ("as-image-id-string", scene_with(_set(0, "id", "abc")), 1, r"id"),
    ("as-image-invalid-json", write("obj.json", "{"), 1, r"JSON"),
    ("as-image-ok", scene_with(_A), 0, r"wrote"),
]:
    case(
        f"scene-{sid}",
        "scene files",
        (*G, "{objects}", "left of the tray", *FAST),
        rc,
        expect,
        setup,
    )

# benchmark folders ------------------------------------------------------------
RUN_B = (*RUN, "--data", "{b}")
for bid, setup, rc, expect, extra in [
    ("missing", None, 1, r"not found|does not exist|no such", ()),
    ("empty-dir", lambda t, b: (t / "b").mkdir(), 1, r"samples.jsonl", ()),
    ("is-file", a_file("b"), 1, r".", ()),
    ("samples-empty", samples_edit(lambda ls: ""), 1, r"no samples|empty", ()),
    ("samples-garbage", samples_edit(lambda ls: "{not json\n"), 1, r"samples.jsonl:1", ()),
    ("samples-list-line", samples_edit(lambda ls: "[1, 2]\n"), 1, r"samples.jsonl:1", ()),
    ("no-id", field("id", _DELETE), 1, r"samples.jsonl:1", ()),
    ("no-instruction", field("instruction", _DELETE), 1, r"samples.jsonl:1", ()),
    ("no-scene", field("scene", _DELETE), 1, r"samples.jsonl:1", ()),
    ("no-gt", field("gt_mask", _DELETE), 1, r"samples.jsonl:1", ()),
    ("bad-split", field("split", "holdout"), 1, r"samples.jsonl:1", ()),
    ("bad-category", field("category", "easy"), 1, r"samples.jsonl:1", ()),
    ("bad-relation", field("relations", ["sideways"]), 1, r"samples.jsonl:1", ()),
    ("relations-string", field("relations", "left"), 1, r"samples.jsonl:1", ()),
    ("instruction-number", field("instruction", 7), 1, r"samples.jsonl:1", ()),
    ("id-number", field("id", 7), 1, r"samples.jsonl:1", ()),
    ("id-slash", field("id", "a/b"), 1, r"samples.jsonl:1", ()),
    ("id-dot", field("id", "."), 1, r"samples.jsonl:1", ()),
    ("id-dotdot", field("id", ".."), 1, r"samples.jsonl:1", ()),
    ("id-temp-name", field("id", ".tmp-keep-999999"), 1, r"samples.jsonl:1", ()),
    ("id-old-name", field("id", ".old-x-1"), 1, r"samples.jsonl:1", ()),
    ("id-empty", field("id", ""), 1, r"samples.jsonl:1", ()),
    ("id-too-long", field("id", "a" * 201), 1, r"samples.jsonl:1", ()),
    ("id-space", field("id", "a b"), 1, r"samples.jsonl:1", ()),
    ("id-duplicate", field("id", "test-0001"), 1, r"samples.jsonl:1|duplicate|twice", ()),
    ("scene-traversal", field("scene", "../scenes/scene-0000"), 1, r"samples.jsonl:1", ()),
    ("scene-missing", field("scene", "scene-9999"), 1, r"samples.jsonl:1|not found", ()),
    ("gt-absolute", field("gt_mask", "/etc/passwd"), 1, r"samples.jsonl:1", ()),
    ("gt-traversal", field("gt_mask", "../../etc/passwd"), 1, r"samples.jsonl:1", ()),
    ("gt-missing", field("gt_mask", "masks/nope.png"), 1, r"samples.jsonl:1|not found", ()),
    ("gt-wrong-size", bench_edit(_small_mask), 1, r"test-0000|size|shape", ()),
    ("split-empty", None, 1, r"no samples", ("--split", "train")),
    ("split-bogus", None, 1, r"split", ("--split", "bogus")),
    ("all-scenes-corrupt", bench_edit(_corrupt_scenes), 1, r"cannot read image", ()),
    (
        "all-samples-fail",
        samples_edit(_gibberish),
        1,
        r"all 2 sample run\(s\) of c2f failed; first error: test-0000: ParseError",
        ("--method", "c2f", "--limit", "2"),
    ),
    ("method-unknown", None, 1, r"unknown method|nope", ("--method", "nope")),
    ("repeats-zero", None, 2, r"repeats", ("--repeats", "0")),
    ("limit-zero", None, 2, r"limit", ("--limit", "0")),
    ("ok", None, 0, r"results:", ()),
]:
    needs_copy = setup is None and bid not in ("missing",)
    s = (lambda t, b: copy_bench(b, t)) if needs_copy else setup
    case(f"bench-{bid}", "benchmark folders", (*RUN_B, *extra), rc, expect, s)

# weights ------------------------------------------------------------------------
for wid in (
    "missing",
    "empty",
    "garbage",
    "text",
    "dir",
    "no-spec",
    "no-state",
    "nan",
    "shape",
    "list",
):
    setup = None if wid == "missing" else weights_file(wid)
    case(
        f"weights-{wid}",
        "weights",
        (*G, "{scene}", "left of the tray", "--weights", "{tmp}/w.pt", "--out", "{tmp}/out"),
        1,
        r"weights|w\.pt",
        setup,
    )
    case(
        f"weights-bench-{wid}",
        "weights",
        (
            "bench",
            "run",
            "--method",
            "c2f",
            "--no-progress",
            "--data",
            "{bench}",
            "--limit",
            "1",
            "--out",
            "{tmp}/res",
            "--weights",
            "{tmp}/w.pt",
        ),
        1,
        r"weights|w\.pt",
        setup,
    )

# output paths ----------------------------------------------------------------------
FILE = r"is an existing file"
UNDER = r"cannot be written|Not a directory"
for oid, argv, rc, expect, setup, check in [
    (
        "ground-out-file",
        (*G, "{scene}", "left of the tray", "--no-refine", "--out", "{tmp}/f"),
        1,
        FILE,
        a_file("f"),
        _intact("f"),
    ),
    (
        "ground-out-under-file",
        (*G, "{scene}", "left of the tray", "--no-refine", "--out", "{tmp}/f/o"),
        1,
        UNDER,
        a_file("f"),
        None,
    ),
    (
        "run-out-file",
        (*RUN[:-1], "{tmp}/f", "--data", "{bench}"),
        1,
        FILE,
        a_file("f"),
        _intact("f"),
    ),
    (
        "run-out-under-file",
        (*RUN[:-1], "{tmp}/f/r", "--data", "{bench}"),
        1,
        UNDER,
        a_file("f"),
        None,
    ),
    (
        "report-out-file",
        ("bench", "report", "{tmp}/res", "--out", "{tmp}/f"),
        1,
        FILE,
        _both(a_file("f"), results_with(lambda d: None)),
        _intact("f"),
    ),
    (
        "report-out-under-file",
        ("bench", "report", "{tmp}/res", "--out", "{tmp}/f/r"),
        1,
        UNDER,
        _both(a_file("f"), results_with(lambda d: None)),
        None,
    ),
    (
        "suite-out-file",
        ("bench", "suite", "--data", "{bench}", "--out", "{tmp}/f"),
        1,
        FILE,
        a_file("f"),
        _intact("f"),
    ),
    (
        "suite-out-under-file",
        ("bench", "suite", "--data", "{bench}", "--out", "{tmp}/f/s"),
        1,
        UNDER,
        a_file("f"),
        None,
    ),
    (
        "generate-out-file",
        ("bench", "generate", "--out", "{tmp}/f", "--quiet"),
        1,
        r"not a directory",
        a_file("f"),
        _intact("f"),
    ),
    (
        "generate-not-empty",
        ("bench", "generate", "--out", "{tmp}/mine", "--quiet"),
        1,
        r"not empty; pass --overwrite",
        not_bench,
        _intact("mine/thesis.tex"),
    ),
    (
        "generate-overwrite-not-bench",
        ("bench", "generate", "--out", "{tmp}/mine", "--overwrite", "--quiet"),
        1,
        r"holds no benchmark",
        not_bench,
        _intact("mine/thesis.tex"),
    ),
    (
        "generate-out-dot",
        ("bench", "generate", "--out", ".", "--overwrite", "--quiet"),
        1,
        r"current directory",
        None,
        None,
    ),
    ("sim-out-file", ("sim", "--out", "{tmp}/f"), 1, FILE, a_file("f"), _intact("f")),
    (
        "sim-record-bad-suffix",
        ("sim", "--record", "v.avi", "--out", "{tmp}/s"),
        1,
        r"\.mp4 or \.gif",
        None,
        None,
    ),
    (
        "report-missing",
        ("bench", "report", "{tmp}/none", "--out", "{tmp}/r"),
        1,
        r"not found",
        None,
        None,
    ),
    (
        "report-empty-root",
        ("bench", "report", "{tmp}", "--out", "{tmp}/r"),
        1,
        r"holds no results",
        None,
        None,
    ),
    (
        "ground-gt-missing",
        (*G, "{scene}", "left of the tray", "--gt", "{tmp}/gt.png", *FAST),
        1,
        r"not found|gt",
        None,
        None,
    ),
    (
        "ground-footprint-missing",
        (*G, "{scene}", "left of the tray", "--footprint", "{tmp}/fp.png", *FAST),
        1,
        r"not found|footprint",
        None,
        None,
    ),
    (
        "ground-depth-without-camera",
        (
            *G,
            "{scene}",
            "left of the tray",
            "--footprint",
            "{tmp}/fp.png",
            "--depth",
            "{tmp}/d.npy",
            *FAST,
        ),
        1,
        r"--depth and --camera go together",
        None,
        None,
    ),
    (
        "ground-bad-reasoner",
        (*G, "{scene}", "left of the tray", "--reasoner", "oracle", *FAST),
        1,
        r"--reasoner",
        None,
        None,
    ),
]:
    case(oid, "output paths", argv, rc, expect, setup, check)

# summary.json (bench report) ----------------------------------------------------------
REP = ("bench", "report", "{tmp}/res", "--out", "{tmp}/rep", "--gallery", "0")
for rid, change, text, expect in [
    ("ok", lambda d: None, None, r"report:"),
    ("invalid-json", None, "{", r"not valid JSON"),
    ("not-results", None, '{"format": "other"}', r"not a c2fspace results file"),
    ("repeats-string", _set_path("repeats", "two"), None, r"repeats"),
    ("method-number", _set_path("method", 5), None, r"method"),
    ("categories-list", _set_path("categories", []), None, r"categories"),
    ("n-string", _set_path("categories", "total", "n", "six"), None, r"categories\.total\.n"),
    ("mean-string", _set_path("categories", "total", "iou", "mean", "high"), None, r"iou"),
    (
        "success-rate-number",
        _set_path("categories", "total", "success_rate", 3),
        None,
        r"success_rate",
    ),
    ("no-total", lambda d: d["categories"].pop("total"), None, r"total"),
    ("no-method", lambda d: d.pop("method"), None, r"method"),
]:
    rc = 0 if rid == "ok" else 1
    case(f"summary-{rid}", "benchmark folders", REP, rc, expect, results_with(change, text))

# sim -----------------------------------------------------------------------------------
case(
    "sim-unknown-object",
    "instructions",
    ("sim", "Place the giraffe to the left of the tray.", "--out", "{tmp}/s"),
    1,
    r"move the giraffe, which is not in the scene",
)
case(
    "sim-unknown-colour-object",
    "instructions",
    ("sim", "Place the purple duck to the left of the tray.", "--out", "{tmp}/s"),
    1,
    r"move the purple duck",
)
case(
    "sim-bad-category",
    "instructions",
    ("sim", "--category", "hard", "--out", "{tmp}/s"),
    1,
    r"unknown category",
)
case(
    "sim-oracle-with-instruction",
    "instructions",
    ("sim", "Place it left of the tray.", "--oracle"),
    1,
    r"--oracle needs drawn instructions",
)


# ------------------------------------------------------------------ stop 31's campaign
# (an outside bad-input campaign of 309 cases; these are the defects it found)

case(
    "instruction-one-long-word",
    "instructions",
    (*G, "{scene}", "a" * 1900, *FAST),
    1,
    r"cannot understand .*\.\.\.",  # quoted, cut short; no 5 GB spelling search
)
case(
    "instruction-too-long",
    "instructions",
    (*G, "{scene}", "left of the tray " * 700, *FAST),
    1,
    r"11900 characters long; at most 10000 are read",
)
case(
    "tray-inside-itself",
    "instructions",
    (*G, "{scene}", "put the tray inside the tray", *FAST),
    1,
    r"'the tray' is the object to move itself",
)
case(
    "out-holds-a-folder-named-trace-json",
    "output paths",
    (*G, "{scene}", "left of the tray", *FAST),
    1,
    r"already holds trace\.json",
    setup=lambda tmp, bench: (tmp / "out" / "trace.json").mkdir(parents=True),
    check=lambda tmp: sorted(p.name for p in (tmp / "out").iterdir()) == ["trace.json"],
)
case(
    "image-is-a-device",
    "images",
    (*G, "/dev/null", "left of the tray", *FAST),
    1,
    r"not a regular file",
)
case(
    "vlm-url-not-http",
    "weights",
    (
        *G,
        "{scene}",
        "left of the tray",
        "--reasoner",
        "vlm",
        "--base-url",
        "ftp://127.0.0.1:9",
        *FAST,
    ),  # fmt: skip
    1,
    r"must be an http:// or https:// URL",
)
case(
    "serve-unknown-log-level",
    "options",
    ("serve", "--port", "0", "--log-level", "loud"),
    1,
    r"--log-level must be one of critical, error, warning, info, debug, trace",
)
case(
    "bench-speed-against-no-tree",
    "benchmark folders",
    ("bench", "speed", "--n", "1", "--sizes", "320x240", "--against", "{tmp}/nope"),
    1,
    r"no c2fspace package there",
)


# ------------------------------------------------------------------ running one case


def one_line(err: str) -> list[str]:
    """The lines a command printed on stderr, blank lines dropped."""
    return [ln for ln in err.splitlines() if ln.strip()]


def verdict(c: Case, rc: int, out: str, err: str, tmp: Path) -> str | None:
    """``None`` when the case behaved as it must, else what was wrong."""
    if rc != c.rc:
        return f"exit {rc}, expected {c.rc}; stderr: {err[-600:]!r}"
    if "Traceback" in err:
        return f"a traceback on stderr: {err[-600:]!r}"
    if rc == 0:
        if not re.search(c.expect, out):
            return f"stdout lacks /{c.expect}/: {out[-400:]!r}"
        if "Warning" in err:
            return f"a warning on stderr: {err[-600:]!r}"
    elif rc == 2:  # click's usage error: Usage: ... / Error: ...
        if "Error" not in err or not re.search(c.expect, err):
            return f"usage error lacks /{c.expect}/: {err!r}"
    else:
        lines = one_line(err)
        if len(lines) != 1 or not lines[0].startswith("c2fspace: error: "):
            return f"not one 'c2fspace: error:' line: {lines!r}"
        if not re.search(c.expect, lines[0]):
            return f"message lacks /{c.expect}/: {lines[0]!r}"
    if c.check is not None and not c.check(tmp):
        return "the check of what was written failed"
    return None
