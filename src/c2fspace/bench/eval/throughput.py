"""End-to-end throughput against a VLM of fixed latency (``bench speed --vlm-latency``).

The paper's grounder (VLM coarse stage + refiner) runs on benchmark samples in a
bounded thread pool, against :class:`~.scripted_server.ScriptedServerProcess`:
a local OpenAI-compatible server that answers every request after ``latency``
seconds. With the model's time fixed, the throughput at ``w`` workers shows how
much of the client's own work (drawing and encoding the visual prompts,
refinement, parsing) serialises: *linear* is ``w`` times the one-worker
throughput. The server's request log tells whether the two validators of a
round overlapped (at one worker, overlapping validator requests can only come
from the same round).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from c2fspace.bench.eval.scripted_server import ScriptedServerProcess, overlapping_pairs
from c2fspace.core.concurrency import map_bounded
from c2fspace.core.errors import C2FSpaceError
from c2fspace.core.scene import Scene

__all__ = ["DEFAULT_WORKERS", "vlm_throughput", "throughput_table"]

DEFAULT_WORKERS = (1, 4, 16)


def _items(data: Path | None, n: int, seed: int) -> list[tuple[Scene, str]]:
    """``n`` (scene, instruction) pairs: the benchmark's val samples (then test, train),
    cycled; without ``data``, seeded synthetic 640x480 scenes (a new image each)."""
    if data is not None:
        from c2fspace.bench.data.dataset import Benchmark

        bench = Benchmark(data)
        pool = [s for split in ("val", "test", "train") for s in bench.split(split)]
        if not pool:
            raise C2FSpaceError(f"no samples in {data}")
        return [(pool[i % len(pool)].scene, pool[i % len(pool)].instruction) for i in range(n)]
    return [(_synthetic_scene(i, seed), "place it to the left of the object") for i in range(n)]


def _synthetic_scene(i: int, seed: int, shape: tuple[int, int] = (480, 640)) -> Scene:
    """A textured gray table with two to four coloured boxes (objects with masks)."""
    import numpy as np

    from c2fspace.core.scene import SceneObject

    rng = np.random.default_rng([seed, i])
    h, w = shape
    image = np.clip(150 + rng.normal(0, 6, (h, w, 3)), 0, 255).astype(np.uint8)
    objects = []
    for k in range(int(rng.integers(2, 5))):
        x0, y0 = int(rng.integers(40, w - 140)), int(rng.integers(40, h - 140))
        mask = np.zeros((h, w), dtype=bool)
        mask[y0 : y0 + int(rng.integers(40, 100)), x0 : x0 + int(rng.integers(40, 100))] = True
        for o in objects:
            mask &= ~o.mask
        if mask.any():
            image[mask] = rng.integers(20, 240, 3)
            objects.append(SceneObject(mask=mask, label=f"box{k}", id=len(objects) + 1))
    return Scene(image=image, objects=objects, id=f"synthetic-{seed}-{i:04d}")


def vlm_throughput(
    latency: float = 0.5,
    workers: Sequence[int] = DEFAULT_WORKERS,
    data: Path | None = None,
    per_worker: int = 6,
    minimum: int = 4,
    weights: Path | None = None,
    make_grounder: Callable[[str], Any] | None = None,
    seed: int = 0,
    processes: int = 0,
) -> dict[str, Any]:
    """Samples per second at each worker count, against a ``latency``-second server.

    Args:
        latency: the server's seconds per request.
        workers: thread-pool sizes to time.
        data: benchmark directory (default: a small generated one).
        per_worker, minimum: each run grounds ``max(minimum, per_worker * w)`` samples.
        weights: refiner weights (default: the shipped ones).
        make_grounder: ``base_url -> Grounder`` (default: ``Grounder.from_vlm``).
        processes: the default grounder's refiner worker processes
            (``RefinerConfig.processes``; 0 refines in this process).

    Returns a JSON-safe dict: per worker count the samples, wall seconds,
    throughput, the fraction of linear, the validator requests and how many
    overlapped another one; the server latency and the request totals.
    """
    if latency < 0 or not workers or min(workers) < 1:
        raise C2FSpaceError("need latency >= 0 and worker counts >= 1")
    counts = {w: max(minimum, per_worker * w) for w in workers}
    items = _items(data, max(counts.values()), seed)
    if make_grounder is None:
        from c2fspace.config import GrounderConfig, RefinerConfig, vlm_config
        from c2fspace.pipeline import Grounder

        def make_grounder(base_url: str) -> Any:
            backend = vlm_config(model="scripted-vlm", base_url=base_url, api_key="scripted")
            refiner = RefinerConfig(weights=weights, processes=processes)
            return Grounder.from_config(GrounderConfig(backend=backend, refiner=refiner))

    runs: dict[str, Any] = {}
    with ScriptedServerProcess(latency=latency) as server:
        grounder = make_grounder(server.base_url)
        grounder.ground(*items[0])  # warm-up: imports, weights, the first image's caches
        for w in workers:
            before = len(server.requests())
            batch = items[: counts[w]]
            t0 = time.perf_counter()
            outcomes = map_bounded(lambda it: grounder.ground(*it), batch, max_workers=w)
            wall = time.perf_counter() - t0
            failed = [o for o in outcomes if not o.ok]
            if failed:
                raise C2FSpaceError(f"{len(failed)} of {len(batch)} samples failed: {failed[0]}")
            records = server.requests()[before:]
            validators = [r for r in records if r.schema == "validator_judgment"]
            # the loop's own record of each round's two validators
            timings = [
                rd.get("validator_seconds", {})
                for o in outcomes
                for rd in o.value.trace.get("coarse", {}).get("rounds", [])
                if "physical" in rd.get("validator_seconds", {})
            ]
            runs[str(w)] = {
                "workers": w,
                "samples": len(batch),
                "wall_seconds": round(wall, 3),
                "throughput": round(len(batch) / wall, 3),
                "requests": len(records),
                "validator_requests": len(validators),
                "overlapping_validator_requests": overlapping_pairs(records),
                "rounds_with_both_validators": len(timings),
                "rounds_validators_overlapped": sum(bool(t.get("overlapped")) for t in timings),
            }
    one = runs[str(min(workers))]
    base = one["throughput"] / one["workers"]
    for run in runs.values():
        run["fraction_of_linear"] = round(run["throughput"] / (base * run["workers"]), 3)
    return {
        "latency_seconds": latency,
        "data": str(data) if data else None,
        "refine_processes": processes,
        "runs": runs,
    }


def throughput_table(report: dict[str, Any]) -> str:
    """A plain-text table of :func:`vlm_throughput`."""
    head = (
        "workers  samples  wall s  samples/s  of linear  validator reqs  overlapping"
        "  rounds overlapped"
    )
    where = report.get("refine_processes") or 0
    fine = f"refining in {where} worker processes" if where else "refining in this process"
    lines = [f"VLM latency {report['latency_seconds']} s, {fine}", head]
    for run in report["runs"].values():
        lines.append(
            f"{run['workers']:>7}  {run['samples']:>7}  {run['wall_seconds']:>6.2f}  "
            f"{run['throughput']:>9.2f}  {run['fraction_of_linear']:>9.2f}  "
            f"{run['validator_requests']:>14}  {run['overlapping_validator_requests']:>11}"
            f"  {run['rounds_validators_overlapped']:>4} / {run['rounds_with_both_validators']}"
        )
    return "\n".join(lines)
