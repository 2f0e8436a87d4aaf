"""The table found in the picture when no workspace is given (core/workspace.py)."""

from __future__ import annotations

import numpy as np

from c2fspace.core.scene import Scene, SceneObject
from c2fspace.core.workspace import estimate_table


def _table_scene(margin: int = 40, floor=(60, 60, 70), table=(165, 140, 110), seed: int = 0):
    """A 240x320 picture: floor, a table rectangle inset by ``margin``, three boxes."""
    rng = np.random.default_rng(seed)
    h, w = 240, 320
    img = np.empty((h, w, 3), np.uint8)
    img[:] = floor
    truth = np.zeros((h, w), bool)
    truth[margin : h - margin, margin : w - margin] = True
    img[truth] = table
    img = np.clip(img.astype(int) + rng.integers(-4, 5, img.shape), 0, 255).astype(np.uint8)
    objects = []
    for k, (y, x, c) in enumerate(
        [(80, 90, (200, 40, 40)), (120, 200, (40, 40, 200)), (150, 130, (40, 160, 40))]
    ):
        m = np.zeros((h, w), bool)
        m[y : y + 24, x : x + 24] = True
        img[m] = c
        objects.append(SceneObject(mask=m, label="box", id=k + 1))
    return img, objects, truth


def _union(objects):
    out = np.zeros(objects[0].mask.shape, bool)
    for o in objects:
        out |= o.mask
    return out


def test_a_table_on_a_floor_is_found():
    img, objects, truth = _table_scene()
    table = estimate_table(img, _union(objects))
    assert table is not None
    iou = (table & truth).sum() / (table | truth).sum()
    assert iou > 0.95
    assert _union(objects)[~table].sum() == 0  # the objects lie on it


def test_a_table_that_fills_the_picture_is_left_alone():
    img, objects, _ = _table_scene(margin=0)
    assert estimate_table(img, _union(objects)) is None
    img, objects, _ = _table_scene(margin=2)  # a strip of floor: under max_share
    assert estimate_table(img, _union(objects)) is None


def test_no_clear_edge_no_table():
    # the "floor" is nearly the table's colour: not a table seen inside a picture
    img, objects, _ = _table_scene(floor=(160, 138, 112))
    assert estimate_table(img, _union(objects)) is None
    noise = np.random.default_rng(1).integers(0, 256, (240, 320, 3), dtype=np.uint8)
    assert estimate_table(noise, _union(objects)) is None


def test_far_stays_on_the_table_found_in_the_picture():
    from c2fspace.pipeline import Grounder

    img, objects, truth = _table_scene()
    scene = Scene(image=img, objects=objects)
    g = Grounder.default(refine=False)
    region = g.ground(scene, "put it as far as possible from the red box")
    assert region.trace["workspace"]["source"] == "estimated table"
    assert region.mask.any() and not (region.mask & ~truth).any()
    g.estimate_workspace = False
    region = g.ground(scene, "put it as far as possible from the red box")
    assert region.trace["workspace"] == {"source": "whole image", "share": None}
    assert (region.mask & ~truth).any()  # the old behaviour: onto the floor
