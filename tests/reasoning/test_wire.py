from __future__ import annotations

import math

import numpy as np
import pytest

from c2fspace.core.errors import ConfigError, ParseError
from c2fspace.reasoning.visual_prompt import grid_layout
from c2fspace.reasoning.vlm.frames import parse_frame
from c2fspace.reasoning.vlm.wire import (
    extract_json,
    parse_analysis,
    parse_points,
    parse_proposal,
    parse_verdict,
)

SHAPE = (480, 640)
GOOD = (
    '{"reasoning": "right of the mug", "center_coordinates": [[400, 200], [420, 260]],'
    ' "semi_axes_lengths": [[60, 40], [30, 50]], "angle": [0, 10]}'
)


@pytest.mark.parametrize(
    "text",
    [
        GOOD,
        "```json\n" + GOOD + "\n```",
        "Sure! Here is the region:\n```\n" + GOOD + "\n```\nHope it helps.",
        "I think the answer is " + GOOD + " as shown.",
        "  \n" + GOOD + "\n\n",
    ],
)
def test_proposal_from_structured_fenced_and_embedded_json(text):
    ellipses = parse_proposal(text, SHAPE)
    assert len(ellipses) == 2
    assert (ellipses[0].cx, ellipses[0].cy, ellipses[0].a, ellipses[0].b) == (400, 200, 60, 40)
    # a < b is swapped safely, turning the angle by 90 degrees
    assert (ellipses[1].a, ellipses[1].b, ellipses[1].angle) == (50, 30, 100)


@pytest.mark.parametrize(
    "text, message",
    [
        ('{"center_coordinates": [[400, 200]], "semi_axes_lengths": [[60, 4', "truncated"),
        ('```json\n{"reasoning": "x", "center_coordinates": [[1, 2]]', "truncated"),
        ("The region is to the right of the mug.", "no JSON"),
        ("", "empty"),
        ('{"reasoning": "no region"}', "center_coordinates"),
        (
            '{"center_coordinates": [[700, 200]], "semi_axes_lengths": [[60, 40]], "angle": [0]}',
            "outside the image",
        ),
        (
            '{"center_coordinates": [[300, -5]], "semi_axes_lengths": [[60, 40]], "angle": [0]}',
            "outside the image",
        ),
        (
            '{"center_coordinates": [[300, 200]], "semi_axes_lengths": [[0, 40]], "angle": [0]}',
            "positive",
        ),
        (
            '{"center_coordinates": [[300, 200]], "semi_axes_lengths": [[-3, 40]], "angle": [0]}',
            "positive",
        ),
        (
            '{"center_coordinates": [[300, 200], [100, 100]], "semi_axes_lengths": [[60, 40]],'
            ' "angle": [0, 0]}',
            "one entry per ellipse",
        ),
        (
            '{"center_coordinates": [["300", 200]], "semi_axes_lengths": [[60, 40]], "angle": [0]}',
            "number",
        ),
        (
            '{"center_coordinates": [[300, 200, 5]], "semi_axes_lengths": [[60, 40]], "angle": [0]}',
            "pair",
        ),
        ('{"center_coordinates": [], "semi_axes_lengths": [], "angle": []}', "no ellipse"),
    ],
)
def test_invalid_proposals_ask_for_a_reask(text, message):
    with pytest.raises(ParseError, match=message):
        parse_proposal(text, SHAPE)


def test_proposal_normalises_angles_and_accepts_single_pairs():
    (e,) = parse_proposal(
        {"center_coordinates": [100, 50], "semi_axes_lengths": [30, 10], "angle": -30},
        SHAPE,
    )
    assert (e.cx, e.cy, e.a, e.b) == (100, 50, 30, 10)
    assert e.angle == pytest.approx(150.0)
    (e,) = parse_proposal(
        {"center_coordinates": [[1, 1]], "semi_axes_lengths": [[5, 5]], "angle": [540]}, SHAPE
    )
    assert e.angle == 0.0


def test_proposal_never_evaluates_code():
    with pytest.raises(ParseError):
        parse_proposal('{"center_coordinates": [[__import__("os").getpid(), 1]]}', SHAPE)


def test_normalised_frame_converts_through_the_prompt_layout():
    layout = grid_layout(SHAPE)
    frame = parse_frame("0-1000")
    # the centre of original pixel (320, 240) in the prompt, in 0-1000 units counted
    # from the picture's edge (pixel k spans k .. k + 1 of edge coordinates)
    px, py = layout.to_prompt(320, 240)
    cx = 1000 * (px + 0.5) / layout.prompt_width
    cy = 1000 * (py + 0.5) / layout.prompt_height
    ax = 1000 * 50 / layout.prompt_width  # 50 px along x
    by = 1000 * 20 / layout.prompt_height  # 20 px along y
    (e,) = parse_proposal(
        {"center_coordinates": [[cx, cy]], "semi_axes_lengths": [[ax, by]], "angle": [0]},
        SHAPE,
        frame,
        layout,
    )
    assert (e.cx, e.cy) == (pytest.approx(320), pytest.approx(240))
    assert (e.a, e.b, e.angle) == (pytest.approx(50), pytest.approx(20), pytest.approx(0, abs=1e-6))
    # a 90-degree ellipse maps its a axis along y
    (e,) = parse_proposal(
        {"center_coordinates": [[cx, cy]], "semi_axes_lengths": [[by, ax]], "angle": [90]},
        SHAPE,
        frame,
        layout,
    )
    assert e.a == pytest.approx(50) and e.b == pytest.approx(20)
    assert min(e.angle, 180 - e.angle) == pytest.approx(0, abs=1e-6)


@pytest.mark.parametrize(
    "name, kind",
    [
        ("pixel", "pixel"),
        ("normalized", "scaled"),
        ("0-100", "scaled"),
        ("resized:1024x768", "resized"),
    ],
)
def test_frames_round_trip(name, kind):
    frame = parse_frame(name)
    assert frame.kind == kind
    layout = grid_layout(SHAPE)
    x, y = frame.point_from_pixels(123.0, 321.0, layout)
    assert frame.point_to_pixels(x, y, layout) == (pytest.approx(123.0), pytest.approx(321.0))


def test_unknown_frame_is_an_error():
    with pytest.raises(ConfigError, match="coordinate frame"):
        parse_frame("polar")


@pytest.mark.parametrize(
    "text, passed",
    [
        ('{"reasoning": "ok", "judgment": "pass"}', True),
        ('{"reasoning": "too far left", "judgment": "fail"}', False),
        ('```json\n{"reasoning": "fine", "judgment": "PASS"}\n```', True),
        ('Verdict: {"judgment": "fail", "reasoning": "on the mug"}', False),
    ],
)
def test_verdicts(text, passed):
    v = parse_verdict(text)
    assert v.passed is passed and v.queried and v.reasoning


@pytest.mark.parametrize(
    "text", ['{"reasoning": "hmm", "judgment": "maybe"}', '{"reasoning": "x"}', '{"judgment": "pa']
)
def test_bad_verdicts(text):
    with pytest.raises(ParseError):
        parse_verdict(text)


def test_analysis():
    a = parse_analysis(
        '{"reasoning": "two hops", "multi_hop": true, "needs_distance": true,'
        ' "object_phrases": ["the spoon", "the cupcake", " "], "segments": ["right of the cupcake"]}'
    )
    assert a.multi_hop and a.needs_distance
    assert a.object_phrases == ("the spoon", "the cupcake")
    assert a.segments == ("right of the cupcake",)
    with pytest.raises(ParseError, match="true or false"):
        parse_analysis('{"multi_hop": 3, "needs_distance": false}')


def test_points_drop_outside_and_need_one_inside():
    pts = parse_points('{"reasoning": "", "points": [[10, 20], [1000, 5], [30.5, 40]]}', SHAPE)
    assert isinstance(pts, np.ndarray) and pts.shape == (2, 2)
    assert pts[1].tolist() == [30.5, 40.0]
    with pytest.raises(ParseError, match="outside"):
        parse_points('{"points": [[-1, -1]]}', SHAPE)
    with pytest.raises(ParseError):
        parse_points('{"points": [[1, 2], [3', SHAPE)


def test_extract_json_prefers_the_first_complete_object():
    assert extract_json('noise {"a": 1} more {"b": 2}') == {"a": 1}
    assert math.isnan(extract_json('{"nan": NaN}')["nan"])  # then rejected by parse_*
    with pytest.raises(ParseError):
        extract_json("[1, 2, 3]")


def test_non_finite_numbers_are_rejected():
    with pytest.raises(ParseError, match="finite"):
        parse_proposal(
            '{"center_coordinates": [[NaN, 1]], "semi_axes_lengths": [[5, 5]], "angle": [0]}', SHAPE
        )
    assert math.isfinite(parse_proposal(GOOD, SHAPE)[0].cx)


def test_thinking_blocks_are_ignored():
    text = '<think>maybe {"judgment": "pass", "reasoning": "draft"}</think>\n{"reasoning": "final", "judgment": "fail"}'
    v = parse_verdict(text)
    assert not v.passed and v.reasoning == "final"
    with pytest.raises(ParseError, match="empty"):
        parse_verdict('<think>{"judgment": "pass"} still thinking')


@pytest.mark.parametrize(
    "name, kind, order, canonical",
    [
        ("0-1000:yx", "scaled", "yx", "0-1000:yx"),
        ("norm1000", "scaled", "xy", "0-1000"),
        ("picture", "picture", "xy", "picture"),
        ("resized", "resized", "xy", "resized"),
        ("resized:640x480:yx", "resized", "yx", "resized:640x480:yx"),
    ],
)
def test_frame_names_with_axis_order(name, kind, order, canonical):
    f = parse_frame(name)
    assert (f.kind, f.axis_order, f.name) == (kind, order, canonical)
    assert f.order(1, 2) == ((2, 1) if order == "yx" else (1, 2))


def test_yx_frame_reads_pairs_y_first():
    layout = grid_layout(SHAPE, use_grid=False)
    (e,) = parse_proposal(
        {"center_coordinates": [[100, 300]], "semi_axes_lengths": [[20, 10]], "angle": [0]},
        SHAPE,
        "picture:yx",
        layout,
    )
    assert (e.cx, e.cy) == (300, 100)


def test_a_truncated_answer_of_ours_is_not_read_as_a_family_form():
    # its number lists are our own fields cut off, not bare boxes of LLaVA or CogVLM
    from c2fspace.reasoning.vlm.frames import parse_frame
    from c2fspace.reasoning.vlm.wire import native_frame_read, read_native

    text = '{"center_coordinates": [[0.4, 0.2]], "semi_axes_lengths": [[0.1, 0.'
    assert read_native(text, (), parse_frame("pixel")) is None
    assert native_frame_read(text, ()) is None
    with pytest.raises(ParseError, match="truncated"):
        parse_proposal(text, (480, 640))


def test_a_self_identifying_form_is_read_in_its_familys_frame_under_any_profile():
    from c2fspace.reasoning.vlm.wire import native_frame_read

    # DeepSeek-VL2's det tokens, 0-999 over the picture: (100, 200)-(300, 400)
    text = "<|ref|>the spot<|/ref|><|det|>[[156, 416, 468, 832]]<|/det|>"
    (e,) = parse_proposal(text, (480, 640))
    assert native_frame_read(text, ()) == "0-999"
    assert abs(e.cx - 200.0) < 1.5 and abs(e.cy - 300.0) < 1.5
    assert abs(e.a - 100.0) < 1.5 and abs(e.b - 100.0) < 1.5
