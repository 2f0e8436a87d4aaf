"""Content digests of arrays, memoised per array object.

The pipeline keys caches by an array's content (the refiner's prepared images, the
encoded pictures of the VLM requests) and records picture digests in its traces, so
one sample hashes the same few arrays many times: a prompt picture is hashed for the
proposer's request, both validators', and two trace entries. :func:`array_digest`
hashes an array's shape, dtype and bytes with SHA-256 once per array object and
remembers the answer; a later call with the same object recomputes only a CRC-32 of
its bytes (about 10x cheaper than SHA-256 on this machine) and returns the remembered
digest while that still matches, so an array changed in place is hashed anew. The
memo holds weak references: it never keeps an array alive.
"""

from __future__ import annotations

import hashlib
import threading
import weakref
import zlib
from collections import OrderedDict

import numpy as np

__all__ = ["array_digest"]

_MEMO: OrderedDict[int, tuple[weakref.ref, tuple[int, ...], str, int, str]] = OrderedDict()
_LOCK = threading.Lock()
_MEMO_SIZE = 256


def _forget(key: int) -> None:
    with _LOCK:
        entry = _MEMO.get(key)
        if entry is not None and entry[0]() is None:  # not a newer array of the same id
            del _MEMO[key]


def array_digest(array: np.ndarray) -> str:
    """SHA-256 hex digest of ``array``'s shape, dtype and C-order bytes (64 characters).

    The same value as hashing ``f"{shape}|{dtype}"`` followed by the bytes, for any
    array of any shape; repeated calls on one unchanged array object are cheap.
    """
    arr = np.ascontiguousarray(array)
    data = memoryview(arr).cast("B")
    crc = zlib.crc32(data)
    key = id(array)
    with _LOCK:
        hit = _MEMO.get(key)
    if hit is not None:
        ref, shape, dtype, hit_crc, digest = hit
        if ref() is array and shape == arr.shape and dtype == str(arr.dtype) and hit_crc == crc:
            return digest
    h = hashlib.sha256()
    h.update(f"{arr.shape}|{arr.dtype}".encode())
    h.update(data)
    digest = h.hexdigest()
    try:
        ref = weakref.ref(array, lambda _, k=key: _forget(k))
    except TypeError:  # an object that takes no weak reference: not memoised
        return digest
    with _LOCK:
        _MEMO[key] = (ref, tuple(arr.shape), str(arr.dtype), crc, digest)
        _MEMO.move_to_end(key)
        while len(_MEMO) > _MEMO_SIZE:
            _MEMO.popitem(last=False)
    return digest
