"""Loading robots into Pinocchio: bundled URDFs, planar n-link arms, example-robot-data, any URDF."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from .chain import joint_axis
from .planar_urdf import planar_urdf
from .robot import Robot
from .tasks import TASK_ROWS

#: Bundled robots: file name, end-effector frame.
BUNDLED = {
    "pa10": ("pa10.urdf", "ee"),
    "planar4": ("planar4.urdf", "ee"),
    "planar7": ("planar7.urdf", "ee"),
}

#: example-robot-data arms that avoidman documents and tests (any other serial one also loads).
EXAMPLE_ARMS = ("panda", "ur3", "ur5", "ur10", "kinova", "xarm7", "z1", "so100", "so101")


def robots_directory() -> Path:
    """Folder of the bundled URDFs: inside the installed wheel, or ``robots/`` of a source tree."""
    installed = Path(__file__).resolve().parent.parent / "data" / "robots"
    if installed.is_dir():
        return installed
    source_tree = Path(__file__).resolve().parents[2] / "robots"
    if source_tree.is_dir():
        return source_tree
    raise FileNotFoundError(
        f"bundled robots not found in {installed} or {source_tree}; reinstall avoidman"
    )


def example_robot_names() -> list[str]:
    """Names example-robot-data can load (its ``ROBOTS`` table)."""
    import example_robot_data

    return sorted(example_robot_data.ROBOTS)


def available_robots() -> dict[str, str]:
    """What :func:`load_robot` accepts, name → description."""
    choices = {
        "pa10": "Mitsubishi PA10-7C, 7 revolute joints, task xyz (bundled)",
        "planar4": "planar 4-link arm, links 1.0 m, task xy (bundled)",
        "planar7": "planar 7-link arm, links 0.2 m, task xy (bundled)",
        "planar": "any planar n-link arm: load_robot('planar', lengths=[...])",
    }
    for name in EXAMPLE_ARMS:
        choices[name] = "example-robot-data arm"
    choices["<path>.urdf"] = "any fixed-base serial URDF (ee_frame=..., task=...)"
    return choices


def load_robot(
    name: str | os.PathLike,
    *,
    lengths: Sequence[float] | None = None,
    task: str | None = None,
    ee_frame: str | None = None,
    tip_frames: Sequence[str] | None = None,
    package_dirs: Sequence[str | os.PathLike] | None = None,
    load_geometry: bool = True,
    base_yaw_deg: float = 0.0,
    base_position: Sequence[float] = (0.0, 0.0, 0.0),
) -> Robot:
    """Load a robot into Pinocchio as an avoidman :class:`Robot` (docs/theory.md §9).

    Args:
        name: a bundled name (``"pa10"``, ``"planar4"``, ``"planar7"``), ``"planar"`` (with
            ``lengths``), an example-robot-data name (``"panda"``, ``"ur5"``, …) or a URDF path.
        lengths: link lengths in metres, for ``"planar"``.
        task: ``"xy"``, ``"xyz"``, ``"xy+rz"``, ``"full"`` (default: ``"xy"`` for planar arms,
            ``"xyz"`` otherwise).
        ee_frame: the end-effector frame; default: the bundled robot's EE, otherwise the last
            frame carried by the last joint of the chain (the chain ends where the kinematic tree
            first branches, e.g. at a gripper's fingers, which are locked at their neutral value).
        tip_frames: frames whose origins are the tips of links 1..n - 1 (or 1..n, the last then
            being the EE); default: the origins of joints 2..n, then the EE frame.
        package_dirs: where URDF ``package://`` meshes are looked up.
        load_geometry: also load visual and collision geometry (needed by the viewer).
        base_yaw_deg, base_position: where the robot's base stands in the world: turned by this
            many degrees about the world z axis, then moved to this point (metres). The default
            is the URDF's own base frame.

    Raises:
        ValueError: unknown name (the message lists the choices), unknown frame or task,
            malformed URDF, unsupported joint type, a non-redundant task.
        FileNotFoundError: a URDF path that does not exist.
    """
    if task is not None and task not in TASK_ROWS:
        raise ValueError(f"unknown task {task!r}; choose one of {', '.join(TASK_ROWS)}")
    base = base_pose(base_yaw_deg, base_position)
    return _load(name, lengths, task, ee_frame, tip_frames, package_dirs, load_geometry, base)


def base_pose(yaw_deg: float, position: Sequence[float]) -> pin.SE3:
    """The base placement: a turn of ``yaw_deg`` about the world z axis, then ``position``.

    Raises:
        ValueError: a non-finite angle or a position that is not three finite numbers.
    """
    yaw = float(yaw_deg)
    point = np.asarray(position, dtype=float)
    if not np.isfinite(yaw) or point.shape != (3,) or not np.all(np.isfinite(point)):
        raise ValueError(
            f"the base pose needs a finite yaw (degrees) and three finite coordinates (metres), "
            f"got yaw {yaw_deg!r} and position {position!r}"
        )
    c, s = np.cos(np.deg2rad(yaw)), np.sin(np.deg2rad(yaw))
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return pin.SE3(rotation, point)


def _load(name, lengths, task, ee_frame, tip_frames, package_dirs, load_geometry, base) -> Robot:
    key = os.fspath(name)
    if key == "planar":
        if lengths is None:
            raise ValueError("load_robot('planar') needs lengths=[l1, l2, ...] in metres")
        xml = planar_urdf(lengths, name="planar")
        label = f"planar{len(lengths)}"
        return _from_urdf(xml, label, "ee", task, tip_frames, None, load_geometry, True, base)
    if lengths is not None:
        raise ValueError(f"lengths= is only for load_robot('planar'), not for {key!r}")
    if key in BUNDLED:
        filename, default_ee = BUNDLED[key]
        path = robots_directory() / filename
        return _from_urdf(
            path, key, ee_frame or default_ee, task, tip_frames, None, load_geometry, False, base
        )
    path = Path(key).expanduser()
    if key.lower().endswith(".urdf") or path.suffix.lower() == ".urdf" or os.sep in key:
        if not path.is_file():
            raise FileNotFoundError(f"URDF file not found: {path}")
        dirs = [os.fspath(d) for d in (package_dirs or [])] or [os.fspath(path.parent)]
        return _from_urdf(
            path, path.stem, ee_frame, task, tip_frames, dirs, load_geometry, False, base
        )
    if key in example_robot_names():
        return _from_example_robot_data(key, ee_frame, task, tip_frames, load_geometry, base)
    raise ValueError(
        f"unknown robot {key!r}; choose one of {', '.join(k for k in available_robots() if '<' not in k)}, "
        "another example-robot-data name, or a path to a .urdf file"
    )


def _from_urdf(
    source, label, ee_frame, task, tip_frames, package_dirs, load_geometry, is_xml, base
):
    try:
        if is_xml:
            model = pin.buildModelFromXML(source)
        else:
            model = pin.buildModelFromUrdf(os.fspath(source))
    except (RuntimeError, ValueError) as error:
        where = "the generated planar URDF" if is_xml else f"URDF file {source}"
        raise ValueError(f"could not parse {where}: {error}") from error
    geometry = None
    if load_geometry:
        geometry = _load_geometry(model, source, package_dirs, is_xml)
    origin = "planar generator" if is_xml else os.fspath(source)
    return _build(model, geometry, label, origin, ee_frame, task, tip_frames, base)


def _load_geometry(model, source, package_dirs, is_xml):
    """Visual and collision models, or ``None`` when the meshes cannot be found."""
    kinds = (pin.GeometryType.VISUAL, pin.GeometryType.COLLISION)
    try:
        if is_xml:
            return tuple(pin.buildGeomFromUrdfString(model, source, kind) for kind in kinds)
        dirs = list(package_dirs) if package_dirs else [os.fspath(Path(source).parent)]
        return tuple(
            pin.buildGeomFromUrdf(model, os.fspath(source), kind, package_dirs=dirs)
            for kind in kinds
        )
    except (RuntimeError, ValueError, OSError):
        return None


def _from_example_robot_data(key, ee_frame, task, tip_frames, load_geometry, base):
    import example_robot_data

    try:
        wrapper = example_robot_data.load(key)
    except Exception as error:  # the loaders raise assorted errors for missing files
        raise ValueError(f"example-robot-data could not load {key!r}: {error}") from error
    geometry = (wrapper.visual_model, wrapper.collision_model) if load_geometry else None
    return _build(
        wrapper.model, geometry, key, f"example-robot-data:{key}", ee_frame, task, tip_frames, base
    )


def default_ee_frame(model: pin.Model) -> str:
    """The last frame carried by the joint where the chain from the base first branches or ends."""
    children: dict[int, list[int]] = {k: [] for k in range(model.njoints)}
    for k in range(1, model.njoints):
        children[int(model.parents[k])].append(k)
    joint = 0
    while len(children[joint]) == 1:
        joint = children[joint][0]
    if joint == 0:
        raise ValueError("the model has no joint chain from its base (is it a fixed object?)")
    carried = [
        frame.name
        for frame in model.frames
        if frame.parentJoint == joint and frame.type != pin.FrameType.JOINT
    ]
    return carried[-1] if carried else model.names[joint]


def _frame_id(model: pin.Model, frame: str, role: str) -> int:
    if not model.existFrame(frame):
        names = [f.name for f in model.frames if f.type != pin.FrameType.JOINT]
        shown = ", ".join(names[-12:])
        raise ValueError(f"unknown {role} frame {frame!r}; the model has frames such as {shown}")
    return model.getFrameId(frame)


def _build(full_model, geometry, label, origin, ee_frame, task, tip_frames, base) -> Robot:
    if full_model.njoints > 1 and full_model.joints[1].shortname() in (
        "JointModelFreeFlyer",
        "JointModelPlanar",
        "JointModelSpherical",
    ):
        raise ValueError(
            f"{label}: floating bases are not supported (root joint is "
            f"{full_model.joints[1].shortname()}); avoidman needs a fixed-base arm"
        )
    ee = ee_frame or default_ee_frame(full_model)
    ee_id = _frame_id(full_model, ee, "end-effector")
    end_joint = full_model.frames[ee_id].parentJoint
    chain = []
    joint = end_joint
    while joint != 0:
        chain.append(joint)
        joint = int(full_model.parents[joint])
    chain.reverse()
    if not chain:
        raise ValueError(f"{label}: the end-effector frame {ee!r} is fixed to the world")
    for joint in chain:
        try:
            joint_axis(full_model.joints[joint])
        except ValueError as error:
            raise ValueError(f"{label}: joint {full_model.names[joint]!r}: {error}") from error
    locked = [k for k in range(1, full_model.njoints) if k not in chain]
    visual, collision = geometry if geometry else (None, None)
    if locked:
        neutral = pin.neutral(full_model)
        if geometry:
            model, (visual, collision) = pin.buildReducedModel(
                full_model, [visual, collision], locked, neutral
            )
        else:
            model = pin.buildReducedModel(full_model, locked, neutral)
    else:
        model = full_model.copy()
    if not base.isIdentity():
        _place_base(model, (visual, collision), base)
    n = model.njoints - 1
    tips = _tips(model, ee, tip_frames, n, label)
    names = [f"origin of {model.names[k + 1]}" for k in range(1, n)] + [ee]
    if tip_frames is not None:
        names = list(tip_frames) + ([ee] if len(tip_frames) == n - 1 else [])
    if task is None:
        task = "xy" if _is_planar(model) else "xyz"
    return Robot(
        model,
        name=label,
        task=task,
        ee_frame=ee,
        tips=tips,
        tip_frames=names,
        source=origin,
        visual_model=visual,
        collision_model=collision,
    )


def _place_base(model: pin.Model, geometry, base: pin.SE3) -> None:
    """Move everything fixed to the world by ``base``: the first joint, world frames, geometry."""
    model.jointPlacements[1] = base * model.jointPlacements[1]
    for k, frame in enumerate(model.frames):
        if frame.parentJoint == 0:
            frame.placement = base * frame.placement
            model.frames[k] = frame
    for geometry_model in geometry:
        if geometry_model is None:
            continue
        for item in geometry_model.geometryObjects:
            if item.parentJoint == 0:
                item.placement = base * item.placement


def _tips(model, ee, tip_frames, n, label):
    """(parent joint, offset) of every tip: joint origins 2..n then the EE, unless overridden."""
    ee_frame = model.frames[model.getFrameId(ee)]
    ee_tip = (int(ee_frame.parentJoint), np.array(ee_frame.placement.translation))
    if tip_frames is None:
        tips = [(k, np.array(model.jointPlacements[k + 1].translation)) for k in range(1, n)]
        return [*tips, ee_tip]
    if len(tip_frames) not in (n - 1, n):
        raise ValueError(
            f"{label}: tip_frames must name {n - 1} frames (tips of links 1..{n - 1}) or {n} "
            f"(the last being the EE), got {len(tip_frames)}"
        )
    tips = []
    for i, frame_name in enumerate(tip_frames, start=1):
        frame = model.frames[_frame_id(model, frame_name, f"tip (link {i})")]
        tips.append((int(frame.parentJoint), np.array(frame.placement.translation)))
    return tips if len(tip_frames) == n else [*tips, ee_tip]


def _is_planar(model: pin.Model) -> bool:
    """All joints revolute about world z at q = 0 and all joint origins at one height."""
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    heights = []
    for k in range(1, model.njoints):
        kind, axis = joint_axis(model.joints[k])
        world_axis = data.oMi[k].rotation @ axis
        if kind != "revolute" or not np.allclose(np.abs(world_axis), [0, 0, 1], atol=1e-9):
            return False
        heights.append(data.oMi[k].translation[2])
    return bool(np.ptp(heights) < 1e-9)
