"""A persistent on-disk cache of model responses, so a rerun costs nothing and reproduces.

The key is a SHA-256 over the model name, the messages (each image replaced by
the SHA-256 of its bytes), the request parameters and the repeat index: a repeat
of a benchmark run is a fresh sample of the model, a rerun of the same repeat
is answered from disk. One JSON file per response under ``root/ab/<key>.json``,
written atomically (temporary file, then rename), so concurrent workers and an
interrupted run never leave a half-written entry.
"""

from __future__ import annotations

import base64
import binascii
import functools
import hashlib
import json
import os
from pathlib import Path
from typing import Any

from c2fspace.core.errors import CacheMissError, VLMResponseError
from c2fspace.core.io import write_text_atomic

__all__ = ["ResponseCache", "cache_key", "canonical_messages"]

CACHE_FORMAT = 1


def cache_key(
    model: str, messages: list[dict[str, Any]], params: dict[str, Any], repeat: int
) -> str:
    """The hex SHA-256 identifying one request (see the module docstring)."""
    material = {
        "format": CACHE_FORMAT,
        "model": model,
        "messages": canonical_messages(messages),
        "params": params,
        "repeat": int(repeat),
    }
    blob = json.dumps(material, sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    return hashlib.sha256(blob.encode("utf-8")).hexdigest()


def canonical_messages(messages: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """``messages`` with every data-URL image replaced by ``"sha256:<hex of its bytes>"``."""
    return [_canonical(m) for m in messages]


def _canonical(value: Any) -> Any:
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            if k == "url" and isinstance(v, str) and v.startswith("data:"):
                out[k] = "sha256:" + _data_url_digest(v)
            else:
                out[k] = _canonical(v)
        return out
    if isinstance(value, list | tuple):
        return [_canonical(v) for v in value]
    return value


@functools.lru_cache(maxsize=64)
def _data_url_digest(url: str) -> str:
    """SHA-256 of a data URL's bytes; kept for the last pictures (a picture's URL is one
    string object for all its requests, whose hash Python keeps, so a hit is free)."""
    _, _, payload = url.partition(",")
    try:
        raw = base64.b64decode(payload, validate=False)
    except (binascii.Error, ValueError):
        raw = payload.encode("utf-8")
    return hashlib.sha256(raw).hexdigest()


class ResponseCache:
    """Responses on disk under ``root``.

    Args:
        root: the cache directory (created on the first write).
        replay_only: :meth:`require` raises :class:`CacheMissError` on a miss
            instead of letting the caller ask the model.
    """

    def __init__(self, root: str | os.PathLike, replay_only: bool = False) -> None:
        self.root = Path(root)
        self.replay_only = bool(replay_only)
        self.hits = 0
        self.misses = 0

    def path(self, key: str) -> Path:
        return self.root / key[:2] / f"{key}.json"

    def get(self, key: str) -> dict[str, Any] | None:
        """The stored response for ``key``, or None. An unreadable entry counts as a miss."""
        p = self.path(key)
        try:
            with p.open("r", encoding="utf-8") as f:
                entry = json.load(f)
        except FileNotFoundError:
            self.misses += 1
            return None
        except (OSError, json.JSONDecodeError):
            self.misses += 1
            return None
        if not isinstance(entry, dict) or "response" not in entry:
            self.misses += 1
            return None
        self.hits += 1
        return entry["response"]

    def require(self, key: str, what: str = "request") -> dict[str, Any] | None:
        """:meth:`get`, but in replay-only mode a miss raises :class:`CacheMissError`."""
        value = self.get(key)
        if value is None and self.replay_only:
            raise CacheMissError(
                f"replay-only: the response cache at {self.root} holds no answer for this "
                f"{what} (key {key[:12]}); rerun without replay-only to ask the model"
            )
        return value

    def put(self, key: str, response: dict[str, Any], meta: dict[str, Any] | None = None) -> None:
        """Store ``response`` (JSON-serialisable) for ``key`` atomically."""
        p = self.path(key)
        try:
            blob = json.dumps(
                {"format": CACHE_FORMAT, "key": key, "meta": meta or {}, "response": response},
                sort_keys=True,
                indent=1,
            )
            write_text_atomic(p, blob)
        except OSError as exc:
            raise VLMResponseError(
                f"cannot write the response cache at {self.root}: {exc}"
            ) from exc

    def __len__(self) -> int:
        return sum(1 for _ in self.root.glob("*/*.json")) if self.root.is_dir() else 0
