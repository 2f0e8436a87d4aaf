"""The fine stage in worker processes: refinement off the calling process's GIL.

A grounder that serves many instructions from a thread pool (a VLM answers each
request after some latency, so the threads mostly wait) spends much of its CPU
time in Python code that holds the GIL: ARPACK's reverse-communication loop,
the GPS layers' many small torch calls, the features, the openai SDK. Threads
then queue for the one GIL however many cores there are. :class:`RefinerPool`
runs :meth:`Refiner.refine` in ``processes`` worker processes instead
(``spawn``: torch and OpenMP are not fork-safe), each of which loads the
weights once; the caller's thread only sends the image and the ellipses and
waits, without the GIL.

Measured with ``c2fspace bench speed --vlm-latency 0.5`` on the 2-core
machine (96 samples at 16 workers): 16 workers reach 0.91 of linear with two
worker processes and 0.66 refining in the client process; one worker is as
fast either way (0.59 and 0.60 samples/s).

Frames: as :meth:`Refiner.refine`: the image uint8 (H, W, 3) RGB, masks bool (H, W)
indexed ``[y, x]``, the returned :class:`Region`'s probability float32 (H, W), all in
the coarse region's pixel frame.

Each worker keeps its own prepared-image cache, so a second instruction on an image
reuses the superpixels only when it lands on the same worker; :meth:`prepare` is
therefore a no-op here (use an in-process :class:`Refiner` for ``ground_many``'s
shared preparation).
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from c2fspace.core.errors import RefinementError
from c2fspace.core.region import CoarseRegion, Region

__all__ = ["RefinerPool"]

# the worker process's refiner, loaded by _start
_WORKER: Any = None


def _start(weights: str | None, threads: int, parent: int) -> None:
    """Worker initialiser: end with the parent, load the weights once for this process."""
    global _WORKER
    import cv2
    import scipy.sparse.linalg  # noqa: F401 - its OpenBLAS must be loaded before the limit
    import torch
    from threadpoolctl import threadpool_limits

    from c2fspace.core.concurrency import die_with_parent
    from c2fspace.refinement.refiner import Refiner

    die_with_parent(parent)
    # the whole process at the inference's thread counts: the refiner's own limits are
    # restored after each call, and idle OpenMP / OpenCV threads that spin between
    # calls would take the cores the other workers and the caller need
    torch.set_num_threads(threads)
    cv2.setNumThreads(threads)
    threadpool_limits(threads)
    _WORKER = Refiner.load(weights, threads=threads)
    # one small refinement, so that torch's and the features' first-call costs are paid
    # here and not by the first instruction this worker gets
    from c2fspace.core.geometry import Ellipse, rasterise_ellipses

    image = np.full((96, 128, 3), 127, dtype=np.uint8)
    ellipse = Ellipse(64.0, 48.0, 20.0, 12.0, 0.0)
    mask = rasterise_ellipses([ellipse], (96, 128))
    _WORKER.refine(image, CoarseRegion(ellipses=[ellipse], mask=mask))


def _ready() -> bool:
    return _WORKER is not None


def _refine(
    image: np.ndarray,
    coarse: dict[str, Any],
    needs_distance: bool | None,
    object_mask: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """Refine in the worker: the probability (float32 (H, W)), the mask (bool (H, W))
    and the stage's trace; the coarse region comes as its ellipses, mask and analysis
    (the visual prompts and the loop's trace stay with the caller)."""
    assert _WORKER is not None, "the worker initialiser did not run"
    region = _WORKER.refine(
        image, CoarseRegion(**coarse), needs_distance=needs_distance, object_mask=object_mask
    )
    return region.probability, region.mask, dict(region.trace or {})


class RefinerPool:
    """A :class:`~c2fspace.refinement.refiner.Refiner` run in worker processes.

    Args:
        weights: the weights file or shipped name (``None``: the shipped default), as
            :meth:`Refiner.load` takes it.
        threads: torch and BLAS threads per worker (as :class:`Refiner`).
        processes: worker processes (at least 1).

    Use it as the Grounder's fine stage (``RefinerConfig(processes=N)``); it has the
    same :meth:`refine`. The workers start when the pool is made (each loads torch and
    the weights: a few seconds) and stop at :meth:`close`, at exit, or when this
    process dies.
    """

    def __init__(self, weights: str | Path | None = None, threads: int = 1, processes: int = 2):
        import multiprocessing
        import os

        from c2fspace.refinement.refiner import Refiner, resolve_weights

        if isinstance(processes, bool) or not isinstance(processes, int) or processes < 1:
            raise RefinementError(f"processes must be an integer >= 1, got {processes!r}")
        # load here too: a bad weights file fails now, in the caller, with its own message
        local = Refiner.load(weights, threads=threads)
        self.weights = local.weights
        self.spec = local.spec
        self.processes = processes
        # the absolute file: a worker's working directory may differ
        path = resolve_weights(weights).resolve()
        self._executor = ProcessPoolExecutor(
            max_workers=processes,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_start,
            initargs=(str(path), threads, os.getpid()),
        )
        # one task per worker at once, so that every worker starts now, not under load
        for f in [self._executor.submit(_ready) for _ in range(processes)]:
            f.result()

    @property
    def uses_objects(self) -> bool:
        """Whether the weights read the joint object mask's features."""
        from c2fspace.refinement.features import NODE_FEATURES

        return self.spec.model.node_features == NODE_FEATURES

    def prepare(self, image: np.ndarray, object_mask: np.ndarray | None = None) -> None:
        """A no-op: each worker prepares (and caches) the images it refines."""
        return None

    def clear_cache(self) -> None:
        """A no-op here: each worker keeps its own few prepared images."""
        return None

    def refine(
        self,
        image: np.ndarray,
        coarse: CoarseRegion,
        needs_distance: bool | None = None,
        object_mask: np.ndarray | None = None,
    ) -> Region:
        """:meth:`Refiner.refine` in a worker process; the same :class:`Region`."""
        from c2fspace.refinement.refiner import image_for

        image = image_for(coarse, image)  # refused here, not after pickling it to a worker
        sent = {"ellipses": list(coarse.ellipses), "mask": coarse.mask, "analysis": coarse.analysis}
        future = self._executor.submit(_refine, image, sent, needs_distance, object_mask)
        probability, mask, trace = future.result()
        trace.setdefault("refinement", {})["process_pool"] = self.processes
        return Region(probability=probability, mask=mask, coarse=coarse, trace=trace)

    def close(self) -> None:
        """Stop the workers (waits for running refinements)."""
        self._executor.shutdown(wait=True)

    def __enter__(self) -> RefinerPool:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
