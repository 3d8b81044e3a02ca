"""One BLAS / OpenMP / numba thread per worker process: the environment workers must start with.

A study runs many independent simulations on as many processes as there are cores; a BLAS
library that starts one thread per core in every process oversubscribes the machine. The BLAS
libraries read their thread variables when they load, so the variables must be in the
environment a worker process inherits (:func:`single_threaded_children`); a worker that already
loaded them is limited again with threadpoolctl when it is installed (:func:`limit_threads`).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor

#: Thread-count variables of the BLAS / OpenMP libraries numpy, scipy, Pinocchio and numba read.
THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "NUMBA_NUM_THREADS",
)


@contextlib.contextmanager
def single_threaded_children() -> Iterator[None]:
    """Set the thread variables to 1 while worker processes start (restored afterwards)."""
    saved = {name: os.environ.get(name) for name in THREAD_VARIABLES}
    os.environ.update(dict.fromkeys(THREAD_VARIABLES, "1"))
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def limit_threads() -> None:
    """In a worker: one BLAS / OpenMP thread, also for libraries already loaded."""
    os.environ.update(dict.fromkeys(THREAD_VARIABLES, "1"))
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # the variables set before the worker started are enough
        return
    threadpool_limits(1)


def process_pool(jobs: int) -> ProcessPoolExecutor:
    """``jobs`` spawned single-threaded worker processes (start it inside
    :func:`single_threaded_children`): the study's pool before the sweep ran on Dask."""
    return ProcessPoolExecutor(
        max(1, jobs), mp_context=multiprocessing.get_context("spawn"), initializer=limit_threads
    )
