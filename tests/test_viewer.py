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
from avoidman.scene import Box, Polygon, PotentialShells, Scene, Sphere
from avoidman.viz import meshcat_shapes as shapes
from avoidman.viz import meshcat_viewer as mv
from avoidman.viz.meshcat_viewer import Viewer, ViewerWarning

PLANAR_Q = np.full(4, 0.4)  # ranks 1, 2, 1, 0: partial, complete, partial, none
PA10_Q = np.array([0.0, 0.5, 0.0, 1.2, 0.0, 0.8, 0.0])


@pytest.fixture(scope="module")
def planar4():
    return am.load_robot("planar4")


@pytest.fixture(scope="module")
def pa10():
    return am.load_robot("pa10")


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
        conn = viewer._conn
        store = conn._store

        def counting(kind, path, packed):
            self.kinds.append(kind)
            store(kind, path, packed)

        conn._store = counting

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
        "from avoidman.viz.meshcat_viewer import Viewer\n"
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
    assert time.monotonic() - start < 2.0  # its own server's death is noticed without waiting
    viewer.close()


def test_external_server_lost_mid_run_warns_after_the_timeout(planar4):
    with Viewer(planar4, quiet=True) as server:
        viewer = Viewer(planar4, zmq_url=server._conn.zmq_url, timeout=0.3, quiet=True)
        viewer.display(PLANAR_Q, force=True)
    with pytest.warns(ViewerWarning, match="lost the meshcat server"):
        viewer.display(PLANAR_Q + 0.1, force=True)
    assert not viewer.live


def test_server_that_cannot_start_warns_once(planar4, monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("no server today")

    monkeypatch.setattr(mv, "start_server", broken)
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
        expected = np.where(a.singular_values[i] > 0, a.singular_values[i], viewer.thickness)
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
        sigma = np.linalg.svd(jacobians[i], compute_uv=False)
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


def test_rate_limit_drops_updates_without_waiting(planar4):
    viewer = Viewer(planar4, live=False, max_rate=30)
    start = time.monotonic()
    drawn = [viewer.display(PLANAR_Q + 1e-4 * k) for k in range(200)]
    elapsed = time.monotonic() - start
    assert drawn[0]
    assert sum(drawn) <= 2 + elapsed * 30
    assert viewer.frames_dropped == 200 - sum(drawn)
    assert viewer.display(PLANAR_Q, force=True)
    assert elapsed < 200 / 30  # it never slept to wait for a slot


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
    last = viewer.node_transform(f"window/seg_{mv.WINDOW_SEGMENTS - 1}")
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
    sigma = np.linalg.svd(position_part, compute_uv=False)
    matrix = viewer.node_transform("avoidance/link_2")
    np.testing.assert_allclose(np.linalg.norm(matrix[:2, :2], axis=0), sigma, atol=1e-9)
    assert viewer.node_visible("avoidance/link_2/partial")  # coloured by the full task's kind
