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
- ``"glm"``: GLM-V's answer box ``<|begin_of_box|>[[x1, y1, x2, y2], ...]<|end_of_box|>``
  (points ``[[x, y], ...]``), 0-1000 over the image (zai-org/GLM-V
  skills/glmv-grounding/SKILL.md);
- ``"deepseek"``: DeepSeek-VL2 ``<|ref|>..<|/ref|><|det|>[[x1, y1, x2, y2], ...]<|/det|>``,
  0-999 over the image (as roboflow/supervision's ``from_deepseek_vl_2`` reads it);
- ``"tagged"``: MiniCPM-V's ``<box>x1 y1 x2 y2</box>`` and ``<point>x y</point>``, 0-1000
  (OpenBMB/MiniCPM-V issues #185, #772 and #982), and Doubao / Seed-VL's
  ``<bbox>x1 y1 x2 y2</bbox>``, 0-1000 (Volcano Engine's grounding convention);
- ``"paligemma"``: ``<loc0256><loc0128><loc0768><loc0512> label``: y1, x1, y2, x2 in bins
  of 1/1024 of the image (big_vision's PaliGemma README; supervision's ``from_paligemma``);
- ``"florence"``: Florence-2's ``<loc_x1><loc_y1><loc_x2><loc_y2>``, 0-999 bins of
  1/1000 (supervision's ``from_florence_2``);
- ``"lists"``: bare lists ``[x1, y1, x2, y2]`` (or ``[x, y]``) anywhere in the text, as
  LLaVA (0-1) and CogVLM (0-1000, ``[[x0,y0,x1,y1]]``) write boxes;
- ``"qwen2-bare"`` and ``"tagged-bare"``: the ``"qwen2"`` and ``"tagged"`` forms with their
  special tokens stripped, as vLLM and lmdeploy return them by default
  (``skip_special_tokens``; vllm-project/vllm issue #27636, InternLM/lmdeploy #2259):
  ``plate(803,150),(937,312)`` and ``plate803 150 937 312``. Only a profile that lists
  them reads them (a bare pair of pairs names no family); InternVL's stripped
  ``[[x1, y1, x2, y2]]`` is the ``"lists"`` form.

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

NATIVE_FORMS = (
    "qwen",
    "gemini",
    "molmo",
    "qwen2",
    "internvl",
    "glm",
    "deepseek",
    "tagged",
    "paligemma",
    "florence",
    "lists",
    "qwen2-bare",
    "tagged-bare",
)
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
#: Qwen2-VL's box with its tokens stripped: (x1,y1),(x2,y2)
_QWEN2_BARE = re.compile(
    r"\(" + _NUMBER + "," + _NUMBER + r"\)\s*,?\s*\(" + _NUMBER + "," + _NUMBER + r"\)"
)
#: MiniCPM-V / Doubao's box with its tags stripped: four numbers apart by spaces
_TAGGED_BARE = re.compile(
    r"(?<![\d.,])(\d+(?:\.\d+)?)[ \t]+(\d+(?:\.\d+)?)[ \t]+(\d+(?:\.\d+)?)[ \t]+"
    r"(\d+(?:\.\d+)?)(?![\d.,])"
)
#: InternVL: <box>[[x1, y1, x2, y2], ...]</box>
_INTERNVL_BOX = re.compile(r"<box>\s*(\[.*?\])\s*</box>", re.IGNORECASE | re.DOTALL)
_NUM = r"(-?\d+(?:\.\d+)?)"
#: a bare list of 2 or 4 numbers: [x, y] or [x1, y1, x2, y2]
_LIST = re.compile(
    r"\[\s*" + _NUM + r"\s*,\s*" + _NUM + r"(?:\s*,\s*" + _NUM + r"\s*,\s*" + _NUM + r")?\s*\]"
)
_GLM_BOX = re.compile(r"<\|begin_of_box\|>(.*?)<\|end_of_box\|>", re.DOTALL)
_DEEPSEEK_DET = re.compile(r"<\|det\|>(.*?)<\|/det\|>", re.DOTALL)
_TAGGED_BOX = re.compile(
    r"<(b?box)>\s*" + _NUM + r"[\s,]+" + _NUM + r"[\s,]+" + _NUM + r"[\s,]+" + _NUM + r"\s*</?\1>",
    re.IGNORECASE,
)
_TAGGED_POINT = re.compile(r"<point>\s*" + _NUM + r"[\s,]+" + _NUM + r"\s*</?point>", re.IGNORECASE)
#: a run of location tokens, and one token of it
_PALIGEMMA_LOC = re.compile(r"((?:<loc\d{4}>)+)")
_PALIGEMMA_TOKEN = re.compile(r"<loc(\d{4})>")
_FLORENCE_LOC = re.compile(r"((?:<loc_\d{1,4}>)+)")
_FLORENCE_TOKEN = re.compile(r"<loc_(\d{1,4})>")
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
    if "qwen2-bare" in forms:
        _text_boxes(_QWEN2_BARE.finditer(s), frame, out)
        if out:
            out.form = "qwen2-bare"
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
    for form, wrapper in (("glm", _GLM_BOX), ("deepseek", _DEEPSEEK_DET)):
        if form in forms:  # bare lists inside the family's own wrapper tokens
            for m in wrapper.finditer(s):
                _list_boxes(m.group(1), frame, out)
            if out:
                out.form = form
                return out
    if "tagged" in forms:
        for m in _TAGGED_BOX.finditer(s):
            x1, y1, x2, y2 = (float(v) for v in m.groups()[1:])
            out.boxes.append(_box(frame.order(x1, y1), frame.order(x2, y2)))
        if not out.boxes:
            for m in _TAGGED_POINT.finditer(s):
                out.points.append(frame.order(float(m.group(1)), float(m.group(2))))
        if out:
            out.form = "tagged"
            return out
    if "tagged-bare" in forms:
        _text_boxes(_TAGGED_BARE.finditer(s), frame, out)
        if out:
            out.form = "tagged-bare"
            return out
    for form, pattern, token in (
        ("paligemma", _PALIGEMMA_LOC, _PALIGEMMA_TOKEN),
        ("florence", _FLORENCE_LOC, _FLORENCE_TOKEN),
    ):
        if form in forms:
            for m in pattern.finditer(s):
                _token_run([float(v) for v in token.findall(m.group(1))], frame, out)
            if out:
                out.form = form
                return out
    if "qwen" in forms:
        _text_boxes(_PLAIN_BOX.finditer(s), frame, out)
        if out:
            out.form = "qwen-text"
            return out
    if "lists" in forms:
        _list_boxes(s, frame, out)
        if out:
            out.form = "lists"
    return out


def _list_boxes(text: str, frame: CoordinateFrame, out: NativeAnswer) -> None:
    """Append the bare ``[x1, y1, x2, y2]`` lists of ``text`` as boxes; when there is
    none, its ``[x, y]`` lists as points (a box's corners are not points)."""
    boxes, points = [], []
    for m in _LIST.finditer(text):
        nums = [float(v) for v in m.groups() if v is not None]
        if len(nums) == 4:
            boxes.append(_box(frame.order(*nums[:2]), frame.order(*nums[2:])))
        else:
            points.append(frame.order(*nums))
    out.boxes.extend(boxes)
    if not boxes:
        out.points.extend(points)


def _token_run(values: list[float], frame: CoordinateFrame, out: NativeAnswer) -> None:
    """A run of location tokens: four per box, a pair left over is a point."""
    while len(values) >= 4:
        a, b, c, d = values[:4]
        out.boxes.append(_box(frame.order(a, b), frame.order(c, d)))
        values = values[4:]
    if len(values) == 2 and not out.boxes:
        out.points.append(frame.order(*values))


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
