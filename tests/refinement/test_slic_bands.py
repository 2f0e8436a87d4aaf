"""SLIC with scikit-image's kernel in row bands and a chosen search window.

The banded SLIC must give scikit-image's own labels, bit for bit, at its window
(2.0) for any number of threads, and the same labels for any number of threads
at a smaller window; a smaller window must scan less and still give connected
superpixels near the asked count.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from skimage.segmentation import slic

from c2fspace.core.errors import RefinementError
from c2fspace.refinement import slic_bands
from c2fspace.refinement.slic_bands import banded_slic, kernel_available
from c2fspace.refinement.superpixels import SuperpixelConfig, grayscale, slic_superpixels


def _scene(seed: int, shape: tuple[int, int]) -> np.ndarray:
    """A gray table with textured boxes and discs: float32 (H, W) in [0, 1]."""
    rng = np.random.default_rng(seed)
    h, w = shape
    image = np.clip(0.55 + rng.normal(0, 0.03, (h, w)), 0, 1)
    yy, xx = np.mgrid[:h, :w]
    for _ in range(6):
        cy, cx, r = rng.integers(0, h), rng.integers(0, w), rng.integers(6, max(8, h // 5))
        image[(yy - cy) ** 2 + (xx - cx) ** 2 < r * r] = rng.uniform(0, 1)
        y, x = int(rng.integers(0, h - 8)), int(rng.integers(0, w - 8))
        image[y : y + int(rng.integers(5, 40)), x : x + int(rng.integers(5, 40))] = rng.uniform(
            0, 1
        )
    return image.astype(np.float32)


def _skimage(gray: np.ndarray, n: int, iters: int, sigma: float = 0.0) -> np.ndarray:
    return slic(
        gray,
        n_segments=n,
        compactness=0.1,
        max_num_iter=iters,
        sigma=sigma,
        channel_axis=None,
        start_label=0,
    )


pytestmark = pytest.mark.skipif(not kernel_available(), reason="scikit-image lacks the kernel")


@pytest.mark.parametrize(
    "shape, n, iters, sigma",
    [
        ((240, 320), 125, 5, 0.0),
        ((480, 640), 500, 3, 0.0),
        ((320, 240), 125, 5, 0.0),  # portrait
        ((97, 131), 40, 4, 0.0),  # odd sizes
        ((240, 320), 125, 5, 1.0),  # pre-smoothing
    ],
)
@pytest.mark.parametrize("threads", [1, 2, 3])
def test_at_scikit_image_window_the_labels_are_scikit_image_s_for_any_threads(
    shape, n, iters, sigma, threads
):
    gray = _scene(sum(shape) + iters, shape)
    ours = banded_slic(gray, n, 0.1, iters, window=2.0, threads=threads, sigma=sigma)
    np.testing.assert_array_equal(ours, _skimage(gray, n, iters, sigma))


@pytest.mark.parametrize("window", [1.6, 1.2])
def test_a_smaller_window_gives_the_same_labels_on_any_number_of_threads(window):
    gray = _scene(3, (480, 640))
    one = banded_slic(gray, 500, 0.1, 5, window=window, threads=1)
    for threads in (2, 3):
        np.testing.assert_array_equal(banded_slic(gray, 500, 0.1, 5, window, threads), one)


def test_a_smaller_window_changes_few_pixels_and_keeps_superpixels_connected():
    from skimage.measure import label

    yy, xx = np.mgrid[:240, :320]
    checks = (((xx // 37) + (yy // 29)) % 2).astype(np.float32)
    # on a checkerboard pixels reach for far centres of their own colour: the window matters
    assert not np.array_equal(banded_slic(checks, 125, 0.1, 5, 1.6), _skimage(checks, 125, 5))
    gray = _scene(4, (480, 640))
    ref = _skimage(gray, 500, 5)
    ours = banded_slic(gray, 500, 0.1, 5, window=1.6)
    # share of pixels in the superpixel of ours that best matches their reference one
    m = int(ours.max()) + 1
    joint = np.bincount(ref.ravel() * m + ours.ravel(), minlength=(int(ref.max()) + 1) * m)
    agree = joint.reshape(-1, m).max(axis=1).sum() / ref.size
    assert agree > 0.95, agree
    n = m
    assert 0.8 * 494 <= n <= 1.2 * 494, n
    comp = label(ours + 1, connectivity=1, background=0)
    pairs = np.unique(np.stack([ours.ravel(), comp.ravel()]), axis=1)
    assert (np.bincount(pairs[0], minlength=n) == 1).all()


def test_the_window_scans_fewer_pixels(monkeypatch):
    """The kernel's window is set by the number of centres it is given: count
    the pixels it can scan per call through the centres it receives."""
    seen: list[int] = []
    real, connect = slic_bands._kernel()

    def spy(image, mask, centres, *args, **kwargs):
        rows, cols = image.shape[1], image.shape[2]
        seen.append(slic_bands._grid_step(rows, cols, centres.shape[0])[0])
        return real(image, mask, centres, *args, **kwargs)

    monkeypatch.setattr(slic_bands, "_kernel", lambda: (spy, connect))
    gray = _scene(5, (480, 640))
    banded_slic(gray, 500, 0.1, 2, window=2.0)
    banded_slic(gray, 500, 0.1, 2, window=1.6)
    # one call per run on one thread: +-50 px, then +-40 px at a 25 px grid
    assert seen == [25, 20]
    seen.clear()
    banded_slic(gray, 500, 0.1, 2, window=1.6, threads=2)  # bands: a call per band and iteration
    assert seen == [20] * 4


def test_a_centre_left_without_pixels_does_not_break_the_run():
    # a flat image with one bright dot: centres collapse and some lose every pixel
    gray = np.zeros((120, 160), np.float32)
    gray[60, 80] = 1.0
    for threads in (1, 2):
        labels = banded_slic(gray, 48, 0.1, 10, window=1.6, threads=threads)
        assert labels.shape == gray.shape and labels.min() == 0
    np.testing.assert_array_equal(
        banded_slic(gray, 48, 0.1, 10, window=2.0, threads=2), _skimage(gray, 48, 10)
    )


def test_window_and_threads_are_checked():
    gray = _scene(6, (60, 80))
    with pytest.raises(RefinementError, match="window"):
        banded_slic(gray, 20, 0.1, 2, window=0)
    with pytest.raises(RefinementError, match="window"):
        banded_slic(gray, 20, 0.1, 2, window=2.5)
    with pytest.raises(RefinementError, match="threads"):
        banded_slic(gray, 20, 0.1, 2, threads=0)


def test_without_the_kernel_it_warns_once_and_runs_scikit_image(monkeypatch):
    monkeypatch.setattr(slic_bands, "_kernel", lambda: None)
    monkeypatch.setattr(slic_bands, "_WARNED", False)
    gray = _scene(7, (120, 160))
    with pytest.warns(UserWarning, match="lacks the SLIC kernel"):
        first = banded_slic(gray, 48, 0.1, 5, window=1.6)
    np.testing.assert_array_equal(first, _skimage(gray, 48, 5))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        banded_slic(gray, 48, 0.1, 5, window=1.6)  # no second warning


def test_the_config_carries_the_window_and_old_files_read_as_scikit_image_s():
    assert SuperpixelConfig().window == 1.6
    assert SuperpixelConfig.from_dict({"n_segments": 500}).window == 2.0
    assert SuperpixelConfig.for_method("skimage", window=1.2).window == 1.2
    with pytest.raises(RefinementError, match="window"):
        SuperpixelConfig(window=0.0)
    rgb = np.repeat((_scene(8, (120, 160)) * 255).astype(np.uint8)[..., None], 3, axis=2)
    gray = grayscale(rgb)
    a = slic_superpixels(gray, SuperpixelConfig(n_segments=500, window=1.6))
    b = slic_superpixels(gray, SuperpixelConfig(n_segments=500, window=1.6), threads=2)
    np.testing.assert_array_equal(a, b)


def test_one_kernel_call_and_the_iteration_loop_give_the_same_labels(monkeypatch):
    """One thread runs every iteration in one kernel call; the loop (the bands'
    path, and the fallback when a pixel is left without a centre) must agree."""
    gray = _scene(9, (480, 640))
    calls: list[int] = []
    real = slic_bands._whole_image

    def counted(*args):
        calls.append(1)
        return real(*args)

    monkeypatch.setattr(slic_bands, "_whole_image", counted)
    one_call = banded_slic(gray, 500, 0.1, 5, window=1.6)
    assert calls == [1]
    monkeypatch.setattr(slic_bands, "_whole_image", lambda *args: None)
    np.testing.assert_array_equal(banded_slic(gray, 500, 0.1, 5, window=1.6), one_call)
