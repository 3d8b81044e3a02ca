"""URDFs are checked before Pinocchio sees them: every malformed file gets a clear RobotLoadError."""

from __future__ import annotations

import glob
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import avoidman as am
from avoidman.errors import RobotLoadError
from avoidman.kinematics.urdf_validation import read_urdf, validate_urdf
from avoidman.kinematics.zoo import example_robot_data_directory

LIMIT = "<limit lower='-1' upper='1' effort='1' velocity='1'/>"


def limit_tag(**attributes) -> str:
    """A <limit> with effort 1 and the given attributes (None drops one)."""
    values = {"effort": "1", **attributes}
    return "<limit " + " ".join(f"{k}='{v}'" for k, v in values.items() if v is not None) + "/>"


def link(*names: str) -> str:
    return "".join(f"<link name='{name}'/>" for name in names)


def joint(name, parent, child, kind="revolute", axis="0 0 1", limit=LIMIT, extra="", xyz="0 0 0.1"):
    axis_tag = "" if axis is None else f"<axis xyz='{axis}'/>"
    return (
        f"<joint name='{name}' type='{kind}'><parent link='{parent}'/><child link='{child}'/>"
        f"<origin xyz='{xyz}'/>{axis_tag}{limit}{extra}</joint>"
    )


def robot(*parts: str) -> str:
    return "<robot name='r'>" + "".join(parts) + "</robot>"


def arm(*chain_extra: str, first: str | None = None) -> str:
    """A 3-joint chain base-l1-l2-l3 with an EE link, plus ``chain_extra``."""
    return robot(
        link("base", "l1", "l2", "l3", "ee"),
        first or joint("j1", "base", "l1"),
        joint("j2", "l1", "l2"),
        joint("j3", "l2", "l3"),
        joint("ee_joint", "l3", "ee", kind="fixed", axis=None, limit=""),
        *chain_extra,
    )


# (case, document, words the message must hold)
MALFORMED = [
    ("empty", "", ["empty"]),
    ("not XML", "<robot name='r'><link name='a'></robot", ["well-formed XML"]),
    ("binary", "\x00\x01\x02garbage", ["well-formed XML"]),
    ("wrong root", "<sdf version='1.6'><model name='m'/></sdf>", ["<sdf>", "<robot>"]),
    (
        "xacro",
        "<robot xmlns:xacro='http://www.ros.org/wiki/xacro' name='r'>"
        "<xacro:property name='l' value='1'/><link name='a'/></robot>",
        ["xacro"],
    ),
    ("xacro expression", robot(link("a", "b"), joint("j", "a", "b", xyz="${l} 0 0")), ["xacro"]),
    ("no links", "<robot name='r'></robot>", ["no <link>"]),
    ("unnamed link", robot("<link/>"), ["without a name"]),
    ("duplicate link", robot(link("a", "b", "b"), joint("j", "a", "b")), ["two links", "'b'"]),
    (
        "duplicate joint",
        robot(link("a", "b", "c"), joint("j", "a", "b"), joint("j", "b", "c")),
        ["two joints", "'j'"],
    ),
    (
        "two parents",
        robot(
            link("a", "b", "c"), joint("j1", "a", "b"), joint("j2", "b", "c"), joint("j3", "a", "c")
        ),
        ["'c'", "two parent joints", "'j2'", "'j3'"],
    ),
    (
        "cycle",
        robot(
            link("a", "b", "c", "d"),
            joint("j1", "a", "b"),
            joint("j2", "b", "c"),
            joint("j3", "c", "d"),
            joint("j4", "d", "b"),
        ),
        ["two parent joints", "'b'"],
    ),
    (
        "cycle without a root",
        robot(link("a", "b"), joint("j1", "a", "b"), joint("j2", "b", "a")),
        ["cycle", "j1", "j2"],
    ),
    (
        "several roots",
        robot(link("a", "b", "c", "d"), joint("j1", "a", "b"), joint("j2", "c", "d")),
        ["2 root links", "a", "c"],
    ),
    ("dangling child", robot(link("a"), joint("j", "a", "zz")), ["'zz'", "not a <link>"]),
    ("dangling parent", robot(link("b"), joint("j", "zz", "b")), ["'zz'", "not a <link>"]),
    ("own parent", robot(link("a", "b"), joint("j", "b", "b")), ["own parent"]),
    (
        "no parent tag",
        robot(link("a", "b"), "<joint name='j' type='fixed'><child link='b'/></joint>"),
        ["no <parent"],
    ),
    (
        "unknown type",
        robot(link("a", "b"), joint("j", "a", "b", kind="hinge")),
        ["'hinge'", "joint type"],
    ),
    (
        "zero axis",
        robot(link("a", "b"), joint("j", "a", "b", axis="0 0 0")),
        ["axis", "not a direction"],
    ),
    (
        "tiny axis",
        robot(link("a", "b"), joint("j", "a", "b", axis="0 0 1e-300")),
        ["not a direction"],
    ),
    ("nan axis", robot(link("a", "b"), joint("j", "a", "b", axis="nan 0 1")), ["axis", "finite"]),
    ("short axis", robot(link("a", "b"), joint("j", "a", "b", axis="0 1")), ["axis", "3 finite"]),
    ("text axis", robot(link("a", "b"), joint("j", "a", "b", axis="x y z")), ["axis", "'x y z'"]),
    (
        "nan origin",
        robot(link("a", "b"), joint("j", "a", "b", xyz="nan 0 0")),
        ["origin xyz", "finite"],
    ),
    ("inf origin", robot(link("a", "b"), joint("j", "a", "b", xyz="0 inf 0")), ["origin xyz"]),
    (
        "no limit",
        robot(link("a", "b"), joint("j", "a", "b", limit="")),
        ["needs a <limit>", "continuous"],
    ),
    (
        "no velocity",
        robot(
            link("a", "b"), joint("j", "a", "b", limit="<limit lower='-1' upper='1' effort='1'/>")
        ),
        ["no velocity"],
    ),
    (
        "no effort",
        robot(
            link("a", "b"), joint("j", "a", "b", limit="<limit lower='-1' upper='1' velocity='1'/>")
        ),
        ["no effort"],
    ),
    (
        "nan limit",
        robot(
            link("a", "b"), joint("j", "a", "b", limit=limit_tag(lower="nan", upper=1, velocity=1))
        ),
        ["lower", "finite"],
    ),
    (
        "inf limit",
        robot(
            link("a", "b"), joint("j", "a", "b", limit=limit_tag(lower="-inf", upper=1, velocity=1))
        ),
        ["lower", "finite"],
    ),
    (
        "negative velocity",
        robot(
            link("a", "b"), joint("j", "a", "b", limit=limit_tag(lower=-1, upper=1, velocity=-2))
        ),
        ["velocity", "negative"],
    ),
    (
        "mimic of nothing",
        robot(
            link("a", "b", "c"),
            joint("j1", "a", "b"),
            joint("j2", "b", "c", extra="<mimic joint='zz'/>"),
        ),
        ["mimic", "'zz'", "no joint"],
    ),
    (
        "mimic of itself",
        robot(link("a", "b"), joint("j1", "a", "b", extra="<mimic joint='j1'/>")),
        ["mimic", "itself"],
    ),
    (
        "mimic of a fixed joint",
        robot(
            link("a", "b", "c"),
            joint("j1", "a", "b", kind="fixed", limit=""),
            joint("j2", "b", "c", extra="<mimic joint='j1'/>"),
        ),
        ["mimic", "fixed joint"],
    ),
    (
        "mimic nan multiplier",
        robot(
            link("a", "b", "c"),
            joint("j1", "a", "b"),
            joint("j2", "b", "c", extra="<mimic joint='j1' multiplier='nan'/>"),
        ),
        ["multiplier", "finite"],
    ),
    (
        "negative mass",
        robot("<link name='a'><inertial><mass value='-1'/></inertial></link>"),
        ["mass", "negative"],
    ),
]


@pytest.mark.parametrize(("case", "document", "words"), MALFORMED, ids=[c[0] for c in MALFORMED])
def test_malformed_urdf_is_refused_naming_the_file_and_the_problem(tmp_path, case, document, words):
    path = tmp_path / "arm.urdf"
    path.write_text(document)
    with pytest.raises(RobotLoadError) as caught:
        am.load_robot(path, load_geometry=False)
    assert caught.value.source == os.fspath(path)
    assert str(path) in str(caught.value)
    for word in words:
        assert word in caught.value.problem, (case, caught.value.problem)


def test_two_parent_links_do_not_crash_the_interpreter(tmp_path):
    path = tmp_path / "two_parents.urdf"
    path.write_text(MALFORMED[[c[0] for c in MALFORMED].index("two parents")][1])
    code = f"import avoidman as am\ntry:\n am.load_robot({str(path)!r})\nexcept am.errors.RobotLoadError as e:\n print('refused', e)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "refused" in done.stdout and "two parent joints" in done.stdout


@pytest.mark.parametrize(
    ("limit", "words"),
    [
        (limit_tag(lower=1, upper=-1, velocity=1), ["'j2'", "lower 1 > upper -1"]),
        (
            limit_tag(lower=0.5, upper=0.5, velocity=1),
            ["'j2'", "lower == upper == 0.5", "cannot move"],
        ),
        (limit_tag(velocity=1), ["'j2'", "default to 0"]),
        (limit_tag(lower=-1, upper=1, velocity=0), ["'j2'", "velocity=0"]),
    ],
)
def test_chain_joint_without_motion_is_refused_never_unlimited(tmp_path, limit, words):
    path = tmp_path / "arm.urdf"
    path.write_text(
        robot(
            link("base", "l1", "l2", "l3"),
            joint("j1", "base", "l1"),
            joint("j2", "l1", "l2", limit=limit),
            joint("j3", "l2", "l3"),
        )
    )
    with pytest.raises(RobotLoadError) as caught:
        am.load_robot(path, load_geometry=False)
    for word in words:
        assert word in caught.value.problem


def test_off_chain_joint_without_motion_is_locked_and_the_arm_loads(tmp_path):
    path = tmp_path / "arm.urdf"
    bad = limit_tag(lower=1, upper=-1, velocity=0)
    path.write_text(arm(link("finger"), joint("finger_joint", "l3", "finger", limit=bad)))
    loaded = am.load_robot(path, ee_frame="ee", load_geometry=False)
    assert loaded.joint_names == ["j1", "j2", "j3"]
    assert np.all(loaded.lower == -1) and np.all(loaded.upper == 1)


def test_mimic_on_the_chain_is_refused(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(
        robot(
            link("base", "l1", "l2", "l3"),
            joint("j1", "base", "l1"),
            joint("j2", "l1", "l2", extra="<mimic joint='j1' multiplier='2'/>"),
            joint("j3", "l2", "l3"),
        )
    )
    with pytest.raises(RobotLoadError, match=r"'j2' on the chain .* mimics 'j1'"):
        am.load_robot(path, load_geometry=False)


def test_off_chain_mimic_of_a_chain_joint_is_refused(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(arm(link("f"), joint("fj", "l3", "f", extra="<mimic joint='j2'/>")))
    with pytest.raises(RobotLoadError, match=r"'fj', off the chain .* mimics the chain joint 'j2'"):
        am.load_robot(path, ee_frame="ee", load_geometry=False)


def test_mimic_between_locked_fingers_is_supported(tmp_path):
    path = tmp_path / "arm.urdf"
    fingers = (
        link("f1", "f2"),
        joint("fj1", "l3", "f1", kind="prismatic"),
        joint("fj2", "l3", "f2", kind="prismatic", extra="<mimic joint='fj1'/>"),
    )
    path.write_text(arm(*fingers))
    loaded = am.load_robot(path, ee_frame="ee", load_geometry=False)
    assert loaded.joint_names == ["j1", "j2", "j3"]


def test_two_moving_branches_without_ee_frame_are_refused_naming_them(tmp_path):
    path = tmp_path / "arm.urdf"
    fingers = (link("f1", "f2"), joint("fj1", "l3", "f1"), joint("fj2", "l3", "f2"))
    path.write_text(arm(*fingers))
    with pytest.raises(RobotLoadError) as caught:
        am.load_robot(path, load_geometry=False)
    for word in ("branches at link 'l3'", "fj1 → f1", "fj2 → f2", "end frames: ee, f1, f2"):
        assert word in caught.value.problem
    assert am.load_robot(path, ee_frame="ee", load_geometry=False).n == 3


def test_several_end_frames_without_ee_frame_are_refused_naming_them(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(arm(link("tool0"), joint("tool_joint", "l3", "tool0", kind="fixed", limit="")))
    with pytest.raises(RobotLoadError, match=r"'j3' carries 2 end frames \(ee, tool0\)"):
        am.load_robot(path, load_geometry=False)


def test_one_end_frame_is_the_default_ee(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(arm())
    assert am.load_robot(path, load_geometry=False).ee_frame == "ee"


def test_a_tree_of_fixed_joints_only_is_not_an_arm(tmp_path):
    path = tmp_path / "box.urdf"
    path.write_text(robot(link("a", "b"), joint("j", "a", "b", kind="fixed", limit="")))
    with pytest.raises(RobotLoadError, match="no moving joint"):
        am.load_robot(path, load_geometry=False)


@pytest.mark.parametrize("kind", ["missing", "directory", "fifo", "device"])
def test_files_that_cannot_be_read_as_urdf_are_refused(tmp_path, kind):
    path = {
        "missing": tmp_path / "none.urdf",
        "directory": tmp_path,
        "fifo": tmp_path / "pipe.urdf",
        "device": Path("/dev/zero"),
    }[kind]
    if kind == "fifo":
        os.mkfifo(path)
    with pytest.raises(RobotLoadError) as caught:
        read_urdf(path)
    assert caught.value.source == os.fspath(path)
    words = {
        "missing": "not found",
        "directory": "directory",
        "fifo": "regular",
        "device": "regular",
    }
    assert words[kind] in caught.value.problem


def test_unreadable_file_is_refused(tmp_path):
    path = tmp_path / "secret.urdf"
    path.write_text(arm())
    path.chmod(0)
    if os.access(path, os.R_OK):  # root reads anything: check through a path that fails to open
        path = tmp_path / "dir.urdf"
        path.mkdir()
        (path / "x").write_text("")
        with pytest.raises(RobotLoadError, match="directory"):
            read_urdf(path)
        return
    with pytest.raises(RobotLoadError, match="cannot read"):
        read_urdf(path)


def test_a_declared_encoding_other_than_utf8_is_read(tmp_path):
    path = tmp_path / "latin.urdf"
    text = "<?xml version='1.0' encoding='ISO-8859-1'?>" + arm().replace(
        "name='r'", "name='bras é'"
    )
    path.write_bytes(text.encode("latin-1"))
    assert am.load_robot(path, load_geometry=False).n == 3


def _random_tree(data, size):
    """A random valid URDF tree: link k's parent is one of links 0..k-1; random joint types."""
    parents = [data.draw(st.integers(0, k - 1)) for k in range(1, size)]
    moving = [data.draw(st.booleans()) for _ in range(1, size)]
    parts = [link(*[f"l{k}" for k in range(size)])]
    for k, (parent, moves) in enumerate(zip(parents, moving, strict=True), start=1):
        kind, limit = ("revolute", LIMIT) if moves else ("fixed", "")
        parts.append(joint(f"j{k}", f"l{parent}", f"l{k}", kind=kind, limit=limit))
    return parents, moving, parts


def _brute_force_default_ee(parents, moving):
    """The EE by pairwise ancestry: moving joints must be nested, one leaf after the last one."""

    def ancestors(k):  # links above link k (0-based link numbers)
        out = []
        while k != 0:
            k = parents[k - 1]
            out.append(k)
        return out

    moving_children = [k for k in range(1, len(parents) + 1) if moving[k - 1]]
    if not moving_children:
        return None
    for a in moving_children:
        for b in moving_children:
            if a != b and a not in ancestors(b) and b not in ancestors(a):
                return None  # two moving joints on different branches
    last = max(moving_children, key=lambda k: len(ancestors(k)))
    below = [k for k in range(len(parents) + 1) if k == last or last in ancestors(k)]
    leaves = [k for k in below if k not in parents]
    return f"l{leaves[0]}" if len(leaves) == 1 else None


@settings(max_examples=150, deadline=None)
@given(data=st.data(), size=st.integers(2, 12))
def test_default_ee_matches_a_brute_force_rule_on_random_trees(data, size):
    parents, moving, parts = _random_tree(data, size)
    tree = validate_urdf(robot(*parts), "random")
    for k in range(1, size):
        assert [j.name for j in tree.path_to(f"l{k}")][-1] == f"j{k}"
    expected = _brute_force_default_ee(parents, moving)
    if expected is None:
        with pytest.raises(RobotLoadError):
            tree.default_ee()
    else:
        assert tree.default_ee() == expected


@settings(max_examples=100, deadline=None)
@given(data=st.data(), size=st.integers(3, 12))
def test_random_trees_broken_into_graphs_are_refused(data, size):
    parents, _, parts = _random_tree(data, size)
    child = data.draw(st.integers(1, size - 1))
    breakage = data.draw(st.sampled_from(["second parent", "cycle", "orphan"]))
    if breakage == "second parent":
        other = data.draw(
            st.integers(0, size - 1).filter(lambda k: k not in (child, parents[child - 1]))
        )
        parts.append(joint("extra", f"l{other}", f"l{child}", kind="fixed", limit=""))
        words = "two parent joints"
    elif breakage == "cycle":  # re-hang `child` below one of its own descendants (or itself)
        below = [k for k in range(size) if k == child or _descends(parents, k, child)]
        new_parent = data.draw(st.sampled_from(below))
        parts[child] = joint(f"j{child}", f"l{new_parent}", f"l{child}", kind="fixed", limit="")
        words = "own parent" if new_parent == child else "cycle"
    else:
        parts.append(link("orphan"))
        words = "root links"
    with pytest.raises(RobotLoadError, match=words):
        validate_urdf(robot(*parts), "broken")


def _descends(parents, k, ancestor):
    while k != 0:
        k = parents[k - 1]
        if k == ancestor:
            return True
    return False


ERD_FILES = sorted(
    glob.glob(os.fspath(example_robot_data_directory() / "**" / "*.urdf"), recursive=True)
)


def test_validation_reads_every_example_robot_data_tree_as_pinocchio_does():
    accepted = 0
    for file in ERD_FILES:
        try:
            text, tree = read_urdf(file)
        except RobotLoadError:
            continue
        accepted += 1
        model = pin.buildModelFromXML(text)
        moving = {j.name: j for j in tree.joints.values() if j.moves}
        assert set(model.names[1:]) == set(moving), file
        for k in range(1, model.njoints):  # the nearest moving ancestor is Pinocchio's parent
            above = [j.name for j in tree.path_to(moving[model.names[k]].parent) if j.moves]
            assert (above[-1] if above else "universe") == model.names[model.parents[k]], file
    assert accepted >= 0.9 * len(ERD_FILES)
