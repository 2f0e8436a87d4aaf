"""``vlm check``: one tiny request that tells whether a model's answers land where
they should, before a benchmark run spends hundreds of them.

The check draws a small table (320 x 240) with one green disc at a known pixel,
sends it with the grid as the chosen profile would, asks where the disc's centre
is, and reads the answer in the chosen frame. It then reads the same answer in
every other profile's frame and forms: the profile whose reading lands nearest
the disc is the one that fits the server (a Gemini deployment behind an alias
fits ``gemini``; a model that reads the tick labels fits a pixel-frame profile).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from c2fspace.core.errors import ParseError, VLMResponseError
from c2fspace.reasoning.vlm import wire
from c2fspace.reasoning.vlm.backend import VLMBackend, VLMConfig
from c2fspace.reasoning.vlm.frames import parse_frame
from c2fspace.reasoning.vlm.messages import user_message
from c2fspace.reasoning.vlm.profiles import PROFILES
from c2fspace.reasoning.vlm.templates import grid_note, render

__all__ = ["CheckResult", "check_model", "check_scene", "CHECK_MARK", "CHECK_SHAPE"]

CHECK_SHAPE = (240, 320)  # (H, W) of the check's table
CHECK_MARK = (213.0, 87.0, 12.0)  # disc centre x, y and radius, original pixels
MARK_RGB = (0, 200, 0)


@dataclass
class CheckResult:
    """What ``vlm check`` found.

    Attributes:
        model, profile, frame: what was asked, with which profile and frame.
        mark: the disc's centre (x, y), original pixels; radius: its radius.
        answer: the model's text.
        point: the answer read in the chosen frame, original pixels (None: unreadable).
        error_px: distance from ``point`` to the mark (None: unreadable).
        lands: the point lies on the disc.
        fits: error in pixels per profile for the same answer (None: unreadable).
        best_profile: the profile with the smallest error.
        usage, seconds: the request's cost.
    """

    model: str
    profile: str
    frame: str
    mark: tuple[float, float]
    radius: float
    answer: str
    point: tuple[float, float] | None
    error_px: float | None
    lands: bool
    fits: dict[str, float | None] = field(default_factory=dict)
    best_profile: str | None = None
    usage: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0

    def lines(self) -> list[str]:
        """A short human-readable report."""
        out = [f"model {self.model}: profile {self.profile}, frame {self.frame}"]
        if self.point is None:
            out.append(f"the answer could not be read in this frame: {self.answer[:160]!r}")
        else:
            verdict = "lands on the mark" if self.lands else "MISSES the mark"
            out.append(
                f"answer ({self.point[0]:.1f}, {self.point[1]:.1f}) vs mark "
                f"({self.mark[0]:.0f}, {self.mark[1]:.0f}): {self.error_px:.1f} px off, {verdict}"
            )
        for name, err in self.fits.items():
            shown = "unreadable" if err is None else f"{err:.1f} px"
            out.append(f"  as {name}: {shown}")
        if self.best_profile and self.best_profile != self.profile:
            out.append(f"best fit: --profile {self.best_profile}")
        elif self.best_profile:
            out.append(f"best fit: {self.best_profile} (the profile in use)")
        else:
            out.append("no profile reads this answer: check the model and --base-url")
        tokens = self.usage.get("prompt_tokens")
        tok = "not reported by server" if tokens is None else f"{tokens} prompt tokens"
        out.append(f"1 call, {tok}, {self.seconds:.1f} s")
        return out

    def to_dict(self) -> dict[str, Any]:
        return {
            "model": self.model,
            "profile": self.profile,
            "frame": self.frame,
            "mark": list(self.mark),
            "radius": self.radius,
            "answer": self.answer,
            "point": list(self.point) if self.point else None,
            "error_px": self.error_px,
            "lands": self.lands,
            "fits": self.fits,
            "best_profile": self.best_profile,
            "usage": self.usage,
            "seconds": round(self.seconds, 3),
        }


def check_scene() -> np.ndarray:
    """The check's table: uint8 (240, 320, 3), one green disc at CHECK_MARK."""
    import cv2

    h, w = CHECK_SHAPE
    img = np.full((h, w, 3), 190, dtype=np.uint8)
    x, y, r = CHECK_MARK
    cv2.circle(img, (round(x), round(y)), round(r), MARK_RGB, -1, lineType=cv2.LINE_AA)
    return img


def check_model(config: VLMConfig, backend: VLMBackend | None = None) -> CheckResult:
    """Send the check's one request with ``config`` and read the answer (see the module
    docstring). Raises :class:`VLMResponseError` when the server fails."""
    backend = backend or VLMBackend(config)
    image = check_scene()
    pic = backend.picture(image, None, True)
    prompt = render(
        "check",
        width=CHECK_SHAPE[1],
        height=CHECK_SHAPE[0],
        picture_note=_note(pic),
        grid_note=grid_note(True, pic.layout),
        frame_note=pic.frame.describe(True, pic.layout),
        pair="[y, x]" if pic.frame.yx else "[x, y]",
    )
    t0 = time.perf_counter()
    comp = backend.client.complete(
        [user_message(prompt, [pic.sent], config.image_detail)],
        schema=wire.POINTS_SCHEMA,
        schema_name="placement_points",
    )
    seconds = time.perf_counter() - t0
    mark = (CHECK_MARK[0], CHECK_MARK[1])
    fits: dict[str, float | None] = {}
    for name, prof in PROFILES.items():
        frame = parse_frame(prof.frame)
        if frame.needs_size:
            w, h = prof.server_size(pic.layout.prompt_width, pic.layout.prompt_height)
            frame = frame.with_size((w, h))
        p = _read(comp.text, frame, pic.layout, prof.native_forms)
        fits[name] = None if p is None else round(math.dist(p, mark), 2)
    point = _read(comp.text, pic.frame, pic.layout, backend.forms)
    error = None if point is None else math.dist(point, mark)
    readable = {k: v for k, v in fits.items() if v is not None}
    best = None
    if readable:
        low = min(readable.values())
        tied = [k for k, v in readable.items() if v <= low + 0.5]
        # a profile that lists the answer's form beats one that reads it only as a
        # family's self-identifying form (wire.SELF_IDENTIFYING): name the family
        own = [
            k for k in tied if wire.native_frame_read(comp.text, PROFILES[k].native_forms) is None
        ]
        tied = own or tied
        best = backend.profile.name if backend.profile.name in tied else tied[0]
    return CheckResult(
        model=backend.client.model,
        profile=backend.profile.name,
        frame=pic.frame.name,
        mark=mark,
        radius=CHECK_MARK[2],
        answer=comp.text,
        point=point,
        error_px=error,
        lands=error is not None and error <= CHECK_MARK[2],
        fits=fits,
        best_profile=best,
        usage=dict(comp.usage),
        seconds=seconds,
    )


def _read(text: str, frame: Any, layout: Any, forms: tuple[str, ...]) -> tuple[float, float] | None:
    """Where an answer points (the mean of its points, or its first ellipse's centre),
    original pixels; None when it cannot be read in ``frame`` and ``forms``."""
    try:
        pts = wire.parse_points(text, CHECK_SHAPE, frame, layout, forms).mean(axis=0)
        return float(pts[0]), float(pts[1])
    except (ParseError, VLMResponseError):
        pass
    try:
        e = wire.parse_proposal(text, CHECK_SHAPE, frame, layout, forms)[0]
        return e.cx, e.cy
    except (ParseError, VLMResponseError):
        return None


def _note(pic: Any) -> str:
    lay = pic.layout
    return (
        f"It is shown inside white margins that hold the grid's tick values, so the "
        f"picture you receive is {lay.prompt_width} x {lay.prompt_height} pixels."
    )
