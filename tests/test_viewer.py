"""Tests of the meshcat viewer: ellipsoid transforms, cheap updates, rate limit, failures, HTML."""

from __future__ import annotations

import argparse
import os
import re
import socket
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import avoidman as am
from avoidman.cli import view as view_cli
from avoidman.errors import ViewerError
from avoidman.scene import Box, Polygon, PotentialShells, Scene, Sphere
from avoidman.viz.meshcat import WINDOW_SEGMENTS, Viewer, ViewerWarning, encoder, shapes
from avoidman.viz.meshcat import server as server_module

PLANAR_Q = np.full(4, 0.4)  # ranks 1, 2, 1, 0: partial, complete, partial, none
PA10_Q = np.array([0.0, 0.5, 0.0, 1.2, 0.0, 0.8, 0.0])


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _port(url: str) -> int:
    return int(re.search(r":(\d+)/", url).group(1))


class _Counter:
    """Counts the commands a viewer stores, by type."""

    def __init__(self, viewer: Viewer) -> None:
        self.kinds: list[str] = []
        scene = viewer._conn.scene
        store = scene.store

        def counting(kind, path, packed):
            self.kinds.append(kind)
            store(kind, path, packed)

        scene.store = counting

    def count(self, kind: str) -> int:
        return self.kinds.count(kind)


# ------------------------------------------------------------------------- server and failures
def test_server_listens_on_loopback_only(planar4):
    with Viewer(planar4, quiet=True) as viewer:
        assert viewer.url.startswith("http://127.0.0.1:")
        assert viewer._conn.zmq_url.startswith("tcp://127.0.0.1:")
        table = Path("/proc/net/tcp")
        if not table.exists():
            pytest.skip("no /proc/net/tcp to inspect the listening sockets")
        port = _port(viewer.url)
        listening = [
            line.split()[1]
            for line in table.read_text().splitlines()[1:]
            if line.split()[3] == "0A" and int(line.split()[1].split(":")[1], 16) == port
        ]
        assert listening == ["0100007F:" + f"{port:04X}"]
        v6 = Path("/proc/net/tcp6")
        if v6.exists():
            assert not any(
                line.split()[3] == "0A" and int(line.split()[1].split(":")[1], 16) == port
                for line in v6.read_text().splitlines()[1:]
            )


def test_busy_port_moves_to_the_next_free_one(planar4):
    busy = socket.socket()
    busy.bind(("127.0.0.1", 0))
    busy.listen()
    port = busy.getsockname()[1]
    try:
        with Viewer(planar4, port=port, quiet=True) as viewer:
            assert viewer.live
            assert _port(viewer.url) > port
    finally:
        busy.close()


def test_prints_the_url_once(planar4, capsys):
    with Viewer(planar4) as viewer:
        for k in range(3):
            viewer.display(PLANAR_Q + 0.01 * k, force=True)
        out = capsys.readouterr().out
    assert out.count("meshcat: http://127.0.0.1:") == 1
    assert f"meshcat: {viewer._conn.web_url}" in out


def test_connects_to_a_running_server(planar4):
    with Viewer(planar4, quiet=True) as first:
        second = Viewer(planar4, zmq_url=first._conn.zmq_url, quiet=True)
        assert second.live and second.url == first.url
        assert second.display(PLANAR_Q, force=True) and second.live
        second.start_recording()
        second.display(PLANAR_Q + 0.1, t=0.0)
        second.stop_recording(play_live=True)
        assert second.live
        second.close()
        assert second.server_process is None and first.live


def test_server_stops_when_its_parent_dies():
    code = (
        "import time, avoidman as am\n"
        "from avoidman.viz.meshcat import Viewer\n"
        "v = Viewer(am.load_robot('planar4'), quiet=True)\n"
        "print(v.server_process.pid, flush=True)\n"
        "time.sleep(60)\n"
    )
    parent = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    server = int(parent.stdout.readline())
    parent.kill()
    parent.wait()
    stat = Path(f"/proc/{server}/stat")
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        try:
            if stat.read_text().rsplit(")", 1)[1].split()[0] in "ZX":
                break
        except FileNotFoundError:
            break
        time.sleep(0.1)
    else:
        os.kill(server, 9)
        pytest.fail("the meshcat server outlived its parent")


def test_unreachable_server_warns_once_and_goes_headless(planar4, tmp_path):
    url = f"tcp://127.0.0.1:{_free_port()}"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        viewer = Viewer(planar4, zmq_url=url, timeout=0.2, quiet=True)
        for k in range(5):
            assert viewer.display(PLANAR_Q + 0.01 * k, force=True)
    assert [w.category for w in caught if w.category is ViewerWarning] == [ViewerWarning]
    assert not viewer.live and viewer.url is None
    assert viewer.export_html(tmp_path / "headless.html").stat().st_size > 100_000


@pytest.mark.parametrize("timeout", [0.5, 30.0])
def test_server_lost_mid_run_warns_once_and_never_raises(planar4, timeout):
    viewer = Viewer(planar4, timeout=timeout, quiet=True)
    assert viewer.display(PLANAR_Q, force=True) and viewer.live
    viewer.server_process.kill()
    viewer.server_process.wait()
    start = time.monotonic()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for k in range(5):
            viewer.display(PLANAR_Q + 0.05 * (k + 1), force=True)
    assert [w.category for w in caught if w.category is ViewerWarning] == [ViewerWarning]
    assert not viewer.live
    if timeout > 10.0:  # its own server's death is noticed without waiting out the timeout
        assert time.monotonic() - start < timeout / 2
    viewer.close()


def test_external_server_lost_mid_run_warns_after_the_timeout(planar4):
    timeout = 4.0  # s: long beside a display call, so that load cannot blur the two
    with Viewer(planar4, quiet=True) as server:
        viewer = Viewer(planar4, zmq_url=server._conn.zmq_url, timeout=timeout, quiet=True)
        viewer.display(PLANAR_Q, force=True)
        assert viewer.flush()
    # the sender thread waits for the timeout, not display(): the loss is warned about (once)
    # by the first call after the thread found it
    start = time.monotonic()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        k = 0
        while viewer.live and time.monotonic() - start < 6 * timeout:
            before = time.monotonic()
            viewer.display(PLANAR_Q + 0.01 * k, force=True)
            # never waits for the server (a call that did would take the whole timeout)
            assert time.monotonic() - before < timeout / 2
            k += 1
            time.sleep(0.02)
    lost = [w for w in caught if w.category is ViewerWarning]
    assert len(lost) == 1 and "lost the meshcat server" in str(lost[0].message)
    assert not viewer.live
    assert time.monotonic() - start >= timeout
    viewer.close()


def test_server_that_cannot_start_warns_once(planar4, monkeypatch):
    def broken(*args, **kwargs):
        raise ViewerError("no server today")

    monkeypatch.setattr(server_module, "start_server", broken)
    with pytest.warns(ViewerWarning, match="no server today"):
        viewer = Viewer(planar4, quiet=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ViewerWarning)
        viewer.display(PLANAR_Q, force=True)
    assert not viewer.live


def test_bad_configuration_is_rejected(planar4):
    viewer = Viewer(planar4, live=False)
    with pytest.raises(ValueError):
        viewer.display(np.zeros(3))
    with pytest.raises(ValueError, match="ellipsoid_scale"):
        Viewer(planar4, live=False, ellipsoid_scale=0.0)


# ------------------------------------------------------------------------- ellipsoids
def test_ellipsoid_transforms_follow_the_singular_vectors(pa10):
    scale = 2.0
    viewer = Viewer(pa10, live=False, ellipsoid_scale=scale)
    a = am.analyze(pa10, PA10_Q)
    viewer.display(PA10_Q, a, force=True)
    assert 0 < np.sum(a.rank == 2)  # discs: rank 2 of 3
    for i in range(pa10.n):
        link = f"avoidance/link_{i + 1}"
        rank = int(a.rank[i])
        assert viewer.node_visible(link + "/complete") == (a.kind[i] == "complete")
        assert viewer.node_visible(link + "/partial") == (a.kind[i] == "partial")
        if rank == 0:
            continue
        matrix = viewer.node_transform(link)
        np.testing.assert_allclose(matrix[:3, 3], a.tips[i + 1], atol=1e-12)
        radii = np.full(3, viewer.thickness)
        radii[:rank] = scale * a.singular_values[i, :rank]
        np.testing.assert_allclose(matrix[:3, :3], a.axes[i] * radii, atol=1e-9)


def test_planar_ellipses_are_flat_discs_in_z0(planar4):
    viewer = Viewer(planar4, live=False)
    a = am.analyze(planar4, PLANAR_Q)
    viewer.display(PLANAR_Q, force=True)
    assert list(a.kind) == ["partial", "complete", "partial", "none"]
    for i in range(3):
        matrix = viewer.node_transform(f"avoidance/link_{i + 1}")
        assert matrix[2, 3] == pytest.approx(0.0, abs=1e-12)
        np.testing.assert_allclose(matrix[:3, 2], [0.0, 0.0, viewer.thickness], atol=1e-12)
        lengths = np.linalg.norm(matrix[:2, :2], axis=0)
        sigma = viewer.ellipsoid_scale * a.singular_values[i]
        expected = np.where(sigma > 0, sigma, viewer.thickness)
        np.testing.assert_allclose(lengths, expected, atol=1e-12)
        np.testing.assert_allclose(matrix[:2, :2] / lengths, a.axes[i], atol=1e-12)
    assert not viewer.node_visible("avoidance/link_4/complete")
    assert not viewer.node_visible("avoidance/link_4/partial")
    assert viewer.node_visible("avoidance/link_2/complete")
    assert not viewer.node_visible("avoidance/link_2/partial")


def test_manipulability_ellipsoids_follow_the_jacobians(planar4):
    viewer = Viewer(planar4, live=False, show_manipulability=True)
    viewer.display(PLANAR_Q, force=True)
    jacobians = planar4.jacobians(PLANAR_Q)
    for i in range(planar4.n):
        matrix = viewer.node_transform(f"manipulability/link_{i + 1}")
        sigma = viewer.ellipsoid_scale * np.linalg.svd(jacobians[i], compute_uv=False)
        expected = np.maximum(sigma, viewer.thickness)
        np.testing.assert_allclose(np.linalg.norm(matrix[:2, :2], axis=0), expected, atol=1e-9)


def test_ellipsoids_can_be_hidden(planar4):
    viewer = Viewer(planar4, live=False, show_ellipsoids=False)
    viewer.display(PLANAR_Q, force=True)
    assert not viewer.node_visible("avoidance")
    viewer.show_ellipsoids = True
    viewer.display(PLANAR_Q, force=True)
    assert viewer.node_visible("avoidance")
    assert viewer.node_transform("avoidance/link_2") is not None


def test_frames_after_the_first_send_only_changed_transforms(pa10):
    viewer = Viewer(pa10, live=False)
    viewer.display(PA10_Q, force=True)
    counter = _Counter(viewer)
    viewer.display(PA10_Q + 0.01, force=True)
    assert counter.count("set_object") == 0
    assert counter.count("set_property") == 0  # the kinds did not change
    geometries = len(pa10.visual_model.geometryObjects)
    assert 0 < counter.count("set_transform") <= geometries + pa10.n
    counter.kinds.clear()
    viewer.display(PA10_Q + 0.01, force=True)  # the same shape: nothing to send
    assert counter.kinds == []


def test_rate_limit_drops_updates_without_waiting(planar4, monkeypatch):
    viewer = Viewer(planar4, live=False, max_rate=30)

    def no_sleep(seconds):
        raise AssertionError(f"the rate limit slept {seconds} s to wait for a slot")

    monkeypatch.setattr("avoidman.viz.meshcat.viewer.time.sleep", no_sleep)
    start = time.monotonic()
    drawn = [viewer.display(PLANAR_Q + 1e-4 * k) for k in range(200)]
    elapsed = time.monotonic() - start
    assert drawn[0]
    assert sum(drawn) <= 2 + elapsed * 30
    assert viewer.frames_dropped == 200 - sum(drawn)
    assert viewer.display(PLANAR_Q, force=True)


# ------------------------------------------------------------------------- recording and HTML
def test_recording_exports_a_self_contained_html(planar4, tmp_path):
    viewer = Viewer(planar4, live=False)
    viewer.start_recording(fps=10)
    for k in range(41):  # 2 s of simulation at 20 Hz
        viewer.display(PLANAR_Q + 0.01 * k, t=0.05 * k)
    animation = viewer.stop_recording()
    clip = animation.clips[viewer.visualizer.path.append("avoidance/link_2")]
    frames = clip.tracks["position"].frames
    assert frames == list(range(21))
    assert set(clip.tracks) == {"position", "quaternion", "scale"}
    path = viewer.export_html(tmp_path / "replay.html")
    html = path.read_text(encoding="utf-8")
    assert path.stat().st_size > 500_000
    assert "new MeshCat.Viewer" in html
    assert not re.search(r"<script[^>]*\bsrc\s*=", html)
    assert not re.search(r"<link[^>]*\bhref\s*=\s*[\"']?https?:", html)


def test_recording_holds_a_value_until_it_changes(planar4):
    viewer = Viewer(planar4, live=False)
    viewer.start_recording(fps=10)
    for k in range(6):
        viewer.display(PLANAR_Q if k < 5 else PLANAR_Q + 0.2, t=0.1 * k)
    animation = viewer.stop_recording()
    track = animation.clips[viewer.visualizer.path.append("avoidance/link_2")].tracks["position"]
    assert track.frames == [0, 4, 5]
    assert track.values[0] == track.values[1] != track.values[2]


def test_recording_follows_the_wall_clock_without_t(planar4):
    viewer = Viewer(planar4, live=False, max_rate=None)
    viewer.start_recording(fps=1000)
    for k in range(5):
        viewer.display(PLANAR_Q + 0.01 * k)
        time.sleep(0.003)
    viewer.stop_recording()
    frames = viewer.animation.clips[viewer.visualizer.path.append("avoidance/link_2")]
    assert len(frames.tracks["position"].frames) >= 2


# ------------------------------------------------------------------------- scene and overlays
def test_show_scene_draws_polygons_and_their_shells(planar4):
    viewer = Viewer(planar4, live=False)
    block = Polygon([[1.2, 1.6], [2.6, 1.6], [2.6, 2.2], [1.9, 2.2], [1.9, 3.0], [1.2, 3.0]], "L")
    viewer.show_scene(Scene([block], shells=PotentialShells(0.1)))
    assert viewer.node_has_object("scene/objects/0_L")
    for layer in (1, 2, 3):
        assert viewer.node_has_object(f"scene/objects/0_L/shell_{layer}")
    assert not viewer.node_has_object("scene/objects/0_L/shell_4")


def test_show_scene_draws_boxes_and_spheres(pa10):
    viewer = Viewer(pa10, live=False)
    scene = Scene(
        [Box([0.5, 0.3, 0.2], [0.2, 0.2, 0.4], name="box"), Sphere([0.4, -0.3, 0.5], 0.1)],
        shells=PotentialShells(0.05, [-100.0, -10.0]),
    )
    viewer.show_scene(scene)
    np.testing.assert_allclose(viewer.node_transform("scene/objects/0_box")[:3, 3], [0.5, 0.3, 0.2])
    assert viewer.node_has_object("scene/objects/0_box/shell_1")
    assert viewer.node_has_object("scene/objects/1_sphere/shell_1")
    with pytest.raises(TypeError, match="cannot draw"):
        viewer.show_scene([object()])


def test_window_and_ghosts_are_drawn_with_the_next_frame(planar4):
    viewer = Viewer(planar4, live=False)
    path = np.array([[0.85, 2.15], [1.0, 1.5], [2.0, 1.4]])
    viewer.show_path(path)
    assert viewer.node_has_object("path")
    viewer.show_window(path[:2])
    viewer.show_ghosts([PLANAR_Q + 0.2, PLANAR_Q - 0.2])
    assert viewer.node_transform("window/seg_0") is None  # staged, not sent
    viewer.display(PLANAR_Q, force=True)
    first = viewer.node_transform("window/seg_0")
    last = viewer.node_transform(f"window/seg_{WINDOW_SEGMENTS - 1}")
    np.testing.assert_allclose(first[:3, :3] @ [0, -0.5, 0] + first[:3, 3], [0.85, 2.15, 0])
    np.testing.assert_allclose(last[:3, :3] @ [0, 0.5, 0] + last[:3, 3], [1.0, 1.5, 0])
    tips = planar4.tip_positions(PLANAR_Q + 0.2)
    ghost = viewer.node_transform("ghosts/0/link_2")
    np.testing.assert_allclose(ghost[:3, 3], (tips[1] + tips[2]) / 2, atol=1e-12)
    assert viewer.node_visible("ghosts/1")
    viewer.show_ghosts([PLANAR_Q])
    viewer.show_window(None)
    viewer.display(PLANAR_Q, force=True)
    assert not viewer.node_visible("ghosts/1") and viewer.node_visible("ghosts/0")
    assert not viewer.node_visible("window")


def test_robot_without_geometry_is_drawn_as_sticks(planar4):
    robot = am.load_robot("planar4")
    robot.visual_model = robot.collision_model = None
    viewer = Viewer(robot, live=False)
    viewer.display(PLANAR_Q, force=True)
    tips = robot.tip_positions(PLANAR_Q)
    stick = viewer.node_transform("robot/sticks/link_3")
    np.testing.assert_allclose(stick[:3, 3], (tips[2] + tips[3]) / 2, atol=1e-12)


# ------------------------------------------------------------------------- geometry helpers
def test_triangulation_covers_a_non_convex_polygon():
    v = np.array([[0, 0], [3, 0], [3, 1], [1, 1], [1, 3], [0, 3]], float)
    triangles = shapes.triangulate_polygon(v[::-1])
    a, b, c = (v[::-1][triangles[:, k]] for k in range(3))
    ab, ac = b - a, c - a
    area = 0.5 * np.abs(ab[:, 0] * ac[:, 1] - ab[:, 1] * ac[:, 0])
    assert len(triangles) == 4
    assert area.sum() == pytest.approx(5.0)


def test_offset_outline_lies_at_the_shell_distance():
    block = Polygon([[0, 0], [2, 0], [2, 0.5], [0.5, 0.5], [0.5, 2], [0, 2]], "L")
    outline = shapes.offset_outline(block.signed_distance, block.bounds, 0.2)
    np.testing.assert_allclose(block.signed_distance(outline), 0.2, atol=2e-3)


def test_rounded_box_vertices_lie_at_the_offset_distance():
    rotation = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    box = Box([0.1, 0.2, 0.3], [0.4, 0.2, 0.6], rotation=rotation)
    points, faces = shapes.rounded_box_mesh(box.size, 0.05, box.rotation, box.center)
    np.testing.assert_allclose(box.signed_distance(points), 0.05, atol=1e-9)
    assert faces.max() < len(points)


def test_segment_matrix_maps_the_unit_cylinder_onto_the_segment():
    a, b = np.array([0.1, 0.2, 0.3]), np.array([-0.4, 0.5, 1.3])
    matrix = shapes.segment_matrix(a, b, 0.02)
    np.testing.assert_allclose(matrix[:3, :3] @ [0, -0.5, 0] + matrix[:3, 3], a, atol=1e-12)
    np.testing.assert_allclose(matrix[:3, :3] @ [0, 0.5, 0] + matrix[:3, 3], b, atol=1e-12)
    assert np.linalg.det(matrix[:3, :3]) > 0


def test_decompose_recovers_rotation_and_scale():
    rotation = shapes.complete_rotation(np.array([[0.0], [0.6], [0.8]]))
    matrix = shapes.ellipsoid_matrix([1, 2, 3], rotation, [0.3, 0.2, 0.01])
    position, quaternion, scale = shapes.decompose(matrix)
    x, y, z, w = quaternion
    back = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    np.testing.assert_allclose(back, rotation, atol=1e-12)
    np.testing.assert_allclose(scale, [0.3, 0.2, 0.01])
    np.testing.assert_allclose(position, [1, 2, 3])


# ------------------------------------------------------------------------- the CLI
def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="avoidman")
    view_cli.register(parser.add_subparsers(dest="command"))
    return parser


def test_view_cli_prints_the_url_and_exports_html(tmp_path, capsys):
    target = tmp_path / "view.html"
    args = _parser().parse_args(
        [
            *("view", "planar4", "--q", "20,30", "40", "-50", "--deg", "--hold", "0"),
            *("--manipulability", "--export-html", str(target)),
        ]
    )
    assert args.handler(args) == 0
    out = capsys.readouterr().out
    assert re.search(r"^meshcat: http://127\.0\.0\.1:\d+/static/$", out, re.M)
    assert target.stat().st_size > 500_000


def test_view_cli_rejects_the_wrong_number_of_joint_values():
    args = _parser().parse_args(["view", "planar4", "--q", "1", "2"])
    with pytest.raises(ValueError, match="needs 4 joint values"):
        args.handler(args)


def test_display_takes_ghosts_and_window_even_when_dropped(planar4):
    viewer = Viewer(planar4, live=False, max_rate=1.0)
    assert viewer.display(PLANAR_Q)
    path = np.array([[0.85, 2.15], [1.0, 1.5]])
    assert not viewer.display(PLANAR_Q, ghosts=[PLANAR_Q + 0.2], window=path)  # dropped
    assert viewer.node_transform("ghosts/0/link_1") is None
    assert viewer.display(PLANAR_Q, force=True)  # the next drawn frame shows them
    assert viewer.node_visible("ghosts/0") and viewer.node_visible("window")
    assert viewer.display(PLANAR_Q, force=True, ghosts=[])
    assert not viewer.node_visible("ghosts/0")


def test_tasks_with_orientation_rows_show_the_position_ellipsoid():
    robot = am.load_robot("planar", lengths=[1, 1, 1, 1, 1], task="xy+rz")
    q = np.full(5, 0.4)
    a = am.analyze(robot, q)
    viewer = Viewer(robot, live=False)
    viewer.display(q, a, force=True)
    position_part = a.M[1][:2]  # rows x, y of ¹M_2
    sigma = viewer.ellipsoid_scale * np.linalg.svd(position_part, compute_uv=False)
    matrix = viewer.node_transform("avoidance/link_2")
    np.testing.assert_allclose(np.linalg.norm(matrix[:2, :2], axis=0), sigma, atol=1e-9)
    assert viewer.node_visible("avoidance/link_2/partial")  # coloured by the full task's kind


# ------------------------------------------------------------------------- sending in the background
class _FakeServer:
    """A meshcat server stand-in on a ROUTER socket, recording what it is sent.

    It answers ``url`` at once; meshcat commands it answers ``delay`` seconds after they came —
    everything that came meanwhile together, like a slow link — or never (``hang``).
    """

    def __init__(self, delay: float = 0.0, hang: bool = False) -> None:
        import threading

        import zmq

        self.delay, self.hang = delay, hang
        self.context = zmq.Context()
        self.socket = self.context.socket(zmq.ROUTER)
        self.socket.setsockopt(zmq.LINGER, 0)
        self.url = f"tcp://127.0.0.1:{self.socket.bind_to_random_port('tcp://127.0.0.1')}"
        self.received: list[tuple[str, str, bytes]] = []
        self.requests = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        import zmq

        while not self._stop.is_set():
            if not self.socket.poll(20):
                continue
            batch = []
            while True:
                try:
                    batch.append(self.socket.recv_multipart(zmq.NOBLOCK))
                except zmq.Again:
                    break
            commands = [f for f in batch if f[2] != b"url"]
            if commands and self.delay:
                time.sleep(self.delay)
            for frames in batch:
                identity, kind = frames[0], frames[2]
                if kind == b"url":
                    self.socket.send_multipart([identity, b"", b"http://127.0.0.1:9/static/"])
                    continue
                self.requests += 1
                self.received.append((kind.decode(), frames[3].decode(), frames[4]))
                if not self.hang:
                    self.socket.send_multipart([identity, b"", b"ok"])

    def transforms(self) -> dict[str, np.ndarray]:
        """The last transform received for every path."""
        import umsgpack

        out = {}
        for kind, path, data in list(self.received):
            if kind == "set_transform":
                out[path] = np.asarray(umsgpack.unpackb(data)["matrix"]).reshape(4, 4).T
        return out

    def count(self, kind: str, path: str) -> int:
        return sum(1 for k, p, _ in list(self.received) if k == kind and p == path)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5)
        self.socket.close(0)
        self.context.term()

    def __enter__(self) -> _FakeServer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


WINDOW_PATH = np.array([[0.85, 2.15], [1.0, 1.5], [2.0, 1.4]])


def _frame_inputs(k: int):
    """A moving shape, ghosts and window for frame k."""
    q = PLANAR_Q + 0.02 * np.sin(0.3 * k + np.arange(4))
    return q, [q + 0.2, q - 0.2], WINDOW_PATH + 0.01 * k


def test_display_never_waits_for_a_slow_server_and_the_last_frame_arrives(planar4):
    delay = 0.25
    with _FakeServer(delay=delay) as server:
        viewer = Viewer(planar4, zmq_url=server.url, quiet=True)
        times = []
        for k in range(30):
            q, ghosts, window = _frame_inputs(k)
            start = time.perf_counter()
            assert viewer.display(q, force=True, ghosts=ghosts, window=window)
            times.append(time.perf_counter() - start)
        assert max(times) < delay / 2  # one reply takes `delay`; display never waits for one
        assert viewer.live and viewer.flush(timeout=30)
        received = server.transforms()
        local = [r for r in ("avoidance/link_2", "window/seg_0", "ghosts/1/link_3")]
        local += [p for p in viewer._delta.sent if p.startswith("robot/")][:2]
        for relative in local:
            np.testing.assert_array_equal(
                received[f"/meshcat/{relative}"], viewer.node_transform(relative)
            )
        # frames that waited were replaced by newer ones: far fewer sends than frames
        assert server.count("set_transform", "/meshcat/avoidance/link_2") < 15
        viewer.close()
        assert not viewer._conn.sender.thread.is_alive()


def test_a_hung_server_warns_once_and_close_does_not_wait_for_it(planar4):
    with _FakeServer(hang=True) as server:
        viewer = Viewer(planar4, zmq_url=server.url, timeout=0.3, quiet=True)
        start = time.monotonic()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            k = 0
            while viewer.live and time.monotonic() - start < 10:
                before = time.monotonic()
                viewer.display(PLANAR_Q + 0.01 * k, force=True)
                assert time.monotonic() - before < 0.2
                k += 1
                time.sleep(0.02)
            for _ in range(3):
                viewer.display(PLANAR_Q, force=True)
        assert [w.category for w in caught if w.category is ViewerWarning] == [ViewerWarning]
        assert "no answer within 0.3 s" in str(caught[-1].message)
        assert not viewer.flush()
        start = time.monotonic()
        viewer.close()
        assert time.monotonic() - start < 1.0
        assert not viewer._conn.sender.thread.is_alive()


def _scene_state(html: str) -> dict:
    """The final state of a meshcat scene page: per node and command (and property), its value."""
    import base64

    import umsgpack

    state = {}
    for encoded in re.findall(
        r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]*)"\)', html
    ):
        packed = base64.b64decode(encoded)
        try:
            data = umsgpack.unpackb(packed)
        except Exception:  # some meshes do not unpack in umsgpack: compared as they are
            data = {"type": "set_object"}
        if data["type"] in ("set_object", "set_animation"):
            state[(data["type"], packed)] = packed
        else:
            state[(data["type"], data["path"], data.get("property"))] = packed
    return state


def test_a_server_of_ours_ends_up_with_the_local_scene(planar4):
    """Batched, merged and pipelined sending loses nothing: the server's scene is the local one."""
    import zmq

    with Viewer(planar4, quiet=True, max_rate=None, show_manipulability=True) as viewer:
        assert viewer._conn.batch  # a server of ours takes batches
        viewer.show_scene(Scene([Sphere([1.5, 1.5, 0.0], 0.2)], shells=PotentialShells(0.1)))
        viewer.show_path(WINDOW_PATH)
        viewer.start_recording()
        for k in range(60):
            q, ghosts, window = _frame_inputs(k)
            if k == 40:
                ghosts, window = [q], None  # fewer ghosts and no window from here on
                viewer.show_window(None)
            viewer.display(q, t=k / 30, ghosts=ghosts, window=window)
        viewer.show_ellipsoids = False
        viewer.display(PLANAR_Q, force=True)
        viewer.stop_recording(play_live=True)
        assert viewer.flush(timeout=30)
        request = zmq.Context.instance().socket(zmq.REQ)
        request.setsockopt(zmq.LINGER, 0)
        request.setsockopt(zmq.RCVTIMEO, 10_000)
        request.connect(viewer._conn.zmq_url)
        request.send(b"get_scene")
        server = _scene_state(request.recv().decode())
        request.close()
        local = _scene_state(viewer.static_html())
        assert server.keys() == local.keys()
        assert [k for k in local if server[k] != local[k]] == []
        assert viewer._conn.sent >= len(local)


def test_no_sender_thread_outlives_the_interpreter():
    code = (
        "import threading, numpy as np, avoidman as am\n"
        "from avoidman.viz.meshcat import Viewer\n"
        "v = Viewer(am.load_robot('planar4'), quiet=True)\n"
        "v.display(np.full(4, 0.4), force=True)\n"
        "names = [t.name for t in threading.enumerate()]\n"
        "print(v.server_process.pid, 'avoidman-meshcat-sender' in names, flush=True)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=False
    )
    assert done.returncode == 0, done.stderr
    pid, alive = done.stdout.split()
    assert alive == "True"  # it was running, and did not hold the interpreter's exit
    deadline = time.monotonic() + 10
    stat = Path(f"/proc/{pid}/stat")
    while stat.exists() and time.monotonic() < deadline:
        if stat.read_text().rsplit(")", 1)[1].split()[0] in "ZX":
            break
        time.sleep(0.1)
    else:
        if stat.exists():
            os.kill(int(pid), 9)
            pytest.fail("the meshcat server outlived its interpreter")


def test_unchanged_window_and_ghosts_are_not_computed_again(planar4, monkeypatch):
    viewer = Viewer(planar4, live=False)
    ghosts = [PLANAR_Q + 0.2, PLANAR_Q - 0.2]
    viewer.display(PLANAR_Q, force=True, ghosts=ghosts, window=WINDOW_PATH)
    calls = []
    segments, tips = shapes.segment_matrices, planar4.tip_positions
    monkeypatch.setattr(shapes, "segment_matrices", lambda *a: calls.append(1) or segments(*a))
    monkeypatch.setattr(planar4, "tip_positions", lambda q: calls.append(2) or tips(q))
    for k in range(3):
        viewer.display(PLANAR_Q + 0.01 * k, force=True, ghosts=list(ghosts), window=WINDOW_PATH)
    assert 2 not in calls and 1 not in calls  # the sticks are robot geometry here
    viewer.display(PLANAR_Q, force=True, ghosts=ghosts[:1], window=WINDOW_PATH + 0.1)
    assert calls.count(1) == 1  # the new window and ghost cylinders: one numpy pass
    monkeypatch.undo()
    tips = planar4.tip_positions(ghosts[0])
    np.testing.assert_allclose(
        viewer.node_transform("ghosts/0/link_2")[:3, 3], (tips[1] + tips[2]) / 2, atol=1e-12
    )
    first = viewer.node_transform("window/seg_0")
    np.testing.assert_allclose(first[:3, :3] @ [0, -0.5, 0] + first[:3, 3], [0.95, 2.25, 0])


# ------------------------------------------------------------------------- the recording's arrays
def _reference_tracks(frames, fps):
    """The recording's keys as the per-key recorder before it computed them (for comparison)."""
    tracks, last = {}, {}

    def key(frame, relative, prop, value, initial=None):
        if not isinstance(value, bool):
            value = [round(float(v), 6) for v in value]
        track = tracks.setdefault((relative, prop), ([], []))
        previous = last.get((relative, prop))
        if previous is None and initial is not None and frame > 0:
            track[0].append(0)
            track[1].append(initial)
            previous = (0, initial)
        if previous is not None:
            if previous[1] == value:
                return
            if previous[0] < frame - 1:
                track[0].append(frame - 1)
                track[1].append(previous[1])
        track[0].append(frame)
        track[1].append(value)
        last[(relative, prop)] = (frame, value)

    for frame, paths, matrices, visible in frames:
        for relative, matrix in zip(paths, matrices, strict=True):
            position, quaternion, scale = shapes.decompose(matrix)
            key(frame, relative, "position", position)
            key(frame, relative, "quaternion", quaternion)
            key(frame, relative, "scale", scale)
        for relative, flag in visible.items():
            key(frame, relative, "visible", bool(flag), initial=False)
    return tracks


def test_recorded_keys_are_those_of_a_key_by_key_recorder(planar4):
    viewer = Viewer(planar4, live=False)
    viewer.start_recording(fps=10)
    seen = []
    add = viewer._recording.add

    def spy(frame, paths, matrices, visible):
        seen.append((frame, paths, matrices.copy(), dict(visible)))
        add(frame, paths, matrices, visible)

    viewer._recording.add = spy
    for k in range(300):  # frames held, changing, gaps, nodes appearing and hiding
        q, ghosts, window = _frame_inputs(k // 3 if k < 150 else 50)
        ghosts = ghosts if 40 < k < 90 or k > 200 else []
        viewer.display(q, t=0.05 * k if k < 250 else 0.5 * k, ghosts=ghosts, window=window)
    animation = viewer.stop_recording()
    reference = _reference_tracks(seen, 10)
    clips = {path.lower(): clip for path, clip in animation.clips.items()}
    got = {
        (path[len("/meshcat/") :], name): (track.frames, track.values)
        for path, clip in clips.items()
        for name, track in clip.tracks.items()
    }
    assert got.keys() == reference.keys()
    for key, (frames, values) in reference.items():
        assert got[key][0] == frames, key
        if key[1] == "visible":
            assert got[key][1] == values, key
        else:
            np.testing.assert_allclose(got[key][1], values, atol=1.5e-6, err_msg=str(key))
    assert viewer.animation is animation


def test_fast_packing_matches_umsgpack(planar4):
    import umsgpack
    from meshcat.animation import AnimationClip, AnimationTrack
    from meshcat.commands import SetAnimation, SetTransform
    from meshcat.path import Path as MeshcatPath

    rng = np.random.default_rng(0)
    matrices = rng.normal(size=(4, 4, 4))
    paths = ["/meshcat/a", "/meshcat/" + "b" * 40, "/meshcat/" + "c" * 300, "/meshcat/é/x"]
    for path, packed in zip(paths, encoder.pack_transforms(paths, matrices), strict=True):
        command = SetTransform(matrices[paths.index(path)], MeshcatPath(tuple(path.split("/")[1:])))
        assert packed == umsgpack.packb(command.lower())
    viewer = Viewer(planar4, live=False)
    viewer.start_recording()
    for k in range(40):
        viewer.display(PLANAR_Q + 0.01 * k, t=k / 30, ghosts=[PLANAR_Q] if k > 20 else None)
    animation = viewer.stop_recording()
    clip = AnimationClip(fps=30)
    big = [0, 127, 128, 255, 256, 65535, 65536, 70000]
    clip.tracks["position"] = AnimationTrack("position", "vector3", big, [[1.0, 2.0, 3.0]] * 8)
    clip.tracks["visible"] = AnimationTrack("visible", "boolean", [0, 5, 300], [True, False, True])
    clip.tracks["odd"] = AnimationTrack("odd", "number", [0, 5], [1, 2.5])  # not a recording's
    animation.clips[MeshcatPath(("meshcat", "extra"))] = clip
    for play, repetitions in ((True, 1), (False, 70000)):
        command = SetAnimation(animation, play=play, repetitions=repetitions)
        assert encoder.pack_set_animation(command) == umsgpack.packb(command.lower())


def test_batched_segments_and_decomposition_match_the_single_ones():
    rng = np.random.default_rng(3)
    starts, ends = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    ends[:3] = starts[:3]  # points
    starts[3:10, 2] = ends[3:10, 2] = 0.0  # planar
    ends[10] = starts[10] + [0.0, 0.0, 1.0]  # along an axis
    matrices = shapes.segment_matrices(starts, ends, 0.02)
    for a, b, matrix in zip(starts, ends, matrices, strict=True):
        direction = b - a
        length = np.linalg.norm(direction)
        if length < 1e-12:
            np.testing.assert_allclose(matrix[:3, :3], np.diag([0.02, 1e-9, 0.02]))
            continue
        axis = direction / length  # the per-segment construction with np.cross
        helper = np.eye(3)[int(np.argmin(np.abs(axis)))]
        other = np.cross(axis, helper)
        other /= np.linalg.norm(other)
        rotation = np.column_stack([other, axis, -np.cross(axis, other)])
        np.testing.assert_allclose(matrix[:3, :3], rotation * [0.02, length, 0.02], atol=1e-12)
        np.testing.assert_allclose(matrix[:3, 3], (a + b) / 2, atol=1e-12)
        assert np.linalg.det(matrix[:3, :3]) > 0
    # every branch of the quaternion: the identity, then half turns about x, y and z
    rotations = [np.eye(3), np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1]), np.diag([-1.0, -1, 1])]
    rotations += [np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(20)]
    rotations = [r if np.linalg.det(r) > 0 else -r for r in rotations]
    batch = np.stack(
        [shapes.ellipsoid_matrix(rng.normal(size=3), r, [0.3, 0.2, 0.1]) for r in rotations]
    )
    position, quaternion, scale = shapes.decompose_many(batch)
    for k, matrix in enumerate(batch):
        np.testing.assert_allclose(position[k], shapes.decompose(matrix)[0])
        np.testing.assert_allclose(scale[k], [0.3, 0.2, 0.1])
        x, y, z, w = quaternion[k]
        back = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )
        np.testing.assert_allclose(back, rotations[k], atol=1e-12)


# ------------------------------------------------------------------------- pacing and holding
class _FakeClock:
    """time.monotonic and time.sleep of the pacing module, on a clock that only sleeps move."""

    def __init__(self, monkeypatch) -> None:
        from avoidman.viz.meshcat import pacing

        self.now = 100.0
        self.slept: list[float] = []
        monkeypatch.setattr(pacing.time, "monotonic", lambda: self.now)
        monkeypatch.setattr(pacing.time, "sleep", self.sleep)

    def sleep(self, seconds: float) -> None:
        self.slept.append(seconds)
        self.now += seconds


@pytest.mark.parametrize("speed", [0.5, 1.0, 4.0])
def test_pacer_holds_simulated_time_to_the_wall_clock(monkeypatch, speed):
    from avoidman.viz.meshcat import Pacer

    clock = _FakeClock(monkeypatch)
    pacer = Pacer(speed)
    start = clock.now
    for k in range(31):
        clock.now += 0.002  # the step's own computing time
        pacer.wait(k / 30)
        assert clock.now - start == pytest.approx(0.002 + k / 30 / speed)  # anchored at k = 0
    assert pacer.lag == 0.0


def test_pacer_does_not_rush_after_a_stall(monkeypatch):
    from avoidman.viz.meshcat import Pacer

    clock = _FakeClock(monkeypatch)
    pacer = Pacer(1.0)
    for k in range(10):
        pacer.wait(k / 30)
    clock.now += 2.0  # a 2 s stall between two frames
    pacer.wait(10 / 30)
    assert pacer.lag == pytest.approx(2.0 - 1 / 30)
    clock.slept.clear()
    for k in range(11, 20):
        pacer.wait(k / 30)
    np.testing.assert_allclose(clock.slept, 1 / 30)  # one period each, no burst to catch up


@pytest.mark.parametrize("speed", [0.0, -1.0, float("nan"), float("inf")])
def test_pace_rejects_speeds_that_are_not_finite_and_positive(planar4, speed):
    viewer = Viewer(planar4, live=False)
    with pytest.raises(ValueError, match="speed"):
        viewer.pace(speed)


def test_paced_display_waits_for_the_simulated_time(planar4, monkeypatch):
    clock = _FakeClock(monkeypatch)
    viewer = Viewer(planar4, live=False)
    viewer.pace(2.0)
    start = clock.now
    for k in range(16):
        viewer.display(PLANAR_Q, t=k / 30)
    assert clock.now - start == pytest.approx(15 / 30 / 2.0)
    viewer.pace(None)
    viewer.display(PLANAR_Q, t=100.0)
    assert clock.now - start == pytest.approx(15 / 30 / 2.0)  # unpaced: no waiting


def test_serve_holds_a_live_view_and_refuses_a_headless_one(planar4):
    from avoidman.errors import InputError

    with Viewer(planar4, quiet=True) as viewer:
        viewer.display(PLANAR_Q, force=True)
        start = time.monotonic()
        viewer.serve(0.3)
        assert time.monotonic() - start >= 0.3
        assert viewer.live
        with pytest.raises(InputError):
            viewer.serve(float("nan"))
    with pytest.raises(ViewerError, match="not live"):
        Viewer(planar4, live=False).serve(0.1)


def test_wait_returns_once_a_browser_connects_and_get_image_says_why_not(planar4):
    import threading
    import urllib.request

    from tornado.websocket import websocket_connect

    with Viewer(planar4, quiet=True) as viewer:
        assert viewer._conn.clients() == 0
        with pytest.raises(ViewerError, match="no browser"):
            viewer._conn.wait(timeout=0.3)
        assert urllib.request.urlopen(viewer.url, timeout=10).status == 200
        done = threading.Event()

        def browser():  # a websocket client, as meshcat's page opens one
            import asyncio

            async def run():
                ws = await websocket_connect(viewer.url.replace("http", "ws").split("/static")[0])
                while not done.is_set():
                    await asyncio.sleep(0.05)
                ws.close()

            asyncio.run(run())

        thread = threading.Thread(target=browser, daemon=True)
        thread.start()
        try:
            assert viewer.visualizer.wait() == 1
        finally:
            done.set()
            thread.join(5)
        with pytest.raises(ViewerError, match="get_image"):
            viewer.visualizer.get_image()


# ------------------------------------------------------------------------- the recording's budget
def test_a_recording_over_budget_keeps_the_state_of_every_kept_frame(planar4):
    viewer = Viewer(planar4, live=False, max_rate=None)  # every frame drawn: seen = recorded
    viewer.start_recording(fps=30, budget=64)
    seen = {}
    for k in range(1000):
        q, ghosts, window = _frame_inputs(k)
        shown = k % 7 < 4  # ghosts toggled on odd and even frames alike
        viewer.display(q, t=k / 30, ghosts=ghosts if shown else [], window=window)
        seen[k] = (viewer.node_transform("avoidance/link_2"), shown)
    recording = viewer.recording
    d = recording.decimation
    assert d == 16 and recording.fps == pytest.approx(30 / d)
    assert 32 <= recording.last_frame + 1 <= 64
    animation = viewer.stop_recording()
    clips = {path.lower(): clip for path, clip in animation.clips.items()}
    track = clips["/meshcat/avoidance/link_2"].tracks["position"]
    assert len(track.frames) <= 64
    for frame, value in zip(track.frames, track.values, strict=True):
        original = frame * d  # a kept frame holds the state of the frame twice its number, ...
        np.testing.assert_allclose(value, seen[original][0][:3, 3], atol=1e-6)
    flags = clips["/meshcat/ghosts/0"].tracks["visible"]
    state = dict(zip(flags.frames, flags.values, strict=True))
    current = None
    for frame in range(max(flags.frames) + 1):
        current = state.get(frame, current)
        assert current == seen[frame * d][1], frame


def test_recording_rejects_a_bad_budget(planar4):
    viewer = Viewer(planar4, live=False)
    with pytest.raises(ValueError, match="budget"):
        viewer.start_recording(budget=1)
    with pytest.raises(ValueError, match="fps"):
        viewer.start_recording(fps=0)


def test_an_hour_recorded_at_30_fps_stays_within_the_budget():
    """108 000 frames of 60 moving nodes: rows and the packed animation bounded by the budget."""
    from meshcat.commands import SetAnimation
    from meshcat.path import Path as MeshcatPath

    from avoidman.viz.meshcat import DEFAULT_BUDGET, Recording

    nodes = 60
    recording = Recording(MeshcatPath(("meshcat",)), fps=30)
    paths = tuple(f"node_{i}" for i in range(nodes))
    rng = np.random.default_rng(0)
    base = np.tile(np.eye(4), (nodes, 1, 1))
    peak = 0
    for k in range(3600 * 30):
        frame = recording.frame(k / 30, 0.0)
        if frame is None:
            continue  # the rate halved: this frame is not kept
        matrices = base.copy()
        matrices[:, :3, 3] = rng.normal(size=(nodes, 3))  # every node moves every frame
        recording.add(frame, paths, matrices, {"node_0": k % 2 == 0})
        if k % 997 == 0:
            peak = max(peak, recording.rows())
    assert peak <= (DEFAULT_BUDGET + Recording.CHUNK) * (nodes + 1)
    assert DEFAULT_BUDGET // 2 <= recording.last_frame + 1 <= DEFAULT_BUDGET
    packed = encoder.pack_set_animation(SetAnimation(recording.array_animation()))
    # each kept frame: at most 2 keys (a change and a hold) of 3 properties per node
    per_key = 30  # bytes: {"time": f, "value": [3 or 4 float64]} is 22-49 bytes, 30 on average
    assert len(packed) < 2 * 3 * nodes * DEFAULT_BUDGET * 1.7 * per_key
    print(f"1 h at 30 fps: {recording!r}, peak rows {peak}, animation {len(packed) / 1e6:.1f} MB")
