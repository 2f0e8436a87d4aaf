"""Array content digests (core/digest): SHA-256 of shape, dtype and bytes, memoised."""

from __future__ import annotations

import gc
import hashlib

import numpy as np

from c2fspace.core import digest
from c2fspace.core.digest import array_digest


def _plain(a: np.ndarray) -> str:
    a = np.ascontiguousarray(a)
    return hashlib.sha256(f"{a.shape}|{a.dtype}".encode() + a.tobytes()).hexdigest()


def test_the_digest_is_sha256_of_shape_dtype_and_bytes():
    a = np.arange(24, dtype=np.uint8).reshape(2, 4, 3)
    assert array_digest(a) == _plain(a) and len(array_digest(a)) == 64
    assert array_digest(a.reshape(4, 2, 3)) != array_digest(a)  # same bytes, other shape
    assert array_digest(a.astype(np.int16)) != array_digest(a)
    view = np.arange(60, dtype=np.uint8).reshape(5, 12)[:, ::2]  # not contiguous
    assert array_digest(view) == _plain(view)


def test_an_array_changed_in_place_is_hashed_again():
    a = np.zeros((32, 32, 3), dtype=np.uint8)
    first = array_digest(a)
    assert array_digest(a) == first  # memoised
    a[5, 7, 1] = 9
    assert array_digest(a) == _plain(a) != first


def test_the_memo_keeps_no_array_alive():
    a = np.ones((16, 16), dtype=np.float32)
    key = id(a)
    array_digest(a)
    assert key in digest._MEMO
    del a
    gc.collect()
    assert key not in digest._MEMO
