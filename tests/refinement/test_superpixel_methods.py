"""The two SLIC implementations the refiner reads, and which one a weights file names."""

from __future__ import annotations

import numpy as np
import pytest

from c2fspace.core.errors import RefinementError
from c2fspace.refinement import Refiner
from c2fspace.refinement.refiner import RefinerSpec
from c2fspace.refinement.superpixels import SuperpixelConfig, grayscale, slic_superpixels


def _table(seed: int = 0, shape: tuple[int, int] = (240, 320)) -> np.ndarray:
    """A textured gray table with a few flat boxes: uint8 (H, W, 3)."""
    rng = np.random.default_rng(seed)
    h, w = shape
    image = np.clip(140 + rng.normal(0, 8, (h, w, 3)), 0, 255).astype(np.uint8)
    for _ in range(4):
        y, x = int(rng.integers(0, h - 60)), int(rng.integers(0, w - 60))
        image[y : y + int(rng.integers(20, 60)), x : x + int(rng.integers(20, 60))] = rng.integers(
            0, 255, 3
        )
    return image


def _components_per_label(labels: np.ndarray) -> np.ndarray:
    """4-connected components of each label: int (N,)."""
    from skimage.measure import label

    comp = label(labels + 1, connectivity=1, background=0)
    n = int(labels.max()) + 1
    pairs = np.unique(np.stack([labels.ravel(), comp.ravel()]), axis=1)
    return np.bincount(pairs[0], minlength=n)


@pytest.mark.parametrize("method", ["opencv", "skimage"])
def test_both_methods_give_sequential_connected_superpixels_near_the_asked_count(method):
    gray = grayscale(_table())
    config = SuperpixelConfig(n_segments=500, method=method)  # 125 for 320x240
    labels = slic_superpixels(gray, config)
    assert labels.dtype == np.int32 and labels.shape == gray.shape
    n = int(labels.max()) + 1
    assert np.bincount(labels.ravel()).all()  # every label 0 .. N-1 used
    assert 0.6 * 125 <= n <= 1.4 * 125, n
    assert (_components_per_label(labels) == 1).all()


def test_the_methods_differ_and_each_is_deterministic():
    gray = grayscale(_table(1))
    cv_a = slic_superpixels(gray, SuperpixelConfig.for_method("opencv"))
    cv_b = slic_superpixels(gray, SuperpixelConfig.for_method("opencv"))
    sk = slic_superpixels(gray, SuperpixelConfig(method="skimage", max_num_iter=5))
    np.testing.assert_array_equal(cv_a, cv_b)
    assert not np.array_equal(cv_a, sk)


def test_more_iterations_move_the_opencv_boundaries():
    gray = grayscale(_table(2))
    one = slic_superpixels(gray, SuperpixelConfig.for_method("opencv", 1))
    four = slic_superpixels(gray, SuperpixelConfig.for_method("opencv", 4))
    assert not np.array_equal(one, four)


def test_the_ruler_changes_the_opencv_boundaries_and_is_recorded():
    gray = grayscale(_table(2))
    smooth = SuperpixelConfig.for_method("opencv", 2, ruler=25.5)
    assert smooth.ruler == 25.5 and SuperpixelConfig.for_method("opencv").ruler == 20.0
    assert SuperpixelConfig.from_dict(smooth.to_dict()) == smooth
    a = slic_superpixels(gray, smooth)
    b = slic_superpixels(gray, SuperpixelConfig.for_method("opencv", 2, ruler=5.0))
    assert not np.array_equal(a, b)


def test_a_weights_spec_without_a_method_is_read_as_scikit_image():
    d = SuperpixelConfig.for_method("opencv").to_dict()
    assert d["method"] == "opencv" and d["max_num_iter"] == 2
    del d["method"]
    assert SuperpixelConfig.from_dict(d).method == "skimage"
    fast = RefinerSpec(superpixels=SuperpixelConfig.for_method("opencv"))
    spec = fast.to_dict()
    del spec["superpixels"]["method"]
    assert RefinerSpec.from_dict(spec).superpixels.method == "skimage"
    assert RefinerSpec.from_dict(fast.to_dict()).superpixels.method == "opencv"


def test_bad_settings_are_refused():
    with pytest.raises(RefinementError, match="method"):
        SuperpixelConfig(method="watershed")
    with pytest.raises(RefinementError, match="ruler"):
        SuperpixelConfig(ruler=0)
    with pytest.raises(RefinementError, match="method"):
        SuperpixelConfig.for_method("felzenszwalb")
    assert SuperpixelConfig.for_method("skimage") == SuperpixelConfig()
    assert SuperpixelConfig.for_method("opencv", iterations=3).max_num_iter == 3


def test_an_opencv_without_ximgproc_gets_an_actionable_error(monkeypatch):
    import cv2

    monkeypatch.delattr(cv2, "ximgproc", raising=False)
    with pytest.raises(RefinementError, match="opencv-contrib-python-headless"):
        slic_superpixels(grayscale(_table()), SuperpixelConfig(method="opencv"))


def test_the_shipped_weights_name_their_superpixel_method():
    spec = Refiner.load().spec
    assert spec.superpixels.method in ("opencv", "skimage")
    labels = slic_superpixels(grayscale(_table(3, (480, 640))), spec.superpixels)
    assert 350 <= int(labels.max()) + 1 <= 650


@pytest.mark.parametrize("method", ["skimage", "opencv"])
def test_pixel_noise_does_not_collapse_the_superpixels(method):
    """Uniform noise scatters SLIC's assignment into specks that connectivity merges
    into one segment; the refiner then has one node and no place to prefer. SLIC is
    run again on the smoothed gray, so the count stays near the one asked."""
    from c2fspace.refinement import superpixels as sp

    rng = np.random.default_rng(0)
    noise = rng.integers(0, 256, (240, 320, 3), dtype=np.uint8)
    config = SuperpixelConfig.for_method(method)
    want = config.segments_for((240, 320))
    labels = slic_superpixels(grayscale(noise), config)
    assert labels.max() + 1 >= sp.COLLAPSE_SHARE * want
    # the retry only runs when SLIC collapsed: an ordinary table keeps its labels
    table = grayscale(_table(3))
    plain = sp._slic(table, want, config, 1)
    np.testing.assert_array_equal(slic_superpixels(table, config), plain)
