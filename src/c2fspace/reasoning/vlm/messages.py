"""Chat messages with pictures for OpenAI-compatible servers.

Pictures go as base64 data URLs: PNG when the PNG is at most PNG_MAX_BYTES (grids
and synthetic scenes compress well and stay lossless), else JPEG at JPEG_QUALITY
with no chroma subsampling, lower if needed to stay under MAX_IMAGE_BYTES (photos:
a 4032 x 3024 photo fitted to a profile's limit is a few hundred kB to 2 MB instead
of 25 MB of PNG). A picture whose rows are mostly not flat (fewer than
FLAT_SHARE of its pixels equal their left neighbour: a photo, a textured table)
goes to JPEG without trying PNG first, which would cost 5-15x a JPEG's time for a
file five times larger. Both are encoded by OpenCV, which releases the GIL, so
worker threads encode in parallel; a picture's encoding is kept by content
(:func:`encoded`), so the data URL of a request and the trace's byte count share one.
"""

from __future__ import annotations

import base64
import hashlib
import threading
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from c2fspace.core.errors import VLMResponseError

__all__ = [
    "PNG_MAX_BYTES",
    "JPEG_QUALITY",
    "EncodedImage",
    "encode_image",
    "encoded",
    "image_part",
    "text_part",
    "user_message",
]

PNG_MAX_BYTES = 1_000_000  # larger pictures (photos) go as JPEG
JPEG_QUALITY = 90
#: PNG's zlib level: 3 is within 5 % of level 6's bytes on grid pictures, ~2x faster
PNG_LEVEL = 3
#: pictures with fewer flat pixels than this (see :func:`_flat_share`) skip PNG: renders of
#: flat-shaded tables have 0.8-0.9, a textured table with the grid's white margin 0.3
FLAT_SHARE = 0.6
# JPEG quality is lowered step by step until the bytes fit: base64 of 3.5 MB is under
# 5 MB, far below OpenAI's and Gemini's 20 MB request limits
MAX_IMAGE_BYTES = 3_500_000
_QUALITIES = (JPEG_QUALITY, 80, 70, 60, 50, 40)


def text_part(text: str) -> dict[str, Any]:
    return {"type": "text", "text": text}


def _flat_share(arr: np.ndarray) -> float:
    """Share of pixels equal to their left neighbour, on every fourth row of uint8
    (H, W, 3): near 1 for graphics and renders of flat colour, near 0 for photos."""
    import cv2

    rows = arr[::4]
    if rows.shape[1] < 2:
        return 1.0
    # OpenCV, not numpy's (rows[:, 1:] == rows[:, :-1]).all(axis=2), 4x faster: 255 where
    # a channel differs, summed (saturating) over the channels, then counted
    differs = cv2.compare(rows[:, 1:], rows[:, :-1], cv2.CMP_NE)
    moved = cv2.transform(differs, np.ones((1, 3), np.float32))
    return float((moved.size - cv2.countNonZero(moved)) / moved.size)


def encode_image(image: np.ndarray) -> tuple[str, bytes]:
    """uint8 (H, W, 3) RGB -> ``(mime, bytes)``: PNG if at most PNG_MAX_BYTES, else JPEG
    at the highest quality of 90, 80, ..., 40 that fits MAX_IMAGE_BYTES (a picture
    with under FLAT_SHARE flat pixels goes to JPEG at once)."""
    import cv2

    arr = np.ascontiguousarray(image)
    if arr.dtype != np.uint8 or arr.ndim != 3 or arr.shape[2] != 3:
        raise VLMResponseError(
            f"an image for the model must be uint8 (H, W, 3), got {arr.dtype} {arr.shape}"
        )
    bgr = cv2.cvtColor(arr, cv2.COLOR_RGB2BGR)
    if _flat_share(arr) >= FLAT_SHARE:
        ok, buf = cv2.imencode(".png", bgr, [cv2.IMWRITE_PNG_COMPRESSION, PNG_LEVEL])
        if ok and buf.size <= PNG_MAX_BYTES:
            return "image/png", buf.tobytes()
    data = b""
    for quality in _QUALITIES:
        params = [cv2.IMWRITE_JPEG_QUALITY, quality]
        if quality >= 80:  # no chroma subsampling: coloured grid labels stay sharp
            params += [cv2.IMWRITE_JPEG_SAMPLING_FACTOR, cv2.IMWRITE_JPEG_SAMPLING_FACTOR_444]
        ok, buf = cv2.imencode(".jpg", bgr, params)
        if not ok:  # pragma: no cover - OpenCV encodes any uint8 (H, W, 3)
            raise VLMResponseError(f"could not encode a {arr.shape} picture as JPEG")
        data = buf.tobytes()
        if len(data) <= MAX_IMAGE_BYTES:
            break
    return "image/jpeg", data


@dataclass(frozen=True)
class EncodedImage:
    """A picture as sent: ``mime``, the encoded ``data``, its base64 data ``url`` and
    ``sha256``, the hex SHA-256 of ``data`` (the bytes the model receives, which is
    also what :mod:`~c2fspace.reasoning.vlm.cache` keys a picture by)."""

    mime: str
    data: bytes
    url: str
    sha256: str


def encode_picture(image: np.ndarray) -> EncodedImage:
    """:func:`encode_image` of a uint8 (H, W, 3) picture, with its data URL and digest
    (not cached: :func:`encoded` is the cached form)."""
    mime, data = encode_image(image)
    url = f"data:{mime};base64," + base64.b64encode(data).decode("ascii")
    return EncodedImage(mime, data, url, hashlib.sha256(data).hexdigest())


_ENCODED: OrderedDict[str, EncodedImage] = OrderedDict()
_ENCODED_LOCK = threading.Lock()
_ENCODED_SIZE = 32


def encoded(image: np.ndarray) -> EncodedImage:
    """:func:`encode_image` of a uint8 (H, W, 3) picture and its data URL, kept for the
    last few pictures by content (:func:`~c2fspace.core.digest.array_digest`, its
    shape, dtype and bytes), so a picture sent to both validators, to the next round's
    proposer and recorded in the trace is encoded once."""
    from c2fspace.core.digest import array_digest

    arr = np.ascontiguousarray(image)
    key = array_digest(image)
    with _ENCODED_LOCK:
        hit = _ENCODED.get(key)
        if hit is not None:
            _ENCODED.move_to_end(key)
            return hit
    hit = encode_picture(arr)
    with _ENCODED_LOCK:
        _ENCODED[key] = hit
        while len(_ENCODED) > _ENCODED_SIZE:
            _ENCODED.popitem(last=False)
    return hit


def image_part(image: np.ndarray | EncodedImage, detail: str | None = None) -> dict[str, Any]:
    """An image content part: uint8 (H, W, 3) RGB as a base64 data URL (PNG or JPEG),
    encoded once per picture (:func:`encoded`), or a picture encoded already."""
    sent = image if isinstance(image, EncodedImage) else encoded(image)
    part: dict[str, Any] = {"type": "image_url", "image_url": {"url": sent.url}}
    if detail:
        part["image_url"]["detail"] = detail
    return part


def user_message(
    text: str, images: Sequence[np.ndarray | EncodedImage] = (), detail: str | None = None
) -> dict:
    """A user message with ``text`` followed by ``images`` (uint8 (H, W, 3) each, or
    :class:`EncodedImage`)."""
    if not images:
        return {"role": "user", "content": text}
    return {
        "role": "user",
        "content": [text_part(text)] + [image_part(im, detail) for im in images],
    }
