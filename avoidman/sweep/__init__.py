"""Sweeps: (instance, controller, parameters, seed) tasks of a spec on Dask, into one table.

- :mod:`~avoidman.sweep.spec`: the TOML spec and its checks.
- :mod:`~avoidman.sweep.tasks`: its tasks, their identities, what a worker does with one.
- :mod:`~avoidman.sweep.runner`: the Dask client loop (LocalCluster or a scheduler).
- :mod:`~avoidman.sweep.store`: the table on disk (Parquet parts, compaction, resuming).
- :mod:`~avoidman.sweep.report`, :mod:`~avoidman.sweep.figures`: the table, tests and figures.
- :mod:`~avoidman.sweep.compare`, :mod:`~avoidman.sweep.stats`: the study table, the paired
  McNemar tests, Wilson and t intervals.
- :mod:`~avoidman.sweep.threads`: one BLAS thread per worker process.

The command is ``avoidman sweep SPEC --out DIR`` (README: Studies and sweeps on Dask).
"""
