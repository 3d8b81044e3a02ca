"""Browser test of the meshcat viewer: headless Chromium shows the ellipsoid colours where expected.

Skipped only when Chromium is missing and ``CI`` is not set; in CI a missing browser fails.
"""

from __future__ import annotations

import math
import os

import matplotlib.colors
import matplotlib.image
import numpy as np
import pytest
from chromium import color_mask, find_chromium, snapshot

import avoidman as am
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


def test_partial_discs_only_on_the_pa10(chromium, tmp_path):
    robot = am.load_robot("pa10")
    analysis = am.analyze(robot, PA10_Q)
    assert "partial" in set(analysis.kind) and "complete" not in set(analysis.kind)
    with Viewer(robot, quiet=True, ellipsoid_scale=3.0) as viewer:
        viewer.display(PA10_Q, analysis, force=True)
        image = _image(snapshot(viewer, tmp_path / "pa10.png", browser=chromium))
    assert color_mask(image, COLOR_PARTIAL).sum() > PRESENT
    assert color_mask(image, COLOR_COMPLETE).sum() < ABSENT
