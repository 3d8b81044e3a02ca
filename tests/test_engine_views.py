"""``c_view``: the compiled view of a flat buffer is numpy's reshaped slice of it."""

import gc

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from avoidman import engine

pytestmark = pytest.mark.skipif(not engine.numba_available(), reason="numba is not installed")

if engine.numba_available():
    from numba import njit
    from numba.core.errors import TypingError

    from avoidman.engine.kernels.views import c_view

    @njit(cache=False)
    def _views(buffer, start, shape):
        """The view for each of 1 … 4 leading sizes of ``shape`` (4 sizes)."""
        return (
            c_view(buffer, start, (shape[0],)),
            c_view(buffer, start, (shape[0], shape[1])),
            c_view(buffer, start, (shape[0], shape[1], shape[2])),
            c_view(buffer, start, (shape[0], shape[1], shape[2], shape[3])),
        )

    @njit(cache=False)
    def _write_through(buffer, start, rows, columns):
        view = c_view(buffer, start, (rows, columns))
        for i in range(rows):
            for j in range(columns):
                view[i, j] = 10 * i + j
        return view


@settings(max_examples=60, deadline=None)
@given(
    shape=st.tuples(*[st.integers(1, 4)] * 4),
    start=st.integers(0, 9),
    spare=st.integers(0, 5),
    integer=st.booleans(),
)
def test_every_view_is_the_reshaped_slice(shape, start, spare, integer):
    size = start + int(np.prod(shape)) + spare
    buffer = np.arange(size, dtype=np.int64 if integer else np.float64) * 3 + 1
    for ndim, view in enumerate(_views(buffer, start, np.array(shape)), start=1):
        expected = buffer[start : start + int(np.prod(shape[:ndim]))].reshape(shape[:ndim])
        assert view.dtype == buffer.dtype and view.flags.c_contiguous
        np.testing.assert_array_equal(view, expected)
        assert np.shares_memory(view, buffer)


def test_a_view_writes_into_its_buffer_and_keeps_it_alive():
    buffer = np.zeros(20)
    view = _write_through(buffer, 5, 3, 4)
    np.testing.assert_array_equal(buffer[5:17].reshape(3, 4), np.add.outer([0, 10, 20], range(4)))
    del buffer
    gc.collect()
    np.testing.assert_array_equal(view[2], [20, 21, 22, 23])  # the buffer lives on in the view


def test_a_buffer_that_is_not_one_contiguous_axis_is_refused_at_compile_time():
    with pytest.raises(TypingError):
        _views(np.zeros((4, 4)), 0, np.array([1, 1, 1, 1]))
    with pytest.raises(TypingError):
        _views(np.zeros(40)[::2], 0, np.array([1, 1, 1, 1]))
