"""Loading robots into Pinocchio: the robot zoo, planar n-link arms, any checked URDF file."""

from __future__ import annotations

import difflib
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import FrameNotFound, InputError, ResourceLimitError, RobotLoadError
from .chain import joint_axis
from .planar_urdf import planar_urdf
from .robot import Robot
from .tasks import task_rows
from .urdf_validation import UrdfTree, read_urdf, validate_urdf
from .zoo import ZOO, example_robot_data_file, example_robot_data_names

#: Most joints an arm's chain may have (the analysis holds n × m × n matrices per link tip).
MAX_JOINTS = 200


def available_robots() -> dict[str, str]:
    """What :func:`load_robot` accepts, name → description (the EE frame named)."""
    choices = {name: f"{robot.description}; EE {robot.ee_frame}" for name, robot in ZOO.items()}
    choices["planar"] = "any planar n-link arm: load_robot('planar', lengths=[...])"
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
    """Load a robot into Pinocchio as an avoidman :class:`Robot` (docs/theory.md §8).

    Every URDF is checked before Pinocchio reads it (tree, numbers, limits, axes, mimic
    joints: :func:`avoidman.kinematics.urdf_validation.validate_urdf`). The arm is the chain of
    joints from the base to the end-effector frame; every other joint (a gripper's fingers) is
    locked at its neutral value.

    Args:
        name: a name :func:`available_robots` lists (``"pa10"``, ``"ur3"``, ``"kinova"``, …),
            ``"planar"`` (with ``lengths``), another example-robot-data name, or a URDF path.
        lengths: link lengths in metres, for ``"planar"``.
        task: ``"xy"``, ``"xyz"``, ``"xy+rz"``, ``"full"`` (default: ``"xy"`` for planar arms,
            ``"xyz"`` otherwise).
        ee_frame: the end-effector frame; default: the listed robot's EE, otherwise the one
            leaf link after the last moving joint. A tree that branches into several moving
            branches, or whose last joint carries several leaf links, is refused with their
            names: then name the EE.
        tip_frames: frames whose origins are the tips of links 1..n - 1 (or 1..n, the last then
            being the EE); default: the origins of joints 2..n, then the EE frame.
        package_dirs: where URDF ``package://`` meshes are looked up.
        load_geometry: also load visual and collision geometry (needed by the viewer).
        base_yaw_deg, base_position: where the robot's base stands in the world: turned by this
            many degrees about the world z axis, then moved to this point (metres). The default
            is the URDF's own base frame.

    Returns:
        The robot, its chain of n joints, task of m rows.

    Raises:
        RobotLoadError: unknown name (the message lists the choices), a missing, unreadable or
            invalid URDF, an unsupported joint or a mimic joint on the chain, an ambiguous EE.
        FrameNotFound: an ``ee_frame`` or tip frame the model does not have.
        InputError: an unknown task, bad lengths, base pose or tip frame count.
    """
    if task is not None:
        task_rows(task)
    base = base_pose(base_yaw_deg, base_position)
    return _load(name, lengths, task, ee_frame, tip_frames, package_dirs, load_geometry, base)


def base_pose(yaw_deg: float, position: Sequence[float]) -> pin.SE3:
    """The base placement: a turn of ``yaw_deg`` about the world z axis, then ``position``.

    Raises:
        InputError: a non-finite angle or a position that is not three finite numbers.
    """
    try:
        yaw = float(yaw_deg)
        point = np.asarray(position, dtype=float)
    except (TypeError, ValueError):
        yaw, point = np.nan, np.full(3, np.nan)
    if not np.isfinite(yaw) or point.shape != (3,) or not np.all(np.isfinite(point)):
        raise InputError(
            f"the base pose needs a finite yaw (degrees) and three finite coordinates (metres), "
            f"got yaw {yaw_deg!r} and position {position!r}",
            name="base pose",
        )
    c, s = np.cos(np.deg2rad(yaw)), np.sin(np.deg2rad(yaw))
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return pin.SE3(rotation, point)


def _load(name, lengths, task, ee_frame, tip_frames, package_dirs, load_geometry, base) -> Robot:
    try:
        key = os.fspath(name)
    except TypeError:
        raise InputError(
            f"must be a robot name or a path to a URDF file, got {name!r}", name="name"
        ) from None
    options = (task, tip_frames, load_geometry, base)
    if key == "planar":
        if lengths is None:
            raise InputError(
                "load_robot('planar') needs lengths=[l1, l2, ...] in metres", name="lengths"
            )
        if np.size(lengths) > MAX_JOINTS:
            raise ResourceLimitError("lengths (joint count)", int(np.size(lengths)), MAX_JOINTS)
        xml = planar_urdf(lengths, name="planar")
        source = f"planar{len(lengths)} (generated)"
        tree = validate_urdf(xml, source)
        return _from_text(xml, tree, None, f"planar{len(lengths)}", ee_frame or "ee", *options)
    if lengths is not None:
        raise InputError(f"is only for load_robot('planar'), not for {key!r}", name="lengths")
    if key in ZOO:
        entry = ZOO[key]
        dirs = package_dirs or entry.package_dirs()
        return _from_file(entry.path(), key, ee_frame or entry.ee_frame, dirs, *options)
    path = Path(key).expanduser()
    if path.suffix.lower() == ".urdf" or os.sep in key or path.exists():
        dirs = package_dirs or [os.fspath(path.parent)]
        return _from_file(path, path.stem, ee_frame, dirs, *options)
    if key in example_robot_data_names():
        file, dirs = example_robot_data_file(key)
        return _from_file(file, key, ee_frame, package_dirs or dirs, *options)
    names = [k for k in available_robots() if "<" not in k]
    close = difflib.get_close_matches(key, names, n=1, cutoff=0.6)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    error = RobotLoadError(
        f"unknown robot {key!r}{hint}; choose one of {', '.join(names)}, another "
        "example-robot-data name, or a path to a .urdf file"
    )
    error.source = key
    raise error


def _from_file(path, label, ee_frame, package_dirs, task, tip_frames, load_geometry, base):
    text, tree = read_urdf(path)
    dirs = [os.fspath(d) for d in package_dirs]
    return _from_text(
        text, tree, (Path(path), dirs), label, ee_frame, task, tip_frames, load_geometry, base
    )


def _from_text(text, tree, file, label, ee_frame, task, tip_frames, load_geometry, base) -> Robot:
    """Build the model from the checked ``text``; geometry from ``file`` = (path, package dirs)."""
    try:
        model = pin.buildModelFromXML(text)
    except (RuntimeError, ValueError) as error:
        raise RobotLoadError(
            f"Pinocchio could not read the URDF: {error}", source=tree.source
        ) from None
    geometry = _load_geometry(model, text, file) if load_geometry else None
    return _build(model, tree, geometry, label, ee_frame, task, tip_frames, base)


def _load_geometry(model, text, file):
    """Visual and collision models, or ``None`` when the meshes cannot be found."""
    kinds = (pin.GeometryType.VISUAL, pin.GeometryType.COLLISION)
    try:
        if file is None:
            return tuple(pin.buildGeomFromUrdfString(model, text, kind) for kind in kinds)
        path, dirs = file
        return tuple(
            pin.buildGeomFromUrdf(model, os.fspath(path), kind, package_dirs=dirs) for kind in kinds
        )
    except (RuntimeError, ValueError, OSError):
        return None


def _frame_id(model: pin.Model, frame: str, role: str, source: str) -> int:
    if not isinstance(frame, str) or not model.existFrame(frame):
        names = [f.name for f in model.frames if f.type != pin.FrameType.JOINT][1:]
        raise FrameNotFound(frame, names, source=source, role=role)
    if model.existFrame(frame, pin.FrameType.BODY):  # a link and a fixed joint may share a name
        return model.getFrameId(frame, pin.FrameType.BODY)
    return model.getFrameId(frame)


def _build(full_model, tree: UrdfTree, geometry, label, ee_frame, task, tip_frames, base) -> Robot:
    source = tree.source
    if full_model.njoints > 1 and full_model.joints[1].shortname() in (
        "JointModelFreeFlyer",
        "JointModelPlanar",
        "JointModelSpherical",
    ):
        raise RobotLoadError(
            f"floating bases are not supported (root joint is "
            f"{full_model.joints[1].shortname()}); avoidman needs a fixed-base arm",
            source=source,
        )
    ee = ee_frame or tree.default_ee()
    ee_id = _frame_id(full_model, ee, "end-effector frame", source)
    end_joint = full_model.frames[ee_id].parentJoint
    chain = []
    joint = end_joint
    while joint != 0:
        chain.append(joint)
        joint = int(full_model.parents[joint])
    chain.reverse()
    if not chain:
        raise RobotLoadError(f"the end-effector frame {ee!r} is fixed to the world", source=source)
    if len(chain) > MAX_JOINTS:
        raise RobotLoadError(
            f"the chain to {ee!r} has {len(chain)} joints, beyond the bound of {MAX_JOINTS}",
            source=source,
        )
    for joint in chain:
        try:
            joint_axis(full_model.joints[joint])
        except ValueError as error:
            raise RobotLoadError(
                f"joint {full_model.names[joint]!r}: {error}", source=source
            ) from None
    tree.check_chain([full_model.names[k] for k in chain], ee)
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
    tips = _tips(model, ee, tip_frames, n, source)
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
        source=source,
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


def _tips(model, ee, tip_frames, n, source):
    """(parent joint, offset) of every tip: joint origins 2..n then the EE, unless overridden."""
    ee_frame = model.frames[_frame_id(model, ee, "end-effector frame", source)]
    ee_tip = (int(ee_frame.parentJoint), np.array(ee_frame.placement.translation))
    if tip_frames is None:
        tips = [(k, np.array(model.jointPlacements[k + 1].translation)) for k in range(1, n)]
        return [*tips, ee_tip]
    if isinstance(tip_frames, str) or len(tip_frames) not in (n - 1, n):
        count = "a string" if isinstance(tip_frames, str) else f"{len(tip_frames)} names"
        raise InputError(
            f"must name {n - 1} frames (tips of links 1..{n - 1}) or {n} (the last being the "
            f"EE) of {source}, got {count}",
            name="tip_frames",
        )
    tips = []
    for i, frame_name in enumerate(tip_frames, start=1):
        frame = model.frames[_frame_id(model, frame_name, f"tip frame (link {i})", source)]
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
