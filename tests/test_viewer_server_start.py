"""The meshcat server's start: a light process, started early and adopted by the viewer."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

import avoidman as am
from avoidman.errors import ViewerError
from avoidman.viz.meshcat import Viewer, server


def _mapped(pid: int) -> str:
    maps = Path(f"/proc/{pid}/maps")
    if not maps.exists():
        pytest.skip("no /proc to inspect the server's process")
    return maps.read_text()


def test_the_server_process_imports_meshcat_and_not_avoidman():
    proc, zmq_url, web_url = server.start_server()
    try:
        assert zmq_url.startswith("tcp://127.0.0.1:") and web_url.startswith("http://127.0.0.1:")
        maps = _mapped(proc.pid)
        assert "zmq" in maps  # pyzmq's extension: the server is up
        assert "pinocchio" not in maps and "numba" not in maps and "llvmlite" not in maps
    finally:
        server.stop_process(proc)


def test_a_prestarted_server_is_adopted_by_the_viewer(tmp_path):
    port = 7400
    server.prestart(port)
    started = server._prestarted[(port, server.DEFAULT_ZMQ_PORT)]
    url = server.prestarted_url(port)
    assert url.startswith("http://127.0.0.1:")
    robot = am.load_robot("planar4", load_geometry=False)
    with Viewer(robot, port=port, quiet=True) as viewer:
        assert viewer.live and viewer.url == url
        assert viewer.server_process is started.proc
    assert (port, server.DEFAULT_ZMQ_PORT) not in server._prestarted
    assert server.prestarted_url(port) is None  # nothing waits any more


def test_a_prestarted_server_that_fails_is_reported_by_start_server(monkeypatch):
    monkeypatch.setattr(server.server_process, "__file__", "/nonexistent/server_process.py")
    server.prestart(7500)
    assert server.prestarted_url(7500, timeout=60) is None
    with pytest.raises(ViewerError, match="did not start"):
        server.start_server(7500)


def test_an_unadopted_server_is_stopped_at_exit():
    server.prestart(7600)
    proc = server._prestarted[(7600, server.DEFAULT_ZMQ_PORT)].proc
    server._stop_prestarted()
    deadline = time.monotonic() + 10
    while proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert proc.poll() is not None and not server._prestarted


def test_importing_avoidman_leaves_the_urdf_tools_for_later():
    """The URL comes before the heavy imports: ``import avoidman`` does not import yourdfpy
    (nor trimesh, scipy's spatial tools under it); building a planar URDF does."""
    import subprocess
    import sys

    code = (
        "import sys, avoidman\n"
        "print('yourdfpy' in sys.modules, 'trimesh' in sys.modules)\n"
        "avoidman.load_robot('planar', lengths=[1.0, 1.0, 1.0])\n"
        "print('yourdfpy' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False", "True"]


def _scene_messages(web_url: str, quiet_s: float = 3.0) -> list[dict]:
    """What the server sends a browser that connects now, decoded, until ``quiet_s`` of silence."""
    import asyncio

    import umsgpack
    from tornado.websocket import websocket_connect

    address = web_url.split("//", 1)[1].split("/", 1)[0]

    async def read() -> list[dict]:
        socket = await websocket_connect(f"ws://{address}/", max_message_size=1 << 30)
        messages = []
        try:
            while True:
                raw = await asyncio.wait_for(socket.read_message(), quiet_s)
                if raw is None:
                    break
                messages.append(umsgpack.unpackb(raw))
        except asyncio.TimeoutError:
            pass
        socket.close()
        return messages

    return asyncio.run(read())


def test_a_browser_that_connects_after_a_recording_gets_the_scene_before_its_animation():
    robot = am.load_robot("planar4", load_geometry=False)
    q = np.array([0.3, 0.5, -0.4, 0.6])
    with Viewer(robot, live=True, quiet=True) as viewer:
        viewer.start_recording(fps=30)
        for k in range(5):
            viewer.display(q + 0.05 * k, am.analyze(robot, q + 0.05 * k), force=True)
        viewer.stop_recording(play_live=True)
        messages = _scene_messages(viewer.url)
    kinds = [m["type"] for m in messages]
    assert kinds.count("set_animation") == 1 and kinds[-1] == "set_animation"
    assert "set_object" in kinds[:-1]  # the animated nodes exist before the animation arrives
