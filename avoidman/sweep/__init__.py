"""Sweeps: (instance, controller, parameters, seed) tasks of a spec on Dask, into one table.

- :mod:`~avoidman.sweep.spec`: the TOML spec and its checks.
- :mod:`~avoidman.sweep.tasks`: its tasks, their identities, what a worker does with one.
- :mod:`~avoidman.sweep.runner`: the Dask client loop (LocalCluster or a scheduler).
- :mod:`~avoidman.sweep.store`: the table on disk (Parquet parts, compaction, resuming).
- :mod:`~avoidman.sweep.report`, :mod:`~avoidman.sweep.figures`: the table, tests and figures.
- :mod:`~avoidman.sweep.compare`, :mod:`~avoidman.sweep.stats`: the study table, the paired
  McNemar tests, Wilson and t intervals.
- :mod:`~avoidman.sweep.threads`: one BLAS thread per worker process.

The command is ``avoidman sweep SPEC --out DIR`` (README: Studies and sweeps on Dask). Dask
(``distributed``) and pyarrow come with the ``sweep`` extra, ``pip install 'avoidman[sweep]'``
(:func:`require_sweep_packages`).
"""

from __future__ import annotations

import importlib.util

from ..errors import MissingDependencyError

#: The packages of the ``sweep`` extra: import name -> the distribution pip installs.
SWEEP_PACKAGES = {"distributed": "dask[distributed]", "pyarrow": "pyarrow"}


def require_sweep_packages(what: str = "avoidman sweep") -> None:
    """Check that the ``sweep`` extra is installed.

    Raises:
        MissingDependencyError: a package of the extra is missing; the message names it and the
            ``pip install`` that adds it.
    """
    missing = [
        name for name, package in SWEEP_PACKAGES.items() if importlib.util.find_spec(name) is None
    ]
    if missing:
        packages = ", ".join(SWEEP_PACKAGES[name] for name in missing)
        raise MissingDependencyError(
            f"{what} needs {packages}, which {'is' if len(missing) == 1 else 'are'} not "
            "installed: pip install 'avoidman[sweep]'"
        )
