"""The local meshcat server: loopback only, next free port, batched requests; run with ``-m``.

    python -m avoidman.viz.meshcat.server [--port 7000] [--zmq-port 6000] [--parent PID]

The server itself is :mod:`~avoidman.viz.meshcat.server_process` (meshcat's bridge bound to
127.0.0.1, ports searched upwards, batched requests, :data:`BATCH` and :data:`CLIENTS`); this
module starts it for a process and waits for its URLs. :func:`start_server` runs it by file
path, so that its process imports meshcat and not avoidman; :func:`prestart` starts it at once,
without waiting, for a command line that prints the URL before its heavy work.
"""

from __future__ import annotations

import atexit
import os
import re
import selectors
import subprocess
import sys
import tempfile
import time

from ...errors import InputError, ViewerError
from . import server_process
from .server_process import (  # noqa: F401  (re-exported: the protocol's constants)
    BATCH,
    CLIENTS,
    DEFAULT_WEB_PORT,
    DEFAULT_ZMQ_PORT,
    HOST,
    NO_FREE_PORT,
    PORT_ATTEMPTS,
    NoFreePort,
    main,
)

#: Runs the server module by its path (``sys.argv[1]``) with the arguments after it.
_RUN_BY_PATH = (
    "import runpy, sys; sys.argv = sys.argv[1:]; runpy.run_path(sys.argv[0], {}, '__main__')"
)

#: Servers started by :func:`prestart`, by their (web, ZeroMQ) first ports, not yet adopted.
_prestarted: dict[tuple[int, int], _Started] = {}


def check_port(port, name: str = "port") -> int:
    """A TCP port number 1..65535 as an int.

    Raises:
        InputError: not an integer in 1..65535 (0 would let the system pick one silently).
    """
    value = server_process.valid_port(port)
    if value is None:
        raise InputError(f"must be a port number 1..65535, got {port!r}", name=name)
    return value


def _ports(port: int | None, zmq_port: int | None) -> tuple[int, int]:
    return (
        DEFAULT_WEB_PORT if port is None else check_port(port, "port"),
        DEFAULT_ZMQ_PORT if zmq_port is None else check_port(zmq_port, "zmq_port"),
    )


class _Started:
    """A server process of ours and, once read, the URLs it reported (or why it did not)."""

    def __init__(self, port: int, zmq_port: int) -> None:
        self.log = tempfile.TemporaryFile()
        command = [sys.executable, "-u", "-c", _RUN_BY_PATH, server_process.__file__]
        command += ["--port", str(port), "--zmq-port", str(zmq_port)]
        self.proc = subprocess.Popen(
            [*command, "--parent", str(os.getpid())],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=self.log,
            start_new_session=True,  # a Ctrl-C in the terminal goes to the run, not to the server
        )
        self.urls: dict[str, str] | None = None
        self.error: str | None = None

    def wait(self, timeout: float) -> dict[str, str]:
        """The ``zmq_url`` and ``web_url`` the server reports (read once).

        Raises:
            ViewerError: the server exited (no free port, say) or did not report them in time.
        """
        if self.urls is None and self.error is None:
            self._read(timeout)
        if self.error is not None:
            raise ViewerError(self.error)
        return self.urls

    def _read(self, timeout: float) -> None:
        output = b""
        deadline = time.monotonic() + timeout
        with selectors.DefaultSelector() as selector:
            selector.register(self.proc.stdout, selectors.EVENT_READ)
            while output.count(b"\n") < 2:
                remaining = deadline - time.monotonic()
                if remaining <= 0 or not selector.select(remaining):
                    break
                chunk = os.read(self.proc.stdout.fileno(), 4096)
                if not chunk:
                    break
                output += chunk
        text = output.decode(errors="replace")
        urls = dict(re.findall(r"^(zmq_url|web_url)=(\S+)$", text, re.M))
        self.proc.stdout.close()
        if len(urls) == 2:
            self.urls = urls
            return
        stop_process(self.proc)
        self.log.seek(0)
        lines = self.log.read().decode(errors="replace").strip().splitlines()
        detail = [line for line in lines if line.startswith("error:")] or lines[-2:]
        code = self.proc.returncode
        self.error = (
            "the meshcat server did not start"
            + (f" (exit code {code})" if code is not None else "")
            + (": " + " | ".join(detail) if detail else "")
        )


def prestart(port: int | None = None, zmq_port: int | None = None) -> None:
    """Start a server process now and return at once; the next :func:`start_server` with the
    same ports adopts it (a process never adopted is stopped at exit).

    Raises:
        InputError: a port outside 1..65535.
    """
    key = _ports(port, zmq_port)
    if key not in _prestarted:
        _prestarted[key] = _Started(*key)


def prestarted_url(
    port: int | None = None, zmq_port: int | None = None, timeout: float = 60.0
) -> str | None:
    """The browser URL of the server :func:`prestart` started for these ports, once it is up
    (None: none was started, or it failed, which its :func:`start_server` raises).

    Raises:
        InputError: a port outside 1..65535.
    """
    started = _prestarted.get(_ports(port, zmq_port))
    try:
        return None if started is None else started.wait(timeout)["web_url"]
    except ViewerError:
        return None


@atexit.register
def _stop_prestarted() -> None:
    while _prestarted:
        stop_process(_prestarted.popitem()[1].proc)


def start_server(
    port: int | None = None, zmq_port: int | None = None, timeout: float = 60.0
) -> tuple[subprocess.Popen, str, str]:
    """Start the server module for this process (or adopt one of :func:`prestart`) and wait
    for its URLs.

    Args:
        port: first web port to try (default 7000); a port in use moves to the next free one.
        zmq_port: first ZeroMQ port to try (default 6000), likewise.
        timeout: seconds to wait for the server to report its URLs.

    Returns:
        ``(process, zmq_url, web_url)``.

    Raises:
        InputError: a port outside 1..65535.
        ViewerError: the server exited (no free port, say) or did not report its URLs in time.
    """
    key = _ports(port, zmq_port)
    started = _prestarted.pop(key, None) or _Started(*key)
    urls = started.wait(timeout)
    return started.proc, urls["zmq_url"], urls["web_url"]


def stop_process(proc: subprocess.Popen | None) -> None:
    """Kill a server process (if still running) and reap it."""
    if proc is not None and proc.poll() is None:
        proc.kill()
        proc.wait(timeout=5)


if __name__ == "__main__":
    sys.exit(main())
