"""Superpixel space refinement: SLIC superpixels, graph features, the GPS residual model.

``from c2fspace.refinement import Refiner``; ``Refiner.load()`` loads the shipped
weights. Names are imported lazily so that importing the package (e.g. for the
prior generator) does not import torch.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = [
    "Refiner",
    "RefinerSpec",
    "otsu_mask",
    "prepare_image",
    "DEFAULT_WEIGHTS",
    "SHIPPED_WEIGHTS",
    "resolve_weights",
]


def __getattr__(name: str) -> Any:
    if name in __all__:
        return getattr(importlib.import_module(".refiner", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
