"""Loading Grounding DINO and SAM through ``transformers``, once per process.

Models are kept in a module-level cache keyed on ``(kind, id or path, device)``
so that a Grounder, a benchmark run or a notebook that builds several
:class:`~c2fspace.perception.GroundedSAM` objects loads the weights only once.

An id is either a local directory written by ``save_pretrained`` (or a
download) or a Hugging Face hub id, looked up in the local cache first.
"""

from __future__ import annotations

import os
import threading
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

from c2fspace.core.errors import PerceptionError
from c2fspace.core.optional import require_package

__all__ = ["LoadedModel", "load_detector", "load_segmenter", "resolve_device", "clear_model_cache"]

#: model_type values of detectors whose outputs (per-token logits, cxcywh boxes) we decode.
GROUNDING_DINO_TYPES = ("grounding-dino", "mm-grounding-dino")
#: model_type values that ``SamModel`` loads.
SAM_TYPES = ("sam",)
_EXAMPLES = {"detector": "IDEA-Research/grounding-dino-base", "segmenter": "facebook/sam-vit-base"}

_CACHE: dict[tuple[str, str, str], LoadedModel] = {}
_LOCK = threading.Lock()


@dataclass(frozen=True)
class LoadedModel:
    """A processor and its model in eval mode on ``device``."""

    processor: Any
    model: Any
    source: str
    device: str


def resolve_device(device: str) -> str:
    """Turn ``"auto"`` into ``"cuda"`` when a GPU is visible, else ``"cpu"``; check the rest.

    Accepts ``"cpu"``, ``"cuda"``, ``"cuda:N"`` and ``"auto"``.
    """
    import torch

    device = device.strip().lower()
    if device == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if device == "cpu":
        return device
    if device == "cuda" or device.startswith("cuda:"):
        if not torch.cuda.is_available():
            raise PerceptionError(
                f"device '{device}' was asked for but torch sees no CUDA GPU "
                f"(torch {torch.__version__}); use --device cpu"
            )
        return device
    raise PerceptionError(f"unknown device '{device}'; use 'cpu', 'cuda', 'cuda:N' or 'auto'")


def load_detector(model_id: str, device: str) -> LoadedModel:
    """Grounding DINO processor and ``AutoModelForZeroShotObjectDetection``, cached."""
    return _load(
        "detector",
        "Grounding DINO detector",
        model_id,
        device,
        GROUNDING_DINO_TYPES,
        "AutoModelForZeroShotObjectDetection",
    )


def load_segmenter(model_id: str, device: str) -> LoadedModel:
    """SAM processor and ``SamModel``, cached."""
    return _load("segmenter", "SAM segmenter", model_id, device, SAM_TYPES, "SamModel")


def _load(
    role: str, title: str, model_id: str, device: str, types: tuple[str, ...], model_class: str
) -> LoadedModel:
    """The ``AutoProcessor`` and the ``transformers.<model_class>`` of ``model_id`` (whose
    model type must be one of ``types``) on ``device``, cached under ``role``."""

    def build() -> LoadedModel:
        transformers = require_package("transformers", extra="perception")
        with _quiet_loading(transformers):
            _check_model_type(transformers, model_id, role, types)
            hub = _hub_kwargs(model_id)
            processor = transformers.AutoProcessor.from_pretrained(model_id, **hub)
            model = getattr(transformers, model_class).from_pretrained(model_id, **hub)
        return LoadedModel(processor, model.to(device).eval(), model_id, device)

    return _cached(role, title, model_id, device, build)


def clear_model_cache() -> None:
    """Forget every loaded model (tests; freeing GPU memory)."""
    with _LOCK:
        _CACHE.clear()


# ----------------------------------------------------------------------------- helpers


def _cached(kind: str, what: str, model_id: str, device: str, build: Any) -> LoadedModel:
    key = (kind, str(model_id), device)
    with _LOCK:
        hit = _CACHE.get(key)
        if hit is not None:
            return hit
        try:
            loaded = build()
        except OSError as exc:
            raise PerceptionError(_not_found_message(what, str(model_id), exc)) from exc
        except ValueError as exc:  # files present but not a loadable checkpoint
            if Path(model_id).expanduser().is_dir():
                raise PerceptionError(_not_found_message(what, str(model_id), exc)) from exc
            raise PerceptionError(
                f"{what} could not be loaded from '{model_id}': {_first_line(exc)}"
            ) from exc
        _CACHE[key] = loaded
        return loaded


def _check_model_type(transformers: Any, model_id: str, kind: str, types: tuple[str, ...]) -> None:
    config = transformers.AutoConfig.from_pretrained(model_id, **_hub_kwargs(model_id))
    model_type = getattr(config, "model_type", None)
    if model_type not in types:
        raise PerceptionError(
            f"{kind} '{model_id}' is a '{model_type}' model; GroundedSAM needs a "
            f"{'Grounding DINO' if kind == 'detector' else 'SAM'} checkpoint (model_type "
            f"{' or '.join(types)}), e.g. {_EXAMPLES[kind]}"
        )


def _hub_kwargs(model_id: str) -> dict[str, Any]:
    # Respect HF_HUB_OFFLINE explicitly: then from_pretrained never tries the network; a
    # local directory needs none; and when the hub cannot be reached, read the local cache
    # only, instead of retrying for a minute before saying the same
    local = _offline() or _looks_like_path(str(model_id)) or not _hub_reachable()
    return {"local_files_only": True} if local else {}


def _offline() -> bool:
    return os.environ.get("HF_HUB_OFFLINE", "").strip().lower() in ("1", "true", "yes", "on")


#: seconds to wait for the Hugging Face hub to answer a connection
HUB_PROBE_S = 3.0


@cache
def _hub_reachable() -> bool:
    """Whether a TCP connection to the hub ($HF_ENDPOINT, else huggingface.co) opens within
    :data:`HUB_PROBE_S` (once per process)."""
    import socket
    from urllib.parse import urlparse

    url = urlparse(os.environ.get("HF_ENDPOINT") or "https://huggingface.co")
    port = url.port or (80 if url.scheme == "http" else 443)
    try:
        with socket.create_connection((url.hostname or "huggingface.co", port), HUB_PROBE_S):
            return True
    except OSError:
        return False


def _hub_cache_dir() -> str:
    try:
        from huggingface_hub import constants

        return str(constants.HF_HUB_CACHE)
    except ImportError:  # pragma: no cover - transformers always brings huggingface_hub
        return "~/.cache/huggingface/hub"


def _looks_like_path(model_id: str) -> bool:
    return (
        model_id.startswith((".", "/", "~"))
        or model_id.count("/") > 1  # hub ids are "name" or "namespace/name"
        or Path(model_id).expanduser().exists()
    )


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def _not_found_message(what: str, model_id: str, exc: BaseException) -> str:
    path = Path(model_id).expanduser()
    if path.is_dir():
        return (
            f"{what} weights could not be read from the local directory {path}: "
            f"{_first_line(exc)} It must hold what save_pretrained writes (config.json, "
            "model.safetensors and the processor files)"
        )
    if _looks_like_path(model_id):
        return (
            f"{what} weights not found: tried the local directory '{model_id}', which does not "
            "exist; pass an existing directory or a Hugging Face hub id"
        )
    network = (
        "downloading is off (HF_HUB_OFFLINE is set)"
        if _offline()
        else "the Hugging Face hub cannot be reached from here"
        if not _hub_reachable()
        else f"the Hugging Face hub did not provide them ({_first_line(exc)})"
    )
    option = "--detector" if "detector" in what else "--segmenter"
    return (
        f"{what} weights not found: tried '{model_id}' as a local directory (none) and in the "
        f"Hugging Face cache ({_hub_cache_dir()}), and {network}. Download them once on a machine "
        f"with network access: `hf download {model_id}` (older huggingface_hub: "
        f"`huggingface-cli download {model_id}`), then run with HF_HUB_OFFLINE=1; "
        f"or pass a local copy with {option} PATH"
    )


@contextmanager
def _quiet_loading(transformers: Any):
    """Hide transformers' per-load weight progress bar (our own CLI reports progress) and
    huggingface_hub's warning per failed request ("... thrown while requesting HEAD
    ..."): when the weights cannot be had, our one error line says why and what to do."""
    import logging as std_logging

    logging = transformers.utils.logging
    was_enabled = logging.is_progress_bar_enabled()
    logging.disable_progress_bar()
    hub_logger = std_logging.getLogger("huggingface_hub")
    hub_level = hub_logger.level
    hub_logger.setLevel(std_logging.ERROR)
    try:
        yield
    finally:
        hub_logger.setLevel(hub_level)
        if was_enabled:
            logging.enable_progress_bar()
