"""What an outside campaign of scripted VLM servers (stop 31: 230 cases, each family
answering in its documented form and frame) found in the answer parsing: a model that
writes the objects it found as JSON before its answer, and the special-token forms as
vLLM and lmdeploy return them by default (tokens stripped)."""

from __future__ import annotations

from c2fspace.reasoning.vlm.frames import parse_frame
from c2fspace.reasoning.vlm.native import parse_native
from c2fspace.reasoning.vlm.profiles import resolve_profile
from c2fspace.reasoning.vlm.wire import extract_json, parse_proposal, parse_verdict, read_native


def test_the_answer_is_the_last_object_with_the_asked_key():
    steps = (
        'Step (i): {"object": "plate", "center": [445, 112], "axes": [54, 54]}. Step (ii): '
        '{"center_coordinates": [[570, 112]], "semi_axes_lengths": [[40, 30]], "angle": [0]}'
    )
    (e,) = parse_proposal(steps, (480, 640))
    assert (e.cx, e.cy) == (570.0, 112.0)
    draft = (
        'draft: {"center_coordinates": [[10, 10]], "semi_axes_lengths": [[5, 5]]} no wait, '
        '{"center_coordinates": [[570, 112]], "semi_axes_lengths": [[40, 30]]}'
    )
    assert extract_json(draft, ("center_coordinates",))["center_coordinates"] == [[570, 112]]
    # an alias alone still reads, and one object is the answer whatever its keys
    assert parse_proposal('{"center": [[100, 50]], "axes": [[9, 9]]}', (480, 640))[0].cx == 100
    verdict = parse_verdict('the region {"x": 1} looks fine: {"judgment": "pass"}')
    assert verdict.passed


def test_vllm_strips_the_special_tokens_of_qwen2_internvl_and_minicpm():
    frame = parse_frame("0-1000")
    cases = {
        "Qwen/Qwen2-VL-7B-Instruct": "free space right of the plate(803,150),(937,312)",
        "OpenGVLab/InternVL2-8B": "free space right of the plate[[803, 150, 937, 312]]",
        "openbmb/MiniCPM-V-2_6": "free space right of the plate803 150 937 312",
    }
    for model, text in cases.items():
        forms = resolve_profile(None, model).native_forms
        found = parse_native(text, forms, frame)
        assert found.boxes == [(803.0, 150.0, 937.0, 312.0)], model


def test_a_bare_pair_of_pairs_names_no_family():
    # without a profile that lists the stripped form, "(803,150),(937,312)" is no box
    assert read_native("free space (803,150),(937,312)", (), parse_frame("pixel")) is None


def test_an_answer_without_choices_passes_on_the_servers_message():
    from c2fspace.reasoning.vlm.client import _served_error

    class Answer:
        def model_dump(self):
            return {"choices": None, "error": {"message": "upstream model crashed"}}

    assert _served_error(Answer()) == "upstream model crashed"
    assert _served_error({"choices": []}) == ""
