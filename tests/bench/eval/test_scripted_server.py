"""The scripted OpenAI-compatible server that ``bench speed --vlm-latency`` times against."""

from __future__ import annotations

import time

import pytest

from c2fspace.bench.eval.scripted_server import ScriptedVLMServer
from c2fspace.core.errors import C2FSpaceError
from c2fspace.reasoning.loop import CoarseReasoner
from c2fspace.reasoning.vlm.backend import VLMBackend
from c2fspace.reasoning.vlm.client import VLMClient
from conftest import synthetic_scene


def _backend(server: ScriptedVLMServer) -> VLMBackend:
    client = VLMClient(model="scripted-vlm", base_url=server.base_url, api_key="k")
    return VLMBackend(client=client)


def test_the_loop_runs_against_it_and_every_call_is_recorded():
    scene = synthetic_scene(0, shape=(240, 320))
    with ScriptedVLMServer(latency=0.01) as server:
        region = CoarseReasoner(_backend(server)).reason(scene, "put it left of the object")
    schemas = [r.schema for r in server.requests]
    assert schemas[0] == "instruction_analysis"
    assert "region_proposal" in schemas and "validator_judgment" in schemas
    assert region.trace["passed"] is True
    # the scripted ellipse sits around the image's centre, in its pixels
    e = region.ellipses[0]
    assert (e.cx, e.cy) == (160.0, 120.0)
    assert all(r.end - r.start >= 0.01 for r in server.requests)


def test_it_answers_503_past_its_request_limit_and_stops_when_idle():
    import urllib.error
    import urllib.request

    with ScriptedVLMServer(latency=0.0, max_requests=1, idle_timeout=0.6) as server:
        url = server.base_url + "/chat/completions"

        def post() -> int:
            req = urllib.request.Request(url, data=b"{}", method="POST")
            try:
                with urllib.request.urlopen(req, timeout=5) as resp:
                    return resp.status
            except urllib.error.HTTPError as exc:
                return exc.code

        assert post() == 200
        assert post() == 503
        time.sleep(1.6)
        with pytest.raises(OSError):
            post()


def test_base_url_needs_a_running_server():
    with pytest.raises(C2FSpaceError, match="not running"):
        _ = ScriptedVLMServer().base_url


def test_overlapping_pairs_counts_requests_in_flight_together():
    from c2fspace.bench.eval.scripted_server import RequestRecord, overlapping_pairs

    v = "validator_judgment"
    recs = [RequestRecord(v, 0.0, 1.0), RequestRecord(v, 0.5, 1.5), RequestRecord(v, 2.0, 3.0)]
    assert overlapping_pairs(recs) == 1
    assert overlapping_pairs(recs, "region_proposal") == 0


def test_the_server_process_serves_and_reports_its_requests():
    from c2fspace.bench.eval.scripted_server import ScriptedServerProcess

    scene = synthetic_scene(1, shape=(240, 320))
    with ScriptedServerProcess(latency=0.01, idle_timeout=30) as server:
        client = VLMClient(model="scripted-vlm", base_url=server.base_url, api_key="k")
        CoarseReasoner(VLMBackend(client=client)).reason(scene, "put it near the object")
        schemas = [r.schema for r in server.requests()]
    assert schemas[:2] == ["instruction_analysis", "region_proposal"]


def test_both_validators_of_a_round_share_one_drawn_picture():
    """The physical and semantic validators run at once in two threads on the same
    request: its picture is drawn once (the second waits for it), a new round's anew."""
    import threading
    import time

    import numpy as np

    from c2fspace.reasoning.backend import ValidationRequest

    backend = VLMBackend(client=VLMClient(model="scripted-vlm", base_url="http://x", api_key="k"))
    drawn = []

    def picture(image, region, use_grid):
        drawn.append(region)
        time.sleep(0.1)  # long enough for the other validator to arrive meanwhile
        return ("picture", len(drawn))

    backend.picture = picture

    def request() -> ValidationRequest:
        mask = np.zeros((8, 8), dtype=bool)
        return ValidationRequest(
            scene=synthetic_scene(2, shape=(8, 8)), instruction="x", analysis=None,
            ellipses=[], mask=mask, visual_prompt=np.zeros((8, 8, 3), np.uint8), overlap=mask,
        )  # fmt: skip

    one = request()
    got = []
    threads = [
        threading.Thread(target=lambda: got.append(backend._validation_picture(one)))
        for _ in range(2)
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert got == [("picture", 1), ("picture", 1)] and len(drawn) == 1
    assert backend._validation_picture(request()) == ("picture", 2)  # the next round's
    assert len(drawn) == 2
