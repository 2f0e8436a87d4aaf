"""Bounded concurrency for benchmark runs that ask a model about many samples.

``map_bounded(fn, items, max_workers=4)`` runs ``fn`` over ``items`` in a thread
pool of at most ``max_workers`` threads (requests to a model are I/O-bound and the
openai SDK's client is thread-safe). Every item's outcome is kept: a failure is
recorded as that item's error and the others go on, and ``on_result`` is called
as each one finishes, so a harness can write finished samples to disk at once
and never loses them because a later one failed.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass
from typing import Generic, TypeVar

from c2fspace.core.errors import ReasoningError

__all__ = ["Outcome", "map_bounded", "DEFAULT_MAX_WORKERS", "die_with_parent"]

A = TypeVar("A")
R = TypeVar("R")

DEFAULT_MAX_WORKERS = 4


@dataclass
class Outcome(Generic[R]):
    """One item's result: ``value`` when ``error`` is None."""

    index: int
    value: R | None = None
    error: BaseException | None = None

    @property
    def ok(self) -> bool:
        return self.error is None


def map_bounded(
    fn: Callable[[A], R],
    items: Iterable[A],
    *,
    max_workers: int = DEFAULT_MAX_WORKERS,
    on_result: Callable[[Outcome[R]], None] | None = None,
    description: str | None = None,
    catch: tuple[type[BaseException], ...] = (Exception,),
) -> list[Outcome[R]]:
    """Apply ``fn`` to every item with at most ``max_workers`` running at once.

    Args:
        fn: the work for one item (called from worker threads).
        items: the inputs.
        max_workers: the concurrency bound (1 runs in order in the calling thread).
        on_result: called in the calling thread with each finished :class:`Outcome`.
        description: a rich progress bar with this label (None: no bar).
        catch: exception types recorded as an item's error; others propagate.

    Returns:
        The outcomes in the order of ``items``.
    """
    if max_workers < 1:
        raise ReasoningError(f"max_workers must be at least 1, got {max_workers}")
    work = list(items)
    outcomes: list[Outcome[R] | None] = [None] * len(work)
    progress = _progress(description, len(work))

    def finish(out: Outcome[R]) -> None:
        outcomes[out.index] = out
        if on_result is not None:
            on_result(out)
        if progress is not None:
            progress[0].advance(progress[1])

    try:
        if max_workers == 1:
            for i, item in enumerate(work):
                finish(_run(fn, i, item, catch))
        else:
            with ThreadPoolExecutor(max_workers=max_workers) as pool:
                pending: set[Future[Outcome[R]]] = {
                    pool.submit(_run, fn, i, item, catch) for i, item in enumerate(work)
                }
                try:
                    while pending:
                        done, pending = wait(pending, return_when=FIRST_COMPLETED)
                        for fut in done:
                            finish(fut.result())
                except BaseException:
                    for fut in pending:
                        fut.cancel()
                    raise
    finally:
        if progress is not None:
            progress[0].stop()
    return [o for o in outcomes if o is not None]


def _run(
    fn: Callable[[A], R], index: int, item: A, catch: tuple[type[BaseException], ...]
) -> Outcome[R]:
    try:
        return Outcome(index, value=fn(item))
    except catch as exc:
        return Outcome(index, error=exc)


def _progress(description: str | None, total: int):  # -> (Progress, task id) | None
    if description is None:
        return None
    from rich.progress import Progress

    progress = Progress(transient=False)
    task = progress.add_task(description, total=total)
    progress.start()
    return progress, task


def die_with_parent(parent: int) -> None:
    """Pool initializer: end this worker process when its parent dies, even by
    ``kill -9`` (Linux: ``PR_SET_PDEATHSIG``; elsewhere a thread watching the parent)."""
    import os
    import signal
    import sys
    import threading
    import time

    if sys.platform.startswith("linux"):
        import ctypes

        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG = 1
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(1.0)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()
