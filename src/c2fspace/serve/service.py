"""The grounding service: one Grounder, a bounded pool, images prepared once by content.

``GroundingService.ground(request)`` runs in a worker thread; the app awaits it
with the per-request time limit. Answers follow ``serve.models.GroundResponse``.
Frames: pixels ``(x, y)``, origin top-left, y down; masks bool (H, W) ``[y, x]``.
"""

from __future__ import annotations

import asyncio
import hashlib
import math
import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from c2fspace.core.errors import C2FSpaceError, MissingDependencyError
from c2fspace.serve.codec import encode_mask, encode_png, encode_probability
from c2fspace.serve.inputs import DecodedInputs, ImageCache, decode_inputs
from c2fspace.serve.settings import ServeSettings

__all__ = ["GroundingService", "ServerBusy", "RequestTimeout", "NeedObjects", "build_grounder"]

T = TypeVar("T")

NEED_OBJECTS = (
    "no objects were given and perception is not available on this server; send "
    "label_image (+ objects or scene: ids, labels, attributes), or objects with a box "
    "[x0, y0, x1, y1] or a mask each, or install perception: pip install 'c2fspace[perception]'"
)


class ServerBusy(Exception):
    """Every worker is busy and the queue is full (503)."""


class RequestTimeout(Exception):
    """A request ran past the time limit (504)."""


class NeedObjects(MissingDependencyError):
    """No objects and no perception (422)."""


def build_grounder(settings: ServeSettings) -> Any:
    """The Grounder the settings describe (loaded once, shared by every request)."""
    from c2fspace import Grounder

    return Grounder.from_config(settings.grounder)


class GroundingService:
    """Grounds requests with one shared Grounder in at most ``settings.workers`` threads.

    Args:
        settings: the server's settings.
        grounder: a ready Grounder (None: :func:`build_grounder`).
    """

    def __init__(self, settings: ServeSettings, grounder: Any | None = None) -> None:
        self.settings = settings
        self.grounder = grounder if grounder is not None else build_grounder(settings)
        self.images = ImageCache(settings.image_cache)
        self._pool = ThreadPoolExecutor(settings.workers, thread_name_prefix="c2fspace-ground")
        self._slots = threading.BoundedSemaphore(settings.workers + settings.queue)
        self._prepared: OrderedDict[str, float] = OrderedDict()
        self._prepare_lock = threading.Lock()
        self.perception = _perception_available(settings, self.grounder)
        self.weights_sha256 = _weights_sha256(self.grounder)

    def close(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)

    # ------------------------------------------------------------------ pool
    async def run(self, fn: Callable[[], T]) -> T:
        """Run ``fn`` in the pool within the time limit (ServerBusy, RequestTimeout)."""
        if not self._slots.acquire(blocking=False):
            raise ServerBusy(
                f"all {self.settings.workers} workers are busy and {self.settings.queue} "
                "requests wait; retry shortly"
            )
        try:
            future = self._pool.submit(fn)
        except RuntimeError:
            self._slots.release()
            raise ServerBusy("the server is shutting down") from None
        # the slot is freed when the work ends, not when the client stops waiting
        future.add_done_callback(lambda _f: self._slots.release())
        try:
            return await asyncio.wait_for(asyncio.wrap_future(future), self.settings.timeout_s)
        except TimeoutError:
            raise RequestTimeout(
                f"grounding took longer than the server's limit of {self.settings.timeout_s:g} s"
            ) from None

    # ------------------------------------------------------------------ grounding
    def ground(self, req: Any) -> dict[str, Any]:
        """One ``GroundRequest`` → a ``GroundResponse`` dict."""
        t0 = time.perf_counter()
        inputs = decode_inputs(req, self.images, self.settings.max_pixels)
        decode_s = time.perf_counter() - t0
        out = self._ground_one(inputs, req.instruction, req.options, decode_s)
        out["request_id"] = req.request_id
        return out

    def ground_many(self, req: Any) -> dict[str, Any]:
        """One ``GroundManyRequest`` → a ``GroundManyResponse`` dict (decoded, prepared once)."""
        t0 = time.perf_counter()
        inputs = decode_inputs(req, self.images, self.settings.max_pixels)
        decode_s = time.perf_counter() - t0
        results = []
        for k, instruction in enumerate(req.instructions):
            try:
                one = self._ground_one(inputs, instruction, req.options, 0.0 if k else decode_s)
            except C2FSpaceError as exc:  # say which instruction failed
                raise type(exc)(f"instructions[{k}]: {exc}") from exc
            results.append(one)
        return {"request_id": req.request_id, "results": results}

    def _ground_one(
        self, inputs: DecodedInputs, instruction: str, options: Any, decode_s: float
    ) -> dict[str, Any]:
        if inputs.objects is None and not self.perception:
            raise NeedObjects(NEED_OBJECTS)
        t0 = time.perf_counter()
        cache = self._prepare(inputs)
        prepare_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        region = self.grounder.ground(
            inputs.image, instruction, objects=inputs.objects, workspace=inputs.workspace
        )
        ground_s = time.perf_counter() - t0
        probability, mask = region.probability, region.mask
        if inputs.workspace is not None:  # the Grounder keeps to it; the answer checks again
            probability = np.where(inputs.workspace, probability, 0.0).astype(np.float32)
            mask = mask & inputs.workspace
        t0 = time.perf_counter()
        placement = _placement(probability, mask, inputs)
        placement_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        trace = region.trace or {}
        coarse = region.coarse
        out: dict[str, Any] = {
            "instruction": instruction,
            "image_shape": [int(mask.shape[0]), int(mask.shape[1])],
            "image_sha256": inputs.key,
            "status": "empty" if not mask.any() else region.status,
            "warnings": list(region.warnings),
            "validation": _validation(trace),
            "mask": encode_mask(mask),
            "area": int(mask.sum()),
            "probability": encode_probability(probability) if options.probability else None,
            "coarse_mask": encode_mask(coarse.mask) if coarse is not None else encode_mask(mask),
            "ellipses": [
                {k: float(v) for k, v in e.to_dict().items()}
                for e in (coarse.ellipses if coarse is not None else [])
            ],
            "placement": placement,
            "analysis": dict(trace.get("analysis") or {}),
            "usage": _usage(trace),
            "cache": cache,
            "metrics": _metrics(mask, inputs.ground_truth),
            "figure": _figure(inputs, coarse, mask) if options.figure else None,
            "visual_prompts": _prompts(coarse) if options.visual_prompts else None,
            "trace": _jsonable(trace) if options.trace else None,
        }
        timings = {f"grounder_{k}": float(v) for k, v in (trace.get("timings") or {}).items()}
        timings.update(
            decode=decode_s,
            prepare=prepare_s,
            ground=ground_s,
            placement=placement_s,
            encode=time.perf_counter() - t0,
        )
        out["timings"] = timings
        return out

    def _prepare(self, inputs: DecodedInputs) -> str:
        """Superpixels and graph once per image content; ``"hit"`` when already done."""
        with self._prepare_lock:
            if inputs.key in self._prepared:
                self._prepared.move_to_end(inputs.key)
                return "hit"
            # under the lock: two requests for a new frame compute its superpixels once
            self.grounder.prepare(np.asarray(inputs.image))
            self._prepared[inputs.key] = time.time()
            while len(self._prepared) > self.settings.image_cache:
                self._prepared.popitem(last=False)
        return "miss"

    # ------------------------------------------------------------------ info
    def info(self) -> dict[str, Any]:
        from c2fspace import __version__

        s = self.settings
        name = str(self.grounder.reasoner.backend.name)
        refiner = self.grounder.refiner
        weights = _weights_path(refiner)
        if s.grounder.uses_vlm:
            profile = f"vlm ({s.grounder.backend.model}) + refiner"
        else:
            profile = "offline (symbolic + refiner)"
        if refiner is None:
            profile = profile.replace(" + refiner", ", reasoning only")
        return {
            "version": __version__,
            "api": "v1",
            "reasoner": name,
            "profile": profile,
            "refine": refiner is not None,
            "weights": str(weights) if weights is not None else None,
            "weights_sha256": self.weights_sha256,
            "workers": s.workers,
            "limits": s.limits(),
            "perception": self.perception,
            "samples": s.samples,
        }


# ----------------------------------------------------------------------------- helpers


def _validation(trace: dict[str, Any]) -> dict[str, Any]:
    coarse = trace.get("coarse") or {}
    rounds = coarse.get("rounds") or []
    last = rounds[-1] if rounds else {}
    return {
        "passed": bool(coarse.get("passed", False)),
        "iterations": int(coarse.get("iterations", len(rounds))),
        "stopped": coarse.get("stopped"),
        "physical": (last.get("physical") or {}).get("reasoning"),
        "semantic": (last.get("semantic") or {}).get("reasoning"),
        "error": coarse.get("error"),
    }


def _usage(trace: dict[str, Any]) -> dict[str, Any]:
    # the loop's own count for this instruction (safe when requests run concurrently)
    usage = (trace.get("coarse") or {}).get("usage") or trace.get("usage") or {}
    return {k: v for k, v in usage.items() if isinstance(v, int | float | str)}


def _placement(
    probability: np.ndarray, mask: np.ndarray, inputs: DecodedInputs
) -> dict[str, Any] | None:
    """The footprint search of ``sim/placement`` when a footprint is known, else the
    region's most interior point (yaw 0); lifted to the world with depth and camera."""
    if not mask.any():
        return None
    from c2fspace.sim.placement import PlacementPose, lift_to_world, placement_pose

    if inputs.footprint is not None:
        from c2fspace import Region

        region = Region(probability=probability, mask=mask)
        pose = placement_pose(region, inputs.footprint, obstacle_mask=inputs.obstacles)
        method = "footprint"
    else:
        import cv2

        dist = cv2.distanceTransform(np.pad(mask, 1).astype(np.uint8), cv2.DIST_L2, 5)[1:-1, 1:-1]
        y, x = np.unravel_index(int(np.argmax(dist * (0.5 + probability))), mask.shape)
        pose = PlacementPose(float(x), float(y), 0.0, float(probability[y, x]), 1.0)
        method = "interior"
    world = None
    if inputs.depth is not None and inputs.camera is not None:
        world = lift_to_world(pose, inputs.depth, inputs.camera).to_dict()
    inside = pose.inside_fraction
    return {
        "x": pose.x,
        "y": pose.y,
        "yaw": pose.theta,
        "score": pose.score,
        "inside_fraction": inside if math.isfinite(inside) else None,
        "method": method,
        "world": world,
    }


def _metrics(mask: np.ndarray, gt: np.ndarray | None) -> dict[str, float] | None:
    if gt is None:
        return None
    union = int((mask | gt).sum())
    iou = float((mask & gt).sum() / union) if union else 0.0
    return {"iou": iou}


def _figure(inputs: DecodedInputs, coarse: Any, mask: np.ndarray) -> str:
    from c2fspace.core.figure import overlay_regions

    coarse_mask = coarse.mask if coarse is not None else None
    return encode_png(
        overlay_regions(np.asarray(inputs.image), coarse_mask, mask, inputs.ground_truth)
    )


def _prompts(coarse: Any) -> list[dict[str, str]]:
    prompts = coarse.visual_prompts if coarse is not None else {}
    return [{"name": name, "png": encode_png(img)} for name, img in prompts.items()]


def _jsonable(trace: dict[str, Any]) -> dict[str, Any]:
    from c2fspace.core.io import to_jsonable

    return to_jsonable(trace)


def _perception_available(settings: ServeSettings, grounder: Any) -> bool:
    if settings.perception is False:
        return False
    if grounder.perception is not None:
        return True
    import importlib.util

    try:
        return importlib.util.find_spec("transformers") is not None
    except (ImportError, ValueError):
        return False


def _weights_path(refiner: Any) -> Path | None:
    from c2fspace.refinement import Refiner
    from c2fspace.refinement.pool import RefinerPool

    return refiner.weights if isinstance(refiner, Refiner | RefinerPool) else None


def _weights_sha256(grounder: Any) -> str | None:
    path = _weights_path(grounder.refiner)
    if path is None:
        return None
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()
