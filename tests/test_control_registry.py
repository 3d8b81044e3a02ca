"""The controller registry: one table of names for the CLI, the scripts and the studies."""

import inspect

import pytest

from avoidman.control import (
    Controller,
    MultiplePreview,
    NoPreview,
    PathPlanning,
    SinglePreview,
    controller_class,
    controller_names,
    controller_parameters,
    make_controller,
    register_controller,
)
from avoidman.errors import InputError


def test_the_bundled_controllers_are_registered_under_their_names():
    names = controller_names()
    for cls in (NoPreview, SinglePreview, MultiplePreview, PathPlanning):
        assert cls.name in names
        assert controller_class(cls.name) is cls


def test_every_registered_controller_is_a_controller_built_by_defaults():
    for name in controller_names():
        controller = make_controller(name)
        assert isinstance(controller, Controller) and controller.name == name


def test_defaults_come_from_the_constructor_signature():
    parameters = controller_parameters("single")
    signature = inspect.signature(SinglePreview.__init__)
    assert parameters["horizon"] == signature.parameters["horizon"].default == 10.0
    assert make_controller("single").step_ahead == 10.0


def test_hints_set_only_the_parameters_their_class_maps():
    hints = {"single_horizon": 7.0, "multiple_horizon": 2.0, "weights": [1, 1], "kv": 0.3}
    single = make_controller("single", hints)
    multiple = make_controller("multiple", hints)
    assert single.step_ahead == 7.0 and single.kv == 0.3
    assert multiple.step_ahead == 2.0 and multiple.weights.tolist() == [0.5, 0.5]
    assert make_controller("none", hints).gradient_gain == 0.0
    # an explicit parameter wins over a hint
    assert make_controller("single", hints, horizon=3.0).step_ahead == 3.0


def test_unknown_names_and_parameters_are_clear_errors():
    with pytest.raises(InputError, match=r"unknown controller 'nope'.*multiple"):
        make_controller("nope")
    with pytest.raises(InputError, match=r"'planning' takes no parameter 'wrong'.*sample_period"):
        make_controller("planning", wrong=1)


def test_a_name_cannot_be_taken_twice():
    class Other(NoPreview):
        name = "none"

    with pytest.raises(ValueError, match="taken"):
        register_controller(Other)
