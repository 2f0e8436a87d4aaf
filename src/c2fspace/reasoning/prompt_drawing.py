"""Visual prompts drawn when first looked at, not when the loop reaches them.

The propose–validate loop makes a visual prompt per request at the scene's own size
(:func:`~c2fspace.reasoning.visual_prompt.make_visual_prompt`): it goes into the
backend's request, the region's ``visual_prompts`` and the trace. A VLM backend
draws its own picture at the model's size and never reads the loop's; the symbolic
backend reads neither; most callers never save them. Drawing and tinting a
640x480 prompt costs about 10 ms, twice a round, so the loop hands out a
:class:`PromptDrawing` instead, drawn once on first read (thread-safe), and whose
``shape`` is known without drawing (:func:`~c2fspace.reasoning.visual_prompt.grid_layout`).

- :class:`PromptPictures` is the read-only name → picture mapping a
  :class:`~c2fspace.core.region.CoarseRegion` keeps; reading an entry draws it.
- :class:`PromptField` is the request dataclasses' ``visual_prompt`` field: set to an
  array or a drawing, it reads as the array.

Frames: a prompt is uint8 (H', W', 3), the image pasted at the layout's offset
inside the grid's margins (H' = H, W' = W without the grid).
"""

from __future__ import annotations

import threading
from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np

from c2fspace.core.errors import GeometryError
from c2fspace.reasoning.visual_prompt import grid_layout, make_visual_prompt

__all__ = ["PromptDrawing", "PromptPictures", "PromptField", "picture_of"]


class PromptDrawing:
    """``make_visual_prompt(image, region, use_grid)``'s picture, drawn at most once.

    Args:
        image: uint8 (H, W, 3) RGB, the scene image (not copied: do not change it).
        region: bool (H, W) mask drawn in red, or None (round 0).
        use_grid: draw the grid and its margins.

    ``shape`` is (H', W', 3) before drawing; :meth:`picture` draws (the first call)
    and returns the uint8 (H', W', 3) prompt; ``drawn`` says whether it has been.
    """

    def __init__(self, image: np.ndarray, region: np.ndarray | None, use_grid: bool) -> None:
        image = np.asarray(image)
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise GeometryError(
                f"a visual prompt needs uint8 (H, W, 3), got {image.dtype} {image.shape}"
            )
        layout = grid_layout(image.shape, use_grid)
        self.shape = (int(layout.prompt_height), int(layout.prompt_width), 3)
        self._args: tuple[Any, ...] | None = (image, region, bool(use_grid))
        self._picture: np.ndarray | None = None
        self._lock = threading.Lock()

    @property
    def drawn(self) -> bool:
        return self._picture is not None

    def picture(self) -> np.ndarray:
        """The prompt, uint8 (H', W', 3), drawn on the first call."""
        with self._lock:
            if self._picture is None:
                assert self._args is not None
                picture, _ = make_visual_prompt(*self._args)
                if picture.shape != self.shape:  # pragma: no cover - grid_layout is the truth
                    raise GeometryError(f"prompt drawn {picture.shape}, laid out {self.shape}")
                self._picture, self._args = picture, None  # let the inputs go
            return self._picture

    def __repr__(self) -> str:
        return f"PromptDrawing(shape={self.shape}, drawn={self.drawn})"


def picture_of(value: np.ndarray | PromptDrawing) -> np.ndarray:
    """The array of ``value``: itself, or a drawing's picture (drawn now if need be)."""
    return value.picture() if isinstance(value, PromptDrawing) else value


class PromptPictures(Mapping[str, np.ndarray]):
    """Read-only ``name -> uint8 (H', W', 3)`` of arrays or drawings; reading draws."""

    def __init__(self, items: Mapping[str, np.ndarray | PromptDrawing] | None = None) -> None:
        self._items: dict[str, np.ndarray | PromptDrawing] = dict(items or {})

    def __getitem__(self, name: str) -> np.ndarray:
        return picture_of(self._items[name])

    def __iter__(self) -> Iterator[str]:
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def shape(self, name: str) -> tuple[int, ...]:
        """The picture's shape, without drawing it."""
        value = self._items[name]
        return tuple(value.shape)

    def __repr__(self) -> str:
        return f"PromptPictures({list(self._items)})"


class PromptField:
    """A dataclass field holding a visual prompt: assign an array or a
    :class:`PromptDrawing`, read the array (the drawing is drawn on first read).
    A required field (no default)."""

    def __set_name__(self, owner: type, name: str) -> None:
        self._name = name
        self._slot = "_" + name

    def __get__(self, obj: Any, owner: type | None = None) -> np.ndarray:
        if obj is None:  # the dataclass asks for a default: there is none
            raise AttributeError(self._name)
        return picture_of(obj.__dict__[self._slot])

    def __set__(self, obj: Any, value: np.ndarray | PromptDrawing) -> None:
        obj.__dict__[self._slot] = value
