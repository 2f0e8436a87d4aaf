"""The refiner in worker processes (``RefinerConfig(processes=N)``): the same regions as
in process, the same errors, and a grounder that uses it."""

from __future__ import annotations

import numpy as np
import pytest

from c2fspace.config import GrounderConfig, RefinerConfig
from c2fspace.core.errors import ConfigError, RefinementError
from c2fspace.core.geometry import Ellipse, rasterise_ellipses
from c2fspace.core.region import CoarseRegion
from c2fspace.refinement import Refiner
from c2fspace.refinement.pool import RefinerPool


def _images(n: int = 2) -> list[np.ndarray]:
    rng = np.random.default_rng(0)
    out = []
    for _ in range(n):
        image = np.clip(150 + rng.normal(0, 6, (120, 160, 3)), 0, 255).astype(np.uint8)
        y, x = int(rng.integers(10, 60)), int(rng.integers(10, 90))
        image[y : y + 30, x : x + 40] = rng.integers(20, 240, 3)
        out.append(image)
    return out


def _coarse(shape: tuple[int, int]) -> CoarseRegion:
    ellipse = Ellipse(80.0, 60.0, 30.0, 18.0, 20.0)
    return CoarseRegion(ellipses=[ellipse], mask=rasterise_ellipses([ellipse], shape))


@pytest.mark.slow
def test_the_pool_refines_as_the_refiner_does_and_a_grounder_uses_it():
    from c2fspace.pipeline import Grounder

    images = _images()
    coarse = _coarse(images[0].shape[:2])
    local = Refiner.load()
    with RefinerPool(processes=1) as pool:
        assert pool.weights == local.weights and pool.spec == local.spec
        for image in images:
            a, b = local.refine(image, coarse), pool.refine(image, coarse)
            np.testing.assert_array_equal(a.probability, b.probability)
            np.testing.assert_array_equal(a.mask, b.mask)
            assert b.trace["refinement"]["process_pool"] == 1
        with pytest.raises(RefinementError, match="share"):
            pool.refine(images[0][:60], coarse)
    grounder = Grounder.from_config(GrounderConfig(refiner=RefinerConfig(processes=1)))
    try:
        assert isinstance(grounder.refiner, RefinerPool)
        scene_objects = [images[0].mean(axis=2) < 120]
        pooled = grounder.ground(images[0], "to the left of the object", scene_objects)
    finally:
        grounder.refiner.close()
    in_process = Grounder.default().ground(images[0], "to the left of the object", scene_objects)
    np.testing.assert_array_equal(pooled.mask, in_process.mask)


@pytest.mark.parametrize("processes", [-1, True, 1.5, "2"])
def test_processes_must_be_a_whole_number(processes):
    with pytest.raises(ConfigError, match="processes"):
        RefinerConfig(processes=processes)


def test_the_pool_checks_its_arguments_before_starting_workers(tmp_path):
    with pytest.raises(RefinementError, match="processes"):
        RefinerPool(processes=0)
    with pytest.raises(RefinementError, match="not found"):
        RefinerPool(tmp_path / "missing.pt", processes=1)


def test_the_config_records_the_processes():
    assert GrounderConfig(refiner=RefinerConfig(processes=2)).to_dict()["refiner"]["processes"] == 2
