"""Baselines: what a robotics user would write or use instead of avoidman, written plainly.

- :class:`PinocchioLoop`: per configuration, ``computeJointJacobians`` + ``getFrameJacobian`` of
  every link tip, ``numpy.linalg.pinv`` for the projector, ``numpy.linalg.svd`` of every ¹M_i.
- :class:`RTBLoop`: the same analysis on Robotics Toolbox for Python (``roboticstoolbox-python``,
  the optional ``bench`` extra): a DH model per arm, ``jacob0`` of the sub-chain that ends at each
  link tip, numpy for the rest. ``engine="dh"`` calls ``DHRobot.jacob0`` (Python), ``"ets"`` the
  C-accelerated ``ETS.jacob0`` of the same chain.
- :func:`numpy_map` and :func:`loop_map_cells`: the AMSIP map with numpy alone over all cells at
  once, and one cell at a time.
- :class:`LoopGA`: a 1-step GA whose individuals are decoded and scored one at a time.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import gamma, pi
from typing import ClassVar

import numpy as np
import pinocchio as pin

from .._validation import check_choice
from ..kinematics import Robot
from ..nullspace import DEFAULT_RTOL
from ..optimize.parametrization import Parametrization
from ..optimize.planar_ik import planar_ik, wrap_angle


class BaselineUnavailable(RuntimeError):
    """A baseline cannot run here (a package is missing, or no model of this robot)."""


# ------------------------------------------------------------------------------------ analysis


@dataclass
class PlainAnalysis:
    """What every analysis implementation returns for one configuration."""

    M: np.ndarray  # (n, m, n)
    rank: np.ndarray  # (n,)
    singular_values: np.ndarray  # (n, m)
    volume: np.ndarray  # (n,)
    axes: np.ndarray | None = None  # (n, m, m), when asked for


def _ball(r: int) -> float:
    return pi ** (r / 2) / gamma(r / 2 + 1) if r else 0.0


_BALL = np.array([_ball(r) for r in range(7)])


def plain_avoidance(
    jacobians: np.ndarray, rtol: float = DEFAULT_RTOL, stacked: bool = False, axes: bool = False
) -> PlainAnalysis:
    """First avoidance analysis of one configuration with numpy's pinv and svd.

    ¹M_i = J_i (I − J_n⁺ J_n) for every link; singular values below
    ``rtol · max(m, n) · σ_max(J_n)`` count as zero (avoidman's documented rank rule); ranks;
    V_i = c_r σ_1 ⋯ σ_r. ¹M_n = 0 identically, so link n is not decomposed (as in avoidman).

    Args:
        jacobians: J_1 .. J_n of one configuration, (n, m, n).
        rtol: relative rank tolerance.
        stacked: one ``numpy.linalg.svd`` call on the stack of ¹M_1 .. ¹M_{n−1} instead of one
            call per link.
        axes: also compute the left singular vectors (the ellipsoid axes; per-link only).
    """
    n, m, _ = jacobians.shape
    ee = jacobians[-1]
    tolerance = rtol * max(m, n) * np.linalg.svd(ee, compute_uv=False)[0]
    projector = np.eye(n) - np.linalg.pinv(ee) @ ee
    matrices = jacobians @ projector
    sigma = np.zeros((n, m))
    rank = np.zeros(n, dtype=int)
    volume = np.zeros(n)
    if stacked and not axes:
        s = np.linalg.svd(matrices[:-1], compute_uv=False)
        kept = s > tolerance
        sigma[:-1] = np.where(kept, s, 0.0)
        rank[:-1] = kept.sum(axis=-1)
        volume[:-1] = _BALL[rank[:-1]] * np.prod(np.where(kept, s, 1.0), axis=-1)
        return PlainAnalysis(matrices, rank, sigma, volume)
    u = np.zeros((n, m, m)) if axes else None
    for i in range(n - 1):
        if axes:
            u[i], s, _ = np.linalg.svd(matrices[i])
        else:
            s = np.linalg.svd(matrices[i], compute_uv=False)
        kept = s > tolerance
        r = int(kept.sum())
        sigma[i] = np.where(kept, s, 0.0)
        rank[i] = r
        volume[i] = _BALL[r] * float(np.prod(s[:r]))
    if axes:
        u[-1] = np.eye(m)
    return PlainAnalysis(matrices, rank, sigma, volume, u)


class PinocchioLoop:
    """The analysis one configuration at a time with Pinocchio and numpy (no avoidman code).

    Per configuration: ``computeJointJacobians``, ``updateFramePlacements``,
    ``getFrameJacobian(LOCAL_WORLD_ALIGNED)`` of every tip frame, then :func:`plain_avoidance`
    (σ, ranks and V_i; ``numpy.linalg.pinv`` and ``numpy.linalg.svd``).

    Args:
        robot: the arm; only its Pinocchio model, tip frames and task rows are used.
        stacked: one svd call per configuration on the stack of ¹M_i, instead of one per link.
    """

    def __init__(self, robot: Robot, stacked: bool = False) -> None:
        self.robot = robot
        self.stacked = stacked
        self.name = "Pinocchio loop, stacked svd" if stacked else "Pinocchio loop"
        self.model = robot.model
        self.data = robot.model.createData()
        self.frames = [self.model.getFrameId(f"avoidman_tip_{i}") for i in range(1, robot.n + 1)]
        self.rows = robot.task_rows
        self.columns = np.array([self.model.joints[k].idx_v for k in range(1, robot.n + 1)])

    def prepare(self, configurations: np.ndarray) -> np.ndarray:
        """Pinocchio configuration vectors (cos/sin for continuous joints), outside the timing."""
        return self.robot.to_pinocchio(configurations)

    def jacobians(self, q_pin: np.ndarray) -> np.ndarray:
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q_pin)
        pin.updateFramePlacements(model, data)
        world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        return np.array(
            [
                pin.getFrameJacobian(model, data, f, world)[self.rows][:, self.columns]
                for f in self.frames
            ]
        )

    def run(self, prepared: np.ndarray) -> list[PlainAnalysis]:
        return [plain_avoidance(self.jacobians(q), stacked=self.stacked) for q in prepared]


def pinocchio_loop_singular_values(robot: Robot, configurations: np.ndarray) -> np.ndarray:
    """(B, n, m) singular values of the Pinocchio loop (for scripts and checks)."""
    loop = PinocchioLoop(robot)
    return np.array([a.singular_values for a in loop.run(loop.prepare(configurations))])


# ------------------------------------------------------------------------------------ RTB

#: Flange to ``panda_hand_tcp`` along the flange's z axis (example-robot-data's Panda URDF).
PANDA_TCP = 0.1034


def _rtb():
    try:
        import roboticstoolbox as rtb
        from spatialmath import SE3
    except ImportError as error:
        raise BaselineUnavailable(
            f"roboticstoolbox-python is not installed ({error}); "
            "pip install 'avoidman[bench]' to add this baseline"
        ) from error
    return rtb, SE3


def pa10_dh_parameters() -> list[tuple[float, float]]:
    """(d, α) of the PA10-7C, standard DH, all a = 0 (shared/reference/pa10.md)."""
    d = (0.317, 0.0, 0.450, 0.0, 0.480, 0.0, 0.070)
    alpha = np.deg2rad([-90.0, 90.0, -90.0, 90.0, -90.0, 90.0, 0.0])
    return list(zip(d, alpha, strict=True))


def rtb_tip_chains(robot: Robot):
    """One RTB ``DHRobot`` per avoidman link tip, with the Jacobian columns it supplies.

    Where the DH frames sit, and which one each avoidman tip uses:

    - PA10 (standard DH from reference/pa10.md): frame k's origin is where joint k + 1's axis
      meets the common normal, so frames 1, 2 sit at the shoulder, 3, 4 at the elbow, 5, 6 at
      the wrist and 7 at the flange. avoidman's tips of links 1..5 are the origins of joints
      2..6, i.e. DH frames 1..5; the tip of link 6 is the flange (W2's origin, pa10.md), which
      is DH frame 7, not frame 6 (the wrist), so link 6 uses the 7-joint chain with joint 7's
      column dropped (zero anyway: W2's axis passes through the flange); link 7 (EE) frame 7.
    - Panda (RTB's modified-DH model, ``rtb.models.DH.Panda``): modified-DH frame k sits on
      joint k, so the tip of link i (the origin of joint i + 1) is frame i + 1, for i ≤ 5; the
      origin of joint 7 lies d_7 = 0.107 m before frame 7 (the flange) along its z axis, and the
      EE (``panda_hand_tcp``) 0.1034 m after it: tools ``Tz(−0.107)`` and ``Tz(0.1034)`` on the
      7-joint chain (RTB's own tool is 0.103 m).
    - planar arms (a_k = link lengths, α = d = 0): frame k is the tip of link k.

    Returns:
        A list of n ``(chain, joints)``: J_i = ``chain.jacob0(q[:joints])[rows, :i]``.

    Raises:
        BaselineUnavailable: RTB missing, no model for this robot, or the chains' end points
            do not coincide with avoidman's tips (checked at random configurations).
    """
    rtb, SE3 = _rtb()
    n = robot.n
    if robot.name == "pa10":

        def links(k):
            return [rtb.RevoluteDH(d=d, alpha=a) for d, a in pa10_dh_parameters()[:k]]

        plan = [(i, None) for i in range(1, 6)] + [(7, None), (7, None)]
    elif robot.name == "panda":
        reference = rtb.models.DH.Panda()
        params = [(L.a, L.alpha, L.d, L.offset) for L in reference.links]

        def links(k):
            return [rtb.RevoluteMDH(a=a, alpha=al, d=d, offset=off) for a, al, d, off in params[:k]]

        d7 = params[6][2]
        plan = [(i + 1, None) for i in range(1, 6)] + [(7, SE3.Tz(-d7)), (7, SE3.Tz(PANDA_TCP))]
    elif robot.planar_lengths is not None:
        lengths = robot.planar_lengths

        def links(k):
            return [rtb.RevoluteDH(a=float(a)) for a in lengths[:k]]

        plan = [(i, None) for i in range(1, n + 1)]
    else:
        raise BaselineUnavailable(f"no Robotics Toolbox model of {robot.name!r} here")
    chains = []
    for joints, tool in plan:
        chain = rtb.DHRobot(links(joints), name=f"{robot.name}[:{joints}]")
        if tool is not None:
            chain.tool = tool
        chains.append((chain, joints))
    _check_tips(robot, chains)
    return chains


def _check_tips(robot: Robot, chains) -> None:
    for q in robot.random_configurations(5, seed=1):
        tips = robot.tip_positions(q)[1:]
        for i, (chain, joints) in enumerate(chains):
            error = np.linalg.norm(chain.fkine(q[:joints]).t - tips[i])
            if error > 1e-9:
                raise BaselineUnavailable(
                    f"the RTB chain of link {i + 1} of {robot.name!r} ends {error:.3g} m away "
                    "from avoidman's tip; the DH model does not match the URDF"
                )


class RTBLoop:
    """The analysis one configuration at a time on Robotics Toolbox for Python.

    Per configuration: ``jacob0`` of the sub-chain of every link tip (see
    :func:`rtb_tip_chains`), the task rows, then :func:`plain_avoidance` (numpy pinv and svd).

    Args:
        robot: the avoidman arm whose tips the chains must reproduce.
        engine: ``"dh"`` (``DHRobot.jacob0``, pure Python) or ``"ets"`` (``ETS.jacob0`` of the
            same chain, in C).
    """

    NAMES: ClassVar[dict[str, str]] = {
        "dh": "RTB DHRobot.jacob0 loop",
        "ets": "RTB ETS.jacob0 loop",
    }

    def __init__(self, robot: Robot, engine: str = "dh") -> None:
        check_choice(engine, self.NAMES, "engine")
        self.robot = robot
        self.engine = engine
        self.name = self.NAMES[engine]
        chains = rtb_tip_chains(robot)
        self.chains = [
            (chain.jacob0 if engine == "dh" else chain.ets().jacob0, joints)
            for chain, joints in chains
        ]
        self.rows = robot.task_rows

    def prepare(self, configurations: np.ndarray) -> np.ndarray:
        return np.asarray(configurations, dtype=float)

    def jacobians(self, q: np.ndarray) -> np.ndarray:
        n = self.robot.n
        out = np.zeros((n, self.rows.size, n))
        for i, (jacob0, joints) in enumerate(self.chains):
            out[i, :, : i + 1] = jacob0(q[:joints])[self.rows, : i + 1]
        return out

    def run(self, prepared: np.ndarray) -> list[PlainAnalysis]:
        return [plain_avoidance(self.jacobians(q)) for q in prepared]


# ------------------------------------------------------------------------------------ maps


def numpy_map(robot: Robot, scene, target, length_unit: float, step_deg: float = 1.0):
    """The AMSIP map ¹S = ¹E + U over (q1, q2) with numpy alone, all cells at once.

    Closed-form planar IK (branch +), kinematics and Jacobians as arrays, ``np.linalg.pinv`` of
    every J_n, ¹M_i = J_i (I − J_n⁺J_n), ``np.linalg.svd`` of every ¹M_i, the rank rule, V_i and
    ¹E, plus the same ``Scene.potential`` (the potential is not re-implemented, so the ratio
    compares the index). ``scene=None`` gives the ¹E map.

    Returns:
        (N, N) values, 0 where unreachable.
    """
    lengths = robot.planar_lengths
    target = np.asarray(target, dtype=float)
    axis = np.deg2rad(np.arange(0.0, 360.0, step_deg))
    free = np.stack(np.meshgrid(axis, axis, indexing="ij"), axis=-1).reshape(-1, 2)
    q, ok = planar_ik(lengths, free, target, 1)
    q = q[ok]
    theta = np.cumsum(q, axis=-1)
    steps = lengths * np.stack([np.cos(theta), np.sin(theta)], axis=-1).swapaxes(-1, -2)
    points = np.concatenate([np.zeros((len(q), 2, 1)), np.cumsum(steps, axis=-1)], axis=-1)
    points = points.swapaxes(-1, -2)  # (B, n + 1, 2)
    n = robot.n
    jac = np.zeros((len(q), n, 2, n))
    for i in range(n):
        for k in range(i + 1):
            jac[:, i, 0, k] = -(points[:, i + 1, 1] - points[:, k, 1])
            jac[:, i, 1, k] = points[:, i + 1, 0] - points[:, k, 0]
    ee = jac[:, -1]
    projector = np.eye(n) - np.linalg.pinv(ee) @ ee
    sigma = np.linalg.svd(jac @ projector[:, None], compute_uv=False)
    tolerance = DEFAULT_RTOL * max(2, n) * np.linalg.svd(ee, compute_uv=False)[:, 0]
    sigma = np.where(sigma > tolerance[:, None, None], sigma, 0.0) / length_unit
    rank = (sigma > 0).sum(axis=-1)
    volume = np.select(
        [rank == 2, rank == 1], [np.pi * sigma[..., 0] * sigma[..., 1], 2 * sigma[..., 0]], 0.0
    )
    values = np.zeros(len(free))
    values[ok] = volume[:, :-1].sum(axis=-1)
    if scene is not None:
        tips = np.concatenate([points, np.zeros((*points.shape[:-1], 1))], axis=-1)
        values[ok] += scene.potential(tips)
    return values.reshape(axis.size, axis.size)


def loop_map_cells(robot: Robot, scene, target, length_unit: float, angles) -> np.ndarray:
    """¹S at grid cells one configuration at a time: planar_ik, ``robot.jacobians``, numpy.

    Args:
        angles: (k, 2) values of (q1, q2) of the cells.

    Returns:
        (k,) values.
    """
    lengths = robot.planar_lengths
    target = np.asarray(target, dtype=float)
    n = robot.n
    out = []
    for free in np.asarray(angles, dtype=float):
        q, _ = planar_ik(lengths, free, target, 1)
        jac = robot.jacobians(q)
        ee = jac[-1]
        projector = np.eye(n) - np.linalg.pinv(ee) @ ee
        tolerance = DEFAULT_RTOL * max(2, n) * np.linalg.svd(ee, compute_uv=False)[0]
        energy = 0.0
        for link in range(n - 1):
            sigma = np.linalg.svd(jac[link] @ projector, compute_uv=False)
            sigma = sigma[sigma > tolerance] / length_unit
            energy += {2: np.pi * np.prod(sigma), 1: 2 * np.sum(sigma), 0: 0.0}[sigma.size]
        potential = float(scene.potential(robot.tip_positions(q))) if scene is not None else 0.0
        out.append(energy + potential)
    return np.array(out)


# ------------------------------------------------------------------------------------ GA


@dataclass
class LoopResult:
    """The best individual of a :class:`LoopGA` generation (what a controller reads)."""

    q: np.ndarray
    fitness: float
    ok: bool


class LoopGA:
    """A 1-step GA written plainly: every individual decoded and scored on its own.

    The same operators as :class:`~avoidman.optimize.ga.OneStepGA` (elite, tournaments of 3,
    blend crossover, log-uniform Gaussian mutation, immigrants), the same parametrization (Newton
    budget) and fitness (``avoidman.indices.amsip`` of one configuration, or ``amsi`` without a
    scene), but a Python loop over the population instead of one batched decode and one
    batched index call. ``step_many`` keeps one population per target, like the batched GA in
    multiple preview.
    """

    def __init__(
        self,
        robot: Robot,
        scene=None,
        fitness_kwargs=None,
        population: int = 32,
        elite: int = 2,
        immigrants: int = 2,
        seed: int = 0,
        initial_q=None,
        parametrization: Parametrization | None = None,
    ) -> None:
        from ..indices import amsi, amsip

        self.robot = robot
        self.par = parametrization or Parametrization(robot, max_iterations=8, restarts=0)
        kwargs = dict(fitness_kwargs or {})
        if scene is None:
            self.fitness = lambda q: float(amsi(robot, q, **kwargs))
        else:
            self.fitness = lambda q: float(amsip(robot, q, scene, **kwargs))
        self.population, self.elite, self.immigrants = population, elite, immigrants
        self.seed = seed
        self.initial_q = None if initial_q is None else np.atleast_2d(initial_q)
        self.slots: list[dict] = []

    def _new_slot(self, k: int) -> dict:
        rng = np.random.default_rng(self.seed + k)
        genes = self.par.random_genes(self.population, rng)
        warm = np.full((self.population, self.robot.n), np.nan)
        if self.initial_q is not None:
            count = len(self.initial_q)
            genes[:count] = self.par.normalize_genes(self.par.genes_of(self.initial_q))
            warm[:count] = self.initial_q
        return {"rng": rng, "genes": genes, "warm": warm}

    def step(self, target) -> LoopResult:
        return self.step_many(np.asarray(target, dtype=float)[None])[0]

    def step_many(self, targets) -> list[LoopResult]:
        targets = np.atleast_2d(np.asarray(targets, dtype=float))
        while len(self.slots) < len(targets):
            self.slots.append(self._new_slot(len(self.slots)))
        return [self._generation(slot, t) for slot, t in zip(self.slots, targets, strict=False)]

    def _generation(self, slot: dict, target: np.ndarray) -> LoopResult:
        size, n = self.population, self.robot.n
        q = np.full((size, n), np.nan)
        ok = np.zeros(size, dtype=bool)
        fitness = np.full(size, -np.inf)
        for i in range(size):
            warm = slot["warm"][i]
            q_i, ok_i = self.par.decode(
                slot["genes"][i], target, warm_start=warm if np.all(np.isfinite(warm)) else None
            )
            if ok_i:
                f = self.fitness(q_i)
                if np.isfinite(f):
                    q[i], ok[i], fitness[i] = q_i, True, f
        if ok.any():
            floor = min(0.0, fitness[ok].min()) - 1.0
            fitness[~ok] = floor
        best = int(np.argmax(fitness))
        result = LoopResult(q[best].copy(), float(fitness[best]), bool(ok[best]))
        slot["genes"], slot["warm"] = self._breed(slot["rng"], slot["genes"], q, fitness)
        return result

    def _breed(self, rng, genes, q, fitness, tournament=3, blend=0.3):
        par = self.par
        size, width = genes.shape
        elite = np.argsort(-fitness, kind="stable")[: self.elite]
        count = size - self.elite - self.immigrants
        entrants = rng.integers(0, size, size=(2 * count, tournament))
        winners = entrants[np.arange(2 * count), np.argmax(fitness[entrants], axis=1)]
        first, second = winners[:count], winners[count:]
        children = genes[first].copy()
        difference = genes[second] - children
        difference = np.where(par.gene_wraps, wrap_angle(difference), difference)
        crossing = rng.random((count, 1)) < 0.9
        u = rng.random((count, width)) * (1.0 + 2.0 * blend) - blend
        children = np.where(crossing, children + u * difference, children)
        mutate = rng.random((count, width)) < 0.5
        scale = 2.0 * 100.0 ** (-rng.random((count, 1)))
        children = children + mutate * scale * rng.standard_normal((count, width))
        new = np.concatenate([genes[elite], children, par.random_genes(self.immigrants, rng)])
        warm = np.concatenate([q[elite], q[first], np.full((self.immigrants, q.shape[1]), np.nan)])
        return par.normalize_genes(new), warm
