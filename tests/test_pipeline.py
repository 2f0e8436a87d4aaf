"""The end-to-end Grounder on a small synthetic scene (symbolic reasoner, real loop and refiner).

The refiner runs with small randomly initialised weights written by the test
(the shipped weights are checked separately, skipped where absent), so these
tests exercise the stages' wiring rather than the trained model's quality.
"""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from c2fspace import Grounder, Region, Scene, SceneObject
from c2fspace.config import GrounderConfig, LoopConfig, RefinerConfig
from c2fspace.core.errors import ConfigError, MissingDependencyError, SceneError
from c2fspace.core.geometry import Ellipse
from c2fspace.core.region import InstructionAnalysis
from c2fspace.reasoning.backend import BackendBase, Verdict
from tabletops import H, W, mug_and_tray  # noqa: E402


def _scene() -> Scene:
    return mug_and_tray(0, "scene-test")


def test_ground_with_objects_returns_a_region_right_of_the_mug(weights):
    scene = _scene()
    grounder = Grounder.default(weights=weights)
    region = grounder.ground(scene.image, "place it to the right of the red mug", scene.objects)
    assert isinstance(region, Region)
    assert region.probability.shape == (H, W) and region.probability.dtype == np.float32
    assert 0.0 <= region.probability.min() and region.probability.max() <= 1.0
    assert region.mask.shape == (H, W) and region.mask.any()
    # the coarse region lies right of the mug (its right edge is x = 54)
    coarse_x = np.nonzero(region.coarse.mask)[1]
    assert np.median(coarse_x) > 54
    # the trace merges both stages and is JSON
    t = region.trace
    assert t["analysis"]["object_phrases"]
    assert t["coarse"]["iterations"] >= 1
    assert t["fine"]["refined"] is True and "refinement" in t["fine"]
    assert set(t["timings"]) >= {"coarse", "fine", "total"}
    assert t["usage"]["calls"] >= 1
    json.dumps(t)
    # the loop's visual prompts travel with the coarse region
    assert any(k.startswith("round0") for k in region.coarse.visual_prompts)


def test_prepare_then_many_instructions_and_a_scene_argument(weights):
    scene = _scene()
    grounder = Grounder.default(weights=weights)
    grounder.prepare(scene.image)
    left = grounder.ground(scene, "to the left of the tray")
    right = grounder.ground(scene, "to the right of the red mug")
    assert not np.array_equal(left.coarse.mask, right.coarse.mask)
    # the same instruction twice gives the same bytes
    again = grounder.ground(scene, "to the left of the tray")
    assert np.array_equal(again.probability, left.probability)


def test_without_refiner_the_region_is_the_smoothed_coarse_map(weights):
    scene = _scene()
    grounder = Grounder.default(refine=False)
    region = grounder.ground(scene.image, "above the red mug", scene.objects)
    assert grounder.refiner is None
    assert np.allclose(region.probability, region.coarse.smoothed())
    assert np.array_equal(region.mask, region.coarse.mask)
    assert region.trace["fine"] == {"refined": False}


def test_max_iterations_reaches_the_loop():
    g = Grounder.default(refine=False, max_iterations=1, validate=False)
    assert g.reasoner.config.max_iterations == 1 and g.reasoner.config.validate is False


class _FakePerception:
    """Stands in for Grounded-SAM: returns the scene's masks, records the phrases."""

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.phrases = None

    def perceive(self, image, phrases=None):
        from c2fspace.perception import PerceptionResult

        self.phrases = phrases
        return PerceptionResult(list(self.scene.objects), {"found": len(self.scene.objects)})


def test_without_objects_perception_is_prompted_with_the_object_phrases():
    scene = _scene()
    fake = _FakePerception(scene)
    grounder = Grounder.default(refine=False)
    grounder.perception = fake
    region = grounder.ground(scene.image, "to the right of the red mug")
    assert fake.phrases and any("mug" in p for p in fake.phrases)
    assert region.trace["perception"]["detector"] == "_FakePerception"
    assert region.trace["perception"]["objects"]
    assert "perception" in region.trace["timings"]


def test_without_objects_and_without_perception_the_error_says_how(monkeypatch):
    monkeypatch.setitem(sys.modules, "c2fspace.perception", None)  # import fails
    grounder = Grounder.default(refine=False)
    with pytest.raises(
        MissingDependencyError, match=r"--objects SCENE\.json.*c2fspace\[perception\]"
    ):
        grounder.ground(_scene().image, "to the right of the red mug")


def test_an_instruction_that_names_no_object_is_grounded_without_perception(monkeypatch):
    monkeypatch.setitem(sys.modules, "c2fspace.perception", None)  # import fails
    grounder = Grounder.default(refine=False)
    image = _scene().image
    region = grounder.ground(image, "put it in the top left corner of the table")
    assert any("perception is not available" in w for w in region.warnings)
    assert region.trace["perception"]["objects"] == [] and region.trace["perception"]["skipped"]
    ys, xs = np.nonzero(region.mask)
    h, w = image.shape[:2]
    assert ys.mean() < h / 2 and xs.mean() < w / 2
    # an object named still needs its mask
    with pytest.raises(MissingDependencyError, match="--objects"):
        grounder.ground(image, "put it in the corner of the table left of the mug")


@pytest.mark.parametrize(
    "image, instruction, match",
    [
        (np.zeros((H, W), np.uint8), "left of the mug", "RGB"),
        (np.zeros((H, W, 3), np.float32), "left of the mug", "uint8"),
        (np.zeros((H, W, 3), np.uint8), "  ", "non-empty"),
    ],
)
def test_bad_inputs_raise_scene_errors(image, instruction, match):
    grounder = Grounder.default(refine=False)
    with pytest.raises(SceneError, match=match):
        grounder.ground(image, instruction, [])


def test_objects_of_the_wrong_size_are_refused():
    scene = _scene()
    small = SceneObject(np.ones((10, 10), bool), "mug")
    with pytest.raises(SceneError, match="mask shape"):
        Grounder.default(refine=False).ground(scene.image, "left of the mug", [small])


def test_shipped_default_weights_load_when_present():
    from c2fspace.refinement import DEFAULT_WEIGHTS

    if not DEFAULT_WEIGHTS.is_file():
        pytest.skip("no shipped refiner weights in this checkout yet")
    scene = _scene()
    region = Grounder.default().ground(scene, "to the right of the red mug")
    assert region.trace["fine"]["refined"] is True and region.mask.any()


class _TextOnlyBackend(BackendBase):
    """Analyses from the text alone (like the VLM) and counts how often it is asked."""

    name = "text-only"

    def __init__(self) -> None:
        self.analyses = 0

    def analyse(self, scene, instruction):
        self.analyses += 1
        return InstructionAnalysis(False, False, ("mug",), (instruction,))

    def propose(self, request):
        return [Ellipse(120, 60, 15, 10)]

    def validate_physical(self, request):
        return Verdict(True)

    def validate_semantic(self, request):
        return Verdict(True)


def test_without_objects_a_text_only_backend_analyses_the_instruction_once():
    scene = _scene()
    backend = _TextOnlyBackend()
    fake = _FakePerception(scene)
    grounder = Grounder.from_backend(backend, refiner=RefinerConfig(enabled=False), perception=fake)
    region = grounder.ground(scene.image, "to the right of the mug")
    assert backend.analyses == 1
    assert fake.phrases == ["mug"]
    assert region.coarse.trace["analysis_reused"] is True
    assert set(region.coarse.visual_prompts) == {"round0-propose", "round0-validate"}


def test_config_mistakes_raise_config_errors():
    with pytest.raises(ConfigError, match="VLM options are: model"):
        Grounder.from_vlm(model="m", no_such_option=1)
    with pytest.raises(ConfigError, match="SymbolicConfig or a VLMConfig"):
        GrounderConfig(backend="vlm")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="enabled"):
        RefinerConfig(enabled="yes")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="coordinate frame"):
        Grounder.from_vlm(model="m", coordinate_frame="furlongs")
    with pytest.raises(TypeError, match="perceive"):
        Grounder(Grounder.default(refine=False).reasoner, perception=object())  # type: ignore[arg-type]


def test_the_builders_share_the_config_defaults():
    g = Grounder.default(refine=False)
    assert g.reasoner.config == GrounderConfig().loop
    assert g.reasoner.config.max_iterations == LoopConfig.max_iterations == 2
    assert g.refiner is None


def test_a_named_moved_object_is_no_obstacle_and_gets_a_fitting_placement(weights):
    scene = _scene()
    grounder = Grounder.default(weights=weights)
    region = grounder.ground(scene, "put the red mug to the right of the tray")
    assert region.trace["moved_object"]["id"] == 1
    pl = region.placement
    assert pl is not None and pl.object_id == 1
    from c2fspace.core.placement import footprint_fit

    share, fits = footprint_fit(
        scene.objects[0].mask, pl.point, pl.yaw, region.mask, scene.objects[1].mask
    )
    assert share == pytest.approx(pl.score) and fits == pl.fits
    # an unnamed object ("it") has no placement without a footprint
    plain = grounder.ground(scene, "place it to the right of the tray")
    assert plain.placement is None and plain.trace["moved_object"] is None
    fp = np.zeros((10, 10), bool)
    fp[2:8, 2:8] = True
    given = grounder.ground(scene, "place it to the right of the tray", footprint=fp)
    assert given.placement is not None and given.placement.object_id is None


def test_the_moved_object_is_left_out_of_the_obstacles():
    scene = _scene()
    scene.moved = scene.objects[0]
    assert not (scene.obstacle_mask() & scene.objects[0].mask).any()
    assert scene.free_space_mask()[scene.objects[0].mask].all()
    with pytest.raises(SceneError, match="moved object"):
        Scene(scene.image, scene.objects[1:], moved=scene.objects[0])


def test_the_region_and_placement_never_leave_the_workspace(weights):
    scene = _scene()
    workspace = np.zeros((H, W), bool)
    workspace[:, 60:] = True  # the left part of the image is off the table
    for refine in (True, False):
        grounder = Grounder.default(weights=weights, refine=refine)
        region = grounder.ground(scene, "put the red mug far from the tray", workspace=workspace)
        assert region.mask.any() and not (region.mask & ~workspace).any()
        assert float(region.probability[:, :60].max()) == 0.0
        pl = region.placement
        assert pl is not None and workspace[int(pl.point[1]), int(pl.point[0])]
    # a Scene carries its workspace into ground
    ws_scene = Scene(scene.image, scene.objects, id="ws", workspace=workspace)
    region = Grounder.default(weights=weights).ground(ws_scene, "left of the tray")
    assert not (region.mask & ~workspace).any()
