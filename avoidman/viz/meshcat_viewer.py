"""Live meshcat view of a robot, its avoidance ellipsoids, its scene and its path (issue 6)."""

from __future__ import annotations

import base64
import math
import os
import re
import selectors
import shutil
import subprocess
import sys
import tempfile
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
    from meshcat.animation import Animation, AnimationClip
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
# process is gone.
_SERVER_SCRIPT = r"""
import os, sys
import tornado.ioloop
from meshcat.servers import zmqserver

HOST = sys.argv[1]
web_port, zmq_port, parent = (int(a) for a in sys.argv[2:5])


class LoopbackBridge(zmqserver.ZMQWebSocketBridge):
    def make_app(self):
        app = super().make_app()
        listen = app.listen
        app.listen = lambda port, **kwargs: listen(port, address=HOST, **kwargs)
        return app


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
    or without a server (after a failure, or headless from the start). A failing server (a
    timeout or any ZeroMQ error) warns once and the connection goes on local-only.
    """

    def __init__(self, zmq_url: str | None, web_url: str | None, timeout: float) -> None:
        # ViewerWindow.__init__ would start a server and print; set its fields here instead.
        from meshcat.servers.tree import SceneTree

        self.server_proc = None
        self.zmq_url = zmq_url
        self.web_url = web_url
        self.zmq_socket = None
        self.timeout = float(timeout)
        self.tree = SceneTree()
        self.live = False
        self.failure: str | None = None
        self.sent = 0
        if zmq_url is not None:
            self.connect_zmq()
            self.live = True
            if web_url is None:
                try:
                    self.web_url = self.request_web_url()
                except Exception as error:
                    self.fail(f"no answer from the meshcat server at {zmq_url} ({error!r})")
                    return
                self.connect_zmq()  # as meshcat does: reconnect after asking for the URL

    def connect_zmq(self) -> None:
        if self.zmq_socket is not None:
            self.zmq_socket.close(linger=0)
        self.zmq_socket = self.context.socket(zmq.REQ)
        self.zmq_socket.setsockopt(zmq.LINGER, 0)
        self.zmq_socket.setsockopt(zmq.RCVTIMEO, int(self.timeout * 1000))
        self.zmq_socket.setsockopt(zmq.SNDTIMEO, int(self.timeout * 1000))
        self.zmq_socket.connect(self.zmq_url)

    def fail(self, reason: str) -> None:
        """Go local-only for good, with one warning."""
        if self.live:
            warnings.warn(
                f"meshcat viewer: {reason}; going on headless", ViewerWarning, stacklevel=4
            )
        self.live = False
        self.failure = reason
        if self.zmq_socket is not None:
            self.zmq_socket.close(linger=0)
            self.zmq_socket = None

    def send(self, command, *, local: bool = True, live: bool = True) -> None:
        data = command.lower()
        kind, path = data["type"], data["path"]
        packed = umsgpack.packb(data)
        if local:
            self._store(kind, path, packed)
        if live and self.live:
            if self.server_proc is not None and self.server_proc.poll() is not None:
                self.fail(f"the meshcat server exited (code {self.server_proc.returncode})")
                return
            try:
                self.zmq_socket.send_multipart([kind.encode(), path.encode(), packed])
                self.zmq_socket.recv()
                self.sent += 1
            except Exception as error:
                self.fail(f"lost the meshcat server at {self.zmq_url} ({error!r})")

    def _store(self, kind: str, path: str, packed: bytes) -> None:
        """Apply a command to the local tree exactly as meshcat's server does."""
        from meshcat.servers.tree import SceneTree, find_node

        entries = [p for p in path.split("/") if p]
        if kind == "delete":
            if entries:
                parent = find_node(self.tree, entries[:-1])
                parent.pop(entries[-1], None)
            else:
                self.tree = SceneTree()
            return
        node = find_node(self.tree, entries)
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

    def close(self) -> None:
        if self.zmq_socket is not None:
            self.zmq_socket.close(linger=0)
            self.zmq_socket = None
        self.live = False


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
        self.transforms: list[tuple[str, np.ndarray]] = []

    def __getitem__(self, path: str) -> _CollectorNode:
        return _CollectorNode(self, path)


class _CollectorNode:
    def __init__(self, owner: _Collector, path: str) -> None:
        self.owner = owner
        self.path = path

    def set_transform(self, matrix) -> None:
        self.owner.transforms.append((self.path, np.array(matrix, dtype=float)))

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
    visibility change where the kind changes). :meth:`display` drops updates that come faster
    than ``max_rate`` per second (it never sleeps), can record frames into a meshcat animation
    (:meth:`start_recording`) and never raises because of the viewer: a server that cannot start
    or stops answering warns once (:class:`ViewerWarning`) and the viewer goes on headless,
    still able to :meth:`export_html`.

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
        self._vis = meshcat.Visualizer(window=self._conn)
        self._sent_transforms: dict[str, np.ndarray] = {}
        self._visible: dict[str, bool] = {}
        self._overlay_transforms: dict[str, np.ndarray] = {}
        self._overlay_visible: dict[str, bool] = {}
        self._ghost_count = 0
        self._pending_ghosts = None
        self._pending_window = None
        self._window_ready = False
        self._camera_set = False
        self.camera: dict | None = None
        self._last_time = -math.inf
        self._last_q: np.ndarray | None = None
        self._last_analysis = None
        self._frame_extent: np.ndarray | None = None
        self._scene_points: dict[str, np.ndarray] = {}
        self._recording: _Recording | None = None
        self.animation: Animation | None = None
        self.frames_drawn = 0
        self.frames_dropped = 0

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
        conn = _Connection(zmq_address, web_url, timeout)
        conn.server_proc = proc  # a dead server is noticed at once, without waiting for timeout
        return conn

    @property
    def url(self) -> str | None:
        """The browser URL of the live view (None when headless)."""
        return self._conn.web_url if self._conn.live else None

    @property
    def live(self) -> bool:
        """Whether updates reach a meshcat server (False after a failure or with live=False)."""
        return self._conn.live

    @property
    def visualizer(self) -> meshcat.Visualizer:
        """The underlying ``meshcat.Visualizer`` (its root is ``/meshcat``)."""
        return self._vis

    @property
    def server_process(self) -> subprocess.Popen | None:
        """The meshcat server subprocess this viewer started (None when it connected to one)."""
        return self._server

    def close(self) -> None:
        """Stop the server this viewer started; the viewer is headless afterwards."""
        self._conn.close()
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

    def _set_transform(self, relative: str, matrix: np.ndarray) -> None:
        last = self._sent_transforms.get(relative)
        if last is None or not np.array_equal(last, matrix):
            self._sent_transforms[relative] = matrix
            self._send(SetTransform(matrix, self._path(relative)))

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
        points = [
            self._frame_extent
            if self._frame_extent is not None
            else np.asarray(self.robot.tip_positions(np.zeros(self.robot.n)), dtype=float)
        ]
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
        transforms, visible = self._frame(q, analysis)
        if due:
            for relative, matrix in transforms:
                self._set_transform(relative, matrix)
            for relative, flag in visible.items():
                self._set_visible(relative, flag)
            self._last_time = now
            self.frames_drawn += 1
            if not self._camera_set:
                self.fit_camera()
        if frame is not None:
            self._recording.add(frame, transforms, visible)
        return True

    def refresh(self) -> None:
        """Draw the last configuration again now, with the staged window and ghosts."""
        if self._last_q is not None:
            self.display(self._last_q, self._last_analysis, force=True)
        else:
            for relative, matrix in self._overlay_transforms.items():
                self._set_transform(relative, matrix)
            for relative, flag in self._overlay_visible.items():
                self._set_visible(relative, flag)

    def _frame(self, q: np.ndarray, analysis) -> tuple[list, dict]:
        """Transforms and visibility flags of one frame (nothing is sent here)."""
        transforms: list[tuple[str, np.ndarray]] = []
        visible: dict[str, bool] = {}
        if analysis is None and (self._show_ellipsoids or self._show_manipulability):
            analysis = analyze(self.robot, q)
        self._last_q, self._last_analysis = q.copy(), analysis
        tips = analysis.tips if analysis is not None else self.robot.tip_positions(q)
        tips = np.asarray(tips, dtype=float)
        transforms += self._robot_transforms(q, tips)
        n = self.robot.n
        if analysis is not None and self._show_ellipsoids:
            sigma, axes, rank = self._position_ellipsoids(
                analysis.M,
                analysis.tolerance,
                analysis.singular_values,
                analysis.axes,
                analysis.rank,
            )
            for i in range(n):
                kind = str(analysis.kind[i]) if rank[i] > 0 else "none"
                visible[f"avoidance/link_{i + 1}/complete"] = kind == "complete"
                visible[f"avoidance/link_{i + 1}/partial"] = kind == "partial"
                if rank[i] > 0:
                    matrix = self._ellipsoid(tips[i + 1], axes[i], sigma[i], rank[i])
                    transforms.append((f"avoidance/link_{i + 1}", matrix))
        if analysis is not None and self._show_manipulability:
            jac = analysis.jacobians
            sigma, axes, rank, _ = ns.avoidance_ellipsoids(jac, analysis.tolerance[..., None])
            sigma, axes, rank = self._position_ellipsoids(
                jac, analysis.tolerance, sigma, axes, rank
            )
            for i in range(n):
                visible[f"manipulability/link_{i + 1}"] = bool(rank[i] > 0)
                if rank[i] > 0:
                    matrix = self._ellipsoid(tips[i + 1], axes[i], sigma[i], rank[i])
                    transforms.append((f"manipulability/link_{i + 1}", matrix))
        corners = [tips]
        for relative, matrix in transforms:
            if relative.startswith(("avoidance/", "manipulability/")):
                corners.append(_CUBE_CORNERS @ matrix[:3, :3].T + matrix[:3, 3])
        self._frame_extent = np.vstack(corners)
        transforms += list(self._overlay_transforms.items())
        visible.update(self._overlay_visible)
        return transforms, visible

    def _position_ellipsoids(self, matrices, tolerance, sigma, axes, rank):
        """Ellipsoids of the position rows of the task (all of them for position tasks)."""
        if self._position_only:
            return sigma, axes, rank
        rows = matrices[..., self._position_rows, :]
        sigma, axes, rank, _ = ns.avoidance_ellipsoids(rows, np.asarray(tolerance)[..., None])
        return sigma, axes, rank

    def _ellipsoid(self, center, axes, sigma, rank) -> np.ndarray:
        rotation = shapes.embed_axes(axes, self._world_rows)
        radii = np.full(3, self.thickness)
        k = int(rank)
        radii[:k] = np.maximum(self.ellipsoid_scale * np.asarray(sigma[:k]), self.thickness)
        return shapes.ellipsoid_matrix(center, rotation, radii)

    def _robot_transforms(self, q: np.ndarray, tips: np.ndarray) -> list:
        if self._robot_viz is not None:
            collector = _Collector()
            viewer, self._robot_viz.viewer = self._robot_viz.viewer, collector
            try:
                self._robot_viz.display(self.robot.to_pinocchio(q))
            finally:
                self._robot_viz.viewer = viewer
            return collector.transforms
        radius = 0.01 * self.reach
        return [
            (f"robot/sticks/link_{i + 1}", shapes.segment_matrix(tips[i], tips[i + 1], radius))
            for i in range(self.robot.n)
        ]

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
        p = shapes.resample_polyline(shapes.as_points3(points, "points"), WINDOW_SEGMENTS + 1)
        radius = 0.006 * self.reach
        for k in range(WINDOW_SEGMENTS):
            self._overlay_transforms[f"window/seg_{k}"] = shapes.segment_matrix(
                p[k], p[k + 1], radius
            )
        self._overlay_visible["window"] = True

    def show_ghosts(self, configurations: Sequence | np.ndarray | None) -> None:
        """Stage ghost arms (translucent) at the given shapes, drawn with the next frame.

        Args:
            configurations: list of q (each (n,)) or an array (k, n); None or empty hides them.
        """
        if configurations is None or len(configurations) == 0:
            qs = np.zeros((0, self.robot.n))
        else:
            qs = self.robot.check_q(
                np.asarray(configurations, dtype=float).reshape(-1, self.robot.n)
            )
        tips = np.asarray(self.robot.tip_positions(qs), dtype=float) if len(qs) else None
        material = _material(COLOR_GHOST, opacity=0.35, emissive=0.0)
        while self._ghost_count < len(qs):
            for i in range(1, self.robot.n + 1):
                self._vis[f"ghosts/{self._ghost_count}/link_{i}"].set_object(
                    g.Cylinder(1.0, 1.0), material
                )
            self._ghost_count += 1
        radius = 0.008 * self.reach
        for k in range(self._ghost_count):
            shown = k < len(qs)
            self._overlay_visible[f"ghosts/{k}"] = shown
            if shown:
                for i in range(self.robot.n):
                    self._overlay_transforms[f"ghosts/{k}/link_{i + 1}"] = shapes.segment_matrix(
                        tips[k, i], tips[k, i + 1], radius
                    )

    # ------------------------------------------------------------------ recording and HTML
    def start_recording(self, fps: float = 30.0) -> None:
        """Record every frame drawn or due at ``fps`` into a meshcat animation.

        Frames are placed by the ``t`` given to :meth:`display` (simulation time) or else by the
        wall clock; at most one frame per 1/fps.
        """
        self._recording = _Recording(self._vis.path, _positive(fps, "fps"))
        self.animation = self._recording.animation

    @property
    def recording(self) -> bool:
        return self._recording is not None

    def stop_recording(self, play_live: bool = False) -> Animation | None:
        """End the recording; it goes into the exported HTML (and, with ``play_live``, the browser).

        Returns:
            The meshcat ``Animation`` (None if not recording).
        """
        if self._recording is None:
            return None
        animation = self._recording.animation
        self._recording = None
        self.animation = animation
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
            self._send(SetAnimation(self._recording.animation, play=True), live=False)
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self._vis.static_html(), encoding="utf-8")
        return path

    def static_html(self) -> str:
        """The self-contained HTML page of the current scene."""
        return self._vis.static_html()


class _Recording:
    """Keys of a meshcat animation, one frame per 1/fps, each value held until it changes."""

    def __init__(self, root: MeshcatPath, fps: float) -> None:
        self.root = root
        self.fps = float(fps)
        self.animation = Animation(default_framerate=self.fps)
        self.start_wall: float | None = None
        self.start_t: float | None = None
        self.last_frame = -1
        self._last: dict[tuple[str, str], tuple[int, object]] = {}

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

    def add(self, frame: int, transforms, visible) -> None:
        self.last_frame = frame
        for relative, matrix in transforms:
            position, quaternion, scale = shapes.decompose(matrix)
            self._key(frame, relative, "position", "vector3", position)
            self._key(frame, relative, "quaternion", "quaternion", quaternion)
            self._key(frame, relative, "scale", "vector3", scale)
        for relative, flag in visible.items():
            self._key(frame, relative, "visible", "boolean", bool(flag), initial=False)

    def _key(self, frame, relative, prop, jstype, value, initial=None) -> None:
        if not isinstance(value, bool):
            value = [round(float(v), 6) for v in value]
        path = self.root.append(relative)
        clip = self.animation.clips.get(path)
        if clip is None:
            clip = self.animation.clips[path] = AnimationClip(fps=self.fps)
        last = self._last.get((relative, prop))
        if last is None:
            if initial is not None and frame > 0:
                clip.set_property(0, prop, jstype, initial)
                last = (0, initial)
        if last is not None:
            last_frame, last_value = last
            if last_value == value:
                return
            if last_frame < frame - 1:  # hold the old value until just before the change
                clip.set_property(frame - 1, prop, jstype, last_value)
        clip.set_property(frame, prop, jstype, value)
        self._last[(relative, prop)] = (frame, value)


# ---------------------------------------------------------------------------- small helpers
def _positive(value, name: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive number, got {value!r}") from None
    if not math.isfinite(number) or number <= 0:
        raise ValueError(f"{name} must be a finite positive number, got {value!r}")
    return number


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
    if html or not viewer.live:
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
