"""Each model profile against a scripted server that answers in its family's documented
frame and form (tests/fake_openai.py cites the source of each convention).

The scene carries a pure-green mark where the region should go; the family model finds
it in the picture it receives (after its server's documented resize) and answers in its
own frame, so a wrong frame, axis order or picture map shows up as an error in pixels.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from c2fspace.core.errors import ConfigError, VLMResponseError
from c2fspace.core.scene import Scene, SceneObject
from c2fspace.reasoning.loop import CoarseReasoner, LoopConfig
from c2fspace.reasoning.visual_prompt import PictureLimits, fit_layout, render_picture
from c2fspace.reasoning.vlm import VLMBackend, VLMConfig
from c2fspace.reasoning.vlm import client as client_module
from c2fspace.reasoning.vlm.frames import parse_frame
from c2fspace.reasoning.vlm.messages import encode_image
from c2fspace.reasoning.vlm.profiles import (
    PROFILE_NAMES,
    PROFILES,
    QWEN_MAX_PIXELS_OLLAMA_2025,
    QWEN_MAX_PIXELS_OLLAMA_2026,
    QWEN_MAX_PIXELS_VLLM,
    profile_for_model,
    resolve_profile,
    smart_resize,
)
from fake_openai import FakeOpenAI, family_responder, images_of

# model name as users serve it -> (profile it must get, family its server answers as)
MODELS = {
    "o4-mini": ("openai-reasoning", "pixel"),
    "gpt-4o": ("openai-chat", "pixel"),
    "Qwen/Qwen2.5-VL-7B-Instruct": ("qwen2.5-vl", "qwen"),  # vLLM's name
    "qwen2.5vl:7b": ("qwen2.5-vl", "qwen"),  # Ollama's tag
    "gemini-2.5-flash": ("gemini", "gemini"),
    "allenai/Molmo-7B-D-0924": ("molmo", "molmo"),
    "llama3.2-vision:11b": ("llama-vision", "pixel"),
    "Qwen/Qwen3-VL-8B-Instruct": ("qwen3-vl", "qwen3"),  # relative 0-1000, unlike 2.5
    "qwen3-vl:8b": ("qwen3-vl", "qwen3"),
    "Qwen/Qwen2-VL-7B-Instruct": ("qwen2-vl", "qwen2"),
    "OpenGVLab/InternVL3-8B": ("internvl", "internvl"),
    "moonshotai/Kimi-VL-A3B-Instruct": ("kimi-vl", "kimi"),
    "zai-org/GLM-4.5V": ("glm-v", "glm"),
    "glm-4.1v-thinking-flash": ("glm-v", "glm"),
    "deepseek-ai/deepseek-vl2-small": ("deepseek-vl", "deepseek"),
    "openbmb/MiniCPM-V-4_5": ("minicpm-v", "minicpm"),
    "minicpm-v:8b": ("minicpm-v", "minicpm"),  # Ollama's tag
    "doubao-seed-1-6-vision-250815": ("doubao-vision", "doubao"),
    "google/paligemma2-10b-mix-448": ("paligemma", "paligemma"),
    "microsoft/Florence-2-large": ("florence-2", "florence"),
    "THUDM/cogvlm2-llama3-chat-19B": ("cogvlm", "cogvlm"),
    "llava:13b": ("llava", "llava"),
    "llava-hf/llava-onevision-qwen2-7b-ov-hf": ("llava", "llava"),
    "my-local-vlm": ("generic", "pixel"),
}
TARGET = (430.0, 260.0, 60.0, 45.0)  # cx, cy, a, b: original pixels


@pytest.fixture(autouse=True)
def _no_env(monkeypatch):
    monkeypatch.setattr(client_module, "_backoff_sleep", lambda s: None)
    monkeypatch.delenv("OPENAI_BASE_URL", raising=False)
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)


def marked_scene(h: int = 480, w: int = 640, target=TARGET) -> Scene:
    img = np.full((h, w, 3), 170, dtype=np.uint8)
    cx, cy, a, b = target
    cv2.ellipse(img, (round(cx), round(cy)), (round(a), round(b)), 0, 0, 360, (0, 255, 0), -1)
    mug = np.zeros((h, w), dtype=bool)
    mug[100:160, 80:140] = True
    img[mug] = (120, 60, 30)
    return Scene(img, [SceneObject(mug, "mug", id=1)])


def ground_with(model: str, family: str, target=TARGET, shape=(480, 640), **cfg):
    scene = marked_scene(*shape, target=target)
    with FakeOpenAI(responder=family_responder(family, target)) as server:
        backend = VLMBackend(VLMConfig(model=model, base_url=server.base_url, **cfg))
        region = CoarseReasoner(backend, LoopConfig(validate=False)).reason(scene, "there")
    (e,) = region.ellipses
    err = max(
        abs(e.cx - target[0]), abs(e.cy - target[1]), abs(e.a - target[2]), abs(e.b - target[3])
    )
    return err, region, server


@pytest.mark.parametrize("model", list(MODELS))
def test_every_profile_works_by_default_from_the_model_name(model):
    profile, family = MODELS[model]
    assert profile_for_model(model).name == profile
    err, region, server = ground_with(model, family)
    assert err <= 2.0, f"{model}: ellipse {err:.1f} px off"
    info = region.trace["backend_info"]
    assert info["profile"]["name"] == profile
    rec = next(r for r in region.trace["exchanges"] if "propose" in r["name"])
    assert rec["profile"] == profile
    frame = info["coordinate_frame"]["name"]
    assert rec["frame"] == frame or (frame == "resized" and rec["frame"].startswith("resized:"))


@pytest.mark.parametrize("model", ["Qwen/Qwen2.5-VL-7B-Instruct", "gemini-2.5-pro", "Molmo-7B-O"])
def test_native_frames_hold_on_a_large_photo(model):
    target = (2100.0, 1300.0, 300.0, 200.0)
    family = MODELS.get(
        model, (None, {"gemini-2.5-pro": "gemini", "Molmo-7B-O": "molmo"}.get(model))
    )[1]
    err, region, _ = ground_with(model, family, target=target, shape=(3024, 4032))
    rec = next(r for r in region.trace["exchanges"] if "propose" in r["name"])
    layout_scale = rec["picture"]["scale"]
    # one pixel of the picture the model sees is 1 / scale original pixels; Gemini's
    # integer 0-1000 numbers are coarser than that on a 3072 px picture
    unit = rec["picture"]["width"] / 1000 if family == "gemini" else 1.0
    tol = max(2.0, unit) / layout_scale
    assert err <= tol, f"{model}: {err:.1f} px off at scale {layout_scale}"


@pytest.mark.parametrize(
    "model, family, frame",
    [
        ("gemini-2.5-flash", "gemini", "0-1000:yx"),
        ("Qwen/Qwen2-VL-7B-Instruct", "qwen2", "0-1000"),
        ("google/paligemma2-10b-mix-448", "paligemma", "0-1024:yx"),
        ("moonshotai/Kimi-VL-A3B-Instruct", "kimi", "normalized"),
    ],
)
def test_a_family_form_is_read_in_its_own_frame_without_the_profile(model, family, frame):
    """Behind an alias (the generic profile, pixels), an answer in a form that names its
    family (box_2d, <|box_start|>, <locNNNN>) or is plainly in 0-1 is read in that frame,
    not as pixels of the picture, and the exchange record says which frame was read."""
    family = MODELS[model][1]
    err, region, _ = ground_with(model, family, profile="generic")
    assert err <= 2.0, f"{model}: ellipse {err:.1f} px off"
    rec = next(r for r in region.trace["exchanges"] if "propose" in r["name"])
    assert rec["frame_read"] == frame


def test_a_form_that_does_not_say_its_frame_is_refused_with_the_profiles_to_name():
    """Qwen's bbox_2d is pixels for Qwen2.5-VL and 0-1000 for Qwen3-VL: behind an alias it
    is refused (re-asked), never read as one of them, and the error names both."""
    with pytest.raises(VLMResponseError, match="qwen2.5-vl or qwen3-vl"):
        ground_with(
            "Qwen/Qwen3-VL-8B-Instruct", MODELS["Qwen/Qwen3-VL-8B-Instruct"][1], profile="generic"
        )


def test_profile_override_for_a_deployment_alias():
    with FakeOpenAI(responder=family_responder("pixel", TARGET)) as server:
        backend = VLMBackend(
            VLMConfig(
                model="my-o4-mini-deployment", base_url=server.base_url, profile="openai-reasoning"
            )
        )
        CoarseReasoner(backend, LoopConfig(validate=False)).reason(marked_scene(), "there")
    for req in server.requests:
        assert "max_tokens" not in req and "temperature" not in req
        assert req["max_completion_tokens"] > 0
    with pytest.raises(ConfigError, match="unknown model profile"):
        resolve_profile("qwen3", "m")


def test_a_reasoning_alias_without_profile_recovers_from_the_max_tokens_400():
    from fake_openai import Reply

    # the literal OpenAI error body quoted in ITSpecialist111/ai_automation_suggester#38
    msg = (
        "Unsupported parameter: 'max_tokens' is not supported with this model. "
        "Use 'max_completion_tokens' instead."
    )
    responder = family_responder("pixel", TARGET)

    def respond(request):
        if "max_tokens" in request:
            return Reply(status=400, content=msg)
        return responder(request)

    with FakeOpenAI(responder=respond) as server:
        backend = VLMBackend(VLMConfig(model="prod-reasoner", base_url=server.base_url))
        region = CoarseReasoner(backend, LoopConfig(validate=False)).reason(marked_scene(), "x")
    assert region.ellipses[0].cx == pytest.approx(TARGET[0])
    assert sum("max_tokens" in r for r in server.requests) == 1  # switched once, for good


@pytest.mark.parametrize(
    "max_pixels", [QWEN_MAX_PIXELS_VLLM, QWEN_MAX_PIXELS_OLLAMA_2025, QWEN_MAX_PIXELS_OLLAMA_2026]
)
@pytest.mark.parametrize("shape", [(240, 320), (480, 640), (800, 1280), (3024, 4032)])
def test_qwen_pictures_are_left_alone_by_every_servers_smart_resize(shape, max_pixels):
    """vLLM (12845056), Ollama 2025 (1003520) and Ollama 2026 (2097152) max_pixels all
    leave our picture as it is, so the resized frame is the picture's own pixels."""
    lay = fit_layout(shape, True, PROFILES["qwen2.5-vl"].picture)
    assert smart_resize(lay.prompt_height, lay.prompt_width, max_pixels=max_pixels) == (
        lay.prompt_height,
        lay.prompt_width,
    )


def test_smart_resize_matches_the_documented_rule():
    # worked example in the notes: 1280x800 -> 1288x812 under every backend above
    assert smart_resize(800, 1280) == (812, 1288)
    assert smart_resize(800, 1280, max_pixels=QWEN_MAX_PIXELS_OLLAMA_2025) == (784, 1260)
    assert smart_resize(10, 10) == (56, 56)  # min_pixels 3136 = 56 x 56


SIZES = [(240, 320), (480, 640), (768, 1024), (1080, 1920), (3024, 4032)]


@pytest.mark.parametrize("profile", PROFILE_NAMES)
@pytest.mark.parametrize("shape", SIZES)
def test_a_known_pixel_survives_the_round_trip(profile, shape):
    """A mark at a known original pixel is found where the layout says in the picture
    sent (within 1 px of the picture), the exact map back returns the pixel, and the
    model's answer rounded as the family writes numbers (integers; Molmo one decimal)
    maps back within half a frame unit."""
    h, w = shape
    p = PROFILES[profile]
    img = np.full((h, w, 3), 200, dtype=np.uint8)
    x, y = int(w * 0.37), int(h * 0.61)
    r = max(3, round(0.012 * max(h, w)))
    cv2.circle(img, (x, y), r, (0, 255, 0), -1)
    pic, lay = render_picture(img, None, True, p.picture)
    g = pic.astype(int)
    ys, xs = np.nonzero((g[..., 1] > 150) & (g[..., 0] < 110) & (g[..., 2] < 110))
    px, py = lay.to_prompt(x, y)
    assert abs(xs.mean() - px) <= 1.0 and abs(ys.mean() - py) <= 1.0
    frame = parse_frame(p.frame)
    if frame.needs_size:
        frame = frame.with_size(p.server_size(lay.prompt_width, lay.prompt_height))
    fx, fy = frame.point_from_pixels(x, y, lay)
    digits = {"scaled": 0 if frame.scale >= 1000 else 1}.get(frame.kind, 0)
    bx, by = frame.point_to_pixels(round(fx, digits), round(fy, digits), lay)
    ux, uy = frame._length_factors(lay)  # original pixels per frame unit
    tol = 0.5 * max(ux, uy) * 10.0**-digits + 1e-6
    assert abs(bx - x) <= tol and abs(by - y) <= tol
    exact = frame.point_to_pixels(fx, fy, lay)
    assert math.dist(exact, (x, y)) < 1e-6


@pytest.mark.parametrize("profile", PROFILE_NAMES)
def test_a_large_photo_is_sent_small_with_readable_labels(profile):
    """4032x3024: under 5 MB, and tick digits at least 12 px tall in the picture the
    model receives after its server's resize."""
    rng = np.random.default_rng(1)
    base = cv2.resize(rng.integers(0, 256, (189, 252, 3), dtype=np.uint8), (4032, 3024))
    photo = cv2.GaussianBlur(base, (0, 0), 3) // 2 + 60
    p = PROFILES[profile]
    pic, lay = render_picture(photo, None, True, p.picture)
    mime, data = encode_image(pic)
    assert len(data) < 5_000_000, f"{profile}: {len(data)} bytes ({mime})"
    worst, _ = render_picture(  # pure noise: the worst case for any codec
        rng.integers(0, 256, (3024, 4032, 3), dtype=np.uint8), None, True, p.picture
    )
    url_bytes = len(encode_image(worst)[1]) * 4 / 3  # as base64 in the data URL
    assert url_bytes < 5_000_000, f"{profile}: noise sent as {url_bytes:.0f} bytes"
    sw, sh = p.server_size(lay.prompt_width, lay.prompt_height)
    assert (sw, sh) == (lay.prompt_width, lay.prompt_height) or profile == "qwen2.5-vl"
    # digit height: ink rows in the bottom margin, in bands: tick marks, tick values,
    # the "x axis" label; the second band is the digits
    margin = pic[lay.offset_y + lay.image_height :, lay.offset_x :].astype(int).sum(axis=2)
    rows = np.nonzero((margin < 300).any(axis=1))[0]
    bands = np.split(rows, np.nonzero(np.diff(rows) > 1)[0] + 1)
    assert len(bands) >= 3, f"{profile}: {len(bands)} ink bands below the image"
    digits = bands[1]
    height = (digits[-1] - digits[0] + 1) * sh / lay.prompt_height
    assert height >= 12, f"{profile}: tick digits {height:.1f} px tall"


def test_picture_limits_are_kept():
    for p in PROFILES.values():
        for shape in SIZES:
            lay = fit_layout(shape, True, p.picture)
            assert max(lay.prompt_width, lay.prompt_height) <= p.picture.max_side
            if p.picture.max_pixels:
                assert lay.prompt_width * lay.prompt_height <= p.picture.max_pixels
            if p.picture.max_short_side:
                assert min(lay.prompt_width, lay.prompt_height) <= p.picture.max_short_side
            assert lay.prompt_width % p.picture.multiple_of == 0
    with pytest.raises(Exception, match="too small"):
        PictureLimits(max_side=10)


def test_the_prompt_states_the_size_of_the_picture_sent():
    with FakeOpenAI(responder=family_responder("pixel", TARGET)) as server:
        backend = VLMBackend(VLMConfig(model="gpt-4o", base_url=server.base_url))
        CoarseReasoner(backend, LoopConfig(validate=False)).reason(marked_scene(), "there")
    from fake_openai import decode_picture, text_of

    req = server.requests[-1]
    pic = decode_picture(images_of(req)[0])
    assert f"the picture you receive is {pic.shape[1]} x {pic.shape[0]} pixels" in text_of(req)
    assert "640 pixels wide and 480 pixels high" in text_of(req)


@pytest.mark.parametrize(
    "model, family, expected",
    [
        ("gemini-2.5-flash", "gemini", ['"center_coordinates": [[y, x]', '"box_2d"', "0-1000"]),
        ("Qwen/Qwen2.5-VL-7B-Instruct", "qwen", ['"bbox_2d"', "as you receive it"]),
        ("allenai/Molmo-7B-D-0924", "molmo", ["<points", "0-100"]),
        ("o4-mini", "pixel", ["tick labels number them", '"center_coordinates": [[x, y]']),
    ],
)
def test_prompts_speak_each_familys_frame(model, family, expected):
    from fake_openai import text_of

    _, _, server = ground_with(model, family)
    text = text_of(server.requests[-1])
    for phrase in expected:
        assert phrase in text, f"{model}: {phrase!r} missing from the prompt"
    if family == "pixel":
        assert "bbox_2d" not in text and "box_2d" not in text


def test_structured_outputs_follow_the_profile():
    _, _, server = ground_with("allenai/Molmo-7B-D-0924", "molmo")
    assert not any("response_format" in r for r in server.requests)
    _, _, server = ground_with("Qwen/Qwen2.5-VL-7B-Instruct", "qwen")
    assert all("response_format" in r for r in server.requests)
    assert all("max_tokens" in r and "max_completion_tokens" not in r for r in server.requests)


def test_the_pictures_sent_are_kept_for_the_instruction():
    scene = marked_scene()
    with FakeOpenAI(responder=family_responder("qwen", TARGET)) as server:
        backend = VLMBackend(VLMConfig(model="qwen2.5vl:7b", base_url=server.base_url))
        CoarseReasoner(backend, LoopConfig(validate=False)).reason(scene, "there")
    from fake_openai import decode_picture

    pics = backend.pop_pictures()
    assert list(pics) == ["round0-propose"]
    sent = decode_picture(images_of(server.requests[-1])[0])
    assert np.array_equal(pics["round0-propose"], sent)  # PNG: lossless
    assert sent.shape[0] % 28 == 0 and sent.shape[1] % 28 == 0
    assert backend.pop_pictures() == {}


def test_a_pixel_profile_reads_an_answer_in_fractions_of_the_picture():
    """A model behind an alias (generic profile, pixels asked) that answers in its own
    0-1 frame: every number in [0, 1] is read over the picture, and the trace says so."""
    err, region, _ = ground_with("my-local-vlm", "fractions")
    assert err <= 2.0, f"{err:.1f} px off"
    rec = next(r for r in region.trace["exchanges"] if "propose" in r["name"])
    assert rec["frame_read"] == "normalized"
    # an answer in pixels is read as pixels, with no note
    err, region, _ = ground_with("my-local-vlm", "pixel")
    rec = next(r for r in region.trace["exchanges"] if "propose" in r["name"])
    assert err <= 2.0 and "frame_read" not in rec
