"""Robots on Pinocchio: loading, tip positions and the stack of tip Jacobians."""

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from planar_reference import planar_jacobians, planar_tips

import avoidman as am
from avoidman.errors import FrameNotFound, InputError, ResourceLimitError, RobotLoadError

ROBOTS = ["pa10", "planar4", "planar7", "panda", "ur5"]


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request):
    return am.load_robot(request.param, load_geometry=False)


def central_difference_jacobians(robot, q, step=1e-6):
    """Position rows of every tip Jacobian by central differences of tip_positions."""
    columns = []
    for k in range(robot.n):
        dq = np.zeros(robot.n)
        dq[k] = step
        plus, minus = robot.tip_positions(q + dq), robot.tip_positions(q - dq)
        columns.append((plus - minus)[1:] / (2 * step))  # (n tips, 3)
    return np.stack(columns, axis=-1)  # (n, 3, n)


def test_jacobians_match_finite_differences(robot):
    for q in robot.random_configurations(5, seed=3):
        expected = central_difference_jacobians(robot, q)[:, robot.task_rows[robot.task_rows < 3]]
        got = robot.jacobians(q)[:, robot.task_rows < 3]
        np.testing.assert_allclose(got, expected, atol=1e-7)


def test_jacobians_match_pinocchio_frame_jacobians(robot):
    full = am.load_robot(robot.name, task="full", load_geometry=False)
    data = full.model.createData()
    for q in full.random_configurations(4, seed=5):
        q_pin = full.to_pinocchio(q)
        pin.computeJointJacobians(full.model, data, q_pin)
        pin.updateFramePlacements(full.model, data)
        ours = full.jacobians(q)
        for i in range(1, full.n + 1):
            frame = full.model.getFrameId(f"avoidman_tip_{i}")
            reference = pin.getFrameJacobian(
                full.model, data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            )
            np.testing.assert_allclose(ours[i - 1], reference, atol=1e-12)
            np.testing.assert_allclose(
                full.tip_positions(q)[i], data.oMf[frame].translation, atol=1e-12
            )


def test_columns_beyond_the_link_are_zero(robot):
    jac = robot.jacobians(robot.random_configurations(1, seed=1)[0])
    for i in range(robot.n):
        assert np.all(jac[i][:, i + 1 :] == 0.0)


def test_batch_equals_loop(robot):
    q = robot.random_configurations(6, seed=2)
    batch = robot.jacobians(q)
    tips = robot.tip_positions(q)
    assert batch.shape == (6, robot.n, robot.m, robot.n)
    assert tips.shape == (6, robot.n + 1, 3)
    for b in range(6):
        np.testing.assert_allclose(batch[b], robot.jacobians(q[b]), atol=1e-14)
        np.testing.assert_allclose(tips[b], robot.tip_positions(q[b]), atol=1e-14)


@settings(max_examples=60, deadline=None)
@given(
    lengths=st.lists(st.floats(0.1, 2.0), min_size=2, max_size=9),
    data=st.data(),
)
def test_planar_kinematics_match_closed_form(lengths, data):
    robot = am.load_robot("planar", lengths=lengths, load_geometry=False)
    q = np.array(data.draw(st.lists(st.floats(-np.pi, np.pi), min_size=robot.n, max_size=robot.n)))
    np.testing.assert_allclose(robot.tip_positions(q)[:, :2], planar_tips(lengths, q), atol=1e-12)
    np.testing.assert_allclose(robot.jacobians(q), planar_jacobians(lengths, q), atol=1e-12)
    heading = (
        am.load_robot("planar", lengths=lengths, task="xy+rz", load_geometry=False)
        if len(lengths) > 3
        else None
    )
    if heading is not None:
        np.testing.assert_allclose(
            heading.jacobians(q), planar_jacobians(lengths, q, heading=True), atol=1e-12
        )


def test_pa10_tips_follow_the_reference_frame_placement():
    robot = am.load_robot("pa10", load_geometry=False)
    tips = robot.tip_positions(np.zeros(7))
    np.testing.assert_allclose(tips[:, 2], [0, 0.317, 0.317, 0.767, 0.767, 1.247, 1.317, 1.317])
    for q in robot.random_configurations(10, seed=0):
        tips = robot.tip_positions(q)
        np.testing.assert_allclose(tips[1], [0, 0, 0.317], atol=1e-12)  # on the S1 axis
        np.testing.assert_allclose(tips[2], [0, 0, 0.317], atol=1e-12)  # shoulder point
        assert np.linalg.norm(tips[3] - tips[2]) == pytest.approx(0.45)
        assert np.linalg.norm(tips[5] - tips[4]) == pytest.approx(0.48)
        np.testing.assert_allclose(tips[6], tips[7], atol=1e-12)  # link 6's tip is the flange


def test_defaults_pick_the_chain_to_the_end_effector():
    panda = am.load_robot("panda", load_geometry=False)
    assert panda.n == 7 and panda.ee_frame == "panda_hand_tcp"  # fingers locked
    ur5 = am.load_robot("ur5", load_geometry=False)
    assert ur5.n == 6 and ur5.ee_frame == "tool0" and ur5.task == "xyz"
    assert am.load_robot("planar7", load_geometry=False).task == "xy"
    assert am.load_robot("pa10", load_geometry=False).task == "xyz"


def test_custom_tip_and_ee_frames():
    robot = am.load_robot("pa10", ee_frame="link_W1", load_geometry=False)
    assert robot.n == 6
    tips = am.load_robot(
        "pa10",
        tip_frames=["link_S2", "link_S3", "link_E1", "link_E2", "link_W1", "link_W2"],
        load_geometry=False,
    )
    np.testing.assert_allclose(
        tips.tip_positions(np.zeros(7)),
        am.load_robot("pa10", load_geometry=False).tip_positions(np.zeros(7)),
        atol=1e-12,
    )


def test_planar_lengths_are_recognised():
    np.testing.assert_allclose(
        am.load_robot("planar7", load_geometry=False).planar_lengths, [0.2] * 7
    )
    assert am.load_robot("pa10", load_geometry=False).planar_lengths is None


def test_pinocchio_configuration_round_trip():
    robot = am.load_robot("planar4", load_geometry=False)
    q = robot.random_configurations(3, seed=9)
    assert robot.to_pinocchio(q).shape == (3, 8)  # continuous joints: cos, sin
    np.testing.assert_allclose(robot.from_pinocchio(robot.to_pinocchio(q)), q, atol=1e-12)


def test_limits_come_from_the_urdf():
    robot = am.load_robot("pa10", load_geometry=False)
    np.testing.assert_allclose(np.rad2deg(robot.upper), [177, 94, 174, 137, 255, 165, 255])
    np.testing.assert_allclose(np.rad2deg(robot.velocity_limit), [57, 57, 114, 114, 360, 360, 360])
    assert np.all(np.isinf(am.load_robot("planar4", load_geometry=False).upper))


@pytest.mark.parametrize(
    ("call", "error", "words"),
    [
        (
            lambda: am.load_robot("nonexistent_arm"),
            RobotLoadError,
            ["unknown robot", "pa10", "ur3"],
        ),
        (lambda: am.load_robot("/tmp/does/not/exist.urdf"), RobotLoadError, ["not found"]),
        (
            lambda: am.load_robot("pa10", ee_frame="tool99"),
            FrameNotFound,
            ["unknown end-effector frame", "tool99", "link_W2"],
        ),
        (lambda: am.load_robot("pa10", task="xyzw"), InputError, ["unknown task", "xy+rz"]),
        (lambda: am.load_robot("planar"), InputError, ["lengths"]),
        (lambda: am.load_robot("planar", lengths=[1, -1, 1]), ValueError, ["-1"]),
        (lambda: am.load_robot("planar", lengths=[1] * 1000), ResourceLimitError, ["1000", "200"]),
        (
            lambda: am.load_robot("planar", lengths=[1e300, 1, 1]),
            InputError,
            ["link length 1", "1e+300"],
        ),
        (lambda: am.load_robot("planar", lengths=[[1, 1]]), InputError, ["lengths", "shape"]),
        (lambda: am.load_robot(3.5), InputError, ["robot name", "3.5"]),
        (
            lambda: am.analyze(am.load_robot("planar", lengths=[1, 1], task="xy+rz"), [0, 1]),
            ValueError,
            ["redundant"],
        ),
        (lambda: am.load_robot("pa10", tip_frames=["link_S2"]), InputError, ["tip_frames"]),
        (lambda: am.load_robot("pa10", tip_frames="link_S2"), InputError, ["tip_frames", "string"]),
        (
            lambda: am.load_robot("pa10", tip_frames=["nope"] * 6),
            FrameNotFound,
            ["unknown tip frame (link 1)", "nope"],
        ),
        (lambda: am.load_robot("pa10", base_position=[0, 0]), InputError, ["base pose"]),
    ],
)
def test_bad_robot_requests_get_clear_errors(call, error, words):
    with pytest.raises(error) as caught:
        call()
    for word in words:
        assert word in str(caught.value)


def test_malformed_urdf_gets_a_clear_error(tmp_path):
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'></robot")
    with pytest.raises(RobotLoadError, match="not a well-formed XML document"):
        am.load_robot(broken)


def test_floating_base_is_refused(tmp_path):
    urdf = tmp_path / "floating.urdf"
    urdf.write_text(
        "<robot name='f'><link name='a'/><link name='b'/>"
        "<joint name='j' type='floating'><parent link='a'/><child link='b'/></joint></robot>"
    )
    with pytest.raises(RobotLoadError, match="not supported"):
        am.load_robot(urdf, ee_frame="b")


@pytest.mark.parametrize(
    ("q", "words"),
    [
        ([0.0, 1.0], ["shape (4,)", "(2,)"]),
        ([0.0, np.nan, 0.0, 0.0], ["finite", "nan"]),
        ("abc", ["numbers"]),
        (np.array([0.0, 1j, 0.0, 0.0]), ["real", "complex"]),
        ([0.0, 0.0, 0.0, 1 + 0j], ["real", "complex"]),
    ],
)
def test_bad_configurations_get_clear_errors(q, words):
    robot = am.load_robot("planar4", load_geometry=False)
    with pytest.raises(ValueError) as caught:
        robot.jacobians(q)
    for word in words:
        assert word in str(caught.value)


def test_bundled_urdfs_are_found_where_the_package_is_installed():
    import importlib.metadata
    from pathlib import Path

    from avoidman.kinematics import robots_directory

    folder = robots_directory()
    for name in ("pa10.urdf", "planar4.urdf", "planar7.urdf"):
        assert (folder / name).is_file()
    package = Path(am.__file__).resolve().parent
    if not (package.parent / "robots").is_dir():  # a wheel install, not the source tree
        files = {str(f) for f in importlib.metadata.files("avoidman")}
        assert "avoidman/data/robots/pa10.urdf" in files
        assert folder == package / "data" / "robots"


def test_ee_kinematics_equal_the_last_tip_and_jacobian(robot):
    for q in robot.random_configurations(3, seed=8):
        tips, jacobians = robot.kinematics(q)
        position, jacobian = robot.ee_kinematics(q)
        np.testing.assert_allclose(position, tips[-1], atol=1e-14)
        np.testing.assert_allclose(jacobian, jacobians[-1], atol=1e-14)
