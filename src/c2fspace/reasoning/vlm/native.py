"""Native answer forms of open model families, parsed into boxes and points.

Pure functions, no model calls. Each form is quoted from the family's own
documentation (sources in :mod:`.profiles`):

- ``"qwen"``: ``{"bbox_2d": [x1, y1, x2, y2], "label": ...}`` and
  ``{"point_2d": [x, y], ...}`` (alone, in a list, fenced or not), and the plain
  text form ``x1,y1,x2,y2 label``;
- ``"gemini"``: ``{"box_2d": [y_min, x_min, y_max, x_max]}`` and ``{"point": [y, x]}``
  (the frame's ``yx`` axis order swaps each pair);
- ``"molmo"``: ``<point x="61.5" y="40.6" alt="...">...</point>`` and
  ``<points x1=".." y1=".." x2=".." y2=".." ...>`` (values over 100 discarded, as
  molmo's ``extract_points`` does);
- ``"qwen2"``: Qwen-VL / Qwen2-VL's box tokens ``<|box_start|>(x1,y1),(x2,y2)<|box_end|>``
  (or ``<box>(x1,y1),(x2,y2)</box>``), 0-1000 over the image (QwenLM/Qwen3-VL issues
  #189 and #663, quoting the Qwen-VL and Qwen2-VL conventions);
- ``"internvl"``: ``<ref>..</ref><box>[[x1, y1, x2, y2], ...]</box>``, 0-1000 over the
  image (InternVL's chat data format, "Grounding / Detection Data"; OpenGVLab/InternVL
  issues #227 and #1016).

Numbers come back in the model's frame as written, pairs already put in (x, y)
order by ``frame.order``; :mod:`.wire` converts them to original pixels.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, field
from typing import Any

from c2fspace.reasoning.vlm.frames import CoordinateFrame

__all__ = ["NativeAnswer", "parse_native", "NATIVE_FORMS"]

NATIVE_FORMS = ("qwen", "gemini", "molmo", "qwen2", "internvl")
_BOX_KEYS = {"qwen": ("bbox_2d", "bbox"), "gemini": ("box_2d",)}
_POINT_KEYS = {"qwen": ("point_2d",), "gemini": ("point",)}
_MOLMO_PAIR = re.compile(r'x\d*="\s*([0-9]+(?:\.[0-9]+)?)"\s+y\d*="\s*([0-9]+(?:\.[0-9]+)?)"')
_MOLMO_TAG = re.compile(r"<points?\b[^>]*>", re.IGNORECASE)
_PLAIN_BOX = re.compile(
    r"^\s*(-?\d+(?:\.\d+)?)\s*,\s*(-?\d+(?:\.\d+)?)\s*,\s*(-?\d+(?:\.\d+)?)\s*,"
    r"\s*(-?\d+(?:\.\d+)?)\b",
    re.MULTILINE,
)
_NUMBER = r"\s*(-?\d+(?:\.\d+)?)\s*"
#: Qwen-VL / Qwen2-VL: (x1,y1),(x2,y2) between box tokens
_QWEN2_BOX = re.compile(
    r"<\|?box(?:_start\|)?>\s*\("
    + _NUMBER
    + ","
    + _NUMBER
    + r"\)\s*,?\s*\("
    + _NUMBER
    + ","
    + _NUMBER
    + r"\)\s*<\|?/?box(?:_end\|)?>",
    re.IGNORECASE,
)
#: InternVL: <box>[[x1, y1, x2, y2], ...]</box>
_INTERNVL_BOX = re.compile(r"<box>\s*(\[.*?\])\s*</box>", re.IGNORECASE | re.DOTALL)
_FENCE = re.compile(r"```(?:json|JSON)?\s*(.*?)```", re.DOTALL)
_THINK = re.compile(r"<think>.*?(?:</think>|$)", re.DOTALL | re.IGNORECASE)


@dataclass
class NativeAnswer:
    """Boxes ``(x1, y1, x2, y2)`` and points ``(x, y)`` in the model's frame, and the form."""

    boxes: list[tuple[float, float, float, float]] = field(default_factory=list)
    points: list[tuple[float, float]] = field(default_factory=list)
    form: str = ""

    def __bool__(self) -> bool:
        return bool(self.boxes or self.points)


def parse_native(text: str, forms: tuple[str, ...], frame: CoordinateFrame) -> NativeAnswer:
    """The boxes and points of ``text`` in any of ``forms`` (empty if none is there)."""
    s = _THINK.sub("", text or "").strip()
    out = NativeAnswer()
    json_forms = [f for f in forms if f in _BOX_KEYS]
    if json_forms:
        for value in _json_values(s):
            _collect(value, json_forms, frame, out)
        if out:
            return out
    if "molmo" in forms:
        for tag in _MOLMO_TAG.findall(s):
            for xs, ys in _MOLMO_PAIR.findall(tag):
                x, y = float(xs), float(ys)
                if x <= 100 and y <= 100:
                    out.points.append((x, y))  # named attributes: no axis order
        if out:
            out.form = "molmo"
            return out
    if "qwen2" in forms:
        _text_boxes(_QWEN2_BOX.finditer(s), frame, out)
        if out:
            out.form = "qwen2"
            return out
    if "internvl" in forms:
        for m in _INTERNVL_BOX.finditer(s):
            try:
                value = json.loads(m.group(1))
            except (json.JSONDecodeError, RecursionError):
                continue
            rows = value if value and isinstance(value[0], list) else [value]
            for row in rows:
                nums = _numbers(row, 4)
                if nums:
                    out.boxes.append(_box(frame.order(*nums[:2]), frame.order(*nums[2:])))
        if out:
            out.form = "internvl"
            return out
    if "qwen" in forms:
        _text_boxes(_PLAIN_BOX.finditer(s), frame, out)
        if out:
            out.form = "qwen-text"
    return out


def _text_boxes(matches: Any, frame: CoordinateFrame, out: NativeAnswer) -> None:
    """Append the boxes of regex matches whose four groups are x1, y1, x2, y2."""
    for m in matches:
        x1, y1, x2, y2 = (float(v) for v in m.groups())
        out.boxes.append(_box(frame.order(x1, y1), frame.order(x2, y2)))


def _box(p: tuple[float, float], q: tuple[float, float]) -> tuple[float, float, float, float]:
    return (min(p[0], q[0]), min(p[1], q[1]), max(p[0], q[0]), max(p[1], q[1]))


def _collect(value: Any, forms: list[str], frame: CoordinateFrame, out: NativeAnswer) -> None:
    if isinstance(value, list):
        for v in value:
            _collect(v, forms, frame, out)
        return
    if not isinstance(value, dict):
        return
    for form in forms:
        for key in _BOX_KEYS[form]:
            nums = _numbers(value.get(key), 4)
            if nums:
                out.boxes.append(_box(frame.order(*nums[:2]), frame.order(*nums[2:])))
                out.form = out.form or form
        for key in _POINT_KEYS[form]:
            nums = _numbers(value.get(key), 2)
            if nums:
                out.points.append(frame.order(*nums))
                out.form = out.form or form
    for v in value.values():
        if isinstance(v, list | dict):
            _collect(v, forms, frame, out)


def _numbers(value: Any, n: int) -> list[float] | None:
    if not isinstance(value, list | tuple) or len(value) != n:
        return None
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            return None
        out.append(float(v))
    return out


def _json_values(s: str) -> list[Any]:
    """Every top-level JSON value (object or array) in ``s``: whole, fenced, or embedded."""
    for cand in [s] + [m.group(1).strip() for m in _FENCE.finditer(s)]:
        try:
            return [json.loads(cand)]
        except (json.JSONDecodeError, RecursionError):
            continue
    decoder = json.JSONDecoder()
    values, i = [], 0
    while i < len(s):
        if s[i] in "[{":
            try:
                value, end = decoder.raw_decode(s, i)
            except (json.JSONDecodeError, RecursionError):
                i += 1
                continue
            values.append(value)
            i = end
        else:
            i += 1
    return values
