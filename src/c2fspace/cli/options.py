"""The options several ``c2fspace`` commands share, declared once.

:func:`vlm_options` adds the VLM options (``--profile``, ``--coordinate-frame``,
``--api-key``, ``--max-completion-tokens``, ``--reasoning-effort``, ``--timeout``,
``--max-attempts``, ``--deadline``, ``--validator-prompts``) to a command in place
of its ``vlm`` parameter and hands the command their
:class:`~c2fspace.reasoning.vlm.VLMConfig` fields (:func:`vlm_fields`), so ``ground``,
``bench run``, ``bench suite`` and ``vlm check`` read them from the one config class
with the same help (listing only values that work) everywhere. The other factories
below give one option object each (typer copies it per command).
"""

from __future__ import annotations

import functools
import inspect
import typing
from collections.abc import Callable
from typing import Any

import typer

from c2fspace.config import RefinerConfig, VLMConfig
from c2fspace.reasoning.vlm.client import REASONING_EFFORTS
from c2fspace.reasoning.vlm.profiles import PROFILE_NAMES

__all__ = [
    "VLM_OPTIONS",
    "vlm_options",
    "vlm_fields",
    "weights_option",
    "refine_option",
    "data_option",
    "limit_option",
    "replay_only_option",
    "out_dir_option",
]

FRAME_HELP = (
    "Frame the VLM answers in (default: the profile's): pixel (the grid's tick labels), "
    "picture, normalized, 0-100, 0-1000 (any 0-N), resized (the profile's server resize) or "
    "resized:WxH; add :yx for [y, x] answers (e.g. 0-1000:yx)."
)


def _vlm_option_table() -> dict[str, tuple[Any, Any]]:
    """``name -> (annotation, typer option)`` of every shared VLM option, in --help order."""
    return {
        "profile": (
            str | None,
            typer.Option(
                None,
                "--profile",
                help="Model profile: "
                + ", ".join(PROFILE_NAMES)
                + " (default: from the model name).",
            ),
        ),
        "coordinate_frame": (str | None, typer.Option(None, "--coordinate-frame", help=FRAME_HELP)),
        "api_key": (
            str | None,
            typer.Option(
                None,
                "--api-key",
                help="API key (default: $OPENAI_API_KEY; local servers need none).",
            ),
        ),
        "max_completion_tokens": (
            int | None,
            typer.Option(
                None,
                "--max-completion-tokens",
                min=1,
                help="Completion budget per request, sent as the profile's parameter "
                "(max_completion_tokens or max_tokens).",
            ),
        ),
        "reasoning_effort": (
            str | None,
            typer.Option(
                None,
                "--reasoning-effort",
                help="Reasoning effort: "
                + ", ".join(REASONING_EFFORTS)
                + " (default: the server's).",
            ),
        ),
        "timeout": (
            float,
            typer.Option(
                VLMConfig.timeout_s, "--timeout", min=1.0, help="Seconds per VLM request."
            ),
        ),
        "max_attempts": (
            int,
            typer.Option(
                VLMConfig.max_attempts,
                "--max-attempts",
                min=1,
                help="Tries per VLM request on 429 / 5xx / time-outs.",
            ),
        ),
        "deadline": (
            float | None,
            typer.Option(
                None, "--deadline", min=1.0, help="Total seconds of VLM requests per instruction."
            ),
        ),
        "validator_prompts": (
            str,
            typer.Option(
                VLMConfig.validator_prompts,
                "--validator-prompts",
                help="Validator prompts: ours (verdict, reasons, how to move) or paper (verdict "
                "and reasons only).",
            ),
        ),
    }


VLM_OPTIONS: tuple[str, ...] = tuple(_vlm_option_table())


def vlm_options(*names: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Put the shared VLM options ``names`` (default: all of :data:`VLM_OPTIONS`) where the
    decorated command has its ``vlm`` parameter; the command gets ``vlm=vlm_fields(...)``.

    Typer reads the command's signature, so ``--help`` lists the options at that place."""
    chosen = names or VLM_OPTIONS
    unknown = sorted(set(chosen) - set(VLM_OPTIONS))
    if unknown:
        raise ValueError(f"unknown VLM option(s) {unknown}; known: {', '.join(VLM_OPTIONS)}")

    def decorate(command: Callable[..., Any]) -> Callable[..., Any]:
        hints = typing.get_type_hints(command)
        table = _vlm_option_table()
        params: list[inspect.Parameter] = []
        for p in inspect.signature(command).parameters.values():
            if p.name != "vlm":
                params.append(p.replace(annotation=hints.get(p.name, p.annotation)))
                continue
            for name in chosen:
                annotation, option = table[name]
                params.append(
                    inspect.Parameter(name, p.kind, default=option, annotation=annotation)
                )
        if not any(p.name == chosen[0] for p in params):
            raise ValueError(f"{command.__name__} has no 'vlm' parameter to put the options at")

        @functools.wraps(command)
        def wrapper(**kwargs: Any) -> Any:
            given = {name: kwargs.pop(name) for name in chosen}
            return command(**kwargs, vlm=vlm_fields(**given))

        signature = inspect.Signature(params, return_annotation=hints.get("return", None))
        wrapper.__signature__ = signature  # type: ignore[attr-defined]
        wrapper.__annotations__ = {p.name: p.annotation for p in params}
        return wrapper

    return decorate


def vlm_fields(
    profile: str | None = None,
    coordinate_frame: str | None = None,
    api_key: str | None = None,
    max_completion_tokens: int | None = None,
    reasoning_effort: str | None = None,
    timeout: float = VLMConfig.timeout_s,
    max_attempts: int = VLMConfig.max_attempts,
    deadline: float | None = None,
    validator_prompts: str = VLMConfig.validator_prompts,
) -> dict[str, Any]:
    """The shared options as ``VLMConfig`` keyword fields."""
    return {
        "profile": profile,
        "coordinate_frame": coordinate_frame,
        "api_key": api_key,
        "max_completion_tokens": max_completion_tokens,
        "reasoning_effort": reasoning_effort,
        "timeout_s": float(timeout),
        "max_attempts": int(max_attempts),
        "deadline_s": deadline,
        "validator_prompts": validator_prompts,
    }


def weights_option() -> Any:
    """``--weights``: the refiner weights file."""
    return typer.Option(
        None,
        "--weights",
        help="Refiner weights: a file, or shipped weights by name: default (the most "
        "accurate), fast (OpenCV superpixels: about half the cold time, 0.02 less val IoU).",
    )


def refine_option() -> Any:
    """``--refine/--no-refine``: run the refiner after the coarse stage."""
    return typer.Option(
        RefinerConfig.enabled,
        "--refine/--no-refine",
        help="Run the superpixel refiner after the coarse stage.",
    )


def data_option() -> Any:
    """``--data``: a benchmark directory."""
    return typer.Option(..., "--data", help="Benchmark directory (holds samples.jsonl).")


def limit_option() -> Any:
    """``--limit``: only the first N samples."""
    return typer.Option(
        None, "--limit", min=1, help="Only the first N samples of the split (smoke runs)."
    )


def replay_only_option() -> Any:
    """``--replay-only``: answer VLM calls from the cache only."""
    return typer.Option(
        False, "--replay-only", help="Answer VLM calls from the cache only; fail on a miss."
    )


def out_dir_option() -> Any:
    """``--out/-o``: a required output directory, created."""
    return typer.Option(..., "--out", "-o", help="Output directory (created).")
