"""The fine stage: refine a coarse region over the image's superpixels.

``Refiner.load()`` loads the shipped weights; ``prepare(image)`` computes (once
per image) the superpixels, the instruction-independent node features, the
region adjacency graph and its positional encodings; ``refine(image, coarse)``
then only adds the coarse region's features, runs the GPS network and projects
the superpixel probabilities back to pixels, binarised with Otsu's threshold.

Everything per superpixel happens at the *working resolution*
(:meth:`~.superpixels.SuperpixelConfig.working_shape`: the image itself up to a
long side of 640 px, a downscaled copy above it), so a 1920x1440 photo gets the
same ~500-node graph as a 640x480 one and the cost beyond it is a few
full-resolution passes (resize, projection, Otsu): close to linear in pixels.
"""

from __future__ import annotations

import hashlib
import json
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from c2fspace.core.digest import array_digest
from c2fspace.core.errors import C2FSpaceError, RefinementError
from c2fspace.core.masks import otsu_mask, otsu_select
from c2fspace.core.region import CoarseRegion, Region
from c2fspace.refinement.features import (
    BASE_NODE_FEATURES,
    NODE_FEATURES,
    ObjectLayout,
    coarse_features,
    coarse_maps,
    image_features,
    node_features,
    object_features,
    object_layout,
    pseudo_logits,
    reference_features,
)
from c2fspace.refinement.graph import RegionGraph, region_adjacency
from c2fspace.refinement.model import GPSConfig, GPSRefiner, GraphEncoding, combine_logits
from c2fspace.refinement.posenc import laplacian_pe
from c2fspace.refinement.superpixels import (
    SuperpixelConfig,
    SuperpixelIndex,
    grayscale,
    slic_superpixels,
    to_working,
)
from c2fspace.refinement.threads import inference_threads
from c2fspace.refinement.weights_file import check_document, load_state

__all__ = [
    "DEFAULT_WEIGHTS",
    "SHIPPED_WEIGHTS",
    "PreparedImage",
    "resolve_weights",
    "Refiner",
    "RefinerSpec",
    "anchored_selection",
    "centre_map",
    "otsu_mask",
    "prepare_image",
    "save_weights",
]

DEFAULT_WEIGHTS = Path(__file__).parent / "weights" / "default.pt"
#: the weights shipped in the package, by the name ``--weights`` also takes:
#: ``default`` (scikit-image SLIC, the most accurate) and ``fast`` (OpenCV SLIC,
#: 2 iterations: a cold refinement in about half the time for 0.02 less val IoU;
#: docs/model_card.md)
SHIPPED_WEIGHTS = {
    "default": DEFAULT_WEIGHTS,
    "fast": Path(__file__).parent / "weights" / "fast.pt",
}
_CACHE_SIZE = 8
#: share of the coarse centre-distance map in the returned probability map: it
#: only orders pixels within (nearly) equally probable superpixels; the mask is
#: Otsu's threshold of the refined superpixel probabilities alone
CENTRE_WEIGHT = 0.05
#: A refined mask may grow to this many times the coarse region (or one mean
#: superpixel, when the region is smaller). Beyond it the network found nothing to
#: refine toward (a prior smaller than a superpixel gives near-flat probabilities,
#: and their Otsu threshold splits the whole table). The mask is then the
#: superpixels under the coarse region, and the trace says so.
ANCHOR_GROWTH = 10.0


def anchored_selection(
    selected: np.ndarray, index: SuperpixelIndex, coarse: CoarseRegion, radius: np.ndarray
) -> tuple[np.ndarray, bool]:
    """Otsu's superpixels ``selected`` (bool (N,)), or, when they cover more than
    :data:`ANCHOR_GROWTH` times the coarse region (at least one mean superpixel), the
    superpixels under it: ``(selection, replaced)``.

    ``radius`` is the coarse maps' nearest-ellipse radius at the working resolution
    (float32 (h, w), at most 1 inside an ellipse); an ellipse too thin to hold a
    working pixel contributes the superpixel under its centre.
    """
    counts = index.counts
    inside = (radius <= 1.0).ravel()
    limit = ANCHOR_GROWTH * max(float(inside.sum()), float(counts.mean()))
    if float(counts[selected].sum()) <= limit:
        return selected, False
    under = np.bincount(index.flat, weights=inside, minlength=index.n) > 0
    (h, w), (big_h, big_w) = index.shape, coarse.shape
    for e in coarse.ellipses:  # the centre, (X + 0.5) * w / W - 0.5 in working pixels
        x = int(np.clip(round((e.cx + 0.5) * w / big_w - 0.5), 0, w - 1))
        y = int(np.clip(round((e.cy + 0.5) * h / big_h - 0.5), 0, h - 1))
        under[index.labels[y, x]] = True
    return under, True


@dataclass(eq=False)
class PreparedImage:
    """Everything about an image that does not depend on the instruction.

    Attributes:
        shape: (H, W) of the image.
        index: superpixels and their pixel index at the working resolution
            (h, w) (``work_shape``; equal to (H, W) up to a long side of 640 px).
        image_feats: float32 (N, 5), see :func:`~.features.image_features`.
        graph: the region adjacency graph.
        pe: float32 (N, k) Laplacian eigenvector PE.
        seconds: time spent per stage (superpixels, features, graph, positional_encoding).
    """

    shape: tuple[int, int]
    index: SuperpixelIndex
    image_feats: np.ndarray
    graph: RegionGraph
    pe: np.ndarray
    seconds: dict[str, float] = field(default_factory=dict)
    _objects: OrderedDict[str, ObjectLayout] = field(default_factory=OrderedDict, repr=False)
    _encodings: dict[GPSRefiner, GraphEncoding] = field(default_factory=dict, repr=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    @property
    def n(self) -> int:
        return self.index.n

    @property
    def work_shape(self) -> tuple[int, int]:
        """The working resolution (h, w) of the superpixels."""
        return self.index.shape

    def project(self, node_values: np.ndarray) -> np.ndarray:
        """Paint per-superpixel values (N,) on the image's pixels: (H, W), float32 (bool
        values: bool), the nearest working pixel when the working resolution is smaller."""
        import cv2

        values = np.asarray(node_values)
        if values.dtype == bool:
            if self.work_shape == self.shape:
                return self.index.project(values)
            work = self.index.project(values.view(np.uint8))
            big = cv2.resize(work, (self.shape[1], self.shape[0]), interpolation=cv2.INTER_NEAREST)
            return big.view(bool)
        work = self.index.project(values.astype(np.float32, copy=False))
        if self.work_shape == self.shape:
            return work
        return cv2.resize(work, (self.shape[1], self.shape[0]), interpolation=cv2.INTER_NEAREST)

    def pixel_counts(self) -> np.ndarray:
        """Pixels of the (H, W) image per superpixel as :meth:`project` paints them: int64 (N,)."""
        import cv2

        if self.work_shape == self.shape:
            return self.index.counts
        (h, w), (big_h, big_w) = self.work_shape, self.shape
        # the rows and columns cv2's nearest-neighbour resize takes from
        rows = cv2.resize(
            np.arange(h, dtype=np.float32)[:, None], (1, big_h), interpolation=cv2.INTER_NEAREST
        )
        cols = cv2.resize(
            np.arange(w, dtype=np.float32)[None, :], (big_w, 1), interpolation=cv2.INTER_NEAREST
        )
        row_rep = np.bincount(rows.ravel().astype(np.int64), minlength=h)
        col_rep = np.bincount(cols.ravel().astype(np.int64), minlength=w)
        weights = (row_rep[:, None] * col_rep[None, :]).ravel()
        counts = np.bincount(self.index.flat, weights=weights, minlength=self.n)
        return np.rint(counts).astype(np.int64)

    def objects(self, object_mask: np.ndarray | None) -> ObjectLayout | None:
        """The joint object mask's :class:`~.features.ObjectLayout` (its components
        and the (N, 3) object features), cached by the mask's content; ``None`` for no mask.

        ``object_mask`` is bool (H, W) in the image's frame; a working resolution
        below it gets the mask area-averaged to (h, w) and thresholded at half.
        """
        if object_mask is None:
            return None
        mask = np.ascontiguousarray(object_mask, dtype=bool)
        if mask.shape != self.shape:
            raise RefinementError(
                f"object mask shape {mask.shape} differs from the image's {self.shape}"
            )
        key = hashlib.blake2b(memoryview(mask).cast("B"), digest_size=16).hexdigest()
        key += str(mask.shape)
        with self._lock:
            hit = self._objects.get(key)
        if hit is None:
            if self.work_shape != self.shape:
                mask = to_working(mask.astype(np.float32), self.work_shape) >= 0.5
            hit = object_layout(self.index, mask)
            with self._lock:
                self._objects[key] = hit
                while len(self._objects) > _CACHE_SIZE:
                    self._objects.popitem(last=False)
        return hit

    def encoding(self, model: GPSRefiner) -> GraphEncoding:
        """``model``'s :class:`~.model.GraphEncoding` of this image's graph (its PE and
        edge terms, which no instruction changes), computed on first use per model (a
        module hashes by identity; its weights must not change while this image is
        cached, as a Refiner's never do); call inside ``torch.inference_mode()`` with
        the model in eval mode."""
        import torch

        with self._lock:
            hit = self._encodings.get(model)
        if hit is not None:
            return hit
        encoding = model.encode_graph(
            torch.from_numpy(self.pe), torch.from_numpy(self.graph.edge_attr)
        )
        with self._lock:
            self._encodings[model] = encoding
        return encoding

    def object_feats(self, object_mask: np.ndarray | None, smoothed: np.ndarray) -> np.ndarray:
        """Columns 10-19 of the node features, float32 (N, 10): the object features of
        ``object_mask`` (bool (H, W) or ``None``: zeros, flag 0) and the reference
        features of the coarse region whose smoothed map is ``smoothed`` (h, w),
        at the working resolution."""
        layout = self.objects(object_mask)
        base = layout.feats if layout is not None else object_features(self.index, None)
        ref = reference_features(self.index, layout, smoothed)
        return np.concatenate([base, ref], axis=1)


def image_for(coarse: CoarseRegion, image: np.ndarray) -> np.ndarray:
    """``image`` as an array, checked to be (H, W, C) in the coarse region's (H, W) frame."""
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[:2] != coarse.shape:
        raise RefinementError(
            f"image {image.shape} and coarse region {coarse.shape} must share (H, W)"
        )
    return image


def prepare_image(
    image: np.ndarray,
    superpixels: SuperpixelConfig | None = None,
    pe_dim: int = 8,
    threads: int = 1,
) -> PreparedImage:
    """Superpixels, image node features, graph and PE of an RGB uint8 (H, W, 3) image,
    at the working resolution of ``superpixels`` (see :class:`PreparedImage`);
    ``threads`` SLIC row bands at once (the result does not depend on it)."""
    superpixels = superpixels or SuperpixelConfig()
    t0 = time.perf_counter()
    image = np.asarray(image)
    if image.ndim < 2 or min(image.shape[:2]) < 2:
        raise RefinementError(f"image must be (H, W, 3) with H, W >= 2, got {image.shape}")
    shape = (int(image.shape[0]), int(image.shape[1]))
    gray = grayscale(to_working(image, superpixels.working_shape(shape)))
    labels = slic_superpixels(gray, superpixels, threads)
    index = SuperpixelIndex.from_labels(labels)
    t1 = time.perf_counter()
    feats = image_features(index, gray)
    t2 = time.perf_counter()
    graph = region_adjacency(labels, gray, feats[:, 0])
    t3 = time.perf_counter()
    pe = laplacian_pe(graph.edge_index, graph.n, k=pe_dim)
    t4 = time.perf_counter()
    seconds = {
        "superpixels": t1 - t0,
        "features": t2 - t1,
        "graph": t3 - t2,
        "positional_encoding": t4 - t3,
    }
    return PreparedImage(shape, index, feats, graph, pe, seconds)


def centre_map(
    prepared: PreparedImage, coarse: CoarseRegion, work: np.ndarray | None = None
) -> np.ndarray:
    """The coarse region's centre-distance smoothed map at the image's (H, W), float32:
    ``coarse.smoothed()`` itself, or above the working resolution its working-pixel
    samples upsampled bilinearly (the full-resolution map costs ~10x more).
    ``work`` is that map at the working resolution when already computed
    (:func:`~.features.coarse_maps`; equal to ``coarse.smoothed()`` bit for bit
    when the resolutions agree)."""
    import cv2

    if work is None:
        work, _ = coarse_maps(coarse, shape=prepared.work_shape)
    if prepared.work_shape == prepared.shape:
        return work
    h, w = prepared.shape
    return cv2.resize(work, (w, h), interpolation=cv2.INTER_LINEAR)


@dataclass(frozen=True)
class RefinerSpec:
    """What a weights file records besides the tensors.

    Attributes:
        model: the GPS hyper-parameters.
        superpixels: the SLIC settings the model was trained with.
        alpha: mixing weight of the pseudo-logits, chosen on validation IoU.
        meta: training record (data, seed, command, figures).
    """

    model: GPSConfig = field(default_factory=GPSConfig)
    superpixels: SuperpixelConfig = field(default_factory=SuperpixelConfig)
    alpha: float = 0.1
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not 0.0 <= self.alpha <= 1.0:
            raise RefinementError(f"alpha must lie in [0, 1], got {self.alpha}")

    def to_dict(self) -> dict[str, Any]:
        return {
            "model": self.model.to_dict(),
            "superpixels": self.superpixels.to_dict(),
            "alpha": self.alpha,
            "meta": self.meta,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RefinerSpec:
        try:
            return cls(
                model=GPSConfig(**d["model"]),
                superpixels=SuperpixelConfig.from_dict(d["superpixels"]),
                alpha=float(d["alpha"]),
                meta=dict(d.get("meta", {})),
            )
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise RefinementError(f"weights file has a malformed spec: {exc}") from exc
        except C2FSpaceError as exc:
            raise RefinementError(f"weights file has an invalid spec: {exc}") from exc


def resolve_weights(weights: Path | str | None) -> Path:
    """The weights file ``weights`` names: ``None`` is the shipped default, a name of
    :data:`SHIPPED_WEIGHTS` (``"default"``, ``"fast"``) a shipped file unless a file
    of that name exists in the working directory, anything else a path."""
    if weights is None:
        return DEFAULT_WEIGHTS
    path = Path(weights)
    if str(weights) in SHIPPED_WEIGHTS and not path.is_file():
        return SHIPPED_WEIGHTS[str(weights)]
    return path


def save_weights(path: Path, model: GPSRefiner, spec: RefinerSpec) -> None:
    """Write ``path`` (state dict + spec) and ``path.with_suffix('.json')`` (the spec, readable)."""
    import torch

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    state = {k: v.detach().clone() for k, v in model.state_dict().items()}
    tmp = path.with_suffix(path.suffix + ".tmp")
    torch.save(
        {"format": "c2fspace-refiner", "version": 1, "spec": spec.to_dict(), "state": state}, tmp
    )
    tmp.replace(path)
    path.with_suffix(".json").write_text(
        json.dumps(spec.to_dict(), indent=2, sort_keys=True) + "\n", encoding="utf-8"
    )


class Refiner:
    """Superpixel space refinement with a trained GPS residual model.

    Build it with :meth:`load`; call :meth:`prepare` once per image (optional:
    :meth:`refine` prepares on demand and keeps the last few images cached).
    """

    def __init__(
        self,
        model: GPSRefiner,
        spec: RefinerSpec,
        weights: Path | None = None,
        threads: int = 1,
        centre_weight: float = CENTRE_WEIGHT,
    ) -> None:
        import torch

        if threads < 1:
            raise RefinementError(f"threads must be at least 1, got {threads}")
        # threads: torch intra-op, BLAS and SLIC-band threads while preparing and refining
        if not 0.0 <= centre_weight < 1.0:
            raise RefinementError(f"centre_weight must lie in [0, 1), got {centre_weight}")
        self.threads = threads
        self.centre_weight = centre_weight
        if spec.model.node_features not in (BASE_NODE_FEATURES, NODE_FEATURES):
            raise RefinementError(
                f"weights expect {spec.model.node_features} node features; this version "
                f"reads {BASE_NODE_FEATURES} (without object features) or {NODE_FEATURES}"
            )
        self.model = model.eval()
        self.spec = spec
        self.weights = weights
        self._cache: OrderedDict[str, PreparedImage] = OrderedDict()
        self._pending: dict[str, threading.Event] = {}
        self._lock = threading.Lock()
        self._torch = torch

    # ------------------------------------------------------------------ loading
    @classmethod
    def load(cls, weights: Path | str | None = None, **kwargs: Any) -> Refiner:
        """Load a weights file written by ``c2fspace refiner train``, or shipped weights by
        name (:func:`resolve_weights`: None or ``"default"``, ``"fast"``).

        ``kwargs`` go to the constructor (``threads``: torch, BLAS and SLIC-band threads of
        the inference, default 1; ``centre_weight``).
        """
        import torch

        path = resolve_weights(weights)
        if not path.is_file():
            shipped = path in SHIPPED_WEIGHTS.values()
            hint = (
                "the package's shipped weights are missing; reinstall c2fspace or pass --weights"
                if shipped
                else "train one with `c2fspace refiner train --data DIR --out PATH`, or name "
                f"shipped weights: {', '.join(SHIPPED_WEIGHTS)}"
            )
            raise RefinementError(f"refiner weights not found: {path}; {hint}")
        try:
            doc = torch.load(path, map_location="cpu", weights_only=True)
        except Exception as exc:  # torch raises a zoo of types for corrupt files
            lines = str(exc).strip().splitlines() or [type(exc).__name__]
            reason = lines[0]
            if reason.startswith("Weights only load failed"):  # torch's many-line essay
                reason = "not a weights file of plain tensors and numbers"
            raise RefinementError(
                f"cannot read refiner weights {path}: {reason}; write one with "
                "`c2fspace refiner train`"
            ) from exc
        spec_doc, state = check_document(doc, path)
        spec = RefinerSpec.from_dict(spec_doc)
        model = GPSRefiner(spec.model)
        load_state(model, state, path)
        return cls(model, spec, path, **kwargs)

    @property
    def uses_objects(self) -> bool:
        """Whether the weights read the joint object mask's features (columns 10-19)."""
        return self.spec.model.node_features == NODE_FEATURES

    # ------------------------------------------------------------------ stages
    def prepare(self, image: np.ndarray, object_mask: np.ndarray | None = None) -> PreparedImage:
        """Superpixels, graph and PE of an RGB uint8 (H, W, 3) image, cached by content.

        ``object_mask`` (bool (H, W), the objects' joint mask) also caches its
        node features when the weights use them.
        """
        key = array_digest(image)  # shape, dtype and bytes; cheap again for the same array
        image = np.ascontiguousarray(image)
        # thread-safe: worker threads grounding instructions on one image wait for
        # the first one's superpixels instead of computing their own
        while True:
            with self._lock:
                hit = self._cache.get(key)
                if hit is not None:
                    self._cache.move_to_end(key)
                    break
                pending = self._pending.get(key)
                if pending is None:
                    self._pending[key] = threading.Event()
            if pending is None:
                hit = self._prepare_new(key, image)
                break
            pending.wait()
        prepared = hit
        if object_mask is not None and self.uses_objects:
            prepared.objects(object_mask)
        return prepared

    def _prepare_new(self, key: str, image: np.ndarray) -> PreparedImage:
        try:
            with inference_threads(self.threads):
                prepared = prepare_image(
                    image, self.spec.superpixels, self.spec.model.pe_dim, self.threads
                )
            with self._lock:
                self._cache[key] = prepared
                while len(self._cache) > _CACHE_SIZE:
                    self._cache.popitem(last=False)
            return prepared
        finally:
            with self._lock:
                self._pending.pop(key).set()

    def clear_cache(self) -> None:
        """Forget the prepared images (the next refinement of each is cold)."""
        with self._lock:
            self._cache.clear()

    def model_inputs(
        self,
        prepared: PreparedImage,
        coarse: CoarseRegion,
        needs_distance: bool,
        object_mask: np.ndarray | None = None,
        maps: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Node features float32 (N, F) in the weights' layout and pseudo-logits float32 (N,).

        ``coarse`` and ``object_mask`` are in the image's (H, W) frame; the features
        are computed at the working resolution. ``maps``: the coarse region's
        :func:`~.features.coarse_maps` at the working resolution, when already made.
        """
        if coarse.shape != prepared.shape:
            raise RefinementError(
                f"coarse region {coarse.shape} and prepared image {prepared.shape} "
                "must share (H, W)"
            )
        smoothed, radius = maps or coarse_maps(coarse, shape=prepared.work_shape)
        cfeats = coarse_features(prepared.index, smoothed, radius)
        ofeats = prepared.object_feats(object_mask, smoothed) if self.uses_objects else None
        x = node_features(prepared.image_feats, cfeats, needs_distance, ofeats)
        return x, pseudo_logits(cfeats[:, 0])

    def superpixel_logits(
        self,
        prepared: PreparedImage,
        coarse: CoarseRegion,
        needs_distance: bool,
        object_mask: np.ndarray | None = None,
        maps: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> tuple[np.ndarray, np.ndarray, dict[str, float]]:
        """Refined logits (the alpha-mix of the network's residual and the pseudo-logits)
        and pseudo-logits per superpixel, float32 (N,) each, and stage seconds
        (``maps`` as in :meth:`model_inputs`)."""
        torch = self._torch
        t0 = time.perf_counter()
        x, pseudo = self.model_inputs(prepared, coarse, needs_distance, object_mask, maps)
        t1 = time.perf_counter()
        with inference_threads(self.threads):
            with torch.inference_mode():
                res = self.model(
                    torch.from_numpy(x),
                    torch.from_numpy(prepared.pe),
                    torch.from_numpy(prepared.graph.edge_index),
                    torch.from_numpy(prepared.graph.edge_attr),
                    None,
                    encoding=prepared.encoding(self.model),
                )
                logits = combine_logits(torch.from_numpy(pseudo), res, self.spec.alpha)
        t2 = time.perf_counter()
        return logits.numpy().astype(np.float32), pseudo, {"features": t1 - t0, "network": t2 - t1}

    def refine(
        self,
        image: np.ndarray,
        coarse: CoarseRegion,
        needs_distance: bool | None = None,
        object_mask: np.ndarray | None = None,
    ) -> Region:
        """Refine ``coarse`` over ``image`` (RGB uint8 (H, W, 3), the coarse region's frame).

        ``needs_distance`` defaults to the coarse region's instruction analysis.
        ``object_mask`` is the objects' joint bool (H, W) mask (``Scene.object_mask()``);
        weights trained with object features fall back to zeros and a 0 flag
        without it (out of their training distribution: pass it), older weights ignore it.
        Returns a :class:`Region` with the refined probability map float32 (H, W),
        its Otsu mask, the coarse region and a trace of the stage.
        """
        image = image_for(coarse, image)
        if needs_distance is None:
            needs_distance = bool(coarse.analysis.needs_distance)
        t0 = time.perf_counter()
        if object_mask is not None and np.shape(object_mask) != coarse.shape:
            raise RefinementError(
                f"object mask {np.shape(object_mask)} and coarse region {coarse.shape} "
                "must share (H, W)"
            )
        prepared = self.prepare(image)
        t1 = time.perf_counter()
        maps = coarse_maps(coarse, shape=prepared.work_shape)  # for the features and the centre
        logits, _, seconds = self.superpixel_logits(
            prepared, coarse, needs_distance, object_mask, maps
        )
        t2 = time.perf_counter()
        node_prob = (1.0 / (1.0 + np.exp(-logits.astype(np.float64)))).astype(np.float32)
        probability = prepared.project(node_prob)
        # Otsu over the superpixels weighted by their pixels at full resolution: the
        # threshold otsu_mask(probability) finds, without a histogram of every pixel
        selected = np.asarray(otsu_select(node_prob, prepared.pixel_counts()), bool)
        selected, anchored = anchored_selection(selected, prepared.index, coarse, maps[1])
        mask = prepared.project(selected)
        if self.centre_weight > 0:
            # constant inside a superpixel, the map would place its maximum (the
            # placement point) anywhere in the best superpixels; a small share of
            # the coarse centre-distance map moves it toward the proposal's centre
            w = np.float32(self.centre_weight)
            factor = centre_map(prepared, coarse, maps[0]) * w  # a new array
            factor += 1 - w
            probability *= factor  # painted above: this call's own array
        t3 = time.perf_counter()
        trace = {
            "refinement": {
                "weights": str(self.weights) if self.weights else None,
                "alpha": self.spec.alpha,
                "centre_weight": self.centre_weight,
                "n_superpixels": prepared.n,
                "n_edges": prepared.graph.num_edges,
                "needs_distance": needs_distance,
                "object_mask": object_mask is not None and self.uses_objects,
                "mask": "coarse superpixels" if anchored else "otsu",
                "seconds": {
                    "prepare": t1 - t0,
                    "coarse_features": t2 - t1 - seconds["network"],
                    "network": seconds["network"],
                    "projection": t3 - t2,
                    "total": t3 - t0,
                },
            }
        }
        return Region(probability=probability, mask=mask, coarse=coarse, trace=trace)
