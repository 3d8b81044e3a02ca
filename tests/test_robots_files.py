"""Tests of the bundled robot URDFs and of the planar URDF generator, checked with Pinocchio."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from avoidman.kinematics.planar_urdf import planar_urdf, write_planar_urdf

ROBOTS = pathlib.Path(__file__).resolve().parents[1] / "robots"

BUNDLED_PLANAR = {"planar4": [1.0] * 4, "planar7": [0.2] * 7}

PA10_JOINTS = ["S1", "S2", "S3", "E1", "E2", "W1", "W2"]
PA10_POSITION_LIMIT_DEG = {
    "S1": 177.0,
    "S2": 94.0,
    "S3": 174.0,
    "E1": 137.0,
    "E2": 255.0,
    "W1": 165.0,
    "W2": 255.0,
}
PA10_VELOCITY_LIMIT_DEG = {
    "S1": 57.0,
    "S2": 57.0,
    "S3": 114.0,
    "E1": 114.0,
    "E2": 360.0,
    "W1": 360.0,
    "W2": 360.0,
}
SHOULDER = np.array([0.0, 0.0, 0.317])


def _planar_q(theta: np.ndarray) -> np.ndarray:
    """Pinocchio configuration of continuous joints: (cos θ_k, sin θ_k) per joint."""
    return np.column_stack([np.cos(theta), np.sin(theta)]).ravel()


def _planar_fk(lengths: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Closed-form tip positions of a planar arm, (n, 2): partial sums of l_k (cos, sin)(Σ q)."""
    phi = np.cumsum(theta)
    return np.cumsum(np.column_stack([lengths * np.cos(phi), lengths * np.sin(phi)]), axis=0)


def _frame_positions(model: pin.Model, q: np.ndarray, names: list[str]) -> np.ndarray:
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    return np.array([data.oMf[model.getFrameId(name)].translation for name in names])


def _joint_positions(model: pin.Model, q: np.ndarray) -> dict[str, np.ndarray]:
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    return {model.names[j]: data.oMi[j].translation.copy() for j in range(1, model.njoints)}


def _random_pa10_q(model: pin.Model, rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(model.lowerPositionLimit, model.upperPositionLimit)


@pytest.fixture(scope="module")
def pa10_model() -> pin.Model:
    return pin.buildModelFromUrdf(str(ROBOTS / "pa10.urdf"))


# --- bundled planar files -------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(BUNDLED_PLANAR))
def test_bundled_planar_urdf_matches_generator(name: str) -> None:
    expected = planar_urdf(BUNDLED_PLANAR[name], name=name).encode("utf-8")
    assert (ROBOTS / f"{name}.urdf").read_bytes() == expected


@pytest.mark.parametrize("name", sorted(BUNDLED_PLANAR))
def test_bundled_planar_urdf_loads_with_expected_joints(name: str) -> None:
    n = len(BUNDLED_PLANAR[name])
    model = pin.buildModelFromUrdf(str(ROBOTS / f"{name}.urdf"))
    assert model.name == name
    assert list(model.names)[1:] == [f"joint_{k}" for k in range(1, n + 1)]
    assert model.nv == n
    assert model.nq == 2 * n
    np.testing.assert_allclose(model.velocityLimit, np.full(n, 1.5708), atol=1e-12)
    np.testing.assert_allclose(model.effortLimit, np.full(n, 100.0), atol=1e-12)
    for frame in [*(f"tip_{k}" for k in range(1, n + 1)), "ee"]:
        assert model.existFrame(frame), frame


@pytest.mark.parametrize("name", sorted(BUNDLED_PLANAR))
def test_bundled_planar_ee_matches_closed_form(name: str) -> None:
    lengths = np.array(BUNDLED_PLANAR[name])
    model = pin.buildModelFromUrdf(str(ROBOTS / f"{name}.urdf"))
    rng = np.random.default_rng(0)
    for _ in range(10):
        theta = rng.uniform(-np.pi, np.pi, size=lengths.size)
        ee = _frame_positions(model, _planar_q(theta), ["ee"])[0]
        np.testing.assert_allclose(ee[:2], _planar_fk(lengths, theta)[-1], atol=1e-12)
        assert ee[2] == pytest.approx(0.0, abs=1e-12)


# --- PA10 -----------------------------------------------------------------------------------


def test_pa10_loads_with_seven_revolute_joints(pa10_model: pin.Model) -> None:
    assert list(pa10_model.names)[1:] == PA10_JOINTS
    assert pa10_model.nq == 7
    assert pa10_model.nv == 7
    assert pa10_model.existFrame("ee")
    for k in range(1, pa10_model.njoints):
        assert pa10_model.joints[k].shortname().startswith("JointModelR"), pa10_model.names[k]


def test_pa10_limits_match_reference_table(pa10_model: pin.Model) -> None:
    upper = np.radians([PA10_POSITION_LIMIT_DEG[j] for j in PA10_JOINTS])
    velocity = np.radians([PA10_VELOCITY_LIMIT_DEG[j] for j in PA10_JOINTS])
    np.testing.assert_allclose(pa10_model.upperPositionLimit, upper, rtol=0, atol=1e-9)
    np.testing.assert_allclose(pa10_model.lowerPositionLimit, -upper, rtol=0, atol=1e-9)
    np.testing.assert_allclose(pa10_model.velocityLimit, velocity, rtol=0, atol=1e-9)
    assert np.all(pa10_model.effortLimit > 0)


def test_pa10_points_straight_up_at_zero(pa10_model: pin.Model) -> None:
    ee = _frame_positions(pa10_model, np.zeros(7), ["ee"])[0]
    np.testing.assert_allclose(ee, [0.0, 0.0, 1.317], atol=1e-12)
    joints = _joint_positions(pa10_model, np.zeros(7))
    np.testing.assert_allclose(joints["E1"], [0.0, 0.0, 0.767], atol=1e-12)
    np.testing.assert_allclose(joints["W1"], [0.0, 0.0, 1.247], atol=1e-12)


def test_pa10_shoulder_joints_sit_at_shoulder_point(pa10_model: pin.Model) -> None:
    rng = np.random.default_rng(1)
    for _ in range(20):
        joints = _joint_positions(pa10_model, _random_pa10_q(pa10_model, rng))
        np.testing.assert_allclose(joints["S1"], np.zeros(3), atol=1e-12)
        np.testing.assert_allclose(joints["S2"], SHOULDER, atol=1e-12)
        np.testing.assert_allclose(joints["S3"], SHOULDER, atol=1e-12)


def test_pa10_segment_lengths_are_invariant(pa10_model: pin.Model) -> None:
    rng = np.random.default_rng(2)
    for _ in range(20):
        q = _random_pa10_q(pa10_model, rng)
        joints = _joint_positions(pa10_model, q)
        ee = _frame_positions(pa10_model, q, ["ee"])[0]
        np.testing.assert_allclose(joints["E2"], joints["E1"], atol=1e-12)
        np.testing.assert_allclose(joints["W2"], ee, atol=1e-12)
        assert np.linalg.norm(joints["E1"] - joints["S2"]) == pytest.approx(0.45, abs=1e-12)
        assert np.linalg.norm(joints["W1"] - joints["E1"]) == pytest.approx(0.48, abs=1e-12)
        assert np.linalg.norm(ee - joints["W1"]) == pytest.approx(0.07, abs=1e-12)


# --- planar generator -----------------------------------------------------------------------

_lengths = st.lists(
    st.floats(min_value=0.01, max_value=10.0, allow_nan=False, allow_infinity=False),
    min_size=2,
    max_size=9,
)


@settings(max_examples=40, deadline=None)
@given(lengths=_lengths, data=st.data())
def test_planar_generator_fk_matches_closed_form(lengths: list[float], data: st.DataObject) -> None:
    n = len(lengths)
    theta = np.array(
        data.draw(
            st.lists(
                st.floats(min_value=-math.pi, max_value=math.pi, allow_nan=False),
                min_size=n,
                max_size=n,
            )
        )
    )
    model = pin.buildModelFromXML(planar_urdf(lengths, name="hyp"))
    assert model.nv == n
    assert model.nq == 2 * n
    names = [f"tip_{k}" for k in range(1, n + 1)] + ["ee"]
    positions = _frame_positions(model, _planar_q(theta), names)
    expected = _planar_fk(np.array(lengths), theta)
    scale = sum(lengths)
    np.testing.assert_allclose(positions[:n, :2], expected, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(positions[n, :2], expected[-1], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(positions[:, 2], 0.0, atol=1e-12 * scale)
    joints = _joint_positions(model, _planar_q(theta))
    np.testing.assert_allclose(joints["joint_1"], np.zeros(3), atol=1e-15)
    assert model.jointPlacements[1].isIdentity()
    for k in range(2, n + 1):
        np.testing.assert_allclose(joints[f"joint_{k}"], positions[k - 2], atol=1e-12 * scale)


@settings(max_examples=10, deadline=None)
@given(lengths=_lengths)
def test_planar_generator_is_deterministic(lengths: list[float]) -> None:
    assert planar_urdf(lengths) == planar_urdf(list(lengths))
    assert planar_urdf(lengths) == planar_urdf(np.array(lengths))


def test_planar_generator_options_are_written() -> None:
    model = pin.buildModelFromXML(planar_urdf([0.5, 0.3, 0.2], name="arm3", velocity_limit=2.5))
    assert model.name == "arm3"
    np.testing.assert_allclose(model.velocityLimit, [2.5, 2.5, 2.5])
    assert 'radius="0.07"' in planar_urdf([0.5, 0.3], radius=0.07)
    assert 'radius="0.015"' in planar_urdf([0.5, 0.3])  # default 0.03 · max(lengths)


def test_write_planar_urdf_writes_generator_output(tmp_path: pathlib.Path) -> None:
    path = write_planar_urdf([1.0, 2.0], tmp_path / "sub" / "arm.urdf", name="arm2")
    assert path == tmp_path / "sub" / "arm.urdf"
    assert path.read_bytes() == planar_urdf([1.0, 2.0], name="arm2").encode("utf-8")


@pytest.mark.parametrize(
    "lengths",
    [
        [],
        [1.0],
        [1.0, -0.5],
        [1.0, 0.0],
        [1.0, float("nan")],
        [float("inf"), 1.0],
        [[1.0, 1.0], [1.0, 1.0]],
        ["a", 1.0],
        1.0,
    ],
    ids=["empty", "single", "negative", "zero", "nan", "inf", "2d", "string", "scalar"],
)
def test_planar_generator_rejects_bad_lengths(lengths: object) -> None:
    with pytest.raises(ValueError, match="length"):
        planar_urdf(lengths)  # type: ignore[arg-type]


def test_planar_generator_error_names_bad_value() -> None:
    with pytest.raises(ValueError, match=r"link length 2 .*-0\.5"):
        planar_urdf([1.0, -0.5, 1.0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"radius": 0.0}, "radius"),
        ({"radius": float("nan")}, "radius"),
        ({"velocity_limit": -1.0}, "velocity_limit"),
        ({"name": ""}, "name"),
    ],
)
def test_planar_generator_rejects_bad_options(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        planar_urdf([1.0, 1.0], **kwargs)
