"""Fixtures shared by the test modules: the robots and bundled scenarios most tests use.

Loaded once per session; the tests treat them as read-only (a test that changes a robot loads
its own copy). Hypothesis runs without its per-example deadline: on a shared machine a slow
example is the scheduler's doing, not a failure of the code (no timed assertions in tests).
"""

import pytest
from hypothesis import settings

import avoidman as am

settings.register_profile("avoidman", deadline=None)
settings.load_profile("avoidman")


@pytest.fixture(scope="session")
def pa10():
    """The PA10 (7 joints, xyz task), with its geometry."""
    return am.load_robot("pa10")


@pytest.fixture(scope="session")
def planar4():
    """The bundled planar 4-link arm, links 1.0 m, with its geometry."""
    return am.load_robot("planar4")


@pytest.fixture(scope="session")
def planar5():
    """A planar 5-link arm of unequal links (0.6, 0.9, 0.5, 0.8, 0.7 m)."""
    return am.load_robot("planar", lengths=[0.6, 0.9, 0.5, 0.8, 0.7], load_geometry=False)


@pytest.fixture(scope="session")
def planar_steps():
    """The bundled ``planar_steps`` scenario."""
    return am.load_scenario("planar_steps")


@pytest.fixture(scope="session")
def pa10_corner():
    """The bundled ``pa10_corner`` scenario."""
    return am.load_scenario("pa10_corner")
