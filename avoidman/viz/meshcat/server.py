"""The local meshcat server: loopback only, next free port, batched requests; run with ``-m``.

    python -m avoidman.viz.meshcat.server [--port 7000] [--zmq-port 6000] [--parent PID]

It is meshcat's own ``ZMQWebSocketBridge`` with three changes: the web port is bound on
127.0.0.1 only (meshcat's binds every interface), ports are searched upwards from the given ones
up to 65535, and one request may carry many commands (:data:`BATCH`, then type, path and data
frames for each, handled one by one as meshcat does, with one reply), so that a frame of the
viewer costs one request rather than one per node. :data:`CLIENTS` asks how many browsers are
connected. With ``--parent`` it stops when that process is gone. It prints ``zmq_url=...`` and
``web_url=...`` on two lines, then nothing more.
"""

from __future__ import annotations

import argparse
import os
import re
import selectors
import subprocess
import sys
import tempfile
import time
import warnings

from ...errors import InputError, ViewerError

HOST = "127.0.0.1"
"""The server listens on the loopback interface only; use an SSH tunnel from elsewhere."""
DEFAULT_WEB_PORT = 7000
DEFAULT_ZMQ_PORT = 6000
BATCH = b"avoidman.batch"
"""First frame of a request carrying many meshcat commands."""
CLIENTS = b"avoidman.clients"
"""A request answered with the number of connected browsers (ASCII digits)."""
PORT_ATTEMPTS = 200
"""Ports tried upwards from the first one before giving up."""
NO_FREE_PORT = 3
"""Exit code of a server that found no free port."""


def check_port(port, name: str = "port") -> int:
    """A TCP port number 1..65535 as an int.

    Raises:
        InputError: not an integer in 1..65535 (0 would let the system pick one silently).
    """
    try:
        value = int(port)
    except (TypeError, ValueError):
        raise InputError(f"must be a port number 1..65535, got {port!r}", name=name) from None
    if value != port or not 1 <= value <= 65535:
        raise InputError(f"must be a port number 1..65535, got {port!r}", name=name)
    return value


def start_server(
    port: int | None = None, zmq_port: int | None = None, timeout: float = 60.0
) -> tuple[subprocess.Popen, str, str]:
    """Start ``python -m avoidman.viz.meshcat.server`` for this process and wait for its URLs.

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
    port = DEFAULT_WEB_PORT if port is None else check_port(port, "port")
    zmq_port = DEFAULT_ZMQ_PORT if zmq_port is None else check_port(zmq_port, "zmq_port")
    log = tempfile.TemporaryFile()
    command = [sys.executable, "-u", "-m", __name__, "--port", str(port)]
    command += ["--zmq-port", str(zmq_port), "--parent", str(os.getpid())]
    proc = subprocess.Popen(
        command,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=log,
        start_new_session=True,  # a Ctrl-C in the terminal goes to the run, not to the server
    )
    output = b""
    deadline = time.monotonic() + timeout
    with selectors.DefaultSelector() as selector:
        selector.register(proc.stdout, selectors.EVENT_READ)
        while output.count(b"\n") < 2:
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not selector.select(remaining):
                break
            chunk = os.read(proc.stdout.fileno(), 4096)
            if not chunk:
                break
            output += chunk
    urls = dict(re.findall(r"^(zmq_url|web_url)=(\S+)$", output.decode(errors="replace"), re.M))
    proc.stdout.close()
    if len(urls) < 2:
        stop_process(proc)
        log.seek(0)
        lines = log.read().decode(errors="replace").strip().splitlines()
        detail = [line for line in lines if line.startswith("error:")] or lines[-2:]
        raise ViewerError(
            "the meshcat server did not start"
            + (f" (exit code {proc.returncode})" if proc.returncode is not None else "")
            + (": " + " | ".join(detail) if detail else "")
        )
    return proc, urls["zmq_url"], urls["web_url"]


def stop_process(proc: subprocess.Popen | None) -> None:
    """Kill a server process (if still running) and reap it."""
    if proc is not None and proc.poll() is None:
        proc.kill()
        proc.wait(timeout=5)


# ------------------------------------------------------------------ the server's own process
class NoFreePort(Exception):
    """Every port from the first one up to 65535 (or :data:`PORT_ATTEMPTS` of them) is taken."""


def _bridge_class():
    with warnings.catch_warnings():  # meshcat's server module imports a deprecated pyzmq module
        warnings.simplefilter("ignore", DeprecationWarning)
        from meshcat.servers import zmqserver

    class Quiet:
        def send(self, *args, **kwargs):
            pass

    class LoopbackBridge(zmqserver.ZMQWebSocketBridge):
        """meshcat's bridge, bound to 127.0.0.1, taking batched requests."""

        def make_app(self):
            app = super().make_app()
            listen = app.listen
            first = zmqserver.DEFAULT_FILESERVER_PORT

            def loopback(port, **kwargs):
                if port > 65535 or port >= first + PORT_ATTEMPTS:
                    raise NoFreePort(f"no free web port from {first} up")
                return listen(port, address=HOST, **kwargs)

            app.listen = loopback
            return app

        def setup_zmq(self, url):
            port = int(url.rsplit(":", 1)[1])
            first = zmqserver.DEFAULT_ZMQ_PORT
            if port > 65535 or port >= first + PORT_ATTEMPTS:
                raise NoFreePort(f"no free ZeroMQ port from {first} up")
            return super().setup_zmq(url)

        def handle_zmq(self, frames):
            if frames[0] == CLIENTS:
                self.zmq_socket.send(str(len(self.websocket_pool)).encode())
                return
            if frames[0] != BATCH:
                return super().handle_zmq(frames)
            socket, self.zmq_socket = self.zmq_socket, Quiet()
            try:
                for k in range(1, len(frames) - 2, 3):
                    if frames[k].decode("utf-8") in zmqserver.MESHCAT_COMMANDS:
                        super().handle_zmq(frames[k : k + 3])
            finally:
                self.zmq_socket = socket
            socket.send(b"ok")

    return zmqserver, LoopbackBridge


def main(argv: list[str] | None = None) -> int:
    """Run the server until its parent (``--parent``) is gone or it is killed."""
    parser = argparse.ArgumentParser(
        prog="python -m avoidman.viz.meshcat.server", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--port", type=int, default=DEFAULT_WEB_PORT, help="first web port")
    parser.add_argument("--zmq-port", type=int, default=DEFAULT_ZMQ_PORT, help="first ZMQ port")
    parser.add_argument("--parent", type=int, default=None, help="stop when this pid is gone")
    args = parser.parse_args(argv)
    try:
        check_port(args.port, "--port")
        check_port(args.zmq_port, "--zmq-port")
    except InputError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    import tornado.ioloop

    zmqserver, bridge_class = _bridge_class()
    zmqserver.DEFAULT_FILESERVER_PORT = args.port
    zmqserver.DEFAULT_ZMQ_PORT = args.zmq_port
    try:
        bridge = bridge_class(host=HOST)
    except NoFreePort as error:
        print(f"error: {error}", file=sys.stderr)
        return NO_FREE_PORT
    sys.stdout.write(f"zmq_url={bridge.zmq_url}\nweb_url={bridge.web_url}\n")
    sys.stdout.flush()
    sys.stdout = open(os.devnull, "w")  # meshcat prints on its own; nobody reads it any more

    if args.parent is not None:

        def watch_parent() -> None:
            if os.getppid() != args.parent:
                bridge.ioloop.stop()

        tornado.ioloop.PeriodicCallback(watch_parent, 1000).start()
    bridge.run()
    return 0


if __name__ == "__main__":
    sys.exit(main())
