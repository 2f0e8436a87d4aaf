"""Model profiles: what each model family needs to be asked right and understood right.

A profile fixes, for one family of models, the coordinate frame (and axis order)
its documentation says it answers in, the picture size its server takes without
shrinking it further, the name of the token-budget parameter, whether it is a
reasoning model (no temperature; ``reasoning_effort``), whether its servers take
``response_format={"type": "json_schema"}``, and the native answer forms to
accept besides our JSON (:mod:`.native`). :func:`resolve_profile` picks one from
the model name; ``--profile`` overrides it (a deployment alias such as
``my-o4-mini`` needs ``--profile openai-reasoning``).

Sources (cited in ``docs/vlm.md`` and in the tests that script each family):

- Qwen2.5-VL answers ``bbox_2d`` / ``point_2d`` in absolute pixels of the picture
  after ``smart_resize`` (QwenLM/Qwen2.5-VL cookbooks/spatial_understanding.ipynb;
  ``qwen-vl-utils/.../vision_process.py``: factor 28, min_pixels 3136, max_pixels
  12845056 with the checkpoint's preprocessor_config.json, which vLLM loads; Ollama's
  qwen25vl engine caps at 28*28*1280 = 1003520 (May-Dec 2025) and 2<<20 (Dec 2025-May
  2026)). We send at most 1003520 px with both sides multiples of 28, so the
  server's resize is the identity under every one of these backends.
- Gemini: ``box_2d`` = [y_min, x_min, y_max, x_max] and ``point`` = [y, x], both
  0-1000 over the image (Vertex AI bounding-box-detection doc; google-gemini
  cookbook Spatial_understanding.ipynb; Robotics-ER pointing prompt). Larger
  images are scaled to fit 3072 x 3072 (Firebase/Vertex input-file-requirements).
- Qwen3-VL: ``bbox_2d`` / ``point_2d`` again, but relative, 0-1000 over the image
  ("Qwen3-VL's default coordinate system has been changed from the absolute
  coordinates used in Qwen2.5-VL to relative coordinates ranging from 0 to 1000", the
  Qwen3-VL 2d_grounding cookbook, quoted in QwenLM/Qwen3-VL issue #1741). Qwen-VL and
  Qwen2-VL: ``<|box_start|>(x1,y1),(x2,y2)<|box_end|>``, 0-1000 (issues #189, #663).
  InternVL: ``<box>[[x1, y1, x2, y2]]</box>``, 0-1000 (InternVL chat data format;
  OpenGVLab/InternVL #227, #1016). Kimi-VL: ``bbox_2d`` in 0-1 (MoonshotAI/Kimi-VL #56).
- Molmo: ``<point x="61.5" y="40.6" alt="...">`` / ``<points x1=.. y1=.. ...>`` in
  percent (0-100) of the image (allenai/molmo olmo/data/data_formatter.py and
  olmo/util.py extract_points).
- GLM-V (GLM-4.1V, 4.5V, 4.6V): relative 0-1000 over the image, boxes ``[[x1, y1, x2,
  y2], ...]`` inside ``<|begin_of_box|>...<|end_of_box|>`` (zai-org/GLM-V
  skills/glmv-grounding/SKILL.md: "x=round(x_pixel/W*1000)").
- DeepSeek-VL2: ``<|ref|>..<|/ref|><|det|>[[x1, y1, x2, y2]]<|/det|>``, 0-999
  (roboflow/supervision ``from_deepseek_vl_2`` divides by 999).
- MiniCPM-V / MiniCPM-o: ``<ref>..</ref><box>x1 y1 x2 y2</box>``, 0-1000 (OpenBMB/MiniCPM-V
  issues #772, #982). Doubao / Seed-VL: ``<bbox>x1 y1 x2 y2</bbox>``, 0-1000.
- PaliGemma: ``<locYYYY><locXXXX><locYYYY><locXXXX>``, bins of 1/1024, y first;
  Florence-2: ``<loc_X>`` bins of 1/1000, x first (supervision ``from_paligemma``,
  ``from_florence_2``).
- CogVLM / CogAgent: ``[[x0,y0,x1,y1]]`` with three-digit 0-999 numbers over the image;
  LLaVA (1.5, NeXT, OneVision): boxes as fractions ``[0.12, 0.34, 0.56, 0.78]``.
- Llama 3.2 Vision: tiles of 560 px, at most 4 (MllamaImageProcessor
  ``max_image_tiles: 4``); Meta documents no grounding frame, so it reads the
  grid's tick labels like OpenAI's models.
- OpenAI: ``detail: high`` pictures are fitted into 2048 x 2048, then the short
  side to 768 px (OpenAI vision guide); reasoning models (o-series, gpt-5) reject
  ``max_tokens`` with HTTP 400 "Use 'max_completion_tokens' instead".
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from c2fspace.core.errors import ConfigError, VLMResponseError
from c2fspace.reasoning.visual_prompt import PictureLimits

__all__ = [
    "ModelProfile",
    "PROFILES",
    "PROFILE_NAMES",
    "resolve_profile",
    "profile_for_model",
    "smart_resize",
    "is_reasoning_model",
]

QWEN_FACTOR = 28
QWEN_MIN_PIXELS = 4 * 28 * 28  # 3136
QWEN_MAX_PIXELS_VLLM = 16384 * 28 * 28  # 12845056, the checkpoint's preprocessor_config
QWEN_MAX_PIXELS_OLLAMA_2025 = 28 * 28 * 1280  # 1003520
QWEN_MAX_PIXELS_OLLAMA_2026 = 2 << 20  # 2097152
QWEN_SEND_MAX_PIXELS = QWEN_MAX_PIXELS_OLLAMA_2025  # the smallest cap of them all


def smart_resize(
    height: int,
    width: int,
    factor: int = QWEN_FACTOR,
    min_pixels: int = QWEN_MIN_PIXELS,
    max_pixels: int = QWEN_MAX_PIXELS_VLLM,
) -> tuple[int, int]:
    """Qwen2.5-VL's resize rule (qwen_vl_utils.vision_process.smart_resize, literal):
    returns ``(h_bar, w_bar)``, both multiples of ``factor``, area within the bounds.
    Python's ``round`` (banker's rounding), as the original."""
    if max(height, width) / max(min(height, width), 1) > 200:
        raise VLMResponseError(f"aspect ratio of {width}x{height} is over 200 (Qwen's limit)")
    h_bar = max(factor, round(height / factor) * factor)
    w_bar = max(factor, round(width / factor) * factor)
    if h_bar * w_bar > max_pixels:
        beta = math.sqrt((height * width) / max_pixels)
        h_bar = math.floor(height / beta / factor) * factor
        w_bar = math.floor(width / beta / factor) * factor
    elif h_bar * w_bar < min_pixels:
        beta = math.sqrt(min_pixels / (height * width))
        h_bar = math.ceil(height * beta / factor) * factor
        w_bar = math.ceil(width * beta / factor) * factor
    return h_bar, w_bar


@dataclass(frozen=True)
class ModelProfile:
    """One model family's conventions (see the module docstring).

    Attributes:
        name: the profile's name (``--profile``).
        patterns: regular expressions matched against the lower-cased model name
            (provider prefix such as ``openai/`` dropped).
        frame: the default coordinate frame (:func:`~.frames.parse_frame` syntax).
        picture: the size limits of the picture we send.
        token_parameter: ``"max_completion_tokens"`` or ``"max_tokens"``.
        reasoning: a reasoning model: no temperature, ``reasoning_effort`` accepted.
        reasoning_effort: default effort (None: the server's default).
        json_schema: its servers take ``response_format`` json_schema.
        native_forms: native answer forms accepted (:data:`~.native.NATIVE_FORMS`).
        server_max_pixels: Qwen's max_pixels on the server (for the ``resized`` frame).
        note: one line on where the conventions come from.
    """

    name: str
    patterns: tuple[str, ...]
    frame: str
    picture: PictureLimits
    token_parameter: str = "max_tokens"
    reasoning: bool = False
    reasoning_effort: str | None = None
    json_schema: bool = True
    native_forms: tuple[str, ...] = ()
    server_max_pixels: int | None = None
    note: str = ""

    def matches(self, model: str) -> bool:
        base = model.rsplit("/", 1)[-1].strip().lower()
        return any(re.search(p, base) for p in self.patterns)

    def server_size(self, width: int, height: int) -> tuple[int, int]:
        """The (W, H) the server resizes a ``width`` x ``height`` picture to."""
        if self.server_max_pixels is None:
            return int(width), int(height)
        h, w = smart_resize(int(height), int(width), max_pixels=self.server_max_pixels)
        return w, h

    def to_dict(self) -> dict[str, object]:
        return {
            "name": self.name,
            "frame": self.frame,
            "picture": self.picture.to_dict(),
            "token_parameter": self.token_parameter,
            "reasoning": self.reasoning,
            "reasoning_effort": self.reasoning_effort,
            "json_schema": self.json_schema,
            "native_forms": list(self.native_forms),
            "server_max_pixels": self.server_max_pixels,
        }


_OPENAI_PICTURE = PictureLimits(max_side=2048, max_short_side=768)

PROFILES: dict[str, ModelProfile] = {
    p.name: p
    for p in (
        ModelProfile(
            "openai-reasoning",
            (r"^o\d+(?!.*chat)", r"^gpt-5(?!.*chat)"),
            frame="pixel",
            picture=_OPENAI_PICTURE,
            token_parameter="max_completion_tokens",
            reasoning=True,
            note="OpenAI o-series / gpt-5: max_completion_tokens, reasoning_effort; reads ticks",
        ),
        ModelProfile(
            "openai-chat",
            (r"^gpt-4", r"^gpt-3\.5", r"^chatgpt", r"^gpt-5.*chat"),
            frame="pixel",
            picture=_OPENAI_PICTURE,
            token_parameter="max_completion_tokens",
            note="OpenAI chat models: temperature 0; reads the grid's tick labels",
        ),
        ModelProfile(
            "qwen2.5-vl",
            (r"qwen2\.?5[-_ .]?vl", r"qwen25vl"),
            frame="resized",
            picture=PictureLimits(
                max_side=4096, max_pixels=QWEN_SEND_MAX_PIXELS, multiple_of=QWEN_FACTOR
            ),
            native_forms=("qwen",),
            server_max_pixels=QWEN_MAX_PIXELS_VLLM,
            note="bbox_2d/point_2d in pixels of the smart_resize'd picture (vLLM, Ollama)",
        ),
        ModelProfile(
            "qwen3-vl",
            (r"qwen3[-_ .]?vl",),
            frame="0-1000",
            picture=PictureLimits(max_side=2048),
            native_forms=("qwen",),
            note="bbox_2d/point_2d relative, 0-1000 over the picture (not Qwen2.5-VL's pixels)",
        ),
        ModelProfile(
            "qwen2-vl",
            (r"qwen2[-_ ]vl", r"^qwen[-_ ]vl[-_ ]chat"),
            frame="0-1000",
            picture=PictureLimits(max_side=2048),
            native_forms=("qwen2", "qwen", "qwen2-bare"),
            note="<|box_start|>(x1,y1),(x2,y2)<|box_end|>, 0-1000 over the picture",
        ),
        ModelProfile(
            "internvl",
            (r"internvl",),
            frame="0-1000",
            picture=PictureLimits(max_side=2048),
            native_forms=("internvl", "lists"),
            note="<ref>..</ref><box>[[x1, y1, x2, y2]]</box>, 0-1000 over the picture",
        ),
        ModelProfile(
            "kimi-vl",
            (r"kimi[-_ ]?vl",),
            frame="normalized",
            picture=PictureLimits(max_side=2048),
            native_forms=("qwen",),
            note="bbox_2d in 0-1 over the picture (MoonshotAI/Kimi-VL issue #56)",
        ),
        ModelProfile(
            "gemini",
            (r"gemini",),
            frame="0-1000:yx",
            picture=PictureLimits(max_side=3072),
            native_forms=("gemini",),
            note="box_2d [ymin, xmin, ymax, xmax] and point [y, x], 0-1000",
        ),
        ModelProfile(
            "molmo",
            (r"molmo",),
            frame="0-100",
            picture=PictureLimits(max_side=1536),
            json_schema=False,
            native_forms=("molmo",),
            note='<point x="" y=""> / <points x1="" y1="" ...> in percent of the picture',
        ),
        ModelProfile(
            "glm-v",
            (r"glm-?\d+(\.\d+)?v", r"glm-?4v"),
            frame="0-1000",
            picture=PictureLimits(max_side=2048),
            native_forms=("glm", "qwen", "lists"),
            note="<|begin_of_box|>[[x1, y1, x2, y2]]<|end_of_box|>, 0-1000 over the picture",
        ),
        ModelProfile(
            "deepseek-vl",
            (r"deepseek[-_ ]?vl",),
            frame="0-999",
            picture=PictureLimits(max_side=2048),
            json_schema=False,
            native_forms=("deepseek", "lists"),
            note="<|det|>[[x1, y1, x2, y2]]<|/det|>, 0-999 over the picture",
        ),
        ModelProfile(
            "minicpm-v",
            (r"minicpm[-_ ]?[vo]",),
            frame="0-1000",
            picture=PictureLimits(max_side=1792),
            native_forms=("tagged", "tagged-bare"),
            note="<box>x1 y1 x2 y2</box>, 0-1000 over the picture",
        ),
        ModelProfile(
            "doubao-vision",
            (r"doubao", r"seed[-_ .]?\d(\.\d+)?[-_ .]?vl"),
            frame="0-1000",
            picture=PictureLimits(max_side=2048),
            native_forms=("tagged", "tagged-bare"),
            note="<bbox>x1 y1 x2 y2</bbox>, 0-1000 over the picture",
        ),
        ModelProfile(
            "paligemma",
            (r"paligemma",),
            frame="0-1024:yx",
            picture=PictureLimits(max_side=896),
            json_schema=False,
            native_forms=("paligemma",),
            note="<locYYYY><locXXXX><locYYYY><locXXXX>, bins of 1/1024, y first",
        ),
        ModelProfile(
            "florence-2",
            (r"florence[-_ ]?2",),
            frame="0-1000",
            picture=PictureLimits(max_side=768),
            json_schema=False,
            native_forms=("florence",),
            note="<loc_x1><loc_y1><loc_x2><loc_y2>, bins of 1/1000",
        ),
        ModelProfile(
            "cogvlm",
            (r"cogvlm", r"cogagent"),
            frame="0-1000",
            picture=PictureLimits(max_side=1344),
            json_schema=False,
            native_forms=("lists",),
            note="[[x0,y0,x1,y1]], three-digit 0-999 over the picture",
        ),
        ModelProfile(
            "llava",
            (r"llava",),
            frame="normalized",
            picture=PictureLimits(max_side=1344),
            json_schema=False,
            native_forms=("lists",),
            note="boxes as fractions [x1, y1, x2, y2] of the picture",
        ),
        ModelProfile(
            "llama-vision",
            (r"llama[-_ .]?3\.2.*vision", r"llama.*vision", r"mllama"),
            frame="pixel",
            picture=PictureLimits(max_side=1120),
            note="no documented grounding frame; reads ticks; 4 tiles of 560 px",
        ),
        ModelProfile(
            "generic",
            (),
            frame="pixel",
            picture=PictureLimits(max_side=2048),
            note="any OpenAI-compatible model that reads the grid's tick labels",
        ),
    )
}
PROFILE_NAMES = tuple(PROFILES)


_REASONING_NAME = re.compile(r"^(o\d+|gpt-5)(?!.*chat)")


def is_reasoning_model(model: str) -> bool:
    """True for OpenAI reasoning models (o1, o3, o4-mini, gpt-5, ...; not gpt-5-chat).

    The provider prefix of names such as ``openai/o4-mini`` is ignored.
    """
    base = model.rsplit("/", 1)[-1].strip().lower()
    return _REASONING_NAME.match(base) is not None


def profile_for_model(model: str) -> ModelProfile:
    """The profile whose patterns match ``model`` (``generic`` if none does)."""
    for p in PROFILES.values():
        if p.patterns and p.matches(model):
            return p
    return PROFILES["generic"]


def resolve_profile(profile: str | ModelProfile | None, model: str) -> ModelProfile:
    """``profile`` by name (None or ``"auto"``: from the model name)."""
    if isinstance(profile, ModelProfile):
        return profile
    if profile is None or str(profile).strip().lower() in ("", "auto"):
        return profile_for_model(model)
    key = str(profile).strip().lower()
    if key not in PROFILES:
        raise ConfigError(
            f"unknown model profile {profile!r}; use one of {', '.join(PROFILE_NAMES)} or auto"
        )
    return PROFILES[key]
