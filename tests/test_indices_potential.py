"""The potential U and AMSIP ¹S = k_e ¹E + k_u U on a planar arm beside a box-shaped object."""

import itertools

import numpy as np
import pytest

import avoidman as am
from avoidman import indices as ix
from avoidman.scene import Polygon, PotentialShells, Scene

SHELLS = PotentialShells(0.05)  # published values -40000 / -3000 / -25 / -5, Δh = 5 cm


def block(x0, x1, y0, y1):
    return Polygon([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], name="block")


def test_potential_is_zero_far_from_the_object(planar4):
    scene = Scene(block(10.0, 11.0, 10.0, 11.0), SHELLS)
    q = planar4.random_configurations(50, seed=3)
    np.testing.assert_array_equal(ix.potential(planar4, q, scene), 0.0)


def test_potential_decreases_as_the_arm_approaches_and_collides_inside(planar4):
    # straight arm along +x; a block above it at heights h from 0.3 m down to 0.
    q = np.zeros(4)
    values = []
    for gap in (0.30, 0.14, 0.09, 0.04, 0.0):
        scene = Scene(block(1.2, 1.8, gap, gap + 0.5), SHELLS)
        values.append(ix.potential(planar4, q, scene))
    assert values[0] == 0.0
    assert all(later < earlier for earlier, later in itertools.pairwise(values))
    # the last block touches the arm: its points in u_0 make a collision, U ≤ v_0
    scene = Scene(block(1.2, 1.8, -0.1, 0.4), SHELLS)
    assert scene.in_collision(planar4.tip_positions(q))
    assert ix.potential(planar4, q, scene) <= SHELLS.values[0]


def test_amsip_combines_amsi_and_potential(planar4):
    scene = Scene(block(1.0, 1.5, 0.3, 0.8), SHELLS)
    q = planar4.random_configurations(40, seed=8)
    e = ix.amsi(planar4, q, length_unit=0.01)
    u = ix.potential(planar4, q, scene)
    s = ix.amsip(planar4, q, scene, ke=2.0, ku=0.5, length_unit=0.01)
    np.testing.assert_allclose(s, 2.0 * e + 0.5 * u, rtol=1e-12)
    np.testing.assert_allclose(ix.amsip(planar4, q, scene, length_unit=0.01), e + u, rtol=1e-12)
    tips, jacobians = planar4.kinematics(q)
    np.testing.assert_allclose(
        ix.amsip_from_kinematics(tips, jacobians, scene, length_unit=0.01), e + u, rtol=1e-12
    )
    assert np.any(u < 0)  # the test really involves the object


def test_amsip_keeps_the_potential_where_the_target_is_missed(planar4):
    scene = Scene(block(1.0, 1.5, 0.3, 0.8), SHELLS)
    q = planar4.random_configurations(5, seed=1)
    s = ix.amsip(planar4, q, scene, target=[9.0, 9.0])
    np.testing.assert_allclose(s, ix.potential(planar4, q, scene))


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"scene": "box"}, TypeError, "Scene"),
        ({"ke": -1.0}, ValueError, "ke must be a finite non-negative"),
        ({"ku": np.inf}, ValueError, "ku must be a finite non-negative"),
    ],
)
def test_bad_amsip_inputs_give_clear_errors(planar4, kwargs, error, message):
    arguments = {"scene": Scene(block(1.0, 1.5, 0.3, 0.8), SHELLS), **kwargs}
    with pytest.raises(error, match=message):
        ix.amsip(planar4, np.zeros(4), **arguments)


def test_every_colliding_shape_has_negative_amsip_on_planar_steps():
    # Exact collision (whole link segments) implies S < 0, including links that cross the
    # object between their sample points (each counts one v_0).
    scenario = am.load_scenario("planar_steps")
    robot, scene = scenario.robot, scenario.scene
    q = robot.random_configurations(20000, seed=5)
    tips = robot.tip_positions(q)
    collided = scene.in_collision(tips)
    between = collided & np.all(scene.point_distances(tips) > 0.0, axis=(-1, -2))
    assert collided.sum() > 1000 and between.any()
    s = ix.amsip(robot, q, scene, **scenario.index_kwargs)
    assert np.all(s[collided] < 0.0)
