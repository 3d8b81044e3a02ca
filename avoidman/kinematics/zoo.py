"""The robots avoidman loads by name: each the URDF file of the arm it names, with its EE frame."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from ..errors import RobotLoadError


@dataclass(frozen=True)
class ZooRobot:
    """A robot known by name.

    Attributes:
        name: what :func:`avoidman.load_robot` accepts.
        file: the URDF, relative to the bundled ``robots/`` folder (``package == "avoidman"``)
            or to example-robot-data's ``robots/`` folder (``package == "example-robot-data"``).
        ee_frame: the arm's end-effector frame in that file.
        description: one line for ``avoidman robots``.
        package: where ``file`` lives.
    """

    name: str
    file: str
    ee_frame: str
    description: str
    package: str = "example-robot-data"

    def __repr__(self) -> str:
        return f"ZooRobot(name={self.name!r}, file={self.file!r}, ee_frame={self.ee_frame!r})"

    def path(self) -> Path:
        """The URDF file on this machine.

        Raises:
            RobotLoadError: the package's folder of robots is not installed.
        """
        if self.package == "avoidman":
            return robots_directory() / self.file
        return example_robot_data_directory() / self.file

    def package_dirs(self) -> list[str]:
        """Where the file's ``package://`` meshes are looked up."""
        if self.package == "avoidman":
            return [os.fspath(robots_directory())]
        return [os.fspath(example_robot_data_directory().parent.parent)]


#: Every robot :func:`avoidman.load_robot` accepts by name and ``avoidman robots`` lists.
#: Grippers' joints are off the chain to the end-effector and locked at their neutral value.
ZOO: dict[str, ZooRobot] = {
    robot.name: robot
    for robot in (
        ZooRobot("pa10", "pa10.urdf", "ee", "Mitsubishi PA10-7C, 7 joints (bundled)", "avoidman"),
        ZooRobot(
            "planar4", "planar4.urdf", "ee", "planar 4-link arm, links 1.0 m (bundled)", "avoidman"
        ),
        ZooRobot(
            "planar7", "planar7.urdf", "ee", "planar 7-link arm, links 0.2 m (bundled)", "avoidman"
        ),
        ZooRobot(
            "panda",
            "panda_description/urdf/panda.urdf",
            "panda_hand_tcp",
            "Franka Emika Panda, 7 joints (fingers locked)",
        ),
        ZooRobot(
            "ur3", "ur_description/urdf/ur3_robot.urdf", "tool0", "Universal Robots UR3, 6 joints"
        ),
        ZooRobot(
            "ur5", "ur_description/urdf/ur5_robot.urdf", "tool0", "Universal Robots UR5, 6 joints"
        ),
        ZooRobot(
            "ur10",
            "ur_description/urdf/ur10_robot.urdf",
            "tool0",
            "Universal Robots UR10, 6 joints",
        ),
        ZooRobot(
            "kinova",
            "kinova_description/robots/kinova.urdf",
            "j2s6s200_end_effector",
            "Kinova Jaco 2 (j2s6s200), 6 joints",
        ),
        ZooRobot(
            "xarm7", "xarm_description/urdf/xarm7.urdf", "link_eef", "UFactory xArm7, 7 joints"
        ),
        ZooRobot(
            "z1",
            "z1_description/urdf/z1.urdf",
            "gripperStator",
            "Unitree Z1, 6 joints (EE on the gripper's fixed half, jaw locked)",
        ),
        ZooRobot(
            "so101",
            "so_arm_description/urdf/so101.urdf",
            "gripper_frame_link",
            "SO-101, 5 joints (jaw locked)",
        ),
    )
}


def robots_directory() -> Path:
    """Folder of the bundled URDFs: inside the installed wheel, or ``robots/`` of a source tree.

    Raises:
        RobotLoadError: neither exists (a broken installation).
    """
    installed = Path(__file__).resolve().parent.parent / "data" / "robots"
    if installed.is_dir():
        return installed
    source_tree = Path(__file__).resolve().parents[2] / "robots"
    if source_tree.is_dir():
        return source_tree
    raise RobotLoadError(
        f"bundled robots not found in {installed} or {source_tree}; reinstall avoidman"
    )


def example_robot_data_directory() -> Path:
    """example-robot-data's folder of robot descriptions (``.../example-robot-data/robots``).

    Raises:
        RobotLoadError: example-robot-data is not installed or has no robots folder.
    """
    try:
        from example_robot_data.utils import getModelPath

        return Path(getModelPath("ur_description")).resolve()
    except (ImportError, OSError) as error:
        raise RobotLoadError(f"example-robot-data is not usable: {error}") from None


def example_robot_data_names() -> list[str]:
    """Names in example-robot-data's own table (robots not in :data:`ZOO` load by these too)."""
    try:
        import example_robot_data
    except ImportError:
        return []
    return sorted(example_robot_data.ROBOTS)


def example_robot_data_file(name: str) -> tuple[Path, list[str]]:
    """The URDF file example-robot-data's loader for ``name`` reads, and its package folders.

    Only for names not in :data:`ZOO` (whose table entries say which file is which arm).

    Raises:
        RobotLoadError: the loader has no URDF (an SDF model), adds a floating base, or its
            file is missing.
    """
    import example_robot_data

    loader = example_robot_data.ROBOTS[name]
    if not loader.urdf_filename:
        raise RobotLoadError(
            "example-robot-data describes this robot with an SDF file; avoidman reads URDF",
            source=name,
        )
    if loader.free_flyer:
        raise RobotLoadError(
            "example-robot-data loads this robot on a floating base; avoidman needs a fixed-base "
            "arm (load its URDF by path if its base is fixed)",
            source=name,
        )
    folder = example_robot_data_directory()
    path = folder / loader.path / loader.urdf_subpath / loader.urdf_filename
    return path, [os.fspath(folder.parent.parent)]
