"""Footprint-aware placement (core/placement): fits, honest scores, obstacles, supports."""

from __future__ import annotations

import math

import numpy as np
import pytest

from c2fspace.core.placement import (
    footprint_fit,
    object_footprint,
    obstacle_mask,
    place_footprint,
    placed_footprint,
    supporting_objects,
)
from c2fspace.core.region import Placement, Region
from c2fspace.core.scene import SceneObject

H, W = 100, 140


def _box(x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
    m = np.zeros((H, W), bool)
    m[y0:y1, x0:x1] = True
    return m


def _region(mask: np.ndarray, prob: np.ndarray | None = None) -> Region:
    p = mask.astype(np.float32) if prob is None else prob
    return Region(probability=p, mask=mask)


def test_a_long_footprint_turns_to_fit_a_tall_region():
    region = _region(_box(60, 10, 76, 90))  # 16 wide, 80 tall
    footprint = _box(0, 0, 40, 8)  # 40 wide, 8 tall: fits only upright
    pl = place_footprint(region, footprint)
    assert pl is not None and pl.fits and pl.score == 1.0
    assert abs(abs(pl.yaw) - math.pi / 2) < 1e-6
    placed = placed_footprint(footprint, pl, (H, W))
    assert placed.sum() == footprint.sum() and not (placed & ~region.mask).any()


def test_the_footprint_stays_off_obstacles_and_keeps_clearance():
    import cv2

    region = _region(_box(10, 10, 130, 90))
    obstacle = _box(40, 30, 100, 70)
    footprint = _box(0, 0, 14, 14)
    pl = place_footprint(region, footprint, obstacles=obstacle, clearance=6)
    assert pl is not None and pl.fits
    placed = placed_footprint(footprint, pl, (H, W))
    assert not (placed & obstacle).any()
    # every footprint pixel is more than 6 px from the free region's edge
    free = np.pad((region.mask & ~obstacle).astype(np.uint8), 1)
    dist = cv2.distanceTransform(free, cv2.DIST_L2, 5)[1:-1, 1:-1]
    assert dist[placed].min() > 6
    # without clearance the search may go right up to the edge, never past it
    tight = place_footprint(region, footprint, obstacles=obstacle, clearance=0)
    assert tight is not None and tight.fits


def test_a_region_too_small_gets_an_honest_partial_placement():
    region = _region(_box(50, 40, 60, 50))  # 10 x 10
    footprint = _box(0, 0, 20, 20)  # 400 px, at most 100 inside
    pl = place_footprint(region, footprint)
    assert pl is not None and not pl.fits
    assert 0.0 < pl.score < 0.3  # about 100 of the (rotated) footprint's ~400 px
    share, fits = footprint_fit(footprint, pl.point, pl.yaw, region.mask)
    assert share == pytest.approx(pl.score) and not fits


def test_the_workspace_confines_the_placement_and_an_empty_region_has_none():
    region = _region(_box(0, 0, W, H))
    workspace = _box(100, 20, 135, 80)
    footprint = _box(0, 0, 12, 12)
    pl = place_footprint(region, footprint, workspace=workspace, object_id=3)
    assert pl is not None and pl.fits and pl.object_id == 3
    assert not (placed_footprint(footprint, pl, (H, W)) & ~workspace).any()
    empty = _region(np.zeros((H, W), bool), np.zeros((H, W), np.float32))
    assert place_footprint(empty, footprint) is None


def test_the_most_probable_spot_wins_among_equally_deep_ones():
    mask = _box(0, 0, W, H)
    prob = np.zeros((H, W), np.float32)
    prob[:, 90:] = 1.0
    pl = place_footprint(_region(mask, prob), _box(0, 0, 10, 10))
    # the whole 10 x 10 footprint (centre pixel 5 px from its left edge) on p = 1
    assert pl is not None and pl.point[0] >= 94 and pl.score == 1.0


def test_supports_and_the_moved_object_are_no_obstacles():
    tray = SceneObject(_box(20, 20, 80, 80), "tray", id=1)
    cup = SceneObject(_box(30, 30, 40, 40), "cup", id=2)  # inside the tray
    moved = SceneObject(_box(100, 10, 110, 20), "block", id=3)
    inside_tray = _box(22, 22, 78, 78)
    assert supporting_objects(inside_tray, [tray, cup, moved]) == [tray]
    obst = obstacle_mask(inside_tray, [tray, cup, moved], moved)
    assert (obst == cup.mask).all()
    beside = _box(85, 20, 130, 80)  # a region beside the tray has no support
    obst2 = obstacle_mask(beside, [tray, cup, moved], None)
    assert (obst2 == (tray.mask | cup.mask | moved.mask)).all()


def test_object_footprint_prefers_the_outline_over_the_visible_mask():
    visible = _box(10, 10, 20, 20)
    outline = [[10, 10], [30, 10], [30, 30], [10, 30]]
    obj = SceneObject(visible, "block", {"footprint": outline}, id=1)
    fp = object_footprint(obj)
    assert fp.sum() > visible.sum() and fp[25, 25] and not fp[40, 40]
    assert (object_footprint(SceneObject(visible, "block", id=2)) == visible).all()


def test_placed_footprint_follows_point_and_yaw():
    footprint = _box(0, 0, 21, 5)
    flat = placed_footprint(footprint, Placement((70.0, 50.0), 0.0), (H, W))
    up = placed_footprint(footprint, Placement((70.0, 50.0), math.pi / 2), (H, W))
    ys, xs = np.nonzero(flat)
    assert xs.max() - xs.min() == 20 and ys.max() - ys.min() == 4
    ys, xs = np.nonzero(up)
    assert ys.max() - ys.min() == 20 and xs.max() - xs.min() == 4


def test_the_slack_is_the_room_the_best_pose_leaves():
    from c2fspace.core.placement import footprint_slack

    allowed = _box(10, 10, 30, 30)  # 20 x 20 px
    assert footprint_slack(_box(0, 0, 10, 10), allowed) == 5.0  # 5 px on every side
    assert footprint_slack(_box(0, 0, 20, 20), allowed) == 0.0  # fits only touching
    assert footprint_slack(_box(0, 0, 30, 8), allowed) is None  # fits nowhere, turned or not
    # a long footprint has room only when turned: the slack is the turned pose's
    tall = _box(60, 10, 76, 90)  # 16 wide, 80 tall
    assert footprint_slack(_box(0, 0, 40, 8), tall) == 4.0
    assert footprint_slack(_box(0, 0, 10, 10), np.zeros((H, W), bool)) is None


def test_a_footprint_that_fits_nowhere_is_still_put_in_the_region():
    """A small region hemmed in by an object: every pose inside is penalised, and a far
    corner off every object would score better; the point must stay in the region."""
    region = _region(_box(60, 40, 70, 50))  # 10 x 10 px
    ring = _box(50, 30, 80, 60) & ~_box(60, 40, 70, 50)  # an object all around it
    footprint = _box(0, 0, 24, 24)  # larger than the region
    pl = place_footprint(region, footprint, obstacles=ring)
    assert pl is not None and not pl.fits
    x, y = pl.point
    assert region.mask[int(round(y)), int(round(x))]
    # explicit centres: the partial pose is centred among them
    from c2fspace.core.placement import placement_pose

    left = _box(60, 40, 64, 50)
    pose = placement_pose(region, footprint, obstacle_mask=ring, centres=left)
    assert left[int(round(pose.y)), int(round(pose.x))]
