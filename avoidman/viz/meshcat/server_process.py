"""The meshcat server's own process: meshcat's bridge on 127.0.0.1, batched requests.

    python avoidman/viz/meshcat/server_process.py [--port 7000] [--zmq-port 6000] [--parent PID]

:func:`avoidman.viz.meshcat.server.start_server` runs this file by its path, so that the
server's process imports meshcat, tornado and pyzmq only, not avoidman (whose package imports
Pinocchio and the URDF tools, seconds on a cold start): this module imports nothing of
avoidman. It is meshcat's own ``ZMQWebSocketBridge`` with three changes: the web port is bound
on 127.0.0.1 only (meshcat's binds every interface), ports are searched upwards from the given
ones up to 65535, and one request may carry many commands (:data:`BATCH`, then type, path and
data frames for each, handled one by one as meshcat does, with one reply), so that a frame of
the viewer costs one request rather than one per node, and a browser that connects is sent the
scene's animations after every object, property and transform (meshcat sends each node's
animation with the node, so the recorded run, stored at the root, came first: the page applied
it to a scene that did not exist yet and drew nothing, the held view of a finished run was
empty). :data:`CLIENTS` asks how many browsers are connected. With ``--parent`` it stops when that process is gone. It prints
``zmq_url=...`` and ``web_url=...`` on two lines, then nothing more.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings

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


def valid_port(port) -> int | None:
    """``port`` as an int when it is a TCP port number 1..65535, else None."""
    try:
        value = int(port)
    except (TypeError, ValueError):
        return None
    return value if value == port and 1 <= value <= 65535 else None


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

        def send_scene(self, websocket):
            animations = []
            for node in zmqserver.walk(self.tree):
                if node.object is not None:
                    websocket.write_message(node.object, binary=True)
                for message in node.properties:
                    websocket.write_message(message, binary=True)
                if node.transform is not None:
                    websocket.write_message(node.transform, binary=True)
                if node.animation is not None:
                    animations.append(node.animation)
            for message in animations:  # last: they animate the nodes sent above
                websocket.write_message(message, binary=True)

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
    for option, value in (("--port", args.port), ("--zmq-port", args.zmq_port)):
        if valid_port(value) is None:
            print(
                f"error: {option}: must be a port number 1..65535, got {value!r}", file=sys.stderr
            )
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
