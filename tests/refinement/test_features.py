"""Vectorised superpixel features against slow, obvious per-superpixel loops."""

from __future__ import annotations

import math

import numpy as np
import pytest

from c2fspace.core.errors import RefinementError
from c2fspace.core.geometry import Ellipse, elliptical_radius, rasterise_ellipses
from c2fspace.core.region import CoarseRegion
from c2fspace.refinement.features import (
    NODE_FEATURES,
    REFERENCE_FEATURES,
    coarse_features,
    coarse_maps,
    image_features,
    node_features,
    object_features,
    object_layout,
    pseudo_logits,
    reference_features,
    superpixel_targets,
)
from c2fspace.refinement.superpixels import (
    SuperpixelConfig,
    SuperpixelIndex,
    grayscale,
    slic_superpixels,
)


@pytest.fixture
def tiny(scene):
    gray = grayscale(scene.image)
    labels = slic_superpixels(gray, SuperpixelConfig(n_segments=1500))
    return gray, labels, SuperpixelIndex.from_labels(labels)


def test_labels_are_sequential_and_many(tiny):
    _, labels, index = tiny
    assert labels.dtype == np.int32
    assert set(np.unique(labels)) == set(range(index.n))
    assert index.n > 20


def test_image_features_match_a_loop(tiny):
    gray, labels, index = tiny
    feats = image_features(index, gray)
    h, w = labels.shape
    for i in range(index.n):
        ys, xs = np.nonzero(labels == i)
        vals = gray[ys, xs]
        expected = [vals.mean(), vals.min(), vals.max(), xs.mean() / (w - 1), ys.mean() / (h - 1)]
        np.testing.assert_allclose(feats[i], expected, rtol=1e-5, atol=1e-6)


def test_coarse_features_targets_and_pseudo_logits_match_a_loop(tiny):
    _, labels, index = tiny
    h, w = labels.shape
    ellipses = [Ellipse(70, 60, 40, 25, 30), Ellipse(120, 30, 15, 10, 0)]
    coarse = CoarseRegion(ellipses, rasterise_ellipses(ellipses, (h, w)))
    smoothed, radius = coarse_maps(coarse)
    np.testing.assert_allclose(smoothed, coarse.smoothed(), atol=1e-6)
    slow_radius = np.minimum(*[elliptical_radius(e, (h, w)) for e in ellipses])
    gt = np.zeros((h, w), dtype=bool)
    gt[30:90, 50:120] = True
    cf = coarse_features(index, smoothed, radius)
    targets = superpixel_targets(index, gt)
    pseudo = pseudo_logits(cf[:, 0])
    for i in range(index.n):
        sel = labels == i
        vals = smoothed[sel]
        capped = np.minimum(slow_radius[sel], 3.0).mean() / 3.0
        np.testing.assert_allclose(cf[i], [vals.mean(), vals.min(), vals.max(), capped], atol=1e-5)
        assert targets[i] == float(gt[sel].mean() > 0.5)
        p = min(max(vals.mean(), 0.01), 0.99)
        assert pseudo[i] == pytest.approx(np.log(p / (1 - p)), abs=1e-4)


def test_node_feature_layout(tiny):
    gray, _, index = tiny
    img = image_features(index, gray)
    cf = np.random.default_rng(0).random((index.n, 4)).astype(np.float32)
    x = node_features(img, cf, needs_distance=True)
    assert x.shape == (index.n, 10) and x.dtype == np.float32
    np.testing.assert_array_equal(x[:, :3], img[:, :3])
    np.testing.assert_array_equal(x[:, 3:7], cf)
    np.testing.assert_array_equal(x[:, 7:9], img[:, 3:5])
    assert (x[:, 9] == 1.0).all()
    with pytest.raises(RefinementError):
        node_features(img, cf[:-1], needs_distance=False)
    of = np.random.default_rng(1).random((index.n, 10)).astype(np.float32)
    x20 = node_features(img, cf, needs_distance=False, object_feats=of)
    assert x20.shape == (index.n, NODE_FEATURES) == (index.n, 20) and x20.dtype == np.float32
    np.testing.assert_array_equal(x20[:, :9], x[:, :9])
    assert (x20[:, 9] == 0.0).all()
    np.testing.assert_array_equal(x20[:, 10:], of)
    with pytest.raises(RefinementError):
        node_features(img, cf, needs_distance=False, object_feats=of[:, :3])


def test_object_features_match_a_loop(scene, tiny):
    _, labels, index = tiny
    h, w = labels.shape
    mask = scene.object_mask()
    assert mask.any() and not mask.all()
    of = object_features(index, mask)
    assert of.shape == (index.n, 3) and of.dtype == np.float32
    ys_obj, xs_obj = np.nonzero(mask)
    for i in range(index.n):
        ys, xs = np.nonzero(labels == i)
        cx, cy = int(np.rint(xs.mean())), int(np.rint(ys.mean()))
        nearest = np.sqrt(((xs_obj - cx) ** 2 + (ys_obj - cy) ** 2).min())
        expected = [mask[ys, xs].mean(), min(nearest / max(h, w), 1.0), 1.0]
        np.testing.assert_allclose(of[i], expected, atol=1e-5)
    assert of[:, 0].max() > 0.9 and of[:, 1].max() > 0.05  # both kinds of superpixel exist
    # no mask: zeros with a 0 flag; an empty mask: nothing occupied, everything far
    np.testing.assert_array_equal(object_features(index, None), np.zeros((index.n, 3)))
    empty = object_features(index, np.zeros((h, w), dtype=bool))
    np.testing.assert_array_equal(empty, np.tile([0.0, 1.0, 1.0], (index.n, 1)))
    with pytest.raises(RefinementError):
        object_features(index, mask[:-1])


def test_projection_paints_node_values(tiny):
    _, labels, index = tiny
    values = np.arange(index.n, dtype=np.float32)
    np.testing.assert_array_equal(index.project(values), labels.astype(np.float32))
    with pytest.raises(RefinementError):
        index.project(values[:-1])


def test_index_rejects_gaps():
    with pytest.raises(RefinementError, match="relabel"):
        SuperpixelIndex.from_labels(np.array([[0, 0, 2], [2, 2, 0]]))


def test_superpixel_count_scales_with_image_size():
    config = SuperpixelConfig(n_segments=500)
    assert config.segments_for((480, 640)) == 500
    assert config.segments_for((960, 1280)) == 2000
    with pytest.raises(RefinementError):
        SuperpixelConfig(n_segments=1)


def test_reference_features_match_a_loop(tiny):
    """Columns 13-19 against a per-superpixel loop over the reference object's pixels."""
    import cv2

    _, labels, index = tiny
    h, w = labels.shape
    yy, xx = np.mgrid[0:h, 0:w]
    mask = ((xx - 40) ** 2 + (yy - 50) ** 2 < 15**2) | ((xx > 100) & (xx < 130) & (yy > 70))
    layout = object_layout(index, mask)
    np.testing.assert_array_equal(layout.feats, object_features(index, mask))
    n_comp, comp = cv2.connectedComponents(mask.astype(np.uint8), connectivity=8)
    assert layout.n_objects == n_comp - 1 >= 2
    # a coarse region beside the first object: its nearest object is the reference
    ys0, xs0 = np.nonzero(comp == 1)
    smoothed = np.zeros((h, w), np.float32)
    cx0, cy0 = int(xs0.max()) + 3, int(np.rint(ys0.mean()))
    smoothed[max(cy0 - 2, 0) : cy0 + 3, min(cx0, w - 3) : min(cx0, w - 3) + 3] = 1.0
    ref = reference_features(index, layout, smoothed)
    assert ref.shape == (index.n, REFERENCE_FEATURES) and ref.dtype == np.float32
    ys_s, xs_s = np.nonzero(smoothed)
    cx, cy = xs_s.mean(), ys_s.mean()
    obj_y, obj_x = np.nonzero(mask)
    k = comp[obj_y, obj_x][np.argmin((obj_x - round(cx)) ** 2 + (obj_y - round(cy)) ** 2)]
    ky, kx = np.nonzero(comp == k)
    x0, x1, y0, y1 = kx.min(), kx.max(), ky.min(), ky.max()
    scale = max(h, w) / 4

    def gap(v, lo, hi):
        g = v - lo if v < lo else (v - hi if v > hi else 0.0)
        return float(np.clip(g / scale, -1, 1))

    for i in range(index.n):
        ys, xs = np.nonzero(labels == i)
        px, py = xs.mean(), ys.mean()
        ix, iy = int(np.rint(px)), int(np.rint(py))
        inside = comp[min(iy, h - 1), min(ix, w - 1)] == k
        dist = 0.0 if inside else np.sqrt((kx - px) ** 2 + (ky - py) ** 2).min()
        expected = [
            gap(px, x0, x1),
            gap(py, y0, y1),
            min(dist / scale, 1.0),
            gap(cx, x0, x1),
            gap(cy, y0, y1),
            min((x1 - x0 + 1) / scale, 1.0),
            min((y1 - y0 + 1) / scale, 1.0),
        ]
        # contour pixels bound the distance to the component from outside (to 1 px)
        np.testing.assert_allclose(ref[i], expected, atol=1.5 / scale)
    assert (ref[:, 0] < 0).any() and (ref[:, 0] > 0).any() and (ref[:, 0] == 0).any()
    # no mask, no objects or an empty region: zeros
    zeros = np.zeros((index.n, REFERENCE_FEATURES))
    np.testing.assert_array_equal(reference_features(index, None, smoothed), zeros)
    empty = object_layout(index, np.zeros((h, w), dtype=bool))
    np.testing.assert_array_equal(reference_features(index, empty, smoothed), zeros)
    np.testing.assert_array_equal(reference_features(index, layout, 0 * smoothed), zeros)


@pytest.mark.parametrize("shape", [(120, 160), (60, 80)])
def test_coarse_maps_in_the_cap_box_equal_the_whole_image_maps_bit_for_bit(shape):
    """The radius is computed only where it can be <= RADIUS_CAP; the smoothed map and the
    capped radius the features read must equal those of every pixel's radius."""
    from c2fspace.refinement.features import RADIUS_CAP

    full = (120, 160)
    rng = np.random.default_rng(4)
    for _ in range(20):
        ellipses = [
            Ellipse.normalised(
                rng.uniform(-30, 190),
                rng.uniform(-30, 150),
                rng.uniform(3, 60),
                rng.uniform(2, 40),
                rng.uniform(0, 180),
            )
            for _ in range(int(rng.integers(1, 4)))
        ]
        coarse = CoarseRegion(ellipses, np.ones(full, dtype=bool))
        smoothed, radius = coarse_maps(coarse, shape=shape)
        h, w = shape
        xs = (np.arange(w) + 0.5) * (full[1] / w) - 0.5
        ys = (np.arange(h) + 0.5) * (full[0] / h) - 0.5
        every = []
        for e in ellipses:
            if shape == full:
                every.append(elliptical_radius(e, full))
                continue
            c, s = math.cos(math.radians(e.angle)), math.sin(math.radians(e.angle))
            dx = (xs - e.cx).astype(np.float32)[None, :]  # the working grid's old formula
            dy = (ys - e.cy).astype(np.float32)[:, None]
            u = dx * c + dy * s
            v = -dx * s + dy * c
            every.append(np.sqrt((u / e.a) ** 2 + (v / e.b) ** 2).astype(np.float32))
        slow = np.minimum.reduce(every)
        near = slow <= RADIUS_CAP
        np.testing.assert_array_equal(radius[near], slow[near])
        assert (radius[~near] > RADIUS_CAP).all()
        np.testing.assert_array_equal(
            np.minimum(radius, RADIUS_CAP), np.minimum(slow, RADIUS_CAP).astype(np.float32)
        )
        expected = np.where(slow <= 1.0, 1.0 - 0.95 * slow, 0.0).astype(np.float32)
        np.testing.assert_array_equal(smoothed, expected)


def test_coarse_features_from_the_pixels_below_the_cap_equal_every_pixels(tiny):
    """coarse_features reads only the pixels with r < RADIUS_CAP; it must give what the
    per-pixel statistics give, on regions inside, across and outside superpixels."""
    from c2fspace.refinement.features import coarse_features_dense

    _, labels, index = tiny
    h, w = labels.shape
    rng = np.random.default_rng(7)
    for k in range(25):
        ellipses = [
            Ellipse.normalised(
                rng.uniform(-20, w + 20),
                rng.uniform(-20, h + 20),
                rng.uniform(2, 70),
                rng.uniform(1, 40),
                rng.uniform(0, 180),
            )
            for _ in range(int(rng.integers(1, 5)))
        ]
        if k == 0:  # one ellipse covering the whole image: every superpixel inside
            ellipses = [Ellipse(w / 2, h / 2, 4 * w, 4 * h, 0)]
        coarse = CoarseRegion(ellipses, rasterise_ellipses(ellipses, (h, w)))
        smoothed, radius = coarse_maps(coarse)
        fast = coarse_features(index, smoothed, radius)
        dense = coarse_features_dense(index, smoothed, radius)
        assert fast.dtype == np.float32 and fast.shape == (index.n, 4)
        np.testing.assert_allclose(fast, dense, rtol=0, atol=1e-7)
    with pytest.raises(RefinementError, match="differ"):
        coarse_features(index, smoothed[:-1], radius[:-1])
