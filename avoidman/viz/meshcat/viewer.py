"""The live meshcat view of a robot, its avoidance ellipsoids, its scene and its path."""

from __future__ import annotations

import math
import subprocess
import time
import weakref
from pathlib import Path

import meshcat
import numpy as np
from meshcat.animation import Animation
from meshcat.commands import SetAnimation

from ..._validation import check_nonnegative, check_positive
from ...analysis import AvoidanceAnalysis, analyze
from ...errors import InputError, ViewerError
from .camera_controls import CameraControls
from .delta import Delta
from .objects import draw_path, draw_scene
from .overlays import Overlays
from .pacing import Pacer
from .recording import DEFAULT_BUDGET, Recording
from .robot_layer import RobotLayer, default_scale
from .server import stop_process
from .transport import open_connection

THICKNESS_FRACTION = 0.006
"""Semi-axis drawn for a missing ellipsoid axis, as a fraction of the arm's reach."""


class Viewer(CameraControls):
    r"""A meshcat view of a robot with the avoidance ellipsoid at every link tip.

    The scene graph below ``/meshcat``: ``robot`` (the URDF's geometry, translucent, or
    sticks), ``avoidance/link_i/{complete,partial}`` and ``manipulability/link_i`` (the
    ellipsoids, :class:`~avoidman.viz.meshcat.robot_layer.RobotLayer`: docs/theory.md §2),
    ``scene`` (working objects and shells, :meth:`show_scene`), ``path``, ``window`` and
    ``ghosts`` (:meth:`show_path`, :meth:`show_window`, :meth:`show_ghosts`) and ``objects``
    (posed objects and translucent regions, :meth:`add_object` and :meth:`set_pose`). Colours:
    :data:`~avoidman.viz.meshcat.style.LEGEND`.

    Each ellipsoid is one unit sphere created once; a frame only sends the transforms that
    changed (and a visibility change where a kind changes), computed for all nodes in a few
    numpy passes. :meth:`display` drops updates that come faster than ``max_rate`` per second
    and never waits for the server: a sender thread delivers the newest state of every node.
    With :meth:`pace` it holds simulated time to the wall clock. It can record frames into a
    meshcat animation within a frame budget (:meth:`start_recording`) and never raises because
    of the server: one that cannot start or stops answering warns once
    (:class:`ViewerWarning`) and the viewer goes on headless, still able to
    :meth:`export_html`.

    Args:
        robot: a loaded :class:`~avoidman.kinematics.Robot`.
        zmq_url: connect to this running meshcat server instead of starting one.
        open_browser: open the URL in the default web browser.
        port: first web port to try for a new server (default 7000, then upwards).
        ellipsoid_scale: drawn length per unit of singular value (metres per m/s per rad/s);
            None: :func:`~avoidman.viz.meshcat.robot_layer.default_scale` of the robot.
        show_ellipsoids: draw the avoidance ellipsoids.
        show_manipulability: also draw the manipulability ellipsoids of J_i.
        max_rate: most updates per second sent by :meth:`display` (None: no limit).
        live: start or connect to a server; ``False`` keeps the scene locally only (for HTML).
        thickness: semi-axis of missing axes in metres (default ``THICKNESS_FRACTION`` · reach).
        timeout: seconds to wait for the server before it counts as lost.
        quiet: do not print the URL.

    Raises:
        InputError: a non-positive ``ellipsoid_scale``, ``max_rate``, ``thickness`` or
            ``timeout``, or a port outside 1..65535.
    """

    def __init__(
        self,
        robot,
        *,
        zmq_url: str | None = None,
        open_browser: bool = False,
        port: int | None = None,
        ellipsoid_scale: float | None = None,
        show_ellipsoids: bool = True,
        show_manipulability: bool = False,
        max_rate: float | None = 30.0,
        live: bool = True,
        thickness: float | None = None,
        timeout: float = 5.0,
        quiet: bool = False,
    ) -> None:
        if max_rate is not None:
            check_positive(max_rate, "max_rate")
        check_positive(timeout, "timeout")
        self.robot = robot
        self.max_rate = None if max_rate is None else float(max_rate)
        self._interval = 0.0 if max_rate is None else 1.0 / float(max_rate)
        home = np.asarray(robot.tip_positions(np.zeros(robot.n)), dtype=float)
        self.reach = float(np.sum(np.linalg.norm(np.diff(home, axis=0), axis=1))) or 1.0
        self.ellipsoid_scale = (
            default_scale(robot, self.reach)
            if ellipsoid_scale is None
            else check_positive(ellipsoid_scale, "ellipsoid_scale")
        )
        self.thickness = (
            THICKNESS_FRACTION * self.reach
            if thickness is None
            else check_positive(thickness, "thickness")
        )
        self._conn = open_connection(zmq_url, port, live, timeout)
        self._server: subprocess.Popen | None = self._conn.server_proc
        # the server this viewer started ends with the viewer at the latest
        self._finalizer = (
            None if self._server is None else weakref.finalize(self, stop_process, self._server)
        )
        if self._conn.sender is not None:  # the sender thread ends with the viewer at the latest
            weakref.finalize(self, self._conn.sender.stop)
        self._vis = meshcat.Visualizer(window=self._conn)
        self._delta = Delta(self._conn, self._vis.path)
        self._pending_ghosts = None
        self._pending_window = None
        self._camera_set = False
        self.camera: dict | None = None
        self._last_time = -math.inf
        self._last_q: np.ndarray | None = None
        self._last_analysis = None
        self._extent: tuple[np.ndarray, list[np.ndarray]] | None = None  # tips, ellipsoids
        self._scene_points: dict[str, np.ndarray] = {}
        self._recording: Recording | None = None
        self._animation: Animation | None = None
        self.pacer: Pacer | None = None
        """The :class:`~avoidman.viz.meshcat.pacing.Pacer` of :meth:`pace` (None: no pacing)."""
        self.frames_drawn = 0
        self.frames_dropped = 0

        self._overlays = Overlays(self._vis, robot, self.reach)
        self._world = None
        self.set_background()
        # aim the camera before any geometry, so that a browser loading a heavy scene gets the
        # camera first; the first display() aims it again at the shape it shows
        self.fit_camera(home)
        self._camera_set = False
        self._layer = RobotLayer(self._vis, robot, self.ellipsoid_scale, self.thickness, self.reach)
        self._show_ellipsoids = True
        self._show_manipulability = True
        self.show_ellipsoids = show_ellipsoids
        self.show_manipulability = show_manipulability
        if self.url is not None and not quiet:
            print(f"meshcat: {self.url}", flush=True)
        if open_browser:
            self._conn.open()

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

        Returns whether the view is live and up to date; a server lost meanwhile warns (once)
        and gives False.

        Args:
            timeout: seconds to wait at most (None: until done; each reply still counts as lost
                after the viewer's ``timeout``).
        """
        return self._conn.flush(timeout)

    def serve(self, seconds: float | None = None) -> None:
        """Keep serving the view (for ``seconds``, or until Ctrl-C with None).

        Raises:
            InputError: a negative or non-finite ``seconds``.
            ViewerError: the view is not live, or its server stopped meanwhile.
            KeyboardInterrupt: Ctrl-C (the caller decides what it means).
        """
        if seconds is not None:
            seconds = check_nonnegative(seconds, "seconds")
        self._check_serving()
        self.flush(self._conn.timeout)
        deadline = None if seconds is None else time.monotonic() + seconds
        while deadline is None or time.monotonic() < deadline:
            step = 0.2 if deadline is None else min(0.2, max(deadline - time.monotonic(), 0.0))
            time.sleep(step)
            self._check_serving()

    def _check_serving(self) -> None:
        proc = self._server
        if proc is not None and proc.poll() is not None:
            reason = f"the meshcat server exited (code {proc.returncode})"
            self._conn.end(reason)  # said by the error, not by a warning too
            raise ViewerError(f"{reason} while serving the view")
        if not self._conn.live:
            raise ViewerError(f"the meshcat view is not live ({self._conn.failure or 'headless'})")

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

    def _path(self, relative: str):
        return self._vis.path.append(relative)

    # ------------------------------------------------------------------ visibility
    @property
    def show_ellipsoids(self) -> bool:
        """Whether the avoidance ellipsoids are drawn (settable)."""
        return self._show_ellipsoids

    @show_ellipsoids.setter
    def show_ellipsoids(self, value: bool) -> None:
        self._show_ellipsoids = bool(value)
        self._delta.visible("avoidance", self._show_ellipsoids)

    @property
    def show_manipulability(self) -> bool:
        """Whether the manipulability ellipsoids are drawn (settable)."""
        return self._show_manipulability

    @show_manipulability.setter
    def show_manipulability(self, value: bool) -> None:
        self._show_manipulability = bool(value)
        self._delta.visible("manipulability", self._show_manipulability)

    # ------------------------------------------------------------------ inspection
    def node_transform(self, relative: str) -> np.ndarray | None:
        """The last transform (4, 4) sent for a node below ``/meshcat`` (e.g. ``avoidance/link_2``).

        Read from the viewer's local mirror of the scene, which matches what the server holds.
        """
        return self._conn.scene.transform(self._path(relative).entries)

    def node_visible(self, relative: str) -> bool:
        """Whether a node below ``/meshcat`` is visible by its own last visibility setting."""
        return self._conn.scene.visible(self._path(relative).entries)

    def node_has_object(self, relative: str) -> bool:
        """Whether a node below ``/meshcat`` holds geometry."""
        return self._conn.scene.has_object(self._path(relative).entries)

    # ------------------------------------------------------------------ frames
    def pace(self, speed: float | None = 1.0) -> None:
        """Hold the ``t`` given to :meth:`display` to the wall clock at ``speed`` times real time.

        ``display(q, t=...)`` then sleeps until the wall clock catches up with ``t``
        (:class:`~avoidman.viz.meshcat.pacing.Pacer`); ``speed=None`` stops pacing.

        Raises:
            InputError: a speed that is not a finite positive number.
        """
        self.pacer = None if speed is None else Pacer(speed)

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
        """Show the robot at q with its ellipsoids (and the staged window, ghosts and objects).

        It returns at once (or, paced, when the wall clock reaches ``t``): the frame goes to
        the local scene (and the recording), and a sender thread delivers the newest state to
        the server when it can (see :meth:`flush`).

        Args:
            q: (n,) configuration.
            analysis: ``analyze(robot, q)`` if already computed (else computed when needed).
            t: simulation time in seconds, to place the frame in a recording and to pace it
                (default: the wall clock since :meth:`start_recording`).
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
            raise InputError(
                f"must be one configuration of shape ({self.robot.n},), got {q.shape}", name="q"
            )
        if self.pacer is not None and t is not None:
            self.pacer.wait(t)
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
            self._delta.transforms(paths, matrices)
            for relative, flag in visible.items():
                self._delta.visible(relative, flag)
            self._last_time = now
            self.frames_drawn += 1
            if not self._camera_set:
                self.fit_camera()
        if frame is not None:
            self._recording.add(frame, paths, matrices, visible)
        return True

    def refresh(self) -> None:
        """Draw the last configuration again now, with the staged window, ghosts and objects."""
        if self._last_q is not None:
            self.display(self._last_q, self._last_analysis, force=True)
            return
        paths, matrices = self._overlays.frame()
        self._delta.transforms(paths, matrices)
        for relative, flag in self._overlays.visible.items():
            self._delta.visible(relative, flag)

    def _frame(self, q: np.ndarray, analysis) -> tuple[tuple[str, ...], np.ndarray, dict]:
        """Node paths, their transforms (k, 4, 4) and visibility flags of one frame (not sent)."""
        if analysis is None and (self._show_ellipsoids or self._show_manipulability):
            analysis = analyze(self.robot, q)
        self._last_q, self._last_analysis = q.copy(), analysis
        paths, matrices, visible, tips, ellipsoids = self._layer.frame(
            q, analysis, self._show_ellipsoids, self._show_manipulability
        )
        self._extent = (tips, ellipsoids)
        overlay_paths, overlay_matrices = self._overlays.frame()
        if overlay_paths:
            paths = paths + overlay_paths
            matrices = np.concatenate([matrices, overlay_matrices])
        visible.update(self._overlays.visible)
        return paths, matrices, visible

    # ------------------------------------------------------------------ scene and overlays
    def show_scene(self, scene) -> None:
        """Draw the working objects of a scene and their potential shells (translucent).

        See :func:`~avoidman.viz.meshcat.objects.draw_scene` for what a scene may hold.

        Raises:
            TypeError: an object of no drawable kind.
        """
        self._scene_points["scene"] = draw_scene(self._vis, scene, 2.0 * self.thickness, self.reach)

    def show_world(self, scene, t: float = 0.0, window=None) -> None:
        """Stage a (possibly moving) world at time t, drawn with the next frame.

        The first call for a scene draws what stands still and sets up the rest
        (:class:`~avoidman.viz.meshcat.world.WorldView`); every call poses the moving objects at
        their true time-t poses, highlights what ``window`` (the controller's camera window at
        t) sees, and draws its field of view translucent.

        Args:
            scene: a :class:`~avoidman.scene.Scene` or :class:`~avoidman.scene.DynamicScene`.
            t: the time (s).
            window: a :class:`~avoidman.sim.PreviewWindow` at t, or None (no field of view, no
                highlight).
        """
        from .world import WorldView

        if self._world is None or self._world.scene is not scene:
            self._world = WorldView(self, scene)
        self._world.update(float(t), window)

    def show_path(self, points) -> None:
        """Draw the desired end-effector path, points (k, 3) or planar (k, 2), as a line."""
        self._scene_points["path"] = draw_path(self._vis, points)

    def show_window(self, points) -> None:
        """Stage the part of the path inside the camera window, drawn with the next frame.

        Args:
            points: (k, 3) or (k, 2) points along the window's stretch of path; None or fewer
                than 2 points hides the window.
        """
        self._overlays.show_window(points)

    def show_ghosts(self, configurations) -> None:
        """Stage ghost arms (translucent) at the given shapes, drawn with the next frame.

        Args:
            configurations: list of q (each (n,)) or an array (k, n); None or empty hides them.
        """
        self._overlays.show_ghosts(configurations)

    def add_object(self, name: str, geometry, color: int, opacity: float = 1.0) -> str:
        """Create an object (a moving obstacle, a translucent region) posed by :meth:`set_pose`.

        See :meth:`~avoidman.viz.meshcat.overlays.Overlays.add_object`.
        """
        return self._overlays.add_object(name, geometry, color, opacity)

    def set_pose(self, name: str, pose=None, visible: bool = True) -> None:
        """Stage an object's pose (4, 4) and visibility, drawn (and recorded) with the next frame.

        See :meth:`~avoidman.viz.meshcat.overlays.Overlays.set_pose`.
        """
        self._overlays.set_pose(name, pose, visible)

    # ------------------------------------------------------------------ recording and HTML
    def start_recording(self, fps: float = 30.0, budget: int = DEFAULT_BUDGET) -> None:
        """Record every frame drawn or due at ``fps`` into a meshcat animation.

        Frames are placed by the ``t`` given to :meth:`display` (simulation time) or else by the
        wall clock; at most one frame per 1/fps, at most ``budget`` frames (a longer run is
        recorded at a halved rate, again and again: :class:`~avoidman.viz.meshcat.recording.
        Recording`). The meshcat ``Animation`` is built when asked for (:attr:`animation`,
        :meth:`stop_recording`, :meth:`export_html`).

        Raises:
            InputError: a non-positive ``fps`` or a budget below 2.
        """
        self._recording = Recording(self._vis.path, fps, budget)

    @property
    def recording(self) -> Recording | None:
        """The recording under way (None when not recording)."""
        return self._recording

    @property
    def animation(self) -> Animation | None:
        """The recording as a meshcat ``Animation``: so far while recording, else the last one."""
        if self._recording is not None:
            return self._recording.animation()
        return self._animation

    def stop_recording(self, play_live: bool = False) -> Animation | None:
        """End the recording; it goes into the exported HTML (and, with ``play_live``, to the
        server, which then serves it to every browser that connects: meshcat's animation
        controls replay it).

        Returns:
            The meshcat ``Animation`` (None if not recording).
        """
        if self._recording is None:
            return None
        recording, self._recording = self._recording, None
        self._send(SetAnimation(recording.array_animation(), play=True), live=play_live)
        self._animation = recording.animation()
        return self._animation

    def export_html(self, path) -> Path:
        """Write the scene (and the recording, if any) as one self-contained HTML file.

        It embeds meshcat's viewer script and the scene, so it opens offline from disk. A
        recording still running is included as recorded so far.

        Returns:
            The path written.
        """
        if self._recording is not None:
            self._send(SetAnimation(self._recording.array_animation(), play=True), live=False)
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self.static_html(), encoding="utf-8")
        return path

    def static_html(self) -> str:
        """The self-contained HTML page of the current scene."""
        return self._vis.static_html()
