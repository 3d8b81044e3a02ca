"""Where the viewer's commands go: a local scene mirror and, while live, a server fed by a thread."""

from __future__ import annotations

import atexit
import threading
import time
import warnings
import weakref
import webbrowser
from collections.abc import Sequence

import numpy as np
import zmq

from ...errors import ViewerError
from . import encoder, server
from .scene_tree import LocalScene
from .server import BATCH, CLIENTS


class ViewerWarning(UserWarning):
    """The meshcat viewer could not start or lost its server; it goes on headless."""


class Connection:
    """The window a ``meshcat.Visualizer`` sends to: a local scene and, while live, a server.

    The local scene (:class:`~avoidman.viz.meshcat.scene_tree.LocalScene`) mirrors what the
    server stores, so that a static HTML file can be made with or without a server; it is
    updated at once. The server is fed by a :class:`Sender` thread, so that sending never blocks
    the caller. A failing server (a timeout or any ZeroMQ error) warns once and the connection
    goes on local-only; a failure found by the sender thread is warned about by the next call
    from the viewer's own thread (:meth:`report`). ``batch``: the server takes batched
    requests (one of :mod:`~avoidman.viz.meshcat.server`).

    It implements every method ``meshcat.Visualizer`` calls on its window: ``send``,
    ``web_url``, ``open``, ``wait``, ``get_scene``, ``get_image`` (which raises
    :class:`~avoidman.errors.ViewerError`: take screenshots with a browser) and ``close``.
    """

    context = zmq.Context.instance()

    def __init__(
        self,
        zmq_url: str | None,
        web_url: str | None,
        timeout: float,
        server_proc=None,
        batch: bool = False,
    ) -> None:
        self.server_proc = server_proc
        self.zmq_url = zmq_url
        self.web_url = web_url
        self.timeout = float(timeout)
        self.scene = LocalScene()
        self.live = False
        self.failure: str | None = None
        self.sent = 0
        self.sender: Sender | None = None
        self.batch = batch
        self._state = threading.Lock()
        self._unreported = False
        self._serial = 0
        if zmq_url is None:
            return
        self.live = True
        if web_url is None:
            try:
                self.web_url = self._request(b"url").decode("utf-8")
            except Exception as error:
                self.fail(f"no answer from the meshcat server at {zmq_url} ({error!r})")
                return
        self.sender = Sender(self)

    def __repr__(self) -> str:
        state = "live" if self.live else f"local-only ({self.failure or 'no server'})"
        return f"Connection({self.zmq_url!r}, {state}, sent={self.sent})"

    def _request(self, *frames: bytes) -> bytes:
        """One request on a socket of its own (meshcat's answers come in order per socket)."""
        socket = self.context.socket(zmq.REQ)
        try:
            socket.setsockopt(zmq.LINGER, 0)
            socket.setsockopt(zmq.RCVTIMEO, int(self.timeout * 1000))
            socket.setsockopt(zmq.SNDTIMEO, int(self.timeout * 1000))
            socket.connect(self.zmq_url)
            socket.send_multipart(list(frames))
            return socket.recv()
        finally:
            socket.close(linger=0)

    # ----------------------------------------------------------------- failures
    def fail(self, reason: str, stacklevel: int = 4) -> None:
        """Go local-only for good, with one warning (from the calling thread)."""
        if self._lose(reason, unreported=False):
            _warn(reason, stacklevel + 1)
        else:
            self.report(stacklevel + 1)
        if self.sender is not None:
            self.sender.stop(wait=False)

    def end(self, reason: str) -> None:
        """Go local-only for good without a warning (the caller reports it)."""
        self._lose(reason, unreported=False)
        self._unreported = False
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
        """Store a meshcat command locally and queue it for the server."""
        kind, path, packed = encoder.pack_command(command)
        if local:
            self.scene.store(kind, path, packed)
        if live and self.check_server():
            if kind == "set_transform":
                key = (kind, path)
            elif kind == "set_property":
                key = (kind, path, command.key.lower())
            else:  # objects, deletions, animations: kept in order, never merged
                self._serial += 1
                key = self._serial
            self.sender.submit([(key, (kind.encode(), path.encode(), packed))])

    def send_transforms(self, paths: Sequence[str], matrices: np.ndarray) -> None:
        """Many ``set_transform`` commands at once: full paths and matrices (k, 4, 4)."""
        packed = encoder.pack_transforms(paths, matrices)
        store = self.scene.store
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

    def clients(self) -> int:
        """How many browsers are connected to a server of ours (-1 if it cannot tell)."""
        if not self.check_server() or not self.batch:
            return -1
        try:
            return int(self._request(CLIENTS))
        except Exception:
            return -1

    # ----------------------------------------------------------------- meshcat's window API
    def open(self) -> Connection:
        """Open the live view in the default web browser."""
        if self.live and self.web_url:
            webbrowser.open(self.web_url, new=2)
        return self

    def wait(self, timeout: float | None = None) -> int:
        """Block until a browser is connected (a server of ours); returns how many are.

        Raises:
            ViewerError: not live, a server that cannot tell, or none connected in time.
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            count = self.clients()
            if count < 0:
                raise ViewerError("cannot wait for a browser: not connected to a server of ours")
            if count > 0:
                return count
            if deadline is not None and time.monotonic() > deadline:
                raise ViewerError(f"no browser connected to {self.web_url} within {timeout:g} s")
            time.sleep(0.1)

    def get_scene(self) -> str:
        """A self-contained HTML page of the scene (made locally, as meshcat's server does)."""
        return self.scene.html()

    def get_image(self):
        """Not offered: meshcat asks a connected browser for it, which may never answer.

        Raises:
            ViewerError: always; photograph the URL (or an HTML export) with a browser.
        """
        raise ViewerError(
            "get_image is not offered by avoidman's viewer: open the URL in a browser, or "
            "photograph an HTML export with headless Chromium"
        )

    def close(self, flush: bool = False) -> None:
        """Stop sending (after delivering what is pending, with ``flush``); local-only after."""
        if self.sender is not None:
            if flush and self.live:
                self.sender.flush(self.timeout)
            self.sender.stop()
        self.report(4)
        self.live = False


def open_connection(
    zmq_url: str | None, port: int | None, live: bool, timeout: float
) -> Connection:
    """A connection: local-only (``live=False``), to a running server (``zmq_url``) or to a new
    server of ours (:func:`~avoidman.viz.meshcat.server.start_server`, from ``port`` up).

    A server that cannot start warns (:class:`ViewerWarning`) and gives a local-only one.

    Raises:
        InputError: a port outside 1..65535.
    """
    if not live:
        return Connection(None, None, timeout)
    if zmq_url is not None:
        return Connection(zmq_url, None, timeout)
    try:
        proc, zmq_address, web_url = server.start_server(port)
    except ViewerError as error:
        conn = Connection(None, None, timeout)
        conn.failure = f"could not start a meshcat server ({error})"
        _warn(conn.failure, stacklevel=4)
        return conn
    # with its process known, a dead server is noticed at once, without waiting for timeout
    return Connection(zmq_address, web_url, timeout, server_proc=proc, batch=True)


def _warn(reason: str, stacklevel: int) -> None:
    warnings.warn(f"meshcat viewer: {reason}; going on headless", ViewerWarning, stacklevel)


class Sender:
    """The thread that feeds the meshcat server, so that the viewer never waits for it.

    Commands wait in one ordered table keyed by what they set — a node's transform, one of its
    properties — so that a newer command replaces an older one still waiting: the thread always
    sends the latest state of every node, however far the simulation runs ahead. Commands that
    cannot be merged (objects, deletions, animations) keep their own keys and their order.

    The thread takes the whole table at once and sends it pipelined (up to :attr:`WINDOW`
    requests in flight on a DEALER socket, which meshcat's REP server answers in order), so a
    frame costs one network round trip rather than one per node; a server this module started
    takes many commands per request (``BATCH``), so a frame is one request. A reply from
    someone else's server missing for ``timeout`` seconds, a ZeroMQ error or an exited server
    process of ours loses the connection (:meth:`Connection.lost`); the thread then ends and
    drops what is waiting. A server of ours that is slow to answer (busy sending a browser the
    scene on a loaded machine) is waited for as long as its process lives.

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

    def __init__(self, conn: Connection) -> None:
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
        SENDERS.add(self)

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
            SENDERS.discard(self)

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
                    # a server of ours is lost when its process exits; a busy one (a browser
                    # loading the scene on a loaded machine) is waited for, frames merging
                    if proc is None and time.monotonic() > deadline:
                        conn.lost(
                            f"lost the meshcat server at {conn.zmq_url} "
                            f"(no answer within {conn.timeout:g} s)"
                        )
                        return False
                socket.recv_multipart()
            conn.sent += requests[done][1]
            done += 1
        return True


SENDERS: weakref.WeakSet[Sender] = weakref.WeakSet()


@atexit.register
def _stop_senders() -> None:
    """No sender thread outlives the interpreter's own shutdown."""
    for sender in list(SENDERS):
        sender.stop(timeout=1.0)
