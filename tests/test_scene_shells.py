"""Tests of avoidman.scene.shells: the layer values a(s) of the potential."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from avoidman.scene import PotentialShells

PUBLISHED = (-40000.0, -3000.0, -25.0, -5.0)


def test_values_per_layer_at_exact_boundaries():
    dh = 0.05
    shells = PotentialShells(dh)
    v0, v1, v2, v3 = PUBLISHED
    d = [-1.0, -1e-12, 0.0, 1 * dh, 2 * dh, 3 * dh]
    np.testing.assert_array_equal(shells.value(d), [v0, v0, v0, v1, v2, v3])
    # Just past each boundary the next layer starts (layers are closed at their outer side).
    after = [math.nextafter(b, math.inf) for b in (0.0, 1 * dh, 2 * dh, 3 * dh)]
    np.testing.assert_array_equal(shells.value(after), [v1, v2, v3, 0.0])


def test_zero_beyond_the_outer_radius():
    shells = PotentialShells(0.1, values=(-100.0, -10.0, -1.0))
    assert shells.outer_radius == pytest.approx(0.2)
    assert shells.n_shells == 2
    np.testing.assert_array_equal(shells.value([0.2000001, 0.5, 10.0, np.inf]), 0.0)


def test_outer_radius_is_shell_count_times_thickness():
    assert PotentialShells(0.03).outer_radius == 3 * 0.03
    assert PotentialShells(2.0, values=(-1.0,)).outer_radius == 0.0


def test_value_keeps_the_shape_of_its_input():
    shells = PotentialShells(0.1)
    d = np.linspace(-0.2, 0.5, 24).reshape(2, 3, 4)
    a = shells.value(d)
    assert a.shape == (2, 3, 4)
    np.testing.assert_array_equal(a.reshape(-1), shells.value(d.reshape(-1)))
    assert float(shells.value(0.15)) == -25.0


def test_layer_indices_match_the_definition():
    shells = PotentialShells(0.1)
    d = np.array([-0.3, 0.0, 0.05, 0.1, 0.15, 0.25, 0.31])
    expected = [0 if x <= 0 else min(math.ceil(x / 0.1), 4) for x in d]
    np.testing.assert_array_equal(shells.layer(d), expected)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=2, max_size=30),
    st.floats(0.001, 0.5),
)
def test_value_never_rises_as_the_distance_shrinks(distances, thickness):
    shells = PotentialShells(thickness)
    d = np.sort(distances)
    a = shells.value(d)
    assert np.all(np.diff(a) >= 0.0)
    assert np.all(a <= 0.0)
    assert set(a.tolist()) <= {*PUBLISHED, 0.0}


@pytest.mark.parametrize(
    ("values", "match"),
    [
        ((-40000.0, -3000.0, -3000.0, -5.0), "strictly increasing"),
        ((-5.0, -25.0), "strictly increasing"),
        ((-10.0, -5.0, 0.0), "negative"),
        ((-10.0, 5.0), "negative"),
        ((-10.0, np.nan), "finite"),
        ((), "at least one"),
        ([[-2.0, -1.0]], "at least one"),
        ("abc", "real numbers"),
    ],
)
def test_bad_values_are_rejected(values, match):
    with pytest.raises(ValueError, match=match):
        PotentialShells(0.1, values=values)


@pytest.mark.parametrize("thickness", [0.0, -0.1, np.nan, np.inf, "5cm", True])
def test_bad_thickness_is_rejected(thickness):
    with pytest.raises(ValueError, match="thickness"):
        PotentialShells(thickness)


def test_nan_distance_is_rejected():
    with pytest.raises(ValueError, match="NaN"):
        PotentialShells(0.1).value([0.0, np.nan])


def test_repr_shows_thickness_and_values():
    text = repr(PotentialShells(0.05))
    assert "thickness=0.05" in text and "-40000" in text and "outer_radius=0.15" in text


def test_a_margin_widens_the_first_shell_and_moves_the_others_out():
    dh, margin = 0.1, 0.03
    shells = PotentialShells(dh, margin=margin)
    v0, v1, v2, v3 = PUBLISHED
    np.testing.assert_allclose(shells.boundaries, [0.0, 0.13, 0.23, 0.33])
    assert shells.outer_radius == pytest.approx(0.33) and shells.margin == margin
    # inside the object: still a collision; the growth belongs to u_1, not to u_0
    d = np.array([-0.1, 0.0, 1e-9, 0.1, 0.13, 0.15, 0.23, 0.3, 0.33, 0.331])
    np.testing.assert_array_equal(shells.value(d), [v0, v0, v1, v1, v1, v2, v2, v3, v3, 0.0])
    # beyond the first shell it is the published layers at d − δ
    far = np.linspace(0.131, 0.5, 97)
    np.testing.assert_array_equal(shells.value(far), PotentialShells(dh).value(far - margin))
    np.testing.assert_array_equal(shells.layer(d), [0, 0, 1, 1, 1, 2, 2, 3, 3, 4])


def test_widened_keeps_the_layers_and_a_zero_margin_is_the_published_layers():
    shells = PotentialShells(0.05, values=(-9.0, -4.0, -1.0))
    wide = shells.widened(0.02)
    np.testing.assert_array_equal(wide.values, shells.values)
    assert wide.thickness == shells.thickness and wide.margin == 0.02
    np.testing.assert_array_equal(shells.widened(0.0).boundaries, shells.boundaries)
    assert "margin=0.02" in repr(wide) and "margin" not in repr(shells)
    assert PotentialShells(2.0, values=(-1.0,), margin=0.5).outer_radius == 0.0  # no shell


@pytest.mark.parametrize("margin", [-0.01, np.nan, np.inf, "1cm"])
def test_bad_margin_is_rejected(margin):
    with pytest.raises(ValueError, match="margin"):
        PotentialShells(0.1, margin=margin)
