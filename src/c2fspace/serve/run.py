"""Running the app with uvicorn: in the foreground (``serve``) or in a thread (tests, load test).

The host defaults to 127.0.0.1; listening on another address is the caller's choice.
"""

from __future__ import annotations

import socket
import threading
import time
from typing import Any

from c2fspace.core.errors import C2FSpaceError, ConfigError
from c2fspace.core.optional import require_package
from c2fspace.serve.settings import ServeSettings

__all__ = ["run_server", "ServerThread", "free_port", "check_serve", "LOG_LEVELS"]


def run_server(
    settings: ServeSettings, grounder: Any | None = None, log_level: str = "info"
) -> None:
    """Serve until interrupted (blocking).

    Raises:
        ConfigError: ``log_level`` is none of :data:`LOG_LEVELS`, or nothing can listen on
            ``settings.host:settings.port`` (the port is taken, the address is not this
            machine's); said before the grounder loads."""
    uvicorn = require_package("uvicorn", extra="serve")
    from c2fspace.serve import create_app

    check_serve(settings.host, settings.port, log_level)
    app = create_app(settings, grounder)
    try:
        uvicorn.run(
            app, host=settings.host, port=settings.port, log_level=log_level, access_log=False
        )
    finally:
        app.state.service.close()


#: uvicorn's log levels
LOG_LEVELS = ("critical", "error", "warning", "info", "debug", "trace")


def check_serve(host: str, port: int, log_level: str = "info") -> None:
    """Raise :class:`ConfigError` when ``log_level`` is none of :data:`LOG_LEVELS` or a
    server could not listen on ``host:port`` now (the port taken, no such address)."""
    if log_level.lower() not in LOG_LEVELS:
        raise ConfigError(f"--log-level must be one of {', '.join(LOG_LEVELS)}, got {log_level!r}")
    if not 0 <= port <= 65535:
        raise ConfigError(f"--port must lie in 0..65535, got {port}")
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except (OSError, UnicodeError) as e:
        raise ConfigError(f"cannot listen on {host}:{port}: {host!r} is no address ({e})") from e
    family, kind, proto, _, addr = infos[0]
    with socket.socket(family, kind, proto) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(addr)
        except OSError as e:
            why = e.strerror or str(e)
            raise ConfigError(
                f"cannot listen on {host}:{port}: {why} (another server on that port? try --port)"
            ) from e


def free_port(host: str = "127.0.0.1") -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


class ServerThread:
    """A uvicorn server in a daemon thread on ``settings.host`` and a free port.

    ``with ServerThread(settings) as server: httpx.get(server.url + "/healthz")``
    """

    def __init__(
        self, settings: ServeSettings, grounder: Any | None = None, startup_s: float = 60.0
    ) -> None:
        uvicorn = require_package("uvicorn", extra="serve")
        from dataclasses import replace

        from c2fspace.serve import create_app

        if settings.port == 0:
            settings = replace(settings, port=free_port(settings.host))
        self.settings = settings
        self.app = create_app(settings, grounder)
        config = uvicorn.Config(
            self.app,
            host=settings.host,
            port=settings.port,
            log_level="warning",
            access_log=False,
            lifespan="off",
        )
        self._server = uvicorn.Server(config)
        self._thread = threading.Thread(target=self._server.run, daemon=True)
        self._startup_s = startup_s

    @property
    def url(self) -> str:
        return f"http://{self.settings.host}:{self.settings.port}"

    def __enter__(self) -> ServerThread:
        self._thread.start()
        deadline = time.monotonic() + self._startup_s
        while not self._server.started:
            if not self._thread.is_alive() or time.monotonic() > deadline:
                raise C2FSpaceError(f"the server did not start on {self.url}")
            time.sleep(0.02)
        return self

    def __exit__(self, *exc: object) -> None:
        self._server.should_exit = True
        self._thread.join(timeout=10)
        self.app.state.service.close()
