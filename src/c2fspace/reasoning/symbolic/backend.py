"""``SymbolicBackend``: the offline reasoner behind the propose–validate loop.

It answers the loop's four questions without a model: ``analyse`` parses the
instruction and resolves its references in the scene; ``propose`` solves the
query for ellipses, and from round 1 reads the validators' feedback — a
physical failure widens the clearance from objects, a semantic one shrinks the
region toward the best-scoring part of the field; ``validate_physical`` and
``validate_semantic`` check a region against the query; ``support`` gives the
field's best part itself (pixel-exact, where the ellipses only approximate it),
which the Grounder fits the moved object's footprint into first. It never
imports from ``c2fspace.bench``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from c2fspace.core.errors import C2FSpaceError, ReasoningError
from c2fspace.core.geometry import Ellipse, rasterise_ellipses
from c2fspace.core.region import InstructionAnalysis
from c2fspace.core.scene import Scene
from c2fspace.reasoning.backend import (
    BackendBase,
    PhraseAnalysis,
    ProposalRequest,
    ValidationRequest,
    Verdict,
)
from c2fspace.reasoning.symbolic.parser import parse_instruction
from c2fspace.reasoning.symbolic.solver import (
    Grounding,
    SolverConfig,
    best_region,
    ground_query,
    solve,
)
from c2fspace.reasoning.symbolic.spelling import Correction, read_with_spelling
from c2fspace.reasoning.symbolic.validators import check_physical, check_semantic

__all__ = ["SymbolicBackend", "SymbolicConfig", "analyse_query", "read_in_scene"]

_PHYSICAL_WORDS = ("collid", "overlap", "lie on", "lies on", "on top of an object", "physical")


@dataclass(frozen=True)
class SymbolicConfig:
    """Knobs of the symbolic reasoner.

    Attributes:
        tau: round-0 threshold of the best part (fraction of the field's maximum).
        tau_step: added to ``tau`` each round after a failed validation.
        margin: round-0 extra clearance from objects, pixels (at 480 px image height).
        margin_step: added to ``margin`` each round after a physical failure.
        max_ellipses: ellipses per proposal at most.
    """

    tau: float = 0.5
    tau_step: float = 0.15
    margin: float = 0.0
    margin_step: float = 6.0
    max_ellipses: int = 8

    def __post_init__(self) -> None:
        if not 0.0 < self.tau < 1.0 or self.tau_step < 0:
            raise ReasoningError("tau must lie in (0, 1) and tau_step be >= 0")
        if self.margin < 0 or self.margin_step < 0 or self.max_ellipses < 1:
            raise ReasoningError("margins must be >= 0 and max_ellipses >= 1")


class SymbolicBackend(BackendBase):
    """A :class:`~c2fspace.reasoning.backend.ReasoningBackend` that parses and solves.

    The grounded query of a (scene, instruction) pair is kept between calls, so the
    four questions of one instruction parse it once.
    """

    name = "symbolic"

    def __init__(self, config: SymbolicConfig | None = None) -> None:
        self.config = config or SymbolicConfig()
        self._calls = 0
        self._seconds = 0.0
        self._key: tuple[int, str] | None = None
        self._grounding: Grounding | None = None
        self._spelling: tuple[Correction, ...] = ()  # the last grounding's word fixes
        self.last_notes: list[str] = []

    # ------------------------------------------------------------------ protocol

    def analyse(self, scene: Scene, instruction: str) -> InstructionAnalysis:
        g = self.ground(scene, instruction)
        return analyse_query(g)

    def object_phrases(self, image: np.ndarray, instruction: str) -> PhraseAnalysis:
        """The parser's object phrases; no analysis to reuse (it needs the objects).
        An instruction the parser cannot read has no phrases (perception then runs
        class-agnostic, and the loop reports the parse error)."""
        try:
            query, _ = read_with_spelling(parse_instruction, instruction)
        except C2FSpaceError:
            return PhraseAnalysis()
        refs = [a for c in query.clauses for a in c.anchors]
        refs += [r for c in query.clauses if c.distance is not None for r in c.distance.between]
        objectless = bool(refs) and all(r.noun == "table" for r in refs)
        return PhraseAnalysis(tuple(query.object_phrases()), objectless=objectless)

    def propose(self, request: ProposalRequest) -> list[Ellipse]:
        t0 = time.perf_counter()
        g = self.ground(request.scene, request.instruction)
        cfg = self.config
        tau, margin = cfg.tau, cfg.margin
        avoid = None
        notes: list[str] = []
        if request.round > 0 and request.feedback:
            text = " ".join(request.feedback).lower()
            physical = any(w in text for w in _PHYSICAL_WORDS)
            tau = min(cfg.tau + cfg.tau_step * request.round, 0.9)
            notes.append(f"round {request.round}: shrinking toward the best part (tau {tau:.2f})")
            if physical:
                margin = cfg.margin + cfg.margin_step * request.round
                notes.append(f"moving off objects (extra clearance {margin:.0f} px)")
                if request.previous:
                    prev = rasterise_ellipses(request.previous, request.scene.shape)
                    hit = prev & request.scene.object_mask()
                    if g.target is not None:
                        hit &= ~g.target.mask
                    avoid = hit if hit.any() else None
        sol = solve(g, SolverConfig(tau=tau, margin=margin, max_ellipses=cfg.max_ellipses), avoid)
        if request.previous is not None and _same(sol.ellipses, request.previous):
            # the feedback did not change the answer: shrink toward the best part
            sol = solve(
                g,
                SolverConfig(
                    tau=min(tau + cfg.tau_step, 0.95), margin=margin, max_ellipses=cfg.max_ellipses
                ),
                avoid,
            )
            notes.append("same proposal as before; shrunk further")
        self.last_notes = notes + sol.notes
        self._tick(t0)
        return sol.ellipses

    def validate_physical(self, request: ValidationRequest) -> Verdict:
        t0 = time.perf_counter()
        g = self.ground(request.scene, request.instruction)
        c = check_physical(g, request.mask, request.overlap)
        self._tick(t0)
        return Verdict(c.passed, c.reasoning)

    def validate_semantic(self, request: ValidationRequest) -> Verdict:
        t0 = time.perf_counter()
        g = self.ground(request.scene, request.instruction)
        c = check_semantic(g, request.mask)
        self._tick(t0)
        return Verdict(c.passed, c.reasoning)

    def support(self, scene: Scene, instruction: str) -> np.ndarray | None:
        """bool (H, W): the best part of the query's field on the space the object may
        use, at the round-0 knobs (``tau``, ``margin``): the region as the reasoner reads
        it, before ellipses approximate it."""
        t0 = time.perf_counter()
        g = self.ground(scene, instruction)
        cfg = self.config
        _, part, _, _ = best_region(
            g, SolverConfig(tau=cfg.tau, margin=cfg.margin, max_ellipses=cfg.max_ellipses)
        )
        self._seconds += time.perf_counter() - t0
        return part

    def usage(self) -> dict[str, Any]:
        return {
            "calls": self._calls,
            "prompt_tokens": 0,
            "completion_tokens": 0,
            "seconds": round(self._seconds, 4),
        }

    def describe(self) -> dict[str, Any]:
        """What the reasoner understood for the last instruction (for the loop's trace)."""
        info: dict[str, Any] = {"name": self.name, "config": dict(self.config.__dict__)}
        if self._grounding is not None:
            info.update(self._grounding.to_dict())
        if self.last_notes:
            info["notes"] = list(self.last_notes)
        if self._grounding is not None and self._spelling:
            info["spelling"] = [str(c) for c in self._spelling]
        return info

    # ------------------------------------------------------------------ helpers

    def ground(self, scene: Scene, instruction: str) -> Grounding:
        """Parse ``instruction`` and resolve it in ``scene`` (cached for the last pair).

        Raises:
            ParseError: the instruction cannot be read.
            ObjectNotFoundError: it names an object that the scene does not have.
        """
        key = (id(scene), instruction)
        if self._key != key or self._grounding is None or self._grounding.scene is not scene:
            self._grounding, self._spelling = read_in_scene(instruction, scene)
            self._key = key
        return self._grounding

    def _tick(self, t0: float) -> None:
        self._calls += 1
        self._seconds += time.perf_counter() - t0


def read_in_scene(instruction: str, scene: Scene) -> tuple[Grounding, tuple[Correction, ...]]:
    """``instruction`` parsed (the scene's labels as extra nouns) and its references
    resolved in ``scene``, as the reasoner reads it: a typing slip ("rigth of the
    trya") is read as the known word one edit away, only when the sentence as
    written does not read or leaves a reference ambiguous. Returns the grounding
    and the corrections used.

    Raises:
        ParseError: the instruction cannot be read.
        ObjectNotFoundError: it names an object that the scene does not have.
    """
    labels = [o.label for o in scene.objects if o.label]

    def read(text: str) -> Grounding:
        return ground_query(parse_instruction(text, extra_nouns=labels), scene)

    return read_with_spelling(read, instruction, labels, doubtful=lambda g: bool(g.ambiguities()))


def analyse_query(g: Grounding) -> InstructionAnalysis:
    """The loop's instruction analysis from a grounded query: multi-hop when the target
    is reached through other objects (a distance between them, "between", "along"),
    distance reasoning when a distance is asked."""
    q = g.query
    multi_hop = bool(q.distances) or any(c.relation in ("between", "along") for c in q.clauses)
    segments: list[str] = []
    for c in q.clauses:
        segments.append(c.text)
    return InstructionAnalysis(
        multi_hop=multi_hop,
        needs_distance=bool(q.distances),
        object_phrases=q.object_phrases(),
        segments=tuple(segments),
    )


def _same(a: list[Ellipse], b: list[Ellipse]) -> bool:
    if len(a) != len(b):
        return False
    va = np.array([list(e.to_dict().values()) for e in a])
    vb = np.array([list(e.to_dict().values()) for e in b])
    return bool(np.allclose(va, vb, atol=0.5))
