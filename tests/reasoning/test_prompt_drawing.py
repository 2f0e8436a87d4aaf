"""Lazily drawn visual prompts, and the cheaper tint and flat-share: same pictures as before."""

from __future__ import annotations

import numpy as np
import pytest

from c2fspace.core.region import InstructionAnalysis
from c2fspace.core.scene import Scene
from c2fspace.reasoning import visual_prompt as vp
from c2fspace.reasoning.backend import ValidationRequest
from c2fspace.reasoning.prompt_drawing import PromptDrawing, PromptPictures
from c2fspace.reasoning.vlm.messages import _flat_share


def _image(seed: int, shape=(120, 160)) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 256, (*shape, 3), dtype=np.uint8)


@pytest.mark.parametrize("use_grid", [True, False])
@pytest.mark.parametrize("with_region", [True, False])
def test_a_drawing_is_the_visual_prompt_and_its_shape_is_known_before(use_grid, with_region):
    image = _image(0)
    region = None
    if with_region:
        region = np.zeros(image.shape[:2], bool)
        region[30:70, 40:110] = True
    drawing = PromptDrawing(image, region, use_grid)
    assert not drawing.drawn
    expected, _ = vp.make_visual_prompt(image, region, use_grid)
    assert drawing.shape == expected.shape
    picture = drawing.picture()
    assert drawing.drawn and np.array_equal(picture, expected)
    assert drawing.picture() is picture  # drawn once


def test_prompt_pictures_draw_only_what_is_read():
    image = _image(1)
    a, b = PromptDrawing(image, None, True), PromptDrawing(image, None, False)
    pictures = PromptPictures({"round0-propose": a, "round0-validate": b})
    assert list(pictures) == ["round0-propose", "round0-validate"] and len(pictures) == 2
    assert pictures.shape("round0-validate") == image.shape
    assert not a.drawn and not b.drawn
    assert np.array_equal(pictures["round0-validate"], image)
    assert b.drawn and not a.drawn
    with pytest.raises(TypeError):
        pictures["x"] = image  # type: ignore[index]


def _request(mask: np.ndarray, image: np.ndarray, **picture) -> ValidationRequest:
    return ValidationRequest(
        scene=Scene(image=image),
        instruction="put it here",
        analysis=InstructionAnalysis(),
        ellipses=[],
        mask=mask,
        overlap=mask,
        **picture,
    )


def test_a_request_reads_its_drawing_as_an_array():
    image = _image(2)
    mask = np.zeros(image.shape[:2], bool)
    mask[10:20, 10:30] = True
    drawing = PromptDrawing(image, mask, True)
    req = _request(mask, image, visual_prompt=drawing)
    assert not drawing.drawn
    assert isinstance(req.visual_prompt, np.ndarray) and drawing.drawn
    assert np.array_equal(req.visual_prompt, vp.make_visual_prompt(image, mask)[0])
    assert _request(mask, image, visual_prompt=image).visual_prompt is image
    with pytest.raises(TypeError):  # still a required field
        _request(mask, image)


def test_the_tint_table_gives_the_float_formula_bit_for_bit():
    import cv2

    rng = np.random.default_rng(3)
    red = np.asarray(vp.REGION_RGB, dtype=np.float32)
    for k in range(10):
        image = _image(10 + k, (64, 80))
        mask = np.zeros((64, 80), bool)
        for _ in range(3):  # a few blobs, as a region is
            y, x = (int(v) for v in rng.integers(0, 50, 2))
            mask[y : y + int(rng.integers(12, 30)), x : x + int(rng.integers(12, 40))] = True
        under = image[mask].astype(np.float32)
        tinted = under * (1.0 - vp.REGION_FILL_ALPHA) + red * vp.REGION_FILL_ALPHA
        expected = np.clip(np.rint(tinted), 0, 255).astype(np.uint8)
        got = vp.overlay_region(image, mask)
        # the 2-px outline is drawn over the tint: compare the pixels away from it
        inner = cv2.erode(mask.astype(np.uint8), np.ones((7, 7), np.uint8)).astype(bool)
        inner[:3], inner[-3:], inner[:, :3], inner[:, -3:] = False, False, False, False
        assert inner.sum() > 50
        assert np.array_equal(got[inner], expected[inner[mask]])
        assert np.array_equal(got[~mask & ~_near(mask)], image[~mask & ~_near(mask)])


def _near(mask: np.ndarray) -> np.ndarray:
    import cv2

    return cv2.dilate(mask.astype(np.uint8), np.ones((7, 7), np.uint8)).astype(bool)


def test_the_flat_share_counts_pixels_equal_to_their_left_neighbour():
    rng = np.random.default_rng(4)
    for _ in range(30):
        h, w = (int(v) for v in rng.integers(1, 90, 2))
        image = (rng.random((h, w, 3)) < rng.random()).astype(np.uint8) * int(rng.integers(0, 3))
        rows = image[::4]
        expected = 1.0 if w < 2 else float((rows[:, 1:] == rows[:, :-1]).all(axis=2).mean())
        assert _flat_share(image) == expected
