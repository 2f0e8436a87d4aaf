"""Time one source tree's refiner on saved inputs (run as a script by ``bench speed``).

``python speed_probe.py INPUTS.npz --serve [--weights PATH]`` answers timing
commands on stdin (:func:`serve`; ``bench speed`` runs one per tree and
alternates them image by image); ``python speed_probe.py INPUTS.npz OUT.json``
times everything in one go (:func:`probe`). Either loads the
refiner of whatever ``c2fspace`` is on the path and, for every image in
``INPUTS.npz`` (written by :func:`c2fspace.bench.eval.speed.save_inputs`), runs
one *cold* refinement (the prepared-image cache cleared: superpixels, features,
graph, PE, network, projection) and one *warm* one (the image already prepared:
only the coarse region's features, the network and the projection). Stage
seconds come from the refiner's own trace, so the probe times exactly what a
caller gets. A third pass runs the cold path under ``tracemalloc`` for the
peak of Python/numpy allocations; the process's peak RSS growth per image size
(torch's allocator included) comes from ``getrusage``, sizes taken in
increasing order. It imports only the public ``Refiner`` API, so ``bench speed
--against TREE`` can run it on an older checkout for a paired comparison.
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import time
import tracemalloc
from pathlib import Path
from typing import Any

import numpy as np

COLD_STAGES = (
    "superpixels",
    "features",
    "graph",
    "positional_encoding",
    "coarse_features",
    "network",
    "projection",
    "total",
)
WARM_STAGES = ("prepare", "coarse_features", "network", "projection", "total")


def _coarse(ellipses: np.ndarray, shape: tuple[int, int]) -> Any:
    import importlib

    # the layout after the core/ move, then the one before it (an older checkout)
    for package in ("c2fspace.core", "c2fspace"):
        try:
            geometry = importlib.import_module(package + ".geometry")
            region = importlib.import_module(package + ".region")
            break
        except ImportError:
            continue
    else:  # pragma: no cover - neither layout
        raise ImportError("no c2fspace geometry/region module on the path")
    es = [geometry.Ellipse.normalised(*(float(v) for v in row)) for row in ellipses]
    return region.CoarseRegion(es, geometry.rasterise_ellipses(es, shape))


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _cold(refiner: Any, image: np.ndarray, coarse: Any) -> dict[str, float]:
    refiner._cache.clear()  # the prepared-image cache (the same name in older trees)
    t0 = time.perf_counter()
    region = refiner.refine(image, coarse)
    total = time.perf_counter() - t0
    s = region.trace["refinement"]["seconds"]
    prep = refiner.prepare(image).seconds  # a cache hit: the stages just timed
    return {
        "superpixels": prep["superpixels"],
        "features": prep["features"],
        "graph": prep["graph"],
        "positional_encoding": prep["positional_encoding"],
        "coarse_features": s["coarse_features"],
        "network": s["network"],
        "projection": s["projection"],
        "total": total,
        "n_superpixels": region.trace["refinement"]["n_superpixels"],
    }


def _warm(refiner: Any, image: np.ndarray, coarse: Any) -> dict[str, float]:
    refiner.prepare(image)
    t0 = time.perf_counter()
    region = refiner.refine(image, coarse)
    total = time.perf_counter() - t0
    s = region.trace["refinement"]["seconds"]
    return {
        "prepare": s["prepare"],
        "coarse_features": s["coarse_features"],
        "network": s["network"],
        "projection": s["projection"],
        "total": total,
    }


def measure(refiner: Any, groups: dict[tuple[int, int], list[Any]], warmup: int = 1) -> dict:
    """Median cold and warm stage seconds and memory per image size.

    ``groups`` maps (H, W) to its (image RGB uint8 (H, W, 3), coarse region) pairs;
    sizes are taken in increasing order (the RSS growth of a size is the rise of
    the process's peak RSS while it ran).
    """
    out: dict[str, Any] = {}
    for shape in sorted(groups):
        pairs = groups[shape]
        rss0 = _rss_mb()
        for image, coarse in pairs[:warmup]:
            _cold(refiner, image, coarse)
        cold = [_cold(refiner, image, coarse) for image, coarse in pairs]
        warm = [_warm(refiner, image, coarse) for image, coarse in pairs]
        peaks = [_mem(refiner, image, coarse) for image, coarse in pairs]
        out["x".join(str(v) for v in shape[::-1])] = {
            "shape": list(shape),
            "n_images": len(pairs),
            "n_superpixels": statistics.median(c["n_superpixels"] for c in cold),
            "cold_seconds": {k: statistics.median(c[k] for c in cold) for k in COLD_STAGES},
            "warm_seconds": {k: statistics.median(w[k] for w in warm) for k in WARM_STAGES},
            "median_peak_traced_mb": statistics.median(peaks),
            "rss_growth_mb": _rss_mb() - rss0,
        }
    return out


def probe(inputs: Path, weights: Path | None = None, warmup: int = 1) -> dict[str, Any]:
    """:func:`measure` on the inputs saved in ``inputs`` with this path's refiner."""
    import torch

    from c2fspace.refinement import Refiner

    torch.set_num_threads(1)
    refiner = Refiner.load(weights) if weights else Refiner.load()
    data = np.load(inputs)
    groups: dict[tuple[int, int], list[Any]] = {}
    for key in sorted(k for k in data.files if k.startswith("img")):
        image = data[key]
        shape = (int(image.shape[0]), int(image.shape[1]))
        groups.setdefault(shape, []).append((image, _coarse(data["ell" + key[3:]], shape)))
    return {"sizes": measure(refiner, groups, warmup), "torch_threads": torch.get_num_threads()}


def _mem(refiner: Any, image: np.ndarray, coarse: Any) -> float:
    """Peak traced (Python/numpy) MB of one cold refinement."""
    refiner._cache.clear()
    tracemalloc.start()
    try:
        refiner.refine(image, coarse)
        return tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()


def serve(inputs: Path, weights: Path | None = None, threads: int | None = None) -> None:
    """Answer timing commands on stdin, one JSON line each on stdout.

    Commands: ``cold KEY``, ``warm KEY``, ``mem KEY`` (one refinement of image
    ``imgKEY``: its stage seconds, or its peak traced MB), ``rss`` (the process's
    peak RSS, MB), ``quit``. Lets a driver alternate two trees image by image.
    ``threads``: the refiner's inference threads (default: its own default).
    """
    import sys

    import torch

    from c2fspace.refinement import Refiner

    torch.set_num_threads(1)
    kwargs = {} if threads is None else {"threads": threads}
    refiner = Refiner.load(weights, **kwargs) if weights else Refiner.load(**kwargs)
    data = np.load(inputs)
    pairs: dict[str, Any] = {}
    for key in (k for k in data.files if k.startswith("img")):
        image = data[key]
        shape = (int(image.shape[0]), int(image.shape[1]))
        pairs[key[3:]] = (image, _coarse(data["ell" + key[3:]], shape))
    jobs = {"cold": _cold, "warm": _warm, "mem": _mem}
    print(json.dumps({"ready": True, "torch_threads": torch.get_num_threads()}), flush=True)
    for line in sys.stdin:
        cmd, _, key = line.strip().partition(" ")
        if cmd == "quit":
            break
        if cmd == "rss":
            print(json.dumps(_rss_mb()), flush=True)
            continue
        print(json.dumps(jobs[cmd](refiner, *pairs[key])), flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("inputs", type=Path)
    parser.add_argument("out", type=Path, nargs="?")
    parser.add_argument("--weights", type=Path, default=None)
    parser.add_argument("--serve", action="store_true", help="answer commands on stdin")
    parser.add_argument("--threads", type=int, default=None, help="the refiner's threads")
    args = parser.parse_args()
    if args.serve:
        serve(args.inputs, args.weights, args.threads)
        return
    if args.out is None:
        parser.error("OUT is needed without --serve")
    args.out.write_text(json.dumps(probe(args.inputs, args.weights), indent=2) + "\n")


if __name__ == "__main__":
    main()
