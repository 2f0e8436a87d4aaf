"""An in-process HTTP server that speaks the OpenAI chat-completions protocol, for tests.

``FakeOpenAI`` binds 127.0.0.1 on a random port in a daemon thread. Each request
to ``POST /v1/chat/completions`` is answered by the next scripted reply, or, when
the script is empty, by ``responder(request_json) -> reply``. A reply is:

- a ``str``: a 200 completion whose content is that text;
- ``Reply(status=429)`` / ``Reply(status=500)``: an error with an OpenAI error body;
- ``Reply(hang=seconds)``: sleep before answering (to test client time-outs);
- ``Reply(content=..., finish_reason=..., usage=...)``: a 200 completion in full;
- ``Reply(raw="...")``: that body as is (a broken server).

``reject_response_format=True`` makes the server answer 400 to any request that
carries ``response_format`` (servers without structured outputs). Every request
body is kept in ``server.requests``. Issue 5's suite test reuses this module.

Usage::

    with FakeOpenAI(["{...}"]) as server:
        client = VLMClient(model="test-model", base_url=server.base_url, api_key="k")
"""

from __future__ import annotations

import json
import threading
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any


@dataclass
class Reply:
    content: str | None = None
    status: int = 200
    hang: float = 0.0
    finish_reason: str = "stop"
    usage: dict[str, int] = field(
        default_factory=lambda: {"prompt_tokens": 11, "completion_tokens": 7, "total_tokens": 18}
    )
    headers: dict[str, str] = field(default_factory=dict)
    raw: str | None = None  # send this body as is (a broken server)


ReplyLike = str | Reply


class FakeOpenAI:
    """A scripted chat-completions server (see the module docstring)."""

    def __init__(
        self,
        script: Iterable[ReplyLike] = (),
        responder: Callable[[dict[str, Any]], ReplyLike] | None = None,
        reject_response_format: bool = False,
    ) -> None:
        self.script: deque[ReplyLike] = deque(script)
        self.responder = responder
        self.reject_response_format = reject_response_format
        self.requests: list[dict[str, Any]] = []
        self._lock = threading.Lock()
        self._release = threading.Event()
        self._server = ThreadingHTTPServer(("127.0.0.1", 0), self._handler())
        self._server.daemon_threads = True
        self._thread = threading.Thread(
            target=self._server.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True
        )

    @property
    def base_url(self) -> str:
        host, port = self._server.server_address[:2]
        return f"http://{host}:{port}/v1"

    def __enter__(self) -> FakeOpenAI:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._release.set()  # wake hung handlers
        self._server.shutdown()
        self._server.server_close()

    def add(self, *replies: ReplyLike) -> None:
        with self._lock:
            self.script.extend(replies)

    # ------------------------------------------------------------------ serving

    def _next(self, body: dict[str, Any]) -> Reply:
        with self._lock:
            self.requests.append(body)
            if self.reject_response_format and "response_format" in body:
                return Reply(status=400, content="response_format is not supported")
            if self.script:
                r = self.script.popleft()
            elif self.responder is not None:
                r = self.responder(body)
            else:
                return Reply(status=500, content="fake server: script exhausted")
        return Reply(content=r) if isinstance(r, str) else r

    def _handler(self) -> type[BaseHTTPRequestHandler]:
        fake = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"

            def log_message(self, *args: Any) -> None:  # keep test output quiet
                pass

            def do_POST(self) -> None:  # noqa: N802 - http.server's naming
                length = int(self.headers.get("Content-Length", "0"))
                raw = self.rfile.read(length) if length else b"{}"
                try:
                    body = json.loads(raw)
                except json.JSONDecodeError:
                    body = {"_raw": raw.decode("utf-8", "replace")}
                if not self.path.rstrip("/").endswith("/chat/completions"):
                    self._send(404, {"error": {"message": f"no route {self.path}"}})
                    return
                reply = fake._next(body)
                if reply.hang > 0:
                    fake._release.wait(reply.hang)
                if reply.raw is not None:
                    self._send_raw(reply.status, reply.raw.encode("utf-8"))
                    return
                if reply.status != 200:
                    err = {"message": reply.content or f"error {reply.status}", "type": "test"}
                    self._send(reply.status, {"error": err}, reply.headers)
                    return
                self._send(
                    200,
                    {
                        "id": f"chatcmpl-{len(fake.requests)}",
                        "object": "chat.completion",
                        "created": 0,
                        "model": body.get("model", "test-model"),
                        "choices": [
                            {
                                "index": 0,
                                "message": {"role": "assistant", "content": reply.content},
                                "finish_reason": reply.finish_reason,
                            }
                        ],
                        "usage": reply.usage,
                    },
                    reply.headers,
                )

            def _send_raw(self, status: int, data: bytes) -> None:
                try:
                    self.send_response(status)
                    self.send_header("Content-Type", "application/json")
                    self.send_header("Content-Length", str(len(data)))
                    self.end_headers()
                    self.wfile.write(data)
                except (BrokenPipeError, ConnectionResetError):
                    pass

            def _send(self, status: int, payload: dict, headers: dict | None = None) -> None:
                data = json.dumps(payload).encode("utf-8")
                try:
                    self.send_response(status)
                    self.send_header("Content-Type", "application/json")
                    self.send_header("Content-Length", str(len(data)))
                    for k, v in (headers or {}).items():
                        self.send_header(k, v)
                    self.end_headers()
                    self.wfile.write(data)
                except (BrokenPipeError, ConnectionResetError):
                    pass  # the client timed out and left

        return Handler


def text_of(request: dict[str, Any]) -> str:
    """All text parts of a request's messages, joined (to route on the prompt)."""
    parts = []
    for m in request.get("messages", []):
        c = m.get("content")
        if isinstance(c, str):
            parts.append(c)
        elif isinstance(c, list):
            parts.extend(p.get("text", "") for p in c if p.get("type") == "text")
    return "\n".join(parts)


def images_of(request: dict[str, Any]) -> list[str]:
    """The image URLs (data URLs) in a request's messages."""
    out = []
    for m in request.get("messages", []):
        c = m.get("content")
        if isinstance(c, list):
            out.extend(p["image_url"]["url"] for p in c if p.get("type") == "image_url")
    return out


def c2fspace_responder(request: dict[str, Any]) -> str:
    """A plausible answer to any c2fspace prompt, routed by the prompt's wording.

    Analysis: single-hop, no distance. Proposal: one ellipse at the image centre
    (a quarter of the width by a sixth of the height). Validators: pass. Points:
    three points around the centre. Suite tests (issue 5) use it to answer every
    VLM row without a model.
    """
    import re

    text = text_of(request)
    size = re.search(r"(\d+) pixels wide and (\d+) pixels high", text)
    w, h = (int(size.group(1)), int(size.group(2))) if size else (640, 480)
    cx, cy = w / 2, h / 2
    if "analyse the spatial instruction" in text:
        return json.dumps(
            {
                "reasoning": "fake",
                "multi_hop": False,
                "needs_distance": False,
                "object_phrases": [],
                "segments": [],
            }
        )
    if '"judgment"' in text:
        return json.dumps({"reasoning": "fake: looks right", "judgment": "pass"})
    if '"points"' in text:
        pts = [[cx, cy], [cx + w / 20, cy], [cx, cy + h / 20]]
        return json.dumps({"reasoning": "fake", "points": pts})
    return json.dumps(
        {
            "reasoning": "fake",
            "center_coordinates": [[cx, cy]],
            "semi_axes_lengths": [[w / 8, h / 12]],
            "angle": [0],
        }
    )


# --------------------------------------------------------------------------- model families
#
# Scripted "models" that answer the way each family's public documentation says its
# models answer, so that the VLM path can be checked against every profile without a
# model. A family model *looks at the picture it receives*: it decodes the data URL,
# applies the resize its server documents, finds the target (a pure-green mark drawn in
# the test scene) in the pixels it sees, and answers in its own frame and form:
#
# - "qwen": {"bbox_2d": [x1, y1, x2, y2], "label": ...} in pixels of the picture after
#   smart_resize (QwenLM/Qwen2.5-VL cookbooks/spatial_understanding.ipynb: the cookbook
#   maps boxes back with input_width/height = image_grid_thw * 14; factor 28, max_pixels
#   12845056 from qwen-vl-utils vision_process.py), in a ```json fence as the cookbook shows.
# - "gemini": [{"box_2d": [y_min, x_min, y_max, x_max], "label": ...}] normalised to 0-1000
#   (Vertex AI bounding-box-detection doc: "[y_min, x_min, y_max, x_max] ... normalized to
#   0-1000"; google-gemini/cookbook quickstarts/Spatial_understanding.ipynb).
# - "molmo": <points x1="" y1="" ... alt="">label</points> in percent of the picture,
#   one decimal (allenai/molmo olmo/data/data_formatter.py points_to_text).
# - "pixel": our JSON in original-image pixels, read off the grid's tick labels (OpenAI,
#   Llama 3.2 Vision, generic): given the target in original pixels directly.


def decode_picture(url: str):
    """A data URL -> uint8 (H, W, 3) RGB array."""
    import base64
    import io

    import numpy as np
    from PIL import Image

    data = base64.b64decode(url.split(",", 1)[1])
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))


def green_extent(picture) -> tuple[float, float, float, float]:
    """Pixel-centre extent ``(x0, y0, x1, y1)`` of the pure-green mark in ``picture``."""
    import numpy as np

    p = picture.astype(int)
    mask = (p[..., 1] > 150) & (p[..., 0] < 110) & (p[..., 2] < 110)
    ys, xs = np.nonzero(mask)
    if xs.size == 0:
        raise AssertionError("the family model sees no green mark in its picture")
    return float(xs.min()), float(ys.min()), float(xs.max()), float(ys.max())


def family_answer(family: str, picture, target: tuple[float, float, float, float]) -> str:
    """The proposal a perfect ``family`` model gives for ``picture`` (see above);
    ``target`` = (cx, cy, a, b) in original pixels, used by the "pixel" family only."""
    import math

    if family == "pixel":
        cx, cy, a, b = target
        return json.dumps(
            {
                "reasoning": "read off the tick labels",
                "center_coordinates": [[cx, cy]],
                "semi_axes_lengths": [[a, b]],
                "angle": [0],
            }
        )
    h, w = picture.shape[:2]
    x0, y0, x1, y1 = green_extent(picture)
    if family == "qwen":
        from c2fspace.reasoning.vlm.profiles import smart_resize

        rh, rw = smart_resize(h, w)  # what the server feeds the model
        fx, fy = rw / w, rh / h
        box = [
            round((x0 + 0.5) * fx - 0.5),
            round((y0 + 0.5) * fy - 0.5),
            round((x1 + 0.5) * fx - 0.5),
            round((y1 + 0.5) * fy - 0.5),
        ]
        item = json.dumps({"bbox_2d": box, "label": "target region"})
        return f"```json\n[\n\t{item}\n]\n```"
    if family == "gemini":

        def n(v: float, size: int) -> int:
            return round((v + 0.5) / size * 1000)

        box = [n(y0, h), n(x0, w), n(y1, h), n(x1, w)]
        return json.dumps([{"box_2d": box, "label": "target region"}])

    def k(v: float, size: int, scale: float = 1000.0) -> float:
        return (v + 0.5) / size * scale  # relative to the picture, pixel centres

    if family == "fractions":  # our JSON, but in fractions of the picture (a model's own frame)
        cx, cy = k((x0 + x1) / 2, w, 1.0), k((y0 + y1) / 2, h, 1.0)
        return json.dumps(
            {
                "reasoning": "in fractions of the picture",
                "center_coordinates": [[round(cx, 4), round(cy, 4)]],
                "semi_axes_lengths": [
                    [round((x1 - x0 + 1) / 2 / w, 4), round((y1 - y0 + 1) / 2 / h, 4)]
                ],
                "angle": [0],
            }
        )
    if family == "qwen3":  # Qwen3-VL: bbox_2d relative, 0-1000 (QwenLM/Qwen3-VL #1741)
        box = [round(k(x0, w)), round(k(y0, h)), round(k(x1, w)), round(k(y1, h))]
        item = json.dumps({"bbox_2d": box, "label": "target region"})
        return f"```json\n[\n\t{item}\n]\n```"
    if family == "qwen2":  # Qwen2-VL's box tokens, 0-1000 (QwenLM/Qwen3-VL #189, #663)
        a0, b0, a1, b1 = round(k(x0, w)), round(k(y0, h)), round(k(x1, w)), round(k(y1, h))
        return f"<|object_ref_start|>target region<|object_ref_end|><|box_start|>({a0},{b0}),({a1},{b1})<|box_end|>"
    if family == "internvl":  # InternVL's <box>[[..]]</box>, 0-1000 (OpenGVLab/InternVL #227)
        box = [round(k(x0, w)), round(k(y0, h)), round(k(x1, w)), round(k(y1, h))]
        return f"<ref>target region</ref><box>[{box}]</box>".replace("'", "")
    if family == "kimi":  # Kimi-VL: bbox_2d in 0-1 (MoonshotAI/Kimi-VL #56)
        box = [round(k(v, n, 1.0), 4) for v, n in ((x0, w), (y0, h), (x1, w), (y1, h))]
        return json.dumps([{"bbox_2d": box, "label": "target region"}])
    if family in ("glm", "minicpm", "doubao", "cogvlm"):  # 0-1000 integers, each its own form
        a0, b0, a1, b1 = (round(k(v, n)) for v, n in ((x0, w), (y0, h), (x1, w), (y1, h)))
        if family == "glm":  # zai-org/GLM-V skills/glmv-grounding/SKILL.md
            return f"The free area: <|begin_of_box|>[[{a0}, {b0}, {a1}, {b1}]]<|end_of_box|>"
        if family == "minicpm":  # OpenBMB/MiniCPM-V #772, #982
            return f"<ref>target region</ref><box>{a0} {b0} {a1} {b1}</box>"
        if family == "doubao":
            return f"<bbox>{a0} {b0} {a1} {b1}</bbox>"
        return f"The target region is at [[{a0:03d},{b0:03d},{a1:03d},{b1:03d}]]."  # CogVLM
    if family == "deepseek":  # DeepSeek-VL2: <|det|>, 0-999 (supervision from_deepseek_vl_2)
        box = [round(k(v, n, 999.0)) for v, n in ((x0, w), (y0, h), (x1, w), (y1, h))]
        return f"<|ref|>target region<|/ref|><|det|>[{box}]<|/det|>".replace("'", "")
    if family == "paligemma":  # y1, x1, y2, x2 in 1/1024 bins (supervision from_paligemma)
        locs = [round(k(v, n, 1024.0)) for v, n in ((y0, h), (x0, w), (y1, h), (x1, w))]
        return "".join(f"<loc{v:04d}>" for v in locs) + " target region"
    if family == "florence":  # Florence-2: <loc_x1><loc_y1>.. in 1/1000 bins
        locs = [round(k(v, n)) for v, n in ((x0, w), (y0, h), (x1, w), (y1, h))]
        return "target region" + "".join(f"<loc_{v}>" for v in locs)
    if family == "llava":  # LLaVA: a box as fractions of the picture
        box = [round(k(v, n, 1.0), 3) for v, n in ((x0, w), (y0, h), (x1, w), (y1, h))]
        return f"The target region is {box}."
    if family == "molmo":
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        pts = [(x0, cy), (x1, cy), (cx, y0), (cx, y1)]
        attrs = " ".join(
            f'x{i + 1}="{100 * (x + 0.5) / w:.1f}" y{i + 1}="{100 * (y + 0.5) / h:.1f}"'
            for i, (x, y) in enumerate(pts)
        )
        assert not math.isnan(cx)
        return f'<points {attrs} alt="target region">target region</points>'
    raise ValueError(f"unknown family {family!r}")


def family_responder(family: str, target: tuple[float, float, float, float]):
    """A responder for :class:`FakeOpenAI`: analysis and validators as
    :func:`c2fspace_responder`, proposals and the check's mark in ``family``'s form."""

    def respond(request: dict[str, Any]) -> str:
        text = text_of(request)
        if "analyse the spatial instruction" in text or '"judgment"' in text:
            return c2fspace_responder(request)
        (url,) = images_of(request)
        return family_answer(family, decode_picture(url), target)

    return respond
