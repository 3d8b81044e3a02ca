"""Engine selection: AVOIDMAN_ENGINE, use_engine and their errors."""

import pytest

from avoidman import engine
from avoidman.errors import InputError


def test_auto_takes_numba_when_it_is_installed(monkeypatch):
    monkeypatch.delenv(engine.ENGINE_VARIABLE, raising=False)
    expected = "numba" if engine.numba_available() else "numpy"
    assert engine.active_engine() == expected
    monkeypatch.setenv(engine.ENGINE_VARIABLE, "auto")
    assert engine.active_engine() == expected


def test_environment_variable_forces_the_numpy_engine(monkeypatch):
    monkeypatch.setenv(engine.ENGINE_VARIABLE, "numpy")
    assert engine.active_engine() == "numpy"
    assert not engine.compiled()
    monkeypatch.setenv(engine.ENGINE_VARIABLE, " NumPy ")
    assert engine.active_engine() == "numpy"


def test_unknown_engine_name_is_an_input_error_naming_the_variable(monkeypatch):
    monkeypatch.setenv(engine.ENGINE_VARIABLE, "fortran")
    with pytest.raises(InputError, match="AVOIDMAN_ENGINE='fortran' is not an engine") as error:
        engine.active_engine()
    assert error.value.name == engine.ENGINE_VARIABLE
    with pytest.raises(InputError, match="engine must be one of"):
        with engine.use_engine("fortran"):
            pass


def test_use_engine_overrides_the_variable_and_nests(monkeypatch):
    monkeypatch.setenv(engine.ENGINE_VARIABLE, "numpy")
    if not engine.numba_available():
        pytest.skip("numba is not installed")
    with engine.use_engine("numba") as outer:
        assert outer == "numba" and engine.compiled()
        with engine.use_engine("numpy") as inner:
            assert inner == "numpy" and not engine.compiled()
        assert engine.compiled()
    assert not engine.compiled()


def test_asking_for_numba_without_it_says_how_to_get_it(monkeypatch):
    monkeypatch.setattr(engine.select, "numba_available", lambda: False)
    monkeypatch.setenv(engine.ENGINE_VARIABLE, "numba")
    with pytest.raises(InputError, match="pip install numba"):
        engine.active_engine()
    monkeypatch.setenv(engine.ENGINE_VARIABLE, "auto")
    assert engine.active_engine() == "numpy"


@pytest.mark.parametrize("value", [None, "auto", "numpy", "numba"])
@pytest.mark.parametrize("held", [False, True])
@pytest.mark.parametrize("override", [None, "numpy", "auto"])
def test_compiled_says_what_active_engine_says(monkeypatch, value, held, override):
    """compiled()'s shortcut (no variable, no use_engine block) against the full rule."""
    from contextlib import nullcontext

    from avoidman.engine import select

    if value is None:
        monkeypatch.delenv(engine.ENGINE_VARIABLE, raising=False)
    else:
        monkeypatch.setenv(engine.ENGINE_VARIABLE, value)
    if value == "numba" and not engine.numba_available():
        pytest.skip("numba is not installed")
    select.hold_compiled(held)
    try:
        with engine.use_engine(override) if override else nullcontext():
            assert engine.compiled() == (engine.active_engine() == "numba")
    finally:
        if held:
            select.hold_compiled(False)
