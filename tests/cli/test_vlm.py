"""``c2fspace vlm check`` and the shared VLM options, end to end through ``main()``."""

from __future__ import annotations

import pytest

from c2fspace.cli import main
from c2fspace.reasoning.vlm import client as client_module
from c2fspace.reasoning.vlm.check import CHECK_MARK
from fake_openai import FakeOpenAI, Reply, family_responder

MARK = (CHECK_MARK[0], CHECK_MARK[1], CHECK_MARK[2], CHECK_MARK[2])


@pytest.fixture(autouse=True)
def _no_env(monkeypatch):
    monkeypatch.setattr(client_module, "_backoff_sleep", lambda s: None)
    monkeypatch.delenv("OPENAI_BASE_URL", raising=False)
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)


@pytest.mark.parametrize(
    "model, family, profile",
    [
        ("gemini-2.5-flash", "gemini", "gemini"),
        ("Qwen/Qwen2.5-VL-7B-Instruct", "qwen", "qwen2.5-vl"),
        ("allenai/Molmo-7B-D-0924", "molmo", "molmo"),
        ("gpt-4o", "pixel", "openai-chat"),
    ],
)
def test_vlm_check_names_the_profile(model, family, profile, capsys):
    with FakeOpenAI(responder=family_responder(family, MARK)) as server:
        rc = main(["vlm", "check", "--base-url", server.base_url, "--model", model])
    out = capsys.readouterr().out
    assert rc == 0, out
    assert "lands on the mark" in out and f"best fit: {profile} (the profile in use)" in out


def test_vlm_check_behind_an_alias_says_which_profile_to_pass(capsys):
    # Qwen's bbox_2d does not say its frame: behind an alias it cannot be read
    with FakeOpenAI(responder=family_responder("qwen", MARK)) as server:
        rc = main(["vlm", "check", "--base-url", server.base_url, "--model", "team-model"])
    out = capsys.readouterr().out
    assert rc == 1 and "could not be read in this frame" in out and "--profile qwen2.5-vl" in out
    # Gemini's box_2d names its family: read in Gemini's frame, and the profile still named
    with FakeOpenAI(responder=family_responder("gemini", MARK)) as server:
        rc = main(["vlm", "check", "--base-url", server.base_url, "--model", "team-model"])
    out = capsys.readouterr().out
    assert rc == 0 and "lands on the mark" in out and "--profile gemini" in out
    with FakeOpenAI(responder=family_responder("gemini", MARK)) as server:
        rc = main(
            [
                "vlm",
                "check",
                "--base-url",
                server.base_url,
                "--model",
                "team-model",
                "--profile",
                "gemini",
            ]
        )
    assert rc == 0


def test_vlm_check_passes_the_request_options(capsys):
    answer = '{"reasoning": "", "points": [[213, 87]]}'
    with FakeOpenAI([Reply(content=answer, usage=None)]) as server:
        rc = main(
            [
                "vlm",
                "check",
                "--base-url",
                server.base_url,
                "--model",
                "my-reasoner",
                "--profile",
                "openai-reasoning",
                "--max-completion-tokens",
                "123",
                "--reasoning-effort",
                "low",
                "--api-key",
                "sk-test",
                "--timeout",
                "30",
            ]
        )
    out = capsys.readouterr().out
    assert rc == 0 and "not reported by server" in out
    (req,) = server.requests
    assert req["max_completion_tokens"] == 123 and req["reasoning_effort"] == "low"
    assert "max_tokens" not in req and "temperature" not in req


@pytest.mark.parametrize(
    "argv", [["ground", "--help"], ["bench", "run", "--help"], ["bench", "suite", "--help"]]
)
def test_help_lists_the_shared_options_and_only_values_that_work(argv, capsys):
    main(argv)
    out = capsys.readouterr().out
    for opt in (
        "--profile",
        "--coordinate-frame",
        "--api-key",
        "--max-completion-tokens",
        "--reasoning-effort",
        "--timeout",
        "--max-attempts",
    ):
        assert opt in out, f"{' '.join(argv)}: {opt} missing"
    assert "norm1" not in out and "qwen2.5-vl" in out and "0-1000:yx" in out


def test_an_unknown_profile_is_one_line(capsys):
    rc = main(["vlm", "check", "--base-url", "http://127.0.0.1:9/v1", "--profile", "qwen9"])
    err = capsys.readouterr().err
    assert rc == 1 and "unknown model profile" in err and "Traceback" not in err


def _scene_json(tmp_path):
    import numpy as np

    from c2fspace.core.scene import Scene, SceneObject, save_scene

    img = np.full((120, 160, 3), 170, np.uint8)
    mug = np.zeros((120, 160), bool)
    mug[45:70, 30:55] = True
    img[mug] = (200, 30, 30)
    save_scene(Scene(img, [SceneObject(mug, "mug", id=1)], id="s0"), tmp_path)
    return tmp_path / "s0.json"


@pytest.mark.parametrize(
    "usage, shown", [(None, "tokens not reported by server"), ("default", "tokens (")]
)
def test_ground_prints_calls_tokens_and_seconds(tmp_path, capsys, usage, shown):
    from fake_openai import c2fspace_responder

    def respond(request):
        text = c2fspace_responder(request)
        return Reply(content=text, usage=None) if usage is None else text

    scene = _scene_json(tmp_path)
    with FakeOpenAI(responder=respond) as server:
        rc = main(
            [
                "ground",
                str(scene),
                "right of the mug",
                "--reasoner",
                "vlm",
                "--model",
                "gpt-4o",
                "--base-url",
                server.base_url,
                "--no-refine",
                "--out",
                str(tmp_path / "o"),
                "--profile",
                "openai-chat",
                "--max-completion-tokens",
                "321",
                "--timeout",
                "20",
            ]
        )
        reqs = list(server.requests)
    out = capsys.readouterr().out
    assert rc == 0, out
    line = next(ln for ln in out.splitlines() if ln.startswith("VLM: "))
    assert f"{len(reqs)} call(s)" in line and shown in line and line.endswith(" s")
    assert all(r["max_completion_tokens"] == 321 for r in reqs)
