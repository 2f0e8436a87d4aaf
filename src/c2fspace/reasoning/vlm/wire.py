"""The wire format between c2fspace and any model: pure parsing and validation.

Every answer is a JSON object, asked for with structured outputs where the server
supports it (the JSON schemas below) and otherwise taken out of plain text, fenced
or not. Nothing here calls a model, and nothing is ever ``eval``-ed.

- proposal: ``{"reasoning": str, "center_coordinates": [[x, y], ...],
  "semi_axes_lengths": [[a, b], ...], "angle": [deg, ...]}``
- validator answer: ``{"reasoning": str, "judgment": "pass" | "fail"}``
- instruction analysis: ``{"multi_hop": bool, "needs_distance": bool,
  "object_phrases": [str, ...], "segments": [str, ...]}``
- points (the point baseline): ``{"reasoning": str, "points": [[x, y], ...]}``

Models answering in their family's native form (Qwen's ``bbox_2d``, Gemini's
``box_2d``, Molmo's ``<point>`` tags; :mod:`.native`) are understood too when the
caller passes ``forms``: a box becomes the ellipse inscribed in it, two or more
points the ellipse through them (centre = mean, semi-axes = sqrt(2 x covariance
eigenvalues), exact for points spread evenly on an ellipse's outline, e.g. its
four extreme points), one point a circle of POINT_RADIUS_FRACTION of the shorter
image side.

An answer in a native form that names its family (``<|box_start|>``, ``<|det|>``,
``<loc_N>``, ``box_2d``, ...: :data:`SELF_IDENTIFYING`) is read in that family's
documented frame even under a profile that does not list it (logged, and the exchange
record says ``"frame_read"``).

A proposal asked in pixels whose every number lies in [0, 1] is read as fractions
of the picture (a model answering in its own normalised frame; a warning is logged
and the exchange record says ``"frame_read": "normalized"``).

A :class:`~c2fspace.core.errors.ParseError` means "re-ask": the text had no JSON, the
JSON was truncated, or the values were invalid (a number that is not finite, a
centre outside the image, non-positive axes or one longer than the image's
diagonal, lists of different lengths). Safe normalisations (a < b
swapped, the angle wrapped into [0, 180)) are applied silently.
"""

from __future__ import annotations

import json
import logging
import math
import re
from typing import Any

import numpy as np

from c2fspace.core.errors import GeometryError, ParseError
from c2fspace.core.geometry import Ellipse
from c2fspace.core.region import InstructionAnalysis
from c2fspace.reasoning.backend import Verdict
from c2fspace.reasoning.visual_prompt import GridLayout
from c2fspace.reasoning.vlm.frames import CoordinateFrame, parse_frame
from c2fspace.reasoning.vlm.native import NativeAnswer, parse_native

log = logging.getLogger(__name__)

__all__ = [
    "looks_normalised",
    "native_frame_read",
    "read_native",
    "SELF_IDENTIFYING",
    "PROPOSAL_SCHEMA",
    "VERDICT_SCHEMA",
    "ANALYSIS_SCHEMA",
    "POINTS_SCHEMA",
    "extract_json",
    "parse_proposal",
    "parse_verdict",
    "parse_analysis",
    "parse_points",
]

_NUM = {"type": "number"}
_PAIRS = {"type": "array", "items": {"type": "array", "items": _NUM}}

PROPOSAL_SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {
        "reasoning": {"type": "string"},
        "center_coordinates": _PAIRS,
        "semi_axes_lengths": _PAIRS,
        "angle": {"type": "array", "items": _NUM},
    },
    "required": ["reasoning", "center_coordinates", "semi_axes_lengths", "angle"],
    "additionalProperties": False,
}
VERDICT_SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {
        "reasoning": {"type": "string"},
        "judgment": {"type": "string", "enum": ["pass", "fail"]},
    },
    "required": ["reasoning", "judgment"],
    "additionalProperties": False,
}
ANALYSIS_SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {
        "reasoning": {"type": "string"},
        "multi_hop": {"type": "boolean"},
        "needs_distance": {"type": "boolean"},
        "object_phrases": {"type": "array", "items": {"type": "string"}},
        "segments": {"type": "array", "items": {"type": "string"}},
    },
    "required": ["reasoning", "multi_hop", "needs_distance", "object_phrases", "segments"],
    "additionalProperties": False,
}
POINTS_SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {"reasoning": {"type": "string"}, "points": _PAIRS},
    "required": ["reasoning", "points"],
    "additionalProperties": False,
}

_THINK = re.compile(r"<think>.*?(?:</think>|$)", re.DOTALL | re.IGNORECASE)
_MAX_ELLIPSES = 16
_MAX_POINTS = 64


def extract_json(text: str | dict[str, Any], keys: tuple[str, ...] = ()) -> dict[str, Any]:
    """The JSON object in a model's answer.

    Accepts a bare object, an object in a ```json fence, or an object embedded in
    prose, after dropping any ``<think>...</think>``. Of several objects, the answer is
    the last one that holds ``keys[0]`` (the key the prompt asks for), else the last one
    that holds any of ``keys`` (its aliases), else the first: a model that works in
    steps writes the objects it found first ("step (i): {"object": "plate", "center":
    ...}") and its answer, or a corrected answer, last. Raises :class:`ParseError`
    saying whether the JSON was missing or truncated.
    """
    if isinstance(text, dict):
        return text
    if not isinstance(text, str):
        raise ParseError(f"expected the model's answer as text, got {type(text).__name__}")
    # open reasoning models (Qwen3, DeepSeek-R1) may prefix their thinking
    s = _THINK.sub("", text).strip()
    if not s:
        if text.strip():
            raise ParseError(
                "the model's answer was empty after its thinking (<think> not closed: "
                "raise max_completion_tokens)"
            )
        raise ParseError("the model's answer was empty")
    try:
        whole = json.loads(s)
    except (json.JSONDecodeError, RecursionError):
        whole = None
    if isinstance(whole, dict):
        return whole
    # every top-level object in the text, in order (one in a ```json fence too)
    found: list[dict[str, Any]] = []
    decoder = json.JSONDecoder()
    i = 0
    while i < len(s):
        if s[i] != "{":
            i += 1
            continue
        try:
            value, end = decoder.raw_decode(s, i)
        except (json.JSONDecodeError, RecursionError):
            i += 1
            continue
        if isinstance(value, dict):
            found.append(value)
            i = end  # the objects nested in it are its own
        else:
            i += 1
    if found:
        for wanted in (keys[:1], keys):
            holding = [d for d in found if any(k in d for k in wanted)]
            if holding:
                return holding[-1]
        return found[0]
    if "{" in s:
        raise ParseError(
            "the model's answer holds a JSON object that does not parse (truncated or "
            f"malformed): {_clip(s)}"
        )
    raise ParseError(f"the model's answer holds no JSON object: {_clip(s)}")


POINT_RADIUS_FRACTION = 0.05  # one native point -> a circle of 5% of the shorter side

#: Native forms that name their family, each with the frame its family documents
#: (:mod:`.native`): an answer in one of them is read in that frame even when the profile
#: does not list the form (a model behind an alias, or the ``generic`` profile), with a
#: warning, rather than refused or read as pixels. Qwen's ``bbox_2d`` (pixels for
#: Qwen2.5-VL, 0-1000 for Qwen3-VL) and bare lists (0-1 for LLaVA, 0-1000 for CogVLM)
#: do not say their frame and are not here.
SELF_IDENTIFYING: dict[str, str] = {
    "qwen2": "0-1000",
    "internvl": "0-1000",
    "glm": "0-1000",
    "deepseek": "0-999",
    "tagged": "0-1000",
    "paligemma": "0-1024:yx",
    "florence": "0-1000",
    "molmo": "0-100",
    "gemini": "0-1000:yx",
}


_WARNED: set[str] = set()


def read_native(
    answer: str | dict[str, Any], forms: tuple[str, ...], frame: CoordinateFrame
) -> tuple[NativeAnswer, CoordinateFrame] | None:
    """The native boxes and points of ``answer`` and the frame to read them in: the
    profile's ``forms`` in ``frame`` first, then any :data:`SELF_IDENTIFYING` form in
    its family's own frame (logged); ``None`` when there is none."""
    if not isinstance(answer, str):
        return None
    if forms:
        native = parse_native(answer, forms, frame)
        if native:
            return native, frame
    for form, own in SELF_IDENTIFYING.items():
        if form in forms:
            continue
        native = parse_native(answer, (form,), parse_frame(own))
        if native:
            if form not in _WARNED:  # once per form and process: every answer would repeat it
                _WARNED.add(form)
                log.warning(
                    "the model answered in %s's own form (%s); read it in that family's frame "
                    "%s (name the model's profile with --profile to say so)",
                    form,
                    native.form,
                    own,
                )
            return native, parse_frame(own)
    for form in ("qwen", "lists"):  # frames that differ within the family: only 0-1 is sure
        if form in forms or _own_json_attempt(answer):
            continue
        native = parse_native(answer, (form,), parse_frame("normalized"))
        if native and _all_fractions(native):
            return native, parse_frame("normalized")
    return None


#: the native forms whose frame differs within their family, and what to name instead
_AMBIGUOUS = {
    "qwen": "Qwen's bbox_2d / point_2d, in pixels for Qwen2.5-VL and 0-1000 for Qwen3-VL "
    "(--profile qwen2.5-vl or qwen3-vl)",
    "lists": "bare [x1, y1, x2, y2] lists, 0-1 for LLaVA and 0-1000 for CogVLM "
    "(--profile llava or cogvlm)",
}


def _ambiguous_native(answer: str | dict[str, Any], forms: tuple[str, ...]) -> ParseError | None:
    """A :class:`ParseError` naming the family form ``answer`` is in when that form does
    not say its frame (:data:`_AMBIGUOUS`) and the profile does not list it."""
    if not isinstance(answer, str) or _own_json_attempt(answer):
        return None
    for form, what in _AMBIGUOUS.items():
        if form not in forms and parse_native(answer, (form,), parse_frame("pixel")):
            return ParseError(
                f"the answer is a box in {what}, and which frame it is in cannot be told; "
                "answer with center_coordinates and semi_axes_lengths in the picture's "
                "pixels (c2fspace users: name the profile, or run `c2fspace vlm check`)"
            )
    return None


def _native_or_raise(
    answer: str | dict[str, Any],
    forms: tuple[str, ...],
    frame: CoordinateFrame,
    exc: ParseError,
) -> tuple[NativeAnswer, CoordinateFrame]:
    """:func:`read_native`'s boxes and frame, else raise: the form that does not say its
    frame when the answer is in one (:func:`_ambiguous_native`), else ``exc`` (our JSON's
    own problem)."""
    found = read_native(answer, forms, frame)
    if found is not None:
        return found
    ambiguous = _ambiguous_native(answer, forms)
    if ambiguous is not None:
        raise ambiguous from exc
    raise exc


def _own_json_attempt(text: str) -> bool:
    """``text`` names our answer's fields (a truncated or malformed answer of ours, whose
    number lists are not a family's boxes)."""
    return bool(re.search(r"center_coordinates|semi_axes|\"points\"|\"judgment\"", text))


def _all_fractions(native: NativeAnswer) -> bool:
    nums = [v for b in native.boxes for v in b] + [v for p in native.points for v in p]
    return bool(nums) and all(0.0 <= v <= 1.0 for v in nums) and any(0.0 < v < 1.0 for v in nums)


def native_frame_read(answer: str | dict[str, Any], forms: tuple[str, ...]) -> str | None:
    """The frame :func:`read_native` reads ``answer`` in when it is a self-identifying
    form the profile's ``forms`` do not list, else ``None`` (for the exchange record)."""
    if not isinstance(answer, str):
        return None
    try:
        data = extract_json(answer, (*_CENTRE_KEYS, "points"))
        if any(k in data for k in ("center_coordinates", "centers", "center", "centre", "points")):
            return None  # our own answer: read as asked
    except ParseError:
        pass
    asked = parse_frame("pixel")
    found = read_native(answer, forms, asked)
    return None if found is None or found[1] is asked else found[1].name


#: a proposal's centre key as the prompt asks for it, then the aliases read
_CENTRE_KEYS = ("center_coordinates", "centers", "center", "centre")


def parse_proposal(
    answer: str | dict[str, Any],
    shape: tuple[int, int],
    frame: str | CoordinateFrame = "pixel",
    layout: GridLayout | None = None,
    forms: tuple[str, ...] = (),
) -> list[Ellipse]:
    """A proposal answer -> ellipses in original-image pixels.

    Args:
        answer: the model's text (or its already-decoded JSON object).
        shape: the original image's (H, W); centres must lie inside it.
        frame: the frame the model answers in (see :mod:`.frames`).
        layout: the sent picture's layout (needed by non-pixel frames).
        forms: native answer forms to accept when our JSON is not there.
    """
    frame = parse_frame(frame)
    h, w = int(shape[0]), int(shape[1])
    layout = layout or GridLayout(h, w, 0, 0, h, w, step=0)
    try:
        data = extract_json(answer, _CENTRE_KEYS)
        if not any(k in data for k in _CENTRE_KEYS):
            _field(data, "center_coordinates")  # raises, naming the keys it has
    except ParseError as exc:
        native, native_frame = _native_or_raise(answer, forms, frame, exc)
        return _native_ellipses(native, (h, w), native_frame, layout)
    centres = _pairs(_field(data, "center_coordinates", ("centers", "center", "centre")), "center")
    centres = [frame.order(x, y) for x, y in centres]
    axes = _pairs(_field(data, "semi_axes_lengths", ("semi_axes", "axes")), "semi_axes_lengths")
    raw_angles = _field(data, "angle", ("angles",), default=None)
    if raw_angles is None:
        angles = [0.0] * len(centres)
    else:
        angles = [_number(v, "angle") for v in _as_list(raw_angles)]
    if not centres:
        raise ParseError("the proposal holds no ellipse (center_coordinates is empty)")
    if len(centres) > _MAX_ELLIPSES:
        raise ParseError(
            f"the proposal holds {len(centres)} ellipses; give at most {_MAX_ELLIPSES}"
        )
    if not len(centres) == len(axes) == len(angles):
        raise ParseError(
            "center_coordinates, semi_axes_lengths and angle must have one entry per ellipse; "
            f"got {len(centres)}, {len(axes)} and {len(angles)}"
        )
    if frame.kind in ("pixel", "picture") and _normalised(centres, axes):
        # every number in [0, 1]: a model answering in its own 0-1 frame (a region a
        # pixel wide is no answer); read them over the picture sent
        log.warning(
            "the model gave every coordinate in [0, 1] though pixels were asked; read "
            "them as fractions of the picture (set --coordinate-frame normalized to say so)"
        )
        frame = parse_frame("normalized" + (":yx" if frame.yx else ""))
    out = []
    for i, ((cx, cy), (a, b), ang) in enumerate(zip(centres, axes, angles, strict=True)):
        if a <= 0 or b <= 0:
            raise ParseError(f"ellipse {i}: semi-axes must be positive, got [{a:g}, {b:g}]")
        try:
            e = frame.ellipse_to_pixels(cx, cy, a, b, ang, layout)
        except GeometryError as exc:
            raise ParseError(f"ellipse {i}: {exc}") from exc
        out.append(_inside(e, i, h, w))
    return out


def _normalised(centres: list[tuple[float, float]], axes: list[tuple[float, float]]) -> bool:
    """Every centre and semi-axis number lies in [0, 1], and one is not 0 or 1: an answer
    in fractions of the picture, not pixels."""
    nums = [v for pair in (*centres, *axes) for v in pair]
    return bool(nums) and all(0.0 <= v <= 1.0 for v in nums) and any(0.0 < v < 1.0 for v in nums)


def looks_normalised(answer: str | dict[str, Any]) -> bool:
    """The proposal ``answer`` gives every coordinate in [0, 1] (see :func:`parse_proposal`)."""
    try:
        data = extract_json(answer, _CENTRE_KEYS)
        centres = _pairs(_field(data, "center_coordinates", ("centers", "center", "centre")), "c")
        axes = _pairs(_field(data, "semi_axes_lengths", ("semi_axes", "axes")), "a")
    except ParseError:
        return False
    return _normalised(centres, axes)


def _inside(e: Ellipse, i: int, h: int, w: int) -> Ellipse:
    """``e`` when its centre lies in the (H, W) image and its semi-axes are at most the
    image's diagonal (a longer one would make the region the whole image: 1e9 from a
    confused model); else :class:`ParseError` (re-ask) saying which."""
    if not (0.0 <= e.cx <= w - 1 and 0.0 <= e.cy <= h - 1):
        raise ParseError(
            f"ellipse {i}: centre ({e.cx:.1f}, {e.cy:.1f}) lies outside the image "
            f"(x in 0..{w - 1}, y in 0..{h - 1} pixels)"
        )
    diagonal = math.hypot(w, h)
    if e.a > diagonal:
        raise ParseError(
            f"ellipse {i}: semi-axes [{e.a:.4g}, {e.b:.4g}] px are longer than the image's "
            f"diagonal ({diagonal:.0f} px), so the region would be the whole image; "
            f"give each semi-axis in pixels, at most {diagonal:.0f}"
        )
    return e


def _native_ellipses(
    native: NativeAnswer, shape: tuple[int, int], frame: CoordinateFrame, layout: GridLayout
) -> list[Ellipse]:
    """Native boxes / points (frame units, (x, y)) -> ellipses in original pixels."""
    h, w = shape
    out = []
    try:
        for i, (x1, y1, x2, y2) in enumerate(native.boxes[:_MAX_ELLIPSES]):
            p = frame.point_to_pixels(x1, y1, layout)
            q = frame.point_to_pixels(x2, y2, layout)
            a, b = abs(q[0] - p[0]) / 2.0, abs(q[1] - p[1]) / 2.0
            if a <= 0 or b <= 0:
                raise ParseError(f"box {i}: it has no area ({x1:g}, {y1:g}, {x2:g}, {y2:g})")
            e = Ellipse.normalised((p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0, a, b, 0.0)
            out.append(_inside(e, i, h, w))
        if native.points and not native.boxes:
            pts = np.array([frame.point_to_pixels(x, y, layout) for x, y in native.points])
            out.append(_inside(_points_ellipse(pts, (h, w)), 0, h, w))
    except GeometryError as exc:
        raise ParseError(f"native {native.form} answer: {exc}") from exc
    return out


def _points_ellipse(pts: np.ndarray, shape: tuple[int, int]) -> Ellipse:
    """Ellipse through points (N, 2) (x, y) original pixels (see the module docstring)."""
    floor = POINT_RADIUS_FRACTION * min(shape)
    centre = pts.mean(axis=0)
    if len(pts) < 2:
        return Ellipse.normalised(float(centre[0]), float(centre[1]), floor, floor, 0.0)
    cov = np.cov(pts.T, bias=True)
    evals, evecs = np.linalg.eigh(cov)
    minor, major = (math.sqrt(2.0 * max(float(v), 0.0)) for v in evals)
    ang = math.degrees(math.atan2(evecs[1, 1], evecs[0, 1]))
    return Ellipse.normalised(
        float(centre[0]), float(centre[1]), max(major, 1.0), max(minor, 1.0), ang
    )


def parse_verdict(answer: str | dict[str, Any]) -> Verdict:
    """A validator answer -> :class:`Verdict` (``judgment`` must be "pass" or "fail")."""
    data = extract_json(answer, ("judgment", "verdict", "decision", "result"))
    judgment = _field(data, "judgment", ("verdict", "decision", "result"))
    if isinstance(judgment, bool):
        passed = judgment
    elif isinstance(judgment, str) and judgment.strip().lower() in ("pass", "passed", "yes"):
        passed = True
    elif isinstance(judgment, str) and judgment.strip().lower() in ("fail", "failed", "no"):
        passed = False
    else:
        raise ParseError(f'judgment must be "pass" or "fail", got {judgment!r}')
    reasoning = data.get("reasoning", "")
    return Verdict(passed=passed, reasoning=str(reasoning).strip(), queried=True)


def parse_analysis(answer: str | dict[str, Any]) -> InstructionAnalysis:
    """An instruction-analysis answer -> :class:`InstructionAnalysis`."""
    data = extract_json(answer, ("multi_hop", "multihop", "needs_distance"))
    multi = _boolean(_field(data, "multi_hop", ("multihop",)), "multi_hop")
    dist = _boolean(_field(data, "needs_distance", ("distance",)), "needs_distance")
    phrases = _strings(data.get("object_phrases", []), "object_phrases")
    segments = _strings(data.get("segments", []), "segments")
    return InstructionAnalysis(
        multi_hop=multi,
        needs_distance=dist,
        object_phrases=tuple(phrases),
        segments=tuple(segments),
    )


def parse_points(
    answer: str | dict[str, Any],
    shape: tuple[int, int],
    frame: str | CoordinateFrame = "pixel",
    layout: GridLayout | None = None,
    forms: tuple[str, ...] = (),
) -> np.ndarray:
    """A points answer -> float64 (N, 2) array of (x, y) original-image pixels, N >= 1.

    Native forms (``forms``) count too: points as they are, boxes by their centres.
    Points outside the image are dropped; none left inside raises :class:`ParseError`.
    """
    frame = parse_frame(frame)
    h, w = int(shape[0]), int(shape[1])
    layout = layout or GridLayout(h, w, 0, 0, h, w, step=0)
    try:
        data = extract_json(answer, ("points", "point"))
        pts = _pairs(_field(data, "points", ("point",)), "points")
        pts = [frame.order(x, y) for x, y in pts]
    except ParseError as exc:
        native, frame = _native_or_raise(answer, forms, frame, exc)
        pts = list(native.points) + [
            ((x1 + x2) / 2.0, (y1 + y2) / 2.0) for x1, y1, x2, y2 in native.boxes
        ]
    if not pts:
        raise ParseError("the answer holds no point")
    pts = pts[:_MAX_POINTS]
    conv = np.array([frame.point_to_pixels(x, y, layout) for x, y in pts], dtype=np.float64)
    inside = (conv[:, 0] >= 0) & (conv[:, 0] <= w - 1) & (conv[:, 1] >= 0) & (conv[:, 1] <= h - 1)
    if not inside.any():
        raise ParseError(
            f"every point lies outside the image (x in 0..{w - 1}, y in 0..{h - 1} pixels)"
        )
    return conv[inside]


# ----------------------------------------------------------------------------- helpers


def _field(data: dict[str, Any], key: str, aliases: tuple[str, ...] = (), **kw: Any) -> Any:
    for k in (key, *aliases):
        if k in data:
            return data[k]
    if "default" in kw:
        return kw["default"]
    raise ParseError(
        f"the answer has no {key!r} field (keys: {', '.join(map(str, data)) or 'none'})"
    )


def _as_list(value: Any) -> list[Any]:
    return list(value) if isinstance(value, list | tuple) else [value]


def _number(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParseError(f"{name} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ParseError(f"{name} must be finite, got {value!r}")
    return v


def _pairs(value: Any, name: str) -> list[tuple[float, float]]:
    """``[[x, y], ...]`` or a single ``[x, y]`` -> list of float pairs."""
    if not isinstance(value, list | tuple):
        raise ParseError(f"{name} must be a list of [x, y] pairs, got {value!r}")
    if len(value) == 2 and all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in value
    ):
        value = [value]
    out = []
    for item in value:
        if isinstance(item, dict):
            item = [item.get("x"), item.get("y")] if "x" in item else list(item.values())
        if not isinstance(item, list | tuple) or len(item) != 2:
            raise ParseError(f"{name}: each entry must be a pair [x, y], got {item!r}")
        out.append((_number(item[0], name), _number(item[1], name)))
    return out


def _boolean(value: Any, name: str) -> bool:
    if isinstance(value, bool):
        return value
    if isinstance(value, str) and value.strip().lower() in ("true", "yes"):
        return True
    if isinstance(value, str) and value.strip().lower() in ("false", "no"):
        return False
    raise ParseError(f"{name} must be true or false, got {value!r}")


def _strings(value: Any, name: str) -> list[str]:
    if isinstance(value, str):
        return [value.strip()] if value.strip() else []
    if not isinstance(value, list | tuple):
        raise ParseError(f"{name} must be a list of strings, got {value!r}")
    return [str(v).strip() for v in value if str(v).strip()]


def _clip(s: str, n: int = 160) -> str:
    s = " ".join(s.split())
    return s if len(s) <= n else s[: n - 3] + "..."
