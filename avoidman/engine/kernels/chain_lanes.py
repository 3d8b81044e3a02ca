"""Forward kinematics and tip Jacobians of a serial chain for several configurations side by side.

:func:`~.chain.forward_one`'s arithmetic, operation for operation, on arrays whose last axis is
the configuration (the lane), so that the compiler turns each step into vector instructions
over the lanes; the joint data are the same for every lane, so prismatic and revolute joints
and the task rows still branch once per joint, not per lane. The results are those of
:func:`~.chain.forward_one`, bit for bit (``tests/test_engine_kernels.py``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .chain import AXIS, REVOLUTE, TRANSLATION


@njit(cache=True, nogil=True)
def forward_scratch(n, lanes):  # pragma: no cover
    """Work arrays of :func:`forward_lanes`: world rotation, three more rotations (9, L), the
    position (3, L) and per joint its origin, axis, rotation and position after it (n, 18, L)."""
    return (
        np.empty((9, lanes)),
        np.empty((9, lanes)),
        np.empty((9, lanes)),
        np.empty((9, lanes)),
        np.empty((3, lanes)),
        np.empty((n, 18, lanes)),
    )


@njit(cache=True, nogil=True, error_model="numpy")
def _compose(a, b, out):  # pragma: no cover
    """out = a · b per lane, both (9, L), row-major."""
    for i in range(3):
        for j in range(3):
            for lane in range(a.shape[1]):
                out[3 * i + j, lane] = (
                    a[3 * i, lane] * b[j, lane]
                    + a[3 * i + 1, lane] * b[3 + j, lane]
                    + a[3 * i + 2, lane] * b[6 + j, lane]
                )


@njit(cache=True, nogil=True, error_model="numpy")
def forward_lanes(q, joints, parent, offset, rows, tips, jacobians, scratch):  # pragma: no cover
    """Tips (n + 1, 3, L) and task Jacobians (n, m, n, L) of the configurations q (n, L).

    .. math::

        {}^0T_k = {}^0T_{k-1} P_k \\exp(\\hat a_k q_k),\\qquad
        J_i[:, k] = U \\begin{bmatrix} a_k \\times (x_i - o_k) \\\\ a_k \\end{bmatrix}
        \\ (\\text{revolute}),\\quad U \\begin{bmatrix} a_k \\\\ 0 \\end{bmatrix}
        \\ (\\text{prismatic}),\\qquad k \\le p(i)

    (docs/theory.md §2), as :func:`~.chain.forward_one`. ``scratch``: :func:`forward_scratch`.
    """
    n, lanes = q.shape
    m = rows.shape[0]
    rotation, temporary, local, placement, position, frames = scratch
    for a in range(9):
        for lane in range(lanes):
            rotation[a, lane] = 1.0 if a % 4 == 0 else 0.0
    for a in range(3):
        for lane in range(lanes):
            position[a, lane] = 0.0
    for k in range(n):
        g = joints[k]
        tx, ty, tz = g[TRANSLATION], g[TRANSLATION + 1], g[TRANSLATION + 2]
        for a in range(3):
            for lane in range(lanes):
                position[a, lane] += (
                    rotation[3 * a, lane] * tx + rotation[3 * a + 1, lane] * ty + rotation[3 * a + 2, lane] * tz
                )  # fmt: skip
        for a in range(9):  # the joint's placement, the same in every lane
            for lane in range(lanes):
                placement[a, lane] = g[a]
        _compose(rotation, placement, temporary)
        ax, ay, az = g[AXIS], g[AXIS + 1], g[AXIS + 2]
        s = frames[k]
        for a in range(3):
            for lane in range(lanes):
                s[a, lane] = position[a, lane]
                s[3 + a, lane] = (
                    temporary[3 * a, lane] * ax + temporary[3 * a + 1, lane] * ay + temporary[3 * a + 2, lane] * az
                )  # fmt: skip
        if g[REVOLUTE] != 0.0:
            for lane in range(lanes):
                c, sn = math.cos(q[k, lane]), math.sin(q[k, lane])
                d = 1.0 - c
                local[0, lane] = c + d * ax * ax
                local[1, lane] = d * ax * ay - sn * az
                local[2, lane] = d * ax * az + sn * ay
                local[3, lane] = d * ay * ax + sn * az
                local[4, lane] = c + d * ay * ay
                local[5, lane] = d * ay * az - sn * ax
                local[6, lane] = d * az * ax - sn * ay
                local[7, lane] = d * az * ay + sn * ax
                local[8, lane] = c + d * az * az
            _compose(temporary, local, rotation)
        else:
            for a in range(9):
                for lane in range(lanes):
                    rotation[a, lane] = temporary[a, lane]
            for a in range(3):
                for lane in range(lanes):
                    position[a, lane] += s[3 + a, lane] * q[k, lane]
        for a in range(9):
            for lane in range(lanes):
                s[6 + a, lane] = rotation[a, lane]
        for a in range(3):
            for lane in range(lanes):
                s[15 + a, lane] = position[a, lane]
    for a in range(3):
        for lane in range(lanes):
            tips[0, a, lane] = joints[0, TRANSLATION + a]
    for i in range(n):
        f = frames[parent[i]]
        ox, oy, oz = offset[i, 0], offset[i, 1], offset[i, 2]
        for a in range(3):
            for lane in range(lanes):
                tips[i + 1, a, lane] = (
                    f[15 + a, lane] + f[6 + 3 * a, lane] * ox + f[7 + 3 * a, lane] * oy + f[8 + 3 * a, lane] * oz
                )  # fmt: skip
        for k in range(n):
            s = frames[k]
            revolute = joints[k, REVOLUTE] != 0.0
            for r in range(m):
                row = rows[r]
                if k > parent[i] or (not revolute and row > 2):
                    for lane in range(lanes):
                        jacobians[i, r, k, lane] = 0.0
                elif not revolute or row > 2:  # a prismatic axis, or a revolute joint's axis
                    source = 3 + row if row < 3 else row
                    for lane in range(lanes):
                        jacobians[i, r, k, lane] = s[source, lane]
                else:  # a_k × (x_i − o_k), component ``row``
                    p1, p2 = (row + 1) % 3, (row + 2) % 3
                    for lane in range(lanes):
                        jacobians[i, r, k, lane] = s[3 + p1, lane] * (
                            tips[i + 1, p2, lane] - s[p2, lane]
                        ) - s[3 + p2, lane] * (tips[i + 1, p1, lane] - s[p1, lane])
