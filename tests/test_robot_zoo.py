"""Every robot `avoidman robots` lists is the arm it names: its URDF file, its EE frame, its FK."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import avoidman as am
from avoidman.cli import main
from avoidman.errors import RobotLoadError

#: name -> (the file's path ending, the arm's end-effector frame, its joints on the chain).
EXPECTED = {
    "pa10": ("robots/pa10.urdf", "ee", 7),
    "planar4": ("robots/planar4.urdf", "ee", 4),
    "planar7": ("robots/planar7.urdf", "ee", 7),
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp", 7),
    "ur3": ("ur_description/urdf/ur3_robot.urdf", "tool0", 6),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0", 6),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", "tool0", 6),
    "kinova": ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector", 6),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", "link_eef", 7),
    "z1": ("z1_description/urdf/z1.urdf", "gripperStator", 6),
    "so101": ("so_arm_description/urdf/so101.urdf", "gripper_frame_link", 5),
}

#: Universal Robots' published DH parameters (d1, a2, a3, d4, d5, d6), metres.
UR_DH = {
    "ur3": (0.1519, -0.24365, -0.21325, 0.11235, 0.08535, 0.0819),
    "ur5": (0.089159, -0.425, -0.39225, 0.10915, 0.09465, 0.0823),
    "ur10": (0.1273, -0.612, -0.5723, 0.163941, 0.1157, 0.0922),
}


@pytest.fixture(scope="module", params=sorted(EXPECTED))
def listed(request):
    return request.param, am.load_robot(request.param, load_geometry=False)


def test_every_listed_name_is_checked_here():
    listed = {name for name in am.available_robots() if name not in ("planar", "<path>.urdf")}
    assert listed == set(EXPECTED)


def test_robots_command_lists_every_robot_with_its_ee_frame(capsys):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    for name, (_, ee, _) in EXPECTED.items():
        line = next(row for row in out.splitlines() if row.split()[0] == name)
        assert ee in line


def test_listed_robot_loads_the_file_it_names_with_the_arms_ee_frame(listed):
    name, robot = listed
    ending, ee, n = EXPECTED[name]
    assert Path(robot.source).as_posix().endswith(ending)
    assert Path(robot.source).is_file()
    assert robot.ee_frame == ee
    assert robot.n == n
    assert robot.tip_frames[-1] == ee


def _plain_pinocchio(robot):
    """The URDF file read by Pinocchio alone, and a map from the robot's q to that model's q."""
    model = pin.buildModelFromUrdf(robot.source)
    ids = [model.getJointId(name) for name in robot.joint_names]

    def full_q(q):
        out = pin.neutral(model)
        for k, joint in enumerate(ids):
            start = model.joints[joint].idx_q
            if model.joints[joint].nq == 2:  # continuous: (cos, sin)
                out[start : start + 2] = np.cos(q[k]), np.sin(q[k])
            else:
                out[start] = q[k]
        return out

    kind = pin.FrameType.BODY if model.existFrame(robot.ee_frame, pin.FrameType.BODY) else None
    frame = model.getFrameId(robot.ee_frame, kind) if kind else model.getFrameId(robot.ee_frame)
    return model, ids, frame, full_q


def _plain_fk(model, frame, full_q, q):
    data = model.createData()
    pin.framesForwardKinematics(model, data, full_q(q))
    return data.oMf[frame].translation.copy(), data


def test_listed_robot_kinematics_equal_plain_pinocchio_on_its_file(listed):
    _, robot = listed
    model, ids, frame, full_q = _plain_pinocchio(robot)
    assert [model.names[j] for j in ids] == robot.joint_names
    configurations = robot.random_configurations(8, seed=11)
    batch = robot.tip_positions(configurations)
    for q, tips in zip(configurations, batch, strict=True):
        ee, data = _plain_fk(model, frame, full_q, q)
        np.testing.assert_allclose(robot.ee_position(q), ee, atol=1e-12)
        np.testing.assert_allclose(tips[-1], ee, atol=1e-12)
        origins = np.array([data.oMi[j].translation for j in ids[1:]])
        np.testing.assert_allclose(tips[1:-1], origins, atol=1e-12)  # tips: origins of 2..n


def test_listed_robot_jacobian_equals_differences_of_plain_pinocchio(listed):
    _, robot = listed
    model, _, frame, full_q = _plain_pinocchio(robot)
    rows = robot.task_rows[robot.task_rows < 3]
    step = 1e-6
    for q in robot.random_configurations(3, seed=4):
        columns = []
        for k in range(robot.n):
            dq = np.zeros(robot.n)
            dq[k] = step
            plus = _plain_fk(model, frame, full_q, q + dq)[0]
            minus = _plain_fk(model, frame, full_q, q - dq)[0]
            columns.append((plus - minus)[rows] / (2 * step))
        np.testing.assert_allclose(robot.jacobians(q)[-1], np.column_stack(columns), atol=1e-7)


def _ur_dh_flange(parameters, q):
    """Flange position by the standard DH convention, in the UR controller's base frame."""
    d1, a2, a3, d4, d5, d6 = parameters
    d, a = (d1, 0, 0, d4, d5, d6), (0, a2, a3, 0, 0, 0)
    alpha = (np.pi / 2, 0, 0, np.pi / 2, -np.pi / 2, 0)
    transform = np.eye(4)
    for i in range(6):
        ct, st, ca, sa = np.cos(q[i]), np.sin(q[i]), np.cos(alpha[i]), np.sin(alpha[i])
        transform = transform @ np.array(
            [
                [ct, -st * ca, st * sa, a[i] * ct],
                [st, ct * ca, -ct * sa, a[i] * st],
                [0, sa, ca, d[i]],
                [0, 0, 0, 1],
            ]
        )
    return transform[:3, 3]


@pytest.mark.parametrize("name", sorted(UR_DH))
def test_ur_arms_follow_their_own_published_dh_parameters(name):
    robot = am.load_robot(name, load_geometry=False)
    # The controller's base frame is the URDF's `base`: base_link turned by pi about z.
    turn = np.diag([-1.0, -1.0, 1.0])
    for q in robot.random_configurations(10, seed=7):
        np.testing.assert_allclose(
            robot.ee_position(q), turn @ _ur_dh_flange(UR_DH[name], q), atol=1e-9
        )
    others = [other for other in UR_DH if other != name]
    q = robot.random_configurations(1, seed=8)[0]
    for other in others:  # and not another size's
        assert np.linalg.norm(robot.ee_position(q) - turn @ _ur_dh_flange(UR_DH[other], q)) > 0.05


def test_kinova_ee_is_the_hand_centre_on_the_last_axis_not_a_finger_tip():
    robot = am.load_robot("kinova", load_geometry=False)
    for q in robot.random_configurations(10, seed=3):
        tips, origins, axes, _ = robot.chain.forward(q)
        offset = tips[-1] - origins[-1]
        # Kinova's D6 = 0.16 m: the hand centre lies on joint 6's axis, 0.16 m from the wrist.
        assert np.linalg.norm(offset) == pytest.approx(0.16, abs=1e-9)
        assert np.linalg.norm(np.cross(offset, axes[-1])) < 1e-9
    fingers = am.load_robot("kinova", ee_frame="j2s6s200_link_finger_tip_2", load_geometry=False)
    q = robot.random_configurations(1, seed=0)[0]
    assert np.linalg.norm(fingers.ee_position(q) - robot.ee_position(q)) > 0.03


def test_panda_tcp_follows_frankas_published_dh_parameters():
    robot = am.load_robot("panda", load_geometry=False)
    # Franka's modified DH (a, d, alpha) of joints 1..7, then flange d = 0.107, TCP 0.1034 on.
    a = (0, 0, 0, 0.0825, -0.0825, 0, 0.088)
    d = (0.333, 0, 0.316, 0, 0.384, 0, 0)
    alpha = (0, -np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, np.pi / 2)
    for q in robot.random_configurations(10, seed=5):
        transform = np.eye(4)
        for i in range(7):
            ct, st, ca, sa = np.cos(q[i]), np.sin(q[i]), np.cos(alpha[i]), np.sin(alpha[i])
            transform = transform @ np.array(
                [
                    [ct, -st, 0, a[i]],
                    [st * ca, ct * ca, -sa, -sa * d[i]],
                    [st * sa, ct * sa, ca, ca * d[i]],
                    [0, 0, 0, 1],
                ]
            )
        tcp = transform @ np.array([0, 0, 0.107 + 0.1034, 1.0])
        np.testing.assert_allclose(robot.ee_position(q), tcp[:3], atol=1e-9)


@pytest.mark.parametrize(("name", "jaw"), [("z1", "jointGripper"), ("so101", "gripper")])
def test_gripper_jaws_are_locked_off_the_chain(name, jaw):
    robot = am.load_robot(name, load_geometry=False)
    assert jaw not in robot.joint_names


def test_example_robot_data_names_not_listed_load_their_own_files_or_say_why():
    robot = am.load_robot("ur5_limited", load_geometry=False, ee_frame="tool0")
    assert Path(robot.source).name == "ur5_joint_limited_robot.urdf"
    with pytest.raises(RobotLoadError, match="floating base"):
        am.load_robot("so100", load_geometry=False)
    with pytest.raises(RobotLoadError, match=r"carries 2 end frames \(ee_link, tool0\)"):
        am.load_robot("ur5_limited", load_geometry=False)
