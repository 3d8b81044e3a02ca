"""The live view's command-line options on every command: bad values, output paths, Ctrl-C, hold."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from avoidman.cli import main

ROOT = Path(__file__).resolve().parents[1]
VIEW = ["view", "planar4", "--q", "0.4", "0.4", "0.4", "0.4"]


def _commands(tmp_path):
    return {
        "view": VIEW,
        "demo": ["demo", "--out", str(tmp_path / "demo")],
        "simulate": ["simulate", "planar_steps", "--viewer", "--out", str(tmp_path / "sim")],
    }


@pytest.mark.parametrize("command", ["view", "demo", "simulate"])
@pytest.mark.parametrize(
    ("option", "value", "problem"),
    [
        ("--port", "0", "port number 1..65535"),
        ("--port", "99999", "port number 1..65535"),
        ("--hold", "-1", "seconds >= 0"),
        ("--hold", "nan", "seconds >= 0"),
        ("--hold", "inf", "seconds >= 0"),
    ],
)
def test_bad_live_options_are_one_line_and_exit_2_before_running(
    tmp_path, capsys, command, option, value, problem
):
    started = time.monotonic()
    assert main([*_commands(tmp_path)[command], option, value]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and option in lines[0] and problem in lines[0], captured.err
    assert "meshcat:" not in captured.out  # no server was started
    assert time.monotonic() - started < 30  # refused before any run (a generous bound)


@pytest.mark.parametrize("command", ["demo", "simulate"])
@pytest.mark.parametrize("value", ["nan", "0", "-2"])
def test_bad_speed_is_refused(tmp_path, capsys, command, value):
    assert main([*_commands(tmp_path)[command], "--speed", value]) == 2
    assert "--speed" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["demo", "simulate"])
def test_an_output_directory_that_is_a_file_is_refused_before_the_run(tmp_path, capsys, command):
    taken = tmp_path / "taken"
    taken.write_text("not a directory")
    for out in (taken, taken / "below"):
        args = [*_commands(tmp_path)[command][:-1], str(out), "--no-viewer"]
        if command == "simulate":
            args.remove("--viewer")
        assert main(args) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--out" in err[0] and str(taken) in err[0]
    assert taken.read_text() == "not a directory"


@pytest.mark.parametrize("command", ["view", "simulate"])
def test_an_html_path_that_cannot_be_written_is_refused_before_the_run(tmp_path, capsys, command):
    taken = tmp_path / "taken"
    taken.write_text("x")
    base = _commands(tmp_path)[command]
    if command == "simulate":
        base = [a for a in base if a != "--viewer"]
    for target in (tmp_path, taken / "replay.html"):
        assert main([*base, "--export-html", str(target)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--export-html" in err[0]


def _start(args: list[str], **kwargs) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "avoidman", *args],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kwargs,
    )


def _read_until(stream, marker: str, timeout: float = 120.0) -> str:
    """Lines of a text stream up to the one containing ``marker``."""
    seen = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = stream.readline()
        if not line:
            break
        seen.append(line)
        if marker in line:
            return "".join(seen)
    raise AssertionError(f"no {marker!r} in the output: {''.join(seen)!r}")


def test_ctrl_c_during_a_demo_stops_it_and_writes_what_was_recorded(tmp_path):
    out = tmp_path / "out"
    proc = _start(["demo", "--out", str(out), "--duration", "40", "--no-hold", "--quiet"])
    try:
        _read_until(proc.stdout, "meshcat: http://127.0.0.1:")
        # the URL comes first, the run after the scenario and the start shape (seconds on a
        # loaded machine): Ctrl-C a few seconds after the run says it has started
        _read_until(proc.stdout, "running planar_steps with multiple")
        time.sleep(4.0)  # paced at real time: a few seconds into the 40 s run
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr
    assert "stopping after this step" in stderr and "Traceback" not in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert 0 < summary["duration_s"] < 30  # stopped early, at real time
    assert "interrupted at t = " in stdout
    for name in ("log.npz", "S_over_time.png", "replay.html"):
        assert (out / name).stat().st_size > 1000


def test_a_server_killed_while_view_holds_is_said_and_exits_non_zero(tmp_path):
    proc = _start([*VIEW, "--hold", "120"])
    try:
        _read_until(proc.stdout, "serving the view at")
        server = [
            int(pid)
            for pid in os.listdir("/proc")
            if pid.isdigit() and _parent(int(pid)) == proc.pid
        ]
        assert len(server) == 1
        os.kill(server[0], signal.SIGKILL)
        _, stderr = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and "meshcat server exited" in lines[0], stderr


def _parent(pid: int) -> int | None:
    try:
        return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])
    except (FileNotFoundError, ProcessLookupError, IndexError, ValueError):
        return None
