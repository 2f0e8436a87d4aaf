"""How a :class:`~c2fspace.pipeline.Grounder` is configured: every default typed once.

    from c2fspace.config import GrounderConfig, LoopConfig, RefinerConfig
    from c2fspace.reasoning.vlm import VLMConfig
    cfg = GrounderConfig(loop=LoopConfig(max_iterations=2), backend=VLMConfig(model="o4-mini"))
    grounder = Grounder.from_config(cfg)

``GrounderConfig`` joins the three stage settings: the propose–validate loop
(:class:`LoopConfig`, the paper's K = 2 rounds), the coarse reasoner's backend
(:class:`SymbolicConfig` for the offline reasoner, :class:`VLMConfig` for a model
behind an OpenAI-compatible endpoint) and the fine stage (:class:`RefinerConfig`).
The CLI reads its option defaults from these classes (``LoopConfig.max_iterations``),
so ``--help`` shows the same values the library uses. Invalid values raise
:class:`~c2fspace.core.errors.ConfigError` (the loop's own checks raise
:class:`~c2fspace.core.errors.ReasoningError`, a sibling under ``C2FSpaceError``).
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from c2fspace.core.errors import ConfigError
from c2fspace.reasoning.loop import LoopConfig
from c2fspace.reasoning.symbolic import SymbolicConfig
from c2fspace.reasoning.vlm import VLMConfig

__all__ = [
    "GrounderConfig",
    "LoopConfig",
    "RefinerConfig",
    "SymbolicConfig",
    "VLMConfig",
    "BackendConfig",
    "vlm_config",
]

BackendConfig = SymbolicConfig | VLMConfig


@dataclass(frozen=True)
class RefinerConfig:
    """The fine stage's settings.

    Attributes:
        enabled: run the superpixel refiner (False: the coarse stage's centre-distance
            smoothed map, the paper's "reasoning only" ablation).
        weights: a refiner weights file; ``None`` loads the weights shipped in the package.
        threads: torch and BLAS threads of the refiner's inference (1: one ~500-node
            graph gains nothing from more, and spinning threads slow the work around it).
        processes: 0 refines in this process; N >= 1 in N worker processes
            (:class:`~c2fspace.refinement.pool.RefinerPool`), off this process's GIL,
            for many instructions grounded at once from threads.
    """

    enabled: bool = True
    weights: Path | None = None
    threads: int = 1
    processes: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.enabled, bool):
            raise ConfigError(f"RefinerConfig.enabled must be True or False, got {self.enabled!r}")
        if isinstance(self.threads, bool) or not isinstance(self.threads, int) or self.threads < 1:
            raise ConfigError(
                f"RefinerConfig.threads must be an integer >= 1, got {self.threads!r}"
            )
        if (
            isinstance(self.processes, bool)
            or not isinstance(self.processes, int)
            or self.processes < 0
        ):
            raise ConfigError(
                f"RefinerConfig.processes must be an integer >= 0, got {self.processes!r}"
            )
        if self.weights is not None:
            if not isinstance(self.weights, str | os.PathLike):
                raise ConfigError(
                    f"RefinerConfig.weights must be a path or None, got {type(self.weights).__name__}"
                )
            object.__setattr__(self, "weights", Path(self.weights))


@dataclass(frozen=True)
class GrounderConfig:
    """A whole grounder: loop, coarse-reasoning backend and refiner settings.

    Attributes:
        loop: the propose–validate loop (rounds, grid and validation switches).
        backend: :class:`SymbolicConfig` (offline, the default) or :class:`VLMConfig`.
        refiner: the fine stage (on by default, with the shipped weights).
    """

    loop: LoopConfig = field(default_factory=LoopConfig)
    backend: BackendConfig = field(default_factory=SymbolicConfig)
    refiner: RefinerConfig = field(default_factory=RefinerConfig)

    def __post_init__(self) -> None:
        if not isinstance(self.loop, LoopConfig):
            raise ConfigError(f"GrounderConfig.loop must be a LoopConfig, got {self.loop!r}")
        if not isinstance(self.backend, SymbolicConfig | VLMConfig):
            raise ConfigError(
                "GrounderConfig.backend must be a SymbolicConfig or a VLMConfig, "
                f"got {type(self.backend).__name__}"
            )
        if not isinstance(self.refiner, RefinerConfig):
            raise ConfigError(
                f"GrounderConfig.refiner must be a RefinerConfig, got {self.refiner!r}"
            )

    @property
    def uses_vlm(self) -> bool:
        return isinstance(self.backend, VLMConfig)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe settings (the API key is never included)."""
        backend = {
            f.name: getattr(self.backend, f.name)
            for f in dataclasses.fields(self.backend)
            if f.name != "api_key"
        }
        return {
            "loop": self.loop.to_dict(),
            "backend": {"kind": "vlm" if self.uses_vlm else "symbolic", **backend},
            "refiner": {
                "enabled": self.refiner.enabled,
                "weights": None if self.refiner.weights is None else str(self.refiner.weights),
                "processes": self.refiner.processes,
            },
        }


def vlm_config(**options: Any) -> VLMConfig:
    """A :class:`VLMConfig` from keyword options; an unknown option is a :class:`ConfigError`
    naming the known ones."""
    known = {f.name for f in dataclasses.fields(VLMConfig)}
    unknown = sorted(set(options) - known)
    if unknown:
        raise ConfigError(
            f"unknown VLM option(s) {', '.join(unknown)}; VLM options are: "
            + ", ".join(f.name for f in dataclasses.fields(VLMConfig))
        )
    return VLMConfig(**options)
