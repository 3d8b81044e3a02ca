"""Damped Newton (Levenberg–Marquardt) iterations of the IK joints, compiled per row."""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .chain import CHUNK, _compose

#: Iterations over which a row must cut its squared error by 10 % or be given up.
STALL = 4


@njit(cache=True, nogil=True)
def _rodrigues(axis, angle, out):  # pragma: no cover
    """Rot(a, θ) = c I + s [a]× + (1 − c) a aᵀ, row-major (9,)."""
    ax, ay, az = axis[0], axis[1], axis[2]
    c, s = math.cos(angle), math.sin(angle)
    d = 1.0 - c
    out[0], out[1], out[2] = c + d * ax * ax, d * ax * ay - s * az, d * ax * az + s * ay
    out[3], out[4], out[5] = d * ay * ax + s * az, c + d * ay * ay, d * ay * az - s * ax
    out[6], out[7], out[8] = d * az * ax - s * ay, d * az * ay + s * ax, c + d * az * az


@njit(cache=True, nogil=True)
def evaluate(
    rotations, positions, point, axes, revolute, rows, q, ee, jacobian, work
):  # pragma: no cover
    """EE task coordinates (m,) and J_K (m, m) of one row from its rigid segments.

    .. math::

        x = S_1 M_1(q_1) S_2 M_2(q_2) \\cdots M_m(q_m)\\, p,\\qquad
        J_K[:, j] = U (a_j \\times (x - o_j)) \\ \\text{(revolute)},\\quad U a_j
        \\ \\text{(prismatic)}

    with S_j the constant segments (``rotations`` (m, 9), ``positions`` (m, 3)) and M_j the
    motion of IK joint j about / along its axis a_j (docs/theory.md §5). ``work`` is (4 + 2m, 9).
    """
    m = q.shape[0]
    rotation, temporary, local, position = work[0], work[1], work[2], work[3]
    for a in range(9):
        rotation[a] = rotations[0, a]
    for a in range(3):
        position[a] = positions[0, a]
    for j in range(m):
        o = work[4 + j]
        w = work[4 + m + j]
        for a in range(3):
            o[a] = position[a]
            w[a] = rotation[3 * a] * axes[j, 0] + rotation[3 * a + 1] * axes[j, 1]
            w[a] += rotation[3 * a + 2] * axes[j, 2]
        if revolute[j]:
            _rodrigues(axes[j], q[j], local)
            _compose(rotation, local, temporary)
            for a in range(9):
                rotation[a] = temporary[a]
        else:
            for a in range(3):
                position[a] += w[a] * q[j]
        if j + 1 < m:
            for a in range(3):
                position[a] += (
                    rotation[3 * a] * positions[j + 1, 0]
                    + rotation[3 * a + 1] * positions[j + 1, 1]
                    + rotation[3 * a + 2] * positions[j + 1, 2]
                )
            _compose(rotation, rotations[j + 1], temporary)
            for a in range(9):
                rotation[a] = temporary[a]
    x = temporary  # the rotation products are done: its first three entries hold x
    for a in range(3):
        x[a] = position[a] + (
            rotation[3 * a] * point[0]
            + rotation[3 * a + 1] * point[1]
            + rotation[3 * a + 2] * point[2]
        )
    for r in range(rows.shape[0]):
        ee[r] = x[rows[r]]
    for j in range(m):
        o, w = work[4 + j], work[4 + m + j]
        lx, ly, lz = x[0] - o[0], x[1] - o[1], x[2] - o[2]
        for r in range(rows.shape[0]):
            row = rows[r]
            if not revolute[j]:
                value = w[row]
            elif row == 0:
                value = w[1] * lz - w[2] * ly
            elif row == 1:
                value = w[2] * lx - w[0] * lz
            else:
                value = w[0] * ly - w[1] * lx
            jacobian[r, j] = value


@njit(cache=True, nogil=True)
def segments_rows(
    lo,
    hi,
    genes,
    free_index,
    joints,
    is_ik,
    ee_parent,
    ee_offset,
    rotations,
    positions,
    points,
):  # pragma: no cover
    """The m constant rigid segments between the IK joints, and the EE point in the last IK
    joint's frame, of rows lo..hi − 1 with their free joints at ``genes`` (docs/theory.md §5).

    Walking the chain up to the EE's parent joint: each placement (``joints`` rows as
    :class:`~avoidman.engine.pack.PackedChain`), then a free joint's motion Rot(a, q) or
    translation along a; an IK joint closes the current segment (``rotations`` (B, m, 9)
    row-major, ``positions`` (B, m, 3)) and starts the next at the identity.
    """
    n = joints.shape[0]
    q = np.zeros(n)
    rotation, local, temporary, position = np.empty(9), np.empty(9), np.empty(9), np.empty(3)
    for b in range(lo, hi):
        for g in range(free_index.shape[0]):
            q[free_index[g]] = genes[b, g]
        for a in range(9):
            rotation[a] = 1.0 if a % 4 == 0 else 0.0
        position[:] = 0.0
        j = 0
        for k in range(ee_parent + 1):
            placement = joints[k]
            for a in range(3):
                position[a] += (
                    rotation[3 * a] * placement[9]
                    + rotation[3 * a + 1] * placement[10]
                    + rotation[3 * a + 2] * placement[11]
                )
            _compose(rotation, placement[:9], temporary)
            rotation[:] = temporary
            if is_ik[k]:
                rotations[b, j] = rotation
                positions[b, j] = position
                j += 1
                for a in range(9):
                    rotation[a] = 1.0 if a % 4 == 0 else 0.0
                position[:] = 0.0
            elif placement[15] != 0.0:
                _rodrigues(placement[12:15], q[k], local)
                _compose(rotation, local, temporary)
                rotation[:] = temporary
            else:
                axis = placement[12:15]
                for a in range(3):
                    position[a] += q[k] * (
                        rotation[3 * a] * axis[0]
                        + rotation[3 * a + 1] * axis[1]
                        + rotation[3 * a + 2] * axis[2]
                    )
        for a in range(3):
            points[b, a] = position[a] + (
                rotation[3 * a] * ee_offset[0]
                + rotation[3 * a + 1] * ee_offset[1]
                + rotation[3 * a + 2] * ee_offset[2]
            )


@njit(cache=True, nogil=True)
def start_errors(
    rotations, positions, points, targets, rows_of, starts, axes, revolute, rows, out
):  # pragma: no cover
    """out[r, s] = ‖x(start s) − target‖² of the rows ``rows_of`` (the ranking of the seeded
    starts of cold rows)."""
    m = starts.shape[1]
    work = np.empty((4 + 2 * m, 9))
    ee = np.empty(rows.shape[0])
    jacobian = np.empty((rows.shape[0], m))
    for r in range(rows_of.shape[0]):
        b = rows_of[r]
        for s in range(starts.shape[0]):
            evaluate(
                rotations[b],
                positions[b],
                points[b],
                axes,
                revolute,
                rows,
                starts[s],
                ee,
                jacobian,
                work,
            )
            total = 0.0
            for a in range(rows.shape[0]):
                total += (ee[a] - targets[b, a]) ** 2
            out[r, s] = total


@njit(cache=True, nogil=True)
def _solve(system, right, out):  # pragma: no cover
    """out = system⁻¹ right for a symmetric positive definite (m, m) system (Cholesky)."""
    m = right.shape[0]
    factor = np.zeros((m, m))
    for i in range(m):
        for j in range(i + 1):
            total = system[i, j]
            for k in range(j):
                total -= factor[i, k] * factor[j, k]
            factor[i, j] = math.sqrt(total) if i == j else total / factor[j, j]
    for i in range(m):
        total = right[i]
        for k in range(i):
            total -= factor[i, k] * out[k]
        out[i] = total / factor[i, i]
    for i in range(m - 1, -1, -1):
        total = out[i]
        for k in range(i + 1, m):
            total -= factor[k, i] * out[k]
        out[i] = total / factor[i, i]


@njit(cache=True, nogil=True)
def iterate_rows(
    lo,
    hi,
    rotations,
    positions,
    points,
    targets,
    starts,
    axes,
    revolute,
    rows,
    lower,
    upper,
    wraps,
    tolerance,
    max_iterations,
    max_step,
    bias,
    q_out,
    e2_out,
    iterations_out,
):  # pragma: no cover
    """LM iterations of rows lo..hi − 1 (docs/theory.md §5), each until converged or stalled.

    .. math::

        \\Delta q_K = (J_K^\\top J_K + \\mu\\,(\\tfrac12\\|e\\|^2 + \\bar w)\\, I)^{-1} J_K^\\top e

    A step (capped at ``max_step``, wrapped and clipped into the limits) is kept only if it
    lowers ‖e‖ (μ ← max(0.3 μ, 10⁻³)), else refused (μ ← min(10 μ, 10⁸)); a row stops when
    ‖e‖ ≤ ``tolerance`` or when its squared error fell by less than 10 % over :data:`STALL`
    iterations.
    """
    m = starts.shape[1]
    work = np.empty((4 + 2 * m, 9))
    vectors = np.empty((8, m))
    q, candidate, ee, ee_c = vectors[0], vectors[1], vectors[2], vectors[3]
    error, error_c, step, right = vectors[4], vectors[5], vectors[6], vectors[7]
    matrices = np.empty((3, m, m))
    jacobian, jacobian_c, system = matrices[0], matrices[1], matrices[2]
    tol2 = tolerance * tolerance
    for b in range(lo, hi):
        for a in range(m):
            q[a] = starts[b, a]
        evaluate(rotations[b], positions[b], points[b], axes, revolute, rows, q, ee, jacobian, work)
        e2 = 0.0
        for a in range(m):
            error[a] = targets[b, a] - ee[a]
            e2 += error[a] * error[a]
        mu = 1.0
        live = e2 > tol2
        checkpoint = e2
        done = 0
        for iteration in range(1, max_iterations + 1):
            if not live:
                break
            done = iteration
            damping = mu * (0.5 * e2 + bias)
            for i in range(m):
                total = 0.0
                for k in range(m):
                    total += jacobian[k, i] * error[k]
                right[i] = total
                for j in range(m):
                    total = 0.0
                    for k in range(m):
                        total += jacobian[k, i] * jacobian[k, j]
                    system[i, j] = total + (damping if i == j else 0.0)
            _solve(system, right, step)
            norm = 0.0
            for a in range(m):
                norm += step[a] * step[a]
            scale = min(1.0, max_step / max(math.sqrt(norm), 1e-300))
            for a in range(m):
                value = q[a] + step[a] * scale
                if wraps[a]:
                    value = (value + math.pi) % (2.0 * math.pi) - math.pi
                candidate[a] = min(max(value, lower[a]), upper[a])
            evaluate(
                rotations[b],
                positions[b],
                points[b],
                axes,
                revolute,
                rows,
                candidate,
                ee_c,
                jacobian_c,
                work,
            )
            e2_c = 0.0
            for a in range(m):
                error_c[a] = targets[b, a] - ee_c[a]
                e2_c += error_c[a] * error_c[a]
            if e2_c < e2:
                for a in range(m):
                    q[a] = candidate[a]
                    error[a] = error_c[a]
                    for k in range(m):
                        jacobian[a, k] = jacobian_c[a, k]
                e2 = e2_c
                mu = max(mu * 0.3, 1e-3)
            else:
                mu = min(mu * 10.0, 1e8)
            live = e2 > tol2
            if iteration % STALL == 0:
                live = live and e2 < 0.9 * checkpoint
                checkpoint = e2
        for a in range(m):
            q_out[b, a] = q[a]
        e2_out[b] = e2
        iterations_out[b] = done


@njit(cache=True, nogil=True, parallel=True)
def iterate_parallel(
    rotations,
    positions,
    points,
    targets,
    starts,
    axes,
    revolute,
    rows,
    lower,
    upper,
    wraps,
    tolerance,
    max_iterations,
    max_step,
    bias,
    q_out,
    e2_out,
    iterations_out,
):  # pragma: no cover
    """:func:`iterate_rows` in chunks of :data:`CHUNK` rows over numba's threads."""
    count = starts.shape[0]
    for c in prange((count + CHUNK - 1) // CHUNK):
        iterate_rows(
            c * CHUNK,
            min(count, (c + 1) * CHUNK),
            rotations,
            positions,
            points,
            targets,
            starts,
            axes,
            revolute,
            rows,
            lower,
            upper,
            wraps,
            tolerance,
            max_iterations,
            max_step,
            bias,
            q_out,
            e2_out,
            iterations_out,
        )
