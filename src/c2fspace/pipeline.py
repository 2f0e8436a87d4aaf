"""The end-to-end Grounder: perception -> coarse reasoning -> superpixel refinement.

    from c2fspace import Grounder
    grounder = Grounder.default()                  # offline: symbolic reasoner + shipped weights
    grounder = Grounder.from_vlm(model="o4-mini")  # the paper's setting, any OpenAI-compatible server
    grounder = Grounder.from_config(GrounderConfig(...))   # every setting in one value
    region = grounder.ground(image, "to the left of the red mug", objects=scene.objects)

The builders are thin wrappers over :meth:`Grounder.from_config`; the defaults
live once, in :mod:`c2fspace.config`.

Images are uint8 (H, W, 3) RGB; every coordinate is a pixel (x, y) of the
original image, origin top-left, y down; masks are bool (H, W) indexed ``[y, x]``.
The stages are imported lazily so that ``import c2fspace`` stays light.
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from c2fspace.config import GrounderConfig, LoopConfig, RefinerConfig, VLMConfig, vlm_config
from c2fspace.core.errors import (
    C2FSpaceError,
    ConfigError,
    MissingDependencyError,
    PerceptionError,
    SceneError,
)
from c2fspace.core.placement import object_footprint, obstacle_mask, place_footprint
from c2fspace.core.region import CoarseRegion, Placement, Region
from c2fspace.core.scene import Scene, SceneObject, load_image
from c2fspace.reasoning.backend import PhraseAnalysis, ReasoningBackend
from c2fspace.reasoning.loop import CoarseReasoner, CoarseStage, coarse_status

if TYPE_CHECKING:  # pragma: no cover - typing only
    from c2fspace.perception import PerceptionResult
    from c2fspace.reasoning.moved_object import MovedObject

__all__ = [
    "Grounder",
    "Perception",
    "reasoning_only_region",
    "region_status",
    "as_image",
    "as_objects",
]

ImageLike = np.ndarray | str | os.PathLike
ObjectsLike = Sequence[SceneObject] | Sequence[np.ndarray] | Mapping[str, np.ndarray] | Scene | None


@runtime_checkable
class Perception(Protocol):
    """The object identifier the grounder runs when ``ground`` gets no objects.

    ``perceive(image, phrases)`` takes uint8 (H, W, 3) RGB and the instruction's
    object phrases (``None``: class-agnostic) and returns a result with ``objects``
    (``SceneObject`` with bool (H, W) masks) and a JSON-safe ``trace``, as
    :class:`c2fspace.perception.GroundedSAM` does.
    """

    def perceive(self, image: np.ndarray, phrases: list[str] | None = None) -> PerceptionResult: ...


@runtime_checkable
class FineStage(Protocol):
    """What the Grounder needs of its fine stage: :class:`c2fspace.refinement.Refiner`,
    or a wrapper around one (the benchmark's lock-serialised refiner).

    ``refine(image, coarse, needs_distance, object_mask)`` takes uint8 (H, W, 3) RGB,
    the coarse region, and the objects' joint bool (H, W) mask, and returns a
    :class:`Region` in the same pixel frame.
    """

    def refine(
        self,
        image: np.ndarray,
        coarse: CoarseRegion,
        needs_distance: bool | None = None,
        object_mask: np.ndarray | None = None,
    ) -> Region: ...


class Grounder:
    """Grounds spatial instructions in top-down table images.

    Args:
        reasoner: the coarse stage (:class:`c2fspace.reasoning.loop.CoarseReasoner`).
        refiner: the fine stage (:class:`c2fspace.refinement.Refiner`); ``None`` returns
            the coarse stage's centre-distance smoothed map (the paper's
            "reasoning only" ablation).
        perception: a :class:`Perception`, run when ``ground`` gets no objects.
            ``None``: build ``c2fspace.perception.GroundedSAM`` on first need.

    Like ``SamPredictor``, a grounder can :meth:`prepare` an image once (the
    refiner's superpixels and graph) and then ground many instructions on it.
    """

    def __init__(
        self,
        reasoner: CoarseStage,
        refiner: FineStage | None = None,
        perception: Perception | None = None,
        estimate_workspace: bool = True,
    ) -> None:
        if not isinstance(reasoner, CoarseStage):
            raise TypeError(
                "reasoner must be a CoarseReasoner (or a CoarseStage with backend and reason), "
                f"got {type(reasoner).__name__}"
            )
        if refiner is not None and not isinstance(refiner, FineStage):
            raise TypeError(
                "refiner must be a Refiner (a FineStage with refine) or None, "
                f"got {type(refiner).__name__}"
            )
        if perception is not None and not isinstance(perception, Perception):
            raise TypeError(
                f"perception must have perceive(image, phrases), got {type(perception).__name__}"
            )
        self.reasoner = reasoner
        self.refiner = refiner
        self.perception = perception
        #: without a workspace, find the table in the picture (core.workspace); the
        #: whole image stays the workspace when the table is not clearly a part of it
        self.estimate_workspace = bool(estimate_workspace)

    # ------------------------------------------------------------------ builders
    @classmethod
    def from_config(
        cls, config: GrounderConfig | None = None, *, perception: Perception | None = None
    ) -> Grounder:
        """The grounder ``config`` describes (default: :class:`GrounderConfig()`, the
        offline symbolic reasoner with the shipped refiner weights)."""
        config = GrounderConfig() if config is None else config
        if not isinstance(config, GrounderConfig):
            raise ConfigError(f"config must be a GrounderConfig, got {type(config).__name__}")
        if config.uses_vlm:
            from c2fspace.reasoning.vlm import VLMBackend

            backend: ReasoningBackend = VLMBackend(config.backend)  # type: ignore[arg-type]
        else:
            from c2fspace.reasoning.symbolic import SymbolicBackend

            backend = SymbolicBackend(config.backend)  # type: ignore[arg-type]
        return cls.from_backend(
            backend, loop=config.loop, refiner=config.refiner, perception=perception
        )

    @classmethod
    def from_backend(
        cls,
        backend: ReasoningBackend,
        *,
        loop: LoopConfig | None = None,
        refiner: RefinerConfig | None = None,
        perception: Perception | None = None,
    ) -> Grounder:
        """A grounder around any ``ReasoningBackend`` with the given loop and refiner settings."""
        refiner = RefinerConfig() if refiner is None else refiner
        fine: Any = None
        if refiner.enabled and refiner.processes:
            from c2fspace.refinement.pool import RefinerPool

            fine = RefinerPool(
                refiner.weights, threads=refiner.threads, processes=refiner.processes
            )
        elif refiner.enabled:
            from c2fspace.refinement import Refiner

            fine = Refiner.load(refiner.weights, threads=refiner.threads)
        return cls(CoarseReasoner(backend, loop), fine, perception=perception)

    @classmethod
    def default(
        cls,
        weights: str | os.PathLike | None = None,
        max_iterations: int = LoopConfig.max_iterations,
        refine: bool = RefinerConfig.enabled,
        use_grid: bool = LoopConfig.use_grid,
        validate: bool = LoopConfig.validate,
    ) -> Grounder:
        """The offline grounder: symbolic reasoner and the shipped refiner weights.

        Args:
            weights: refiner weights file; ``None`` loads the weights shipped in the package.
            max_iterations: propose-validate rounds (the paper uses 2).
            refine: ``False`` skips the fine stage (reasoning only).
            use_grid, validate: the loop's ablation switches.
        """
        return cls.from_config(_config(None, weights, max_iterations, refine, use_grid, validate))

    @classmethod
    def from_vlm(
        cls,
        model: str = VLMConfig.model,
        base_url: str | None = None,
        api_key: str | None = None,
        *,
        weights: str | os.PathLike | None = None,
        max_iterations: int = LoopConfig.max_iterations,
        refine: bool = RefinerConfig.enabled,
        use_grid: bool = LoopConfig.use_grid,
        validate: bool = LoopConfig.validate,
        **vlm_options: Any,
    ) -> Grounder:
        """The paper's grounder: a VLM behind any OpenAI-compatible endpoint.

        Args:
            model: model name (o4-mini is the paper's).
            base_url, api_key: the endpoint; ``None`` falls back to ``OPENAI_BASE_URL``
                and ``OPENAI_API_KEY`` as the openai SDK reads them.
            weights, max_iterations, refine, use_grid, validate: as in :meth:`default`.
            **vlm_options: further ``VLMConfig`` fields (``cache_dir``, ``replay_only``,
                ``repeat``, ``coordinate_frame``, ...); an unknown one is a ``ConfigError``.
        """
        backend = vlm_config(model=model, base_url=base_url, api_key=api_key, **vlm_options)
        return cls.from_config(
            _config(backend, weights, max_iterations, refine, use_grid, validate)
        )

    # ------------------------------------------------------------------ use
    def prepare(self, image: ImageLike) -> None:
        """Cache what depends on the image only (the refiner's superpixels and graph).

        Args:
            image: uint8 (H, W, 3) RGB, or a path to an image file.
        """
        img = as_image(image)
        if self.refiner is not None:
            self.refiner.prepare(img)

    def ground(
        self,
        image: ImageLike | Scene,
        instruction: str,
        objects: ObjectsLike = None,
        *,
        workspace: np.ndarray | None = None,
        footprint: np.ndarray | None = None,
    ) -> Region:
        """Ground ``instruction`` in ``image``.

        Args:
            image: uint8 (H, W, 3) RGB, a path to an image, or a :class:`Scene`
                (whose objects and workspace are used when not given here).
            instruction: the spatial instruction.
            objects: the objects on the table (bool (H, W) masks, labels optional),
                or a :class:`Scene`. ``None`` runs perception (Grounded-SAM, labelled
                with the instruction's object phrases).
            workspace: bool (H, W), the table or reachable area; the region and the
                placement never leave it. ``None``: the scene's, else the table found
                in the picture (:func:`~c2fspace.core.workspace.estimate_table`, when
                ``estimate_workspace`` and the table is clearly a part of the picture),
                else the whole image. The trace's ``workspace`` says which.
            footprint: bool (h, w) footprint of the object to place (any position; only
                its shape matters). ``None``: the moved object's mask, when the
                instruction names an object in the scene.

        Returns:
            :class:`Region` with ``probability`` float32 (H, W) and ``mask`` bool (H, W)
            (both zero outside the workspace), ``coarse`` the coarse region,
            ``placement`` the footprint-aware point and yaw (when there is a footprint),
            ``trace`` merging the stages and their timings (seconds), and ``status`` /
            ``warnings`` (:func:`region_status`: ``validated`` only when the loop's last
            proposal passed both validators; ``unvalidated``, ``ambiguous`` or ``empty``
            otherwise, each with a one-line reason).

        Raises:
            ContradictionError: the instruction's clauses cannot hold together (the
                symbolic reasoner; the message names the clauses).
        """
        if not isinstance(instruction, str) or not instruction.strip():
            raise SceneError("the instruction must be a non-empty string")
        timings: dict[str, float] = {}
        t_all = time.perf_counter()
        scene_id: str | None = None
        meta: dict[str, Any] = {}
        if isinstance(image, Scene):
            scene_id, meta = image.id, dict(image.meta)
            if workspace is None:
                workspace = image.workspace
            if objects is None:
                objects = image
            image = image.image
        img = as_image(image)
        trace: dict[str, Any] = {"instruction": instruction, "image_shape": list(img.shape[:2])}

        analysis = None
        if objects is None:
            t0 = time.perf_counter()
            obj_list, perception_trace, analysis = self._perceive(img, instruction)
            timings["perception"] = time.perf_counter() - t0
            trace["perception"] = perception_trace
        else:
            obj_list = as_objects(objects, img.shape[:2])
        scene = Scene(image=img, objects=obj_list, id=scene_id, meta=meta, workspace=workspace)
        source = "given" if workspace is not None else "whole image"
        if workspace is None and self.estimate_workspace:
            from c2fspace.core.workspace import estimate_table

            table = estimate_table(img, scene.object_mask())
            if table is not None:
                scene = dataclasses.replace(scene, workspace=table)
                source = "estimated table"
        trace["workspace"] = {
            "source": source,
            "share": None if scene.workspace is None else round(float(scene.workspace.mean()), 4),
        }
        moved = _moved_object(instruction, scene)
        trace["moved_object"] = moved.to_dict() if moved is not None else None

        backend = self.reasoner.backend
        usage_before = _usage(backend)
        t0 = time.perf_counter()
        coarse = self.reasoner.reason(scene, instruction, analysis)
        timings["coarse"] = time.perf_counter() - t0
        trace["analysis"] = coarse.analysis.to_dict()
        trace["coarse"] = coarse.trace
        trace["ellipses"] = [{k: float(v) for k, v in e.to_dict().items()} for e in coarse.ellipses]

        t0 = time.perf_counter()
        if self.refiner is None:
            region = reasoning_only_region(coarse)
            trace["fine"] = {"refined": False}
        else:
            # the refiner keeps prepared images (superpixels, graph) cached by content
            region = self.refiner.refine(
                img,
                coarse,
                needs_distance=coarse.analysis.needs_distance,
                object_mask=scene.obstacle_mask(),
            )
            trace["fine"] = {"refined": True, **dict(region.trace or {})}
        timings["fine"] = time.perf_counter() - t0
        probability, mask = region.probability, region.mask
        if scene.workspace is not None:  # regions never leave the workspace
            probability = np.where(scene.workspace, probability, 0.0).astype(np.float32)
            mask = mask & scene.workspace
        placement = None
        if footprint is None and moved is not None:
            footprint = object_footprint(moved.object)
        if footprint is not None:
            t0 = time.perf_counter()
            placement = _placement(scene, probability, mask, footprint, moved, coarse.support)
            timings["placement"] = time.perf_counter() - t0
            trace["placement"] = placement.to_dict() if placement is not None else None
        timings["total"] = time.perf_counter() - t_all
        trace["timings"] = timings
        trace["usage"] = _usage_delta(usage_before, _usage(backend))
        status, warnings = region_status(coarse, mask)
        if "skipped" in trace.get("perception", {}):
            warnings = (*warnings, trace["perception"]["note"])
        trace["status"], trace["warnings"] = status, list(warnings)
        return Region(
            probability=probability,
            mask=mask,
            coarse=coarse,
            trace=trace,
            status=status,
            warnings=tuple(warnings),
            placement=placement,
        )

    def ground_many(
        self,
        image: ImageLike | Scene,
        instructions: Sequence[str],
        objects: ObjectsLike = None,
        max_workers: int = 1,
        *,
        workspace: np.ndarray | None = None,
        footprint: np.ndarray | None = None,
    ) -> list[Region]:
        """Ground several instructions in one image, preparing the image once.

        The refiner's superpixels, graph, positional encodings and image features,
        and the joint object mask's features, are computed once for the image; each
        instruction then runs only its coarse loop and the instruction-dependent
        part of the fine stage.

        Args:
            image, objects: as in :meth:`ground`. With ``objects`` None and no
                :class:`Scene`, perception runs per instruction (its phrases differ).
            instructions: the spatial instructions.
            max_workers: instructions grounded at once in worker threads (> 1 pays
                off when the coarse stage waits on a VLM).
            workspace, footprint: as in :meth:`ground`, the same for every instruction.

        Returns:
            One :class:`Region` per instruction, in order.
        """
        if isinstance(instructions, str | bytes):
            raise SceneError(
                "instructions must be a list of strings; for one instruction call ground()"
            )
        instructions = list(instructions)
        if not instructions:
            return []
        if max_workers < 1:
            raise SceneError(f"max_workers must be at least 1, got {max_workers}")
        img = image.image if isinstance(image, Scene) else as_image(image)
        if isinstance(image, Scene) and objects is None:
            objects = image
        if self.refiner is not None:
            mask = None
            if objects is not None:
                obj_list = as_objects(objects, img.shape[:2])
                mask = Scene(image=img, objects=obj_list).object_mask()
            self.refiner.prepare(img, mask)
        source = image if isinstance(image, Scene) else img

        def one(instruction: str) -> Region:
            return self.ground(
                source, instruction, objects, workspace=workspace, footprint=footprint
            )

        if max_workers == 1 or len(instructions) == 1:
            return [one(i) for i in instructions]
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(min(max_workers, len(instructions))) as pool:
            return list(pool.map(one, instructions))

    # ------------------------------------------------------------------ perception
    def _perceive(
        self, img: np.ndarray, instruction: str
    ) -> tuple[list[SceneObject], dict[str, Any], Any]:
        """Find the objects with Grounded-SAM in labelled mode, prompted with the
        instruction's object phrases (class-agnostic when there are none).

        Returns the objects, the perception trace and the backend's analysis when it
        could be made without the objects (passed on to the loop so the instruction
        is analysed once), else ``None``.
        """
        backend = self.reasoner.backend
        try:
            asked = backend.object_phrases(img, instruction) if backend else PhraseAnalysis()
        except C2FSpaceError:  # the loop reports the instruction's problem
            asked = PhraseAnalysis()
        phrases = list(asked.phrases)
        built_here = self.perception is None
        try:
            if built_here:
                self.perception = _default_perception()
            detector = self.perception
            result = detector.perceive(img, phrases or None)
        except (PerceptionError, MissingDependencyError) as exc:
            if asked.objectless:
                # "in the top left corner of the table": the table is the whole image
                # (or the workspace), no object is needed to ground it
                lines = str(exc).strip().splitlines()
                reason = lines[0] if lines else type(exc).__name__
                note = (
                    "perception is not available, and the instruction names no object: "
                    "grounded without objects (nothing on the table is avoided)"
                )
                trace = {
                    "detector": type(self.perception).__name__ if self.perception else None,
                    "phrases": phrases,
                    "objects": [],
                    "skipped": reason[:300],
                    "note": note,
                }
                return [], trace, asked.analysis
            if not built_here:
                raise
            raise type(exc)(f"{exc}; {_PERCEPTION_HINT}") from exc
        obj_list = as_objects(result.objects, img.shape[:2])
        trace = {
            "detector": type(detector).__name__,
            "phrases": phrases,
            "objects": [o.describe() for o in obj_list],
            "detection": dict(result.trace or {}),
        }
        if not obj_list:
            trace["note"] = "perception found no objects"
        return obj_list, trace, asked.analysis


def _moved_object(instruction: str, scene: Scene) -> MovedObject | None:
    """Identify the object the instruction moves and mark it on ``scene`` (``Scene.moved``),
    so that it is no obstacle for its own placement in any stage."""
    from c2fspace.reasoning.moved_object import identify_moved_object

    try:
        moved = identify_moved_object(instruction, scene)
    except C2FSpaceError:  # the loop reports the instruction's own problems
        return None
    if moved is not None:
        scene.moved = moved.object
    return moved


def _placement(
    scene: Scene,
    probability: np.ndarray,
    mask: np.ndarray,
    footprint: np.ndarray,
    moved: MovedObject | None,
    support: np.ndarray | None = None,
) -> Placement | None:
    """Where the footprint fits in the region (within the workspace), off every object
    but the moved one and those the region stands on, where the refined region and
    the coarse stage's ``support`` (bool (H, W) or None) agree first (see
    core.placement)."""
    region = Region(probability=probability, mask=mask)
    return place_footprint(
        region,
        np.asarray(footprint, dtype=bool),
        obstacles=obstacle_mask(mask, scene.objects, scene.moved),
        workspace=scene.workspace,
        object_id=moved.object.id if moved is not None else None,
        support=support,
    )


def _config(
    backend: Any,
    weights: str | os.PathLike | None,
    max_iterations: int,
    refine: bool,
    use_grid: bool,
    validate: bool,
) -> GrounderConfig:
    """The builders' keyword arguments as one :class:`GrounderConfig`."""
    fields: dict[str, Any] = {
        "loop": LoopConfig(max_iterations=max_iterations, use_grid=use_grid, validate=validate),
        "refiner": RefinerConfig(enabled=refine, weights=weights),
    }
    if backend is not None:
        fields["backend"] = backend
    return GrounderConfig(**fields)


_PERCEPTION_HINT = (
    "object masks are needed: pass objects=... (Python) or --objects SCENE.json "
    "(a scene file in the benchmark format: <id>.json with <id>.objects.png beside it), "
    "or install Grounded-SAM with: pip install 'c2fspace[perception]'"
)


def _default_perception() -> Perception:
    try:
        from c2fspace.perception import GroundedSAM
    except ImportError as exc:
        raise MissingDependencyError(f"{_PERCEPTION_HINT} ({exc})") from None
    return GroundedSAM()


def region_status(coarse: CoarseRegion, mask: np.ndarray) -> tuple[str, list[str]]:
    """A grounded region's :attr:`Region.status` and warnings.

    ``empty`` when the final bool (H, W) ``mask`` has no pixel; otherwise what the
    coarse loop's trace says (:func:`c2fspace.reasoning.loop.coarse_status`:
    ``validated``, ``ambiguous`` or ``unvalidated``, with one warning line per reason).
    """
    status, warnings = coarse_status(coarse.trace or {})
    if not np.asarray(mask).any():
        coarse_px = int(np.asarray(coarse.mask).sum())
        warnings = [
            f"the region has no pixel (the coarse region had {coarse_px} px); "
            "nothing in the image was grounded",
            *warnings,
        ]
        status = "empty"
    return status, warnings


def reasoning_only_region(coarse: CoarseRegion) -> Region:
    """The coarse stage alone: the centre-distance smoothed map and the ellipse mask."""
    prob = np.clip(coarse.smoothed(), 0.0, 1.0).astype(np.float32)
    return Region(probability=prob, mask=coarse.mask.copy(), coarse=coarse, trace={})


def as_image(image: ImageLike) -> np.ndarray:
    """Return ``image`` as uint8 (H, W, 3) RGB; a path is read from disk."""
    if isinstance(image, str | os.PathLike):
        return load_image(image)
    if not isinstance(image, np.ndarray):
        raise SceneError(f"image must be an array or a path, got {type(image).__name__}")
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise SceneError(
            f"image must be uint8 RGB of shape (H, W, 3), got {image.dtype} {image.shape}"
        )
    return image


def as_objects(objects: Any, shape: tuple[int, int]) -> list[SceneObject]:
    """Normalise the objects a caller gives into a list of :class:`SceneObject`.

    Accepted: a :class:`Scene`; a sequence of SceneObject, of (H, W) masks (bool, or
    numbers where > 0 is the object) or of dicts ``{"mask": ..., "label": ...,
    "id": ..., <attributes such as "color">}``; or a mapping ``{label: mask}``.
    Objects without an id are numbered 1, 2, ... in order. Every mask must be
    ``shape`` (H, W).
    """
    if isinstance(objects, Scene):
        objects = objects.objects
    if isinstance(objects, Mapping):
        objects = [{"label": str(label), "mask": mask} for label, mask in objects.items()]
    if isinstance(objects, str | bytes | np.ndarray):
        raise SceneError(
            f"objects must be a list of masks or SceneObjects, or a {{label: mask}} mapping, "
            f"got a {type(objects).__name__}"
        )
    out: list[SceneObject] = []
    for i, obj in enumerate(objects or []):
        if isinstance(obj, Mapping):
            obj = _object_from_dict(obj, i)
        elif isinstance(obj, np.ndarray):
            obj = SceneObject(mask=obj, id=i + 1)
        if not isinstance(obj, SceneObject):
            raise SceneError(
                f"objects[{i}] is a {type(obj).__name__}, not a SceneObject, a mask or a "
                'dict with a "mask"'
            )
        if obj.mask.shape != tuple(shape):
            raise SceneError(
                f"object {obj.describe()} has mask shape {obj.mask.shape}, expected {tuple(shape)}"
            )
        out.append(obj)
    return out


def _object_from_dict(entry: Mapping[str, Any], i: int) -> SceneObject:
    """``{"mask": (H, W), "label": str, "id": int, **attributes}`` as a SceneObject."""
    if "mask" not in entry:
        raise SceneError(f'objects[{i}] is a dict without a "mask" (keys: {", ".join(entry)})')
    mask = np.asarray(entry["mask"])
    if mask.ndim != 2 or not (mask.dtype == bool or np.issubdtype(mask.dtype, np.number)):
        raise SceneError(f"objects[{i}]: the mask must be a 2-D (H, W) array, got {mask.shape}")
    label = entry.get("label")
    if label is not None and not isinstance(label, str):
        raise SceneError(f"objects[{i}]: the label must be a string, got {label!r}")
    oid = entry.get("id", i + 1)
    if not isinstance(oid, int) or isinstance(oid, bool) or oid < 1:
        raise SceneError(f"objects[{i}]: the id must be a positive integer, got {oid!r}")
    attrs = {k: v for k, v in entry.items() if k not in ("mask", "label", "id")}
    return SceneObject(mask=mask > 0, label=label, attributes=attrs, id=oid)


def _usage_delta(before: dict[str, Any], after: dict[str, Any]) -> dict[str, Any]:
    """What one instruction cost: the numeric usage counters' growth (calls, tokens)."""
    out: dict[str, Any] = {}
    for key, value in after.items():
        if isinstance(value, int | float) and not isinstance(value, bool):
            out[key] = value - (before.get(key) or 0)  # None: not reported by server
    return out


def _usage(backend: ReasoningBackend | None) -> dict[str, Any]:
    if backend is None:
        return {}
    try:
        return dict(backend.usage())
    except Exception:  # noqa: BLE001 - usage is informative only
        return {}
