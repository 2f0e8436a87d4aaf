"""Coordinate frames a model may answer in, and their conversion to original-image pixels.

The grid's tick labels are pixels of the original image, so the default frame,
``"pixel"``, needs no conversion whatever size the server resizes the picture to.
Models that answer in their own frame are relative to the *picture that was
sent* (the image, possibly scaled down, with its tick margins; see
:class:`~c2fspace.reasoning.visual_prompt.GridLayout`), because that is what the
model sees:

- ``"pixel"``: original-image pixels (x right, y down), as the grid's labels show.
- ``"picture"``: pixels of the picture as sent (W x H including margins).
- ``"normalized"`` (``"0-1"``), ``"0-100"``, ``"0-1000"``, or any ``"0-N"``: 0 to 1,
  100, 1000 or N across the picture's width and height (Molmo: 0-100; Gemini, GLM-V,
  MiniCPM-V: 0-1000; DeepSeek-VL2: 0-999; PaliGemma: 0-1024).
- ``"resized"``: pixels of the picture after the server's own resize (Qwen2.5-VL's
  smart_resize); the size comes from the model profile at request time.
- ``"resized:WxH"``: pixels of the picture resized to W x H (a fixed size).

Any frame may end in ``:yx`` when the model gives points as ``[y, x]`` (Gemini), e.g.
``"0-1000:yx"``; ``:xy`` is the default.

Lengths (ellipse semi-axes) convert with the same linear map; when the map is
anisotropic the ellipse is transformed exactly (an ellipse under a linear map is
an ellipse) and re-expressed as centre, semi-axes and angle.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace

import numpy as np

from c2fspace.core.errors import ConfigError
from c2fspace.core.geometry import Ellipse
from c2fspace.reasoning.visual_prompt import GridLayout

__all__ = ["CoordinateFrame", "FRAME_NAMES", "parse_frame"]

FRAME_NAMES = (
    "pixel",
    "picture",
    "normalized",
    "0-100",
    "0-1000",
    "0-N",
    "resized",
    "resized:WxH",
)
_SCALES = {"normalized": 1.0, "0-1": 1.0, "0-100": 100.0, "0-1000": 1000.0}
_ALIASES = {"norm1": "normalized", "norm100": "0-100", "norm1000": "0-1000"}  # older help text
_SCALE = re.compile(r"^0\s*-\s*(\d+(?:\.\d+)?)$")
_RESIZED = re.compile(r"^(?:resized:)?\s*(\d+)\s*[xX]\s*(\d+)$")


@dataclass(frozen=True)
class CoordinateFrame:
    """A frame: ``kind`` is ``"pixel"`` (original pixels), ``"picture"`` (pixels of
    the sent picture), ``"scaled"`` (0..``scale`` over the picture) or ``"resized"``
    (pixels of the picture resized to ``size`` = (W, H); None: the server's resize,
    filled in by :meth:`with_size`). ``axis_order`` is ``"xy"`` or ``"yx"``."""

    name: str
    kind: str
    scale: float = 1.0
    size: tuple[int, int] | None = None
    axis_order: str = "xy"

    @property
    def yx(self) -> bool:
        return self.axis_order == "yx"

    @property
    def needs_size(self) -> bool:
        """A ``resized`` frame whose size the server's resize rule must supply."""
        return self.kind == "resized" and self.size is None

    def with_size(self, size: tuple[int, int]) -> CoordinateFrame:
        """This frame with the resized size (W, H) filled in."""
        w, h = int(size[0]), int(size[1])
        suffix = ":yx" if self.yx else ""
        return replace(self, name=f"resized:{w}x{h}{suffix}", size=(w, h))

    def order(self, a: float, b: float) -> tuple[float, float]:
        """A pair as the model wrote it -> (x, y) (and back: the map is its own inverse)."""
        return (b, a) if self.yx else (a, b)

    def factors(self, layout: GridLayout) -> tuple[float, float]:
        """Picture pixels per frame unit along x and y."""
        if self.kind == "pixel":
            return layout.scale_x, layout.scale_y
        if self.kind == "picture":
            return 1.0, 1.0
        if self.kind == "scaled":
            return layout.prompt_width / self.scale, layout.prompt_height / self.scale
        w, h = self._size()
        return layout.prompt_width / w, layout.prompt_height / h

    def _length_factors(self, layout: GridLayout) -> tuple[float, float]:
        """Original pixels per frame unit along x and y."""
        fx, fy = self.factors(layout)
        return fx / layout.scale_x, fy / layout.scale_y

    def point_to_pixels(self, x: float, y: float, layout: GridLayout) -> tuple[float, float]:
        """A point (x, y) in this frame -> original-image pixel ``(x, y)``.

        The pair is (x, y) here; :meth:`order` swaps a ``[y, x]`` answer first.
        """
        if self.kind == "pixel":
            return float(x), float(y)
        sx, sy = self.factors(layout)
        d = self._centre_shift()
        return layout.to_original((x + d) * sx - 0.5, (y + d) * sy - 0.5)

    def point_from_pixels(self, x: float, y: float, layout: GridLayout) -> tuple[float, float]:
        """Original-image pixel ``(x, y)`` -> this frame, as (x, y)."""
        if self.kind == "pixel":
            return float(x), float(y)
        sx, sy = self.factors(layout)
        px, py = layout.to_prompt(x, y)
        d = self._centre_shift()
        return (px + 0.5) / sx - d, (py + 0.5) / sy - d

    def _centre_shift(self) -> float:
        """Pixel frames count pixel centres (pixel ``k`` spans ``k - 0.5 .. k + 0.5``),
        normalised frames count from the picture's edge (0 is the left edge)."""
        return 0.0 if self.kind == "scaled" else 0.5

    def ellipse_to_pixels(
        self, cx: float, cy: float, a: float, b: float, angle: float, layout: GridLayout
    ) -> Ellipse:
        """An ellipse in this frame -> an :class:`Ellipse` in original pixels (normalised)."""
        x, y = self.point_to_pixels(cx, cy, layout)
        lx, ly = self._length_factors(layout)
        if lx == 1.0 and ly == 1.0:
            return Ellipse.normalised(x, y, a, b, angle)
        return _linear_map_ellipse(x, y, a, b, angle, lx, ly)

    def ellipse_from_pixels(self, e: Ellipse, layout: GridLayout) -> tuple[float, ...]:
        """An original-pixel ellipse -> ``(cx, cy, a, b, angle)`` in this frame."""
        x, y = self.point_from_pixels(e.cx, e.cy, layout)
        lx, ly = self._length_factors(layout)
        if lx == 1.0 and ly == 1.0:
            return (x, y, e.a, e.b, e.angle)
        back = _linear_map_ellipse(x, y, e.a, e.b, e.angle, 1.0 / lx, 1.0 / ly)
        return (x, y, back.a, back.b, back.angle)

    def describe(self, use_grid: bool = True, layout: GridLayout | None = None) -> str:
        """One sentence for the prompt saying which numbers to answer in."""
        order = (
            "Write every point as [y, x] (y first). "
            if self.yx
            else "Write every point as [x, y]. "
        )
        if self.kind == "pixel":
            how = "exactly as the grid's tick labels number them " if use_grid else ""
            return (
                f"Give all coordinates and lengths in pixels of the original image, {how}"
                "(x to the right, y downward, origin at the top-left corner). " + order
            ).strip()
        size = ""
        if layout is not None:
            size = f" ({layout.prompt_width} x {layout.prompt_height} pixels, margins included)"
        if self.kind == "picture":
            return (
                f"Give all coordinates and lengths in pixels of this picture{size}, "
                "origin at its top-left corner, y downward; not the tick labels. " + order
            ).strip()
        if self.kind == "scaled":
            s = f"{self.scale:g}"
            return (
                f"Give all coordinates and lengths normalised to 0-{s} over this picture's "
                f"width (x) and height (y){size}, origin at its top-left corner, y "
                "downward; not the tick labels. " + order
            ).strip()
        w, h = self._size()
        return (
            f"Give all coordinates and lengths in pixels of this picture as you receive it, "
            f"{w} x {h}, origin at the top-left corner, y downward; not the tick labels. " + order
        ).strip()

    def _size(self) -> tuple[int, int]:
        if self.size is None or self.size[0] <= 0 or self.size[1] <= 0:
            raise ConfigError(
                f"coordinate frame {self.name!r} needs a positive size WxH (the profile's "
                "resize rule gives it; or pass resized:WxH)"
            )
        return self.size

    def to_dict(self) -> dict[str, object]:
        return {
            "name": self.name,
            "kind": self.kind,
            "scale": self.scale,
            "size": list(self.size) if self.size else None,
            "axis_order": self.axis_order,
        }


def parse_frame(name: str | CoordinateFrame) -> CoordinateFrame:
    """Parse a frame name (see the module docstring); raise :class:`ConfigError` if unknown."""
    if isinstance(name, CoordinateFrame):
        return name
    text = str(name).strip().lower()
    order = "xy"
    for suffix in (":yx", ":xy"):
        if text.endswith(suffix):
            order, text = suffix[1:], text[: -len(suffix)].strip()
    tail = ":yx" if order == "yx" else ""
    text = _ALIASES.get(text, text)
    if text in ("pixel", "pixels", "original"):
        return CoordinateFrame("pixel" + tail, "pixel", axis_order=order)
    if text in ("picture", "sent"):
        return CoordinateFrame("picture" + tail, "picture", axis_order=order)
    if text in _SCALES:
        base = text if text != "0-1" else "normalized"
        return CoordinateFrame(base + tail, "scaled", _SCALES[text], axis_order=order)
    m = _SCALE.match(text)
    if m and float(m.group(1)) > 0:
        scale = float(m.group(1))
        return CoordinateFrame(f"0-{scale:g}{tail}", "scaled", scale, axis_order=order)
    if text in ("resized", "resized:auto", "server"):
        return CoordinateFrame("resized" + tail, "resized", axis_order=order)
    m = _RESIZED.match(text)
    if m:
        w, h = int(m.group(1)), int(m.group(2))
        if w > 0 and h > 0:
            return CoordinateFrame(
                f"resized:{w}x{h}{tail}", "resized", size=(w, h), axis_order=order
            )
    raise ConfigError(
        f"unknown coordinate frame {name!r}; use one of {', '.join(FRAME_NAMES)}, "
        "optionally ending in :yx for [y, x] answers (e.g. 0-1000:yx, resized:1024x768)"
    )


def _linear_map_ellipse(
    cx: float, cy: float, a: float, b: float, angle: float, sx: float, sy: float
) -> Ellipse:
    """The ellipse (centre already mapped to ``(cx, cy)``) with axes mapped by diag(sx, sy)."""
    t = math.radians(angle)
    rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    m = np.diag([sx, sy]) @ rot @ np.diag([a, b])
    evals, evecs = np.linalg.eigh(m @ m.T)  # ascending: minor, major
    minor, major = (math.sqrt(max(float(v), 0.0)) for v in evals)
    major_dir = evecs[:, 1]
    ang = math.degrees(math.atan2(major_dir[1], major_dir[0]))
    return Ellipse.normalised(cx, cy, major, max(minor, 1e-6), ang)
