"""Grounder.ground_many: many instructions on one image, the image prepared once."""

from __future__ import annotations

import numpy as np
import pytest

from c2fspace import Grounder, Scene
from c2fspace.core.errors import SceneError
from c2fspace.refinement import refiner as refiner_module
from tabletops import H, W, mug_and_tray  # noqa: E402

INSTRUCTIONS = [
    "place it to the right of the red mug",
    "place it to the left of the blue tray",
    "place it below the red mug",
]


def _scene() -> Scene:
    return mug_and_tray(1, "scene-many")


@pytest.mark.parametrize("workers", [1, 3])
def test_ground_many_prepares_the_image_once_and_matches_ground(weights, monkeypatch, workers):
    scene = _scene()
    grounder = Grounder.default(weights=weights)
    calls = []
    real = refiner_module.prepare_image

    def counting(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(refiner_module, "prepare_image", counting)
    regions = grounder.ground_many(scene, INSTRUCTIONS, max_workers=workers)
    assert len(calls) == 1
    assert [r.trace["instruction"] for r in regions] == INSTRUCTIONS
    single = Grounder.default(weights=weights).ground(scene, INSTRUCTIONS[1])
    np.testing.assert_array_equal(regions[1].mask, single.mask)
    np.testing.assert_allclose(regions[1].probability, single.probability, atol=1e-6)


def test_ground_many_takes_an_image_and_objects(weights):
    scene = _scene()
    grounder = Grounder.default(weights=weights)
    regions = grounder.ground_many(scene.image, INSTRUCTIONS[:2], objects=scene.objects)
    assert [r.mask.shape for r in regions] == [(H, W), (H, W)]
    assert grounder.ground_many(scene, []) == []
    with pytest.raises(SceneError, match="max_workers"):
        grounder.ground_many(scene, INSTRUCTIONS, max_workers=0)


def test_refiner_threads_come_from_the_config(weights):
    from c2fspace.config import RefinerConfig
    from c2fspace.core.errors import ConfigError
    from c2fspace.reasoning.symbolic import SymbolicBackend

    grounder = Grounder.from_backend(
        SymbolicBackend(), refiner=RefinerConfig(weights=weights, threads=2)
    )
    assert grounder.refiner.threads == 2
    assert Grounder.default(weights=weights).refiner.threads == 1
    with pytest.raises(ConfigError, match="threads"):
        RefinerConfig(threads=0)


def test_ground_many_refuses_a_single_string_and_passes_the_workspace(weights):
    scene = _scene()
    grounder = Grounder.default(weights=weights)
    with pytest.raises(SceneError, match="list of strings"):
        grounder.ground_many(scene, "place it left of the blue tray")
    workspace = np.zeros((H, W), bool)
    workspace[:, W // 2 :] = True
    (region,) = grounder.ground_many(scene, INSTRUCTIONS[:1], workspace=workspace)
    assert region.mask.any() and not region.mask[:, : W // 2].any()


def test_objects_as_a_label_mapping_or_dicts_match_scene_objects(weights):
    scene = _scene()
    grounder = Grounder.default(weights=weights)
    want = grounder.ground(scene.image, INSTRUCTIONS[1], objects=scene.objects).mask
    by_label = {o.label: o.mask.astype(np.uint8) * 255 for o in scene.objects}
    as_dicts = [{"mask": o.mask, "label": o.label, **o.attributes} for o in scene.objects]
    for given in (by_label, as_dicts):
        got = grounder.ground(scene.image, INSTRUCTIONS[1], objects=given).mask
        np.testing.assert_array_equal(got, want)
    with pytest.raises(SceneError, match='without a "mask"'):
        grounder.ground(scene.image, INSTRUCTIONS[1], objects=[{"label": "tray"}])
    with pytest.raises(SceneError, match="mask shape"):
        grounder.ground(scene.image, INSTRUCTIONS[1], objects={"tray": np.ones((3, 3), bool)})
