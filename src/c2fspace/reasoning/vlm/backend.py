"""The VLM backend: the paper's coarse reasoner on any OpenAI-compatible server.

``VLMBackend(VLMConfig(model="o4-mini"))`` answers the loop's four questions
(:class:`~c2fspace.reasoning.backend.ReasoningBackend`) by asking the model with
the prompt templates and the visual prompts the loop built, parsing the answers
with :mod:`.wire` and re-asking (up to ``max_reasks``) on an unusable one. Every
exchange is kept as a JSON-safe record that the loop copies into its trace
(:meth:`VLMBackend.pop_exchanges`, per thread).
"""

from __future__ import annotations

import os
import threading
import time
import weakref
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from c2fspace.core.errors import ConfigError, VLMResponseError
from c2fspace.core.geometry import Ellipse
from c2fspace.core.region import InstructionAnalysis
from c2fspace.core.scene import Scene
from c2fspace.reasoning.backend import BackendBase, ProposalRequest, ValidationRequest, Verdict
from c2fspace.reasoning.visual_prompt import GridLayout, render_picture
from c2fspace.reasoning.vlm import wire
from c2fspace.reasoning.vlm.client import (
    DEFAULT_MAX_ATTEMPTS,
    DEFAULT_MAX_REASKS,
    DEFAULT_MODEL,
    DEFAULT_TIMEOUT_S,
    Completion,
    VLMClient,
)
from c2fspace.reasoning.vlm.frames import CoordinateFrame, parse_frame
from c2fspace.reasoning.vlm.messages import EncodedImage, encode_picture, user_message
from c2fspace.reasoning.vlm.profiles import resolve_profile
from c2fspace.reasoning.vlm.templates import grid_note, render

VALIDATOR_PROMPTS = ("ours", "paper")

__all__ = ["VLMConfig", "VLMBackend"]


@dataclass
class VLMConfig:
    """How to reach and ask the model.

    Attributes:
        model: model name on the server (default ``o4-mini``, the paper's).
        base_url: OpenAI-compatible endpoint; None: ``OPENAI_BASE_URL`` or OpenAI.
        api_key: None: ``OPENAI_API_KEY`` (a local server without keys needs none).
        cache_dir: persistent response cache; None: no cache.
        replay_only: answer only from the cache; a miss raises ``CacheMissError``.
        repeat: repeat index, part of the cache key.
        profile: the model profile (:mod:`.profiles`; None or ``"auto"``: from the
            model name); it fixes the frame, picture size and request parameters.
        coordinate_frame: the frame the model answers in (None: the profile's;
            ``pixel``, ``picture``, ``normalized``, ``0-100``, ``0-1000``, ``resized``,
            ``resized:WxH``, each optionally ``:yx``; see :mod:`.frames`).
        reasoning_model: force reasoning-model parameters (None: the profile's).
        timeout_s, max_attempts: per request; 429 / 5xx / time-outs are retried.
        deadline_s: total seconds for one instruction's requests (None: no limit).
        validator_prompts: ``"ours"`` (verdict, reasons and how to move the region) or
            ``"paper"`` (the paper's validators: verdict and reasons, no suggestions).
        max_reasks: re-asks after an unusable answer before giving up.
        max_completion_tokens, temperature, reasoning_effort: sampling (None: defaults).
        structured_outputs: ask with JSON schemas where the server supports them.
        image_detail: ``detail`` of image parts (None: not sent).
        max_points: points asked for by :meth:`VLMBackend.propose_points`.
        extra_body: extra JSON fields for the server.
    """

    model: str = DEFAULT_MODEL
    base_url: str | None = None
    api_key: str | None = None
    cache_dir: Path | str | None = None
    replay_only: bool = False
    repeat: int = 0
    profile: str | None = None
    coordinate_frame: str | None = None
    reasoning_model: bool | None = None
    timeout_s: float = DEFAULT_TIMEOUT_S
    max_attempts: int = DEFAULT_MAX_ATTEMPTS
    deadline_s: float | None = None
    validator_prompts: str = "ours"
    max_reasks: int = DEFAULT_MAX_REASKS
    max_completion_tokens: int | None = None
    temperature: float | None = None
    reasoning_effort: str | None = None
    structured_outputs: bool = True
    image_detail: str | None = None
    max_points: int = 10
    extra_body: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.max_reasks < 0:
            raise ConfigError(f"max_reasks must be >= 0, got {self.max_reasks}")
        if self.repeat < 0:
            raise ConfigError(f"repeat must be >= 0, got {self.repeat}")
        if self.max_points < 1:
            raise ConfigError(f"max_points must be >= 1, got {self.max_points}")
        if self.deadline_s is not None and self.deadline_s <= 0:
            raise ConfigError(f"deadline_s must be positive, got {self.deadline_s}")
        if self.validator_prompts not in VALIDATOR_PROMPTS:
            raise ConfigError(
                f"validator_prompts must be one of {', '.join(VALIDATOR_PROMPTS)}, "
                f"got {self.validator_prompts!r}"
            )
        resolve_profile(self.profile, self.model)  # fail early on an unknown profile
        if self.coordinate_frame is not None:
            parse_frame(self.coordinate_frame)  # and on an unknown frame

    def make_client(self) -> VLMClient:
        return VLMClient(
            model=self.model,
            base_url=self.base_url,
            api_key=self.api_key,
            timeout_s=self.timeout_s,
            max_attempts=self.max_attempts,
            profile=self.profile,
            reasoning_model=self.reasoning_model,
            max_completion_tokens=self.max_completion_tokens,
            temperature=self.temperature,
            reasoning_effort=self.reasoning_effort,
            structured_outputs=self.structured_outputs,
            cache_dir=os.fspath(self.cache_dir) if self.cache_dir is not None else None,
            replay_only=self.replay_only,
            repeat=self.repeat,
            image_detail=self.image_detail,
            extra_body=self.extra_body or None,
        )


class VLMBackend(BackendBase):
    """A :class:`~c2fspace.reasoning.backend.ReasoningBackend` that asks a VLM.

    Thread-safe: one backend may serve several loop instances in worker threads;
    exchange records are kept per thread.
    """

    #: its calls wait on a model: the loop asks the two validators of a round at once
    parallel_validators = True

    def __init__(self, config: VLMConfig | None = None, client: VLMClient | None = None) -> None:
        self.config = config or VLMConfig()
        self.client = client or self.config.make_client()
        self.profile = self.client.profile
        self.frame: CoordinateFrame = parse_frame(
            self.config.coordinate_frame or self.profile.frame
        )
        self.forms = self.profile.native_forms
        self.name = f"vlm:{self.client.model}"
        self._local = threading.local()
        # the picture of each validation request, drawn once for both validators
        self._shared: dict[int, tuple[weakref.ref, threading.Event, list[Picture]]] = {}
        self._shared_lock = threading.Lock()

    # ------------------------------------------------------------------ protocol

    def analyse(self, scene: Scene, instruction: str) -> InstructionAnalysis:
        """Step 0, text only: single or multi-hop, distance reasoning, phrases, segments.

        The loop asks it first for each instruction, so it starts the deadline."""
        self._start_deadline()
        self._local.pictures = {}  # one instruction's pictures at a time
        prompt = render("analysis", instruction=instruction)
        value, comps = self._ask(
            [user_message(prompt)],
            wire.parse_analysis,
            schema=wire.ANALYSIS_SCHEMA,
            schema_name="instruction_analysis",
            what="instruction analysis",
        )
        self._record("analysis", prompt, comps, None)
        if not value.segments:
            value = InstructionAnalysis(
                value.multi_hop, value.needs_distance, value.object_phrases, (instruction,)
            )
        return value

    def propose(self, request: ProposalRequest) -> list[Ellipse]:
        scene = request.scene
        pic = self.picture(scene.image, request.previous or None, request.use_grid)
        common = self._common(scene, request.instruction, request.use_grid, pic)
        common["analysis_note"] = _analysis_note(request.analysis)
        if request.round == 0 or not request.previous:
            name, prompt = "propose", render("propose", **common)
        else:
            name = "propose_feedback"
            prompt = render(
                "propose_feedback",
                **common,
                previous=self._describe_ellipses(request.previous, pic),
                feedback="\n".join(f"- {f}" for f in request.feedback) or "- (no reason given)",
            )

        def parse(text: str) -> list[Ellipse]:
            return wire.parse_proposal(text, scene.shape, pic.frame, pic.layout, self.forms)

        ellipses, comps = self._ask(
            [user_message(prompt, [pic.sent], self.config.image_detail)],
            parse,
            schema=wire.PROPOSAL_SCHEMA,
            schema_name="region_proposal",
            what="region proposal",
        )
        normalised = (
            bool(comps)
            and pic.frame.kind in ("pixel", "picture")
            and wire.looks_normalised(comps[-1].text)
        )
        native_frame = wire.native_frame_read(comps[-1].text, self.forms) if comps else None
        self._record(f"round{request.round}-{name}", prompt, comps, pic)
        if normalised:  # the trace says the answer was read in another frame than asked
            self._local.exchanges[-1]["frame_read"] = "normalized"
        elif native_frame is not None:  # a family's own form, read in its own frame
            self._local.exchanges[-1]["frame_read"] = native_frame
        return ellipses

    def validate_physical(self, request: ValidationRequest) -> Verdict:
        if not np.asarray(request.overlap).any():
            return Verdict(True, "the region touches no object", queried=False)
        pic = self._validation_picture(request)
        prompt = render(
            self._validator_template("validate_physical"),
            **self._common(request.scene, request.instruction, request.use_grid, pic),
            overlap_note=self._overlap_note(request, pic),
        )
        return self._verdict("validate_physical", prompt, pic)

    def validate_semantic(self, request: ValidationRequest) -> Verdict:
        segments = request.analysis.segments or (request.instruction,)
        objects = ", ".join(request.analysis.object_phrases) or "the objects it names"
        pic = self._validation_picture(request)
        prompt = render(
            self._validator_template("validate_semantic"),
            **self._common(request.scene, request.instruction, request.use_grid, pic),
            segments="\n".join(f"{i + 1}. {s}" for i, s in enumerate(segments)),
            objects=objects,
        )
        return self._verdict("validate_semantic", prompt, pic)

    def usage(self) -> dict[str, Any]:
        return self.client.usage()

    # ------------------------------------------------------------------ extras

    def picture(self, image: np.ndarray, region: Any, use_grid: bool) -> Picture:
        """The picture this model receives for ``image`` (uint8 (H, W, 3)) with
        ``region`` (bool (H, W) mask, ellipses or None) in red, fitted to the
        profile's size limit, and the frame its answer is read in."""
        vp, layout = render_picture(image, region, use_grid, self.profile.picture)
        frame = self.frame
        if frame.needs_size:
            frame = frame.with_size(
                self.profile.server_size(layout.prompt_width, layout.prompt_height)
            )
        return Picture(vp, layout, frame)

    def _validation_picture(self, request: ValidationRequest) -> Picture:
        """:meth:`picture` of a validation request, drawn once for both validators of its
        round (they run at once in two threads: the second waits for the first's)."""
        key = id(request)
        with self._shared_lock:
            for k in [k for k, (ref, _, _) in self._shared.items() if ref() is None]:
                del self._shared[k]  # requests of finished rounds
            entry = self._shared.get(key)
            mine = entry is None or entry[0]() is not request
            if mine:
                entry = (weakref.ref(request), threading.Event(), [])
                self._shared[key] = entry
        _, ready, box = entry
        if not mine:
            ready.wait()
            if box:
                return box[0]
            # the first drawing failed: draw here, and raise its error if it recurs
        try:
            pic = self.picture(request.scene.image, request.mask, request.use_grid)
            box.append(pic)
            return pic
        finally:
            ready.set()

    def pop_pictures(self) -> dict[str, np.ndarray]:
        """The pictures this thread sent for the current instruction, by exchange name
        (uint8 (H', W', 3) each, exactly as encoded for the model)."""
        out = getattr(self._local, "pictures", {})
        self._local.pictures = {}
        return out

    def pop_exchanges(self) -> list[dict[str, Any]]:
        """The JSON-safe records of this thread's exchanges since the last call."""
        out = getattr(self._local, "exchanges", [])
        self._local.exchanges = []
        return out

    def describe(self) -> dict[str, Any]:
        """JSON-safe facts about the backend for a trace: profile, frame, client."""
        return {
            **self.client.describe(),
            "profile": self.profile.to_dict(),
            "coordinate_frame": self.frame.to_dict(),
            "validator_prompts": self.config.validator_prompts,
            "deadline_s": self.config.deadline_s,
        }

    def propose_points(
        self, scene: Scene, instruction: str, use_grid: bool = True
    ) -> tuple[np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """The point baseline (RoboPoint-style): ask for points instead of ellipses.

        Returns ``(points, picture, records)``: float64 (N, 2) (x, y) original
        pixels, the uint8 picture sent, and the exchange records.
        """
        self._start_deadline()
        pic = self.picture(scene.image, None, use_grid)
        prompt = render(
            "points",
            **{
                **self._common(scene, instruction, use_grid, pic),
                "native_note": native_note(self.forms, points=True),
            },
            max_points=self.config.max_points,
        )

        def parse(text: str) -> np.ndarray:
            return wire.parse_points(text, scene.shape, pic.frame, pic.layout, self.forms)

        pts, comps = self._ask(
            [user_message(prompt, [pic.sent], self.config.image_detail)],
            parse,
            schema=wire.POINTS_SCHEMA,
            schema_name="placement_points",
            what="point answer",
        )
        native_frame = wire.native_frame_read(comps[-1].text, self.forms) if comps else None
        self._record("points", prompt, comps, pic)
        if native_frame is not None:
            self._local.exchanges[-1]["frame_read"] = native_frame
        return pts, pic.image, self.pop_exchanges()

    # ------------------------------------------------------------------ helpers

    def _start_deadline(self) -> None:
        d = self.config.deadline_s
        self._local.deadline_end = None if d is None else time.monotonic() + d

    def _ask(self, messages: list[dict[str, Any]], parse: Any, **kw: Any) -> Any:
        end = getattr(self._local, "deadline_end", None)
        remaining = None if end is None else end - time.monotonic()
        if remaining is not None and remaining <= 0:
            raise VLMResponseError(
                f"the instruction's deadline of {self.config.deadline_s:g} s passed; "
                "raise --deadline"
            )
        with self.client.deadline(remaining):
            return self.client.ask_json(messages, parse, max_reasks=self.config.max_reasks, **kw)

    def _validator_template(self, name: str) -> str:
        return name + ("_paper" if self.config.validator_prompts == "paper" else "")

    def _verdict(self, name: str, prompt: str, pic: Picture) -> Verdict:
        verdict, comps = self._ask(
            [user_message(prompt, [pic.sent], self.config.image_detail)],
            wire.parse_verdict,
            schema=wire.VERDICT_SCHEMA,
            schema_name="validator_judgment",
            what=name.replace("_", " ") + " answer",
        )
        self._record(name, prompt, comps, pic)
        return verdict

    def _common(
        self, scene: Scene, instruction: str, use_grid: bool, pic: Picture
    ) -> dict[str, object]:
        lay = pic.layout
        return {
            "instruction": instruction,
            "width": scene.width,
            "height": scene.height,
            "picture_width": lay.prompt_width,
            "picture_height": lay.prompt_height,
            "picture_note": _picture_note(lay, use_grid),
            "grid_note": grid_note(use_grid, lay),
            "frame_note": pic.frame.describe(use_grid, lay),
            "pair": "[y, x]" if pic.frame.yx else "[x, y]",
            "native_note": native_note(self.forms),
        }

    def _describe_ellipses(self, ellipses: list[Ellipse], pic: Picture) -> str:
        lines = []
        for i, e in enumerate(ellipses):
            cx, cy, a, b, ang = pic.frame.ellipse_from_pixels(e, pic.layout)
            cx, cy = pic.frame.order(cx, cy)
            lines.append(
                f"- ellipse {i + 1}: center [{cx:.0f}, {cy:.0f}], semi-axes "
                f"[{a:.0f}, {b:.0f}], angle {ang:.0f}"
            )
        return "\n".join(lines)

    def _overlap_note(self, request: ValidationRequest, pic: Picture) -> str:
        overlap = np.asarray(request.overlap, dtype=bool)
        area = max(int(np.asarray(request.mask, dtype=bool).sum()), 1)
        ys, xs = np.nonzero(overlap)
        x0, y0 = pic.frame.point_from_pixels(float(xs.min()), float(ys.min()), pic.layout)
        x1, y1 = pic.frame.point_from_pixels(float(xs.max()), float(ys.max()), pic.layout)
        pct = 100.0 * xs.size / area
        return (
            f"about {pct:.0f}% of the red region lies on objects, within x {x0:.0f} to "
            f"{x1:.0f} and y {y0:.0f} to {y1:.0f}."
        )

    def _record(self, name: str, prompt: str, comps: list[Completion], pic: Picture | None) -> None:
        if not hasattr(self._local, "exchanges"):
            self._local.exchanges = []
        info = pic.info() if pic is not None else None
        if pic is not None:
            if not hasattr(self._local, "pictures"):
                self._local.pictures = {}
            self._local.pictures[name] = pic.image
        for k, comp in enumerate(comps):
            rec = comp.record(name if k == 0 else f"{name}-reask{k}", prompt)
            rec["profile"] = self.profile.name
            rec["frame"] = pic.frame.name if pic is not None else None
            rec["image_sha256"] = info["sha256"] if info else None
            rec["picture"] = info
            self._local.exchanges.append(rec)


@dataclass(frozen=True, eq=False)
class Picture:
    """A picture as sent: uint8 (H', W', 3) ``image``, its ``layout`` (the exact map
    back to original pixels) and the ``frame`` the answer to it is read in."""

    image: np.ndarray
    layout: GridLayout
    frame: CoordinateFrame

    @cached_property
    def sent(self) -> EncodedImage:
        """The picture encoded for the request, once (a round's validation picture
        goes to both validators and the next round's proposer)."""
        return encode_picture(self.image)

    def info(self) -> dict[str, Any]:
        """JSON-safe facts about the picture as sent; ``sha256`` is the first 16 hex
        digits of the SHA-256 of the encoded bytes the model received."""
        sent = self.sent
        return {
            "sha256": sent.sha256[:16],
            "width": self.layout.prompt_width,
            "height": self.layout.prompt_height,
            "format": sent.mime,
            "bytes": len(sent.data),
            "scale": round(self.layout.scale_x, 6),
            "grid_step": self.layout.step,
        }


NATIVE_EXAMPLES = {
    "qwen": '[{"bbox_2d": [x1, y1, x2, y2], "label": "region"}]',
    "gemini": '[{"box_2d": [y_min, x_min, y_max, x_max], "label": "region"}]',
    "molmo": '<points x1="" y1="" x2="" y2="" x3="" y3="" x4="" y4="" alt="region">region'
    "</points> (its left, right, top and bottom edges)",
    "qwen2": "<|box_start|>(x1,y1),(x2,y2)<|box_end|>",
    "internvl": "<ref>region</ref><box>[[x1, y1, x2, y2]]</box>",
}


def native_note(forms: tuple[str, ...], points: bool = False) -> str:
    """The sentence that lets a model answer in the grounding form it was trained on."""
    examples = [NATIVE_EXAMPLES[f] for f in forms if f in NATIVE_EXAMPLES]
    if not examples:
        return ""
    box = "counts as its centre" if points else "stands for the ellipse inscribed in it"
    return (
        "\nYou may instead answer in your usual grounding format, in the same numbers: "
        + " or ".join(examples)
        + f"; each box {box}."
    )


def _picture_note(layout: GridLayout, use_grid: bool) -> str:
    if not use_grid:
        if layout.scale_x == 1.0:
            return ""
        return f"It is shown scaled to {layout.image_width} x {layout.image_height} pixels."
    scaled = (
        ""
        if layout.scale_x == 1.0
        else f", scaled to {layout.image_width} x {layout.image_height} pixels"
    )
    return (
        f"It is shown{scaled} inside white margins that hold the grid's tick values, "
        f"so the picture you receive is {layout.prompt_width} x {layout.prompt_height} pixels."
    )


def _analysis_note(analysis: InstructionAnalysis) -> str:
    parts = []
    if analysis.object_phrases:
        parts.append("Objects it mentions: " + "; ".join(analysis.object_phrases) + ".")
    if analysis.segments and len(analysis.segments) > 1:
        parts.append("Its parts: " + "; ".join(analysis.segments) + ".")
    if analysis.multi_hop:
        parts.append("It is multi-hop: resolve the chain of references step by step.")
    if analysis.needs_distance:
        parts.append("It needs distance reasoning: measure the distances in pixels.")
    return ("\n" + "\n".join(parts) + "\n") if parts else ""
