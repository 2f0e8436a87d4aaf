"""The dataclasses that travel between stages.

``InstructionAnalysis`` (analysis → reasoning, refinement), ``CoarseRegion``
(reasoning → refinement) and ``Region`` (refinement → the user). Masks are bool
(H, W) and probability maps float32 (H, W) in [0, 1], in image pixels indexed
``[y, x]``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from c2fspace.core.errors import GeometryError
from c2fspace.core.geometry import Ellipse, centre_distance_smoothing
from c2fspace.core.masks import check_mask, check_probability

__all__ = ["InstructionAnalysis", "CoarseRegion", "Region", "Placement", "REGION_STATUSES"]

REGION_STATUSES: tuple[str, ...] = ("validated", "unvalidated", "ambiguous", "empty")
"""What a region's :attr:`Region.status` may say:

* ``validated``: the propose–validate loop's validators passed its last proposal;
* ``unvalidated``: no validator ran (validation off) or the last proposal failed
  validation (the region is the loop's best effort; see ``Region.warnings``);
* ``ambiguous``: a referent matched several objects equally well and one was chosen;
* ``empty``: the region has no pixel (nothing satisfies the instruction).
"""


@dataclass(frozen=True)
class InstructionAnalysis:
    """What the instruction is, decided once per instruction.

    Attributes:
        multi_hop: the target is defined through a chain (a distance between other
            objects, "between A and B").
        needs_distance: distance reasoning is needed; a node feature of the refiner.
        object_phrases: the object phrases the instruction mentions, in order,
            e.g. ``["spoon", "cupcake", "cup", "pizza"]``.
        segments: the instruction split into its spatial expressions.
    """

    multi_hop: bool = False
    needs_distance: bool = False
    object_phrases: tuple[str, ...] = ()
    segments: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {
            "multi_hop": self.multi_hop,
            "needs_distance": self.needs_distance,
            "object_phrases": list(self.object_phrases),
            "segments": list(self.segments),
        }


@dataclass(eq=False)
class CoarseRegion:
    """The coarse stage's answer: a union of ellipses.

    Attributes:
        ellipses: the proposed ellipses (at least one), image pixels.
        mask: bool (H, W), their rasterised union.
        trace: JSON-serialisable record of the propose–validate loop.
        analysis: the instruction analysis the loop used.
        visual_prompts: the images the loop sent, by the names its trace gives them
            (``"round0-propose"`` ...), each uint8 (H', W', 3); empty when none were made.
            The loop's is a read-only mapping that draws a picture when it is read
            (:class:`~c2fspace.reasoning.prompt_drawing.PromptPictures`).
        support: bool (H, W), the backend's own pixel-exact reading of the region (the
            symbolic reasoner's best part of its field, which the ellipses approximate),
            or ``None`` when the backend answers ellipses only (a VLM). The Grounder
            fits the moved object's footprint inside it first (core.placement).
    """

    ellipses: list[Ellipse]
    mask: np.ndarray
    trace: dict[str, Any] = field(default_factory=dict)
    analysis: InstructionAnalysis = field(default_factory=InstructionAnalysis)
    visual_prompts: Mapping[str, np.ndarray] = field(default_factory=dict)
    support: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.ellipses = list(self.ellipses)
        if not self.ellipses:
            raise GeometryError("a coarse region needs at least one ellipse")
        self.mask = check_mask(self.mask, name="coarse mask")
        if self.support is not None:
            self.support = check_mask(self.support, self.mask.shape, name="coarse support")

    @property
    def shape(self) -> tuple[int, int]:
        return int(self.mask.shape[0]), int(self.mask.shape[1])

    def smoothed(self, floor: float = 0.05) -> np.ndarray:
        """Centre-distance smoothed map, float32 (H, W) in [0, 1] (see geometry)."""
        return centre_distance_smoothing(self.ellipses, self.shape, floor=floor)


@dataclass(eq=False)
class Region:
    """The grounded region.

    Attributes:
        probability: float32 (H, W) in [0, 1].
        mask: bool (H, W), the binarised region (Otsu's threshold in the fine stage).
        coarse: the coarse region it came from, if any.
        trace: JSON-serialisable record of every stage.
        status: one of :data:`REGION_STATUSES`; anything but ``validated`` is a result
            the caller should not trust blindly (the CLI prints a warning line).
        warnings: one line each, why the status is not ``validated``.
        placement: where the moved object goes (footprint-aware), when known.
    """

    probability: np.ndarray
    mask: np.ndarray
    coarse: CoarseRegion | None = None
    trace: dict[str, Any] = field(default_factory=dict)
    status: str = "unvalidated"
    warnings: tuple[str, ...] = ()
    placement: Placement | None = None

    def __post_init__(self) -> None:
        self.probability = check_probability(self.probability)
        self.mask = check_mask(self.mask, self.probability.shape, name="region mask")
        if self.status not in REGION_STATUSES:
            raise GeometryError(
                f"region status must be one of {', '.join(REGION_STATUSES)}, got {self.status!r}"
            )
        self.warnings = tuple(str(w) for w in self.warnings)
        if self.placement is not None and not isinstance(self.placement, Placement):
            raise GeometryError(
                f"placement must be a Placement, got {type(self.placement).__name__}"
            )


@dataclass(frozen=True)
class Placement:
    """Where to put the moved object: a pixel point and a yaw (image frame).

    Attributes:
        point: ``(x, y)`` in image pixels, origin top-left, y down: where the
            footprint's centre goes.
        yaw: rotation of the footprint in radians, counter-clockwise in the image
            as seen from above (0: the footprint as given).
        fits: the rotated footprint lies inside the region and off every other object
            (``False``: the best point found still overlaps; see ``score``).
        score: the share of the footprint's pixels inside the region and free, in [0, 1].
        object_id: the moved object's id in the scene, when it was identified there.
    """

    point: tuple[float, float]
    yaw: float = 0.0
    fits: bool = True
    score: float = 1.0
    object_id: int | None = None

    def __post_init__(self) -> None:
        x, y = (float(v) for v in self.point)
        if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(self.yaw)):
            raise GeometryError(
                f"placement point and yaw must be finite, got {self.point}, {self.yaw}"
            )
        if not 0.0 <= float(self.score) <= 1.0:
            raise GeometryError(f"placement score must be in [0, 1], got {self.score}")
        object.__setattr__(self, "point", (x, y))

    def to_dict(self) -> dict[str, Any]:
        return {
            "point": [self.point[0], self.point[1]],
            "yaw": float(self.yaw),
            "fits": bool(self.fits),
            "score": float(self.score),
            "object_id": self.object_id,
        }
