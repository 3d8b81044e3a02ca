"""Browser test of the meshcat viewer: headless Chromium shows the ellipsoid colours where expected.

Skipped only when Chromium is missing and ``CI`` is not set; in CI a missing browser fails.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

import matplotlib.colors
import matplotlib.image
import numpy as np
import pytest
from chromium import color_mask, find_chromium, screenshot, snapshot

import avoidman as am
from avoidman.kinematics import robots_directory
from avoidman.viz.meshcat import COLOR_COMPLETE, COLOR_PARTIAL, Viewer

SIZE = (1024, 768)
PLANAR_Q = np.full(4, 0.4)  # link 1 partial (segment), link 2 complete, link 3 partial, link 4 none
PA10_Q = np.array([0.0, 0.5, 0.0, 1.2, 0.0, 0.8, 0.0])  # partial discs only
PRESENT = 400  # pixels of a colour that count as "drawn" (the shapes cover thousands)
ABSENT = 60  # stray pixels allowed (anti-aliased edges of meshcat's green y axis)


@pytest.fixture(scope="module")
def chromium():
    browser = find_chromium()
    if browser is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed (required in CI; .ci/run installs it)")
        pytest.skip("chromium is not installed")
    return browser


@pytest.fixture(scope="module")
def planar_shots(chromium, tmp_path_factory):
    """Screenshots of planar4: live and exported, with and without the ellipsoids."""
    out = tmp_path_factory.mktemp("browser")
    robot = am.load_robot("planar4")
    analysis = am.analyze(robot, PLANAR_Q)
    assert list(analysis.kind) == ["partial", "complete", "partial", "none"]
    shots = {}
    with Viewer(robot, quiet=True) as viewer:
        viewer.display(PLANAR_Q, analysis, force=True)
        camera = dict(viewer.camera)
        shots["live"] = snapshot(viewer, out / "live.png", browser=chromium)
        shots["html"] = snapshot(viewer, out / "html.png", html=True, browser=chromium)
        viewer.show_ellipsoids = False
        viewer.display(PLANAR_Q, analysis, force=True)
        shots["live-bare"] = snapshot(viewer, out / "live-bare.png", browser=chromium)
        shots["html-bare"] = snapshot(viewer, out / "html-bare.png", html=True, browser=chromium)
    print("screenshots:", *shots.values())
    return shots, camera, analysis


def _image(path) -> np.ndarray:
    image = matplotlib.image.imread(str(path))
    assert image.shape[:2] == (SIZE[1], SIZE[0])
    return image


def _project(points: np.ndarray, camera: dict) -> np.ndarray:
    """Pixel coordinates (k, 2) of world points seen by meshcat's perspective camera."""
    position, target = camera["position"], camera["target"]
    forward = (target - position) / np.linalg.norm(target - position)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    d = np.asarray(points, dtype=float) - position
    depth = d @ forward
    half = math.tan(math.radians(camera["fov_degrees"]) / 2.0)
    x = (d @ right) / (depth * half * SIZE[0] / SIZE[1])
    y = (d @ up) / (depth * half)
    return np.column_stack([(x + 1) / 2 * SIZE[0], (1 - y) / 2 * SIZE[1]])


def _pixels(mask: np.ndarray) -> np.ndarray:
    rows, cols = np.nonzero(mask)
    return np.column_stack([cols, rows]).astype(float)


@pytest.mark.parametrize("source", ["live", "html"])
def test_ellipsoid_colours_appear_at_their_link_tips(planar_shots, source):
    shots, camera, analysis = planar_shots
    _assert_planar_colours(_image(shots[source]), camera, analysis)


def test_live_view_shows_the_last_of_a_burst_of_frames(chromium, tmp_path):
    """Frames sent faster than the server takes them are merged; the last one is drawn."""
    robot = am.load_robot("planar4")
    analysis = am.analyze(robot, PLANAR_Q)
    with Viewer(robot, quiet=True, max_rate=None) as viewer:
        for k in range(80):
            viewer.display(PLANAR_Q + 0.4 * np.sin(0.2 * k + np.arange(4)), force=True)
        viewer.display(PLANAR_Q, analysis, force=True)
        viewer.fit_camera()
        camera = dict(viewer.camera)
        image = _image(snapshot(viewer, tmp_path / "burst.png", browser=chromium))
    _assert_planar_colours(image, camera, analysis)


def _assert_planar_colours(image, camera, analysis) -> None:
    tips = _project(analysis.tips, camera)
    green = _pixels(color_mask(image, COLOR_COMPLETE))
    magenta = _pixels(color_mask(image, COLOR_PARTIAL))
    assert len(green) > PRESENT and len(magenta) > PRESENT
    # the complete ellipse surrounds the tip of link 2, the partial segments those of links 1, 3
    reach = np.linalg.norm(tips[2] - tips[1])
    assert np.linalg.norm(np.median(green, axis=0) - tips[2]) < 0.15 * reach
    nearest = np.argmin(np.linalg.norm(magenta[:, None, :] - tips[None, 1:, :], axis=2), axis=1)
    assert set(np.unique(nearest + 1)) == {1, 3}
    for link in (1, 3):
        assert np.sum(nearest + 1 == link) > PRESENT / 4


@pytest.mark.parametrize("source", ["live-bare", "html-bare"])
def test_no_ellipsoid_colours_without_ellipsoids(planar_shots, source):
    shots, _, _ = planar_shots
    image = _image(shots[source])
    assert color_mask(image, COLOR_COMPLETE).sum() < ABSENT
    assert color_mask(image, COLOR_PARTIAL).sum() < ABSENT
    # the robot itself is still there: its links are far from the background grey
    assert (matplotlib.colors.rgb_to_hsv(image[..., :3])[..., 1] > 0.45).sum() > 2000


PA10_MIN_PARTIAL = 2000
"""Magenta pixels the PA10's discs must show at PA10_Q (2838 measured with the translucent robot
and the default scale; 952 when the opaque links hid them at scale 1)."""


def test_pa10_discs_show_through_its_links_in_the_default_view(chromium, tmp_path):
    robot = am.load_robot("pa10")
    analysis = am.analyze(robot, PA10_Q)
    assert "partial" in set(analysis.kind) and "complete" not in set(analysis.kind)
    with Viewer(robot, live=False) as viewer:  # the default scale, camera and materials
        viewer.display(PA10_Q, analysis, force=True)
        image = _image(snapshot(viewer, tmp_path / "pa10.png", html=True, browser=chromium))
    assert color_mask(image, COLOR_PARTIAL).sum() > PA10_MIN_PARTIAL
    assert color_mask(image, COLOR_COMPLETE).sum() < ABSENT


BUNDLED = sorted(p.stem for p in robots_directory().glob("*.urdf"))


@pytest.mark.parametrize("name", BUNDLED)
def test_every_bundled_robot_shows_its_ellipsoids_by_default(chromium, tmp_path, name):
    robot = am.load_robot(name)
    rng = np.random.default_rng(7)
    low = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    high = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    q = rng.uniform(0.8 * low, 0.8 * high)
    analysis = am.analyze(robot, q)
    assert np.any(analysis.rank > 0)
    with Viewer(robot, live=False) as viewer:
        viewer.display(q, analysis, force=True)
        image = _image(snapshot(viewer, tmp_path / f"{name}.png", html=True, browser=chromium))
    shown = color_mask(image, COLOR_COMPLETE).sum() + color_mask(image, COLOR_PARTIAL).sum()
    assert shown > PRESENT * int(np.sum(analysis.rank > 0)) / 2


# ------------------------------------------------------------------------- the demo, watched live
LIVE_SIZE = (800, 600)


class _Lines:
    """A process's output lines as they come, read by a thread, with their arrival times."""

    def __init__(self, stream) -> None:
        self.lines: list[tuple[float, str]] = []
        self._thread = threading.Thread(target=self._read, args=(stream,), daemon=True)
        self._thread.start()

    def _read(self, stream) -> None:
        for line in stream:
            self.lines.append((time.monotonic(), line))

    def wait_for(self, marker: str, timeout: float = 240.0) -> tuple[float, str]:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for when, line in list(self.lines):
                if marker in line:
                    return when, line
            if not self._thread.is_alive():
                break
            time.sleep(0.1)
        text = "".join(line for _, line in self.lines)
        raise AssertionError(f"no {marker!r} in the demo's output: {text!r}")


def _ellipsoid_pixels(image) -> np.ndarray:
    return color_mask(image, COLOR_COMPLETE) | color_mask(image, COLOR_PARTIAL)


def _sigint_default() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _live_shot(url, path, chromium, demo, patience: float = 240.0) -> tuple[np.ndarray, int]:
    """A screenshot of the live page once it shows the arm, and the real milliseconds it took.

    The URL is printed before the first frame (a cold start may still be compiling) and a
    loaded machine slows the page's loading over its websocket, so the shot is tried again,
    each time giving the page twice as long (8 s, 16 s, 32 s), until the arm is drawn or
    ``patience`` seconds have passed; a demo that has exited fails the test with its output."""
    deadline = time.monotonic() + patience
    wall_ms = 8000
    while True:
        image = matplotlib.image.imread(
            str(screenshot(url, path, size=LIVE_SIZE, wall_ms=wall_ms, browser=chromium))
        )
        assert image.shape[:2] == (LIVE_SIZE[1], LIVE_SIZE[0])
        drawn = _ellipsoid_pixels(image).sum()
        if drawn > PRESENT / 2:
            return image, wall_ms
        if demo.poll() is not None:
            pytest.fail(f"the demo exited ({demo.returncode}) with the page empty:\n{_tail(demo)}")
        if time.monotonic() > deadline:
            pytest.fail(
                f"{url} showed {drawn} ellipsoid pixels after {patience:.0f} s of shots "
                f"(the last held {wall_ms / 1000:.0f} s; the demo is running; see {path})"
            )
        wall_ms = min(2 * wall_ms, 32000)


def _tail(process) -> str:
    """The last lines a finished process wrote to its standard error."""
    try:
        _, stderr = process.communicate(timeout=10)
    except (subprocess.TimeoutExpired, ValueError):
        return "(its standard error could not be read)"
    return (stderr or "")[-4000:]


def test_a_browser_watches_the_demo_move_and_the_held_replay_answers(chromium, tmp_path):
    """Chromium connects to a running ``avoidman demo`` (paced at a quarter of real time: 200 s) twice,
    seconds apart: the arm's ellipsoids are elsewhere; after the run the held view answers."""
    out = tmp_path / "demo"
    demo = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "avoidman",
            "demo",
            "--out",
            str(out),
            "--quiet",
            "--hold",
            "300",
            "--speed",
            "0.25",
        ],
        cwd=Path(__file__).resolve().parents[1],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # Ctrl-C as in a terminal: a test run started in the background of a non-interactive
        # shell has SIGINT ignored, and the demo would inherit that and never stop on it
        preexec_fn=_sigint_default,
    )
    try:
        output = _Lines(demo.stdout)
        url = output.wait_for("meshcat: http://127.0.0.1:")[1].split()[-1]
        first, wall_ms = _live_shot(url, tmp_path / "first.png", chromium, demo)
        a = _ellipsoid_pixels(first)  # the arm is drawn (else _live_shot fails)
        # later screenshots until the ellipsoids are elsewhere (a loaded machine slows every
        # step); the run (200 s of paced motion) must still be going when the motion is seen
        for attempt in range(12):
            time.sleep(3.0)
            later = screenshot(
                url,
                tmp_path / f"later{attempt}.png",
                size=LIVE_SIZE,
                wall_ms=wall_ms,
                browser=chromium,
            )
            b = _ellipsoid_pixels(matplotlib.image.imread(str(later)))
            moved = a ^ b
            if b.sum() > PRESENT / 2 and moved.sum() > PRESENT / 2:
                break
            if b.sum() <= PRESENT / 2:  # the page had not loaded: give it longer
                wall_ms = min(2 * wall_ms, 32000)
        done = time.monotonic()
        assert b.sum() > PRESENT / 2  # the arm is drawn in both
        assert moved.sum() > PRESENT / 2, "the ellipsoids did not move in 12 screenshots"
        ended, _ = output.wait_for(
            "wrote ", timeout=600.0
        )  # the run's end: after the moving screenshot
        assert ended > done, "the run ended before its motion was seen"
        rows, cols = np.nonzero(moved)  # where the pictures differ is where the arm is
        box = np.nonzero(a | b)
        assert box[0].min() <= np.median(rows) <= box[0].max()
        assert box[1].min() <= np.median(cols) <= box[1].max()
        _, held = output.wait_for("serving the recorded run at")
        assert url in held
        with urllib.request.urlopen(url, timeout=10) as page:
            assert page.status == 200 and b"MeshCat" in page.read()
        # a new page loads the whole recorded run over the websocket, which on a loaded machine
        # takes longer than any fixed virtual-time budget: real time, as for the live shots
        _live_shot(url, tmp_path / "held.png", chromium, demo)  # fails unless the arm is drawn
        demo.send_signal(signal.SIGINT)
        try:
            _, stderr = demo.communicate(timeout=180)
        except subprocess.TimeoutExpired:  # a hang: every thread's stack (avoidman's SIGUSR1)
            demo.send_signal(signal.SIGUSR1)
            time.sleep(3.0)
            demo.kill()
            _, stderr = demo.communicate(timeout=30)
            pytest.fail(
                f"the demo did not exit within 180 s of Ctrl-C; its stacks:\n{stderr[-6000:]}"
            )
    finally:
        if demo.poll() is None:
            demo.kill()
            demo.wait()
    assert demo.returncode == 0, stderr
    assert (out / "replay.html").stat().st_size > 100_000
    print("screenshots:", *sorted(tmp_path.glob("*.png")))
