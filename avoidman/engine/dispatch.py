"""One entry per workload that runs on the engine in force (compiled kernels or numpy)."""

from __future__ import annotations

import numpy as np

from .select import compiled

_compiled_module = None


def kernels():
    """The module of compiled calls (imports numba on first use)."""
    global _compiled_module
    if _compiled_module is None:
        from . import calls as module

        _compiled_module = module
    return _compiled_module


def kinematics(robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tips (..., n + 1, 3) and task Jacobians (..., n, m, n) of validated configurations.

    The compiled engine runs the forward pass of docs/theory.md §2 on the robot's chain; the numpy
    engine is :meth:`avoidman.kinematics.Robot.kinematics` (Pinocchio for one configuration).
    """
    if not compiled():
        return robot.kinematics(q)
    batch = q.shape[:-1]
    flat = np.ascontiguousarray(q, dtype=float).reshape(-1, q.shape[-1])
    tips, jacobians = kernels().kinematics(robot, flat)
    return tips.reshape(*batch, *tips.shape[1:]), jacobians.reshape(*batch, *jacobians.shape[1:])


def ee_kinematics(robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The EE position (3,) and J_n (m, n) of one validated configuration (the control law's
    need): the compiled forward pass, or :meth:`avoidman.kinematics.Robot.ee_kinematics`."""
    if not compiled():
        return robot.ee_kinematics(q)
    tips, jacobians = kernels().kinematics(robot, np.ascontiguousarray(q, dtype=float)[None])
    return tips[0, -1], jacobians[0, -1]


def amsi_values(jacobians, weights, length_unit: float, strict: bool, rtol: float):
    """¹E of trusted Jacobian stacks on the compiled engine, or ``None`` on the numpy engine."""
    if not compiled():
        return None
    from ..nullspace import check_rtol

    check_rtol(rtol)
    return kernels().amsi(jacobians, weights, length_unit, strict, rtol)


def potential(scene, tips) -> np.ndarray:
    """U of arm shapes (..., n + 1, d) in ``scene`` (docs/theory.md §4, §9).

    Compiled for polygons, boxes and spheres: the sample sum and the term of links that enter
    an object between their sample points (:meth:`avoidman.scene.Scene.link_collision_term`);
    a scene with a mesh (coal distances) and the numpy engine use
    :meth:`avoidman.scene.Scene.potential`.
    """
    if compiled():
        values = kernels().potential(scene, tips)
        if values is not None:
            return values
    return scene.potential(tips)


def polygon_separated(vertices, edges, length2, outward, start, end):
    """The closest pairs of planar segments and a polygon they do not cross, with whether each
    meets it (``avoidman.scene.segment_polygon``), on the compiled engine; ``None`` on numpy."""
    if not compiled():
        return None
    return kernels().polygon_separated(vertices, edges, length2, outward, start, end)


def breed(genes, q, fitness, elite, entrants, uniform, normal, parametrization, settings):
    """The GA's elite and children rows from the generation's random draws, compiled; ``None``
    on the numpy engine (``avoidman.optimize.ga.OneStepGA`` breeds in numpy there)."""
    if not compiled():
        return None
    return kernels().breed(
        genes, q, fitness, elite, entrants, uniform, normal, parametrization, settings
    )
