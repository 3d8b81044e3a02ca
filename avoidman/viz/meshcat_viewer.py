"""Live meshcat view of a robot, its avoidance ellipsoids, its scene and its path."""

from __future__ import annotations

import atexit
import base64
import functools
import math
import os
import re
import selectors
import shutil
import struct
import subprocess
import sys
import tempfile
import threading
import time
import warnings
import weakref
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import umsgpack
import zmq

with warnings.catch_warnings():  # meshcat's server module imports a deprecated pyzmq module
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat
    import meshcat.geometry as g
    from meshcat.animation import Animation, AnimationClip, AnimationTrack
    from meshcat.commands import Delete, SetAnimation, SetProperty, SetTransform
    from meshcat.path import Path as MeshcatPath
    from meshcat.visualizer import ViewerWindow

from .. import nullspace as ns
from ..analysis import AvoidanceAnalysis, analyze
from . import meshcat_shapes as shapes

# ------------------------------------------------------------------------------------ legend
COLOR_COMPLETE = 0x2CA02C
"""Green: a complete avoidance ellipsoid (rank m, every avoidance velocity is realizable)."""
COLOR_PARTIAL = 0xD62AD6
"""Magenta: a partial ellipsoid (0 < rank < m: a disc or a segment; only its span is realizable)."""
COLOR_MANIPULABILITY = 0x17BECF
"""Cyan, translucent: the classical manipulability ellipsoid of J_i at the same tip."""
COLOR_OBJECT = 0x8C564B
"""Brown: working objects; their potential shells in the same colour, translucent."""
COLOR_PATH = 0x333333
"""Dark grey line: the desired end-effector path."""
COLOR_WINDOW = 0xE41A1C
"""Red tube: the part of the path inside the camera window."""
COLOR_GHOST = 0x7F7F7F
"""Translucent grey: ghost arms (the GA's future optimal shapes)."""

LEGEND = {
    "complete avoidance ellipsoid (rank m)": COLOR_COMPLETE,
    "partial avoidance ellipsoid (0 < rank < m: disc or segment)": COLOR_PARTIAL,
    "manipulability ellipsoid of J_i (optional)": COLOR_MANIPULABILITY,
    "working object and its potential shells": COLOR_OBJECT,
    "desired end-effector path": COLOR_PATH,
    "path inside the camera window": COLOR_WINDOW,
    "ghost arms: future optimal shapes": COLOR_GHOST,
}
"""What each colour means (the README legend)."""

HOST = "127.0.0.1"
"""The meshcat server listens on the loopback interface only; use an SSH tunnel from elsewhere."""
DEFAULT_WEB_PORT = 7000
DEFAULT_ZMQ_PORT = 6000
THICKNESS_FRACTION = 0.006
"""Semi-axis drawn for a missing ellipsoid axis, as a fraction of the arm's reach."""
WINDOW_SEGMENTS = 32
"""The camera-window tube is drawn as this many cylinders (a fixed pool, animated cheaply)."""

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


class ViewerWarning(UserWarning):
    """The meshcat viewer could not start or lost its server; it goes on headless."""


# -------------------------------------------------------------------------------- the server
# Run in a fresh interpreter (``python -c``) so that it imports meshcat only, not avoidman.
# meshcat's own server binds its web port on every interface (tornado's default); this one
# forces 127.0.0.1, searches free ports upwards from the given ones and stops when its parent
# process is gone. It also takes many commands in one request (``BATCH``, then type, path and
# data frames for each), handled one by one as meshcat does, with one reply: a frame of a
# viewer of ours costs the server one request, not one per node.
BATCH = b"avoidman.batch"
_SERVER_SCRIPT = r"""
import os, sys
import tornado.ioloop
from meshcat.servers import zmqserver

HOST = sys.argv[1]
web_port, zmq_port, parent = (int(a) for a in sys.argv[2:5])
BATCH = sys.argv[5].encode()


class Quiet:
    def send(self, *args, **kwargs):
        pass


class LoopbackBridge(zmqserver.ZMQWebSocketBridge):
    def make_app(self):
        app = super().make_app()
        listen = app.listen
        app.listen = lambda port, **kwargs: listen(port, address=HOST, **kwargs)
        return app

    def handle_zmq(self, frames):
        # BATCH, then (type, path, data) triples: meshcat's own handling of each, one reply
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


zmqserver.DEFAULT_FILESERVER_PORT = web_port
zmqserver.DEFAULT_ZMQ_PORT = zmq_port
bridge = LoopbackBridge(host=HOST)
sys.stdout.write(f"zmq_url={bridge.zmq_url}\nweb_url={bridge.web_url}\n")
sys.stdout.flush()
sys.stdout = open(os.devnull, "w")


def watch_parent():
    if os.getppid() != parent:
        bridge.ioloop.stop()


tornado.ioloop.PeriodicCallback(watch_parent, 1000).start()
bridge.run()
"""


def start_server(
    port: int | None = None, zmq_port: int | None = None, timeout: float = 30.0
) -> tuple[subprocess.Popen, str, str]:
    """Start a meshcat server on 127.0.0.1 in a subprocess.

    Args:
        port: first web port to try (default 7000); a port in use moves to the next free one.
        zmq_port: first ZeroMQ port to try (default 6000), likewise.
        timeout: seconds to wait for the server to report its URLs.

    Returns:
        ``(process, zmq_url, web_url)``.

    Raises:
        RuntimeError: the server exited or did not report its URLs in time.
    """
    log = tempfile.TemporaryFile()
    args = [
        sys.executable,
        "-u",
        "-c",
        _SERVER_SCRIPT,
        HOST,
        str(DEFAULT_WEB_PORT if port is None else int(port)),
        str(DEFAULT_ZMQ_PORT if zmq_port is None else int(zmq_port)),
        str(os.getpid()),
        BATCH.decode(),
    ]
    proc = subprocess.Popen(
        args,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=log,
        start_new_session=True,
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
    if len(urls) < 2:
        _stop_process(proc)
        log.seek(0)
        detail = log.read().decode(errors="replace").strip().splitlines()[-3:]
        raise RuntimeError(
            "the meshcat server did not start"
            + (f" (exit code {proc.returncode})" if proc.returncode is not None else "")
            + (": " + " | ".join(detail) if detail else "")
        )
    proc.stdout.close()
    return proc, urls["zmq_url"], urls["web_url"]


def _stop_process(proc: subprocess.Popen | None) -> None:
    if proc is not None and proc.poll() is None:
        proc.kill()
        proc.wait(timeout=5)


# ---------------------------------------------------------------------------- the connection
class _Connection(ViewerWindow):
    """Where meshcat commands go: a local copy of the scene tree and, while live, a server.

    The local tree mirrors what the server stores, so that a static HTML file can be made with
    or without a server (after a failure, or headless from the start); it is updated at once.
    The server is fed by a :class:`_Sender` thread, so that sending never blocks the caller. A
    failing server (a timeout or any ZeroMQ error) warns once and the connection goes on
    local-only; a failure found by the sender thread is reported (warned) by the next call from
    the viewer's own thread (:meth:`report`). ``batch``: the server takes batched requests (one
    started by :func:`start_server`).
    """

    def __init__(
        self,
        zmq_url: str | None,
        web_url: str | None,
        timeout: float,
        server_proc: subprocess.Popen | None = None,
        batch: bool = False,
    ) -> None:
        # ViewerWindow.__init__ would start a server and print; set its fields here instead.
        from meshcat.servers.tree import SceneTree

        self.server_proc = server_proc
        self.zmq_url = zmq_url
        self.web_url = web_url
        self.zmq_socket = None
        self.timeout = float(timeout)
        self.tree = SceneTree()
        self._nodes: dict[str, object] = {}
        self.live = False
        self.failure: str | None = None
        self.sent = 0
        self.sender: _Sender | None = None
        self.batch = batch
        self._state = threading.Lock()
        self._unreported = False
        self._serial = 0
        if zmq_url is None:
            return
        self.live = True
        if web_url is None:
            self.connect_zmq()
            try:
                self.web_url = self.request_web_url()
            except Exception as error:
                self.fail(f"no answer from the meshcat server at {zmq_url} ({error!r})")
                return
            finally:  # as meshcat does: a new socket after asking for the URL (the sender's)
                self._close_socket()
        self.sender = _Sender(self)

    def connect_zmq(self) -> None:
        self._close_socket()
        self.zmq_socket = self.context.socket(zmq.REQ)
        self.zmq_socket.setsockopt(zmq.LINGER, 0)
        self.zmq_socket.setsockopt(zmq.RCVTIMEO, int(self.timeout * 1000))
        self.zmq_socket.setsockopt(zmq.SNDTIMEO, int(self.timeout * 1000))
        self.zmq_socket.connect(self.zmq_url)

    def _close_socket(self) -> None:
        if self.zmq_socket is not None:
            self.zmq_socket.close(linger=0)
            self.zmq_socket = None

    # ----------------------------------------------------------------- failures
    def fail(self, reason: str, stacklevel: int = 4) -> None:
        """Go local-only for good, with one warning (from the calling thread)."""
        if self._lose(reason, unreported=False):
            _warn(reason, stacklevel + 1)
        else:
            self.report(stacklevel + 1)
        self._close_socket()
        if self.sender is not None:
            self.sender.stop(wait=False)

    def lost(self, reason: str) -> None:
        """Go local-only for good; the warning waits for :meth:`report` (sender thread)."""
        self._lose(reason, unreported=True)

    def _lose(self, reason: str, unreported: bool) -> bool:
        with self._state:
            first = self.live
            self.live = False
            if first:
                self.failure = reason
                self._unreported = unreported
            return first

    def report(self, stacklevel: int = 3) -> None:
        """Warn about a failure the sender thread found, once."""
        if self._unreported:
            with self._state:
                unreported, self._unreported = self._unreported, False
            if unreported:
                _warn(self.failure, stacklevel + 1)

    def check_server(self) -> bool:
        """Whether the connection is live; a server process of ours that exited fails it."""
        if self._unreported:
            self.report(4)
        if not self.live:
            return False
        proc = self.server_proc
        if proc is not None and proc.poll() is not None:
            self.fail(f"the meshcat server exited (code {proc.returncode})", stacklevel=5)
            return False
        return True

    # ----------------------------------------------------------------- commands
    def send(self, command, *, local: bool = True, live: bool = True) -> None:
        if isinstance(command, SetAnimation):  # long recordings: no lowered dictionaries
            data = {"type": "set_animation", "path": ""}
            packed = _pack_set_animation(command)
        else:
            data = command.lower()
            packed = umsgpack.packb(data)
        kind, path = data["type"], data["path"]
        if local:
            self._store(kind, path, packed)
        if live and self.check_server():
            if kind == "set_transform":
                key = (kind, path)
            elif kind == "set_property":
                key = (kind, path, data.get("property"))
            else:  # objects, deletions, animations: kept in order, never merged
                self._serial += 1
                key = self._serial
            self.sender.submit([(key, (kind.encode(), path.encode(), packed))])

    def send_transforms(self, paths: Sequence[str], matrices: np.ndarray) -> None:
        """Many ``set_transform`` commands at once: full paths and matrices (k, 4, 4)."""
        packed = _pack_transforms(paths, matrices)
        store = self._store
        for path, data in zip(paths, packed, strict=True):
            store("set_transform", path, data)
        if self.check_server():
            self.sender.submit(
                [
                    (("set_transform", path), (b"set_transform", path.encode(), data))
                    for path, data in zip(paths, packed, strict=True)
                ]
            )

    def flush(self, timeout: float | None = None) -> bool:
        """Wait until every command sent so far has reached the server (or it failed)."""
        if self.sender is not None and self.live:
            self.sender.flush(timeout)
        self.report(4)
        return self.live and (self.sender is None or self.sender.idle())

    def _store(self, kind: str, path: str, packed: bytes) -> None:
        """Apply a command to the local tree exactly as meshcat's server does."""
        from meshcat.servers.tree import SceneTree, find_node

        if kind == "delete":
            self._nodes.clear()
            entries = [p for p in path.split("/") if p]
            if entries:
                parent = find_node(self.tree, entries[:-1])
                parent.pop(entries[-1], None)
            else:
                self.tree = SceneTree()
            return
        node = self._nodes.get(path)
        if node is None:
            node = self._nodes[path] = find_node(self.tree, [p for p in path.split("/") if p])
        if kind == "set_transform":
            node.transform = packed
        elif kind == "set_object":
            node.object = packed
            node.properties = []
        elif kind == "set_property":
            node.properties.append(packed)
        elif kind == "set_animation":
            node.animation = packed

    def get_scene(self) -> str:
        """A self-contained HTML page of the scene, as meshcat's server makes it."""
        from meshcat.servers.tree import walk

        create_command = _fetch_command

        commands = []
        for node in walk(self.tree):
            if node.object is not None:
                commands.append(create_command(node.object))
            commands.extend(create_command(p) for p in node.properties)
            if node.transform is not None:
                commands.append(create_command(node.transform))
            if node.animation is not None:
                commands.append(create_command(node.animation))
        script = Path(meshcat.__file__).with_name("viewer").joinpath("dist", "main.min.js")
        script = script.read_text(encoding="utf-8")
        return _HTML_TEMPLATE.format(mainminjs=script, commands="".join(commands))

    def close(self, flush: bool = False) -> None:
        """Stop sending (after delivering what is pending, with ``flush``); local-only after."""
        if self.sender is not None:
            if flush and self.live:
                self.sender.flush(self.timeout)
            self.sender.stop()
        self.report(4)
        self._close_socket()
        self.live = False


def _warn(reason: str, stacklevel: int) -> None:
    warnings.warn(f"meshcat viewer: {reason}; going on headless", ViewerWarning, stacklevel)


class _Sender:
    """The thread that feeds the meshcat server, so that the viewer never waits for it.

    Commands wait in one ordered table keyed by what they set — a node's transform, one of its
    properties — so that a newer command replaces an older one still waiting: the thread always
    sends the latest state of every node, however far the simulation runs ahead. Commands that
    cannot be merged (objects, deletions, animations) keep their own keys and their order.

    The thread takes the whole table at once and sends it pipelined (up to :attr:`WINDOW`
    requests in flight on a DEALER socket, which meshcat's REP server answers in order), so a
    frame costs one network round trip rather than one per node; a server this module started
    takes many commands per request (``BATCH``), so a frame is one request. A reply missing for
    ``timeout`` seconds, a ZeroMQ error or an exited server process of ours loses the
    connection (:meth:`_Connection.lost`); the thread then ends and drops what is waiting.

    It is a daemon thread; :meth:`stop` ends it (the viewer's close, its finalizer and
    interpreter exit call it).
    """

    WINDOW = 64
    """Most requests in flight at once (ZeroMQ's default high-water mark is 1000)."""
    BATCH_COMMANDS = 512
    BATCH_BYTES = 4 << 20
    """Most commands and bytes in one request to a server of ours (which takes batches)."""
    SLICE = 0.05
    """Seconds between checks of the stop flag and the server process while waiting."""

    def __init__(self, conn: _Connection) -> None:
        self.conn = conn
        self._cond = threading.Condition()
        self._pending: dict = {}
        self._busy = False
        self._stopping = False
        self._abort = False
        self._done = False
        self.thread = threading.Thread(
            target=self._run, name="avoidman-meshcat-sender", daemon=True
        )
        self.thread.start()
        _SENDERS.add(self)

    def submit(self, items) -> None:
        """Queue ``(key, (kind, path, packed))`` items, replacing waiting ones with their key."""
        with self._cond:
            if self._done or self._stopping:
                return
            pending = self._pending
            for key, message in items:
                pending.pop(key, None)  # the newest goes last: after what it depends on
                pending[key] = message
            self._cond.notify()

    def idle(self) -> bool:
        with self._cond:
            return not self._pending and not self._busy

    def flush(self, timeout: float | None = None) -> bool:
        """Wait until nothing is waiting or being sent (or the thread ended); True if so."""
        deadline = None if timeout is None else time.monotonic() + timeout
        with self._cond:
            while (self._pending or self._busy) and not self._done:
                remaining = None if deadline is None else deadline - time.monotonic()
                if remaining is not None and remaining <= 0:
                    return False
                self._cond.wait(remaining)
            return not self._pending and not self._busy

    def stop(self, wait: bool = True, timeout: float = 2.0) -> None:
        """End the thread now (what is still waiting is dropped)."""
        with self._cond:
            self._stopping = self._abort = True
            self._pending.clear()
            self._cond.notify_all()
        if wait and self.thread.is_alive() and threading.current_thread() is not self.thread:
            self.thread.join(timeout)

    def _run(self) -> None:
        conn = self.conn
        socket = None
        try:
            socket = conn.context.socket(zmq.DEALER)
            socket.setsockopt(zmq.LINGER, 0)
            socket.setsockopt(zmq.SNDTIMEO, int(conn.timeout * 1000))
            socket.connect(conn.zmq_url)
            while True:
                with self._cond:
                    while not self._pending and not self._stopping:
                        self._cond.wait()
                    if self._stopping:
                        break
                    batch = list(self._pending.values())
                    self._pending = {}
                    self._busy = True
                ok = self._send(socket, batch)
                with self._cond:
                    self._busy = False
                    self._cond.notify_all()
                if not ok:
                    break
        except Exception as error:  # never let the thread die silently
            conn.lost(f"lost the meshcat server at {conn.zmq_url} ({error!r})")
        finally:
            if socket is not None:
                socket.close(linger=0)
            with self._cond:
                self._done = True
                self._busy = False
                self._pending.clear()
                self._cond.notify_all()
            _SENDERS.discard(self)

    def _requests(self, batch: list) -> list[tuple[list[bytes], int]]:
        """The requests for a batch of commands: (frames, number of commands) each."""
        if not self.conn.batch:
            return [([b"", kind, path, packed], 1) for kind, path, packed in batch]
        requests, frames, size = [], [b"", BATCH], 0
        for kind, path, packed in batch:
            if len(frames) > 2 and (
                len(frames) >= 2 + 3 * self.BATCH_COMMANDS or size + len(packed) > self.BATCH_BYTES
            ):
                requests.append((frames, (len(frames) - 2) // 3))
                frames, size = [b"", BATCH], 0
            frames += (kind, path, packed)
            size += len(packed)
        requests.append((frames, (len(frames) - 2) // 3))
        return requests

    def _send(self, socket, batch: list) -> bool:
        """Send a batch pipelined; False when the connection is lost or the thread stops."""
        conn = self.conn
        proc = conn.server_proc
        requests = self._requests(batch)
        total = len(requests)
        done = sent = 0
        while done < total:
            while sent < total and sent - done < self.WINDOW:
                try:
                    socket.send_multipart(requests[sent][0])
                except zmq.Again:
                    conn.lost(f"lost the meshcat server at {conn.zmq_url} (it takes no more)")
                    return False
                sent += 1
            try:  # replies to a pipelined batch mostly wait already
                socket.recv_multipart(zmq.NOBLOCK)
            except zmq.Again:
                deadline = time.monotonic() + conn.timeout
                while not socket.poll(int(self.SLICE * 1000), zmq.POLLIN):
                    if self._abort:
                        return False
                    if proc is not None and proc.poll() is not None:
                        conn.lost(f"the meshcat server exited (code {proc.returncode})")
                        return False
                    if time.monotonic() > deadline:
                        conn.lost(
                            f"lost the meshcat server at {conn.zmq_url} "
                            f"(no answer within {conn.timeout:g} s)"
                        )
                        return False
                socket.recv_multipart()
            conn.sent += requests[done][1]
            done += 1
        return True


_SENDERS: weakref.WeakSet[_Sender] = weakref.WeakSet()


@atexit.register
def _stop_senders() -> None:
    """No sender thread outlives the interpreter's own shutdown."""
    for sender in list(_SENDERS):
        sender.stop(timeout=1.0)


def _msgpack_str(text: str) -> bytes:
    """A string as msgpack packs it (the encoding ``umsgpack`` uses)."""
    data = text.encode("utf-8")
    size = len(data)
    if size < 32:
        return bytes([0xA0 | size]) + data
    if size < 1 << 8:
        return b"\xd9" + struct.pack(">B", size) + data
    if size < 1 << 16:
        return b"\xda" + struct.pack(">H", size) + data
    return b"\xdb" + struct.pack(">I", size) + data


_TRANSFORM_HEADERS: dict[str, bytes] = {}


def _transform_header(path: str) -> bytes:
    header = _TRANSFORM_HEADERS.get(path)
    if header is None:
        header = _TRANSFORM_HEADERS[path] = b"".join(
            [
                b"\x83",  # a map of 3: type, path, matrix (SetTransform.lower())
                _msgpack_str("type"),
                _msgpack_str("set_transform"),
                _msgpack_str("path"),
                _msgpack_str(path),
                _msgpack_str("matrix"),
                b"\xdc\x00\x10",  # an array of 16
            ]
        )
    return header


def _pack_transforms(paths: Sequence[str], matrices: np.ndarray) -> list[bytes]:
    """``umsgpack.packb(SetTransform(m, path).lower())`` for many matrices in one numpy pass."""
    matrices = np.asarray(matrices, dtype=float).reshape(-1, 4, 4)
    count = len(matrices)
    body = np.empty((count, 16, 9), dtype=np.uint8)
    body[:, :, 0] = 0xCB  # float 64, big-endian: the column-major matrix
    columns = np.ascontiguousarray(matrices.transpose(0, 2, 1).reshape(count, 16), dtype=">f8")
    body[:, :, 1:] = columns.view(np.uint8).reshape(count, 16, 8)
    raw = body.tobytes()
    size = 16 * 9
    return [
        _transform_header(path) + raw[k * size : (k + 1) * size] for k, path in enumerate(paths)
    ]


def _msgpack_header(size: int, fix: int, limit: int, codes: bytes) -> bytes:
    if size < limit:
        return bytes([fix | size])
    if size < 1 << 16:
        return codes[:1] + struct.pack(">H", size)
    return codes[1:] + struct.pack(">I", size)


def _msgpack_scalar(value) -> bytes:
    """A str, bool, int or float as ``umsgpack`` packs it."""
    if isinstance(value, str):
        return _msgpack_str(value)
    if isinstance(value, bool):
        return b"\xc3" if value else b"\xc2"
    if isinstance(value, int) and 0 <= value < 1 << 32:
        return _msgpack_uints(np.array([value]))[0]
    if isinstance(value, float):
        return struct.pack(">Bd", 0xCB, value)
    return umsgpack.packb(value)


def _msgpack_uints(values: np.ndarray) -> list[bytes]:
    """Non-negative integers below 2**32 as msgpack's shortest encodings."""
    out = []
    for v in values.tolist():
        if v < 128:
            out.append(bytes([v]))
        elif v < 1 << 8:
            out.append(b"\xcc" + struct.pack(">B", v))
        elif v < 1 << 16:
            out.append(b"\xcd" + struct.pack(">H", v))
        else:
            out.append(b"\xce" + struct.pack(">I", v))
    return out


_KEY_TIME = b"\x82" + _msgpack_str("time")
_KEY_VALUE = _msgpack_str("value")


def _pack_keys(frames: list, values: list) -> bytes | None:
    """The ``keys`` of an animation track, ``[{"time": f, "value": v}, ...]``, in numpy passes.

    Handles what recordings hold: frames as non-negative ints, values all bools or all equally
    long lists of floats. Anything else gives None (for ``umsgpack``).
    """
    count = len(frames)
    if count == 0:
        return b""
    f = np.asarray(frames)
    if f.dtype.kind not in "iu" or f.min() < 0 or f.max() >= 1 << 32 or np.any(f[1:] < f[:-1]):
        return None
    if all(type(v) is bool for v in values):
        tail = np.where(np.asarray(values, dtype=bool), 0xC3, 0xC2).astype(np.uint8)[:, None]
    elif all(type(v) is list for v in values):
        try:
            v = np.asarray(values)
        except ValueError:
            return None
        if v.dtype != np.float64 or v.ndim != 2 or v.shape[1] >= 16:
            return None
        d = v.shape[1]
        tail = np.empty((count, 1 + 9 * d), dtype=np.uint8)
        tail[:, 0] = 0x90 | d
        floats = tail[:, 1:].reshape(count, d, 9)
        floats[:, :, 0] = 0xCB
        floats[:, :, 1:] = np.ascontiguousarray(v, dtype=">f8").view(np.uint8).reshape(count, d, 8)
    else:
        return None
    # frames are sorted, so each integer width covers one run of keys
    widths = np.select([f < 128, f < 1 << 8, f < 1 << 16], [1, 2, 3], 5)
    time_key = np.frombuffer(_KEY_TIME, dtype=np.uint8)
    value_key = np.frombuffer(_KEY_VALUE, dtype=np.uint8)
    parts = []
    for width, code in ((1, None), (2, 0xCC), (3, 0xCD), (5, 0xCE)):
        pick = np.flatnonzero(widths == width)
        if not len(pick):
            continue
        k = len(pick)
        big = f[pick].astype(">u4").view(np.uint8).reshape(k, 4)
        number = big[:, 4 - width :] if code is None else big[:, 5 - width :]
        row = np.empty((k, len(time_key) + width + len(value_key) + tail.shape[1]), np.uint8)
        row[:, : len(time_key)] = time_key
        at = len(time_key)
        if code is not None:
            row[:, at] = code
            row[:, at + 1 : at + width] = number
        else:
            row[:, at] = number[:, 0]
        at += width
        row[:, at : at + len(value_key)] = value_key
        row[:, at + len(value_key) :] = tail[pick]
        parts.append((pick[0], row.tobytes()))
    parts.sort()
    return b"".join(part for _, part in parts)


def _pack_set_animation(command: SetAnimation) -> bytes:
    """``umsgpack.packb(command.lower())`` without building the lowered dictionaries.

    A long recording holds hundreds of thousands of keys; they are packed track by track with
    numpy (:func:`_pack_keys`), the same bytes ``umsgpack`` makes.
    """
    s = _msgpack_str
    out = [b"\x84", s("type"), s("set_animation"), s("animations")]
    clips = command.animation.clips
    out.append(_msgpack_header(len(clips), 0x90, 16, b"\xdc\xdd"))
    for path, clip in clips.items():
        out += [b"\x82", s("path"), s(path.lower()), s("clip"), b"\x83"]
        out += [s("fps"), _msgpack_scalar(clip.fps), s("name"), s(str(clip.name)), s("tracks")]
        out.append(_msgpack_header(len(clip.tracks), 0x90, 16, b"\xdc\xdd"))
        for track in clip.tracks.values():
            out += [b"\x83", s("name"), s("." + track.name), s("type"), s(str(track.jstype))]
            out += [s("keys"), _msgpack_header(len(track.frames), 0x90, 16, b"\xdc\xdd")]
            keys = _pack_keys(track.frames, track.values)
            if keys is None:
                keys = b"".join(
                    umsgpack.packb({"time": f, "value": v})
                    for f, v in zip(track.frames, track.values, strict=True)
                )
            out.append(keys)
    out += [s("options"), b"\x82", s("play"), _msgpack_scalar(command.play)]
    out += [s("repetitions"), _msgpack_scalar(command.repetitions), s("path"), s("")]
    return b"".join(out)


def _fetch_command(data: bytes) -> str:
    """One packed command as the script line meshcat's static HTML uses (its ``create_command``)."""
    encoded = base64.b64encode(data).decode("utf-8")
    return (
        f'\nfetch("data:application/octet-binary;base64,{encoded}")\n'
        "    .then(res => res.arrayBuffer())\n"
        "    .then(buffer => viewer.handle_command_bytearray(new Uint8Array(buffer)));\n"
    )


_HTML_TEMPLATE = """<!DOCTYPE html>
<html>
    <head> <meta charset=utf-8> <title>avoidman · MeshCat</title> </head>
    <body>
        <div id="meshcat-pane">
        </div>
        <script>
            {mainminjs}
        </script>
        <script>
            var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
            {commands}
        </script>
         <style>
            body {{margin: 0; }}
            #meshcat-pane {{
                width: 100vw;
                height: 100vh;
                overflow: hidden;
            }}
        </style>
        <script id="embedded-json"></script>
    </body>
</html>
"""


class _Collector:
    """Stands in for ``meshcat.Visualizer`` so that Pinocchio's placements can be collected."""

    def __init__(self) -> None:
        self.paths: list[str] = []
        self.matrices: list[np.ndarray] = []
        self._path = ""

    def __getitem__(self, path: str) -> _Collector:
        self._path = path
        return self

    def set_transform(self, matrix) -> None:
        self.paths.append(self._path)
        self.matrices.append(matrix)

    def set_property(self, key, value) -> None:  # pragma: no cover - unused by display()
        pass


# -------------------------------------------------------------------------------- the viewer
class Viewer:
    r"""A meshcat view of a robot with the avoidance ellipsoid at every link tip.

    At the tip :math:`p_i` of link i the ellipsoid of :math:`{}^1M_i` is the unit sphere
    mapped by

    .. math::

        T_i = \begin{bmatrix} U_i \operatorname{diag}(s\,\sigma_{i1}, \dots, s\,\sigma_{im})
              & p_i \\ 0 & 1 \end{bmatrix}

    (:math:`U_i` the left singular vectors, :math:`s` = ``ellipsoid_scale``; a missing axis is
    drawn with a small thickness), so that a rank-3 ellipsoid is solid, a rank-2-of-3 one a flat
    disc, a rank-1 one a thin segment and a rank-0 one hidden. Planar (``"xy"``) arms are drawn
    in z = 0, their ellipses as flat discs in that plane. Tasks with orientation rows show the
    ellipsoid of the position rows. Colours: :data:`COLOR_COMPLETE` for complete ellipsoids,
    :data:`COLOR_PARTIAL` for partial ones, :data:`COLOR_MANIPULABILITY` for the classical
    manipulability ellipsoids (``show_manipulability``); see :data:`LEGEND`.

    Each ellipsoid is one unit sphere created once; a frame only sends transforms (and a
    visibility change where the kind changes), computed for all nodes in a few numpy passes.
    :meth:`display` drops updates that come faster than ``max_rate`` per second (it never
    sleeps) and never waits for the server: a sender thread delivers the newest state of every
    node, newer frames replacing older ones still waiting (:meth:`flush` waits for it). It can
    record frames into a meshcat animation (:meth:`start_recording`) and never raises because of
    the viewer: a server that cannot start or stops answering warns once (:class:`ViewerWarning`)
    and the viewer goes on headless, still able to :meth:`export_html`.

    Args:
        robot: a loaded :class:`~avoidman.kinematics.Robot`.
        zmq_url: connect to this running meshcat server instead of starting one.
        open_browser: open the URL in the default web browser.
        port: first web port to try for a new server (default 7000, then upwards).
        ellipsoid_scale: drawn length per unit of singular value (metres per m/s per rad/s).
        show_ellipsoids: draw the avoidance ellipsoids.
        show_manipulability: also draw the manipulability ellipsoids of J_i.
        max_rate: most updates per second sent by :meth:`display` (None: no limit).
        live: start or connect to a server; ``False`` keeps the scene locally only (for HTML).
        thickness: semi-axis of missing axes in metres (default ``THICKNESS_FRACTION`` · reach).
        timeout: seconds to wait for the server before it counts as lost.
        quiet: do not print the URL.

    Raises:
        ValueError: a non-positive ``ellipsoid_scale``, ``max_rate``, ``thickness`` or ``timeout``.
    """

    def __init__(
        self,
        robot,
        *,
        zmq_url: str | None = None,
        open_browser: bool = False,
        port: int | None = None,
        ellipsoid_scale: float = 1.0,
        show_ellipsoids: bool = True,
        show_manipulability: bool = False,
        max_rate: float | None = 30.0,
        live: bool = True,
        thickness: float | None = None,
        timeout: float = 5.0,
        quiet: bool = False,
    ) -> None:
        self.ellipsoid_scale = _positive(ellipsoid_scale, "ellipsoid_scale")
        if max_rate is not None:
            _positive(max_rate, "max_rate")
        _positive(timeout, "timeout")
        self.robot = robot
        self.max_rate = None if max_rate is None else float(max_rate)
        self._interval = 0.0 if max_rate is None else 1.0 / float(max_rate)
        home = np.asarray(robot.tip_positions(np.zeros(robot.n)), dtype=float)
        self.reach = float(np.sum(np.linalg.norm(np.diff(home, axis=0), axis=1))) or 1.0
        self.thickness = (
            THICKNESS_FRACTION * self.reach
            if thickness is None
            else _positive(thickness, "thickness")
        )
        rows = np.asarray(robot.task_rows)
        self._position_rows = np.flatnonzero(rows < 3)
        self._world_rows = rows[self._position_rows]
        self._position_only = len(self._position_rows) == len(rows)

        self._server = None
        self._finalizer = None
        self._conn = self._connect(zmq_url, port, live, timeout)
        if self._conn.sender is not None:  # the sender thread ends with the viewer at the latest
            weakref.finalize(self, self._conn.sender.stop)
        self._vis = meshcat.Visualizer(window=self._conn)
        self._root = self._vis.path.lower()
        self._full_paths: dict[str, str] = {}
        self._sent_transforms: dict[str, np.ndarray] = {}
        self._last_paths: tuple[str, ...] | None = None
        self._last_matrices: np.ndarray | None = None
        self._visible: dict[str, bool] = {}
        self._overlays: dict[str, tuple[tuple[str, ...], np.ndarray]] = {}
        self._staged: dict[str, tuple] = {}  # cylinders to compute: paths, starts, ends, radius
        self._overlay_visible: dict[str, bool] = {}
        self._ghost_count = 0
        self._ghost_input: np.ndarray | None = None
        self._window_input: np.ndarray | None = None
        self._pending_ghosts = None
        self._pending_window = None
        self._window_ready = False
        self._camera_set = False
        self.camera: dict | None = None
        self._last_time = -math.inf
        self._last_q: np.ndarray | None = None
        self._last_analysis = None
        self._extent: tuple[np.ndarray, list[np.ndarray]] | None = None  # tips, ellipsoids
        self._scene_points: dict[str, np.ndarray] = {}
        self._recording: _Recording | None = None
        self._animation: Animation | None = None
        self.frames_drawn = 0
        self.frames_dropped = 0
        n = robot.n
        self._link_paths = {
            group: tuple(f"{group}/link_{i}" for i in range(1, n + 1))
            for group in ("avoidance", "manipulability", "robot/sticks")
        }
        self._kind_paths = [
            (f"avoidance/link_{i}/complete", f"avoidance/link_{i}/partial") for i in range(1, n + 1)
        ]
        self._window_paths = tuple(f"window/seg_{k}" for k in range(WINDOW_SEGMENTS))

        self._robot_viz = None
        self.set_background()
        # aim the camera before any geometry, so that a browser loading a heavy scene gets the
        # camera first; the first display() aims it again at the shape it shows
        self.fit_camera(home)
        self._camera_set = False
        self._load_robot()
        self._create_ellipsoids()
        self._show_ellipsoids = True
        self._show_manipulability = True
        self.show_ellipsoids = show_ellipsoids
        self.show_manipulability = show_manipulability
        if self.url is not None and not quiet:
            print(f"meshcat: {self.url}", flush=True)
        if open_browser and self.url is not None:
            import webbrowser

            webbrowser.open(self.url, new=2)

    # ------------------------------------------------------------------ connection
    def _connect(self, zmq_url, port, live, timeout) -> _Connection:
        if not live:
            return _Connection(None, None, timeout)
        if zmq_url is not None:
            return _Connection(zmq_url, None, timeout)
        try:
            proc, zmq_address, web_url = start_server(port)
        except Exception as error:
            conn = _Connection(None, None, timeout)
            conn.failure = f"could not start a meshcat server ({error})"
            warnings.warn(
                f"meshcat viewer: {conn.failure}; going on headless", ViewerWarning, stacklevel=3
            )
            return conn
        self._server = proc
        self._finalizer = weakref.finalize(self, _stop_process, proc)
        # with its process known, a dead server is noticed at once, without waiting for timeout
        return _Connection(zmq_address, web_url, timeout, server_proc=proc, batch=True)

    @property
    def url(self) -> str | None:
        """The browser URL of the live view (None when headless)."""
        self._conn.report()
        return self._conn.web_url if self._conn.live else None

    @property
    def live(self) -> bool:
        """Whether updates reach a meshcat server (False after a failure or with live=False)."""
        self._conn.report()
        return self._conn.live

    @property
    def visualizer(self) -> meshcat.Visualizer:
        """The underlying ``meshcat.Visualizer`` (its root is ``/meshcat``)."""
        return self._vis

    @property
    def server_process(self) -> subprocess.Popen | None:
        """The meshcat server subprocess this viewer started (None when it connected to one)."""
        return self._server

    def flush(self, timeout: float | None = None) -> bool:
        """Wait until everything drawn so far has reached the server (sending runs in a thread).

        :meth:`display` never waits for the server; call this before looking at the browser
        (a screenshot, say). Returns whether the view is live and up to date; a server lost
        meanwhile warns (once) and gives False.

        Args:
            timeout: seconds to wait at most (None: until done; each reply still counts as lost
                after the viewer's ``timeout``).
        """
        return self._conn.flush(timeout)

    def close(self) -> None:
        """Stop the sender thread and the server this viewer started; headless afterwards.

        With a server of someone else's (``zmq_url``) what is still waiting is delivered first
        (for at most the viewer's ``timeout``).
        """
        self._conn.close(flush=self._server is None)
        if self._finalizer is not None:
            self._finalizer()

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        where = self.url if self.live else "headless"
        return f"Viewer(robot={self.robot.name!r}, {where}, drawn={self.frames_drawn})"

    def _send(self, command, **kwargs) -> None:
        self._conn.send(command, **kwargs)

    def _path(self, relative: str) -> MeshcatPath:
        return self._vis.path.append(relative)

    def _full_path(self, relative: str) -> str:
        full = self._full_paths.get(relative)
        if full is None:
            full = self._full_paths[relative] = self._path(relative).lower()
        return full

    # ------------------------------------------------------------------ objects
    def _load_robot(self) -> None:
        """Robot geometry from the URDF through Pinocchio's MeshcatVisualizer (or sticks)."""
        visual = self.robot.visual_model
        if visual is None or len(visual.geometryObjects) == 0:
            visual = self.robot.collision_model
        if visual is not None and len(visual.geometryObjects) > 0:
            from pinocchio.visualize import MeshcatVisualizer

            viz = MeshcatVisualizer(self.robot.model, None, visual)
            viz.initViewer(viewer=self._vis)
            viz.loadViewerModel(rootNodeName="robot")
            self._robot_viz = viz
            return
        material = g.MeshLambertMaterial(color=0x999999)
        for i in range(1, self.robot.n + 1):
            self._vis[f"robot/sticks/link_{i}"].set_object(g.Cylinder(1.0, 1.0), material)

    def _create_ellipsoids(self) -> None:
        sphere = g.Sphere(1.0)
        for kind, color in (("complete", COLOR_COMPLETE), ("partial", COLOR_PARTIAL)):
            material = _material(color, opacity=0.85)
            for i in range(1, self.robot.n + 1):
                self._vis[f"avoidance/link_{i}/{kind}"].set_object(sphere, material)
        material = _material(COLOR_MANIPULABILITY, opacity=0.3, emissive=0.2)
        for i in range(1, self.robot.n + 1):
            self._vis[f"manipulability/link_{i}"].set_object(sphere, material)

    @property
    def show_ellipsoids(self) -> bool:
        """Whether the avoidance ellipsoids are drawn (settable)."""
        return self._show_ellipsoids

    @show_ellipsoids.setter
    def show_ellipsoids(self, value: bool) -> None:
        self._show_ellipsoids = bool(value)
        self._set_visible("avoidance", self._show_ellipsoids)

    @property
    def show_manipulability(self) -> bool:
        """Whether the manipulability ellipsoids are drawn (settable)."""
        return self._show_manipulability

    @show_manipulability.setter
    def show_manipulability(self, value: bool) -> None:
        self._show_manipulability = bool(value)
        self._set_visible("manipulability", self._show_manipulability)

    def _set_visible(self, relative: str, flag: bool) -> None:
        if self._visible.get(relative) != flag:
            self._visible[relative] = flag
            self._send(SetProperty("visible", flag, self._path(relative)))

    def _send_transforms(self, paths: tuple[str, ...], matrices: np.ndarray) -> None:
        """Send the transforms (k, 4, 4) of nodes that changed since they were last sent."""
        if not paths:
            return
        if paths == self._last_paths:
            previous = self._last_matrices
        else:
            sent = self._sent_transforms
            previous = np.stack([sent.get(p, _UNSENT) for p in paths])
        changed = np.flatnonzero(np.any(matrices != previous, axis=(1, 2)))  # NaN: never sent
        if len(changed):
            sent = self._sent_transforms
            for k in changed.tolist():
                sent[paths[k]] = matrices[k]
            full = [self._full_path(paths[k]) for k in changed.tolist()]
            self._conn.send_transforms(full, matrices[changed])
        self._last_paths, self._last_matrices = paths, matrices

    # ------------------------------------------------------------------ inspection
    def node_transform(self, relative: str) -> np.ndarray | None:
        """The last transform (4, 4) sent for a node below ``/meshcat`` (e.g. ``avoidance/link_2``).

        Read from the viewer's local mirror of the scene, which matches what the server holds.
        """
        node = self._node(relative)
        if node is None or node.transform is None:
            return None
        matrix = umsgpack.unpackb(node.transform)["matrix"]
        return np.asarray(matrix, dtype=float).reshape(4, 4).T

    def node_visible(self, relative: str) -> bool:
        """Whether a node below ``/meshcat`` is visible by its own last visibility setting."""
        node = self._node(relative)
        if node is None:
            return True
        for packed in reversed(node.properties):
            data = umsgpack.unpackb(packed)
            if data.get("property") == "visible":
                return bool(data["value"])
        return True

    def node_has_object(self, relative: str) -> bool:
        """Whether a node below ``/meshcat`` holds geometry."""
        node = self._node(relative)
        return node is not None and node.object is not None

    def _node(self, relative: str):
        node = self._conn.tree
        for entry in self._path(relative).entries:
            if entry not in node:
                return None
            node = node[entry]
        return node

    # ------------------------------------------------------------------ camera
    def set_camera(
        self, position, target, fov_degrees: float | None = None, near: float | None = None
    ) -> None:
        """Place the browser camera at ``position`` looking at ``target`` (world, z up).

        meshcat's orbit controls always look at (and turn around) the browser's origin, so the
        scene (``/meshcat``, the grid and the axes) is shifted by ``-target`` in the browser;
        coordinates given to this viewer stay the robot's. ``fov_degrees`` sets the vertical
        field of view (meshcat's default is 75°), ``near`` the near clipping distance (0.01 m; a
        larger one sharpens depth for a distant camera).
        """
        position = np.asarray(position, dtype=float)
        target = np.asarray(target, dtype=float)
        offset = position - target
        # the camera lives in a y-up frame rotated by +90° about x: world (x, y, z) -> (x, z, -y)
        local = [float(offset[0]), float(offset[2]), float(-offset[1])]
        camera = self._path("/Cameras/default/rotated/<object>")
        self._send(SetProperty("position", local, camera))
        self.camera = {
            "position": position.copy(),
            "target": target.copy(),
            "fov_degrees": 75.0 if fov_degrees is None else float(fov_degrees),
        }
        if fov_degrees is not None:
            self._send(SetProperty("fov", float(fov_degrees), camera))
        if near is not None:
            self._send(SetProperty("near", float(near), camera))
        shift = _translation(-target)
        for node in ("/Grid", "/Axes", "/meshcat"):  # in this order in the scene tree
            self._send(SetTransform(shift, self._path(node)))
        self._camera_set = True

    def set_background(self, top=(1.0, 1.0, 1.0), bottom=(0.80, 0.82, 0.86)) -> None:
        """Background gradient colours, RGB in [0, 1] (default: white to light grey)."""
        for key, value in (("top_color", top), ("bottom_color", bottom)):
            rgb = [float(c) for c in value]
            self._send(SetProperty(key, rgb, self._path("/Background")))

    def fit_camera(self, points=None, direction=None, max_fov_degrees: float = 50.0) -> None:
        """Aim the camera so that ``points`` (default: the last shape and its ellipsoids) fill
        the view.

        The camera stays far enough back that meshcat's 20 m grid lies wholly in front of it
        (software renderers drop grid lines that cross the camera plane); the field of view
        narrows to keep the framing, which also keeps the ellipses' proportions faithful.

        Args:
            points: (k, 3) points to frame.
            direction: from the target towards the camera (default: from above for planar arms,
                from the front-right above otherwise).
            max_fov_degrees: the widest vertical field of view used.
        """
        if points is None:
            points = self._frame_points()
        points = shapes.as_points3(points, "points")
        low, high = points.min(axis=0), points.max(axis=0)
        target = (low + high) / 2.0
        radius = 1.1 * max(float(np.linalg.norm(high - low)) / 2.0, 0.1 * self.reach)
        if direction is None:
            direction = [0.0, -0.35, 1.0] if self._planar() else [1.0, -1.6, 0.9]
        direction = np.asarray(direction, dtype=float)
        direction /= np.linalg.norm(direction)
        distance = radius / math.sin(math.radians(max_fov_degrees) / 2.0)
        corners = np.array([[x, y, 0.0] for x in (-10, 10) for y in (-10, 10)])
        distance = max(distance, float(np.max((corners - target) @ direction)) + 0.5)
        fov = 2.0 * math.degrees(math.asin(min(radius / distance, 0.95)))
        near = max(0.01, min(0.05 * distance, distance - 2.0 * radius))
        self.set_camera(target + distance * direction, target, fov_degrees=fov, near=near)

    def _planar(self) -> bool:
        return set(self._world_rows.tolist()) <= {0, 1}

    def _frame_points(self) -> np.ndarray:
        """The last shape's tips and the bounding-box corners of its drawn ellipsoids."""
        if self._extent is None:
            points = [np.asarray(self.robot.tip_positions(np.zeros(self.robot.n)), dtype=float)]
        else:
            tips, groups = self._extent
            ellipsoids = np.concatenate([*groups, np.zeros((0, 4, 4))])
            corners = _CUBE_CORNERS @ ellipsoids[:, :3, :3].transpose(0, 2, 1)
            points = [tips, (corners + ellipsoids[:, None, :3, 3]).reshape(-1, 3)]
        return np.vstack(points + list(self._scene_points.values()))

    # ------------------------------------------------------------------ frames
    def display(
        self,
        q,
        analysis: AvoidanceAnalysis | None = None,
        *,
        t=None,
        force=False,
        ghosts=None,
        window=None,
    ) -> bool:
        """Show the robot at q with its ellipsoids (and the staged window and ghosts).

        It returns at once: the frame goes to the local scene (and the recording), and a sender
        thread delivers the newest state to the server when it can (see :meth:`flush`).

        Args:
            q: (n,) configuration.
            analysis: ``analyze(robot, q)`` if already computed (else computed when needed).
            t: simulation time in seconds, to place the frame in a recording (default: the
                wall clock since :meth:`start_recording`).
            force: draw even if it comes sooner than ``1 / max_rate`` after the last one.
            ghosts: future shapes to show as ghost arms (as :meth:`show_ghosts`; ``[]`` hides
                them, None keeps the last ones).
            window: the path inside the camera window (as :meth:`show_window`; None keeps it).

        Returns:
            Whether the frame was drawn (False: dropped by the rate limit).

        Raises:
            ValueError: q of the wrong shape or not finite (connection problems never raise).
        """
        q = self.robot.check_q(q)
        if q.ndim != 1:
            raise ValueError(
                f"q must be one configuration of shape ({self.robot.n},), got {q.shape}"
            )
        self._conn.report()
        now = time.monotonic()
        due = force or now - self._last_time >= self._interval
        frame = self._recording.frame(t, now) if self._recording is not None else None
        if ghosts is not None:
            self._pending_ghosts = ghosts
        if window is not None:
            self._pending_window = window
        if not due and frame is None:
            self.frames_dropped += 1
            return False
        if self._pending_ghosts is not None:
            ghosts, self._pending_ghosts = self._pending_ghosts, None
            self.show_ghosts(ghosts)
        if self._pending_window is not None:
            window, self._pending_window = self._pending_window, None
            self.show_window(window)
        paths, matrices, visible = self._frame(q, analysis)
        if due:
            self._send_transforms(paths, matrices)
            for relative, flag in visible.items():
                self._set_visible(relative, flag)
            self._last_time = now
            self.frames_drawn += 1
            if not self._camera_set:
                self.fit_camera()
        if frame is not None:
            self._recording.add(frame, paths, matrices, visible)
        return True

    def refresh(self) -> None:
        """Draw the last configuration again now, with the staged window and ghosts."""
        if self._last_q is not None:
            self.display(self._last_q, self._last_analysis, force=True)
        else:
            paths, matrices = self._overlay_frame()
            self._send_transforms(paths, matrices)
            for relative, flag in self._overlay_visible.items():
                self._set_visible(relative, flag)

    def _overlay_frame(self) -> tuple[tuple[str, ...], np.ndarray]:
        groups = list(self._overlay_groups())
        paths = tuple(p for group_paths, _ in groups for p in group_paths)
        if not groups:
            return paths, np.zeros((0, 4, 4))
        return paths, np.concatenate([m for _, m in groups])

    def _frame(self, q: np.ndarray, analysis) -> tuple[tuple[str, ...], np.ndarray, dict]:
        """Node paths, their transforms (k, 4, 4) and visibility flags of one frame (not sent)."""
        visible: dict[str, bool] = {}
        if analysis is None and (self._show_ellipsoids or self._show_manipulability):
            analysis = analyze(self.robot, q)
        self._last_q, self._last_analysis = q.copy(), analysis
        tips = analysis.tips if analysis is not None else self.robot.tip_positions(q)
        tips = np.asarray(tips, dtype=float)
        paths, matrices = self._robot_transforms(q, tips)
        path_groups, groups = [paths], [matrices]
        shown = []
        if analysis is not None and self._show_ellipsoids:
            sigma, axes, rank = self._position_ellipsoids(
                analysis.M,
                analysis.tolerance,
                analysis.singular_values,
                analysis.axes,
                analysis.rank,
            )
            for (complete, partial), kind, r in zip(
                self._kind_paths, analysis.kind, np.asarray(rank).tolist(), strict=True
            ):
                visible[complete] = r > 0 and kind == "complete"
                visible[partial] = r > 0 and kind == "partial"
            shown.append(self._ellipsoid_group("avoidance", tips, axes, sigma, rank))
        if analysis is not None and self._show_manipulability:
            jac = analysis.jacobians
            sigma, axes, rank, _ = ns.avoidance_ellipsoids(jac, analysis.tolerance[..., None])
            sigma, axes, rank = self._position_ellipsoids(
                jac, analysis.tolerance, sigma, axes, rank
            )
            for path, flag in zip(
                self._link_paths["manipulability"], (rank > 0).tolist(), strict=True
            ):
                visible[path] = flag
            shown.append(self._ellipsoid_group("manipulability", tips, axes, sigma, rank))
        for group_paths, group in shown:
            path_groups.append(group_paths)
            groups.append(group)
        self._extent = (tips, [group for _, group in shown])
        for group_paths, group in self._overlay_groups():
            path_groups.append(group_paths)
            groups.append(group)
        visible.update(self._overlay_visible)
        paths = path_groups[0] if len(path_groups) == 1 else sum(path_groups, ())
        return paths, np.concatenate(groups), visible

    def _position_ellipsoids(self, matrices, tolerance, sigma, axes, rank):
        """Ellipsoids of the position rows of the task (all of them for position tasks)."""
        if self._position_only:
            return sigma, axes, rank
        rows = matrices[..., self._position_rows, :]
        sigma, axes, rank, _ = ns.avoidance_ellipsoids(rows, np.asarray(tolerance)[..., None])
        return sigma, axes, rank

    def _ellipsoid_group(self, group, tips, axes, sigma, rank):
        """Paths and matrices (k, 4, 4) of the ellipsoids of rank > 0 of one kind, in one pass."""
        rank = np.asarray(rank)
        matrices = self._ellipsoids(tips[1:], axes, sigma, rank)
        drawn = rank > 0
        if drawn.all():
            return self._link_paths[group], matrices
        paths = tuple(
            p for p, flag in zip(self._link_paths[group], drawn.tolist(), strict=True) if flag
        )
        return paths, matrices[drawn]

    def _ellipsoids(self, centers, axes, sigma, rank) -> np.ndarray:
        """Unit-sphere transforms (n, 4, 4) of n ellipsoids: axes (n, p, p), sigma (n, ≥p)."""
        axes = np.asarray(axes, dtype=float)
        p = axes.shape[-1]
        rotation = shapes.embed_axes(axes, self._world_rows)
        radii = np.full((len(axes), 3), self.thickness)
        kept = np.arange(p)[None, :] < np.asarray(rank)[:, None]
        scaled = np.maximum(
            self.ellipsoid_scale * np.asarray(sigma, dtype=float)[:, :p], self.thickness
        )
        radii[:, :p] = np.where(kept, scaled, self.thickness)
        return shapes.ellipsoid_matrix(centers, rotation, radii)

    def _robot_transforms(self, q: np.ndarray, tips: np.ndarray):
        """Paths and transforms (k, 4, 4) of the robot's geometry (or of its sticks)."""
        if self._robot_viz is not None:
            collector = _Collector()
            viewer, self._robot_viz.viewer = self._robot_viz.viewer, collector
            try:
                self._robot_viz.display(self.robot.to_pinocchio(q))
            finally:
                self._robot_viz.viewer = viewer
            paths = tuple(collector.paths)
            if not paths:
                return paths, np.zeros((0, 4, 4))
            return paths, np.asarray(collector.matrices, dtype=float).reshape(-1, 4, 4)
        radius = 0.01 * self.reach
        return self._link_paths["robot/sticks"], shapes.segment_matrices(
            tips[:-1], tips[1:], radius
        )

    # ------------------------------------------------------------------ scene and overlays
    def show_scene(self, scene) -> None:
        """Draw the working objects of a scene and their potential shells (translucent).

        Duck-typed: ``scene.objects`` holds polygons (``.vertices`` (k, 2), drawn as thin prisms
        in z = 0), boxes (``.center``, ``.size``, optional ``.rotation``), spheres (``.center``,
        ``.radius``) and meshes (``.vertices`` (V, 3), ``.triangles``); with ``scene.shells``
        (``.thickness``, ``.values`` = v_0..v_K) the K shells {d ≤ k Δh} are drawn around each
        polygon, box and sphere (not around meshes). A single object is accepted too.

        Raises:
            TypeError: an object of none of these kinds.
        """
        objects = getattr(scene, "objects", None)
        objects = [scene] if objects is None else list(objects)
        shells = getattr(scene, "shells", None)
        thickness = getattr(shells, "thickness", None)
        values = getattr(shells, "values", None)
        layers = len(values) - 1 if thickness is not None and values is not None else 0
        self._send(Delete(self._path("scene")))
        extent = [np.zeros((0, 3))]
        solid = g.MeshLambertMaterial(color=COLOR_OBJECT)
        half = 2.0 * self.thickness
        for k, obj in enumerate(objects):
            name = f"scene/objects/{k}_{_node_name(getattr(obj, 'name', 'object'))}"
            vertices = getattr(obj, "vertices", None)
            if vertices is not None and np.asarray(vertices).shape[-1] == 2:
                points, faces = shapes.prism_mesh(vertices, -half, half)
                self._vis[name].set_object(g.TriangularMeshGeometry(points, faces), solid)
                for layer in range(1, layers + 1):
                    outline = shapes.offset_outline(
                        obj.signed_distance, _bounds(obj, vertices), layer * thickness
                    )
                    if len(outline) >= 3:
                        points, faces = shapes.flat_mesh(outline, -0.002 * self.reach * layer)
                        self._vis[f"{name}/shell_{layer}"].set_object(
                            g.TriangularMeshGeometry(points, faces), _shell_material(layers)
                        )
            elif vertices is not None and hasattr(obj, "triangles"):
                mesh = g.TriangularMeshGeometry(np.asarray(vertices), np.asarray(obj.triangles))
                self._vis[name].set_object(mesh, solid)
            elif hasattr(obj, "radius") and hasattr(obj, "center"):
                center = np.asarray(obj.center, dtype=float)
                self._vis[name].set_object(g.Sphere(float(obj.radius)), solid)
                self._vis[name].set_transform(_translation(center))
                for layer in range(1, layers + 1):
                    self._vis[f"{name}/shell_{layer}"].set_object(
                        g.Sphere(float(obj.radius) + layer * thickness), _shell_material(layers)
                    )
            elif hasattr(obj, "size") and hasattr(obj, "center"):
                rotation = np.asarray(getattr(obj, "rotation", np.eye(3)), dtype=float)
                matrix = np.eye(4)
                matrix[:3, :3] = rotation
                matrix[:3, 3] = obj.center
                self._vis[name].set_object(g.Box(np.asarray(obj.size, dtype=float).tolist()), solid)
                self._vis[name].set_transform(matrix)
                for layer in range(1, layers + 1):
                    points, faces = shapes.rounded_box_mesh(obj.size, layer * thickness)
                    self._vis[f"{name}/shell_{layer}"].set_object(
                        g.TriangularMeshGeometry(points, faces), _shell_material(layers)
                    )
            else:
                raise TypeError(
                    f"cannot draw scene object {obj!r}: not a polygon, box, sphere or mesh"
                )
            bounds = getattr(obj, "bounds", None)
            if bounds is not None:
                margin = layers * (thickness or 0.0)
                box = np.asarray(bounds, dtype=float) + np.array([[-margin], [margin]])
                extent.append(shapes.as_points3(box))
        self._scene_points["scene"] = np.vstack(extent)

    def show_path(self, points) -> None:
        """Draw the desired end-effector path, points (k, 3) or planar (k, 2), as a line."""
        p = shapes.as_points3(points, "points")
        line = g.Line(
            g.PointsGeometry(p.T.astype(np.float32)), g.LineBasicMaterial(color=COLOR_PATH)
        )
        self._vis["path"].set_object(line)
        self._scene_points["path"] = p

    def show_window(self, points) -> None:
        """Stage the part of the path inside the camera window, drawn with the next frame.

        Args:
            points: (k, 3) or (k, 2) points along the window's stretch of path; None or fewer
                than 2 points hides the window.
        """
        if not self._window_ready:
            material = _material(COLOR_WINDOW, opacity=1.0, emissive=0.3)
            for k in range(WINDOW_SEGMENTS):
                self._vis[f"window/seg_{k}"].set_object(g.Cylinder(1.0, 1.0), material)
            self._window_ready = True
        if points is None or len(points) < 2:
            self._overlay_visible["window"] = False
            return
        points = np.asarray(points, dtype=float)
        last = self._window_input
        if last is None or last.shape != points.shape or not np.array_equal(last, points):
            p = shapes.resample_polyline(shapes.as_points3(points, "points"), WINDOW_SEGMENTS + 1)
            self._staged["window"] = (self._window_paths, p[:-1], p[1:], 0.006 * self.reach)
            self._window_input = points.copy()
        self._overlay_visible["window"] = True

    def show_ghosts(self, configurations: Sequence | np.ndarray | None) -> None:
        """Stage ghost arms (translucent) at the given shapes, drawn with the next frame.

        Args:
            configurations: list of q (each (n,)) or an array (k, n); None or empty hides them.
        """
        n = self.robot.n
        if configurations is None or len(configurations) == 0:
            qs = np.zeros((0, n))
        else:
            qs = np.asarray(configurations, dtype=float).reshape(-1, n)
            last = self._ghost_input
            if last is not None and last.shape == qs.shape and np.array_equal(last, qs):
                return  # the same shapes as last time: nothing to compute
            qs = self.robot.check_q(qs)
        material = None
        while self._ghost_count < len(qs):
            if material is None:
                material = _material(COLOR_GHOST, opacity=0.35, emissive=0.0)
            for i in range(1, n + 1):
                self._vis[f"ghosts/{self._ghost_count}/link_{i}"].set_object(
                    g.Cylinder(1.0, 1.0), material
                )
            self._ghost_count += 1
        for k in range(self._ghost_count):
            self._overlay_visible[f"ghosts/{k}"] = k < len(qs)
        self._ghost_input = qs.copy()
        if not len(qs):
            return  # hidden ghosts keep their last transforms
        if len(qs) <= 8:  # one Pinocchio pass per shape beats the batched numpy chain here
            tips = np.stack([self.robot.tip_positions(q) for q in qs]).astype(float)
        else:
            tips = np.asarray(self.robot.tip_positions(qs), dtype=float)
        tips = tips.reshape(len(qs), n + 1, 3)
        starts, ends = tips[:, :-1].reshape(-1, 3), tips[:, 1:].reshape(-1, 3)
        self._staged["ghosts"] = (_ghost_paths(len(qs), n), starts, ends, 0.008 * self.reach)

    def _overlay_groups(self):
        """Paths and transforms of the window and the ghosts; staged cylinders in one pass."""
        if self._staged:
            staged = list(self._staged.items())
            self._staged.clear()
            radii = [np.full(len(starts), radius) for _, (_, starts, _, radius) in staged]
            matrices = shapes.segment_matrices(
                np.concatenate([starts for _, (_, starts, _, _) in staged]),
                np.concatenate([ends for _, (_, _, ends, _) in staged]),
                np.concatenate(radii),
            )
            at = 0
            for name, (paths, starts, _, _) in staged:
                self._overlays[name] = (paths, matrices[at : at + len(starts)])
                at += len(starts)
        return self._overlays.values()

    # ------------------------------------------------------------------ recording and HTML
    def start_recording(self, fps: float = 30.0) -> None:
        """Record every frame drawn or due at ``fps`` into a meshcat animation.

        Frames are placed by the ``t`` given to :meth:`display` (simulation time) or else by the
        wall clock; at most one frame per 1/fps. Frames are kept as arrays; the meshcat
        ``Animation`` is built when asked for (:attr:`animation`, :meth:`stop_recording`,
        :meth:`export_html`).
        """
        self._recording = _Recording(self._vis.path, _positive(fps, "fps"))

    @property
    def recording(self) -> bool:
        return self._recording is not None

    @property
    def animation(self) -> Animation | None:
        """The recording as a meshcat ``Animation``: so far while recording, else the last one."""
        if self._recording is not None:
            return self._recording.animation()
        return self._animation

    @animation.setter
    def animation(self, value: Animation | None) -> None:
        self._animation = value

    def stop_recording(self, play_live: bool = False) -> Animation | None:
        """End the recording; it goes into the exported HTML (and, with ``play_live``, the browser).

        Returns:
            The meshcat ``Animation`` (None if not recording).
        """
        if self._recording is None:
            return None
        animation = self._recording.animation()
        self._recording = None
        self._animation = animation
        self._send(SetAnimation(animation, play=True, repetitions=1), live=play_live)
        return animation

    def export_html(self, path) -> Path:
        """Write the scene (and the recording, if any) as one self-contained HTML file.

        It embeds meshcat's viewer script and the scene (meshcat's ``static_html``), so it opens
        offline from disk. A recording still running is included as recorded so far.

        Returns:
            The path written.
        """
        if self._recording is not None:
            self._send(SetAnimation(self._recording.animation(), play=True), live=False)
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self._vis.static_html(), encoding="utf-8")
        return path

    def static_html(self) -> str:
        """The self-contained HTML page of the current scene."""
        return self._vis.static_html()


class _Recording:
    """Frames of a recording, one per 1/fps, kept as arrays until an animation is asked for.

    A frame costs a few list appends: the node ids of its transforms, the transforms (k, 4, 4)
    themselves and its visibility flags. Every :attr:`CHUNK` frames the transforms are split,
    all at once, into position, quaternion and scale (what an animation stores). The meshcat
    ``Animation`` (:meth:`animation`) keys every track where its value (rounded to 1e-6) changes,
    with a key just before the change holding the old value, so that the browser's
    interpolation does not drift between two distant keys; a visibility track starts hidden at
    frame 0 when its node appears later.
    """

    CHUNK = 128
    PROPERTIES = (
        ("position", "vector3", slice(0, 3)),
        ("quaternion", "quaternion", slice(3, 7)),
        ("scale", "vector3", slice(7, 10)),
    )

    def __init__(self, root: MeshcatPath, fps: float) -> None:
        self.root = root
        self.fps = float(fps)
        self.start_wall: float | None = None
        self.start_t: float | None = None
        self.last_frame = -1
        self.frames = 0
        self._ids: dict[str, int] = {}
        self._id_cache: dict[tuple[str, ...], np.ndarray] = {}
        self._raw: list[tuple[int, np.ndarray, np.ndarray]] = []  # frame, ids, matrices
        self._chunks: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []  # ids, frames, values
        self._flags: list[tuple[int, np.ndarray, np.ndarray]] = []  # frame, ids, visible
        self._built: tuple[int, Animation] | None = None

    def frame(self, t, now: float) -> int | None:
        if t is None:
            if self.start_wall is None:
                self.start_wall = now
            elapsed = now - self.start_wall
        else:
            if self.start_t is None:
                self.start_t = float(t)
            elapsed = float(t) - self.start_t
        frame = math.floor(elapsed * self.fps + 1e-9)
        return frame if frame > self.last_frame else None

    def add(self, frame: int, paths: tuple[str, ...], matrices: np.ndarray, visible) -> None:
        self.last_frame = frame
        self.frames += 1
        if len(paths):
            self._raw.append((frame, self._node_ids(paths), matrices))
            if len(self._raw) >= self.CHUNK:
                self._compact()
        if visible:
            keys = tuple(visible)
            flags = np.fromiter(visible.values(), dtype=bool, count=len(keys))
            self._flags.append((frame, self._node_ids(keys), flags))

    def _node_ids(self, paths: tuple[str, ...]) -> np.ndarray:
        ids = self._id_cache.get(paths)
        if ids is None:
            registry = self._ids
            ids = np.array([registry.setdefault(p, len(registry)) for p in paths], dtype=np.int64)
            if len(self._id_cache) > 256:
                self._id_cache.clear()
            self._id_cache[paths] = ids
        return ids

    def _compact(self) -> None:
        """Split the waiting transforms into position, quaternion and scale in one pass."""
        if not self._raw:
            return
        ids = np.concatenate([r[1] for r in self._raw])
        frames = np.concatenate([np.full(len(r[1]), r[0], dtype=np.int64) for r in self._raw])
        matrices = np.concatenate([r[2] for r in self._raw])
        self._raw = []
        position, quaternion, scale = shapes.decompose_many(matrices)
        values = np.round(np.concatenate([position, quaternion, scale], axis=1), 6)
        self._chunks.append((ids, frames, values))

    def animation(self) -> Animation:
        """The meshcat ``Animation`` of the frames so far (built once per new frames)."""
        if self._built is not None and self._built[0] == self.frames:
            return self._built[1]
        self._compact()
        tracks: dict[int, dict[str, AnimationTrack]] = {}
        if self._chunks:
            ids = np.concatenate([c[0] for c in self._chunks])
            frames = np.concatenate([c[1] for c in self._chunks])
            values = np.concatenate([c[2] for c in self._chunks])
            self._chunks = [(ids, frames, values)]
            order = np.argsort(ids, kind="stable")  # by node, each in frame order
            ids, frames, values = ids[order], frames[order], values[order]
            for prop, jstype, columns in self.PROPERTIES:
                _add_tracks(tracks, prop, jstype, ids, frames, values[:, columns])
        if self._flags:
            ids = np.concatenate([f[1] for f in self._flags])
            frames = np.concatenate([np.full(len(f[1]), f[0], dtype=np.int64) for f in self._flags])
            flags = np.concatenate([f[2] for f in self._flags])
            order = np.argsort(ids, kind="stable")
            ids, frames, flags = ids[order], frames[order], flags[order]
            # a node that appears after frame 0 is hidden until then
            first = np.ones(len(ids), dtype=bool)
            first[1:] = ids[1:] != ids[:-1]
            late = np.flatnonzero(first & (frames > 0))
            ids = np.insert(ids, late, ids[late])
            frames = np.insert(frames, late, 0)
            flags = np.insert(flags, late, False)
            _add_tracks(tracks, "visible", "boolean", ids, frames, flags)
        names = {i: p for p, i in self._ids.items()}
        animation = Animation(default_framerate=self.fps)
        for node in sorted(tracks):
            clip = AnimationClip(fps=self.fps)
            clip.tracks = tracks[node]
            animation.clips[self.root.append(names[node])] = clip
        self._built = (self.frames, animation)
        return animation


def _add_tracks(tracks: dict, prop: str, jstype: str, ids, frames, values) -> None:
    """Key one property of every node: rows sorted by node, then frame; values (r,) or (r, d).

    A row is keyed where its value differs from the node's previous row (or is its first);
    when the node's previous key is more than one frame earlier, a key one frame before the
    change holds the previous value.
    """
    if not len(ids):
        return
    first = np.ones(len(ids), dtype=bool)
    first[1:] = ids[1:] != ids[:-1]
    differs = values[1:] != values[:-1]
    if differs.ndim > 1:
        differs = np.any(differs, axis=1)
    change = first.copy()
    change[1:] |= differs
    rows = np.flatnonzero(change)
    previous = np.empty_like(rows)
    previous[1:] = rows[:-1]
    previous[:1] = rows[:1]
    hold = ~first[rows] & (frames[previous] < frames[rows] - 1)
    held = rows[hold]
    # keys: a hold key (frame - 1, the previous row's value) before each change that needs one
    key_rows = np.concatenate([rows, held - 1])
    key_frames = np.concatenate([frames[rows], frames[held] - 1])
    key_order = np.concatenate([2 * np.arange(len(rows)) + 1, 2 * np.flatnonzero(hold)])
    order = np.argsort(key_order, kind="stable")
    key_rows, key_frames = key_rows[order], key_frames[order]
    key_ids = ids[key_rows]
    key_values = values[key_rows].tolist()
    key_frames = key_frames.tolist()
    starts = np.flatnonzero(np.r_[True, key_ids[1:] != key_ids[:-1]]).tolist()
    ends = [*starts[1:], len(key_rows)]
    for node, start, end in zip(key_ids[starts].tolist(), starts, ends, strict=True):
        tracks.setdefault(node, {})[prop] = AnimationTrack(
            prop, jstype, key_frames[start:end], key_values[start:end]
        )


# ---------------------------------------------------------------------------- small helpers
def _positive(value, name: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive number, got {value!r}") from None
    if not math.isfinite(number) or number <= 0:
        raise ValueError(f"{name} must be a finite positive number, got {value!r}")
    return number


_UNSENT = np.full((4, 4), np.nan)
"""Compares unequal to every matrix: a node whose transform was never sent."""

_CUBE_CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)


def _translation(point) -> np.ndarray:
    matrix = np.eye(4)
    matrix[:3, 3] = np.asarray(point, dtype=float)
    return matrix


def _scaled(color: int, factor: float) -> int:
    r, gr, b = (color >> 16) & 255, (color >> 8) & 255, color & 255
    return (int(r * factor) << 16) | (int(gr * factor) << 8) | int(b * factor)


def _material(color: int, *, opacity: float, emissive: float = 0.45) -> g.MeshLambertMaterial:
    """Lambert shading with part of the colour emitted, so the hue survives the lighting."""
    return g.MeshLambertMaterial(
        color=color,
        emissive=_scaled(color, emissive),
        opacity=opacity,
        transparent=opacity < 1.0,
        side=0,
        depthWrite=opacity >= 1.0,
    )


def _shell_material(layers: int) -> g.MeshBasicMaterial:
    return g.MeshBasicMaterial(
        color=COLOR_OBJECT,
        opacity=min(0.5, 0.6 / max(layers, 1)),
        transparent=True,
        depthWrite=False,
    )


def _bounds(obj, vertices) -> np.ndarray:
    bounds = getattr(obj, "bounds", None)
    if bounds is not None:
        return np.asarray(bounds, dtype=float)
    v = np.asarray(vertices, dtype=float)
    return np.stack([v.min(axis=0), v.max(axis=0)])


@functools.lru_cache(maxsize=64)
def _ghost_paths(count: int, n: int) -> tuple[str, ...]:
    return tuple(f"ghosts/{k}/link_{i}" for k in range(count) for i in range(1, n + 1))


def _node_name(name) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", str(name)) or "object"


# ---------------------------------------------------------------------------- screenshots
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--use-gl=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
    "--hide-scrollbars",
)


def find_chromium() -> str | None:
    """Path of a Chromium (or Chrome) executable on PATH, or None."""
    for name in CHROMIUM_NAMES:
        found = shutil.which(name)
        if found:
            return found
    return None


def screenshot(
    url: str,
    path,
    *,
    size: tuple[int, int] = (1024, 768),
    budget_ms: int = 8000,
    browser: str | None = None,
    timeout: float = 90.0,
) -> Path:
    """Save a PNG of a page (a live viewer URL or a ``file://`` HTML export) with headless Chromium.

    Args:
        url: the page.
        path: where the PNG goes.
        size: window width and height in pixels.
        budget_ms: virtual time the page gets to load and render before the shot.
        browser: the Chromium executable (default: :func:`find_chromium`).
        timeout: seconds before the browser is given up on.

    Raises:
        FileNotFoundError: no Chromium found.
        RuntimeError: the browser wrote no screenshot.
    """
    browser = browser or find_chromium()
    if browser is None:
        raise FileNotFoundError(
            "no Chromium found on PATH (tried " + ", ".join(CHROMIUM_NAMES) + ")"
        )
    path = Path(path).resolve()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.unlink(missing_ok=True)
    with tempfile.TemporaryDirectory(prefix="avoidman-chromium-") as profile:
        command = [
            browser,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            f"--virtual-time-budget={int(budget_ms)}",
            f"--window-size={int(size[0])},{int(size[1])}",
            f"--screenshot={path}",
            url,
        ]
        result = subprocess.run(
            command, capture_output=True, text=True, timeout=timeout, check=False
        )
    if not path.exists():
        tail = " | ".join(result.stderr.strip().splitlines()[-3:])
        raise RuntimeError(
            f"chromium wrote no screenshot of {url} (exit {result.returncode}): {tail}"
        )
    return path


def snapshot(viewer: Viewer, path, *, html: bool = False, **kwargs) -> Path:
    """Screenshot a viewer's current scene: its live URL, or (``html=True``) its HTML export.

    A live page receives the scene over a websocket, which headless Chromium's virtual time does
    not wait for: robots with heavy meshes may be caught half loaded; their HTML export is not.

    The export goes next to the PNG (same name, ``.html``). Keyword arguments go to
    :func:`screenshot`.
    """
    path = Path(path)
    if html or not viewer.flush():  # the live page must have everything drawn so far
        page = viewer.export_html(path.with_suffix(".html"))
        return screenshot(page.resolve().as_uri(), path, **kwargs)
    return screenshot(viewer.url, path, **kwargs)


def color_mask(image: np.ndarray, color: int, hue_tolerance: float = 0.035) -> np.ndarray:
    """Pixels of an RGB(A) image (h, w, 3|4) whose hue is that of ``color``, saturated and lit.

    Shading changes a surface's brightness and (with white light) its saturation, but hardly its
    hue; so a pixel counts when its hue is within ``hue_tolerance`` (a fraction of the colour
    circle) of the colour's hue, its saturation above 0.45 and its value above 0.3.
    """
    from matplotlib.colors import rgb_to_hsv

    rgb = np.asarray(image, dtype=float)[..., :3]
    if rgb.max() > 1.0:
        rgb = rgb / 255.0
    hsv = rgb_to_hsv(rgb)
    target = rgb_to_hsv(np.array([(color >> 16) & 255, (color >> 8) & 255, color & 255]) / 255.0)
    distance = np.abs(hsv[..., 0] - target[0])
    distance = np.minimum(distance, 1.0 - distance)
    return (distance < hue_tolerance) & (hsv[..., 1] > 0.45) & (hsv[..., 2] > 0.3)


def count_color_pixels(png, color: int, hue_tolerance: float = 0.035) -> int:
    """How many pixels of a PNG file show ``color`` (see :func:`color_mask`)."""
    import matplotlib.image

    return int(color_mask(matplotlib.image.imread(str(png)), color, hue_tolerance).sum())
