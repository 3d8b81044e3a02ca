"""Preparing the compiled kernels of a run in a child process, on the numpy engine meanwhile.

    python -m avoidman.engine.warmup SCENARIO CONTROLLER

On an empty numba cache the first call of each kernel compiles it, seconds apiece (README,
Performance), and a program waits for that before its first result. :class:`Warmup` lets a
command that should answer at once (``avoidman demo``'s live view) start without waiting: it
holds ``auto`` on the numpy engine (:func:`~avoidman.engine.select.hold_compiled`) and runs
this module in a child process, which runs the scenario's first control periods and the
analysis of one configuration on the compiled engine, so that numba compiles exactly the
kernels and argument types the run uses into its cache (or finds them there), and prints
those signatures. A thread of the parent then loads the same kernels from the cache (compiling
any it cannot load) and releases the hold: from the next call on, the run is compiled.

Both engines give the same ranks and singular values to 1e-9 σ_max(J_n) wherever
σ_min/σ_max(J_n) ≥ 1e-7 (``tests/test_engine_dispatch.py``; index values to 1e-9 relative), so
the switch changes results only at rounding level; a run that must be bitwise reproducible
sets ``AVOIDMAN_ENGINE`` to ``numba`` or ``numpy``, which no :class:`Warmup` overrides.
"""

from __future__ import annotations

import argparse
import base64
import importlib
import os
import pickle
import subprocess
import sys
import tempfile
import threading
import time

from .select import _requested, hold_compiled, numba_available, use_engine

#: Modules of :mod:`avoidman.engine.kernels` whose kernels :func:`signatures` reports.
KERNEL_MODULES = (
    "breed",
    "chain",
    "chain_lanes",
    "first",
    "jacobi",
    "lanes",
    "newton",
    "orientation",
    "planar_decode",
    "planar_map",
    "potential",
    "segment_polygon",
    "views",
)

#: Prefix of the child's output line that carries the signatures.
MARKER = "avoidman-signatures="

#: Control periods the child runs (the first ones differ: the start shape's long GA run).
PERIODS = 3


def dispatchers() -> dict:
    """Every kernel (a numba dispatcher) by ``module.function`` name (imports numba)."""
    from numba.core.registry import CPUDispatcher

    table = {}
    for name in KERNEL_MODULES:
        module = importlib.import_module(f"{__package__}.kernels.{name}")
        for attribute, value in vars(module).items():
            if isinstance(value, CPUDispatcher):
                table[f"{name}.{attribute}"] = value
    return table


def signatures() -> dict[str, list]:
    """The argument types each kernel has been compiled or loaded for in this process."""
    return {name: list(d.signatures) for name, d in dispatchers().items() if d.signatures}


def load(table: dict[str, list]) -> None:
    """Make each kernel of ``table`` ready for its argument types (from numba's cache when it
    has them, else compiled here)."""
    kernels = dispatchers()
    for name, types in table.items():
        for signature in types:
            kernels[name].compile(signature)


class Warmup:
    """The compiled kernels of a scenario's run, prepared while this process runs on numpy.

    Only where the engine is ``auto`` and numba is installed; otherwise it does nothing and
    :attr:`ready` is set at once. Until :attr:`ready`, ``auto`` computes on the numpy engine.

    Args:
        scenario: a bundled scenario's name or a scenario file.
        controller: the controller's name.

    Attributes:
        ready: set when the compiled engine is in force (or no preparation was needed).
        error: why the preparation failed (the run then stays on the numpy engine), or None.
        seconds: wall seconds from the start to :attr:`ready`, or None.
    """

    def __init__(self, scenario: str, controller: str) -> None:
        self.ready = threading.Event()
        self.error: str | None = None
        self.seconds: float | None = None
        self._process: subprocess.Popen | None = None
        self._held = False
        if _requested() != "auto" or not numba_available():
            self.ready.set()
            return
        hold_compiled(True)
        self._held = True
        self._start = time.monotonic()
        self._log = tempfile.TemporaryFile()
        command = [sys.executable, "-m", __name__, os.fspath(scenario), controller]
        self._process = subprocess.Popen(
            command,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=self._log,
            start_new_session=True,  # a Ctrl-C in the terminal goes to the run
        )
        self._thread = threading.Thread(target=self._finish, name="avoidman-warmup", daemon=True)
        self._thread.start()

    def _finish(self) -> None:
        try:
            output = self._process.stdout.read().decode(errors="replace")
            code = self._process.wait()
            lines = [line for line in output.splitlines() if line.startswith(MARKER)]
            if code != 0 or not lines:
                self._log.seek(0)
                tail = self._log.read().decode(errors="replace").strip().splitlines()[-1:]
                self.error = f"the compiling process exited with code {code}" + "".join(
                    f": {line}" for line in tail
                )
                return
            load(pickle.loads(base64.b64decode(lines[-1][len(MARKER) :])))
        except Exception as error:  # the run goes on, on the numpy engine
            self.error = f"{type(error).__name__}: {error}"
            return
        self.seconds = time.monotonic() - self._start
        self._release()
        self.ready.set()

    def report(self) -> str:
        """One line: which engine computed the run, and since when."""
        if self.seconds is not None:
            return f"engine: numpy for the first {self.seconds:.1f} s, compiled (numba) after"
        if self.error is not None:
            return f"engine: numpy (the compiled kernels could not be prepared: {self.error})"
        if self._process is not None:
            return "engine: numpy (the compiled kernels were not ready before the run ended)"
        from .select import active_engine

        return f"engine: {active_engine()}"

    def _release(self) -> None:
        if self._held:
            self._held = False
            hold_compiled(False)

    def close(self) -> None:
        """Stop the child if it still runs and release the hold (the engine is ``auto`` again)."""
        if self._process is not None and self._process.poll() is None:
            self._process.kill()
            self._process.wait(timeout=5)
        self._release()

    def __enter__(self) -> Warmup:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def rehearse(scenario_name: str, controller_name: str) -> None:
    """The run's first :data:`PERIODS` control periods and one analysis, compiled (the
    argument types do not depend on the seed: seed 0)."""
    from argparse import Namespace

    from ..analysis import analyze
    from ..cli.simulate import controller_hints, make_controller, run_scenario
    from ..scenario import load_scenario
    from ..sim.loop import DEFAULT_RATE_HZ

    scenario = load_scenario(scenario_name)
    hints = controller_hints(scenario)
    controller = make_controller(controller_name, hints)
    duration = PERIODS / float(hints.get("rate", DEFAULT_RATE_HZ))
    with use_engine("numba"):
        log = run_scenario(scenario, controller, Namespace(duration=duration, seed=0, quiet=True))
        analyze(scenario.robot, log.q[0])  # as the viewer draws a frame


def main(argv: list[str] | None = None) -> int:
    """The child: :func:`rehearse`, then the kernels' signatures on one line of output."""
    parser = argparse.ArgumentParser(
        prog=f"python -m {__name__}", description=__doc__.split("\n")[0]
    )
    parser.add_argument("scenario")
    parser.add_argument("controller")
    args = parser.parse_args(argv)
    rehearse(args.scenario, args.controller)
    encoded = base64.b64encode(pickle.dumps(signatures())).decode()
    sys.stdout.write(f"{MARKER}{encoded}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
