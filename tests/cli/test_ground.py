"""``c2fspace ground`` end to end through ``main()``: files written, scores, errors, VLM."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from c2fspace.cli import main
from c2fspace.core.scene import Scene, SceneObject, load_mask, save_png, save_scene
from fake_openai import FakeOpenAI, text_of  # noqa: E402

H, W = 120, 160


@pytest.fixture
def scene_dir(tmp_path) -> Path:
    img = np.full((H, W, 3), 170, np.uint8)
    mug = np.zeros((H, W), bool)
    mug[45:70, 30:55] = True
    img[mug] = (200, 30, 30)
    save_scene(Scene(img, [SceneObject(mug, "mug", {"color": "red"}, id=1)], id="s0"), tmp_path)
    save_png(tmp_path / "s0-photo.png", img)
    gt = np.zeros((H, W), bool)
    gt[40:75, 62:110] = True
    save_png(tmp_path / "gt.png", gt)
    fp = np.zeros((12, 16), bool)
    fp[2:10, 3:13] = True
    save_png(tmp_path / "footprint.png", fp)
    return tmp_path


def test_ground_writes_masks_prompts_trace_and_figure(scene_dir, weights, capsys):
    out = scene_dir / "out"
    rc = main(
        [
            "ground",
            str(scene_dir / "s0.json"),
            "place it to the right of the red mug",
            "--weights",
            str(weights),
            "--gt",
            str(scene_dir / "gt.png"),
            "--footprint",
            str(scene_dir / "footprint.png"),
            "--out",
            str(out),
        ]
    )
    text = capsys.readouterr().out
    assert rc == 0
    for name in ("coarse_mask.png", "mask.png", "probability.png", "figure.png", "overlay.png"):
        assert (out / name).is_file(), name
    assert load_mask(out / "mask.png").shape == (H, W)
    prob = np.load(out / "probability.npy")
    assert prob.shape == (H, W) and prob.dtype == np.float32
    trace = json.loads((out / "trace.json").read_text())
    # every visual prompt the loop sent is on disk under the name the trace gives it
    names = [vp["name"] for vp in trace["coarse"]["visual_prompts"]]
    assert names and all((out / "prompts" / n).is_file() for n in names)
    assert trace["fine"]["refined"] is True
    # scores against the given ground truth, through the harness's metrics
    from c2fspace.bench.eval.metrics import evaluate

    m = evaluate(prob, load_mask(scene_dir / "gt.png"), mask=load_mask(out / "mask.png"))
    assert trace["scores"]["iou"] == pytest.approx(m.iou)
    assert trace["scores"]["success"] == m.success
    assert "vs ground truth" in text and "placement:" in text
    assert set(trace["placement"]["pixel"]) >= {"x", "y", "theta", "score"}


def _ground_with_objects(scene_dir: Path, out: Path, instruction: str, *extra: str) -> int:
    """``c2fspace ground`` on the scene's photo with its objects and no refinement."""
    return main(
        [
            "ground",
            str(scene_dir / "s0-photo.png"),
            instruction,
            "--objects",
            str(scene_dir / "s0.json"),
            "--no-refine",
            *extra,
            "--out",
            str(out),
        ]
    )


def test_ground_on_an_image_with_objects_and_no_refine(scene_dir, capsys):
    out = scene_dir / "plain"
    rc = _ground_with_objects(scene_dir, out, "above the mug")
    assert rc == 0
    trace = json.loads((out / "trace.json").read_text())
    assert trace["fine"] == {"refined": False}
    # without refinement the region is the coarse ellipses
    assert np.array_equal(load_mask(out / "mask.png"), load_mask(out / "coarse_mask.png"))


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--reasoner", "oracle"], "--reasoner"),
        (["--depth", "d.npy"], "--depth and --camera"),
    ],
)
def test_ground_errors_are_one_line(scene_dir, capsys, extra, message):
    rc = main(["ground", str(scene_dir / "s0.json"), "left of the mug", "--out", "x", *extra])
    err = capsys.readouterr().err
    assert rc == 1 and err.startswith("c2fspace: error:") and message in err
    assert "Traceback" not in err


def test_ground_an_image_without_objects_or_perception_says_how(scene_dir, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "c2fspace.perception", None)
    rc = main(
        ["ground", str(scene_dir / "s0-photo.png"), "left of the mug", "--no-refine", "--out", "x"]
    )
    err = capsys.readouterr().err
    assert rc == 1 and "--objects SCENE.json" in err


def _router(request: dict) -> str:
    text = text_of(request)
    if "analyse the spatial instruction" in text:
        return (
            '{"reasoning": "", "multi_hop": false, "needs_distance": false,'
            ' "object_phrases": ["red mug"], "segments": ["to the right of the red mug"]}'
        )
    if '"judgment"' in text:
        return '{"reasoning": "fine", "judgment": "pass"}'
    return (
        '{"reasoning": "right of the mug", "center_coordinates": [[85, 57]],'
        ' "semi_axes_lengths": [[22, 15]], "angle": [0]}'
    )


def test_ground_with_the_vlm_reasoner_against_a_local_server(scene_dir, weights, capsys):
    out = scene_dir / "vlm"
    with FakeOpenAI(responder=_router) as server:
        rc = main(
            [
                "ground",
                str(scene_dir / "s0.json"),
                "to the right of the red mug",
                "--reasoner",
                "vlm",
                "--model",
                "test-model",
                "--base-url",
                server.base_url,
                "--weights",
                str(weights),
                "--out",
                str(out),
            ]
        )
        n_requests = len(server.requests)
    assert rc == 0, capsys.readouterr().err
    trace = json.loads((out / "trace.json").read_text())
    # analysis, one proposal, the semantic validator (the region touches no object)
    assert n_requests == 3 and trace["usage"]["calls"] == 3
    assert trace["ellipses"] == [{"cx": 85.0, "cy": 57.0, "a": 22.0, "b": 15.0, "angle": 0.0}]
    assert trace["coarse"]["backend"].startswith("vlm:")


def test_ground_workspace_and_the_moved_objects_placement(scene_dir, capsys):
    workspace = np.zeros((H, W), bool)
    workspace[10:110, 60:150] = True
    save_png(scene_dir / "ws.png", workspace)
    out = scene_dir / "ws-out"
    rc = main(
        [
            "ground",
            str(scene_dir / "s0.json"),
            "put the red mug on the right side of the table",
            "--no-refine",
            "--workspace",
            str(scene_dir / "ws.png"),
            "--out",
            str(out),
        ]
    )
    text = capsys.readouterr().out
    assert rc == 0, text
    mask = load_mask(out / "mask.png")
    assert mask.any() and not (mask & ~workspace).any()
    trace = json.loads((out / "trace.json").read_text())
    px = trace["placement"]["pixel"]
    assert px["object_id"] == 1 and "placement:" in text and "object #1" in text
    assert workspace[int(px["y"]), int(px["x"])]
    # an empty or wrongly sized workspace is one clear error line
    save_png(scene_dir / "empty.png", np.zeros((H, W), bool))
    rc = main(
        [
            "ground",
            str(scene_dir / "s0.json"),
            "left of the mug",
            "--no-refine",
            "--workspace",
            str(scene_dir / "empty.png"),
            "--out",
            str(out),
        ]
    )
    assert rc != 0 and "workspace" in capsys.readouterr().err


def test_ground_says_how_it_read_a_typing_slip(scene_dir, capsys):
    out = scene_dir / "slip"
    rc = _ground_with_objects(scene_dir, out, "put it rigth of the mgu")
    assert rc == 0
    printed = capsys.readouterr().out
    assert "understood: read 'rigth' as 'right'; read 'mgu' as 'mug'" in printed
    trace = json.loads((out / "trace.json").read_text())
    assert trace["coarse"]["backend_info"]["spelling"] == [
        "read 'rigth' as 'right'",
        "read 'mgu' as 'mug'",
    ]
    assert load_mask(out / "mask.png")[:, 60:].any()  # right of the mug


def test_ground_whole_image_turns_the_table_estimate_off(scene_dir, capsys):
    out = scene_dir / "whole"
    rc = _ground_with_objects(scene_dir, out, "above the mug", "--whole-image")
    assert rc == 0
    trace = json.loads((out / "trace.json").read_text())
    assert trace["workspace"] == {"source": "whole image", "share": None}
