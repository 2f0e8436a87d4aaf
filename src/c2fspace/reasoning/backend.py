"""The contract between the propose–validate loop and a reasoning backend.

The loop (``reasoning/loop.py``) owns the control flow, the visual prompts and
the trace; a backend (the VLM client, the offline symbolic reasoner, a scripted
test double) only answers the four questions below (analyse, propose, validate
physical, validate semantic), plus :meth:`ReasoningBackend.object_phrases`, which
the pipeline asks before any object is known (to prompt perception), and
:meth:`ReasoningBackend.support`, which the loop asks once after its last round
(the backend's own pixel-exact reading of the region, when it has one).
:class:`BackendBase` gives the bookkeeping methods (usage, describe, exchanges,
object phrases, support) their defaults, so a backend need only write the four
questions. All coordinates are pixels of the original image, (x, y), origin
top-left, y down.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from c2fspace.core.geometry import Ellipse
from c2fspace.core.region import InstructionAnalysis
from c2fspace.core.scene import Scene
from c2fspace.reasoning.prompt_drawing import PromptField

__all__ = [
    "Verdict",
    "ProposalRequest",
    "ValidationRequest",
    "PhraseAnalysis",
    "ReasoningBackend",
    "BackendBase",
]


@dataclass(frozen=True)
class Verdict:
    """A validator's answer.

    Attributes:
        passed: the region satisfies what this validator checks.
        reasoning: the explanation, fed back to the proposer on failure.
        queried: False when the verdict was decided without asking the backend
            (the physical validator passes a region that touches no object).
    """

    passed: bool
    reasoning: str = ""
    queried: bool = True


@dataclass(eq=False)
class ProposalRequest:
    """Everything the proposer may look at in one round.

    Attributes:
        scene: the scene (image uint8 (H, W, 3) and objects).
        instruction: the user's instruction.
        analysis: the instruction analysis of round 0.
        round: 0 for the first proposal, then 1, 2, ...
        visual_prompt: uint8 (H', W', 3): the image with the grid (round 0), plus the
            latest region in red from round 1. H', W' include any tick margins. The
            loop passes a :class:`~c2fspace.reasoning.prompt_drawing.PromptDrawing`,
            drawn when this field is first read (a VLM backend draws its own).
        previous: the latest proposal (round >= 1), else None.
        feedback: the validators' reasons for rejecting ``previous``.
        use_grid: whether the visual prompt carries the grid (ablation switch).
    """

    scene: Scene
    instruction: str
    analysis: InstructionAnalysis
    round: int
    visual_prompt: np.ndarray = PromptField()  # type: ignore[assignment]
    previous: list[Ellipse] | None = None
    feedback: list[str] = field(default_factory=list)
    use_grid: bool = True


@dataclass(eq=False)
class ValidationRequest:
    """A proposed region to check.

    Attributes:
        scene, instruction, analysis: as in :class:`ProposalRequest`.
        ellipses: the proposal.
        mask: bool (H, W), its union.
        visual_prompt: uint8 (H', W', 3): image, region in red, grid on top (drawn
            when first read, as in :class:`ProposalRequest`).
        overlap: bool (H, W), the region's intersection with the joint object mask.
        use_grid: whether the visual prompt carries the grid.
    """

    scene: Scene
    instruction: str
    analysis: InstructionAnalysis
    ellipses: list[Ellipse]
    mask: np.ndarray
    visual_prompt: np.ndarray = PromptField()  # type: ignore[assignment]
    overlap: np.ndarray
    use_grid: bool = True


@dataclass(frozen=True)
class PhraseAnalysis:
    """The instruction's object phrases, asked before any object is known.

    Attributes:
        phrases: the object phrases, in order (perception's labels).
        analysis: the full instruction analysis when the backend's analysis does not
            depend on the objects (the VLM's is text only); the loop then reuses it
            instead of analysing again. ``None`` when the analysis needs the scene's
            objects (the symbolic reasoner resolves references while analysing).
        objectless: the instruction was read and places the object by the table or
            the picture alone ("in the top left corner of the table"): it can be
            grounded without perception, when perception is not available.
    """

    phrases: tuple[str, ...] = ()
    analysis: InstructionAnalysis | None = None
    objectless: bool = False


@runtime_checkable
class ReasoningBackend(Protocol):
    """What the loop asks of a backend. ``usage()`` returns the running totals
    ``{"calls": int, "prompt_tokens": int, "completion_tokens": int}``;
    ``describe()`` a JSON-safe description for the trace (``{}``: none); its
    ``"ambiguous"`` entry, when present, lists the references that named several
    objects equally well (``[{"phrase", "candidates": [str, ...], "used"}]``), which
    the loop copies into its trace and the grounder turns into an ``ambiguous`` status;
    ``pop_exchanges()`` this thread's exchange records since the last pop (``[]``
    when the backend keeps none); ``support(scene, instruction)`` the pixels where
    the backend's own reading of the instruction puts the region, bool (H, W), or
    ``None`` when its answer is the ellipses alone (a VLM)."""

    name: str

    def analyse(self, scene: Scene, instruction: str) -> InstructionAnalysis: ...

    def object_phrases(self, image: np.ndarray, instruction: str) -> PhraseAnalysis: ...

    def propose(self, request: ProposalRequest) -> list[Ellipse]: ...

    def validate_physical(self, request: ValidationRequest) -> Verdict: ...

    def validate_semantic(self, request: ValidationRequest) -> Verdict: ...

    def usage(self) -> dict[str, Any]: ...

    def describe(self) -> dict[str, Any]: ...

    def pop_exchanges(self) -> list[dict[str, Any]]: ...

    def support(self, scene: Scene, instruction: str) -> np.ndarray | None: ...


class BackendBase:
    """Defaults for the bookkeeping half of :class:`ReasoningBackend`.

    A subclass writes ``name`` and the four questions; it inherits no usage
    counters, no description, no exchange records, no support (its region is its
    ellipses), and object phrases read from ``analyse`` on an object-free scene
    (reused by the loop, which is right for a backend whose analysis reads the
    instruction only).
    """

    name: str = "backend"

    def analyse(self, scene: Scene, instruction: str) -> InstructionAnalysis:
        raise NotImplementedError

    def object_phrases(self, image: np.ndarray, instruction: str) -> PhraseAnalysis:
        analysis = self.analyse(Scene(image=image, objects=[]), instruction)
        return PhraseAnalysis(phrases=tuple(analysis.object_phrases), analysis=analysis)

    def usage(self) -> dict[str, Any]:
        return {}

    def describe(self) -> dict[str, Any]:
        return {}

    def pop_exchanges(self) -> list[dict[str, Any]]:
        return []

    def support(self, scene: Scene, instruction: str) -> np.ndarray | None:
        return None
