"""What an outside bad-input campaign (stop 31: 309 cases on the command line, the Python
API and the HTTP server) found, below the command line: each defect, fixed, as a check.
The command-line cases are in cases.py ("stop 31's campaign")."""

from __future__ import annotations

import socket
from pathlib import Path

import numpy as np
import pytest

from c2fspace.core.errors import ConfigError, ParseError, ReasoningError, SceneError
from c2fspace.core.io import ensure_output_dir, load_npy
from c2fspace.core.scene import Scene, SceneObject, load_image


def test_a_long_run_of_letters_is_not_spelling_corrected(monkeypatch):
    from c2fspace.reasoning.symbolic import spelling

    # one edit of an n-letter word is ~54 n strings of n letters: 5 GB at 10,000, so a
    # word longer than any known one never reaches the edit search
    searched: list[int] = []
    edits = spelling._edits
    monkeypatch.setattr(spelling, "_edits", lambda w: searched.append(len(w)) or edits(w))
    text, made = spelling.correct_spelling("put it left of the " + "q" * 5000)
    assert made == () and text.endswith("q" * 5000)
    assert all(n <= spelling.MAX_LEN for n in searched)
    assert spelling.correct_spelling("put it lfet of the tray")[1]  # short slips still are
    assert spelling.MAX_LEN >= 20


def test_an_instruction_over_the_limit_says_so():
    from c2fspace.reasoning.symbolic.parser import MAX_INSTRUCTION_CHARS, parse_instruction

    with pytest.raises(ParseError, match=f"at most {MAX_INSTRUCTION_CHARS} are read"):
        parse_instruction("left of the tray " * 700)


def test_a_parse_error_quotes_the_instruction_cut_short():
    from c2fspace.reasoning.symbolic.parser import parse_instruction

    with pytest.raises(ParseError) as err:
        parse_instruction("put it " + "zz " * 500)
    assert len(str(err.value)) < 800 and "..." in str(err.value)


def test_serve_checks_its_log_level_and_port_before_starting():
    from c2fspace.serve.run import check_serve

    with pytest.raises(ConfigError, match="--log-level must be one of"):
        check_serve("127.0.0.1", 0, "loud")
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        with pytest.raises(ConfigError, match=f"cannot listen on 127.0.0.1:{port}"):
            check_serve("127.0.0.1", port)
    with pytest.raises(ConfigError, match="is no address"):
        check_serve("999.1.1.1", 8000)
    check_serve("127.0.0.1", 0, "INFO")  # a free port and a known level pass


def test_an_unreachable_hub_reads_the_local_cache_only(monkeypatch):
    from c2fspace.perception import models

    def refuse(*args, **kwargs):
        raise OSError("no route to host")

    monkeypatch.delenv("HF_HUB_OFFLINE", raising=False)
    monkeypatch.setattr(socket, "create_connection", refuse)
    models._hub_reachable.cache_clear()
    try:
        assert models._hub_kwargs("org/sam") == {"local_files_only": True}
        msg = models._not_found_message("SAM segmenter", "org/sam", OSError("x"))
        assert "cannot be reached" in msg
    finally:
        models._hub_reachable.cache_clear()


def test_an_output_folder_of_an_earlier_run_keeps_no_stale_prompts(tmp_path: Path):
    from c2fspace.outputs import write_region
    from c2fspace.pipeline import Grounder

    img = np.full((48, 64, 3), 200, np.uint8)
    mask = np.zeros((48, 64), bool)
    mask[20:30, 25:40] = True
    scene = Scene(img, [SceneObject(mask, label="tray", id=1)])
    grounder = Grounder.default(refine=False)
    old = tmp_path / "prompts"
    old.mkdir()
    (old / "round9-propose.png").write_bytes(b"not ours any more")
    region = grounder.ground(scene, "left of the tray")
    files = write_region(region, tmp_path, img, "left of the tray", refined=False)
    assert not (old / "round9-propose.png").exists()
    assert files.n_prompts == len(list(old.glob("*.png")))


def test_output_names_taken_by_folders_are_refused_before_any_work(tmp_path: Path):
    from c2fspace.outputs import check_output_files

    (tmp_path / "mask.png").mkdir()
    with pytest.raises(ConfigError, match="already holds mask.png"):
        check_output_files(tmp_path)
    with pytest.raises(ConfigError, match="--out is empty"):
        ensure_output_dir("", "--out")


def test_an_object_cannot_be_placed_relative_to_itself():
    from c2fspace.pipeline import Grounder

    img = np.full((60, 80, 3), 200, np.uint8)
    tray = np.zeros((60, 80), bool)
    tray[20:40, 30:50] = True
    plate = np.zeros((60, 80), bool)
    plate[5:12, 5:12] = True
    scene = Scene(
        img, [SceneObject(tray, label="tray", id=1), SceneObject(plate, label="plate", id=2)]
    )
    grounder = Grounder.default(refine=False)
    with pytest.raises(ReasoningError, match="the object to move itself"):
        grounder.ground(scene, "put the tray inside the tray")
    # a move from where it is stays: a direction from itself
    assert grounder.ground(scene, "move the plate a bit to the right").mask.any()


def test_a_vlm_address_must_be_http_and_failures_say_what_to_check():
    from c2fspace.reasoning.vlm.client import VLMClient, _hint

    with pytest.raises(ConfigError, match="http:// or https://"):
        VLMClient(model="m", base_url="ftp://127.0.0.1:9")
    with pytest.raises(ConfigError, match="http:// or https://"):
        VLMClient(model="m", base_url="not a url")

    class NotImplemented501(Exception):
        status_code = 501

    assert "OpenAI-compatible" in _hint(NotImplemented501())
    assert _hint(ValueError("x")) == ""


def test_depth_that_is_no_npy_file_is_refused_without_unpickling(tmp_path: Path):
    text = tmp_path / "depth.npy"
    text.write_text("1 2 3\n")
    with pytest.raises(SceneError, match="not a .npy array file"):
        load_npy(text)
    good = tmp_path / "good.npy"
    np.save(good, np.ones((2, 3)))
    assert load_npy(good).shape == (2, 3)


def test_tiny_and_special_images_are_scene_errors(tmp_path: Path):
    with pytest.raises(SceneError, match="1x1 pixels"):
        Scene(np.zeros((1, 1, 3), np.uint8))
    with pytest.raises(SceneError, match="not a regular file"):
        load_image("/dev/null")


def test_a_large_disc_opens_by_distance_transforms_as_the_kernel_does():
    # a 4000 x 3000 photo's slivers radius is ~62 px: the kernel's opening took 13 of the
    # coarse stage's 22 s there; two distance transforms give the same part
    import cv2

    from c2fspace.reasoning.symbolic import ellipses

    part = np.zeros((600, 800), bool)
    cv2.ellipse(part.view(np.uint8), (400, 300), (250, 140), 20, 0, 360, 1, -1)
    part[20:30, :] = True  # a sliver the opening removes
    part[280:330, 560:760] = True
    fast = ellipses.placeable(part, 30)
    assert 30 > ellipses.DISTANCE_OPENING_ABOVE
    k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (61, 61))
    exact = cv2.morphologyEx(part.astype(np.uint8), cv2.MORPH_OPEN, k).astype(bool)
    assert not fast[25, 400] and exact.sum() > 0
    assert (fast ^ exact).sum() <= 0.002 * exact.sum()
