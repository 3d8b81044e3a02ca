"""Sweeps: (instance, controller, parameters, seed) tasks of a spec on Dask, into one table.

:mod:`~avoidman.sweep.stats` (Wilson, t, McNemar), :mod:`~avoidman.sweep.compare` (the study
table and paired tests), :mod:`~avoidman.sweep.threads` (one BLAS thread per worker).
"""
