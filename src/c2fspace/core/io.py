"""Writing results: atomic file writes (a reader sees the old file or the new one, never
half of one) and turning traces into plain JSON types; reading a JSON file with one
clear line when it is malformed."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "write_text_atomic",
    "to_jsonable",
    "ensure_output_dir",
    "process_alive",
    "read_json_file",
    "read_json_or_empty",
]


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` through a temporary file in the same folder
    and a rename; the parent folder is created; the temporary is removed on failure.
    Safe when several processes or threads write the same path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def ensure_output_dir(path: str | os.PathLike, what: str = "--out") -> Path:
    """Create the output folder ``path`` (and its parents) and check that a file can be
    written in it, before any work is done; return it.

    Raises :class:`~c2fspace.core.errors.ConfigError` with one line naming ``what``
    when ``path`` is an existing file, lies under a file, or cannot be written.
    """
    from c2fspace.core.errors import ConfigError

    if not str(path).strip():
        raise ConfigError(f"{what} is empty; name a folder (it is created)")
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"{what} {path} is an existing file; name a folder (it is created)")
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-check-", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise ConfigError(
            f"{what} {path} cannot be written ({reason}); choose another folder"
        ) from exc
    return path


def to_jsonable(obj: Any) -> Any:
    """``obj`` with numpy scalars and arrays, paths, tuples and objects with a
    ``to_dict()`` turned into plain JSON types; anything else becomes its ``str``."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    if obj is None or isinstance(obj, str | int | float | bool):
        return obj
    if callable(getattr(obj, "to_dict", None)):
        return to_jsonable(obj.to_dict())
    return str(obj)


def process_alive(pid: int) -> bool:
    """Whether process ``pid`` still runs (this process counts as dead: what it left
    behind in an earlier, interrupted call is its own to clean up)."""
    if pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def read_json_file(path: Path, error: type[Exception]) -> Any:
    """The JSON document in the file ``path``; malformed JSON raises
    ``error("<path>: not valid JSON (<why>, line <n>)")`` (a :class:`C2FSpaceError`
    subclass of the caller's layer). ``OSError`` and ``UnicodeDecodeError`` pass through."""
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise error(f"{path}: not valid JSON ({exc.msg}, line {exc.lineno})") from exc


def read_json_or_empty(path: Path) -> Any:
    """The JSON document in the file ``path``, or ``{}`` when it is not valid JSON (a file
    this program wrote and a crash cut short; the caller then treats it as absent)."""
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError:
        return {}


def load_npy(path: str | os.PathLike, what: str = "depth") -> Any:
    """The array in the ``.npy`` file ``path`` (never unpickled).

    Raises :class:`~c2fspace.core.errors.SceneError` with one line when the file is
    missing, is no ``.npy`` file (numpy.save writes them) or cannot be read."""
    from c2fspace.core.errors import SceneError

    path = Path(path)
    if not path.is_file():
        raise SceneError(f"{what} file not found: {path}")
    try:
        with path.open("rb") as f:
            magic = f.read(6)
    except OSError as exc:
        raise SceneError(f"cannot read {what} {path}: {exc}") from exc
    if magic != b"\x93NUMPY":
        raise SceneError(f"{what} {path} is not a .npy array file (numpy.save writes them)")
    try:
        return np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise SceneError(f"cannot read {what} {path} as .npy: {exc}") from exc
