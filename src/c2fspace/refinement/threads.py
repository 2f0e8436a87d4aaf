"""How many threads the refiner's inference uses (torch intra-op, BLAS and OpenCV).

One graph of ~500 nodes gains nothing from more threads, and spinning OpenMP or
OpenBLAS threads slows the work around them on a small machine: ARPACK's
shift-invert PE takes 5 ms with one BLAS thread and up to 60 ms with two on a
busy 2-core machine. The limits are process-global, so :func:`inference_threads`
counts its users: the first one in sets the limits, the last one out restores
them, and concurrent refinements in a thread pool run under the same limits.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Iterator
from typing import Any

from c2fspace.core.errors import RefinementError

__all__ = ["inference_threads"]

_LOCK = threading.Lock()
_USERS = 0
_SAVED: tuple[int, Any, int] | None = None
_CONTROLLER: Any = None


def _blas() -> Any:
    """A cached ``threadpoolctl.ThreadpoolController`` (None when it is not installed)."""
    global _CONTROLLER
    if _CONTROLLER is None:
        try:
            from threadpoolctl import ThreadpoolController
        except ImportError:  # an optional speed-up: the limit on torch still applies
            _CONTROLLER = False
        else:
            # the controller sees only the libraries loaded when it is made: load
            # scipy's OpenBLAS (ARPACK and SuperLU in the PE) first, or its worker
            # thread spins beside every refinement (measured: a third of a core)
            import scipy.sparse.linalg  # noqa: F401

            _CONTROLLER = ThreadpoolController()
    return _CONTROLLER or None


@contextlib.contextmanager
def inference_threads(threads: int) -> Iterator[None]:
    """Limit torch's intra-op threads, the BLAS libraries' and OpenCV's (its SLIC)
    threads to ``threads``."""
    global _USERS, _SAVED
    import cv2
    import torch

    if threads < 1:
        raise RefinementError(f"threads must be at least 1, got {threads}")
    with _LOCK:
        if _USERS == 0:
            blas = _blas()
            limiter = blas.limit(limits=threads, user_api="blas") if blas is not None else None
            _SAVED = (torch.get_num_threads(), limiter, cv2.getNumThreads())
            torch.set_num_threads(threads)
            cv2.setNumThreads(threads)
        _USERS += 1
    try:
        yield
    finally:
        with _LOCK:
            _USERS -= 1
            if _USERS == 0 and _SAVED is not None:
                torch_threads, limiter, cv_threads = _SAVED
                torch.set_num_threads(torch_threads)
                cv2.setNumThreads(cv_threads)
                if limiter is not None:
                    limiter.restore_original_limits()
                _SAVED = None
