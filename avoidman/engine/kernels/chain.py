"""Forward kinematics and tip Jacobians of a serial chain for one configuration, compiled."""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

#: Columns of a packed joint row: placement rotation (9, row-major), translation (3), axis (3),
#: 1 for a revolute joint (0: prismatic).
ROTATION, TRANSLATION, AXIS, REVOLUTE, WIDTH = 0, 9, 12, 15, 16

#: Configurations per task of the threaded drivers.
CHUNK = 64


@njit(cache=True, nogil=True)
def _compose(a, b, out):  # pragma: no cover
    """out = a · b for 3 × 3 rotations stored row-major in (9,) arrays."""
    for i in range(3):
        for j in range(3):
            out[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j]


@njit(cache=True, nogil=True)
def forward_one(q, joints, parent, offset, rows, tips, jacobians, scratch):  # pragma: no cover
    """Tips (n + 1, 3) and task Jacobians (n, m, n) of one configuration q (n,).

    .. math::

        {}^0T_k = {}^0T_{k-1} P_k \\exp(\\hat a_k q_k),\\qquad
        J_i[:, k] = U \\begin{bmatrix} a_k \\times (x_i - o_k) \\\\ a_k \\end{bmatrix}
        \\ (\\text{revolute}),\\quad U \\begin{bmatrix} a_k \\\\ 0 \\end{bmatrix}
        \\ (\\text{prismatic}),\\qquad k \\le p(i)

    with the rotation about a_k by Rodrigues' formula, c I + s [a]× + (1 − c) a aᵀ
    (docs/theory.md §2); columns k > p(i) are zero. ``scratch`` is (n + 2, 18): per joint its
    world origin (3), world axis (3), frame rotation (9) and position (3) after the joint; rows
    n and n + 1 are work space.
    """
    n = q.shape[0]
    work = scratch[n]
    rotation, temporary, local = work[0:9], work[9:18], scratch[n + 1, 0:9]
    for a in range(9):
        rotation[a] = 1.0 if a % 4 == 0 else 0.0
    px = py = pz = 0.0
    for k in range(n):
        g = joints[k]
        tx, ty, tz = g[TRANSLATION], g[TRANSLATION + 1], g[TRANSLATION + 2]
        px += rotation[0] * tx + rotation[1] * ty + rotation[2] * tz
        py += rotation[3] * tx + rotation[4] * ty + rotation[5] * tz
        pz += rotation[6] * tx + rotation[7] * ty + rotation[8] * tz
        _compose(rotation, g[0:9], temporary)
        ax, ay, az = g[AXIS], g[AXIS + 1], g[AXIS + 2]
        wx = temporary[0] * ax + temporary[1] * ay + temporary[2] * az
        wy = temporary[3] * ax + temporary[4] * ay + temporary[5] * az
        wz = temporary[6] * ax + temporary[7] * ay + temporary[8] * az
        s = scratch[k]
        s[0], s[1], s[2], s[3], s[4], s[5] = px, py, pz, wx, wy, wz
        if g[REVOLUTE] != 0.0:
            c, sn = math.cos(q[k]), math.sin(q[k])
            d = 1.0 - c
            local[0], local[1], local[2] = (
                c + d * ax * ax,
                d * ax * ay - sn * az,
                d * ax * az + sn * ay,
            )
            local[3], local[4], local[5] = (
                d * ay * ax + sn * az,
                c + d * ay * ay,
                d * ay * az - sn * ax,
            )
            local[6], local[7], local[8] = (
                d * az * ax - sn * ay,
                d * az * ay + sn * ax,
                c + d * az * az,
            )
            _compose(temporary, local, rotation)
        else:
            for a in range(9):
                rotation[a] = temporary[a]
            px += wx * q[k]
            py += wy * q[k]
            pz += wz * q[k]
        for a in range(9):
            s[6 + a] = rotation[a]
        s[15], s[16], s[17] = px, py, pz
    tips[0, 0] = joints[0, TRANSLATION]
    tips[0, 1] = joints[0, TRANSLATION + 1]
    tips[0, 2] = joints[0, TRANSLATION + 2]
    m = rows.shape[0]
    for i in range(n):
        f = scratch[parent[i]]
        ox, oy, oz = offset[i, 0], offset[i, 1], offset[i, 2]
        x = f[15] + f[6] * ox + f[7] * oy + f[8] * oz
        y = f[16] + f[9] * ox + f[10] * oy + f[11] * oz
        z = f[17] + f[12] * ox + f[13] * oy + f[14] * oz
        tips[i + 1, 0], tips[i + 1, 1], tips[i + 1, 2] = x, y, z
        for k in range(n):
            if k > parent[i]:
                for r in range(m):
                    jacobians[i, r, k] = 0.0
                continue
            s = scratch[k]
            lx, ly, lz = x - s[0], y - s[1], z - s[2]
            wx, wy, wz = s[3], s[4], s[5]
            revolute = joints[k, REVOLUTE] != 0.0
            for r in range(m):
                row = rows[r]
                if row == 0:
                    value = wy * lz - wz * ly if revolute else wx
                elif row == 1:
                    value = wz * lx - wx * lz if revolute else wy
                elif row == 2:
                    value = wx * ly - wy * lx if revolute else wz
                elif revolute:
                    value = s[row]  # rows 3, 4, 5: the world axis a_k
                else:
                    value = 0.0
                jacobians[i, r, k] = value


@njit(cache=True, nogil=True)
def forward_rows(
    lo, hi, configurations, joints, parent, offset, rows, tips, jacobians
):  # pragma: no cover
    """:func:`forward_one` of configurations lo..hi − 1 of a batch (B, n)."""
    scratch = np.empty((configurations.shape[1] + 2, 18))
    for b in range(lo, hi):
        forward_one(configurations[b], joints, parent, offset, rows, tips[b], jacobians[b], scratch)


@njit(cache=True, nogil=True, parallel=True)
def forward_parallel(
    configurations, joints, parent, offset, rows, tips, jacobians
):  # pragma: no cover
    """:func:`forward_rows` in chunks of :data:`CHUNK` configurations over numba's threads."""
    count = configurations.shape[0]
    for c in prange((count + CHUNK - 1) // CHUNK):
        forward_rows(
            c * CHUNK,
            min(count, (c + 1) * CHUNK),
            configurations,
            joints,
            parent,
            offset,
            rows,
            tips,
            jacobians,
        )
