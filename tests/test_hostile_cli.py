"""Bad input to the ``avoidman`` command: one line on stderr and exit 2, before any work starts.

Anything else that escapes a command is a bug and shows its traceback (tested last).
"""

from __future__ import annotations

import subprocess
import sys

import pytest
from hostile import assert_cli_refuses, cli

import avoidman.cli
from avoidman.cli import main
from avoidman.engine import use_engine

PA10_Q = ["--q", "0.1", "0.5", "0", "1.0", "0", "0.7", "0"]
PLANAR_Q = ["--q", "0.3", "0.4", "0.5", "0.6"]
MAP = ["map", "planar4", "--target", "1", "1", "--step", "30", "--no-progress"]
SIM = ["simulate", "planar_steps", "--controller", "none", "--quiet"]
VIEW = ["view", "planar4", *PLANAR_Q, "--no-hold"]
DEMO = ["demo", "--no-viewer", "--quiet"]


def paths(tmp_path):
    """Names the cases refer to: a file, a directory, a path below a file, an unwritable one."""
    afile = tmp_path / "afile"
    afile.write_text("taken")
    adir = tmp_path / "adir"
    adir.mkdir()
    return {
        "{file}": str(afile),
        "{dir}": str(adir),
        "{below_file}": str(afile / "x"),
        "{below_file_png}": str(afile / "x.png"),
        "{unwritable}": "/proc/avoidman-no-such-dir/out",
        "{unwritable_png}": "/proc/avoidman-no-such-dir/out.png",
        "{new}": str(tmp_path / "new"),
        "{new_png}": str(tmp_path / "new.png"),
        "{html}": str(tmp_path / "replay.html"),
        "{missing_toml}": str(tmp_path / "missing.toml"),
        "{dir_toml}": str(_mkdir(tmp_path / "d.toml")),
        "{garbage_urdf}": str(_write(tmp_path / "garbage.urdf", "<robot><link")),
        "{missing_urdf}": str(tmp_path / "missing.urdf"),
    }


def _mkdir(path):
    path.mkdir()
    return path


def _write(path, text):
    path.write_text(text)
    return path


def expand(argv, names):
    return [names.get(a, a) if isinstance(a, str) else a for a in argv]


REFUSED = [
    # ---------------------------------------------------------------- argparse (one line, exit 2)
    ([], ["avoidman", "error", "COMMAND"]),
    (["nonsense"], ["invalid choice", "nonsense"]),
    (["analyze"], ["required", "--q"]),
    (["analyze", "pa10", "--q", "abc"], ["--q", "invalid float value"]),
    (["map", "planar4", "--target", "1"], ["--target"]),
    (["map", *MAP[1:], "--unit", "km", "--out", "{new_png}"], ["--unit", "km"]),
    (["map", *MAP[1:], "--index", "energy", "--out", "{new_png}"], ["--index"]),
    (["map", *MAP[1:], "--branch", "up", "--out", "{new_png}"], ["--branch"]),
    (["map", *MAP[1:], "--joints", "1", "x", "--out", "{new_png}"], ["--joints"]),
    ([*SIM, "--controller", "bogus", "--out", "{new}"], ["--controller", "bogus"]),
    ([*SIM, "--seed", "1.5", "--out", "{new}"], ["--seed", "1.5"]),
    ([*SIM, "--duration", "ten", "--out", "{new}"], ["--duration", "ten"]),
    ([*SIM], ["--out", "required"]),
    ([*SIM, "--out", "{new}", "--viewer", "--no-viewer"], ["not allowed"]),
    (["demo", "mars"], ["invalid choice", "mars"]),
    (["view", "planar4"], ["--q", "required"]),
    # ---------------------------------------------------------------------------- analyze
    (["analyze", "pa10", "--q", "1", "2"], ["--q", "shape (7,)"]),
    (["analyze", "pa10", "--q", *["nan"] * 7], ["--q", "finite"]),
    (["analyze", "pa10", "--q", *["inf"] * 7], ["--q", "finite"]),
    (["analyze", "pa10", "--q", *["1e400"] * 7], ["--q", "finite"]),
    (["analyze", "nothing", "--q", "1"], ["unknown robot", "pa10"]),
    (["analyze", "pa1O", "--q", "1"], ["unknown robot", "did you mean 'pa10'"]),
    (["analyze", "planar:1,x", *PLANAR_Q], ["ROBOT", "planar lengths"]),
    (["analyze", "planar:", "--q", "1"], ["ROBOT", "planar lengths"]),
    (["analyze", "planar:1,,1", "--q", "1"], ["ROBOT", "planar lengths"]),
    (["analyze", "planar:1e300,1,1,1", *PLANAR_Q], ["lengths"]),
    (["analyze", "planar:-1,1,1,1", *PLANAR_Q], ["lengths"]),
    (["analyze", "planar:0,1,1,1", *PLANAR_Q], ["lengths"]),
    (["analyze", "planar:nan,1,1,1", *PLANAR_Q], ["lengths"]),
    (["analyze", "planar:inf,1,1,1", *PLANAR_Q], ["lengths"]),
    (["analyze", "planar:" + ",".join(["1"] * 201), "--q", "0"], ["lengths", "200"]),
    (["analyze", "pa10", "--task", "abc", *PA10_Q], ["unknown task"]),
    (["analyze", "planar4", "--task", "full", *PLANAR_Q], ["task"]),
    (["analyze", "pa10", "--ee-frame", "nope", *PA10_Q], ["end-effector frame", "nope"]),
    (["analyze", "pa10", *PA10_Q, "--order", "0"], ["--order", "between 1 and 6"]),
    (["analyze", "pa10", *PA10_Q, "--order", "7"], ["--order", "between 1 and 6"]),
    (["analyze", "pa10", *PA10_Q, "--order", "x"], ["--order", "1-based integers"]),
    (["analyze", "pa10", *PA10_Q, "--order", "3,3"], ["--order", "twice"]),
    (["analyze", "pa10", *PA10_Q, "--order", ","], ["--order", "at least one"]),
    (["analyze", "pa10", *PA10_Q, "--order", "2.5"], ["--order", "1-based integers"]),
    (["analyze", "{missing_urdf}", "--q", "1"], ["missing.urdf"]),
    (["analyze", "{garbage_urdf}", "--q", "1"], ["garbage.urdf"]),
    (["analyze", "{dir}", "--q", "1"], ["adir"]),
    # -------------------------------------------------------------------------------- map
    ([*MAP, "--out", "{dir}"], ["--out", "is a directory"]),
    ([*MAP, "--out", "{new}"], ["--out", ".png"]),
    ([*MAP, "--out", "{below_file_png}"], ["--out", "existing file"]),
    ([*MAP, "--out", "{unwritable_png}"], ["--out", "cannot write"]),
    (["map", "planar4", "--target", "100", "100", "--out", "{new_png}"], ["--target", "reaches"]),
    (["map", "planar4", "--target", "nan", "0", "--out", "{new_png}"], ["--target", "finite"]),
    (["map", "planar4", "--target", "inf", "0", "--out", "{new_png}"], ["--target", "finite"]),
    (["map", "planar4", "--target", "3", "1e-9", "--unit", "km", "--out", "x"], ["--unit"]),
    (["map", "planar4", "--target", "450", "0", "--unit", "cm", "--out", "{new_png}"], ["reaches"]),
    ([*MAP[:5], "--step", "0", "--out", "{new_png}"], ["step_deg", "positive"]),
    ([*MAP[:5], "--step", "-1", "--out", "{new_png}"], ["step_deg", "positive"]),
    ([*MAP[:5], "--step", "nan", "--out", "{new_png}"], ["step_deg"]),
    ([*MAP[:5], "--step", "inf", "--out", "{new_png}"], ["step_deg"]),
    ([*MAP[:5], "--step", "7", "--out", "{new_png}"], ["step_deg", "divide 360"]),
    ([*MAP[:5], "--step", "400", "--out", "{new_png}"], ["step_deg", "180"]),
    ([*MAP[:5], "--step", "0.01", "--out", "{new_png}"], ["grid points", "3600"]),
    ([*MAP, "--joints", "1", "1", "--out", "{new_png}"], ["joints", "different"]),
    ([*MAP, "--joints", "0", "1", "--out", "{new_png}"], ["joint"]),
    ([*MAP, "--joints", "3", "4", "--out", "{new_png}"], ["not free"]),
    ([*MAP, "--peaks", "-1", "--out", "{new_png}"], ["--peaks", ">= 0"]),
    ([*MAP, "--index", "amsip", "--out", "{new_png}"], ["--scenario"]),
    ([*MAP, "--index", "amsip", "--scenario", "nowhere", "--out", "{new_png}"], ["nowhere"]),
    ([*MAP, "--scenario", "{missing_toml}", "--out", "{new_png}"], ["missing.toml"]),
    (["map", "pa10", "--target", "0.5", "0.5", "--out", "{new_png}"], ["planar"]),
    (["map", "planar:1,1", "--target", "1", "1", "--out", "{new_png}"], ["joint"]),
    (["map", "planar:1,x", "--target", "1", "1", "--out", "{new_png}"], ["planar lengths"]),
    # --------------------------------------------------------------------------- simulate
    ([*SIM, "--out", "{file}"], ["--out", "existing file"]),
    ([*SIM, "--out", "{below_file}"], ["--out", "existing file"]),
    ([*SIM, "--out", "{unwritable}"], ["--out", "cannot write"]),
    ([*SIM, "--out", "{new}", "--export-html", "{dir}"], ["--export-html", "directory"]),
    ([*SIM, "--out", "{new}", "--export-html", "{below_file}"], ["--export-html"]),
    ([*SIM, "--out", "{new}", "--duration", "inf"], ["--duration", "finite positive"]),
    ([*SIM, "--out", "{new}", "--duration", "nan"], ["--duration", "finite positive"]),
    ([*SIM, "--out", "{new}", "--duration", "-1"], ["--duration", "finite positive"]),
    ([*SIM, "--out", "{new}", "--duration", "0"], ["--duration", "finite positive"]),
    ([*SIM, "--out", "{new}", "--duration", "1e9"], ["--duration", "beyond the bound"]),
    ([*SIM, "--out", "{new}", "--duration", "1e300"], ["--duration", "beyond the bound"]),
    ([*SIM, "--out", "{new}", "--seed", "-1"], ["--seed", "non-negative"]),
    ([*SIM, "--out", "{new}", "--port", "0"], ["--port"]),
    ([*SIM, "--out", "{new}", "--hold", "-1"], ["--hold"]),
    ([*SIM, "--out", "{new}", "--speed", "0"], ["--speed"]),
    ([*SIM, "--out", "{new}", "--speed", "inf"], ["--speed"]),
    (["simulate", "nowhere", "--out", "{new}"], ["unknown scenario", "nowhere"]),
    (["simulate", "planar_step", "--out", "{new}"], ["did you mean 'planar_steps'"]),
    (["simulate", "{missing_toml}", "--out", "{new}"], ["missing.toml", "no such file"]),
    (["simulate", "{dir_toml}", "--out", "{new}"], ["d.toml", "directory"]),
    # ------------------------------------------------------------------------------- view
    (["view", "planar4", "--q", "1", "2", "--no-hold"], ["--q", "4 joint values"]),
    (["view", "planar4", "--q", "a", "b", "c", "d", "--no-hold"], ["--q", "numbers"]),
    (["view", "planar4", "--q", "nan", "0", "0", "0", "--no-hold"], ["--q", "finite"]),
    (["view", "planar4", "--q", "1,2,3,inf", "--no-hold"], ["--q", "finite"]),
    ([*VIEW, "--export-html", "{dir}"], ["--export-html", "directory"]),
    ([*VIEW, "--export-html", "{below_file}"], ["--export-html", "existing file"]),
    ([*VIEW, "--port", "70000"], ["--port"]),
    ([*VIEW, "--order", "4"], ["--order"]),
    (["view", "nothing", *PLANAR_Q, "--no-hold"], ["unknown robot"]),
    # ------------------------------------------------------------------------------ sweep
    (["sweep", "static_study", "--out", "{file}"], ["--out", "existing file"]),
    (["sweep", "static_study", "--out", "{below_file}"], ["--out", "existing file"]),
    (["sweep", "static_study", "--out", "{unwritable}"], ["--out", "cannot write"]),
    (["sweep", "nothing.toml", "--out", "{new}"], ["nothing.toml"]),
    (["sweep", "{missing_toml}", "--out", "{new}"], ["missing.toml"]),
    (["sweep", "static_study", "--out", "{new}", "--workers", "0"], ["--workers"]),
    # ------------------------------------------------------------------------------- demo
    ([*DEMO, "--out", "{file}"], ["--out", "existing file"]),
    ([*DEMO, "--out", "{unwritable}"], ["--out", "cannot write"]),
    ([*DEMO, "--out", "{new}", "--duration", "nan"], ["--duration"]),
    ([*DEMO, "--out", "{new}", "--duration", "-5"], ["--duration"]),
    ([*DEMO, "--out", "{new}", "--duration", "1e12"], ["--duration", "beyond the bound"]),
    ([*DEMO, "--out", "{new}", "--seed", "-3"], ["--seed"]),
    ([*DEMO, "--out", "{new}", "--port", "-1"], ["--port"]),
]


@pytest.mark.parametrize(("argv", "words"), REFUSED, ids=[" ".join(a)[:60] for a, _ in REFUSED])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, words):
    names = paths(tmp_path)
    assert_cli_refuses(expand(argv, names), [names.get(w, w) for w in words], capsys)
    assert not (tmp_path / "new").exists() or not any((tmp_path / "new").iterdir())
    assert not (tmp_path / "new.png").exists()


ACCEPTED = [
    (["robots"], "pa10"),
    (["analyze", "planar4", *PLANAR_Q], "part-non-singular"),
    (["analyze", "planar:1,1,1,1", *PLANAR_Q, "--json"], '"rank"'),
    (["analyze", "pa10", *PA10_Q, "--order", "3,4"], "stage 3"),
    (["analyze", "planar4", "--q", "20", "30", "40", "50", "--deg"], "holds"),
    ([*MAP, "--out", "{new_png}"], "wrote"),
    (
        [
            "map",
            "planar4",
            "--target",
            "100",
            "100",
            "--unit",
            "cm",
            "--step",
            "30",
            "--no-progress",
            "--out",
            "{new_png}",
        ],
        "peak 1",
    ),
    ([*MAP, "--peaks", "0", "--out", "{new_png}"], "reachable cells"),
]


@pytest.mark.parametrize(("argv", "word"), ACCEPTED, ids=[" ".join(a)[:60] for a, _ in ACCEPTED])
def test_good_input_is_accepted(tmp_path, capsys, argv, word):
    names = paths(tmp_path)
    with use_engine("numpy"):  # no kernels compiled for a 12 x 12 map
        code, out, err = cli(expand(argv, names), capsys)
    assert code == 0, err
    assert word in out
    if "{new_png}" in argv:
        assert (tmp_path / "new.png").stat().st_size > 0  # exactly where --out says
        assert f"wrote {names['{new_png}']}" in out


# ----------------------------------------------------------------------------- bugs vs input
def test_a_bug_in_a_command_shows_its_traceback(monkeypatch, capsys):
    def broken(args):
        return {}["missing"]  # a KeyError: a bug, not bad input

    from avoidman.cli import robots

    monkeypatch.setattr(robots, "run", broken)
    with pytest.raises(KeyError):
        main(["robots"])


def test_the_console_script_prints_a_traceback_for_a_bug_and_one_line_for_bad_input(tmp_path):
    bug = (
        "import sys, avoidman.cli.robots as r; r.run = lambda args: {}['missing']; "
        "from avoidman.cli import main; sys.exit(main(['robots']))"
    )
    crashed = subprocess.run([sys.executable, "-c", bug], capture_output=True, text=True)
    assert crashed.returncode == 1
    assert "Traceback" in crashed.stderr and "KeyError" in crashed.stderr
    refused = subprocess.run(
        [sys.executable, "-m", "avoidman", "analyze", "pa10", "--q", "1"],
        capture_output=True,
        text=True,
    )
    assert refused.returncode == 2
    assert refused.stderr.strip().count("\n") == 0 and "--q" in refused.stderr


def test_help_exits_0_in_process(capsys):
    assert main(["--help"]) == 0
    assert "COMMAND" in capsys.readouterr().out
    assert avoidman.cli.USAGE_ERROR == 2
