"""Native answer forms, on literal strings from each family's documentation."""

from __future__ import annotations

import pytest

from c2fspace.core.errors import ParseError
from c2fspace.reasoning.visual_prompt import GridLayout
from c2fspace.reasoning.vlm.frames import parse_frame
from c2fspace.reasoning.vlm.native import parse_native
from c2fspace.reasoning.vlm.wire import parse_points, parse_proposal

# QwenLM/Qwen2.5-VL cookbooks/spatial_understanding.ipynb (cakes.png, 1024x1024)
QWEN_ONE = '{"bbox_2d": [765, 394, 891, 550], "label": "top right brown cake"}'
QWEN_MANY = """```json
[
    {"bbox_2d": [139, 768, 315, 954], "label": "small cake"},
    {"bbox_2d": [366, 679, 536, 849], "label": "small cake"}
]
```"""
QWEN_LARGE = '{"bbox_2d": [1098, 1304, 1576, 1900], "label": "shadow of the paper fox"}'
QWEN_TEXT = "43,378,996,957 cakes"  # the cookbook's plain-text form
QWEN_POINT = '{"point_2d": [512, 300], "label": "cake"}'  # the listed point_2d form
# google-gemini/cookbook quickstarts/Spatial_understanding.ipynb (Cupcakes.jpg)
GEMINI_BOXES = """[
  {"box_2d": [393, 67, 574, 206], "label": "red sprinkle topping"},
  {"box_2d": [379, 248, 539, 370], "label": "pink swirl topping with sprinkles"}
]"""
# Gemini Robotics-ER pointing: [{"point": [y, x], "label": <label1>}, ...], 0-1000
GEMINI_POINT = '[{"point": [600, 250], "label": "mug"}]'
# allenai/molmo olmo/data/data_formatter.py points_to_text (values illustrative)
MOLMO_ONE = '<point x="61.5" y="40.6" alt="the mug">the mug</point>'
MOLMO_MANY = '<points x1="10.0" y1="20.0" x2="30.0" y2="20.0" alt="cups">cups</points>'


def test_qwen_boxes_are_absolute_pixels_x_first():
    frame = parse_frame("resized:1024x1024")
    assert parse_native(QWEN_ONE, ("qwen",), frame).boxes == [(765, 394, 891, 550)]
    many = parse_native(QWEN_MANY, ("qwen",), frame)
    assert many.boxes == [(139, 768, 315, 954), (366, 679, 536, 849)] and many.form == "qwen"
    big = parse_native(QWEN_LARGE, ("qwen",), parse_frame("resized:2000x2000"))
    assert big.boxes == [(1098, 1304, 1576, 1900)]  # over 1000: not normalised
    assert parse_native(QWEN_TEXT, ("qwen",), frame).boxes == [(43, 378, 996, 957)]
    assert parse_native(QWEN_POINT, ("qwen",), frame).points == [(512, 300)]


def test_gemini_pairs_are_y_first_and_swapped():
    frame = parse_frame("0-1000:yx")
    ans = parse_native(GEMINI_BOXES, ("gemini",), frame)
    assert ans.boxes == [(67, 393, 206, 574), (248, 379, 370, 539)]
    assert parse_native(GEMINI_POINT, ("gemini",), frame).points == [(250, 600)]


def test_molmo_point_tags_are_percent():
    frame = parse_frame("0-100")
    assert parse_native(MOLMO_ONE, ("molmo",), frame).points == [(61.5, 40.6)]
    assert parse_native(MOLMO_MANY, ("molmo",), frame).points == [(10, 20), (30, 20)]
    # molmo's extract_points discards values over 100
    assert not parse_native('<point x="150.0" y="20.0" alt="a">a</point>', ("molmo",), frame)


def test_forms_are_only_accepted_where_the_profile_allows_them():
    with pytest.raises(ParseError):
        parse_proposal(QWEN_ONE, (1024, 1024), "resized:1024x1024")
    assert not parse_native(MOLMO_ONE, ("qwen", "gemini"), parse_frame("0-100"))


def test_native_answers_become_ellipses_and_points_in_original_pixels():
    # a 1000 x 500 image shown unscaled without margins: the picture is the image
    layout = GridLayout(500, 1000, 0, 0, 500, 1000, step=0)
    (e,) = parse_proposal(
        '[{"box_2d": [200, 100, 600, 500], "label": "x"}]',
        (500, 1000),
        "0-1000:yx",
        layout,
        ("gemini",),
    )
    # y 200..600 of 500 px -> 100..300 (edges), x 100..500 of 1000 px -> 100..500
    assert (e.cx, e.cy, e.a, e.b) == pytest.approx((299.5, 199.5, 200, 100))
    (e,) = parse_proposal(MOLMO_MANY, (500, 1000), "0-100", layout, ("molmo",))
    assert (e.cx, e.cy) == pytest.approx((199.5, 99.5))
    pts = parse_points(MOLMO_ONE, (500, 1000), "0-100", layout, ("molmo",))
    assert pts.tolist() == [pytest.approx([614.5, 202.5])]
    pts = parse_points(
        QWEN_ONE,
        (1024, 1024),
        "resized:1024x1024",
        GridLayout(1024, 1024, 0, 0, 1024, 1024, step=0),
        ("qwen",),
    )
    assert pts.tolist() == [pytest.approx([828, 472])]  # the box's centre


# zai-org/GLM-V skills/glmv-grounding/SKILL.md: boxes [[x1, y1, x2, y2], ...] in the answer box
GLM_BOXES = "<|begin_of_box|>[[100, 200, 300, 400], [500, 600, 700, 800]]<|end_of_box|>"
GLM_POINTS = "<|begin_of_box|>[[250, 300]]<|end_of_box|>"
# DeepSeek-VL2 grounding (as roboflow/supervision's tests quote it)
DEEPSEEK = "<|ref|>cat<|/ref|><|det|>[[100, 200, 300, 400]]<|/det|>"
# MiniCPM-V (OpenBMB/MiniCPM-V #982) and Doubao's <bbox>
MINICPM = "<ref>book</ref><box>120 80 460 390</box>"
MINICPM_POINT = "<point>512 300</point>"
DOUBAO = "<bbox>12 34 560 780</bbox>"
# PaliGemma detection: y1 x1 y2 x2 in 1/1024 bins, then the label
PALIGEMMA = "<loc0256><loc0128><loc0768><loc0512> cat ; <loc0010><loc0020><loc0030><loc0040> dog"
FLORENCE = "a cat<loc_100><loc_200><loc_300><loc_400>"
LLAVA = "The mug is at [0.12, 0.34, 0.56, 0.78]."


def test_glm_deepseek_minicpm_doubao_boxes_are_x_first():
    f1000 = parse_frame("0-1000")
    assert parse_native(GLM_BOXES, ("glm",), f1000).boxes == [
        (100, 200, 300, 400),
        (500, 600, 700, 800),
    ]
    glm = parse_native(GLM_POINTS, ("glm",), f1000)
    assert glm.points == [(250, 300)] and not glm.boxes
    assert parse_native(DEEPSEEK, ("deepseek",), parse_frame("0-999")).boxes == [
        (100, 200, 300, 400)
    ]
    assert parse_native(MINICPM, ("tagged",), f1000).boxes == [(120, 80, 460, 390)]
    assert parse_native(MINICPM_POINT, ("tagged",), f1000).points == [(512, 300)]
    assert parse_native(DOUBAO, ("tagged",), f1000).boxes == [(12, 34, 560, 780)]
    assert not parse_native(DEEPSEEK, ("glm", "tagged"), f1000)


def test_location_tokens_paligemma_y_first_florence_x_first():
    pali = parse_native(PALIGEMMA, ("paligemma",), parse_frame("0-1024:yx"))
    assert pali.boxes == [(128, 256, 512, 768), (20, 10, 40, 30)]
    assert parse_native(FLORENCE, ("florence",), parse_frame("0-1000")).boxes == [
        (100, 200, 300, 400)
    ]
    # 1/1024 bins over a 1024 x 512 picture, no margins: bin 256 of x is pixel 256
    layout = GridLayout(512, 1024, 0, 0, 512, 1024, step=0)
    (e,) = parse_proposal(PALIGEMMA.split(" ;")[0], (512, 1024), "0-1024:yx", layout,
                          forms=("paligemma",))  # fmt: skip
    assert e.cx == pytest.approx(320, abs=1) and e.cy == pytest.approx(256, abs=1)


def test_bare_lists_take_boxes_before_points_and_need_the_form():
    frame = parse_frame("normalized")
    assert parse_native(LLAVA, ("lists",), frame).boxes == [(0.12, 0.34, 0.56, 0.78)]
    two = parse_native("from [10, 20] to [30, 40], box [1, 2, 3, 4]", ("lists",), frame)
    assert two.boxes == [(1, 2, 3, 4)] and not two.points
    assert not parse_native(LLAVA, ("qwen", "glm"), frame)
