"""Stage timings of the fine stage per image size (``c2fspace bench speed``).

Each size's images are refined *cold* (the prepared-image cache cleared:
superpixels, features, graph, positional encoding, network, projection) and
*warm* (the image already prepared: the coarse region's features, network and
projection), timed by the refiner's own trace (:mod:`.speed_probe`). Peak
memory: the median peak of Python/numpy allocations under ``tracemalloc`` per
cold refinement and the process's peak-RSS growth per size (torch included).
Every tree (this one and each of ``against``, other checkouts' ``src``) runs
in its own probe process on the same saved images and the driver alternates
them image by image, so the comparison is paired under the same machine load.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from c2fspace.bench.eval import speed_probe
from c2fspace.bench.eval.speed_probe import COLD_STAGES, WARM_STAGES
from c2fspace.core.errors import RefinementError
from c2fspace.core.geometry import Ellipse, rasterise_ellipses
from c2fspace.core.region import CoarseRegion
from c2fspace.refinement.refiner import Refiner

__all__ = [
    "COLD_STAGES",
    "SPEED_SHAPE",
    "SPEED_SIZES",
    "STAGES",
    "WARM_STAGES",
    "measure_speed",
    "save_inputs",
    "speed_inputs",
    "speed_report",
    "speed_table",
]

SPEED_SHAPE = (480, 640)
#: (H, W) of the sizes ``bench speed`` times by default
SPEED_SIZES = ((240, 320), (480, 640), (960, 1280), (1440, 1920))
STAGES = COLD_STAGES


def speed_inputs(
    data: Path | None, n: int, seed: int = 0, shape: tuple[int, int] = SPEED_SHAPE
) -> list[tuple[np.ndarray, CoarseRegion]]:
    """``n`` (image RGB uint8 (H, W, 3), coarse region) pairs at ``shape`` (H, W).

    With ``data``: the benchmark's first ``n`` scenes (resized to ``shape`` when
    they differ) and, for each, a perturbed ground-truth prior of one of its
    samples. Without: seeded synthetic tabletop images with a random ellipse,
    drawn in 640x480 coordinates scaled by ``W / 640`` (at 640x480: the images
    the shipped weights' golden test refines).
    """
    import cv2

    rng = np.random.default_rng(seed)
    out: list[tuple[np.ndarray, CoarseRegion]] = []
    if data is not None:
        from c2fspace.bench.data.dataset import Benchmark
        from c2fspace.training.priors import perturbed_gt_prior, prior_rng

        seen: set[str] = set()
        for sample in Benchmark(data).samples:
            if sample.scene_id in seen:
                continue
            seen.add(sample.scene_id)
            image, gt = sample.scene.image, sample.gt_mask
            if image.shape[:2] != tuple(shape):
                image = cv2.resize(image, shape[::-1], interpolation=cv2.INTER_AREA)
                gt = (
                    cv2.resize(gt.astype(np.uint8), shape[::-1], interpolation=cv2.INTER_NEAREST)
                    > 0
                )
            if not gt.any():
                continue
            out.append((image, perturbed_gt_prior(gt, prior_rng(sample.id, seed))))
            if len(out) == n:
                break
        if not out:
            raise RefinementError(f"no usable scenes in {data}")
        return out
    h, w = shape
    f = w / SPEED_SHAPE[1]
    for _ in range(n):
        image = np.full((h, w, 3), rng.integers(120, 200), dtype=np.uint8)
        image = np.clip(image + rng.normal(0, 6, image.shape), 0, 255).astype(np.uint8)
        for _ in range(int(rng.integers(3, 8))):
            cx, cy = int(rng.integers(40, 600)), int(rng.integers(40, 440))
            centre = (round(cx * f), round(cy * f))
            colour = tuple(int(c) for c in rng.integers(0, 255, 3))
            if rng.random() < 0.5:
                cv2.circle(image, centre, round(int(rng.integers(15, 50)) * f), colour, -1)
            else:
                half = [round(int(v) * f) for v in rng.integers(15, 50, 2)]
                cv2.rectangle(
                    image,
                    (centre[0] - half[0], centre[1] - half[1]),
                    (centre[0] + half[0], centre[1] + half[1]),
                    colour,
                    -1,
                )
        e = Ellipse.normalised(
            rng.uniform(100, 540) * f,
            rng.uniform(100, 380) * f,
            rng.uniform(30, 120) * f,
            rng.uniform(20, 80) * f,
            rng.uniform(0, 180),
        )
        out.append((image, CoarseRegion([e], rasterise_ellipses([e], (h, w)))))
    return out


def save_inputs(path: Path, inputs: Sequence[tuple[np.ndarray, CoarseRegion]]) -> Path:
    """Write (image, coarse region) pairs to ``path`` (.npz: ``imgNNNN`` the images,
    ``ellNNNN`` the ellipses as rows cx, cy, a, b, angle) for :mod:`.speed_probe`."""
    arrays: dict[str, np.ndarray] = {}
    for i, (image, coarse) in enumerate(inputs):
        arrays[f"img{i:04d}"] = np.ascontiguousarray(image)
        arrays[f"ell{i:04d}"] = np.array(
            [[e.cx, e.cy, e.a, e.b, e.angle] for e in coarse.ellipses], dtype=np.float64
        )
    np.savez(path, **arrays)
    return Path(path)


class _Probe:
    """One tree's :func:`.speed_probe.serve` process: a command in, a JSON line out."""

    def __init__(
        self, inputs: Path, src: Path, weights: Path | None, threads: int | None = None
    ) -> None:
        cmd = [sys.executable, speed_probe.__file__, str(inputs), "--serve"]
        if weights is not None:
            cmd += ["--weights", str(weights)]
        if threads is not None:
            cmd += ["--threads", str(threads)]
        env = dict(os.environ, PYTHONPATH=str(src))
        self.src = src
        self.proc = subprocess.Popen(
            cmd, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
        )
        self.ask("")  # the "ready" line

    def ask(self, command: str) -> Any:
        assert self.proc.stdin is not None and self.proc.stdout is not None
        if command:
            self.proc.stdin.write(command + "\n")
            self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RefinementError(f"the speed probe on {self.src} stopped (see its stderr)")
        return json.loads(line)

    def close(self) -> None:
        if self.proc.poll() is None:
            try:
                assert self.proc.stdin is not None
                self.proc.stdin.write("quit\n")
                self.proc.stdin.flush()
                self.proc.wait(timeout=30)
            except (OSError, subprocess.TimeoutExpired):
                self.proc.kill()


def _medians(runs: list[dict[str, float]]) -> dict[str, float]:
    return {k: statistics.median(r[k] for r in runs) for k in runs[0]}


def speed_report(
    sizes: Sequence[tuple[int, int]] = SPEED_SIZES,
    n: int = 5,
    data: Path | None = None,
    weights: Path | None = None,
    against: Sequence[Path] = (),
    rounds: int = 1,
    seed: int = 0,
    threads: int | None = None,
) -> dict[str, Any]:
    """Cold and warm stage medians per size for this tree and each tree in ``against``.

    Every tree runs in its own probe process (:func:`.speed_probe.serve`) on the
    same saved images, and the driver alternates the trees image by image (the
    order flipped on every image), so each comparison is paired under the same
    machine load.

    Args:
        sizes: (H, W) image sizes, timed in increasing order.
        n: images per size (the same ones for every tree).
        data: benchmark directory whose scenes to use (default: synthetic images).
        weights: refiner weights of this tree, a file or a shipped name (default: the
            shipped default); each tree of ``against`` runs its own shipped default, so a
            comparison with an older checkout is of what each ships.
        against: ``src`` directories of other checkouts to time the same way.
        rounds: passes over the images (each image's cold and warm runs per pass).
        threads: this tree's refiner threads (torch, BLAS and SLIC bands; default 1);
            the trees of ``against`` run their own default.

    Returns ``{"trees": {name: {"WxH": {...}}}, "speedup": {...}, ...}`` with
    ``this`` the current tree; per size: the median cold and warm seconds per
    stage, the median peak traced MB of a cold run, the peak-RSS growth while
    the size ran and the superpixel count. ``speedup`` gives, per other tree
    and size, its cold total over ours.
    """
    import c2fspace

    if n < 1 or rounds < 1:
        raise RefinementError("need at least one image and one round")
    sizes = sorted({(int(h), int(w)) for h, w in sizes}, key=lambda s: s[0] * s[1])
    inputs: list[tuple[np.ndarray, CoarseRegion]] = []
    keys: dict[tuple[int, int], list[str]] = {}
    for shape in sizes:
        batch = speed_inputs(data, n, seed=seed, shape=shape)
        keys[shape] = [f"{len(inputs) + i:04d}" for i in range(len(batch))]
        inputs += batch
    srcs = {"this": Path(c2fspace.__file__).resolve().parents[1]}
    srcs.update({str(Path(t)): Path(t) for t in against})
    trees: dict[str, dict[str, Any]] = {name: {} for name in srcs}
    with tempfile.TemporaryDirectory() as tmp:
        saved = save_inputs(Path(tmp) / "inputs.npz", inputs)
        probes = {
            name: _Probe(
                saved,
                src,
                weights if name == "this" else None,
                threads if name == "this" else None,
            )
            for name, src in srcs.items()
        }
        try:
            for shape in sizes:
                names = list(probes)
                rss0 = {name: probes[name].ask("rss") for name in names}
                cold: dict[str, list[dict[str, float]]] = {name: [] for name in names}
                warm: dict[str, list[dict[str, float]]] = {name: [] for name in names}
                mem: dict[str, list[float]] = {name: [] for name in names}
                for name in names:  # warm-up: imports, caches, the allocator
                    probes[name].ask("cold " + keys[shape][0])
                step = 0
                for _ in range(rounds):
                    for key in keys[shape]:
                        order = names if step % 2 == 0 else names[::-1]
                        step += 1
                        for name in order:
                            cold[name].append(probes[name].ask("cold " + key))
                        for name in order[::-1]:
                            warm[name].append(probes[name].ask("warm " + key))
                for key in keys[shape]:
                    for name in names:
                        mem[name].append(probes[name].ask("mem " + key))
                for name in names:
                    c = _medians(cold[name])
                    trees[name]["x".join(str(v) for v in shape[::-1])] = {
                        "shape": list(shape),
                        "n_images": len(keys[shape]),
                        "n_superpixels": c.pop("n_superpixels"),
                        "cold_seconds": c,
                        "warm_seconds": _medians(warm[name]),
                        "median_peak_traced_mb": statistics.median(mem[name]),
                        "rss_growth_mb": probes[name].ask("rss") - rss0[name],
                    }
        finally:
            for probe in probes.values():
                probe.close()
    report: dict[str, Any] = {
        "sizes": [list(s) for s in sizes],
        "n_images": n,
        "rounds": rounds,
        "data": str(data) if data else None,
        "trees": trees,
    }
    ours = trees["this"]
    report["speedup"] = {
        name: {
            size: round(
                tree[size]["cold_seconds"]["total"] / ours[size]["cold_seconds"]["total"], 2
            )
            for size in ours
        }
        for name, tree in trees.items()
        if name != "this"
    }
    return report


def speed_table(report: dict[str, Any]) -> str:
    """A plain-text table of :func:`speed_report`: milliseconds per stage, one
    column per (tree, size)."""
    cols = [(name, size) for name, tree in report["trees"].items() for size in tree]
    rows: list[tuple[str, list[str]]] = []
    for part, stages in (("cold", COLD_STAGES), ("warm", WARM_STAGES)):
        for stage in stages:
            cells = [
                f"{report['trees'][t][s][part + '_seconds'][stage] * 1000:.1f}" for t, s in cols
            ]
            rows.append((f"{part} {stage} ms", cells))
    rows.append(
        ("superpixels (N)", [f"{report['trees'][t][s]['n_superpixels']:.0f}" for t, s in cols])
    )
    rows.append(
        (
            "peak traced MB",
            [f"{report['trees'][t][s]['median_peak_traced_mb']:.1f}" for t, s in cols],
        )
    )
    rows.append(
        ("RSS growth MB", [f"{report['trees'][t][s]['rss_growth_mb']:.1f}" for t, s in cols])
    )
    header = ["stage"] + [f"{Path(t).parent.name if t != 'this' else 'this'} {s}" for t, s in cols]
    width = [max(len(header[0]), *(len(r[0]) for r in rows))] + [
        max(len(header[i + 1]), *(len(r[1][i]) for r in rows)) for i in range(len(cols))
    ]
    lines = [
        "  ".join(
            h.rjust(wd) if i else h.ljust(wd)
            for i, (h, wd) in enumerate(zip(header, width, strict=True))
        )
    ]
    for label, cells in rows:
        lines.append(
            "  ".join(
                [label.ljust(width[0])]
                + [c.rjust(wd) for c, wd in zip(cells, width[1:], strict=True)]
            )
        )
    for name, per_size in report.get("speedup", {}).items():
        lines.append(
            f"cold total speed-up over {name}: "
            + ", ".join(f"{s} {v}x" for s, v in per_size.items())
        )
    return "\n".join(lines)


def measure_speed(
    refiner: Refiner,
    inputs: Sequence[tuple[np.ndarray, CoarseRegion]],
    warmup: int = 1,
) -> dict[str, Any]:
    """In-process cold and warm stage medians of ``refiner`` on ``inputs`` (any sizes),
    keyed by size as in :func:`speed_report`."""
    if not inputs:
        raise RefinementError("no inputs to time")
    groups: dict[tuple[int, int], list[tuple[np.ndarray, CoarseRegion]]] = {}
    for image, coarse in inputs:
        groups.setdefault(coarse.shape, []).append((image, coarse))
    return speed_probe.measure(refiner, groups, warmup)
