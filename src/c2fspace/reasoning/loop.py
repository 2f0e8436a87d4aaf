"""The grid-guided propose–validate loop (the paper's coarse stage), independent of the backend.

0. Analyse the instruction once (single or multi-hop, distance reasoning, phrases).
1. Propose: the backend sees the image with the grid (round 0), and from round 1
   the image with the latest region in red and the grid on top, plus the
   validators' feedback; it answers ellipses whose union is the region.
2. Physical validator: asked only when the region intersects the joint object mask
   (is that overlap allowed?); otherwise it passes with ``queried=False``.
3. Semantic validator: each segment of the instruction against the red region.
   Neither needs the other's answer: a backend that waits on a model
   (``parallel_validators``) gets both at once (:mod:`.validators`), and the
   round's trace records when each was asked (``validator_seconds``).
4. Stop when both pass or after ``max_iterations`` rounds; return the last proposal.
   The trace's ``status`` / ``warnings`` (:func:`coarse_status`) say whether it was
   validated, and if not, which validator failed and why (or that validation was off,
   or that a model error stopped it); ``ambiguous`` lists the references the backend
   found ambiguous (its ``describe()["ambiguous"]``).
   When a model keeps failing (:class:`VLMResponseError` after its re-asks) once a
   proposal exists, the loop stops there and returns it, with ``stopped="error"``
   and the message in the trace; a failure before any proposal, and a replay
   cache miss, propagate.

The returned :class:`~c2fspace.core.region.CoarseRegion` carries a JSON-safe ``trace``
(every round's visual prompts by name and hash, proposals, verdicts, the backend's
exchanges when it keeps them, calls, tokens, seconds). The images themselves
are not JSON: the region keeps them in its ``visual_prompts`` field
(``dict[str, uint8 (H', W', 3)]``, names as in the trace), which
:func:`save_visual_prompts` writes as PNG files.

An analysis made before the objects were known (the pipeline's
:meth:`~c2fspace.reasoning.backend.ReasoningBackend.object_phrases`, when it returns
one) can be passed to :meth:`CoarseReasoner.reason` so the instruction is analysed once.
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from c2fspace.core.errors import CacheMissError, ReasoningError, VLMResponseError
from c2fspace.core.geometry import Ellipse, rasterise_ellipses
from c2fspace.core.region import CoarseRegion, InstructionAnalysis
from c2fspace.core.scene import Scene
from c2fspace.reasoning.backend import ProposalRequest, ReasoningBackend, ValidationRequest, Verdict
from c2fspace.reasoning.prompt_drawing import PromptDrawing, PromptPictures
from c2fspace.reasoning.validators import ask_validators
from c2fspace.reasoning.visual_prompt import grid_layout

__all__ = [
    "LoopConfig",
    "CoarseReasoner",
    "LoopResult",
    "save_visual_prompts",
    "exchange_usage",
    "coarse_status",
]

_NO_OVERLAP = "the region touches no object"


@dataclass(frozen=True)
class LoopConfig:
    """The loop's settings.

    Attributes:
        max_iterations: propose–validate rounds at most (the paper's K = 2).
        use_grid: draw the grid on the visual prompts (False: the no-grid ablation).
        validate: run the validators (False: one proposal round, no validators).
    """

    max_iterations: int = 2
    use_grid: bool = True
    validate: bool = True

    def __post_init__(self) -> None:
        if isinstance(self.max_iterations, bool) or not isinstance(self.max_iterations, int):
            raise ReasoningError(f"max_iterations must be an integer, got {self.max_iterations!r}")
        if self.max_iterations < 1:
            raise ReasoningError(f"max_iterations must be at least 1, got {self.max_iterations}")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@runtime_checkable
class CoarseStage(Protocol):
    """What the Grounder needs of its coarse stage: :class:`CoarseReasoner`, or a
    stand-in that returns a given region (the noisy-prior diagnostics).

    ``backend`` is the reasoning backend whose usage and object phrases the grounder
    reads, or ``None`` for a stage that asks no model.
    """

    backend: ReasoningBackend | None

    def reason(
        self, scene: Scene, instruction: str, analysis: InstructionAnalysis | None = None
    ) -> CoarseRegion: ...


@dataclass(eq=False)
class LoopResult:
    """A coarse region and the visual prompts sent, by name (uint8 (H', W', 3) each)."""

    region: CoarseRegion
    visual_prompts: PromptPictures


class CoarseReasoner:
    """Run the propose–validate loop with ``backend``.

    Args:
        backend: anything implementing :class:`~c2fspace.reasoning.backend.ReasoningBackend`.
        config: loop settings (default :class:`LoopConfig`).
    """

    def __init__(self, backend: ReasoningBackend, config: LoopConfig | None = None) -> None:
        if not isinstance(backend, ReasoningBackend):
            raise ReasoningError(
                f"backend {type(backend).__name__} does not implement "
                "c2fspace.reasoning.backend.ReasoningBackend (name, analyse, object_phrases, "
                "propose, validate_physical, validate_semantic, usage, describe, pop_exchanges; "
                "subclass BackendBase for the defaults)"
            )
        if config is not None and not isinstance(config, LoopConfig):
            raise ReasoningError(f"config must be a LoopConfig, got {type(config).__name__}")
        self.backend = backend
        self.config = config or LoopConfig()

    @property
    def name(self) -> str:
        return str(self.backend.name)

    def reason(
        self, scene: Scene, instruction: str, analysis: InstructionAnalysis | None = None
    ) -> CoarseRegion:
        """The coarse region for ``instruction`` in ``scene`` (image pixels).

        Args:
            scene: image uint8 (H, W, 3) and objects.
            instruction: the spatial instruction.
            analysis: an analysis of ``instruction`` made earlier (reused, not asked
                again); ``None`` asks the backend's ``analyse``.

        Returns a :class:`CoarseRegion` (ellipses, bool (H, W) mask, trace, analysis,
        and the visual prompts sent in ``visual_prompts``).
        """
        return self.reason_with_prompts(scene, instruction, analysis).region

    def reason_with_prompts(
        self, scene: Scene, instruction: str, analysis: InstructionAnalysis | None = None
    ) -> LoopResult:
        """Like :meth:`reason`, returning the visual prompts beside the region."""
        if not isinstance(scene, Scene):
            raise ReasoningError(f"scene must be a Scene, got {type(scene).__name__}")
        if not isinstance(instruction, str) or not instruction.strip():
            raise ReasoningError("the instruction must be a non-empty string")
        cfg = self.config
        t_start = time.perf_counter()
        usage_before = _usage(self.backend)
        reused = analysis is not None
        if not reused:  # keep the exchange that made a reused analysis, else
            self._pop_exchanges()  # drop anything a previous, failed call left behind

        t0 = time.perf_counter()
        if analysis is None:
            analysis = self.backend.analyse(scene, instruction)
        if not isinstance(analysis, InstructionAnalysis):
            raise ReasoningError(
                f"backend {self.name} returned {type(analysis).__name__} from analyse(), "
                "expected an InstructionAnalysis"
            )
        analysis_seconds = time.perf_counter() - t0

        images: dict[str, PromptDrawing] = {}  # drawn only if someone looks
        rounds: list[dict[str, Any]] = []
        object_mask = scene.obstacle_mask()  # the moved object is no obstacle
        previous: list[Ellipse] | None = None
        previous_mask: np.ndarray | None = None
        feedback: list[str] = []
        ellipses: list[Ellipse] = []
        mask = np.zeros(scene.shape, dtype=bool)
        passed = False
        stopped = "max_iterations"
        error: str | None = None

        # the worker thread's exchanges (a validator asked in parallel) merged in order
        collected: list[dict[str, Any]] = []
        last_validation: PromptDrawing | None = None  # round r's picture: round r+1's prompt
        for r in range(cfg.max_iterations):
            t_round = time.perf_counter()
            if previous_mask is not None and last_validation is not None:
                vp = last_validation  # the same drawing: the latest region on the image
            else:
                vp = PromptDrawing(scene.image, previous_mask, cfg.use_grid)
            vp_name = f"round{r}-propose"
            images[vp_name] = vp
            request = ProposalRequest(
                scene=scene,
                instruction=instruction,
                analysis=analysis,
                round=r,
                visual_prompt=vp,
                previous=list(previous) if previous else None,
                feedback=list(feedback),
                use_grid=cfg.use_grid,
            )
            try:
                ellipses = _check_proposal(self.backend.propose(request), self.name)
            except CacheMissError:
                raise
            except VLMResponseError as exc:
                if previous is None:
                    raise
                # The model kept failing after an earlier proposal: return that one.
                rounds.append(
                    {
                        "round": r,
                        "visual_prompt": _image_info(vp_name, vp),
                        "feedback_in": list(feedback),
                        "error": str(exc),
                        "seconds": round(time.perf_counter() - t_round, 4),
                    }
                )
                ellipses, mask, stopped, error = previous, previous_mask, "error", str(exc)
                break
            mask = rasterise_ellipses(ellipses, scene.shape)
            record: dict[str, Any] = {
                "round": r,
                "visual_prompt": _image_info(vp_name, vp),
                "feedback_in": list(feedback),
                "ellipses": [e.to_dict() for e in ellipses],
                "mask_area": int(mask.sum()),
            }
            if not cfg.validate:
                record["seconds"] = round(time.perf_counter() - t_round, 4)
                rounds.append(record)
                stopped = "no_validation"
                break

            overlap = mask & object_mask
            vv = PromptDrawing(scene.image, mask, cfg.use_grid)
            last_validation = vv
            vv_name = f"round{r}-validate"
            images[vv_name] = vv
            vreq = ValidationRequest(
                scene=scene,
                instruction=instruction,
                analysis=analysis,
                ellipses=list(ellipses),
                mask=mask,
                visual_prompt=vv,
                overlap=overlap,
                use_grid=cfg.use_grid,
            )
            collected += self._pop_exchanges()
            try:
                # neither validator needs the other's answer: a VLM backend gets both at once
                asked = ask_validators(self.backend, vreq, bool(overlap.any()), t_start)
                collected += asked.exchanges + self._pop_exchanges()
                physical = _check_verdict(asked.physical, "physical")
                semantic = _check_verdict(asked.semantic, "semantic")
            except CacheMissError:
                raise
            except VLMResponseError as exc:
                # The proposal stands; the validators could not be asked.
                record.update(
                    validation_prompt=_image_info(vv_name, vv),
                    overlap_area=int(overlap.sum()),
                    error=str(exc),
                    seconds=round(time.perf_counter() - t_round, 4),
                )
                rounds.append(record)
                stopped, error = "error", str(exc)
                break
            record.update(
                validation_prompt=_image_info(vv_name, vv),
                overlap_area=int(overlap.sum()),
                physical=_verdict_dict(physical),
                semantic=_verdict_dict(semantic),
                validator_seconds=asked.timing,
                seconds=round(time.perf_counter() - t_round, 4),
            )
            rounds.append(record)
            if physical.passed and semantic.passed:
                passed = True
                stopped = "passed"
                break
            feedback = _feedback(physical, semantic)
            previous, previous_mask = ellipses, mask

        exchanges = collected + self._pop_exchanges()
        # Exchange records are per thread, so summing them stays exact when several
        # loops share one backend in worker threads; the backend's totals are not.
        if exchanges:
            usage, usage_source = exchange_usage(exchanges), "exchanges"
        else:
            usage, usage_source = _delta(usage_before, _usage(self.backend)), "backend"
        trace: dict[str, Any] = {
            "backend": self.name,
            "config": cfg.to_dict(),
            "grid": grid_layout(scene.shape, cfg.use_grid).to_dict(),
            "analysis": analysis.to_dict(),
            "analysis_seconds": round(analysis_seconds, 4),
            "analysis_reused": reused,
            "rounds": rounds,
            "iterations": len(rounds),
            "passed": passed,
            "stopped": stopped,
            "error": error,
            "visual_prompts": [_image_info(n, im) for n, im in images.items()],
            "usage": usage,
            "usage_source": usage_source,
            "calls": int(usage.get("calls", 0)),
            # None: the server reported no token counts
            "prompt_tokens": _tokens(usage.get("prompt_tokens", 0)),
            "completion_tokens": _tokens(usage.get("completion_tokens", 0)),
            "seconds": round(time.perf_counter() - t_start, 4),
        }
        backend_info = self.backend.describe()
        if backend_info:
            trace["backend_info"] = backend_info
        trace["ambiguous"] = _ambiguities(backend_info)
        trace["status"], trace["warnings"] = coarse_status(trace)
        if exchanges:
            trace["exchanges"] = exchanges
        support = self._support(scene, instruction)
        trace["support_area"] = None if support is None else int(support.sum())
        pictures = PromptPictures(images)
        region = CoarseRegion(
            ellipses=ellipses,
            mask=mask,
            trace=trace,
            analysis=analysis,
            visual_prompts=pictures,
            support=support,
        )
        return LoopResult(region=region, visual_prompts=pictures)

    def _pop_exchanges(self) -> list[dict[str, Any]]:
        return list(self.backend.pop_exchanges())

    def _support(self, scene: Scene, instruction: str) -> np.ndarray | None:
        """The backend's own pixel-exact region (bool (H, W)), or ``None`` when it has
        none, gave one of another shape, or one with no pixel."""
        support = self.backend.support(scene, instruction)
        if support is None:
            return None
        support = np.asarray(support)
        if support.shape != scene.shape:
            raise ReasoningError(
                f"backend {self.name} gave a support of shape {support.shape}, "
                f"the image is {scene.shape} (H, W)"
            )
        support = support.astype(bool)
        return support if support.any() else None


def save_visual_prompts(
    images: Mapping[str, np.ndarray], directory: str | os.PathLike
) -> list[Path]:
    """Write each visual prompt as ``<directory>/<name>.png``; return the paths."""
    from c2fspace.core.scene import save_png

    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, image in images.items():
        p = out / f"{name}.png"
        save_png(p, image)
        paths.append(p)
    return paths


# ----------------------------------------------------------------------------- helpers


def coarse_status(trace: dict[str, Any]) -> tuple[str, list[str]]:
    """What a loop's ``trace`` says of its region: ``(status, warnings)``.

    ``status`` is ``validated`` (the last proposal passed both validators),
    ``ambiguous`` (a referent named several objects equally well; the trace's
    ``ambiguous`` entries) or ``unvalidated`` (validation was off, stopped on a model
    error, or the last proposal failed a validator; the warning names which and why).
    A trace without the loop's keys (a stage that ran no loop) is ``unvalidated``.
    """
    warnings: list[str] = []
    for amb in trace.get("ambiguous") or []:
        cands = [str(c) for c in amb.get("candidates", [])]
        warnings.append(
            f"{len(cands)} objects match {amb.get('phrase', '?')!r}: {', '.join(cands)}; "
            f"used {amb.get('used', 'any of them')}"
        )
    rounds = trace.get("rounds") or []
    last = rounds[-1] if rounds else {}
    config = trace.get("config") or {}
    if "passed" not in trace:
        warnings.append("the coarse stage ran no propose-validate loop: nothing validated it")
    elif trace.get("passed"):
        pass
    elif trace.get("stopped") == "error" and "ellipses" not in last and len(rounds) > 1:
        # the model failed to propose again: the region is the previous, failed proposal
        earlier = rounds[-2]
        warnings.append(
            f"a model error stopped round {last.get('round', len(rounds) - 1)}, so the region "
            f"is round {earlier.get('round', len(rounds) - 2)}'s proposal, which "
            f"{_failed_validators(earlier)}; the error: {_one_line(trace.get('error'))}"
        )
    elif trace.get("stopped") == "error":
        warnings.append(
            f"validation stopped on a model error; the region is the last proposal: "
            f"{_one_line(trace.get('error'))}"
        )
    elif trace.get("stopped") == "no_validation" or not config.get("validate", True):
        warnings.append("validation was off: the region is the first proposal, not checked")
    else:
        n = trace.get("iterations", len(rounds))
        warnings.append(
            f"the last proposal (round {max(n - 1, 0)}) failed validation after {n} round(s): "
            f"it {_failed_validators(last)}"
        )
    if trace.get("ambiguous"):
        return "ambiguous", warnings
    if trace.get("passed"):
        return "validated", warnings
    return "unvalidated", warnings


def _failed_validators(record: dict[str, Any]) -> str:
    """ "failed the semantic validator: <its reasoning>" for one round's trace record."""
    failed = [
        f"failed the {which} validator: {_one_line((record.get(which) or {}).get('reasoning'))}"
        for which in ("physical", "semantic")
        if not (record.get(which) or {}).get("passed", True)
    ]
    return "; ".join(failed) or "has no verdict recorded"


def _ambiguities(info: dict[str, Any]) -> list[dict[str, Any]]:
    value = info.get("ambiguous") if isinstance(info, dict) else None
    if not isinstance(value, list):
        return []
    return [dict(v) for v in value if isinstance(v, dict)]


def _one_line(text: Any, n: int = 240) -> str:
    s = " ".join(str(text or "no reason given").split())
    return s if len(s) <= n else s[: n - 3] + "..."


def _check_proposal(ellipses: Any, backend: str) -> list[Ellipse]:
    out = list(ellipses) if isinstance(ellipses, list | tuple) else None
    if not out or not all(isinstance(e, Ellipse) for e in out):
        raise ReasoningError(
            f"backend {backend} proposed {ellipses!r}; a proposal must be a non-empty list "
            "of Ellipse"
        )
    return out


def _check_verdict(verdict: Any, which: str) -> Verdict:
    if not isinstance(verdict, Verdict):
        raise ReasoningError(
            f"the {which} validator returned {type(verdict).__name__}, expected a Verdict"
        )
    return verdict


def _feedback(physical: Verdict, semantic: Verdict) -> list[str]:
    out = []
    if not physical.passed:
        out.append("Physical check: " + (physical.reasoning or "the region overlaps objects"))
    if not semantic.passed:
        out.append("Semantic check: " + (semantic.reasoning or "the region misses the instruction"))
    return out


def _verdict_dict(v: Verdict) -> dict[str, Any]:
    return {"passed": v.passed, "reasoning": v.reasoning, "queried": v.queried}


def _image_info(name: str, image: PromptDrawing) -> dict[str, Any]:
    """The trace's entry for a loop picture: its file name and shape (known without
    drawing it; a VLM exchange records the digest of the picture it sent)."""
    return {"name": f"{name}.png", "shape": [int(s) for s in image.shape]}


def _usage(backend: ReasoningBackend) -> dict[str, Any]:
    value = backend.usage()
    return dict(value) if isinstance(value, dict) else {}


def _tokens(value: Any) -> int | None:
    return None if value is None else int(value)


def exchange_usage(exchanges: list[dict[str, Any]]) -> dict[str, Any]:
    """Usage totals of one instruction from its exchange records (kept per thread, so
    exact when several loops share one backend): calls, cache hits, tokens, seconds."""
    cached = sum(1 for e in exchanges if e.get("cached"))
    reported = [e for e in exchanges if e.get("usage_reported", True)]
    none = exchanges and not reported  # the server reported no tokens: None, not 0
    return {
        "calls": len(exchanges),
        "api_calls": len(exchanges) - cached,
        "cached_calls": cached,
        "prompt_tokens": None if none else sum(int(e.get("prompt_tokens") or 0) for e in reported),
        "completion_tokens": None
        if none
        else sum(int(e.get("completion_tokens") or 0) for e in reported),
        "usage_unreported": len(exchanges) - len(reported),
        "reasks": sum(1 for e in exchanges if "-reask" in str(e.get("name", ""))),
        "retries": sum(max(int(e.get("attempts", 0)) - 1, 0) for e in exchanges),
        "seconds": round(sum(float(e.get("seconds", 0.0)) for e in exchanges), 4),
    }


def _delta(before: dict[str, Any], after: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in after.items():
        if isinstance(value, int | float) and not isinstance(value, bool):
            d = value - (before.get(key) or 0)
            out[key] = round(d, 4) if isinstance(d, float) else d
    return out
