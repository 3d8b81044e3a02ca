"""C-contiguous views of a flat buffer, made in compiled code without numba's reshape.

``buffer[start : start + prod(shape)].reshape(shape)`` goes through numba's general reshape
(a helper call and a shape normalisation per view): for the twenty pieces that one
configuration's analysis reads from its two flat buffers, more than its forward kinematics.
:func:`c_view` writes the array's header directly: the data pointer ``buffer + start``, the
shape, and C strides.
"""

from __future__ import annotations

from numba import types
from numba.core import cgutils
from numba.core.imputils import impl_ret_borrowed
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array


@intrinsic
def c_view(typingctx, buffer, start, shape):
    """The C-contiguous view of ``buffer[start:]`` (1-D, C) with ``shape`` (a tuple of
    integers), sharing the buffer's memory and owner.

    Nothing is checked: the caller's layout guarantees ``start + prod(shape) <= buffer.size``
    (:class:`avoidman.engine.calls.SingleBuffers`, tested against the reshaped views).
    """
    if not (isinstance(buffer, types.Array) and buffer.ndim == 1 and buffer.layout == "C"):
        return None
    if not isinstance(start, types.Integer) or not isinstance(shape, types.BaseTuple):
        return None
    if not all(isinstance(kind, types.Integer) for kind in shape):
        return None
    ndim = len(shape)
    result = types.Array(buffer.dtype, ndim, "C")

    def codegen(context, builder, signature, args):
        buffer_type, start_type, shape_type = signature.args
        source = make_array(buffer_type)(context, builder, args[0])
        view = make_array(result)(context, builder)
        values = cgutils.unpack_tuple(builder, args[2], ndim)
        sizes = [
            context.cast(builder, value, kind, types.intp)
            for value, kind in zip(values, shape_type, strict=True)
        ]
        strides = [None] * ndim
        step = source.itemsize
        for axis in range(ndim - 1, -1, -1):
            strides[axis] = step
            step = builder.mul(step, sizes[axis])
        offset = context.cast(builder, args[1], start_type, types.intp)
        populate_array(
            view,
            data=builder.gep(source.data, [offset]),
            shape=sizes,
            strides=strides,
            itemsize=source.itemsize,
            meminfo=source.meminfo,
            parent=source.parent,
        )
        return impl_ret_borrowed(context, builder, result, view._getvalue())

    return result(buffer, start, shape), codegen
