"""Tests of avoidman.scene.motion: poses, twists, rotation maps and the motion types."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from avoidman.errors import InputError
from avoidman.scene.motion import (
    ConstantVelocity,
    FunctionMotion,
    Pose,
    Stationary,
    Waypoints,
    rotation_from_vector,
    rotation_vector,
)

vectors = st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3).map(np.array)


def skew_axial(k):
    return 0.5 * np.array([k[2, 1] - k[1, 2], k[0, 2] - k[2, 0], k[1, 0] - k[0, 1]])


def numeric_twist(motion, t, h=1e-6):
    """(v, ω) by central differences of the poses, independent of the motion's own twist."""
    before, now, after = motion.pose(t - h), motion.pose(t), motion.pose(t + h)
    v = (after.translation - before.translation) / (2 * h)
    w = skew_axial((after.rotation - before.rotation) @ now.rotation.T / (2 * h))
    return v, w


@settings(max_examples=200, deadline=None)
@given(vectors)
def test_rotation_vector_inverts_rodrigues_within_a_half_turn(w):
    theta = np.linalg.norm(w)
    if theta > math.pi - 1e-3:
        w = w * (math.pi - 1e-3) / theta
    r = rotation_from_vector(w)
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    np.testing.assert_allclose(rotation_vector(r), w, atol=1e-7)


@settings(max_examples=100, deadline=None)
@given(vectors)
def test_rodrigues_matches_the_matrix_exponential_series(w):
    k = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    series, term = np.eye(3), np.eye(3)
    for j in range(1, 60):
        term = term @ k / j
        series = series + term
    np.testing.assert_allclose(rotation_from_vector(w), series, atol=1e-10)


def test_rotation_vector_of_a_half_turn_gives_back_the_rotation():
    for axis in (np.array([1.0, 0, 0]), np.array([0, 0.6, 0.8]), np.array([-1.0, 2, 2]) / 3):
        r = rotation_from_vector(math.pi * axis)
        np.testing.assert_allclose(rotation_from_vector(rotation_vector(r)), r, atol=1e-9)


def test_stationary_motion_never_moves():
    motion = Stationary()
    for t in (-5.0, 0.0, 12.3):
        assert motion.pose(t).is_identity
        v, w = motion.twist(t)
        assert not v.any() and not w.any()


@settings(max_examples=50, deadline=None)
@given(vectors, vectors, st.floats(-4.0, 4.0))
def test_constant_velocity_twist_matches_finite_differences_of_its_pose(v, w, t):
    motion = ConstantVelocity(v, w * 0.5)
    v_num, w_num = numeric_twist(motion, t)
    v_own, w_own = motion.twist(t)
    np.testing.assert_allclose(v_own, v_num, atol=1e-6)
    np.testing.assert_allclose(w_own, w_num, atol=1e-6)


def test_constant_velocity_starts_at_the_given_pose_and_turns_about_z_in_closed_form():
    motion = ConstantVelocity([0.2, -0.1], 0.3)
    assert motion.pose(0.0).is_identity
    pose = motion.pose(2.0)
    c, s = math.cos(0.6), math.sin(0.6)
    np.testing.assert_allclose(pose.rotation, [[c, -s, 0], [s, c, 0], [0, 0, 1]], atol=1e-12)
    np.testing.assert_allclose(pose.translation, [0.4, -0.2, 0.0])
    assert motion.planar_problem() is None
    assert ConstantVelocity([0, 0, 1]).planar_problem() is not None
    assert ConstantVelocity([0, 0], [1.0, 0, 0]).planar_problem() is not None


def random_waypoints(seed, k=5):
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(0.2, 2.0, k)) - 1.0
    translations = rng.normal(size=(k, 3))
    rotations = rng.normal(size=(k, 3)) * 0.8
    return Waypoints(times, translations, rotations), times, translations, rotations


@pytest.mark.parametrize("seed", range(5))
def test_waypoints_pass_through_their_poses_and_hold_outside(seed):
    motion, times, translations, rotations = random_waypoints(seed)
    for tau, p, w in zip(times, translations, rotations, strict=True):
        pose = motion.pose(tau)
        np.testing.assert_allclose(pose.translation, p, atol=1e-12)
        np.testing.assert_allclose(pose.rotation, rotation_from_vector(w), atol=1e-9)
    before, after = motion.pose(times[0] - 3.0), motion.pose(times[-1] + 3.0)
    np.testing.assert_allclose(before.translation, translations[0])
    np.testing.assert_allclose(after.rotation, rotation_from_vector(rotations[-1]), atol=1e-9)
    for t in (times[0] - 1.0, times[-1], times[-1] + 1.0):
        v, w = motion.twist(t)
        assert not v.any() and not w.any()


@pytest.mark.parametrize("seed", range(5))
def test_waypoint_twist_matches_finite_differences_inside_segments(seed):
    motion, times, _, _ = random_waypoints(seed)
    rng = np.random.default_rng(100 + seed)
    for j in range(times.size - 1):
        t = times[j] + rng.uniform(0.1, 0.9) * (times[j + 1] - times[j])
        v_num, w_num = numeric_twist(motion, t)
        v, w = motion.twist(t)
        np.testing.assert_allclose(v, v_num, atol=1e-6)
        np.testing.assert_allclose(w, w_num, atol=1e-5)


def test_waypoint_rotation_moves_along_the_geodesic_at_constant_rate():
    motion = Waypoints([0.0, 2.0], [[0, 0, 0], [0, 0, 0]], [0.0, 1.2])  # angles about z
    for t in (0.5, 1.0, 1.5):
        angle = rotation_vector(motion.pose(t).rotation)
        np.testing.assert_allclose(angle, [0, 0, 0.6 * t], atol=1e-12)
    assert motion.planar_problem() is None


def test_function_motion_twist_by_central_differences():
    def pose(t):
        return (0.4 * t, np.array([math.cos(t), math.sin(t)]))  # angle about z, circle

    motion = FunctionMotion(pose)
    v, w = motion.twist(1.0)
    np.testing.assert_allclose(v, [-math.sin(1.0), math.cos(1.0), 0.0], atol=1e-7)
    np.testing.assert_allclose(w, [0, 0, 0.4], atol=1e-7)
    homogeneous = np.eye(4)
    homogeneous[:3, 3] = [1, 2, 3]
    assert isinstance(FunctionMotion(lambda t: homogeneous).pose(0.0), Pose)


@pytest.mark.parametrize(
    ("returned", "fragment"),
    [
        (np.eye(3), "4 x 4"),
        ((np.eye(3) * 2.0, [0, 0, 0]), "not a rotation"),
        ((np.eye(3), [0, 0, 0, 0]), "2 or 3 numbers"),
        ((np.eye(3), [np.nan, 0, 0]), "non-finite"),
        ("pose", "got str"),
        (np.ones((4, 4)), "last row"),
    ],
)
def test_a_callable_returning_a_malformed_pose_is_an_error_naming_the_time(returned, fragment):
    motion = FunctionMotion(lambda t: returned)
    with pytest.raises(InputError, match=r"at t = 2\.5 s") as info:
        motion.pose(2.5)
    assert fragment in str(info.value)


def test_a_failing_callable_is_an_error_naming_the_time():
    def broken(t):
        raise RuntimeError("lost tracking")

    with pytest.raises(InputError, match=r"failed at t = 1 s: RuntimeError: lost tracking"):
        FunctionMotion(broken).pose(1.0)


@pytest.mark.parametrize(
    ("times", "fragment"),
    [
        ([0.0, 1.0, 1.0], "strictly increasing"),
        ([0.0, 2.0, 1.0], "strictly increasing"),
        ([0.0], "2 or more"),
        ([0.0, np.inf], "finite"),
    ],
)
def test_waypoint_times_must_increase_strictly(times, fragment):
    with pytest.raises(InputError, match=fragment):
        Waypoints(times, np.zeros((len(times), 2)))


def test_waypoints_reject_translations_and_rotations_of_the_wrong_shape():
    with pytest.raises(InputError, match="translations"):
        Waypoints([0, 1], [[0, 0]])
    with pytest.raises(InputError, match="rotations"):
        Waypoints([0, 1], [[0, 0], [1, 1]], [[1.0, 0], [0, 1]])
    with pytest.raises(InputError, match="not a rotation"):
        Waypoints([0, 1], [[0, 0], [1, 1]], [np.eye(3), 2 * np.eye(3)])
    with pytest.raises(InputError, match="callable"):
        FunctionMotion(3.0)
