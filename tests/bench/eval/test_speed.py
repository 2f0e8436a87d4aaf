"""``bench speed``: cold and warm stage timings per size, the paired probe, the table.

Timings are measured, never asserted: the tests check the report's structure
and the relations between its parts.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from c2fspace.bench.eval.speed import (
    COLD_STAGES,
    WARM_STAGES,
    measure_speed,
    save_inputs,
    speed_inputs,
    speed_report,
    speed_table,
)
from c2fspace.refinement import Refiner

SIZES = ((120, 160), (240, 320))


def test_speed_inputs_scale_the_synthetic_scene_with_the_size():
    small = speed_inputs(None, 2, seed=1, shape=(120, 160))
    large = speed_inputs(None, 2, seed=1, shape=(240, 320))
    assert [im.shape for im, _ in small] == [(120, 160, 3)] * 2
    assert [c.shape for _, c in large] == [(240, 320)] * 2
    again = speed_inputs(None, 2, seed=1, shape=(120, 160))
    np.testing.assert_array_equal(small[1][0], again[1][0])


def test_measure_speed_reports_cold_and_warm_stages_per_size(weights):
    refiner = Refiner.load(weights)
    inputs = [p for shape in SIZES for p in speed_inputs(None, 2, seed=0, shape=shape)]
    report = measure_speed(refiner, inputs, warmup=0)
    assert set(report) == {"160x120", "320x240"}
    for entry in report.values():
        assert set(entry["cold_seconds"]) == set(COLD_STAGES)
        assert set(entry["warm_seconds"]) == set(WARM_STAGES)
        cold, warm = entry["cold_seconds"], entry["warm_seconds"]
        parts = sum(v for k, v in cold.items() if k != "total")
        assert cold["total"] >= 0.9 * parts
        # the warm instruction skips the image's superpixels, graph and PE
        assert warm["prepare"] < cold["superpixels"]
        assert entry["median_peak_traced_mb"] > 0 and entry["n_images"] == 2
    assert report["320x240"]["n_superpixels"] > report["160x120"]["n_superpixels"]


def test_saved_inputs_keep_images_and_ellipses(tmp_path):
    inputs = speed_inputs(None, 2, seed=2, shape=(120, 160))
    data = np.load(save_inputs(tmp_path / "in.npz", inputs))
    np.testing.assert_array_equal(data["img0001"], inputs[1][0])
    e = inputs[1][1].ellipses[0]
    np.testing.assert_allclose(data["ell0001"][0], [e.cx, e.cy, e.a, e.b, e.angle])


@pytest.mark.slow
def test_speed_report_pairs_this_tree_with_another_on_the_same_images(weights):
    import c2fspace

    src = Path(c2fspace.__file__).resolve().parents[1]
    report = speed_report(sizes=SIZES[:1], n=1, weights=weights, against=[src], rounds=1)
    assert set(report["trees"]) == {"this", str(src)}
    ours, theirs = report["trees"]["this"]["160x120"], report["trees"][str(src)]["160x120"]
    assert ours["n_superpixels"] == theirs["n_superpixels"]  # the same images, the same code
    assert report["speedup"][str(src)]["160x120"] > 0
    table = speed_table(report)
    assert "cold total ms" in table and "warm network ms" in table and "speed-up" in table


def test_speed_command_prints_the_table_and_the_json(weights, capsys):
    import json

    from c2fspace.cli import main

    code = main(["bench", "speed", "--sizes", "160x120", "--n", "1", "--weights", str(weights)])
    assert code == 0
    captured = capsys.readouterr()
    report = json.loads(captured.out)
    assert report["trees"]["this"]["160x120"]["n_images"] == 1
    assert "cold total ms" in captured.err


def test_speed_command_rejects_a_bad_size(capsys):
    from c2fspace.cli import main

    assert main(["bench", "speed", "--sizes", "640by480"]) != 0
    assert "--sizes" in capsys.readouterr().err


@pytest.mark.parametrize(
    "args, named",
    [
        (["--vlm-latency", "0.1", "--refine-processes", "-1"], "--refine-processes"),
        (["--threads", "0"], "--threads"),
    ],
)
def test_speed_command_rejects_bad_thread_and_process_counts(args, named, capsys):
    from c2fspace.cli import main

    assert main(["bench", "speed", *args]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and named in err[0]
