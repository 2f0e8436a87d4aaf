"""The folder ``bench generate`` writes: what it may replace, what a killed run left.

A benchmark is built in ``.NAME.partial-PID`` beside ``--out`` and renamed into
place in one step. :func:`check_target` refuses to replace the current directory
or a folder that is not a benchmark; :func:`remove_stale_partials` removes the
partial folders of runs that were killed (their PID is gone); and
:func:`die_with_parent` (the worker pool's initializer) ends each worker when
the generating process dies, even by ``kill -9``.
"""

from __future__ import annotations

import json
import os
import re
import shutil
from pathlib import Path

from c2fspace.bench.data.dataset import FORMAT
from c2fspace.core.concurrency import die_with_parent
from c2fspace.core.errors import DatasetError
from c2fspace.core.io import process_alive

__all__ = ["check_target", "remove_stale_partials", "replace_directory", "die_with_parent"]


def check_target(out: Path, overwrite: bool) -> Path:
    """The absolute folder to (re)place; refuse what must not be replaced.

    ``--out`` may be a new folder, an empty one, or (with ``overwrite``) a folder
    holding a benchmark (its ``manifest.json`` says ``"format": "c2fspace-bench"``).
    The current directory and its parents are never replaced, nor is a folder of
    other files."""
    full = out.resolve()
    cwd = Path.cwd().resolve()
    if full == cwd or full in cwd.parents:
        raise DatasetError(
            f"--out {out} is the current directory (or holds it) and cannot be replaced; "
            "name a new folder, e.g. --out bench"
        )
    if full.exists() and not full.is_dir():
        raise DatasetError(f"--out {out} exists and is not a directory")
    if full.is_dir() and any(full.iterdir()):
        if not overwrite:
            raise DatasetError(
                f"--out {out} exists and is not empty; pass --overwrite to replace it"
            )
        if not _is_benchmark(full):
            raise DatasetError(
                f"--out {out} is not empty and holds no benchmark (no manifest.json with "
                f'"format": "{FORMAT}"); --overwrite replaces only a benchmark: '
                "choose another folder"
            )
    return full


def _is_benchmark(folder: Path) -> bool:
    try:
        doc = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(doc, dict) and doc.get("format") == FORMAT


def remove_stale_partials(out: Path) -> list[Path]:
    """Remove ``.NAME.partial-PID`` / ``.NAME.old-PID`` folders beside ``out`` whose
    process is gone (a run killed with ``kill -9``); return the removed paths."""
    pattern = re.compile(rf"\.{re.escape(out.name)}\.(?:partial|old)-(\d+)")
    removed = []
    if not out.parent.is_dir():
        return removed
    for p in out.parent.iterdir():
        m = pattern.fullmatch(p.name)
        if m and p.is_dir() and not process_alive(int(m.group(1))):
            shutil.rmtree(p, ignore_errors=True)
            removed.append(p)
    return removed


def replace_directory(tmp: Path, out: Path) -> None:
    """Rename the finished ``tmp`` to ``out``; an existing ``out`` goes only after, so
    a reader sees the old folder or the new one, never neither."""
    if out.exists():
        old = out.parent / f".{out.name}.old-{os.getpid()}"
        os.replace(out, old)
        os.replace(tmp, out)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(tmp, out)
