"""What a study family is: seeded random instances of one kind, and one run of a controller on one.

A *family* draws instance ``i`` of seed ``s`` from ``numpy.random.default_rng([s, i])`` alone, so
an instance depends neither on how many are drawn nor on which machine draws it. A drawn
instance is either an :class:`Instance` (its drawn parameters as a flat dict of numbers, and
everything :func:`avoidman.sim.loop.simulate` needs: robot, path, scene, start shape, rate,
duration, camera) or a :class:`Skip` with the reason the instance cannot be run fairly (the
family's skip rules, e.g. a path out of reach). :func:`run` runs one controller on one instance
and returns the run's summary: the numbers a study table and a sweep row are made of.

A family implements three hooks: :meth:`Family.parameters` (the draws), :meth:`Family.build`
(the deterministic, cheap construction of robot, path and scene from them) and
:meth:`Family.check` (the skip rules and the start shape, which may be costly). An instance
travels between processes as (family, options, seed, index, start shape) and is rebuilt on
arrival, so no Pinocchio model is ever pickled.
"""

from __future__ import annotations

import abc
import dataclasses
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from .._validation import check_seed, shown
from ..errors import AvoidmanError, InputError

if TYPE_CHECKING:  # pragma: no cover
    from ..kinematics import Robot

#: A run succeeds when no link segment ever meets an object and the EE stays this close (m).
SUCCESS_TRACKING_M = 1e-3


@dataclass(frozen=True, eq=False)
class Instance:
    """One drawn instance of a family, ready to run.

    Attributes:
        family: the family's registered name. options: the family's options (numbers).
        seed, index: where it comes from (``default_rng([seed, index])``).
        params: the drawn parameters, a flat dict of numbers (the family documents their units).
        robot, path, scene, duration: as in a loaded :class:`avoidman.scenario.Scenario`.
        rate: the control rate (Hz). kp: K_p (1/s) of the loop's EE tracking law.
        index_kwargs: keyword arguments of the AMSIP index (e.g. ``length_unit``).
        hints: the controllers' hints (a scenario's ``[controller]`` table).
        fov: the camera's field of view (:class:`avoidman.sim.fov.FieldOfView`) or ``None``.
        q0: the start shape every controller starts from (``None`` before :meth:`Family.check`).
        run_seed: the seed of a run's random choices (GA) when the caller gives none.
        success_tracking_m: the EE tracking bound of a successful run (m).
        stop_on_collision: a run ends at its first collision (its outcome is decided there).
    """

    family: str
    seed: int
    index: int
    params: dict[str, float]
    robot: Robot
    path: object
    scene: object
    duration: float
    rate: float
    run_seed: int
    index_kwargs: dict = field(default_factory=dict)
    hints: dict = field(default_factory=dict)
    fov: object = None
    kp: float = 10.0
    q0: np.ndarray | None = None
    options: dict = field(default_factory=dict)
    success_tracking_m: float = SUCCESS_TRACKING_M
    stop_on_collision: bool = False

    @property
    def name(self) -> str:
        return f"{self.family}_{self.seed}_{self.index}"

    def with_start(self, q0) -> Instance:
        """The same instance with the start shape ``q0``."""
        return dataclasses.replace(self, q0=None if q0 is None else np.asarray(q0, dtype=float))

    def __reduce__(self):
        q0 = None if self.q0 is None else self.q0.tolist()
        return (_rebuild, (self.family, dict(self.options), self.seed, self.index, q0))

    def __repr__(self) -> str:
        shown_params = ", ".join(f"{k}={v:.4g}" for k, v in self.params.items())
        return f"Instance({self.name}: {shown_params}, duration={self.duration:.1f} s)"


@dataclass(frozen=True)
class Skip:
    """A drawn instance the family's rules leave out, and why.

    Attributes:
        family, options, seed, index, params: as in :class:`Instance`. reason: one line.
    """

    family: str
    seed: int
    index: int
    params: dict[str, float]
    reason: str
    options: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        return f"{self.family}_{self.seed}_{self.index}"


class Family(abc.ABC):
    """A family of seeded random instances (see the module docstring).

    Subclasses set :attr:`name` (the registry's key), :attr:`OPTIONS` (the options a spec or a
    caller may set, with their defaults: numbers, so that a sweep can vary them, or strings
    where the default is one) and implement
    :meth:`parameters`, :meth:`build` and :meth:`check`.
    """

    name: ClassVar[str] = ""
    #: option name -> default value (numbers, or strings); the constructor accepts these only
    OPTIONS: ClassVar[dict[str, float | str]] = {}

    def __init__(self, **options) -> None:
        unknown = [key for key in options if key not in self.OPTIONS]
        if unknown:
            raise InputError(
                f"family {self.name!r} has no option {unknown[0]!r}; it has "
                f"{', '.join(self.OPTIONS) or 'none'}",
                name=unknown[0],
            )
        values = {**self.OPTIONS, **options}
        for key, value in values.items():
            if isinstance(self.OPTIONS[key], str):  # a name: a scenario, a file
                if not isinstance(value, str):
                    raise InputError(f"must be a string, got {shown(value)}", name=key)
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise InputError(f"must be a number, got {shown(value)}", name=key)
            if not math.isfinite(value):
                raise InputError(f"must be finite, got {value!r}", name=key)
        self.options = values

    @abc.abstractmethod
    def parameters(self, rng: np.random.Generator) -> dict[str, float]:
        """The instance's drawn parameters (a flat dict of numbers) from its generator."""

    @abc.abstractmethod
    def build(self, seed: int, index: int, params: dict[str, float]) -> Instance:
        """The instance of these parameters, without its start shape (cheap, deterministic)."""

    @abc.abstractmethod
    def check(self, instance: Instance) -> tuple[np.ndarray | None, str]:
        """The family's skip rules: ``(q0, "ok")`` for a kept instance, ``(None, reason)``."""

    def instance(self, seed: int, index: int) -> Instance:
        """Instance ``index`` of seed ``seed`` without its checks (``q0`` is ``None``)."""
        seed = check_seed(seed, "seed", optional=False)
        index = check_seed(index, "index", optional=False)
        return self.build(seed, index, self.parameters(np.random.default_rng([seed, index])))

    def draw(self, seed: int, index: int) -> Instance | Skip:
        """Instance ``index`` of seed ``seed`` with its start shape, or the :class:`Skip`."""
        instance = self.instance(seed, index)
        q0, reason = self.check(instance)
        if q0 is None:
            return Skip(self.name, seed, index, dict(instance.params), reason, dict(self.options))
        return instance.with_start(q0)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(f'{k}={v}' for k, v in self.options.items())})"


def _rebuild(family: str, options: dict, seed: int, index: int, q0) -> Instance:
    """Unpickle an :class:`Instance`: build it again from its family."""
    from . import make_family

    return make_family(family, **options).instance(seed, index).with_start(q0)


def controller_arguments(controller: str) -> tuple[str, ...]:
    """The parameter names controller ``controller`` accepts, through its constructors' chain.

    A constructor's ``**options`` passed up to its parent adds the parent's parameters; a
    preview controller's ``**ga_options`` (forwarded to :class:`avoidman.optimize.OneStepGA`)
    adds the GA's keyword-only settings it does not fix itself.

    Raises:
        InputError: unknown controller.
    """
    import inspect

    from ..control import controller_class
    from ..control.base import Controller
    from ..optimize import OneStepGA

    names: dict[str, None] = {}
    for klass in controller_class(controller).__mro__:
        if not (isinstance(klass, type) and issubclass(klass, Controller)):
            continue
        if "__init__" not in vars(klass):
            continue
        parameters = list(inspect.signature(klass.__init__).parameters.values())[1:]
        names.update(
            (p.name, None) for p in parameters if p.kind not in (p.VAR_KEYWORD, p.VAR_POSITIONAL)
        )
        forwarded = [p.name for p in parameters if p.kind is p.VAR_KEYWORD]
        if not forwarded:
            break
        if forwarded == ["ga_options"]:
            ga = inspect.signature(OneStepGA.__init__).parameters.values()
            names.update(
                (p.name, None) for p in ga if p.kind is p.KEYWORD_ONLY and p.name != "initial_q"
            )
            break
    return tuple(names)


def make_controller(controller: str, hints: Mapping | None = None, params: Mapping | None = None):
    """Controller ``controller`` with the hints and ``params``, every parameter checked first.

    Raises:
        InputError: unknown controller, a parameter it does not take (the message lists the
            ones it takes), or one its constructor refuses.
    """
    from ..control import make_controller as make

    params = dict(params or {})
    accepted = controller_arguments(controller)
    for key in params:
        if key not in accepted:
            raise InputError(
                f"controller {controller!r} takes no parameter {key!r}; it takes "
                f"{', '.join(accepted) or 'none'}",
                name=key,
            )
    try:
        return make(controller, hints, **params)
    except TypeError as error:  # e.g. a parameter the class sets itself (single's weights)
        refusal = str(error)
    # which parameter, tried alone (outside the handler: CPython 3.11 reports a repeated keyword
    # there as a KeyError)
    where = next((k for k in params if _refused(make, controller, hints, k, params[k])), None)
    raise InputError(f"controller {controller!r} refuses it: {refusal}", name=where or "controller")


def _refused(make, controller: str, hints, key: str, value) -> bool:
    """Whether the constructor refuses ``key`` alone with a TypeError (found by trying it, not
    by reading the message)."""
    try:
        make(controller, hints, **{key: value})
    except TypeError:
        return True
    except AvoidmanError:
        return False
    return False


def run(
    instance: Instance,
    controller: str,
    params: Mapping | None = None,
    seed: int | None = None,
) -> dict:
    """Run controller ``controller`` (a registered name) with ``params`` on ``instance``.

    The controller is made by :func:`avoidman.control.make_controller` from the instance's
    hints and ``params`` (explicit parameters win), started from ``instance.q0`` and seeded with
    ``seed`` (default ``instance.run_seed``). A run *succeeds* when no link segment ever meets
    an object and the EE stays within ``instance.success_tracking_m`` of the path.

    Returns:
        The log's summary (:meth:`avoidman.sim.log.SimulationLog.summary`, without the names)
        plus ``success``, ``first_collision_object`` (the object's name, or ``None``),
        ``median_non_ee_clearance_m`` (the median over the run's periods of
        the smallest distance of a link not ending at the EE to an object, docs/theory.md §10),
        ``mean_period_s`` (the loop's wall time per control period) and ``run_wall_s``.

    Raises:
        InputError: unknown controller or parameter, or a bad seed.
    """
    from ..sim.loop import simulate

    seed = instance.run_seed if seed is None else check_seed(seed, "seed", optional=False)
    made = make_controller(controller, instance.hints, params)
    started = time.perf_counter()
    log = simulate(
        instance.robot,
        instance.path,
        made,
        scene=instance.scene,
        duration=instance.duration,
        dt=1.0 / instance.rate,
        q0=instance.q0,
        kp=instance.kp,
        index_kwargs=instance.index_kwargs,
        seed=seed,
        progress=False,
        scenario_name=instance.name,
        fov=instance.fov,
        stop_on_collision=instance.stop_on_collision,
    )
    summary = {k: v for k, v in log.summary().items() if k not in ("controller", "scenario")}
    non_ee = np.asarray(log.clearance_non_ee, dtype=float)
    median = float(np.median(non_ee)) if non_ee.size else math.inf
    summary["median_non_ee_clearance_m"] = median if math.isfinite(median) else None
    summary["first_collision_object"] = log.collisions[0].object_name if log.collisions else None
    summary["mean_period_s"] = log.wall_time_s / max(log.steps, 1)
    summary["success"] = bool(
        not summary["collided"] and summary["max_tracking_error_m"] <= instance.success_tracking_m
    )
    summary["run_wall_s"] = time.perf_counter() - started
    return summary
