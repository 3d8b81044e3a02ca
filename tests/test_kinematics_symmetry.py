"""Configurations of one shape (avoidman.kinematics.symmetry)."""

import numpy as np

import avoidman as am
from avoidman.kinematics.symmetry import shape_symmetries


def test_the_pa10_has_shoulder_elbow_and_wrist_flips_and_a_free_last_joint(pa10):
    symmetries = shape_symmetries(pa10)
    assert symmetries.flips == (0, 2, 4)  # S1-S2-S3, S3-E1-E2, E2-W1-W2
    assert symmetries.free == (6,)  # W2: the EE lies on its axis


def test_a_planar_arm_has_no_copies():
    symmetries = shape_symmetries(am.load_robot("planar4"))
    assert symmetries.flips == () and symmetries.free == ()


def test_the_nearest_copy_is_the_same_shape_and_no_farther(pa10):
    symmetries = shape_symmetries(pa10)
    shapes = pa10.random_configurations(200, seed=1)
    references = pa10.random_configurations(200, seed=2)
    for shape, q in zip(shapes, references, strict=True):
        copy = symmetries.nearest(shape, q)
        np.testing.assert_allclose(pa10.tip_positions(copy), pa10.tip_positions(shape), atol=1e-12)
        assert np.all(copy >= pa10.lower) and np.all(copy <= pa10.upper)
        own = shape.copy()
        own[6] = q[6]
        assert np.linalg.norm(copy - q) <= np.linalg.norm(own - q) + 1e-12


def test_a_flipped_copy_maps_back_to_the_configuration_itself(pa10):
    symmetries = shape_symmetries(pa10)
    q = np.deg2rad([10.0, 40.0, -20.0, 60.0, 30.0, -45.0, 15.0])
    flipped = q + np.deg2rad([180.0, 0.0, 180.0, 0.0, 180.0, 0.0, 180.0])
    flipped[[1, 5]] *= -1.0  # shoulder flip and wrist flip together
    flipped = (flipped + np.pi) % (2 * np.pi) - np.pi
    np.testing.assert_allclose(pa10.tip_positions(flipped), pa10.tip_positions(q), atol=1e-12)
    assert np.linalg.norm(flipped - q) > 3.0
    np.testing.assert_allclose(symmetries.nearest(flipped, q), q, atol=1e-12)


def test_several_shapes_at_once_are_each_mapped_alone(pa10):
    symmetries = shape_symmetries(pa10)
    shapes = pa10.random_configurations(5, seed=3)
    q = pa10.random_configurations(1, seed=4)[0]
    together = symmetries.nearest(shapes, q)
    alone = np.array([symmetries.nearest(shape, q) for shape in shapes])
    np.testing.assert_array_equal(together, alone)


def test_a_joint_with_more_than_a_turn_of_range_takes_the_turn_nearest_q():
    robot = am.load_robot("pa10")
    symmetries = shape_symmetries(robot)
    q = np.deg2rad([10.0, 40.0, -20.0, 60.0, 200.0, -45.0, 15.0])  # E2 at 200° (limit ±255°)
    shape = q.copy()
    shape[4] -= 2 * np.pi  # the same E2 at -160°
    np.testing.assert_allclose(symmetries.nearest(shape, q), q, atol=1e-12)
