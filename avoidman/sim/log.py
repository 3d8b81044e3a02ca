"""The simulation log: time series of the run, its collisions, and the summary numbers."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: Arrays written to ``log.npz`` (all of shape (steps, ...)).
ARRAYS = (
    "t",
    "q",
    "qdot",
    "tips",
    "target",
    "E",
    "U",
    "S",
    "sv",
    "tracking_error",
    "saturated",
    "collided",
    "null_leak",
    "visible_objects",
    "clearance",
    "clearance_non_ee",
    "link_clearance",
)


@dataclass(frozen=True)
class CollisionEvent:
    """A link segment inside a working object at one step (link 1-based).

    ``fraction`` s and ``position`` locate the link's deepest point in the object,
    r_{i-1} + s (r_i - r_{i-1}); ``depth`` is how deep it is (docs/theory.md §10).
    """

    time: float
    link: int
    fraction: float
    position: tuple
    object_name: str
    depth: float


@dataclass
class SimulationLog:
    """Everything a run records, one row per control period.

    Attributes:
        t: (S,) times. q, qdot: (S, n). tips: (S, n + 1, 3). target: (S, m) r_d(t).
        E, U, S: (S,) AMSI, potential, AMSIP (E in the scenario's length unit).
        sv: (S, n, m) singular values of every link's ¹M_i (SI units).
        tracking_error: (S,) ‖r_d − r‖ in metres. saturated: (S,) a limit was hit.
        collided: (S,) some link segment meets an object (exact, docs/theory.md §10).
        null_leak: (S,) ‖J_n L_n v‖, the EE velocity the null-space term would add (zero up to
        rounding).
        clearance: (S,) min over the links of the exact signed distance D_i of the link segment
        to the world (negative: the depth of the deepest point; +inf without a scene).
        clearance_non_ee: (S,) the same over the links that do not end at the EE point (the
        EE's link rides close to the surface by design; links 1 .. n − 1 of a planar arm, 1 .. 5
        of the PA10, whose link 7 has length 0). link_clearance: (S, n) every D_i.
        visible_objects: (S,) how many objects the controller's camera saw.
        collisions: every :class:`CollisionEvent`.
        future: per step, the future optimal shapes the controller aimed at (may be empty).
        info: per step, the controller's diagnostics (``Command.info``); its numeric entries
        are also arrays ``info_<key>`` (NaN where a step did not report the key), written to
        ``log.npz`` with the others.
    """

    arrays: dict[str, np.ndarray]
    collisions: list[CollisionEvent]
    controller: str
    scenario: str
    dt: float
    wall_time_s: float
    future: list[list[np.ndarray]] = field(default_factory=list, repr=False)
    info: list[dict] = field(default_factory=list, repr=False)

    def __getattr__(self, name: str):
        arrays = self.__dict__.get("arrays", {})
        if name in arrays:
            return arrays[name]
        raise AttributeError(name)

    def __repr__(self) -> str:
        return (
            f"SimulationLog(controller={self.controller!r}, scenario={self.scenario!r}, "
            f"steps={self.steps}, collisions={len(self.collisions)})"
        )

    @property
    def steps(self) -> int:
        return int(self.arrays["t"].size)

    def summary(self) -> dict:
        """The numbers of ``summary.json`` (see the CLI's ``avoidman simulate``)."""
        collided = self.arrays["collided"]
        first = float(self.arrays["t"][collided][0]) if collided.any() else None
        return {
            "controller": self.controller,
            "scenario": self.scenario,
            "duration_s": float(self.arrays["t"][-1]) if self.steps else 0.0,
            "steps": self.steps,
            "dt_s": self.dt,
            "collided": bool(collided.any()),
            "first_collision_time_s": first,
            "collisions": len(self.collisions),
            "collision_steps": int(collided.sum()),
            "first_collision_link": self.collisions[0].link if self.collisions else None,
            "min_S": float(np.min(self.arrays["S"])),
            "mean_S": float(np.mean(self.arrays["S"])),
            "min_E": float(np.min(self.arrays["E"])),
            "mean_E": float(np.mean(self.arrays["E"])),
            "max_tracking_error_m": float(np.max(self.arrays["tracking_error"])),
            "max_joint_speed_rad_s": float(np.max(np.abs(self.arrays["qdot"]))),
            "saturated_steps": int(self.arrays["saturated"].sum()),
            "max_null_leak": float(np.max(self.arrays["null_leak"])),
            "min_clearance_m": _finite_or_none(np.min(self.arrays["clearance"])),
            "min_non_ee_clearance_m": _finite_or_none(np.min(self.arrays["clearance_non_ee"])),
            "wall_time_s": self.wall_time_s,
        }

    def save(self, directory: str | Path) -> Path:
        """Write ``log.npz`` and ``summary.json`` into ``directory`` (created if needed)."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(directory / "log.npz", **self.arrays)
        (directory / "summary.json").write_text(json.dumps(self.summary(), indent=2) + "\n")
        return directory


def info_arrays(infos: list[dict]) -> dict[str, np.ndarray]:
    """The numeric entries of per-step diagnostics as arrays ``info_<key>``, (steps, ...).

    A key becomes an array when every value it takes is a number, a bool or an array of one
    shape; steps that do not report it get NaN. Other entries (strings, ragged values) stay in
    :attr:`SimulationLog.info` only.
    """
    keys = dict.fromkeys(key for info in infos for key in info)
    arrays = {}
    for key in keys:
        values = [info.get(key) for info in infos]
        present = [np.asarray(v) for v in values if v is not None]
        shapes = {v.shape for v in present}
        if len(shapes) != 1 or not all(v.dtype.kind in "biuf" for v in present):
            continue
        blank = np.full(present[0].shape, np.nan)
        arrays[f"info_{key}"] = np.array(
            [blank if v is None else np.asarray(v, dtype=float) for v in values]
        )
    return arrays


def _finite_or_none(value) -> float | None:
    """A JSON-safe number: ``None`` for an infinite clearance (no working object)."""
    value = float(value)
    return value if np.isfinite(value) else None
