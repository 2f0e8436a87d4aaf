"""``vlm check`` against the scripted family servers of tests/fake_openai.py."""

from __future__ import annotations

import pytest

from c2fspace.reasoning.vlm import VLMConfig
from c2fspace.reasoning.vlm import client as client_module
from c2fspace.reasoning.vlm.check import CHECK_MARK, check_model
from fake_openai import FakeOpenAI, Reply, family_responder

MARK = (CHECK_MARK[0], CHECK_MARK[1], CHECK_MARK[2], CHECK_MARK[2])


@pytest.fixture(autouse=True)
def _no_env(monkeypatch):
    monkeypatch.setattr(client_module, "_backoff_sleep", lambda s: None)
    monkeypatch.delenv("OPENAI_BASE_URL", raising=False)
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)


def _check(model: str, family: str, **cfg):
    with FakeOpenAI(responder=family_responder(family, MARK)) as server:
        result = check_model(VLMConfig(model=model, base_url=server.base_url, **cfg))
    return result, server


@pytest.mark.parametrize(
    "model, family, profile",
    [
        ("o4-mini", "pixel", "openai-reasoning"),
        ("gpt-4o", "pixel", "openai-chat"),
        ("Qwen/Qwen2.5-VL-7B-Instruct", "qwen", "qwen2.5-vl"),
        ("gemini-2.5-flash", "gemini", "gemini"),
        ("allenai/Molmo-7B-D-0924", "molmo", "molmo"),
        ("llama3.2-vision:11b", "pixel", "llama-vision"),
        ("my-local-vlm", "pixel", "generic"),
    ],
)
def test_check_lands_and_names_the_profile(model, family, profile):
    result, server = _check(model, family)
    assert len(server.requests) == 1
    assert result.lands and result.error_px <= 2.0
    assert result.best_profile == profile == result.profile


@pytest.mark.parametrize(
    "family, profile", [("gemini", "gemini"), ("qwen", "qwen2.5-vl"), ("molmo", "molmo")]
)
def test_check_finds_the_profile_behind_an_alias(family, profile):
    result, _ = _check("team-vision-model", family)
    assert result.profile == "generic"
    assert result.best_profile == profile
    # Gemini's box_2d and Molmo's <point> tags name their family and are read in its
    # frame even as generic; Qwen's bbox_2d does not say its frame (pixels or 0-1000)
    assert result.lands == (family != "qwen")
    assert any("--profile " + profile in line for line in result.lines())


def test_check_reports_missing_usage_as_not_reported():
    answer = '{"reasoning": "", "points": [[213, 87]]}'
    with FakeOpenAI([Reply(content=answer, usage=None)]) as server:
        result = check_model(VLMConfig(model="gpt-4o", base_url=server.base_url))
    assert result.lands and result.usage["prompt_tokens"] is None
    assert any("not reported by server" in line for line in result.lines())
