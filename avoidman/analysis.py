"""Avoidance analysis of a robot at a configuration: ¹M_i, ranks, ellipsoids, assumptions."""

from __future__ import annotations

import warnings
import weakref
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from . import engine
from . import nullspace as ns
from ._validation import check_links, shown
from .errors import InputError
from .kinematics import Robot, check_robot


class SingularityWarning(UserWarning):
    """The end-effector Jacobian is singular or close to it: the null space is ill-defined."""


@dataclass
class AvoidanceAnalysis:
    """Avoidance matrices of every link and their ellipsoids, for one configuration or a batch.

    Shapes below are for one configuration; a batch of B adds a leading axis.

    Attributes:
        q: (n,) configuration.
        M: (n, m, n) avoidance matrices ᵅM_1 .. ᵅM_n of this stage (¹M_n = 0).
        rank: (n,) numerical ranks (one rule: :func:`avoidman.nullspace.rank_tolerance`).
        singular_values: (n, m), descending, zeros past the rank (the ellipsoid semi-axes).
        axes: (n, m, m) left singular vectors, proper rotations (ellipsoid directions).
        kind: (n,) ``"complete"`` | ``"partial"`` | ``"none"`` (built from ``rank`` when first
            read).
        volume: (n,) V_i = c_r σ_1 ⋯ σ_r (docs/theory.md §4).
        tips: (n + 1, 3) base point and link tips.
        jacobians: (n, m, n) J_1 .. J_n.
        tolerance: () the rank tolerance used.
        ee_singular_values: (m,) singular values of J_n.
        done: links whose tasks precede this stage (empty for the first analysis).
    """

    robot: Robot
    q: np.ndarray
    M: np.ndarray
    rank: np.ndarray
    singular_values: np.ndarray
    axes: np.ndarray
    volume: np.ndarray
    tips: np.ndarray
    jacobians: np.ndarray
    projector: np.ndarray
    tolerance: np.ndarray
    ee_singular_values: np.ndarray
    rtol: float
    done: tuple[int, ...] = field(default=())

    def __repr__(self) -> str:
        batch = self.q.shape[:-1]
        what = f"batch={batch}" if batch else f"rank={self.rank.tolist()}"
        return f"AvoidanceAnalysis(robot={self.robot.name!r}, {what}, done={self.done})"

    # ------------------------------------------------------------ derived quantities
    @cached_property
    def kind(self) -> np.ndarray:
        """(n,) ``"complete"`` (rank m), ``"partial"`` (0 < rank < m) or ``"none"`` (rank 0)."""
        return ns.ellipsoid_kind(self.rank, self.robot.m)

    @property
    def predicted_bands(self) -> np.ndarray:
        """(n, 2) the rank bands the theorem predicts under either non-singular assumption."""
        return ns.predicted_rank_bands(self.robot.n, self.robot.m)

    @cached_property
    def part_non_singular(self) -> np.ndarray:
        """Whether the part-non-singular assumption holds (bool, per configuration)."""
        return ns.part_non_singular(self.jacobians, self.rtol)

    @cached_property
    def all_non_singular(self) -> np.ndarray:
        """Whether the all-non-singular assumption holds (bool, per configuration)."""
        return ns.all_non_singular(self.jacobians, self.rtol)

    @cached_property
    def stoppable(self) -> np.ndarray:
        """(n,) whether each link tip can be stopped for every EE velocity (at a later stage:
        with the tips of :attr:`done` stopped first, :func:`avoidman.nullspace.stoppable_after`)."""
        if self.done:
            return ns.stoppable_after(self.jacobians, self.done, self.rtol)
        return ns.stoppable(self.jacobians, self.rtol)

    @cached_property
    def ee_rank(self) -> np.ndarray:
        """Rank of the EE Jacobian J_n (m when the EE is not singular)."""
        return ns.numerical_rank(self.ee_singular_values, self.tolerance)

    @cached_property
    def near_singular(self) -> np.ndarray:
        """(n,) links with a non-zero semi-axis below ``NEAR_SINGULAR_RATIO · σ_max(J_n)``."""
        scale = self.ee_singular_values[..., :1, None]
        small = (self.singular_values > 0) & (self.singular_values < ns.NEAR_SINGULAR_RATIO * scale)
        return np.any(small, axis=-1)

    @property
    def ee_position(self) -> np.ndarray:
        return self.tips[..., -1, :]

    def ellipsoid(self, link: int, index: tuple[int, ...] = ()) -> ns.Ellipsoid:
        """The :class:`~avoidman.nullspace.Ellipsoid` of ``link`` (1-based), centred at 0.

        Args:
            link: 1-based link number.
            index: position in the batch, for batched analyses (an int for a 1-D batch).

        Raises:
            InputError: a bad link number, or an index that is not one position of the batch.
        """
        (link,) = check_links([link], self.robot.n)
        index = self._batch_index(index)
        rank = int(self.rank[(*index, link - 1)])
        return ns.Ellipsoid(
            radii=self.singular_values[(*index, link - 1)][:rank].copy(),
            rotation=self.axes[(*index, link - 1)].copy(),
            center=np.zeros(self.robot.m),
            kind=str(self.kind[(*index, link - 1)]),
        )

    def _batch_index(self, index) -> tuple[int, ...]:
        """``index`` as one position of the batch (shape ``rank.shape[:-1]``)."""
        batch = self.rank.shape[:-1]
        position = (index,) if isinstance(index, (int, np.integer)) else index
        ok = isinstance(position, tuple) and len(position) == len(batch)
        ok = ok and all(
            isinstance(k, (int, np.integer)) and not isinstance(k, bool) and -b <= k < b
            for k, b in zip(position, batch, strict=False)
        )
        if not ok:
            what = f"a position in the batch of shape {batch}" if batch else "() (no batch)"
            raise InputError(f"must be {what}, got {shown(index)}", name="index")
        return tuple(int(k) for k in position)


def _from_stage(robot, q, stage, tips, jacobians, rtol) -> AvoidanceAnalysis:
    tolerance = stage.tolerance
    # ᵅM_n = J_n P = 0 identically (P projects into the null space of J_n): its ellipsoid is
    # "none" by definition, so only links 1..n-1 are decomposed; the computed ᵅM_n stays in M.
    sigma, axes, rank, _ = ns.avoidance_ellipsoids(
        stage.matrices[..., :-1, :, :], tolerance[..., None]
    )
    batch, m = stage.matrices.shape[:-3], robot.m
    sigma = np.concatenate([sigma, np.zeros((*batch, 1, m))], axis=-2)
    axes = np.concatenate([axes, np.broadcast_to(np.eye(m), (*batch, 1, m, m))], axis=-3)
    rank = np.concatenate([rank, np.zeros((*batch, 1), dtype=rank.dtype)], axis=-1)
    return AvoidanceAnalysis(
        robot=robot,
        q=q.copy(),
        M=stage.matrices,
        rank=rank,
        singular_values=sigma,
        axes=axes,
        volume=ns.ellipsoid_measure(sigma, rank),
        tips=tips,
        jacobians=jacobians,
        projector=stage.projector,
        tolerance=tolerance,
        ee_singular_values=stage.ee_singular_values,
        rtol=rtol,
        done=stage.done,
    )


def _warn_if_singular(stage: ns.AvoidanceStage) -> None:
    sigma, tolerance = stage.ee_singular_values, stage.tolerance
    smallest, largest = sigma[..., -1], sigma[..., 0]
    singular = smallest <= tolerance
    near = ~singular & (smallest < ns.NEAR_SINGULAR_RATIO * largest)
    if np.any(singular) or np.any(near):
        _singularity_warning(int(singular.sum()), int(near.sum()), singular.size)


def _singularity_warning(singular: int, near: int, total: int, stacklevel: int = 4) -> None:
    """Warn of singular and near-singular EE Jacobians; ``stacklevel`` 4 names the caller of a
    public function that called the caller of this one."""
    warnings.warn(
        f"end-effector Jacobian singular in {singular} and near-singular "
        f"(σ_min/σ_max < {ns.NEAR_SINGULAR_RATIO:g}) in {near} of {total} "
        "configuration(s): the null-space projector is ill-conditioned there",
        SingularityWarning,
        stacklevel=stacklevel,
    )


#: Fields of :class:`AvoidanceAnalysis` filled by the compiled kernel, by its output names.
_COMPILED_FIELDS = {
    "tips": "tips",
    "jacobians": "jacobians",
    "M": "matrices",
    "projector": "projector",
    "singular_values": "sigma",
    "axes": "axes",
    "rank": "rank",
    "volume": "volume",
    "ee_singular_values": "ee_sigma",
    "tolerance": "tolerance",
}


#: The fields of a single compiled result (:func:`avoidman.engine.calls.single_analysis`):
#: output names, and the slots set per call.
_SINGLE_FIELDS = {
    **{name: key for name, key in _COMPILED_FIELDS.items() if name != "tolerance"},
    **dict.fromkeys(("robot", "rtol", "tolerance")),
    "done": (),
}


def _check_out(out, robot: Robot, q: np.ndarray) -> AvoidanceAnalysis:
    if not isinstance(out, AvoidanceAnalysis) or out.done:
        raise InputError(
            "out must be an AvoidanceAnalysis returned by analyze (a first analysis), got "
            f"{type(out).__name__}",
            name="out",
        )
    if out.robot is not robot or out.q.shape != q.shape:
        raise InputError(
            f"out holds an analysis of {out.robot.name!r} with q of shape {out.q.shape}; this "
            f"call is for {robot.name!r} with q of shape {q.shape}",
            name="out",
        )
    for name in ("kind", "part_non_singular", "all_non_singular", "stoppable", "ee_rank"):
        out.__dict__.pop(name, None)  # cached properties of the previous contents
    return out


def _compiled_analysis(robot: Robot, q: np.ndarray, rtol: float, out) -> AvoidanceAnalysis:
    flat = np.ascontiguousarray(q).reshape(-1, robot.n)
    buffers = None if out is None else out.__dict__.get("_buffers")
    buffers = engine.dispatch.kernels().analyze(robot, flat, rtol, ns.NEAR_SINGULAR_RATIO, buffers)
    flags = buffers["flags"]
    if flags.any():
        singular = int(np.count_nonzero(flags == 1))
        _singularity_warning(singular, int(np.count_nonzero(flags)) - singular, flags.size)
    if out is not None and "_buffers" in out.__dict__:
        np.copyto(out.q, q)
        out.rtol = rtol
        if not q.shape[:-1]:  # one configuration: its tolerance is a scalar, not a view
            out.tolerance = buffers["tolerance"][0]
        return out
    batch = q.shape[:-1]
    if batch:
        fields = {
            name: buffers[key].reshape(batch + buffers[key].shape[1:])
            for name, key in _COMPILED_FIELDS.items()
        }
    else:  # views of the single row
        fields = {name: buffers[key][0] for name, key in _COMPILED_FIELDS.items()}
    if out is not None:  # an analysis of the numpy engine: it takes these arrays
        _refill(out, q, rtol, fields)
        out.__dict__["_buffers"] = buffers
        return out
    result = AvoidanceAnalysis(robot=robot, q=q.copy(), rtol=rtol, **fields)
    result.__dict__["_buffers"] = buffers
    return result


_FLOAT = np.dtype(np.float64)
# (bound once: the single-configuration path reads them on every call)
_DEFAULT_RTOL = ns.DEFAULT_RTOL
_NEAR_SINGULAR_RATIO = ns.NEAR_SINGULAR_RATIO
_compiled = engine.compiled


def _check_flag(robot: Robot, q: np.ndarray, flag: int, stacklevel: int) -> None:
    """Raise for a non-finite configuration, warn for a (near-)singular one (``stacklevel``:
    :func:`warnings.warn`'s, counted from :func:`_singularity_warning`)."""
    if flag:
        if flag == engine.dispatch.kernels().NOT_FINITE:
            robot.check_q(q)  # raises, naming the entry
        _singularity_warning(int(flag == 1), int(flag != 1), 1, stacklevel)


#: Per robot (by ``id``; an entry goes with its robot): the compiled call of one configuration
#: (:func:`avoidman.engine.calls.single_analysis`).
_single_runs: dict[int, Callable] = {}


def _compiled_single(robot: Robot, q: np.ndarray, rtol: float, out) -> AvoidanceAnalysis:
    """The compiled analysis of one plain configuration, in reused output arrays (see
    :class:`avoidman.engine.workspace.Workspace`), or into ``out``'s."""
    if rtol is not ns.DEFAULT_RTOL:
        rtol = ns.check_rtol(rtol)
    kernels = engine.dispatch.kernels()
    if out is not None:
        out = _check_out(out, robot, q)
        if "_buffers" not in out.__dict__:  # an analysis of the numpy engine
            return _compiled_analysis(robot, robot.check_q(q), rtol, out)
        outputs = out.__dict__["_buffers"]
        row = q.reshape(1, robot.n) if q.flags.c_contiguous else q.reshape(1, robot.n).copy()
        kernels.analyze(robot, row, float(rtol), ns.NEAR_SINGULAR_RATIO, outputs)
        _check_flag(robot, q, outputs["flags"][0], 5)
        np.copyto(out.q, q)
        out.rtol = rtol
        out.tolerance = outputs["tolerance"][0]
        return out
    run = _single_runs.get(id(robot))
    if run is None:
        run = _single_runs[id(robot)] = kernels.single_analysis(
            robot, _SINGLE_FIELDS, AvoidanceAnalysis
        )
        weakref.finalize(robot, _single_runs.pop, id(robot), None)
    result, flag = run(robot, q, float(rtol), ns.NEAR_SINGULAR_RATIO)
    _check_flag(robot, q, flag, 5)
    return result


def analyze(robot: Robot, q, rtol: float = ns.DEFAULT_RTOL, out=None) -> AvoidanceAnalysis:
    """First avoidance analysis of every link at q (or at each configuration of a batch Q).

    .. math::

        {}^1M_i = J_i (I_n - J_n^+ J_n),\\qquad V_i = c_r \\prod_{j \\le r} \\sigma_{ij}

    (docs/theory.md §3, §4). Runs on the engine in force (:func:`avoidman.engine.active_engine`:
    compiled when numba is installed, ``AVOIDMAN_ENGINE=numpy`` forces the numpy reference);
    both give the same ranks and singular values to rounding.

    Args:
        robot: a loaded :class:`~avoidman.kinematics.Robot`.
        q: configuration (n,) or batch (B, n).
        rtol: relative rank tolerance (see :func:`avoidman.nullspace.rank_tolerance`).
        out: an analysis returned by an earlier call for this robot and this shape of q; its
            arrays are overwritten and it is returned (no new arrays for repeated calls).

    Returns:
        An :class:`AvoidanceAnalysis`.

    Raises:
        ValueError: q of the wrong shape or with NaN, a bad ``rtol``.
        InputError: ``out`` is not an analysis of this robot and shape.

    Warns:
        SingularityWarning: where the EE Jacobian is singular or near-singular.
    """
    run = _single_runs.get(id(robot))  # only a live robot that passed the checks has one
    if run is None and not (type(robot) is Robot and robot.m < robot.n):
        check_robot(robot).require_redundant()
    if type(q) is np.ndarray and q.dtype is _FLOAT and q.shape == (robot.n,) and _compiled():
        if run is not None and out is None and rtol is _DEFAULT_RTOL:  # a control loop's path
            result, flag = run(robot, q, rtol, _NEAR_SINGULAR_RATIO)
            if flag:  # (the kernel flags a NaN)
                _check_flag(robot, q, flag, 4)
            return result
        return _compiled_single(robot, q, rtol, out)
    q = robot.check_q(q)
    rtol = ns.check_rtol(rtol)
    if out is not None:
        out = _check_out(out, robot, q)
    if _compiled():
        return _compiled_analysis(robot, q, rtol, out)
    tips, jacobians = robot.kinematics(q)
    stage = ns.first_avoidance_matrices(jacobians, rtol)
    _warn_if_singular(stage)
    result = _from_stage(robot, q, stage, tips, jacobians, rtol)
    if out is None:
        return result
    _refill(out, q, rtol, {name: getattr(result, name) for name in _COMPILED_FIELDS})
    out.__dict__.pop("_buffers", None)
    return out


def _refill(out: AvoidanceAnalysis, q: np.ndarray, rtol: float, fields: dict) -> None:
    for name, value in fields.items():
        setattr(out, name, value)
    out.q = q.copy()
    out.rtol = rtol


def plural(
    robot: Robot, q, order: Sequence[int], rtol: float = ns.DEFAULT_RTOL
) -> list[AvoidanceAnalysis]:
    """Plural (prioritised) avoidance analyses for tasks on the links in ``order`` (1-based).

    .. math::

        {}^2M_j = J_j L_n (I - {}^1M_i^+ {}^1M_i),\\ \\dots

    Returns:
        ``len(order) + 1`` analyses: ``stages[0]`` is the first avoidance analysis, ``stages[k]``
        the (k+1)-th after the tasks on ``order[0..k-1]`` (a link whose task is done has rank 0).

    Raises:
        ValueError: a link number outside 1..n, or a repeated link.
    """
    order = check_links(order, robot.n, "order link")
    if len(set(order)) != len(order):
        raise InputError(f"order must not repeat a link, got {order}", name="order")
    check_robot(robot).require_redundant()
    q = robot.check_q(q)
    tips, jacobians = robot.kinematics(q)
    stages = ns.plural_avoidance_matrices(jacobians, order, rtol)
    _warn_if_singular(stages[0])
    return [_from_stage(robot, q, s, tips, jacobians, rtol) for s in stages]
