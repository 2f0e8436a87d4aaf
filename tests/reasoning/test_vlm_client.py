from __future__ import annotations

import base64
import io
import json

import numpy as np
import pytest

from c2fspace.core.errors import CacheMissError, ConfigError, VLMResponseError
from c2fspace.core.scene import Scene, SceneObject
from c2fspace.reasoning.loop import CoarseReasoner, LoopConfig
from c2fspace.reasoning.vlm import VLMBackend, VLMClient, VLMConfig, map_bounded
from c2fspace.reasoning.vlm import client as client_module
from c2fspace.reasoning.vlm.client import is_reasoning_model, user_message
from c2fspace.reasoning.vlm.wire import parse_proposal, parse_verdict
from fake_openai import FakeOpenAI, Reply, images_of, text_of  # noqa: E402

PROPOSAL = (
    '{"reasoning": "right of the mug", "center_coordinates": [[200, 100]],'
    ' "semi_axes_lengths": [[30, 20]], "angle": [0]}'
)
PASS = '{"reasoning": "fine", "judgment": "pass"}'
SHAPE = (200, 300)


@pytest.fixture(autouse=True)
def instant_backoff(monkeypatch):
    delays: list[float] = []
    monkeypatch.setattr(client_module, "_backoff_sleep", delays.append)
    monkeypatch.delenv("OPENAI_BASE_URL", raising=False)
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    return delays


def _client(server: FakeOpenAI, **kw) -> VLMClient:
    kw.setdefault("model", "test-chat-model")
    return VLMClient(base_url=server.base_url, api_key="test-key", **kw)


def _ask(client: VLMClient):
    return client.ask_json(
        [user_message("propose")],
        lambda t: parse_proposal(t, SHAPE),
        schema={"type": "object"},
        schema_name="region_proposal",
    )


def test_structured_answer_and_usage():
    with FakeOpenAI([PROPOSAL]) as server:
        client = _client(server)
        ellipses, comps = _ask(client)
    assert ellipses[0].cx == 200 and len(comps) == 1 and comps[0].structured
    (req,) = server.requests
    assert req["response_format"]["type"] == "json_schema"
    assert req["response_format"]["json_schema"]["name"] == "region_proposal"
    assert req["temperature"] == 0.0 and "max_tokens" in req
    assert "max_completion_tokens" not in req
    u = client.usage()
    assert (u["calls"], u["api_calls"], u["prompt_tokens"], u["completion_tokens"]) == (1, 1, 11, 7)


def test_reasoning_model_parameters():
    assert is_reasoning_model("o4-mini") and is_reasoning_model("openai/o3")
    assert is_reasoning_model("gpt-5-mini") and not is_reasoning_model("gpt-5-chat-latest")
    assert not is_reasoning_model("gpt-4o") and not is_reasoning_model("Qwen2.5-VL-7B")
    with FakeOpenAI([PROPOSAL, PROPOSAL]) as server:
        _ask(_client(server, model="o4-mini", reasoning_effort="low"))
        _ask(_client(server, model="my-served-reasoner", reasoning_model=True))
    for req in server.requests:
        assert "temperature" not in req and "max_tokens" not in req
        assert req["max_completion_tokens"] > 0
    assert server.requests[0]["reasoning_effort"] == "low"


def test_json_in_plain_text_is_taken_out_of_the_fence():
    with FakeOpenAI(["Here you go:\n```json\n" + PROPOSAL + "\n```"]) as server:
        ellipses, _ = _ask(_client(server, structured_outputs=False))
    assert ellipses[0].a == 30
    assert "response_format" not in server.requests[0]


def test_malformed_json_then_good_re_asks_with_the_problem():
    with FakeOpenAI(['{"center_coordinates": [[200, 1', PROPOSAL]) as server:
        client = _client(server)
        ellipses, comps = _ask(client)
    assert len(comps) == 2 and ellipses[0].cy == 100
    second = server.requests[1]["messages"]
    assert second[-2]["role"] == "assistant"
    assert "truncated" in second[-1]["content"]
    assert client.usage()["reasks"] == 1


def test_invalid_answers_until_the_bound_raise_a_clear_error():
    bad = '{"center_coordinates": [[900, 100]], "semi_axes_lengths": [[30, 20]], "angle": [0]}'
    with FakeOpenAI([bad, bad, bad]) as server:
        with pytest.raises(VLMResponseError, match="outside the image"):
            _ask(_client(server))
    assert len(server.requests) == 3  # one ask + DEFAULT_MAX_REASKS re-asks


@pytest.mark.parametrize("status", [429, 500, 503])
def test_rate_limit_and_server_errors_back_off_and_retry(status, instant_backoff):
    with FakeOpenAI([Reply(status=status), Reply(status=status), PROPOSAL]) as server:
        client = _client(server, backoff_base_s=0.5)
        ellipses, comps = _ask(client)
    assert ellipses[0].cx == 200 and comps[0].attempts == 3
    assert instant_backoff == [0.5, 1.0]  # exponential
    assert client.usage()["retries"] == 2


def test_retry_after_header_is_honoured_but_capped(instant_backoff):
    with FakeOpenAI([Reply(status=429, headers={"Retry-After": "7"}), PROPOSAL]) as server:
        _ask(_client(server, backoff_base_s=0.1))
    assert instant_backoff == [7.0]
    with FakeOpenAI([Reply(status=429, headers={"Retry-After": "9999"}), PROPOSAL]) as server:
        _ask(_client(server, backoff_base_s=0.1))
    assert instant_backoff[-1] == client_module.BACKOFF_MAX_S


def test_persistent_server_errors_give_up_after_max_attempts():
    with FakeOpenAI([Reply(status=500)] * 3) as server:
        with pytest.raises(VLMResponseError, match="failed 3 times"):
            _ask(_client(server, max_attempts=3))
    assert len(server.requests) == 3


def test_a_hung_request_times_out_and_is_retried():
    with FakeOpenAI([Reply(content=PROPOSAL, hang=30.0), PROPOSAL]) as server:
        client = _client(server, timeout_s=0.3)
        ellipses, comps = _ask(client)
    assert ellipses[0].cx == 200 and comps[0].attempts == 2
    with FakeOpenAI([Reply(content=PROPOSAL, hang=30.0)] * 2) as server:
        with pytest.raises(VLMResponseError, match="Timeout"):
            _ask(_client(server, timeout_s=0.2, max_attempts=2))


def test_server_rejecting_response_format_falls_back_to_plain_text():
    with FakeOpenAI([PROPOSAL, PROPOSAL], reject_response_format=True) as server:
        client = _client(server)
        ellipses, comps = _ask(client)
        assert ellipses[0].cx == 200 and not comps[0].structured
        assert "response_format is not supported" in comps[0].structured_fallback
        _, comps2 = _ask(client)  # per request: the next one tries the schema again
    with_rf = [r for r in server.requests if "response_format" in r]
    assert len(with_rf) == 2 and len(server.requests) == 4
    assert comps2[0].structured_fallback and client.usage()["structured_fallbacks"] == 2
    rec = comps[0].record("propose", "p")
    assert rec["structured"] is False and "not supported" in rec["structured_fallback"]


def test_one_rejected_request_does_not_turn_structured_outputs_off_for_the_others():
    rejected = Reply(
        status=400,
        content="Invalid parameter: 'response_format' of type "
        "'json_schema' is not supported with this model.",
    )
    # the literal OpenAI message quoted in langchain-ai/langchain#31490
    with FakeOpenAI([PROPOSAL, rejected, PROPOSAL, PROPOSAL]) as server:
        client = _client(server)
        comps = [_ask(client)[1][0] for _ in range(3)]
    assert [c.structured for c in comps] == [True, False, True]
    assert [bool(c.structured_fallback) for c in comps] == [False, True, False]
    assert "response_format" in server.requests[3]


def test_authentication_and_unknown_model_fail_at_once():
    with FakeOpenAI([Reply(status=401, content="bad key")]) as server:
        with pytest.raises(VLMResponseError, match="API key"):
            _ask(_client(server))
    with FakeOpenAI([Reply(status=404, content="no such model")]) as server:
        with pytest.raises(VLMResponseError, match="no model"):
            _ask(_client(server))
    assert len(server.requests) == 1


def test_missing_key_for_openai_itself_is_explained():
    client = VLMClient(model="o4-mini")
    with pytest.raises(VLMResponseError, match="OPENAI_API_KEY"):
        _ask(client)


def test_cache_hit_miss_and_replay_only(tmp_path):
    cache = tmp_path / "cache"
    with FakeOpenAI([PROPOSAL, PROPOSAL]) as server:
        c0 = _client(server, cache_dir=cache)
        _ask(c0)
        _, comps = _ask(c0)  # same request: from disk
        assert comps[0].cached and len(server.requests) == 1
        c1 = _client(server, cache_dir=cache, repeat=1)
        _, comps = _ask(c1)  # a repeat is a fresh sample
        assert not comps[0].cached and len(server.requests) == 2
    assert c0.usage()["cached_calls"] == 1 and c0.usage()["prompt_tokens"] == 22
    # replay-only: answers from disk without a server, fails on a miss
    replay = VLMClient(
        model="test-chat-model",
        base_url="http://127.0.0.1:9/v1",
        api_key="k",
        cache_dir=cache,
        replay_only=True,
    )
    ellipses, comps = _ask(replay)
    assert comps[0].cached and ellipses[0].cx == 200
    with pytest.raises(CacheMissError, match="replay-only"):
        replay.ask_json([user_message("another prompt")], parse_verdict)
    with pytest.raises(ConfigError, match="cache"):
        VLMClient(model="m", replay_only=True)


def test_cache_key_uses_image_content(tmp_path):
    img_a = np.zeros((8, 8, 3), dtype=np.uint8)
    img_b = img_a.copy()
    img_b[0, 0] = 255
    with FakeOpenAI([PASS, PASS]) as server:
        client = _client(server, cache_dir=tmp_path)
        for img in (img_a, img_a.copy(), img_b):
            client.ask_json([user_message("check", [img])], parse_verdict)
    assert len(server.requests) == 2
    url = images_of(server.requests[0])[0]
    from PIL import Image

    assert url.startswith("data:image/png;base64,")
    decoded = np.asarray(Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))))
    assert np.array_equal(decoded, img_a)


def _scene() -> Scene:
    img = np.full((200, 300, 3), 180, dtype=np.uint8)
    mug = np.zeros((200, 300), dtype=bool)
    mug[80:120, 40:80] = True
    return Scene(img, [SceneObject(mug, "mug", id=1)])


def _make_router():
    """Answer by prompt kind; the first region (on the mug) fails both validators."""
    semantic_calls = []

    def route(request: dict) -> str:
        return _route(request, semantic_calls)

    return route


def _route(request: dict, semantic_calls: list) -> str:
    text = text_of(request)
    if "analyse the spatial instruction" in text:
        return json.dumps(
            {
                "reasoning": "one hop",
                "multi_hop": False,
                "needs_distance": False,
                "object_phrases": ["the mug"],
                "segments": ["to the right of the mug"],
            }
        )
    if "It was checked and rejected" in text:
        return PROPOSAL
    if "Check the red region against each part" in text:
        semantic_calls.append(1)
        return PASS if len(semantic_calls) > 1 else '{"reasoning": "x", "judgment": "fail"}'
    if "overlaps objects" in text:
        return '{"reasoning": "the mug is not a container", "judgment": "fail"}'
    # first proposal: on the mug
    return (
        '{"reasoning": "r", "center_coordinates": [[60, 100]], "semi_axes_lengths": [[30, 20]],'
        ' "angle": [0]}'
    )


def test_vlm_backend_runs_the_loop_end_to_end(tmp_path):
    with FakeOpenAI(responder=_make_router()) as server:
        backend = VLMBackend(
            VLMConfig(
                model="test-chat-model", base_url=server.base_url, api_key="k", cache_dir=tmp_path
            )
        )
        region = CoarseReasoner(backend).reason(_scene(), "put it to the right of the mug")
    tr = region.trace
    assert region.ellipses[0].cx == 200 and tr["passed"] and tr["iterations"] == 2
    assert tr["rounds"][0]["physical"] == {
        "passed": False,
        "reasoning": "the mug is not a container",
        "queried": True,
    }
    names = [e["name"] for e in tr["exchanges"]]
    assert names[0] == "analysis" and "round1-propose_feedback" in names
    # the feedback prompt quotes the rejected region and the validator's reason
    fb = next(e for e in tr["exchanges"] if e["name"] == "round1-propose_feedback")
    assert "center [60, 100]" in fb["prompt"] and "the mug is not a container" in fb["prompt"]
    assert tr["calls"] == len(server.requests) == 6
    assert tr["prompt_tokens"] == 66 and tr["completion_tokens"] == 42
    assert tr["backend_info"]["model"] == "test-chat-model"
    json.dumps(tr)
    # every proposal and validation request carried its visual prompt
    assert all(len(images_of(r)) == 1 for r in server.requests[1:])
    # the rerun is free and identical, from the cache
    replay = VLMBackend(
        VLMConfig(
            model="test-chat-model",
            base_url="http://127.0.0.1:9/v1",
            api_key="k",
            cache_dir=tmp_path,
            replay_only=True,
        )
    )
    again = CoarseReasoner(replay).reason(_scene(), "put it to the right of the mug")
    assert again.ellipses == region.ellipses
    assert again.trace["usage"]["cached_calls"] == 6


def test_point_answers_for_the_point_baseline():
    answer = '{"reasoning": "r", "points": [[210, 100], [220, 110], [5000, 5]]}'
    with FakeOpenAI([answer]) as server:
        backend = VLMBackend(VLMConfig(model="m", base_url=server.base_url, api_key="k"))
        pts, vp, records = backend.propose_points(_scene(), "right of the mug")
    assert pts.tolist() == [[210.0, 100.0], [220.0, 110.0]]
    assert vp.shape[0] > 200 and records[0]["name"] == "points"
    assert "grid" in text_of(server.requests[0])


def test_no_grid_ablation_sends_the_plain_image():
    with FakeOpenAI(responder=_make_router()) as server:
        backend = VLMBackend(VLMConfig(model="m", base_url=server.base_url, api_key="k"))
        CoarseReasoner(backend, LoopConfig(use_grid=False, validate=False)).reason(
            _scene(), "right of the mug"
        )
    from PIL import Image

    url = images_of(server.requests[1])[0]
    sent = np.asarray(Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))))
    assert sent.shape == (200, 300, 3)
    assert "grid" not in text_of(server.requests[1])


def test_map_bounded_keeps_order_and_every_outcome():
    seen = []

    def work(i: int) -> int:
        if i == 3:
            raise VLMResponseError("boom")
        return i * i

    outs = map_bounded(work, range(6), max_workers=3, on_result=lambda o: seen.append(o.index))
    assert [o.index for o in outs] == list(range(6)) and sorted(seen) == list(range(6))
    assert [o.value for o in outs if o.ok] == [0, 1, 4, 16, 25]
    assert isinstance(outs[3].error, VLMResponseError)
    assert [o.value for o in map_bounded(work, [1, 2], max_workers=1)] == [1, 4]


def test_per_instruction_usage_is_exact_with_a_shared_backend_in_threads():
    with FakeOpenAI(responder=_make_router()) as server:
        backend = VLMBackend(VLMConfig(model="m", base_url=server.base_url, api_key="k"))
        reasoner = CoarseReasoner(backend, LoopConfig(validate=False))
        outs = map_bounded(
            lambda i: reasoner.reason(_scene(), f"right of the mug, take {i}"),
            range(6),
            max_workers=3,
        )
    assert all(o.ok for o in outs)
    for o in outs:
        u = o.value.trace["usage"]
        assert o.value.trace["usage_source"] == "exchanges"
        assert (u["calls"], u["prompt_tokens"], u["completion_tokens"]) == (2, 22, 14)
    assert backend.usage()["calls"] == 12 == len(server.requests)


def test_answers_in_a_model_frame_are_converted_and_recorded():
    from c2fspace.reasoning.visual_prompt import fit_layout
    from c2fspace.reasoning.vlm.profiles import PROFILES

    layout = fit_layout((200, 300), True, PROFILES["generic"].picture)
    px, py = layout.to_prompt(210, 90)  # where the model sees original pixel (210, 90)
    # 0-1000 counts from the picture's edge: pixel centre px is at px + 0.5
    cx = 1000 * (px + 0.5) / layout.prompt_width
    cy = 1000 * (py + 0.5) / layout.prompt_height
    answer = json.dumps(
        {
            "reasoning": "",
            "center_coordinates": [[cx, cy]],
            "semi_axes_lengths": [
                [1000 * 40 / layout.prompt_width, 1000 * 20 / layout.prompt_height]
            ],
            "angle": [0],
        }
    )
    with FakeOpenAI(
        [_route({"messages": [{"content": "analyse the spatial instruction"}]}, []), answer]
    ) as server:
        backend = VLMBackend(
            VLMConfig(model="m", base_url=server.base_url, api_key="k", coordinate_frame="0-1000")
        )
        region = CoarseReasoner(backend, LoopConfig(validate=False)).reason(_scene(), "right")
    (e,) = region.ellipses
    assert (e.cx, e.cy, e.a, e.b) == pytest.approx((210, 90, 40, 20))
    assert region.trace["backend_info"]["coordinate_frame"]["name"] == "0-1000"
    assert "0-1000" in text_of(server.requests[1])


def test_the_generic_fake_responder_answers_every_prompt_kind():
    from fake_openai import c2fspace_responder

    with FakeOpenAI(responder=c2fspace_responder) as server:
        backend = VLMBackend(VLMConfig(model="m", base_url=server.base_url, api_key="k"))
        region = CoarseReasoner(backend).reason(_scene(), "near the mug")
        pts, _, _ = backend.propose_points(_scene(), "near the mug")
    (e,) = region.ellipses
    assert (e.cx, e.cy) == (150, 100) and region.trace["passed"]
    assert pts.shape == (3, 2)


def test_a_broken_body_is_retried_then_reported():
    with FakeOpenAI([Reply(raw="<html>bad gateway</html>"), PROPOSAL]) as server:
        ellipses, comps = _ask(_client(server))
    assert ellipses[0].cx == 200 and comps[0].attempts == 2
    with FakeOpenAI([Reply(raw="<html>bad gateway</html>")] * 2) as server:
        with pytest.raises(VLMResponseError, match="failed 2 times"):
            _ask(_client(server, max_attempts=2))
    with FakeOpenAI([Reply(raw='{"id": "x", "choices": []}')]) as server:
        with pytest.raises(VLMResponseError, match="without choices"):
            _ask(_client(server))


def test_missing_usage_is_not_reported_rather_than_zero():
    with FakeOpenAI([Reply(content=PROPOSAL, usage=None)]) as server:
        client = _client(server)
        _, comps = _ask(client)
    assert comps[0].usage == {"prompt_tokens": None, "completion_tokens": None}
    rec = comps[0].record("propose", "p")
    assert rec["usage_reported"] is False and "prompt_tokens" not in rec
    u = client.usage()
    assert u["prompt_tokens"] is None and u["usage_unreported"] == 1
    from c2fspace.reasoning.loop import exchange_usage

    assert exchange_usage([rec])["prompt_tokens"] is None


def test_a_retry_logs_one_line_when_it_starts(caplog):
    with FakeOpenAI([Reply(status=503, content="busy"), PROPOSAL]) as server:
        with caplog.at_level("WARNING", logger="c2fspace.vlm"):
            _ask(_client(server))
    lines = [r.getMessage() for r in caplog.records if r.name == "c2fspace.vlm"]
    assert len(lines) == 1 and lines[0].startswith("retry 2/5") and "busy" in lines[0]


def test_the_deadline_stops_retries_and_cuts_time_outs(monkeypatch):
    import time

    monkeypatch.setattr(client_module, "_backoff_sleep", time.sleep)  # real back-off
    with FakeOpenAI([Reply(status=503, content="busy")] * 5) as server:
        client = _client(server, backoff_base_s=0.2)
        client._client()  # build the SDK client (and import openai) before the clock runs
        with client.deadline(0.5), pytest.raises(VLMResponseError, match="deadline"):
            _ask(client)
    assert 1 < len(server.requests) < 5


def test_photos_go_as_jpeg_and_graphics_as_png():
    from c2fspace.reasoning.vlm.messages import PNG_MAX_BYTES, encode_image

    flat = np.full((600, 800, 3), 200, dtype=np.uint8)
    noisy = np.random.default_rng(0).integers(0, 256, (1200, 1600, 3), dtype=np.uint8)
    mime, data = encode_image(flat)
    assert mime == "image/png" and len(data) <= PNG_MAX_BYTES
    mime, data = encode_image(noisy)
    assert mime == "image/jpeg" and data[:2] == b"\xff\xd8"


def test_a_textured_table_in_a_white_margin_goes_as_jpeg_and_a_render_as_png():
    """The flat-pixel screen: a noisy table framed by the grid's white margin (a third
    of its pixels flat) skips PNG; a flat-shaded render (most pixels flat) stays PNG,
    and both decode to the picture (the PNG exactly)."""
    import cv2

    from c2fspace.reasoning.vlm.messages import encode_image

    rng = np.random.default_rng(3)
    framed = np.full((556, 749, 3), 255, dtype=np.uint8)
    framed[40:520, 60:700] = np.clip(150 + rng.normal(0, 6, (480, 640, 3)), 0, 255)
    mime, data = encode_image(framed)
    assert mime == "image/jpeg"
    back = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)[..., ::-1]
    assert np.abs(back.astype(int) - framed.astype(int)).mean() < 4
    render = np.full((480, 640, 3), (181, 140, 99), dtype=np.uint8)
    render[100:200, 150:300] = (20, 90, 200)
    mime, data = encode_image(render)
    assert mime == "image/png"
    back = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)[..., ::-1]
    np.testing.assert_array_equal(back, render)


def test_the_backend_deadline_bounds_one_instruction():
    import time

    from c2fspace.core.errors import ReasoningError

    with FakeOpenAI(responder=lambda r: Reply(hang=5.0, content=PASS)) as server:
        backend = VLMBackend(
            VLMConfig(model="m", base_url=server.base_url, api_key="k", deadline_s=1.5)
        )
        backend.client._client()  # build the SDK client before the clock runs
        t0 = time.perf_counter()
        with pytest.raises(ReasoningError, match="deadline"):
            CoarseReasoner(backend, LoopConfig(validate=False)).reason(_scene(), "right")
        assert time.perf_counter() - t0 < 4.0
    with pytest.raises(Exception, match="deadline_s must be positive"):
        VLMConfig(deadline_s=0)
