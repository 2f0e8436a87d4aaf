"""A picture sent in several requests, and recorded in the trace, is encoded once (by content)."""

from __future__ import annotations

import numpy as np

from c2fspace.reasoning.vlm import client as client_module


def test_image_part_encodes_each_picture_once(monkeypatch):
    from c2fspace.reasoning.vlm import messages

    calls = []
    real = messages.encode_image

    def counting(arr):
        calls.append(arr.shape)
        return real(arr)

    monkeypatch.setattr(messages, "encode_image", counting)
    rng = np.random.default_rng(0)
    image = rng.integers(0, 255, (40, 60, 3), dtype=np.uint8)
    first = client_module.image_part(image)
    second = client_module.image_part(image.copy(), detail="low")
    assert first["image_url"]["url"] == second["image_url"]["url"]
    assert second["image_url"]["detail"] == "low" and "detail" not in first["image_url"]
    assert len(calls) == 1
    sent = messages.encoded(image)  # what the trace's byte count reads
    assert sent.url == first["image_url"]["url"] and len(calls) == 1
    other = image.copy()
    other[0, 0, 0] ^= 1
    assert client_module.image_part(other)["image_url"]["url"] != first["image_url"]["url"]
    assert len(calls) == 2
