"""Tests of avoidman.scene.scene: the potential U of an arm shape and its collisions."""

import math

import numpy as np
import pytest

from avoidman.scene import (
    Box,
    Collision,
    Polygon,
    PotentialShells,
    Scene,
    Sphere,
    points_along_links,
)

V0, V1, V2, V3 = -40000.0, -3000.0, -25.0, -5.0


def planar_chain_tips(q, lengths, base=(0.0, 0.0)):
    """Tips (..., n + 1, 3) of a planar chain: base, then the tip of each link, in z = 0."""
    q = np.asarray(q, float)
    angles = np.cumsum(q, axis=-1)
    steps = np.stack([np.cos(angles), np.sin(angles)], axis=-1) * np.asarray(lengths)[:, None]
    xy = np.concatenate([np.zeros((*q.shape[:-1], 1, 2)), np.cumsum(steps, axis=-2)], axis=-2)
    xy = xy + np.asarray(base)
    return np.concatenate([xy, np.zeros((*xy.shape[:-1], 1))], axis=-1)


def square(cx, cy, half, name="object"):
    return Polygon(
        [
            [cx - half, cy - half],
            [cx + half, cy - half],
            [cx + half, cy + half],
            [cx - half, cy + half],
        ],
        name=name,
    )


def naive_potential(objects, shells, tips, per_link):
    """U by brute force: every point, every object, no culling; plus v_0 for every link whose
    exact segment distance is <= 0 with no sample point inside."""
    pts = points_along_links(tips, per_link)
    d = np.min([o.signed_distance(pts) for o in objects], axis=0)
    entered = Scene(objects, shells, per_link).link_distances(tips).distance <= 0.0
    between = entered & ~np.any(d <= 0.0, axis=-1)
    return shells.value(d).sum(axis=(-1, -2)) + shells.collision_value * between.sum(axis=-1)


def test_potential_is_zero_far_from_the_object():
    scene = Scene(square(10.0, 10.0, 0.5), PotentialShells(0.1))
    tips = planar_chain_tips(np.random.default_rng(0).uniform(-3, 3, (50, 2)), [1.0, 1.0])
    np.testing.assert_array_equal(scene.potential(tips), np.zeros(50))
    assert not scene.in_collision(tips).any()


def test_potential_decreases_monotonically_as_a_two_link_chain_approaches():
    # A square to the right of a bent 2-link chain; the chain slides towards it along +x.
    scene = Scene(square(4.0, 0.3, 1.0), PotentialShells(0.1))
    tips = planar_chain_tips([0.2, -0.4], [1.0, 1.0])
    offsets = np.linspace(0.0, 1.6, 161)
    moved = tips[None] + np.stack([offsets, 0 * offsets, 0 * offsets], axis=1)[:, None, :]
    u = scene.potential(moved)
    assert u[0] == 0.0
    assert np.all(np.diff(u) <= 0.0)
    assert len(np.unique(u)) > 5  # it passes through several shells
    assert u[-1] <= V0
    np.testing.assert_array_equal(scene.in_collision(moved), u <= V0)


def test_potential_matches_the_unculled_brute_force_sum():
    rng = np.random.default_rng(1)
    objects = [
        Polygon([[0.5, 1.2], [1.2, 1.2], [1.2, 1.6], [0.9, 1.9], [0.6, 1.9], [0.5, 1.6]]),
        square(-1.0, 0.5, 0.2, name="post"),
    ]
    shells = PotentialShells(0.1)
    scene = Scene(objects, shells, points_per_link=7)
    tips = planar_chain_tips(rng.uniform(0, 2 * np.pi, (3, 400, 4)), [0.6, 0.6, 0.6, 0.6])
    u = scene.potential(tips)
    assert u.shape == (3, 400)
    assert (u < 0).mean() > 0.2 and (u == 0).any()
    np.testing.assert_array_equal(u, naive_potential(objects, shells, tips, 7))


def test_potential_matches_brute_force_for_three_dimensional_objects():
    rng = np.random.default_rng(2)
    objects = [Box([0.8, 0.2, 0.3], [0.4, 0.6, 0.5]), Sphere([-0.5, 0.5, 0.4], 0.3)]
    shells = PotentialShells(0.05)
    scene = Scene(objects, shells)
    tips = np.cumsum(rng.normal(scale=0.35, size=(500, 5, 3)), axis=1)
    u = scene.potential(tips)
    assert (u < 0).any()
    np.testing.assert_array_equal(u, naive_potential(objects, shells, tips, 10))
    assert not scene.planar


def test_point_at_exactly_the_outer_radius_counts_in_the_last_shell():
    # Binary-exact numbers: thickness 0.25, outer radius 0.75, the tip 0.75 left of x = 1.
    scene = Scene(square(1.5, 0.0, 0.5), PotentialShells(0.25), points_per_link=2)
    tips = np.array([[[-1.0, 0.0, 0.0], [0.25, 0.0, 0.0]], [[-1.0, 0.0, 0.0], [0.2, 0.0, 0.0]]])
    np.testing.assert_array_equal(scene.potential(tips), [V3, 0.0])


def test_chain_through_the_object_is_a_collision_named_by_link_and_deepest_point():
    # Straight chain along x: link 2 runs from (1, 0) to (2, 0) through the square
    # [1.4, 1.6] x [-0.1, 0.1]; its deepest point is the centre, 0.1 from every side.
    box = square(1.5, 0.0, 0.1, name="pillar")
    scene = Scene(box, PotentialShells(0.05))
    tips = planar_chain_tips([0.0, 0.0], [1.0, 1.0])
    assert scene.in_collision(tips)
    assert scene.potential(tips) <= V0
    (hit,) = scene.collisions(tips)
    assert isinstance(hit, Collision)
    assert (hit.link, hit.object_name) == (2, "pillar")
    assert hit.fraction == pytest.approx(0.5)
    np.testing.assert_allclose(hit.position, [1.5, 0.0, 0.0], atol=1e-15)
    assert hit.depth == pytest.approx(0.1)


def test_a_joint_inside_the_object_is_reported_for_both_links():
    scene = Scene(square(1.0, 0.0, 0.05, name="peg"))
    tips = planar_chain_tips([0.0, math.pi / 2], [1.0, 1.0])
    hits = scene.collisions(tips)
    assert [(c.link, c.fraction) for c in hits] == [(1, 1.0), (2, 0.0)]
    assert all(c.depth == pytest.approx(0.05) for c in hits)


def test_a_link_between_its_sample_points_collides_and_counts_one_v0():
    # A 2 cm post crossed by link 1 between two of its ten sample points (1/9 m apart).
    post = Polygon([[0.15, -0.5], [0.17, -0.5], [0.17, 0.5], [0.15, 0.5]], name="post")
    scene = Scene(post, PotentialShells(0.005, (V0,)))  # no shells: U is the collision term
    tips = planar_chain_tips([0.0, 0.0], [1.0, 1.0])
    assert np.all(scene.point_distances(tips) > 0.0)
    assert scene.in_collision(tips)
    assert scene.potential(tips) == V0
    (hit,) = scene.collisions(tips)
    assert hit.link == 1 and hit.depth == pytest.approx(0.01)
    assert scene.link_distances(tips).distance[0] == pytest.approx(-0.01)


def test_collision_free_shape_has_no_records():
    scene = Scene(square(3.0, 3.0, 0.2))
    tips = planar_chain_tips([0.3, 0.3], [1.0, 1.0])
    assert scene.collisions(tips) == []
    assert not scene.in_collision(tips)


def test_three_dimensional_collision_names_the_object():
    scene = Scene(
        [Sphere([0.0, 0.0, 5.0], 0.1), Box([0.0, 0.0, 1.0], [0.2, 0.2, 0.2], name="crate")]
    )
    tips = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.9], [0.0, 0.0, 1.8]])
    hits = scene.collisions(tips)
    assert {c.object_name for c in hits} == {"crate"}
    assert {c.link for c in hits} == {1, 2}


def test_in_collision_is_batched():
    scene = Scene(square(1.5, 0.0, 0.1))
    q = np.array([[[0.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [0.0, 0.0]]])
    np.testing.assert_array_equal(
        scene.in_collision(planar_chain_tips(q, [1.0, 1.0])), [[True, False], [False, True]]
    )


def test_signed_distance_is_the_minimum_over_objects():
    a, b = square(0.0, 0.0, 0.5), square(3.0, 0.0, 0.5)
    scene = Scene([a, b])
    pts = np.random.default_rng(3).uniform(-1.0, 4.0, (100, 3))
    np.testing.assert_array_equal(
        scene.signed_distance(pts), np.minimum(a.signed_distance(pts), b.signed_distance(pts))
    )


def test_planar_only_when_every_object_is_a_polygon():
    assert Scene(square(0, 0, 1)).planar
    assert not Scene([square(0, 0, 1), Sphere([0, 0, 0], 1.0)]).planar


def test_default_shells_and_points_per_link():
    scene = Scene(square(0, 0, 1))
    assert scene.points_per_link == 10
    np.testing.assert_array_equal(scene.shells.values, [V0, V1, V2, V3])
    assert scene.points(np.zeros((4, 3))).shape == (3, 10, 3)


@pytest.mark.parametrize(
    ("objects", "error", "match"),
    [
        ([], ValueError, "at least one"),
        ([square(0, 0, 1), "box"], TypeError, r"objects\[1\] must be a Polygon"),
        (42, TypeError, "objects must be a working object"),
    ],
)
def test_bad_objects_are_rejected(objects, error, match):
    with pytest.raises(error, match=match):
        Scene(objects)


def test_bad_shells_and_points_per_link_are_rejected():
    with pytest.raises(TypeError, match="shells must be a PotentialShells"):
        Scene(square(0, 0, 1), shells=0.1)
    with pytest.raises(ValueError, match="points_per_link must be an integer >= 2"):
        Scene(square(0, 0, 1), points_per_link=1)


def test_bad_tips_are_rejected():
    planar = Scene(square(0, 0, 1))
    spatial = Scene(Sphere([0, 0, 0], 1.0))
    with pytest.raises(ValueError, match="tips must have shape"):
        planar.potential(np.zeros((5, 4)))
    with pytest.raises(ValueError, match="n >= 1 links"):
        planar.potential(np.zeros((7, 1, 3)))
    with pytest.raises(ValueError, match="finite"):
        planar.potential(np.full((2, 3, 3), np.nan))
    with pytest.raises(ValueError, match=r"tips must have shape \(\.\.\., 3\)"):
        spatial.in_collision(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="one configuration"):
        planar.collisions(np.zeros((2, 3, 3)))


def test_reprs_describe_the_scene():
    scene = Scene(square(0, 0, 1, name="table"))
    text = repr(scene)
    assert text.startswith("Scene(") and "'table'" in text and "planar=True" in text
    hit = Collision(link=2, fraction=0.25, position=(1.0, 0.0, 0.0), object_name="t", depth=0.1)
    assert repr(hit) == (
        "Collision(link=2, fraction=0.25, position=(1, 0, 0), object_name='t', depth=0.1)"
    )
    assert repr(scene.link_distances(np.zeros((3, 3)))).startswith("ClosestPoints(shape=(2,)")


def test_potential_matches_brute_force_on_grid_aligned_chains():
    # Coordinates on a 0.125 grid: many links parallel to an axis and many points exactly on
    # shell boundaries, where culling by bounding boxes is most delicate.
    rng = np.random.default_rng(4)
    objects = [square(0.5, 0.5, 0.25), Polygon([[1.0, -1.0], [2.0, -1.0], [1.5, 0.0]])]
    shells = PotentialShells(0.125)
    tips = rng.integers(-12, 20, size=(12000, 4, 3)) * 0.125  # more than one block of links
    tips[..., 2] = 0.0
    scene = Scene(objects, shells, points_per_link=5)
    u = scene.potential(tips)
    assert (u < 0).mean() > 0.3
    np.testing.assert_array_equal(u, naive_potential(objects, shells, tips, 5))
    collided = scene.in_collision(tips)
    np.testing.assert_array_equal(collided, (scene.link_distances(tips).distance <= 0).any(-1))
    sampled = np.min([o.signed_distance(points_along_links(tips, 5)) for o in objects], 0)
    assert np.all(collided[np.any(sampled <= 0, axis=(-1, -2))])


def test_link_distances_never_exceed_dense_sampling_and_agree_with_in_collision():
    rng = np.random.default_rng(6)
    objects = [Box([0.8, 0.2, 0.3], [0.4, 0.6, 0.5]), Sphere([-0.5, 0.5, 0.4], 0.3)]
    scene = Scene(objects)
    tips = np.cumsum(rng.normal(scale=0.35, size=(300, 5, 3)), axis=1)
    result = scene.link_distances(tips)
    assert result.distance.shape == (300, 4) and result.normal.shape == (300, 4, 3)
    sampled = scene.signed_distance(points_along_links(tips, 1000)).min(axis=-1)
    assert np.all(result.distance <= sampled + 1e-12)
    assert (result.distance < 0).any() and (result.distance > 0).any()
    np.testing.assert_array_equal(scene.in_collision(tips), (result.distance <= 0).any(-1))
    # the nearest object is named, and each object's own distance is no nearer
    for k, obj in enumerate(objects):
        own = Scene(obj).link_distances(tips).distance
        assert np.all(own >= result.distance)
        nearest = result.object_index == k
        np.testing.assert_array_equal(own[nearest], result.distance[nearest])


def test_point_distance_is_the_signed_distance_with_its_gradient():
    scene = Scene([square(0.0, 0.0, 0.5), square(1.5, 0.2, 0.3)])
    points = np.random.default_rng(7).uniform(-1.0, 2.5, (400, 3))
    points[:, 2] = 0.0
    result = scene.point_distance(points)
    np.testing.assert_allclose(result.distance, scene.signed_distance(points), atol=1e-14)
    h = 1e-7
    rate = (scene.signed_distance(points + h * result.normal) - result.distance) / h
    np.testing.assert_allclose(rate, 1.0, atol=1e-6)
    np.testing.assert_array_equal(result.normal[:, 2], 0.0)


def test_capsule_radius_shifts_the_distance():
    scene = Scene(Sphere([0.0, 0.0, 0.0], 0.2))
    a, b = np.array([[-1.0, 0.5, 0.0]]), np.array([[1.0, 0.5, 0.0]])
    assert scene.segment_distance(a, b).distance[0] == pytest.approx(0.3)
    assert scene.segment_distance(a, b, radius=0.05).distance[0] == pytest.approx(0.25)
    tips = np.array([[0.0, 1.0, 0.0], [0.0, 0.5, 0.0], [1.0, 0.5, 0.0]])
    per_link = scene.link_distances(tips, radius=[0.1, 0.2]).distance
    np.testing.assert_allclose(per_link, [0.2, 0.1])


def test_an_empty_world_is_infinitely_far():
    from avoidman.scene.closest import empty_closest

    far = empty_closest(3, 2)
    assert np.all(np.isinf(far.distance)) and np.all(far.object_index == -1)


def test_bad_segments_and_radii_are_rejected():
    scene = Scene(Sphere([0, 0, 0], 1.0))
    with pytest.raises(ValueError, match="same shape"):
        scene.segment_distance(np.zeros((2, 3)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="radius must be >= 0"):
        scene.segment_distance(np.zeros(3), np.ones(3), radius=-0.1)
    with pytest.raises(ValueError, match="radius must broadcast"):
        scene.link_distances(np.zeros((4, 3)), radius=[0.1, 0.2])
    with pytest.raises(ValueError, match="finite"):
        scene.point_distance(np.array([np.nan, 0.0, 0.0]))


def test_per_object_link_distances_keep_the_objects_apart():
    objects = [square(0.0, 1.5, 0.3, name="a"), square(1.5, 0.0, 0.2, name="b")]
    scene = Scene(objects)
    tips = planar_chain_tips(np.random.default_rng(8).uniform(-3, 3, (50, 3)), [0.8] * 3)
    each = scene.link_distances(tips, per_object=True)
    merged = scene.link_distances(tips)
    assert each.distance.shape == (50, 3, 2) and each.normal.shape == (50, 3, 2, 3)
    np.testing.assert_array_equal(each.distance.min(axis=-1), merged.distance)
    for k, obj in enumerate(objects):
        np.testing.assert_array_equal(
            each.distance[..., k], Scene(obj).link_distances(tips).distance
        )
        np.testing.assert_array_equal(each.object_index[..., k], k)


def test_with_shells_keeps_the_objects_and_scores_with_the_new_shells():
    rng = np.random.default_rng(5)
    objects = [square(1.0, 0.8, 0.3), square(-0.9, 0.4, 0.2, name="post")]
    scene = Scene(objects, PotentialShells(0.1), points_per_link=6)
    wide = scene.with_shells(scene.shells.widened(0.04))
    assert wide.objects is scene.objects and wide.points_per_link == 6 and wide.planar
    assert wide.shells.margin == 0.04 and scene.shells.margin == 0.0
    tips = planar_chain_tips(rng.uniform(0, 2 * np.pi, (600, 3)), [0.6, 0.6, 0.6])
    u, u_wide = scene.potential(tips), wide.potential(tips)
    np.testing.assert_array_equal(u_wide, naive_potential(objects, wide.shells, tips, 6))
    assert np.all(u_wide <= u) and np.any(u_wide < u)  # the wider first shell takes more points
    np.testing.assert_array_equal(wide.in_collision(tips), scene.in_collision(tips))
    with pytest.raises(TypeError, match="PotentialShells"):
        scene.with_shells(0.1)
