"""Distribution maps of ¹E, ¹E′ or ¹S over two free joints of a planar arm, and their peaks."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from tqdm.auto import tqdm

from .. import engine
from .. import nullspace as ns
from .._validation import (
    check_count,
    check_finite,
    check_nonnegative,
    check_positive,
    check_vector,
)
from ..errors import InputError, ResourceLimitError, UnreachableError, WrongTypeError
from ..indices.amsi import amsi_unchecked
from ..indices.checks import check_gain, check_weights, unit_factor
from ..indices.potential import check_scene
from ..indices.sv_sum import singular_value_sum_unchecked
from ..kinematics import Robot, check_robot
from .planar_ik import planar_ik, planar_jacobians_from_tips

#: Index names a map can show, with the keyword arguments each one takes.
INDEX_OPTIONS = {
    "amsi": ("weights", "strict", "rtol"),
    "sv_sum": ("weights", "rtol"),
    "amsip": ("ke", "ku", "weights", "strict", "rtol"),
}

#: Elbow branches: ``"+"`` (last joint ≥ 0), ``"-"``, or ``"best"`` (the better one per cell).
BRANCHES = {"+": 1, "-": -1, "best": 0}
#: Most grid points per joint (step_deg = 0.1°): a map holds their square of index values.
MAX_GRID_POINTS = 3600

#: Grid cells evaluated per batch (measured: large enough to amortise numpy's per-call cost,
#: small enough that the temporaries stay in cache).
CHUNK = 4096


@dataclass(frozen=True)
class Peak:
    """One local maximum of a distribution map.

    Attributes:
        value: the index at the peak.
        index: grid index (i, j).
        angles: the two grid joints' angles, radians.
        q: the full configuration (n,) at the peak.
        branch: elbow branch of the last joint there (+1 or −1).
    """

    value: float
    index: tuple[int, int]
    angles: tuple[float, float]
    q: np.ndarray
    branch: int

    def __repr__(self) -> str:
        degrees = ", ".join(f"{np.rad2deg(a):.1f}" for a in self.q)
        return (
            f"Peak(value={self.value:.6g}, index={self.index}, q_deg=[{degrees}], "
            f"branch={self.branch:+d})"
        )


@dataclass
class DistributionMap:
    """An index evaluated on a grid over two free joints, the EE held on one target (docs/theory.md §5).

    Attributes:
        robot: the planar robot.
        target: (2,) EE target, metres.
        index: ``"amsi"``, ``"sv_sum"`` or ``"amsip"``.
        joints: the two grid joints, 1-based.
        values: (N1, N2) the index; 0 where the target is unreachable. For ``"amsip"`` the
            reachable cells may be negative (near or inside an object), so 0 is not the minimum.
        angles: the two grid axes, radians in [0, 2π).
        reachable: (N1, N2) whether the last two links reach the target from that cell.
        branches: (N1, N2) the elbow branch (+1 / −1) each value was computed with (for
            ``branch="best"``, the branch that won; 0 where unreachable).
        free: (n − 2,) angles of the free joints that are not on the grid (radians).
        length_unit: metres per reporting unit of the values.
        terms: for ``"amsip"``, the maps of ¹E (``"E"``) and U (``"U"``) of the winning branch,
            with S = k_e E + k_u U; empty otherwise.
        options: the index keyword arguments used.
    """

    robot: Robot
    target: np.ndarray
    index: str
    joints: tuple[int, int]
    values: np.ndarray
    angles: tuple[np.ndarray, np.ndarray]
    reachable: np.ndarray
    branches: np.ndarray
    free: np.ndarray
    length_unit: float
    step_deg: float
    branch: str
    terms: dict[str, np.ndarray] = field(default_factory=dict)
    options: dict = field(default_factory=dict)

    @property
    def shape(self) -> tuple[int, int]:
        return self.values.shape

    def free_joints(self, i: int, j: int) -> np.ndarray:
        """Angles of joints 1 .. n − 2 at grid cell (i, j)."""
        free = self.free.copy()
        free[self.joints[0] - 1] = self.angles[0][i]
        free[self.joints[1] - 1] = self.angles[1][j]
        return free

    def configuration(self, i: int, j: int) -> np.ndarray:
        """The full configuration q (n,) at grid cell (i, j), EE on the target.

        The free joints are the grid angles (and :attr:`free`); the last two joints come from the
        closed-form IK :func:`~avoidman.optimize.planar_ik.planar_ik` with the branch that the
        cell's value was computed with (wrapped into [−π, π)).

        Raises:
            IndexError: (i, j) outside the grid.
            InputError: the cell is unreachable.
        """
        i, j = self._check_cell(i, j)
        if not self.reachable[i, j]:
            raise UnreachableError(
                f"cell ({i}, {j}) is unreachable: the last two links cannot put the EE on "
                f"{self.target.tolist()} from there (its value is 0)"
            )
        base = self.robot.tip_positions(np.zeros(self.robot.n))[0, :2]
        q, ok = planar_ik(
            self.robot.planar_lengths,
            self.free_joints(i, j),
            self.target - base,
            int(self.branches[i, j]),
        )
        if not ok:  # pragma: no cover - the map used the same reachability formula
            raise UnreachableError(f"planar_ik finds cell ({i}, {j}) unreachable at rounding level")
        return q

    def peaks(self, k: int = 4, min_separation_deg: float = 20.0) -> list[Peak]:
        """The k best local maxima, at least ``min_separation_deg`` apart on the torus.

        A local maximum is a reachable cell whose value is ≥ that of its 8 neighbours (the grid
        wraps around in both joints; unreachable neighbours do not count). Candidates are taken
        by decreasing value and kept if their wrapped distance
        ``√(Δ_1² + Δ_2²)`` (degrees, each Δ taken modulo 360) to every kept one is at least
        ``min_separation_deg``.

        Args:
            k: how many peaks at most.
            min_separation_deg: minimum distance between two peaks, degrees.

        Returns:
            Up to k :class:`Peak` objects, best first (fewer if the map has fewer maxima).
        """
        k = check_count(k, "k", minimum=1)
        min_separation_deg = check_nonnegative(min_separation_deg, "min_separation_deg", "degrees")
        values = np.where(self.reachable, self.values, -np.inf)
        maximum = self.reachable.copy()
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                if di or dj:
                    maximum &= values >= np.roll(values, (di, dj), axis=(0, 1))
        cells = np.argwhere(maximum)
        order = np.argsort(-values[maximum], kind="stable")
        degrees = [np.rad2deg(a) for a in self.angles]
        chosen: list[tuple[int, int]] = []
        for i, j in cells[order]:
            position = np.array([degrees[0][i], degrees[1][j]])
            far = True
            for ci, cj in chosen:
                delta = np.abs(position - [degrees[0][ci], degrees[1][cj]]) % 360.0
                delta = np.minimum(delta, 360.0 - delta)
                if math.hypot(*delta) < min_separation_deg:
                    far = False
                    break
            if far:
                chosen.append((int(i), int(j)))
                if len(chosen) == k:
                    break
        return [
            Peak(
                value=float(self.values[i, j]),
                index=(i, j),
                angles=(float(self.angles[0][i]), float(self.angles[1][j])),
                q=self.configuration(i, j),
                branch=int(self.branches[i, j]),
            )
            for i, j in chosen
        ]

    def _check_cell(self, i, j) -> tuple[int, int]:
        n1, n2 = self.values.shape
        if not (-n1 <= int(i) < n1 and -n2 <= int(j) < n2):
            raise IndexError(f"cell ({i}, {j}) is outside the {n1} x {n2} grid")
        return int(i) % n1, int(j) % n2

    def __repr__(self) -> str:
        n1, n2 = self.values.shape
        reach = 100.0 * self.reachable.mean()
        best = float(self.values[self.reachable].max()) if self.reachable.any() else 0.0
        return (
            f"DistributionMap(robot={self.robot.name!r}, index={self.index!r}, "
            f"target={self.target.tolist()}, joints={self.joints}, grid={n1}x{n2} at "
            f"{self.step_deg:g} deg, branch={self.branch!r}, reachable={reach:.1f}%, "
            f"max={best:.6g})"
        )


# ------------------------------------------------------------------------------------ planar


def planar_last_tip(start, target, lengths, branch):
    """Tip of link n − 1 from the start of link n − 1 and the EE target, without trigonometry.

    The closed-form two-link IK of :func:`~avoidman.optimize.planar_ik.two_link_ik` in vector
    form: with ``d = target − start``,

    .. math::

        \\cos q_b = \\frac{\\|d\\|^2 - l_a^2 - l_b^2}{2 l_a l_b},\\qquad
        p = \\text{start} + l_a R(-\\beta)\\, \\frac{d}{\\|d\\|},\\qquad
        (\\cos\\beta, \\sin\\beta) = \\frac{(l_a + l_b \\cos q_b,\\ l_b \\sin q_b)}{\\|d\\|}

    with ``sin q_b = branch · √(1 − cos² q_b)``. Reachability uses the very formula of
    ``two_link_ik`` (``|cos q_b| ≤ 1``), so the map and ``planar_ik`` agree cell by cell.

    Args:
        start: (B, 2) start of link n − 1.
        target: (2,) EE target (relative to the base).
        lengths: ``(l_a, l_b)`` of the last two links.
        branch: +1 or −1 (the sign of the last joint).

    Returns:
        ``(tip, ok)``: (B, 2) and (B,) bool.
    """
    l_a, l_b = lengths
    d = np.asarray(target) - start
    distance2 = np.einsum("...i,...i->...", d, d)
    cos_b = (distance2 - l_a**2 - l_b**2) / (2.0 * l_a * l_b)
    ok = np.abs(cos_b) <= 1.0
    cos_b = np.clip(cos_b, -1.0, 1.0)
    sin_b = branch * np.sqrt(1.0 - cos_b * cos_b)
    distance = np.sqrt(distance2)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(distance > 0, 1.0 / (distance * distance), 0.0)
    # R(−β) d / ‖d‖ · l_a, with cos β, sin β carrying a factor ‖d‖ (folded into ``scale``).
    along, across = (l_a + l_b * cos_b) * scale, (l_b * sin_b) * scale
    x = along * d[..., 0] + across * d[..., 1]
    y = along * d[..., 1] - across * d[..., 0]
    tip = start + l_a * np.stack([x, y], axis=-1)
    tip[distance == 0] = start[distance == 0] + [l_a, 0.0]  # planar_ik's atan2(0, 0) = 0
    return tip, ok


def _chain_points(lengths: np.ndarray, free: np.ndarray) -> np.ndarray:
    """Base and tips of the first k links, (B, k + 1, 2), for free joint angles (B, k).

    The arithmetic of :func:`~avoidman.optimize.planar_ik.planar_chain_points` (the same sums in
    the same order, so the same floats) written column by column, which is several times faster
    on long batches than cumulative sums over a short last axis.
    """
    points = np.zeros((free.shape[0], lengths.size + 1, 2))
    theta = free[:, 0]
    for k in range(lengths.size):
        if k:
            theta = theta + free[:, k]
        points[:, k + 1, 0] = lengths[k] * np.cos(theta)
        points[:, k + 1, 1] = lengths[k] * np.sin(theta)
        if k:
            points[:, k + 1] += points[:, k]
    return points


# ------------------------------------------------------------------------------------ maps


def _check_planar(robot: Robot) -> np.ndarray:
    lengths = robot.planar_lengths
    if lengths is None or list(robot.task_rows) != [0, 1]:
        raise InputError(
            f"distribution_map needs a planar arm (joints about world z, links along x at q = 0) "
            f"with the task 'xy'; {robot.name!r} is not one (task {robot.task!r})"
        )
    return lengths


def _check_joints(joints, n: int) -> tuple[int, int]:
    try:
        pair = tuple(joints)
    except TypeError as error:
        raise InputError(f"joints must be two joint numbers, got {joints!r}") from error
    if len(pair) != 2:
        raise InputError(f"joints must be two joint numbers, got {joints!r}")
    for joint in pair:
        if isinstance(joint, bool) or not isinstance(joint, (int, np.integer)):
            raise InputError(f"joints are 1-based integers, got {joints!r}")
        if not 1 <= joint <= n - 2:
            raise InputError(
                f"joint {joint} is not free: the grid runs over free joints 1..{n - 2} (joints "
                f"{n - 1} and {n} are solved by IK), got joints={pair}"
            )
    if pair[0] == pair[1]:
        raise InputError(f"joints must be two different joints, got {pair}")
    return int(pair[0]), int(pair[1])


def _check_fixed(fixed, n: int, joints: tuple[int, int]) -> np.ndarray:
    """Angles of the free joints off the grid: None (zeros), a mapping or a sequence."""
    free = np.zeros(n - 2)
    if fixed is None:
        return free
    if isinstance(fixed, Mapping):
        for joint, angle in fixed.items():
            if isinstance(joint, bool) or not isinstance(joint, (int, np.integer)):
                raise InputError(f"fixed keys are 1-based joint numbers, got {joint!r}")
            if not 1 <= joint <= n - 2 or joint in joints:
                raise InputError(
                    f"fixed joint {joint} must be a free joint off the grid, one of "
                    f"{[k for k in range(1, n - 1) if k not in joints]}"
                )
            free[joint - 1] = float(angle)
        return check_finite(free, "fixed")
    values = check_vector(fixed, n - 2, "fixed")
    if values.ndim != 1:
        raise InputError(f"fixed must have shape ({n - 2},), got shape {values.shape}")
    return values.copy()


def _check_index_options(index: str, scene, options: dict, n: int) -> dict:
    if index not in INDEX_OPTIONS:
        raise InputError(f"unknown index {index!r}; choose one of {sorted(INDEX_OPTIONS)}")
    unknown = sorted(set(options) - set(INDEX_OPTIONS[index]))
    if unknown:
        raise WrongTypeError(
            f"index {index!r} takes the options {list(INDEX_OPTIONS[index])}, got {unknown}"
        )
    checked = {
        "weights": check_weights(options.get("weights"), n),
        "rtol": float(options.get("rtol", ns.DEFAULT_RTOL)),
        "strict": bool(options.get("strict", False)),
    }
    ns.rank_tolerance(1.0, (1, 1), checked["rtol"])  # validates rtol
    if index == "amsip":
        if scene is None:
            raise InputError("index 'amsip' needs a scene (working objects and potential shells)")
        check_scene(scene)
        checked["ke"] = check_gain(options.get("ke", 1.0), "ke")
        checked["ku"] = check_gain(options.get("ku", 1.0), "ku")
    return checked


def _grid(step_deg: float) -> np.ndarray:
    step = check_positive(step_deg, "step_deg", "degrees")
    if step > 180:
        raise InputError(f"step_deg must be in (0, 180] degrees, got {step_deg!r}", name="step_deg")
    count = round(360.0 / step)
    if abs(count * step - 360.0) > 1e-9 * 360.0:
        raise InputError(f"step_deg must divide 360 evenly, got {step_deg!r}", name="step_deg")
    if count > MAX_GRID_POINTS:
        raise ResourceLimitError("grid points per joint (360 / step_deg)", count, MAX_GRID_POINTS)
    return np.deg2rad(np.arange(count) * step)


def distribution_map(
    robot: Robot,
    target,
    index: str = "amsi",
    scene=None,
    joints: Sequence[int] = (1, 2),
    step_deg: float = 1.0,
    branch: str = "+",
    length_unit: float = 1.0,
    fixed=None,
    progress: bool = True,
    **index_kwargs,
) -> DistributionMap:
    """An index over a grid of two free joints of a planar arm with the EE on ``target``.

    For every cell the free joints are set, the last two joints are solved in closed form so
    that the EE sits on the target, and the index is evaluated (docs/theory.md §5):

    .. math::

        \\mathcal{M}[i, j] = \\begin{cases}
            I\\big(q(\\theta_i, \\theta_j)\\big) & \\text{the last two links reach the target} \\\\
            0 & \\text{otherwise}\\end{cases},\\qquad I \\in \\{{}^1E,\\ {}^1E',\\ {}^1S\\}

    Cells are evaluated in batches of :data:`CHUNK`; tips and Jacobians come from closed-form
    planar kinematics (the same as the robot's, an order of magnitude faster than the general
    chain), and the indices from the shared array layer of :mod:`avoidman.indices`.

    Args:
        robot: a planar arm with the task ``"xy"`` (e.g. ``load_robot("planar", lengths=...)``).
        target: (2,) EE target, metres (SI, whatever ``length_unit`` is).
        index: ``"amsi"`` (¹E), ``"sv_sum"`` (¹E′) or ``"amsip"`` (¹S, needs ``scene``).
        scene: an :class:`avoidman.scene.Scene` for ``"amsip"``.
        joints: the two grid joints, 1-based, among the free joints 1..n − 2.
        step_deg: grid step; each axis covers [0°, 360°) and 360 must be a multiple of it.
        branch: ``"+"`` (last joint ≥ 0), ``"-"``, or ``"best"`` (both, the larger value per
            cell; :attr:`DistributionMap.branches` says which won).
        length_unit: metres per reporting unit of the index (0.01: centimetres).
        fixed: the other free joints for n > 4: a mapping {joint: angle} or a sequence of
            n − 2 angles (entries of the grid joints ignored); zeros by default. Radians.
        progress: show a progress bar (tqdm) over the batches.
        **index_kwargs: the index's options: ``weights``, ``strict``, ``rtol`` (amsi);
            ``weights``, ``rtol`` (sv_sum); ``ke``, ``ku``, ``weights``, ``strict``, ``rtol``
            (amsip).

    Returns:
        A :class:`DistributionMap`.

    Raises:
        InputError: a non-planar robot, a target that is not two finite numbers, grid joints that
            are not free, an unknown index or branch, ``"amsip"`` without a scene, a bad step.
        WrongTypeError: an option the index does not take.
    """
    robot = check_robot(robot)
    lengths = _check_planar(robot)
    n = robot.n
    target = check_vector(target, 2, "target")
    if target.ndim != 1:
        raise InputError(f"target must have shape (2,), got shape {target.shape}")
    if index not in INDEX_OPTIONS:
        raise InputError(f"unknown index {index!r}; choose one of {sorted(INDEX_OPTIONS)}")
    if branch not in BRANCHES:
        raise InputError(f"branch must be one of {list(BRANCHES)}, got {branch!r}")
    joints = _check_joints(joints, n)
    free = _check_fixed(fixed, n, joints)
    options = _check_index_options(index, scene, dict(index_kwargs), n)
    unit_factor(length_unit, robot.task_rows)
    length_unit = float(length_unit)
    axis = _grid(step_deg)

    base = robot.tip_positions(np.zeros(n))[0]
    relative = target - base[:2]
    grid = np.broadcast_to(free, (axis.size, axis.size, n - 2)).copy()
    grid[:, :, joints[0] - 1] = axis[:, None]
    grid[:, :, joints[1] - 1] = axis[None, :]
    grid = grid.reshape(-1, n - 2)

    total = grid.shape[0]
    values = np.zeros(total)
    reachable = np.zeros(total, dtype=bool)
    branches = np.zeros(total, dtype=np.int8)
    terms = {"E": np.zeros(total), "U": np.zeros(total)} if index == "amsip" else {}
    tried = (1, -1) if branch == "best" else (BRANCHES[branch],)
    evaluate = _evaluator(index, scene, options, length_unit)

    cells_of = _compiled_cells(index, scene, options, length_unit, lengths, relative, base)
    if cells_of is None:

        def cells_of(grid_part, sign):
            rows, chain = _cell_chain(lengths, grid_part, relative, sign)
            if rows.size == 0:
                return rows, ()
            return rows, evaluate(chain, base)

    starts = range(0, total, CHUNK)
    for start in tqdm(starts, disable=not progress, desc=f"{index} map", unit="batch", leave=False):
        grid_part = grid[start : start + CHUNK]
        best = None
        for sign in tried:
            rows, result = cells_of(grid_part, sign)
            if rows.size == 0:
                break
            if best is None:
                best = (rows, result, np.full(rows.size, sign, dtype=np.int8))
            else:
                better = result[0] > best[1][0]
                best = (
                    rows,
                    tuple(
                        np.where(better, new, old) for new, old in zip(result, best[1], strict=True)
                    ),
                    np.where(better, np.int8(sign), best[2]),
                )
        if best is None:
            continue
        rows, result, signs = best
        index_rows = start + rows
        values[index_rows] = result[0]
        reachable[index_rows] = True
        branches[index_rows] = signs
        if terms:
            terms["E"][index_rows] = result[1]
            terms["U"][index_rows] = result[2]

    shape = (axis.size, axis.size)
    return DistributionMap(
        robot=robot,
        target=target.copy(),
        index=index,
        joints=joints,
        values=values.reshape(shape),
        angles=(axis.copy(), axis.copy()),
        reachable=reachable.reshape(shape),
        branches=branches.reshape(shape),
        free=free,
        length_unit=length_unit,
        step_deg=float(step_deg),
        branch=branch,
        terms={name: term.reshape(shape) for name, term in terms.items()},
        options={key: value for key, value in options.items() if key in index_kwargs},
    )


def _compiled_cells(index, scene, options, length_unit, lengths, relative, base):
    """Cells computed end to end by the compiled kernel (``None``: the numpy engine, ¹E′, or a
    scene the kernel does not take), as ``cells(grid, sign) -> (rows, (value, *terms))``."""
    if index not in ("amsi", "amsip") or not engine.compiled():
        return None
    calls = engine.dispatch.kernels()
    if index == "amsip" and calls.packed_scene(scene) is None:
        return None
    gains = (options["ke"], options["ku"]) if index == "amsip" else (1.0, 0.0)

    def cells(grid_part, sign):
        values, energy, potential, ok = calls.planar_map(
            grid_part,
            lengths,
            relative,
            sign,
            base,
            options["weights"],
            length_unit,
            options["strict"],
            options["rtol"],
            scene if index == "amsip" else None,
            *gains,
        )
        rows = np.flatnonzero(ok)
        if index == "amsi":
            return rows, (values[rows],)
        # the kernel's U holds the links that cross an object between their sample points too
        return rows, (values[rows], energy[rows], potential[rows])

    return cells


def _cell_chain(lengths, grid_part, relative, sign) -> tuple[np.ndarray, np.ndarray]:
    """The reachable cells of a grid part and their chains (b, n + 1, 2), relative to the base."""
    n = len(lengths)
    points = _chain_points(lengths[:-2], grid_part)
    tip, ok = planar_last_tip(points[:, -1, :], relative, tuple(lengths[-2:]), sign)
    rows = np.flatnonzero(ok)
    chain = np.empty((rows.size, n + 1, 2))
    chain[:, : n - 1] = points[rows]
    chain[:, n - 1] = tip[rows]
    chain[:, n] = relative
    return rows, chain


def _evaluator(index: str, scene, options: dict, length_unit: float):
    """A function of planar points (b, n + 1, 2) (relative to the base) → (value, *terms)."""
    weights, rtol, strict = options["weights"], options["rtol"], options["strict"]

    def amsi(chain, base):
        return (
            amsi_unchecked(planar_jacobians_from_tips(chain), weights, length_unit, strict, rtol),
        )

    def sv_sum(chain, base):
        jacobians = planar_jacobians_from_tips(chain)
        return (singular_value_sum_unchecked(jacobians, weights, length_unit, rtol),)

    def amsip(chain, base):
        energy = amsi_unchecked(
            planar_jacobians_from_tips(chain), weights, length_unit, strict, rtol
        )
        tips = np.empty((*chain.shape[:-1], 3))
        tips[..., :2] = chain + base[:2]
        tips[..., 2] = base[2]
        potential = engine.potential(scene, tips)
        return options["ke"] * energy + options["ku"] * potential, energy, potential

    return {"amsi": amsi, "sv_sum": sv_sum, "amsip": amsip}[index]
