"""``bench run --score placement``: the moved object's footprint at the placement point."""

from __future__ import annotations

import json

import numpy as np
import pytest

from c2fspace.bench.eval.harness import run
from c2fspace.bench.methods.registry import MethodOptions, Prediction
from c2fspace.core.errors import DatasetError, MethodError
from c2fspace.core.region import Placement


def _name_moved(root, moved: dict[str, int]) -> None:
    """Give the samples in ``moved`` (sample id -> object id) a moved object."""
    path = root / "samples.jsonl"
    lines = [json.loads(x) for x in path.read_text().splitlines() if x.strip()]
    for d in lines:
        if d["id"] in moved:
            d["moved_object"] = moved[d["id"]]
    path.write_text("".join(json.dumps(d) + "\n" for d in lines))


class Answer:
    """Answers the ground truth as a map, and a chosen placement (or none)."""

    name = "answer"

    def __init__(self, options: MethodOptions, point=None):
        self.point = point

    def predict(self, sample):
        gt = sample.gt_mask
        pl = Placement(self.point, 0.0) if self.point is not None else None
        return Prediction(np.where(gt, 1.0, 0.0).astype(np.float32), placement=pl)


def _records(result):
    return {r["id"]: r for r in result.repeats[0]["samples"]}


def test_placement_score_uses_the_moved_objects_footprint(tiny_benchmark, tmp_path):
    # test-0000 "right of the mug": the small block (id 3, 6 x 6 px) fits its 14 x 17 ground
    # truth; the tray (id 2) does not
    _name_moved(tiny_benchmark, {"test-0000": 3, "test-0001": 2})
    res = run(
        lambda o: Answer(o), tiny_benchmark, tmp_path / "a", progress=False, score="placement"
    )
    recs = _records(res)
    a, b = recs["test-0000"], recs["test-0001"]
    assert a["success"] is True and a["placement"]["source"] == "harness"
    assert a["placement"]["inside_share"] == 1.0 and a["placement"]["on_objects_px"] == 0
    assert b["region_success"] is True and b["success"] is False
    assert b["placement"]["inside_share"] < 1.0
    # samples without a moved object keep the region score and have no placement entry
    assert "placement" not in recs["test-0002"] and recs["test-0002"]["success"] is True


def test_the_methods_own_placement_is_scored(tiny_benchmark, tmp_path):
    _name_moved(tiny_benchmark, {"test-0000": 3})
    # a point on the mug (x 10..19, y 10..19): the region is right, the placement is not
    res = run(
        lambda o: Answer(o, point=(14.0, 14.0)),
        tiny_benchmark,
        tmp_path / "b",
        progress=False,
        score="placement",
    )
    rec = _records(res)["test-0000"]
    assert rec["region_success"] is True and rec["success"] is False
    assert rec["placement"]["source"] == "method" and rec["placement"]["point"] == [14.0, 14.0]


def test_score_mode_is_checked_and_kept_apart(tiny_benchmark, tmp_path):
    with pytest.raises(MethodError, match="score"):
        run(lambda o: Answer(o), tiny_benchmark, tmp_path / "c", progress=False, score="pts")
    run(lambda o: Answer(o), tiny_benchmark, tmp_path / "c", progress=False)
    with pytest.raises(DatasetError, match="different run"):
        run(lambda o: Answer(o), tiny_benchmark, tmp_path / "c", progress=False, score="placement")


def test_the_ground_truths_slack_is_recorded_and_counted_in_bands(tiny_benchmark, tmp_path):
    from c2fspace.bench.eval.metrics import placement_by_slack

    _name_moved(tiny_benchmark, {"test-0000": 3, "test-0001": 2})
    res = run(
        lambda o: Answer(o), tiny_benchmark, tmp_path / "a", progress=False, score="placement"
    )
    recs = _records(res)
    slack = recs["test-0000"]["placement"]["gt_slack_px"]
    assert slack is not None and slack >= 1  # a 6 x 6 px block in a 14 x 17 px region
    assert recs["test-0001"]["placement"]["gt_slack_px"] is None  # the tray fits nowhere
    bands = {b["band"]: b for b in placement_by_slack(recs.values())}
    assert bands["none"] == {"band": "none", "n": 1, "success": 0}
    assert sum(b["n"] for b in bands.values()) == 2  # test-0002 names no moved object
    made = [
        {"placement": {"gt_slack_px": s, "success": ok}}
        for s, ok in [(0.0, False), (1.0, True), (3.0, True), (9.0, True), (9.0, False)]
    ]
    assert placement_by_slack(made) == [
        {"band": "0-1 px", "n": 2, "success": 1},
        {"band": "2-3 px", "n": 1, "success": 1},
        {"band": "8+ px", "n": 2, "success": 1},
    ]


def test_bench_run_prints_the_success_by_slack_or_says_nothing_was_placed(capsys):
    from c2fspace.cli.bench.run import echo_slack_bands

    placed = [{"placement": {"gt_slack_px": 5.0, "success": True}}, {"id": "no moved object"}]
    echo_slack_bands([{"samples": placed}])
    out = capsys.readouterr()
    assert "slack for the footprint: 4-7 px: 1/1 (100 %)" in out.out
    echo_slack_bands([{"samples": [{"id": "no moved object"}]}])
    assert "no scored sample names a moved object" in capsys.readouterr().err
