"""Stoppage of intermediate links near obstacles, one prioritised task per stopped link (docs/theory.md §3)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import nullspace as ns
from ..errors import InputError
from ..scene import Sphere
from .base import Command, ControlContext, Controller
from .registry import register_controller

#: Tasks whose rows are the coordinates of a tip position.
POSITION_TASKS = ("xy", "xyz")


@dataclass(frozen=True)
class StopEvent:
    """One change in what the controller does, as the judgement flow found it.

    Attributes:
        time: s.
        link: the link (1-based); 0 for events of the whole arm.
        kind: ``"stop"`` (the tip entered a zone and its stop task joined the chain),
            ``"release"`` (the tip left every zone: its stop was not realized fully),
            ``"unrealizable"`` (a stop task realized only partly or not at all),
            ``"exhausted"`` (no redundancy left after the stop tasks),
            ``"overspeed"`` (q̇ beyond the joint velocity limits: the EE task is near-singular
            for the links the stops leave free; the loop clips q̇ and the EE lags).
        detail: what happened, in words.
        rank: rank of the task's matrix ᵅM at its stage (-1 for arm events).
        status: the task's verdict (``"full"``, ``"partial"``, ``"none"``; ``""`` for arm
            events).
        redundancy: rank of the projector left after every stop task.
    """

    time: float
    link: int
    kind: str
    detail: str
    rank: int = -1
    status: str = ""
    redundancy: int = -1

    def as_dict(self) -> dict:
        return {
            "time_s": self.time,
            "link": self.link,
            "kind": self.kind,
            "detail": self.detail,
            "rank": self.rank,
            "status": self.status,
            "redundancy": self.redundancy,
        }

    def __repr__(self) -> str:
        return f"StopEvent(t={self.time:.3f}, link={self.link}, {self.kind}: {self.detail})"


@register_controller
class Stoppage(Controller):
    """Stop every intermediate link whose tip comes near an obstacle (docs/theory.md §3, §7).

    The tip of link i (1 ≤ i ≤ n − 1) is *stopped* when it enters a zone around an obstacle
    the camera sees: for a sphere (a circle in the plane of a planar arm) of centre c and
    radius r, ``‖p_i − c‖ < κ r`` (κ = ``factor``, 1.25 as published); for any other object,
    a signed distance below ``margin``. Each stop is one more prioritised task with the
    demanded tip velocity zero (plus ``K_h (p_i^{hold} − p_i)``, which holds the tip where it
    stopped against integration drift and is zero at the stop), realized after the EE task and
    the earlier stops through the plural chain (the judgement flow of
    :func:`avoidman.nullspace.realize`):

    .. math::

        \\dot q = J_n^+ \\dot r_{nd} + \\sum_{\\alpha} P_\\alpha\\,
            {}^\\alpha M_{i_\\alpha}^+ \\Delta^\\alpha \\dot r,\\qquad
        \\Delta^\\alpha \\dot r = \\dot r_{i_\\alpha d} - J_{i_\\alpha} \\dot q_{<\\alpha},\\qquad
        P_{\\alpha+1} = P_\\alpha (I - {}^\\alpha M_{i_\\alpha}^+ {}^\\alpha M_{i_\\alpha})

    with ṙ_nd = ṙ_d + K_p (r_d − r) the loop's EE law and P_1 = L_n. The tasks keep the
    order in which the tips entered. Every period each task gets a verdict — realized fully,
    partly (the tip moves with the residual) or not at all — and the controller logs the
    changes as :class:`StopEvent` records: a stop whose verdict is not ``"full"`` is
    *unrealizable* (e.g. a link beyond the last n − m, or any link once the stops have used
    the whole redundancy), and the moment the projector left after the stops has rank 0 it
    says *no redundancy left* (docs/theory.md §3: stopping links 1 … n − m in turn leaves
    none). A stopped tip that leaves every zone (only an unrealizable stop lets it move) is
    released.

    The command is the whole joint velocity (``Command(joint_velocity=q̇,
    add_task_law=False)``): each Δᵅṙ is measured against the EE term J_n⁺ ṙ_nd it is added
    to, so the controller computes that term itself and the verdicts describe exactly the q̇
    the loop applies; a null-space velocity would be re-projected, and the EE law re-evaluated,
    at other configurations inside the period, and a stopped tip would creep. The loop holds
    q̇ over the period and clips it into the joint limits (logged as saturated).

    Args:
        factor: κ, the zone radius around a sphere's centre in units of its radius.
        margin: the zone's width around any other object (m of signed distance).
        hold_gain: K_h (1/s) of the hold term; ``None`` uses the loop's K_p.

    Raises:
        InputError: a factor ≤ 1 (the zone would not contain the sphere's surface), a
            negative margin, or a negative hold gain; at :meth:`reset`, a task that is not a
            position task.
    """

    name = "stoppage"

    def __init__(self, factor: float = 1.25, margin: float = 0.05, hold_gain: float = 0.0) -> None:
        if not np.isfinite(factor) or factor <= 1.0:
            raise InputError(f"must be a number > 1, got {factor!r}", name="factor")
        if not np.isfinite(margin) or margin < 0.0:
            raise InputError(f"must be a number >= 0 (m), got {margin!r}", name="margin")
        if not np.isfinite(hold_gain) or hold_gain < 0.0:
            raise InputError(f"must be a number >= 0 (1/s), got {hold_gain!r}", name="hold_gain")
        self.factor = float(factor)
        self.margin = float(margin)
        self.hold_gain = float(hold_gain)
        self.order: list[int] = []
        self.events: list[StopEvent] = []

    def __repr__(self) -> str:
        return (
            f"Stoppage(factor={self.factor:g}, margin={self.margin:g}, stopped={self.order}, "
            f"events={len(self.events)})"
        )

    def reset(self, context: ControlContext) -> None:
        robot = context.robot
        if robot.task not in POSITION_TASKS:
            raise InputError(
                f"stopping a tip needs a position task ({', '.join(POSITION_TASKS)}); robot "
                f"{robot.name!r} has task {robot.task!r}",
                name="task",
            )
        super().reset(context)
        self._rows = list(robot.task_rows)
        self.order = []
        self.hold: dict[int, np.ndarray] = {}
        self.events = []
        self._status: dict[int, str] = {}
        self._exhausted = False
        self._overspeed = False
        self._speed_limit = np.asarray(robot.velocity_limit, dtype=float)
        self.history: list[dict] = []

    # ------------------------------------------------------------------ the zones
    def in_zone(self, tips: np.ndarray, scene) -> np.ndarray:
        """Which link tips (links 1 … n − 1) lie in some obstacle's zone, (n − 1,) bool.

        Args:
            tips: (n + 1, 3) base point and link tips.
            scene: the scene the camera sees (or ``None``).
        """
        points = tips[1:-1]
        inside = np.zeros(len(points), dtype=bool)
        for obj in () if scene is None else scene.objects:
            if isinstance(obj, Sphere):
                inside |= np.linalg.norm(points - obj.center, axis=-1) < self.factor * obj.radius
            else:
                inside |= obj.signed_distance(points) < self.margin
        return inside

    # ------------------------------------------------------------------ one period
    def command(self, t, q, window, state=None) -> Command:
        state = self.state_at(t, q, window, state)
        inside = self.in_zone(state.tips, window.scene)
        for link in range(1, state.q.size):
            if inside[link - 1] and link not in self.order:
                self.order.append(link)
                self.hold[link] = state.tips[link, self._rows].copy()
                self._log(t, link, "stop", "tip within the zone of an obstacle: stopped")
        for link in [k for k in self.order if not inside[k - 1]]:
            self.order.remove(link)
            del self.hold[link]
            self._status.pop(link, None)
            self._log(t, link, "release", "tip left every zone: its stop task is dropped")
        tasks = [
            (link, self.hold_gain * (self.hold[link] - state.tips[link, self._rows]))
            for link in self.order
        ]
        result = ns.realize(state.jacobians, state.task_velocity, tasks)
        redundancy = int(result.redundancy)
        statuses = []
        for verdict in result.verdicts:
            status, rank = str(verdict.status), int(verdict.rank)
            statuses.append(status)
            if status != "full" and self._status.get(verdict.link) != status:
                self._log(
                    t,
                    verdict.link,
                    "unrealizable",
                    f"stop realized {'partly' if status == 'partial' else 'not at all'} "
                    f"(rank {rank}, residual {np.linalg.norm(verdict.residual):.3g} m/s)",
                    rank,
                    status,
                    redundancy,
                )
            self._status[verdict.link] = status
        if self.order and redundancy == 0 and not self._exhausted:
            self._log(t, 0, "exhausted", "no redundancy left: no link can avoid any more")
        self._exhausted = bool(self.order) and redundancy == 0
        speed = float(np.max(np.abs(result.joint_velocity) / self._speed_limit))
        if speed > 1.0 and not self._overspeed:
            self._log(
                t,
                0,
                "overspeed",
                f"q̇ is {speed:.3g} times the joint velocity limit: the links the stops leave free "
                "are near a singularity of the EE task",
                redundancy=redundancy,
            )
        self._overspeed = speed > 1.0
        ranks = final_ranks(state.jacobians, result.projector)
        info = {
            "stopped": tuple(self.order),
            "verdicts": tuple(statuses),
            "task_ranks": tuple(int(v.rank) for v in result.verdicts),
            "redundancy": redundancy,
            "ranks": tuple(int(r) for r in ranks),
            "speed_ratio": speed,
        }
        self.history.append({"t": float(t), **info})
        return Command(joint_velocity=result.joint_velocity, add_task_law=False, info=info)

    def _log(self, t, link, kind, detail, rank=-1, status="", redundancy=-1) -> None:
        self.events.append(StopEvent(float(t), int(link), kind, detail, rank, status, redundancy))

    # ------------------------------------------------------------------ what happened
    @property
    def stops(self) -> list[StopEvent]:
        """The stop events in the order the tips entered their zones."""
        return [e for e in self.events if e.kind == "stop"]

    def report(self) -> dict:
        """The run as plain data: stops, releases, unrealizable stops, exhaustion, final ranks.

        ``final_ranks`` are the ranks of every link's matrix at the stage after all the stop
        tasks of the last period (a stopped link has rank 0).
        """
        last = self.history[-1] if self.history else None
        exhausted = [e.time for e in self.events if e.kind == "exhausted"]
        return {
            "stops": [{"link": e.link, "time_s": e.time} for e in self.stops],
            "events": [e.as_dict() for e in self.events],
            "no_redundancy_left_at_s": exhausted[0] if exhausted else None,
            "final_ranks": list(last["ranks"]) if last else [],
            "final_redundancy": last["redundancy"] if last else None,
            "final_verdicts": dict(zip(last["stopped"], last["verdicts"], strict=True))
            if last
            else {},
        }


def final_ranks(jacobians: np.ndarray, projector: np.ndarray) -> np.ndarray:
    """Ranks of J_j P for every link j (the stage after all tasks), with the one rank rule."""
    tolerance = ns.tolerance_for(jacobians)
    sigma = ns.singular_values(jacobians @ projector)
    return ns.numerical_rank(sigma, tolerance)
