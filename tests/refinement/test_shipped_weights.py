"""Golden-output regression test of the shipped refiner weights.

Each shipped weights file (``src/c2fspace/refinement/weights/default.pt`` and
``fast.pt``) must load and give the same output twice, and the same output as
when it was shipped: a summary of the refined map of a seeded synthetic 640x480
image is stored in ``golden_refiner.json`` (default) and
``golden_refiner_fast.json`` beside this file.

Regenerate them after retraining shipped weights (and only then) with::

    .venv/bin/python tests/refinement/test_shipped_weights.py
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from c2fspace.bench.eval.speed import speed_inputs
from c2fspace.refinement import DEFAULT_WEIGHTS, SHIPPED_WEIGHTS, Refiner

GOLDEN = {
    "default": Path(__file__).with_name("golden_refiner.json"),
    "fast": Path(__file__).with_name("golden_refiner_fast.json"),
}


def golden_summary(name: str = "default") -> dict:
    """Refine the first seeded synthetic speed input with shipped weights; summarise."""
    import torch

    torch.set_num_threads(1)
    refiner = Refiner.load(name)
    image, coarse = speed_inputs(None, 1, seed=0)[0]
    region = refiner.refine(image, coarse)
    p = region.probability.astype(np.float64)
    return {
        "weights_bytes": SHIPPED_WEIGHTS[name].stat().st_size,
        "alpha": refiner.spec.alpha,
        "n_superpixels": region.trace["refinement"]["n_superpixels"],
        "probability_mean": float(p.mean()),
        "probability_quantiles": [float(q) for q in np.quantile(p, [0.5, 0.9, 0.99, 1.0])],
        "mask_area": int(region.mask.sum()),
    }


def test_shipped_weights_load_and_are_small():
    refiner = Refiner.load()
    assert refiner.weights == DEFAULT_WEIGHTS
    assert DEFAULT_WEIGHTS.stat().st_size < 3 * 2**20
    assert DEFAULT_WEIGHTS.with_suffix(".json").is_file()
    assert 0.0 <= refiner.spec.alpha <= 1.0


def test_the_fast_weights_use_opencv_superpixels_and_the_default_ones_scikit_image():
    assert Refiner.load("fast").spec.superpixels.method == "opencv"
    assert Refiner.load("default").spec.superpixels.method == "skimage"
    assert Refiner.load("default").weights == DEFAULT_WEIGHTS


@pytest.mark.parametrize("name", sorted(SHIPPED_WEIGHTS))
def test_shipped_weights_give_the_same_output_twice_and_the_golden_one(name):
    first, second = golden_summary(name), golden_summary(name)
    assert first == second
    golden = json.loads(GOLDEN[name].read_text())
    assert first["weights_bytes"] == golden["weights_bytes"], "weights changed: regenerate"
    assert first["n_superpixels"] == golden["n_superpixels"]
    # Otsu's threshold may move a superpixel across on another CPU's float rounding
    assert abs(first["mask_area"] - golden["mask_area"]) <= max(5, 0.01 * golden["mask_area"])
    np.testing.assert_allclose(first["probability_mean"], golden["probability_mean"], atol=1e-5)
    np.testing.assert_allclose(
        first["probability_quantiles"], golden["probability_quantiles"], atol=1e-5
    )


if __name__ == "__main__":
    import sys

    # the names to regenerate (default: all), e.g. `... test_shipped_weights.py fast`
    for shipped in sys.argv[1:] or sorted(GOLDEN):
        GOLDEN[shipped].write_text(json.dumps(golden_summary(shipped), indent=2) + "\n")
        print(f"wrote {GOLDEN[shipped]}")
