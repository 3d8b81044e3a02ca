"""The shared boundary checks: each accepts exactly its values and names the argument otherwise."""

from __future__ import annotations

import fractions
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from avoidman import _validation as v
from avoidman.errors import AvoidmanError, InputError, ResourceLimitError

finite_floats = st.floats(allow_nan=False, allow_infinity=False, width=64)
shapes = hnp.array_shapes(min_dims=0, max_dims=3, max_side=4)


def raises_naming(name: str, error=InputError):
    """pytest.raises for ``error`` whose message starts with ``name``, also a ValueError."""

    class Check:
        def __enter__(self):
            self.caught = pytest.raises(error)
            self.info = self.caught.__enter__()
            return self.info

        def __exit__(self, *exc):
            handled = self.caught.__exit__(*exc)
            assert isinstance(self.info.value, (ValueError, AvoidmanError))
            assert str(self.info.value).startswith(name), str(self.info.value)
            assert self.info.value.name == name
            return handled

    return Check()


@settings(max_examples=60, deadline=None)
@given(hnp.arrays(np.float64, shapes, elements=finite_floats))
def test_finite_float_arrays_pass_unchanged_and_uncopied(array):
    assert v.as_float_array(array, "x") is array
    assert v.finite_array(array, "x") is array
    assert v.check_finite(array, "x") is array


@settings(max_examples=60, deadline=None)
@given(hnp.arrays(np.int64, shapes, elements=st.integers(-(2**40), 2**40)))
def test_integer_arrays_convert_exactly(array):
    np.testing.assert_array_equal(v.as_float_array(array, "x"), array.astype(float))
    assert v.as_float_array(array.tolist(), "x").shape == array.shape


@settings(max_examples=60, deadline=None)
@given(hnp.arrays(np.complex128, shapes, elements=st.complex_numbers(max_magnitude=1e6)))
def test_complex_input_is_refused_not_cut_to_its_real_part(array):
    for value in (array, array.tolist(), array.astype(np.complex64)):
        with raises_naming("q"):
            v.as_float_array(value, "q")
    with raises_naming("q"):
        v.check_configuration(np.atleast_1d(array)[..., :1], 1)


@settings(max_examples=60, deadline=None)
@given(
    data=st.data(),
    shape=hnp.array_shapes(min_dims=1, max_dims=3, max_side=4),
    bad=st.sampled_from([np.nan, np.inf, -np.inf]),
)
def test_the_first_non_finite_entry_is_named_with_its_index(data, shape, bad):
    array = np.zeros(shape)
    index = tuple(data.draw(st.integers(0, s - 1)) for s in shape)
    array[index] = bad
    with raises_naming("tips") as caught:
        v.finite_array(array, "tips")
    assert f"at index {index}" in str(caught.value)
    assert str(bad) in str(caught.value)


@pytest.mark.parametrize(
    "value",
    ["abc", ["1.5"], [True, False], [[1, 2], [3]], [10**400], {"a": 1}, None, [1, "x"]],
    ids=["string", "numeric strings", "booleans", "ragged", "overflow", "dict", "None", "mixed"],
)
def test_non_numbers_are_refused_naming_the_argument(value):
    with raises_naming("points"):
        v.as_float_array(value, "points")


def test_deep_nesting_is_refused_not_a_recursion_error():
    nested = [1.0]
    for _ in range(5000):
        nested = [nested]
    with raises_naming("lengths"):
        v.as_float_array(nested, "lengths")


@settings(max_examples=80, deadline=None)
@given(shape=hnp.array_shapes(min_dims=0, max_dims=4, max_side=3), data=st.data())
def test_check_shape_agrees_with_a_direct_comparison(shape, data):
    array = np.zeros(shape)
    expected = tuple(
        data.draw(st.one_of(st.none(), st.integers(0, 3)))
        for _ in range(data.draw(st.integers(0, 4)))
    )
    lead = data.draw(st.booleans())
    pattern = (Ellipsis, *expected) if lead else expected
    tail = shape[len(shape) - len(expected) :] if len(expected) <= len(shape) else None
    fits = tail is not None and (lead or len(shape) == len(expected))
    fits = fits and all(e is None or e == s for e, s in zip(expected, tail, strict=True))
    if fits:
        assert v.check_shape(array, pattern, "a") is array
    else:
        with raises_naming("a"):
            v.check_shape(array, pattern, "a")


@pytest.mark.parametrize(
    ("check", "good", "bad"),
    [
        (
            v.check_number,
            [0, -3, 2.5, np.float32(1), np.array(4.0), fractions.Fraction(1, 3)],
            [math.nan, math.inf, "1", True, 1j, [1.0], None, np.array([1.0])],
        ),
        (v.check_positive, [1e-300, 3, np.int64(2)], [0, -1e-300, math.nan, math.inf, False, 2j]),
        (v.check_nonnegative, [0, 0.0, 5], [-1e-300, math.nan, -math.inf, math.inf]),
        (
            v.check_probability,
            [0, 1, 0.5, np.float64(1.0)],
            [-1e-12, 1 + 1e-12, math.nan, math.inf],
        ),
    ],
)
def test_scalar_checks_accept_exactly_their_values(check, good, bad):
    for value in good:
        assert check(value, "kp") == pytest.approx(float(np.asarray(value)))
        assert type(check(value, "kp")) is float
    for value in bad:
        with raises_naming("kp"):
            check(value, "kp")


def test_units_appear_in_the_message():
    with pytest.raises(
        InputError, match=r"^dt must be a finite positive number of seconds, got -1"
    ):
        v.check_positive(-1, "dt", "seconds")


@settings(max_examples=100, deadline=None)
@given(
    value=st.integers(-(10**20), 10**20), minimum=st.integers(-5, 5), limit=st.integers(5, 10**6)
)
def test_counts_between_their_minimum_and_bound_pass(value, minimum, limit):
    if value < minimum:
        with raises_naming("population"):
            v.check_count(value, "population", minimum=minimum, limit=limit)
    elif value > limit:
        with raises_naming("population", ResourceLimitError) as caught:
            v.check_count(value, "population", minimum=minimum, limit=limit)
        assert caught.value.value == value and caught.value.limit == limit
    else:
        assert (
            v.check_count(
                np.int64(value) if abs(value) < 2**62 else value,
                "population",
                minimum=minimum,
                limit=limit,
            )
            == value
        )


@pytest.mark.parametrize("value", [3.0, True, "3", None, 2j, np.float64(2)])
def test_counts_must_be_integers(value):
    with raises_naming("elite"):
        v.check_count(value, "elite")


def test_seeds_are_non_negative_integers_or_none():
    assert v.check_seed(None) is None
    assert v.check_seed(np.uint8(7)) == 7
    for bad in (-1, 1.0, True, "0"):
        with raises_naming("seed"):
            v.check_seed(bad)
    with raises_naming("--seed"):
        v.check_seed(None, "--seed", optional=False)


def test_choices_list_the_options_and_the_nearest():
    assert v.check_choice("blend", ("blend", "uniform"), "crossover") == "blend"
    with raises_naming("crossover") as caught:
        v.check_choice("blnd", ("blend", "uniform"), "crossover")
    assert "'blend', 'uniform'" in str(caught.value) and "did you mean 'blend'" in str(caught.value)
    with raises_naming("crossover"):
        v.check_choice([], ("blend",), "crossover")


@pytest.mark.parametrize(
    ("links", "words"),
    [
        ([0], "between 1 and 4"),
        ([5], "between 1 and 4"),
        ([1.0], "1-based integers"),
        ([True], "1-based integers"),
    ],
)
def test_link_numbers_are_one_based(links, words):
    assert v.check_links([1, 4, np.int32(2)], 4) == [1, 4, 2]
    with raises_naming("link") as caught:
        v.check_links(links, 4)
    assert words in str(caught.value)


def test_configurations_need_the_joint_count_on_the_last_axis():
    assert v.check_configuration(np.zeros((2, 3)), 3).shape == (2, 3)
    for bad in (np.zeros(2), 1.0, np.zeros((3, 2))):
        with raises_naming("q"):
            v.check_configuration(bad, 3)


def test_shown_abbreviates_huge_values():
    assert len(v.shown(list(range(10**5)))) < 100
    nested = [0]
    for _ in range(10**4):
        nested = [nested]
    assert len(v.shown(nested)) < 100
