"""Controllers by name: the one table the command line, the scripts and the studies read."""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Mapping

from ..errors import InputError
from .base import Controller

#: Modules that define and register controllers, imported on the first lookup.
CONTROLLER_MODULES = (
    "preview",
    "planning",
    "stoppage",
    "closest_point",
    "qp_damper",
    "preview_qp",
)

_REGISTRY: dict[str, type[Controller]] = {}
_loaded = False


def register_controller(cls: type[Controller]) -> type[Controller]:
    """Register a controller class under ``cls.name`` (usable as a class decorator).

    Raises:
        InputError: another class is registered under that name.
    """
    name = cls.name
    known = _REGISTRY.get(name)
    if known is not None and known is not cls:
        raise InputError(f"controller name {name!r} is taken by {known.__qualname__}", name="name")
    _REGISTRY[name] = cls
    return cls


def _load() -> None:
    global _loaded
    if not _loaded:
        for module in CONTROLLER_MODULES:
            importlib.import_module(f"{__package__}.{module}")
        _loaded = True


def controller_names() -> tuple[str, ...]:
    """The registered names, in registration order."""
    _load()
    return tuple(_REGISTRY)


def controller_class(name: str) -> type[Controller]:
    """The class registered as ``name``.

    Raises:
        InputError: no controller has that name (the message lists the names).
    """
    _load()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise InputError(
            f"unknown controller {name!r}; choose one of {', '.join(_REGISTRY)}", name="controller"
        ) from None


def controller_parameters(name: str) -> dict[str, object]:
    """The constructor parameters of a controller and their defaults (``inspect.Parameter.empty``
    for a parameter without one). ``**options`` of a constructor is not listed."""
    signature = inspect.signature(controller_class(name).__init__)
    return {
        key: parameter.default
        for key, parameter in signature.parameters.items()
        if key != "self" and parameter.kind not in (parameter.VAR_KEYWORD, parameter.VAR_POSITIONAL)
    }


def make_controller(name: str, hints: Mapping | None = None, **params) -> Controller:
    """A controller by name, with the scenario's ``[controller]`` hints where they apply.

    Explicit ``params`` win over hints. A hint sets a parameter only through the class's
    ``hint_keys`` (a scenario's ``single_horizon`` is the single preview's ``horizon``, and
    not the multiple preview's).

    Raises:
        InputError: unknown controller, or a parameter the controller does not take.
    """
    cls = controller_class(name)
    accepted = controller_parameters(name)
    takes_options = any(
        p.kind is p.VAR_KEYWORD for p in inspect.signature(cls.__init__).parameters.values()
    )
    unknown = [key for key in params if key not in accepted and not takes_options]
    if unknown:
        raise InputError(
            f"controller {name!r} takes no parameter {unknown[0]!r}; it takes "
            f"{', '.join(accepted) or 'none'}",
            name=unknown[0],
        )
    arguments = {
        parameter: hints[key] for key, parameter in cls.hint_keys.items() if key in (hints or {})
    }
    arguments.update(params)
    return cls(**arguments)
