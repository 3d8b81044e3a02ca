"""The errors avoidman raises for bad input: one base class, typed subclasses with attributes.

Callers decide by type, never by message text. Every class that replaces a ``ValueError`` of
earlier versions still subclasses ``ValueError``, so ``except ValueError`` keeps working.
"""

from __future__ import annotations


class AvoidmanError(Exception):
    """Base class of every error avoidman raises on purpose (bad input, an impossible request).

    Anything else that escapes avoidman is a bug.
    """


class InputError(AvoidmanError, ValueError):
    """A value handed to the library is wrong: its shape, type, range or finiteness.

    Attributes:
        name: The argument, option or field at fault (``None`` when there is no single one).
        problem: What is wrong with it.
    """

    def __init__(self, problem: str, *, name: str | None = None) -> None:
        self.name = name
        self.problem = problem
        super().__init__(
            problem if name is None or problem.startswith(name) else f"{name}: {problem}"
        )


class WrongTypeError(InputError, TypeError):
    """A value of the wrong kind (a scene that is not a Scene, a name that is not a string).

    Also a ``TypeError``, so ``except TypeError`` keeps working.
    """


class ResourceLimitError(InputError):
    """A request that would need more memory or time than the stated bound allows.

    Attributes:
        name: The quantity (e.g. ``"population"``).
        value: What was asked for.
        limit: The largest accepted value.
    """

    def __init__(self, name: str, value, limit, unit: str = "") -> None:
        self.value = value
        self.limit = limit
        suffix = f" {unit}" if unit else ""
        super().__init__(
            f"{name} = {value}{suffix} is beyond the bound of {limit}{suffix}", name=name
        )


class UnreachableError(InputError):
    """A target the end-effector cannot reach (no configuration puts it there)."""


class OutsideWindowError(InputError):
    """A controller asked for the desired path beyond its preview horizon."""


class RobotLoadError(AvoidmanError, ValueError):
    """A robot that cannot be loaded: unknown name, missing or malformed URDF, bad chain.

    Attributes:
        source: The name or file that was asked for.
        problem: What is wrong.
    """

    def __init__(self, problem: str, *, source: str | None = None) -> None:
        self.source = source
        self.problem = problem
        super().__init__(problem if source is None else f"{source}: {problem}")


class FrameNotFound(RobotLoadError):
    """A frame name that the robot's model does not have.

    Attributes:
        name: The frame asked for.
        frames: The frames the model has.
        role: What the frame was asked for as (``"end-effector frame"``, ``"tip frame (link 2)"``).
    """

    def __init__(
        self, name: str, frames, *, source: str | None = None, role: str = "frame"
    ) -> None:
        self.name = name
        self.frames = list(frames)
        self.role = role
        shown = ", ".join(self.frames[:30]) + (" ..." if len(self.frames) > 30 else "")
        super().__init__(f"unknown {role} {name!r}; the model has: {shown}", source=source)


class ScenarioError(AvoidmanError, ValueError):
    """A scenario file that cannot be read, is malformed or is inconsistent.

    The message reads ``scenario file <file>: <key>: <problem>``.

    Attributes:
        file: The file (``None`` for an unknown bundled name).
        key: The dotted key, e.g. ``"objects[0].vertices"`` (``None`` for a TOML syntax error).
        problem: What is wrong.
        line: The line of a TOML syntax error, else ``None``.
    """

    def __init__(
        self, problem: str, *, file: str | None = None, key: str | None = None, line=None
    ) -> None:
        self.file = file
        self.key = key
        self.problem = problem
        self.line = line
        parts = []
        if file is not None:
            parts.append(f"scenario file {file}")
        if line is not None:
            parts.append(f"line {line}")
        if key is not None:
            parts.append(f"key {key!r}")
        parts.append(problem)
        super().__init__(": ".join(parts))


class MissingDependencyError(AvoidmanError, ImportError):
    """An optional part of avoidman whose packages are not installed; the message names them
    and the ``pip install`` that adds them."""


class ViewerError(AvoidmanError, RuntimeError):
    """The live view cannot start or has stopped (no free port, server died, bad output)."""


__all__ = [
    "AvoidmanError",
    "FrameNotFound",
    "InputError",
    "MissingDependencyError",
    "OutsideWindowError",
    "ResourceLimitError",
    "RobotLoadError",
    "ScenarioError",
    "UnreachableError",
    "ViewerError",
    "WrongTypeError",
]
