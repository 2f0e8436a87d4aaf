"""A small client for any OpenAI-compatible chat-completions server, with images.

It uses the official ``openai`` SDK (``OpenAI(base_url=..., api_key=...,
timeout=..., max_retries=0)``), so OpenAI, Azure's v1 endpoint, vLLM, SGLang,
Ollama, LM Studio and Gemini's OpenAI-compatible endpoint all work. On top of the
SDK it adds what a benchmark run needs:

- our own retry with exponential back-off on 429, 5xx, time-outs and dropped
  connections (named constants below; tests patch :func:`_backoff_sleep`);
- the model profile's parameters (:mod:`.profiles`): the token-budget parameter's
  name (``max_completion_tokens`` or ``max_tokens``), no temperature for reasoning
  models, ``reasoning_effort``; a server that answers 400 "Use
  'max_completion_tokens' instead" gets it from then on;
- structured outputs (``response_format={"type": "json_schema", ...}``) with a
  fallback to plain text *for that request only* when the server rejects it
  (400 / 422); the completion records that it fell back and why;
- a total deadline per instruction (:meth:`VLMClient.deadline`), and one log line
  (logger ``c2fspace.vlm``, shown on stderr) whenever a retry starts;
- re-asking on an unusable answer, up to a bound, then :class:`VLMResponseError`;
- a persistent response cache (:mod:`.cache`) and usage counting (calls, tokens,
  seconds).

Images go as base64 data URLs: PNG when it is at most PNG_MAX_BYTES, else JPEG (photos
and textured renders straight to JPEG; see :mod:`.messages`).
Token counts a server does not report stay None ("not reported by server"), never 0. Model and endpoint come from the arguments or
from ``OPENAI_BASE_URL`` / ``OPENAI_API_KEY`` as the SDK reads them.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from c2fspace.core.errors import CacheMissError, ConfigError, ParseError, VLMResponseError
from c2fspace.reasoning.vlm.cache import ResponseCache, cache_key
from c2fspace.reasoning.vlm.completion import Completion
from c2fspace.reasoning.vlm.messages import encode_image, image_part, text_part, user_message
from c2fspace.reasoning.vlm.profiles import ModelProfile, is_reasoning_model, resolve_profile

__all__ = [
    "DEFAULT_MODEL",
    "DEFAULT_TIMEOUT_S",
    "DEFAULT_MAX_ATTEMPTS",
    "DEFAULT_MAX_REASKS",
    "BACKOFF_BASE_S",
    "BACKOFF_MAX_S",
    "VLMClient",
    "Completion",
    "is_reasoning_model",
    "encode_image",
    "image_part",
    "text_part",
    "user_message",
]

T = TypeVar("T")

DEFAULT_MODEL = "o4-mini"  # the paper's model
DEFAULT_TIMEOUT_S = 180.0  # per request; reasoning models think for a while
DEFAULT_MAX_ATTEMPTS = 5  # tries per request on 429 / 5xx / time-out
DEFAULT_MAX_REASKS = 2  # extra questions after an unusable answer
BACKOFF_BASE_S = 1.0  # first back-off delay; doubles each retry
BACKOFF_MAX_S = 30.0  # cap on one back-off delay (also caps Retry-After)
DEFAULT_MAX_COMPLETION_TOKENS = 16384  # reasoning models: includes the hidden reasoning
DEFAULT_MAX_TOKENS = 2048  # chat models
DEFAULT_CHAT_TEMPERATURE = 0.0
# OpenAI's values (o-series: low/medium/high; gpt-5: minimal; gpt-5.1: none; later: xhigh)
REASONING_EFFORTS = ("none", "minimal", "low", "medium", "high", "xhigh")

log = logging.getLogger("c2fspace.vlm")


def _served_error(resp: Any) -> str:
    """The message of a 200 answer that holds ``{"error": {"message": ...}}`` (or an
    ``error`` string) instead of choices, cut to 200 characters; "" when none."""
    try:
        extra = resp.model_dump() if hasattr(resp, "model_dump") else dict(resp)
    except Exception:  # noqa: BLE001 - whatever the server sent, the choices are missing
        return ""
    err = extra.get("error") if isinstance(extra, dict) else None
    if isinstance(err, dict):
        err = err.get("message") or err.get("type") or json.dumps(err)[:200]
    return str(err)[:200] if err else ""


def _hint(exc: BaseException | None) -> str:
    """What a user can do about ``exc``: a server that answers 404, 405 or 501 to
    ``POST <base_url>/chat/completions`` is no OpenAI-compatible one (or the URL lacks
    its ``/v1``); a refused connection has nothing listening."""
    status = getattr(exc, "status_code", None)
    if status in (404, 405, 501):
        return (
            " (the server does not answer POST <base-url>/chat/completions: is it an "
            "OpenAI-compatible server, and does the URL end in /v1?)"
        )
    if type(exc).__name__ == "APIConnectionError":
        return " (nothing answered at that address: is the server running, and is the URL right?)"
    return ""


def _backoff_sleep(seconds: float) -> None:
    """Wait before a retry; tests replace this to run instantly."""
    time.sleep(seconds)


class VLMClient:
    """Send chat messages (with images) to an OpenAI-compatible server; get JSON back.

    Args:
        model: model name on the server (default ``o4-mini``, the paper's).
        base_url: server URL, e.g. ``http://localhost:8000/v1``; None: ``OPENAI_BASE_URL``
            or OpenAI itself.
        api_key: None: ``OPENAI_API_KEY``; a local server without keys gets ``"EMPTY"``.
        timeout_s: per-request time-out, seconds.
        max_attempts: HTTP tries per request (429 / 5xx / time-out are retried).
        backoff_base_s: first retry delay (doubled each retry, capped at BACKOFF_MAX_S).
        profile: the model profile (name or :class:`ModelProfile`; None: from the name).
        reasoning_model: force reasoning-model parameters on or off (None: the profile's).
        max_completion_tokens: completion budget (None: a default per model kind); sent
            under the profile's parameter name.
        temperature: chat models only (None: 0.0); never sent to reasoning models.
        reasoning_effort: reasoning models only (``"low"``, ``"medium"``, ``"high"``).
        structured_outputs: ask with a JSON schema where the server supports it.
        cache_dir: persistent response cache directory (None: no cache).
        replay_only: answer from the cache only; a miss raises :class:`CacheMissError`.
        repeat: repeat index, part of the cache key (a repeat is a fresh sample).
        image_detail: the ``detail`` of image parts (``"high"``, ...; None: not sent).
        extra_body: extra JSON fields for the server (e.g. vLLM's ``top_k``).
    """

    def __init__(
        self,
        *,
        model: str = DEFAULT_MODEL,
        base_url: str | None = None,
        api_key: str | None = None,
        timeout_s: float = DEFAULT_TIMEOUT_S,
        max_attempts: int = DEFAULT_MAX_ATTEMPTS,
        backoff_base_s: float = BACKOFF_BASE_S,
        profile: str | ModelProfile | None = None,
        reasoning_model: bool | None = None,
        max_completion_tokens: int | None = None,
        temperature: float | None = None,
        reasoning_effort: str | None = None,
        structured_outputs: bool = True,
        cache_dir: str | os.PathLike | None = None,
        replay_only: bool = False,
        repeat: int = 0,
        image_detail: str | None = None,
        extra_body: dict[str, Any] | None = None,
    ) -> None:
        if not model or not str(model).strip():
            raise ConfigError("a VLM model name is needed, e.g. --vlm-model o4-mini")
        if timeout_s <= 0:
            raise ConfigError(f"timeout_s must be positive, got {timeout_s}")
        if max_attempts < 1:
            raise ConfigError(f"max_attempts must be at least 1, got {max_attempts}")
        if replay_only and cache_dir is None:
            raise ConfigError("replay-only mode needs a response cache directory (cache_dir)")
        self.model = str(model).strip()
        self.base_url = base_url or os.environ.get("OPENAI_BASE_URL") or None
        if self.base_url is not None:
            from urllib.parse import urlparse

            url = urlparse(self.base_url)
            if url.scheme not in ("http", "https") or not url.netloc:
                raise ConfigError(
                    "the VLM address must be an http:// or https:// URL such as "
                    f"http://localhost:8000/v1, got {self.base_url!r}"
                )
        self._api_key = api_key
        self.timeout_s = float(timeout_s)
        self.max_attempts = int(max_attempts)
        self.backoff_base_s = float(backoff_base_s)
        self.profile = resolve_profile(profile, self.model)
        self.reasoning_model = (
            (self.profile.reasoning or is_reasoning_model(self.model))
            if reasoning_model is None
            else bool(reasoning_model)
        )
        self.token_parameter = (
            "max_completion_tokens" if self.reasoning_model else self.profile.token_parameter
        )
        self.max_completion_tokens = max_completion_tokens or (
            DEFAULT_MAX_COMPLETION_TOKENS if self.reasoning_model else DEFAULT_MAX_TOKENS
        )
        self.temperature = DEFAULT_CHAT_TEMPERATURE if temperature is None else float(temperature)
        self.reasoning_effort = reasoning_effort or self.profile.reasoning_effort
        if self.reasoning_effort is not None and self.reasoning_effort not in REASONING_EFFORTS:
            raise ConfigError(
                f"reasoning_effort must be one of {', '.join(REASONING_EFFORTS)}, "
                f"got {self.reasoning_effort!r}"
            )
        # the profile says whether its servers take json_schema at all (Molmo: no)
        self.structured_outputs = bool(structured_outputs) and self.profile.json_schema
        self.cache = ResponseCache(Path(cache_dir), replay_only) if cache_dir is not None else None
        self.replay_only = bool(replay_only)
        self.repeat = int(repeat)
        self.image_detail = image_detail
        self.extra_body = dict(extra_body or {})
        self._sdk: Any = None
        self._lock = threading.Lock()
        self._local = threading.local()  # per-thread deadline
        self._usage = {
            "calls": 0,
            "api_calls": 0,
            "cached_calls": 0,
            "retries": 0,
            "reasks": 0,
            "structured_fallbacks": 0,
            "usage_unreported": 0,
            "prompt_tokens": 0,
            "completion_tokens": 0,
            "seconds": 0.0,
        }

    # ------------------------------------------------------------------ public

    def usage(self) -> dict[str, Any]:
        """Running totals: calls (answered requests), api_calls, cached_calls, retries,
        reasks, structured_fallbacks, usage_unreported (calls whose server reported no
        tokens), prompt_tokens, completion_tokens (None when no call reported them),
        seconds."""
        with self._lock:
            out: dict[str, Any] = dict(self._usage)
        out["seconds"] = round(out["seconds"], 4)
        if out["calls"] and out["usage_unreported"] == out["calls"]:
            out["prompt_tokens"] = out["completion_tokens"] = None  # not reported by server
        return out

    @contextlib.contextmanager
    def deadline(self, seconds: float | None):
        """Within this block (this thread), requests stop once ``seconds`` have passed:
        time-outs are cut to what is left and a request past it raises
        :class:`VLMResponseError`. None: no deadline."""
        before = getattr(self._local, "deadline", None)
        if seconds is not None:
            if seconds <= 0:
                raise ConfigError(f"the deadline must be positive, got {seconds}")
            end = time.monotonic() + float(seconds)
            self._local.deadline = end if before is None else min(before, end)
        try:
            yield
        finally:
            self._local.deadline = before

    def _remaining(self) -> float | None:
        end = getattr(self._local, "deadline", None)
        return None if end is None else end - time.monotonic()

    def parameters(self) -> dict[str, Any]:
        """The sampling parameters that go into every request (and the cache key)."""
        p: dict[str, Any] = {self.token_parameter: self.max_completion_tokens}
        if not self.reasoning_model:
            p["temperature"] = self.temperature
        if self.reasoning_effort:
            p["reasoning_effort"] = self.reasoning_effort
        if self.extra_body:
            p["extra_body"] = self.extra_body
        return p

    def describe(self) -> dict[str, Any]:
        """JSON-safe facts about this client for a trace (no key)."""
        return {
            "model": self.model,
            "base_url": self.base_url,
            "profile": self.profile.name,
            "reasoning_model": self.reasoning_model,
            "parameters": self.parameters(),
            "structured_outputs": self.structured_outputs,
            "repeat": self.repeat,
            "cache_dir": str(self.cache.root) if self.cache else None,
            "replay_only": self.replay_only,
        }

    def complete(
        self,
        messages: list[dict[str, Any]],
        *,
        schema: dict[str, Any] | None = None,
        schema_name: str = "answer",
    ) -> Completion:
        """Answer one request (from the cache when it holds it).

        Raises :class:`CacheMissError` in replay-only mode on a miss and
        :class:`VLMResponseError` when the server keeps failing or rejects the request.
        """
        params = self.parameters()
        key_params = dict(params)
        if schema is not None and self.structured_outputs:
            key_params["json_schema"] = {"name": schema_name, "schema": schema}
        key = cache_key(self.model, messages, key_params, self.repeat)
        t0 = time.perf_counter()
        if self.cache is not None:
            hit = self.cache.require(key, what=f"{schema_name} request to {self.model}")
            if hit is not None:
                comp = Completion(
                    text=str(hit.get("text", "")),
                    usage={
                        k: (None if v is None else int(v)) for k, v in hit.get("usage", {}).items()
                    },
                    cached=True,
                    structured=bool(hit.get("structured", False)),
                    structured_fallback=hit.get("structured_fallback"),
                    finish_reason=hit.get("finish_reason"),
                    seconds=time.perf_counter() - t0,
                )
                self._count(comp)
                return comp
        elif self.replay_only:  # pragma: no cover - rejected in __init__
            raise CacheMissError("replay-only mode without a cache")
        comp = self._request(messages, params, schema, schema_name)
        comp.seconds = time.perf_counter() - t0
        if self.cache is not None:
            self.cache.put(
                key,
                {
                    "text": comp.text,
                    "usage": comp.usage,
                    "structured": comp.structured,
                    "structured_fallback": comp.structured_fallback,
                    "finish_reason": comp.finish_reason,
                },
                meta={"model": self.model, "schema": schema_name, "repeat": self.repeat},
            )
        self._count(comp)
        return comp

    def ask_json(
        self,
        messages: list[dict[str, Any]],
        parse: Callable[[str], T],
        *,
        schema: dict[str, Any] | None = None,
        schema_name: str = "answer",
        max_reasks: int = DEFAULT_MAX_REASKS,
        what: str = "answer",
    ) -> tuple[T, list[Completion]]:
        """Ask, parse with ``parse`` (which raises :class:`ParseError` for an unusable
        answer), and re-ask up to ``max_reasks`` times quoting the problem.

        Returns the parsed value and every completion it took. Raises
        :class:`VLMResponseError` naming the last problem when no answer was usable.
        """
        convo = list(messages)
        completions: list[Completion] = []
        problem = ""
        for attempt in range(max_reasks + 1):
            comp = self.complete(convo, schema=schema, schema_name=schema_name)
            completions.append(comp)
            try:
                if comp.finish_reason == "length" and not comp.text.strip():
                    raise ParseError(
                        "the answer was cut off before any text (finish_reason=length); "
                        "raise max_completion_tokens"
                    )
                return parse(comp.text), completions
            except ParseError as exc:
                problem = str(exc)
            if attempt < max_reasks:
                with self._lock:
                    self._usage["reasks"] += 1
                convo = convo + [
                    {"role": "assistant", "content": comp.text or "(empty)"},
                    {
                        "role": "user",
                        "content": f"That answer could not be used: {problem} "
                        "Reply again with only the corrected JSON object, in the same format.",
                    },
                ]
        raise VLMResponseError(
            f"{self.model} gave no usable {what} after {max_reasks + 1} tries; "
            f"last problem: {problem}"
        )

    # ------------------------------------------------------------------ HTTP

    def _client(self) -> Any:
        with self._lock:
            if self._sdk is None:
                from openai import OpenAI

                key = self._api_key or os.environ.get("OPENAI_API_KEY")
                if not key:
                    if self.base_url is None:
                        raise VLMResponseError(
                            "no API key for OpenAI: set OPENAI_API_KEY or pass an api key "
                            "(--api-key), or give --base-url for a local server"
                        )
                    key = "EMPTY"  # local servers (vLLM, Ollama) ignore it
                self._sdk = OpenAI(
                    base_url=self.base_url, api_key=key, timeout=self.timeout_s, max_retries=0
                )
            return self._sdk

    def _request(
        self,
        messages: list[dict[str, Any]],
        params: dict[str, Any],
        schema: dict[str, Any] | None,
        schema_name: str,
    ) -> Completion:
        import openai

        sdk = self._client()
        use_schema = schema is not None and self.structured_outputs
        fallback: str | None = None
        last: Exception | None = None
        attempts = 0
        while attempts < self.max_attempts:
            kwargs: dict[str, Any] = {"model": self.model, "messages": messages, **params}
            if use_schema:
                kwargs["response_format"] = {
                    "type": "json_schema",
                    "json_schema": {"name": schema_name, "schema": schema, "strict": True},
                }
            remaining = self._remaining()
            if remaining is not None:
                if remaining <= 0:
                    raise VLMResponseError(
                        f"the instruction's deadline passed before {self._where()} answered "
                        f"({attempts} attempts on this request); raise --deadline"
                    )
                kwargs["timeout"] = min(self.timeout_s, remaining)
            attempts += 1
            try:
                resp = sdk.chat.completions.create(**kwargs)
            except (openai.BadRequestError, openai.UnprocessableEntityError) as exc:
                text = _message(exc)
                if self._wants_max_completion_tokens(exc, params):
                    log.warning(
                        "%s wants max_completion_tokens, not max_tokens: switching (%s)",
                        self._where(),
                        text,
                    )
                    params = self._switch_to_max_completion_tokens(params)
                    attempts -= 1
                    continue
                if use_schema:
                    # this request only: the next one tries the schema again
                    fallback = f"{exc.status_code}: {text}"
                    log.warning(
                        "%s rejected the JSON schema of this %s request (%s); asking it "
                        "in plain text",
                        self._where(),
                        schema_name,
                        fallback,
                    )
                    use_schema = False
                    attempts -= 1
                    continue
                raise VLMResponseError(
                    f"{self._where()} rejected the request ({exc.status_code}): {text}"
                ) from exc
            except (openai.AuthenticationError, openai.PermissionDeniedError) as exc:
                raise VLMResponseError(
                    f"{self._where()} refused the API key ({exc.status_code}): {_message(exc)}; "
                    "check OPENAI_API_KEY / --api-key"
                ) from exc
            except openai.NotFoundError as exc:
                raise VLMResponseError(
                    f"{self._where()} has no model {self.model!r} or no chat-completions route "
                    f"(404): {_message(exc)}; check --vlm-model and --base-url (usually ends in /v1)"
                ) from exc
            except (openai.RateLimitError, openai.APIConnectionError) as exc:
                last = exc
            except openai.APIStatusError as exc:
                if exc.status_code < 500 and exc.status_code not in (408, 409):
                    raise VLMResponseError(
                        f"{self._where()} answered {exc.status_code}: {_message(exc)}"
                    ) from exc
                last = exc
            except ValueError as exc:  # a body that is not JSON (a proxy's error page): retry
                last = exc
            except openai.OpenAIError as exc:  # e.g. a response body that is not a completion
                raise VLMResponseError(
                    f"{self._where()} gave an unusable response: {type(exc).__name__}: "
                    f"{_message(exc)}"
                ) from exc
            else:
                comp = self._completion(resp, use_schema, attempts)
                comp.structured_fallback = fallback
                return comp
            if attempts < self.max_attempts:
                with self._lock:
                    self._usage["retries"] += 1
                delay = self._delay(attempts, last)
                remaining = self._remaining()
                if remaining is not None:
                    delay = max(0.0, min(delay, remaining))
                log.warning(
                    "retry %d/%d to %s in %.1f s after %s: %s",
                    attempts + 1,
                    self.max_attempts,
                    self._where(),
                    delay,
                    type(last).__name__,
                    _message(last),
                )
                _backoff_sleep(delay)
        raise VLMResponseError(
            f"{self._where()} failed {attempts} times; last error: {type(last).__name__}: "
            f"{_message(last)}{_hint(last)}"
        )

    def _wants_max_completion_tokens(self, exc: Exception, params: dict[str, Any]) -> bool:
        """The 400 OpenAI's reasoning models give to ``max_tokens`` (see the module docs)."""
        text = _message(exc)
        return "max_tokens" in params and "max_completion_tokens" in text

    def _switch_to_max_completion_tokens(self, params: dict[str, Any]) -> dict[str, Any]:
        with self._lock:
            self.token_parameter = "max_completion_tokens"
            self.reasoning_model = True
        out = {k: v for k, v in params.items() if k not in ("max_tokens", "temperature")}
        out["max_completion_tokens"] = params["max_tokens"]
        return out

    def _completion(self, resp: Any, structured: bool, attempts: int) -> Completion:
        try:
            choice = resp.choices[0]
        except (AttributeError, IndexError, TypeError) as exc:
            said = _served_error(resp)
            raise VLMResponseError(
                f"{self._where()} answered without choices"
                + (f"; it said: {said}" if said else " (is it an OpenAI-compatible server?)")
            ) from exc
        msg = choice.message
        text = msg.content or ""
        if not text and getattr(msg, "refusal", None):
            text = f"(refusal) {msg.refusal}"
        u = getattr(resp, "usage", None)
        usage: dict[str, int | None] = {
            "prompt_tokens": _count_or_none(getattr(u, "prompt_tokens", None)),
            "completion_tokens": _count_or_none(getattr(u, "completion_tokens", None)),
        }
        return Completion(
            text=text,
            usage=usage,
            cached=False,
            structured=structured,
            finish_reason=getattr(choice, "finish_reason", None),
            attempts=attempts,
        )

    def _delay(self, attempts: int, exc: Exception | None) -> float:
        delay = self.backoff_base_s * (2 ** (attempts - 1))
        response = getattr(exc, "response", None)
        headers = getattr(response, "headers", None)
        if headers is not None:
            try:
                retry_after = float(headers.get("retry-after", "nan"))
            except (TypeError, ValueError):
                retry_after = float("nan")
            if retry_after == retry_after and retry_after >= 0:  # not NaN
                delay = max(delay, retry_after)
        return min(delay, BACKOFF_MAX_S)

    def _where(self) -> str:
        return f"the server at {self.base_url}" if self.base_url else "OpenAI"

    def _count(self, comp: Completion) -> None:
        with self._lock:
            u = self._usage
            u["calls"] += 1
            u["cached_calls" if comp.cached else "api_calls"] += 1
            if comp.usage_reported:
                u["prompt_tokens"] += int(comp.usage.get("prompt_tokens") or 0)
                u["completion_tokens"] += int(comp.usage.get("completion_tokens") or 0)
            else:
                u["usage_unreported"] += 1
            if comp.structured_fallback:
                u["structured_fallbacks"] += 1
            u["seconds"] += comp.seconds


def _count_or_none(value: Any) -> int | None:
    if value is None or isinstance(value, bool):
        return None
    try:
        return int(value)
    except (TypeError, ValueError):
        return None


def _message(exc: BaseException | None) -> str:
    if exc is None:
        return "unknown error"
    body = getattr(exc, "body", None)
    if isinstance(body, dict):
        err = body.get("error", body)
        if isinstance(err, dict) and err.get("message"):
            return str(err["message"])
    text = str(exc)
    return text if len(text) <= 300 else text[:297] + "..."
