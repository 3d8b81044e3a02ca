"""Benchmark of the control period: controller alone and a full multiple-preview period.

    python scripts/bench_control.py [--periods 300] [--repeat 200] [--no-runs] [--profile]

For the planar arm (``planar_steps``) and the PA10 (``pa10_corner``), at the configurations of
the first ``--periods`` periods of a multiple-preview run (so the states are realistic), medians
of:

- **law**: the law as the loop evaluates it on one configuration, J_n given: the q̇ bounds of
  the step (:func:`avoidman.control.limits.joint_rate_bounds`) and
  :func:`avoidman.control.limits.limited_tracking_law` (J_n⁺ by one SVD, the tracking term, the
  null-space projection L_n v, and the joint-limit scheme when a bound is met);
- **controller alone** (target ≤ 0.1 ms): the law plus what the multiple-preview controller does
  besides the GA — reading r_d(t + k t̃) through the camera window, the weighted sum of the p
  future shapes and K_v (q̃ − q) — timed as ``command`` with the GA replaced by its recorded
  results;
- **full period** (targets ≤ 2 ms planar, ≤ 10 ms PA10): ``MultiplePreview.command`` with its
  three GA generations of population 32 (one per future time) plus the law, with the kinematics
  J_n of the present configuration (which the law needs);
- for information, the loop's whole period (``simulate`` wall time per period: the two
  midpoint substeps of the law, the logged indices and collision checks).

Then the whole-run wall time of every experiment: the four planar runs of
``planar_tracking.py``, the PA10 runs of ``pa10_tracking.py`` (multiple preview, both variants),
and the randomized study's wall time as recorded in ``out/preview_study/study.json`` if it has
been run (``--no-runs`` skips the reruns). ``--profile`` prints a pyinstrument profile of the
controller-alone and full-period loops of the planar arm.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from avoidman.cli.simulate import controller_hints, make_controller
from avoidman.control import ControlContext, MultiplePreview
from avoidman.control.limits import joint_rate_bounds, limited_tracking_law
from avoidman.scenario import load_scenario
from avoidman.sim.loop import simulate
from avoidman.sim.window import PreviewWindow

SCRIPTS = Path(__file__).resolve().parent


def loop_law(robot, q, jn, velocity, error, null, kp, h):
    """The law as the loop evaluates it: q̇ bounds over a step h, then the limited law."""
    bounds = joint_rate_bounds(q, robot.lower, robot.upper, robot.velocity_limit, h)
    return limited_tracking_law(jn, velocity + kp * error, null, *bounds)


def _median_ms(function, repeat: int) -> float:
    samples = np.empty(repeat)
    for k in range(repeat):
        start = time.perf_counter()
        function()
        samples[k] = time.perf_counter() - start
    return float(np.median(samples) * 1e3)


class _ReplayedGA:
    """Stands in for the GA: ``step_many`` returns the results it was given."""

    results = None

    def step_many(self, targets):
        return self.results


class _Replay(MultiplePreview):
    """Multiple preview whose GA is replaced by the results it produced in a real run."""

    def reset(self, context) -> None:
        super().reset(context)
        self.real_ga, self.ga = self.ga, _ReplayedGA()


def bench_scenario(name: str, periods: int, repeat: int, profile: bool = False) -> dict:
    scenario = load_scenario(name)
    robot, path = scenario.robot, scenario.path
    hints = controller_hints(scenario)
    dt = 1.0 / hints.get("rate", 30.0)
    kp = hints.get("kp", 10.0)
    duration = periods * dt
    # realistic states: the first `periods` periods of a multiple-preview run
    log = simulate(
        robot,
        path,
        make_controller("multiple", hints),
        scene=scenario.scene,
        duration=duration,
        dt=dt,
        kp=kp,
        index_kwargs=scenario.index_kwargs,
        progress=False,
    )
    states = list(zip(log.t, log.q, strict=True))
    rows = robot.task_rows

    # --- the law alone, J_n given
    prepared = []
    for t, q in states:
        tips, jacobians = robot.kinematics(q)
        prepared.append((jacobians[-1], path.velocity(t), path.position(t) - tips[-1, rows], q))
    null = np.full(robot.n, 0.1)
    law_samples = []
    h = dt / 2  # the loop's two midpoint substeps
    for jn, velocity, error, q in prepared:
        law_samples.append(
            _median_ms(
                lambda jn=jn, v=velocity, e=error, q=q: loop_law(robot, q, jn, v, e, null, kp, h),
                5,
            )
        )
    kin_ms = float(
        np.median([_median_ms(lambda q=q: robot.kinematics(q), 5) for _, q in states[:60]])
    )

    # --- the controller besides the GA (recorded GA results replayed)
    reference = make_controller("multiple", hints)
    replay = _Replay(horizon=reference.step_ahead, weights=reference.weights, kv=reference.kv)
    replay.reset(
        ControlContext(robot, scenario.scene, scenario.index_kwargs, dt, 0, log.q[0].copy())
    )
    besides = []
    for t, q in states[:: max(1, len(states) // 60)]:
        window = PreviewWindow(path, t, replay.horizon, scenario.scene)
        replay.ga.results = replay.real_ga.step_many(window.position(replay.future_times(t)))
        besides.append(_median_ms(lambda t=t, q=q, w=window: replay.command(t, q, w), 5))
    law_ms = float(np.median(law_samples))
    besides_ms = float(np.median(besides))

    # --- the full multiple-preview period: 3 GA generations of 32 + the law (+ J_n)
    full = make_controller("multiple", hints)
    full.reset(ControlContext(robot, scenario.scene, scenario.index_kwargs, dt, 0, log.q[0].copy()))
    period_samples = np.empty(len(states))
    command_samples = np.empty(len(states))

    def one_period(t, q):
        window = PreviewWindow(path, t, full.horizon, scenario.scene)
        command = full.command(t, q, window)
        middle = time.perf_counter()
        tips, jacobians = robot.kinematics(q)
        loop_law(
            robot,
            q,
            jacobians[-1],
            path.velocity(t),
            path.position(t) - tips[-1, rows],
            command.null_velocity,
            kp,
            h,
        )
        return middle

    for k, (t, q) in enumerate(states):
        start = time.perf_counter()
        middle = one_period(t, q)
        end = time.perf_counter()
        period_samples[k] = end - start
        command_samples[k] = middle - start
    if profile:
        from pyinstrument import Profiler

        profiler = Profiler(interval=0.0002)
        profiler.start()
        for _ in range(max(1, repeat // len(prepared) + 1)):
            for jn, velocity, error, q in prepared:
                loop_law(robot, q, jn, velocity, error, null, kp, h)
        for t, q in states:
            one_period(t, q)
        profiler.stop()
        print(profiler.output_text(unicode=True, color=False, show_all=False))
    return {
        "scenario": name,
        "n": robot.n,
        "m": robot.m,
        "periods": len(states),
        "law_ms": law_ms,
        "kinematics_ms": kin_ms,
        "controller_besides_ga_ms": besides_ms,
        "controller_alone_ms": law_ms + besides_ms,
        "command_with_ga_ms": float(np.median(command_samples) * 1e3),
        "full_period_ms": float(np.median(period_samples) * 1e3),
        "full_period_p95_ms": float(np.percentile(period_samples, 95) * 1e3),
        "loop_period_ms": float(log.wall_time_s / log.steps * 1e3),
    }


def experiment_runs() -> dict:
    """Whole-run wall times: the planar runs, the PA10 runs, the study if it was run."""
    sys.path.insert(0, str(SCRIPTS))
    import pa10_tracking
    import planar_tracking

    out = {}
    scenario = load_scenario("planar_steps")
    started = time.perf_counter()
    logs = planar_tracking.run_controllers(
        scenario, planar_tracking.CONTROLLERS, 0, scenario.duration, progress=False
    )
    for name, log in logs.items():
        out[f"planar_steps {name} (simulate)"] = log.wall_time_s
    out["planar_steps, four runs incl. start shape and planning"] = time.perf_counter() - started
    for variant in pa10_tracking.VARIANTS:
        setup = pa10_tracking.make_variant(variant)
        log = pa10_tracking.run(setup, "multiple", 0, False)
        out[f"pa10_corner {variant} multiple (simulate)"] = log.wall_time_s
    for label, file in (
        ("planar_tracking.py whole experiment (last run)", "out/planar_tracking/outcomes.json"),
        ("pa10_tracking.py whole experiment (last run)", "out/pa10_tracking/observations.json"),
        ("preview_study.py whole study (last run)", "out/preview_study/study.json"),
    ):
        path = Path(file)
        if path.is_file():
            data = json.loads(path.read_text())
            extra = f" (N = {data['n']}, {data['jobs']} processes)" if "n" in data else ""
            out[label + extra] = data.get("wall_time_s")
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=int, default=300, help="states timed per scenario")
    parser.add_argument("--repeat", type=int, default=200)
    parser.add_argument("--no-runs", action="store_true", help="skip the whole-run timings")
    parser.add_argument("--profile", action="store_true", help="pyinstrument profile (planar)")
    parser.add_argument("--out", default="out/bench_control", help="output directory")
    args = parser.parse_args(argv)
    results = [
        bench_scenario(name, args.periods, args.repeat, profile=args.profile and i == 0)
        for i, name in enumerate(("planar_steps", "pa10_corner"))
    ]
    print(f"{'per control period, median [ms]':<44} {'planar_steps':>13} {'pa10_corner':>13}")
    for key, label, target in (
        ("law_ms", "tracking law (J_n⁺, L_n v), J_n given", None),
        ("controller_besides_ga_ms", "controller besides the GA", None),
        ("controller_alone_ms", "controller alone (law + the above)", "≤ 0.1"),
        ("kinematics_ms", "kinematics (tips, J_1..J_n) of q", None),
        ("command_with_ga_ms", "command: 3 GA generations × 32 + blend", None),
        ("full_period_ms", "full multiple-preview period", "≤ 2 / ≤ 10"),
        ("full_period_p95_ms", "  (95th percentile)", None),
        ("loop_period_ms", "simulate's whole period (information)", None),
    ):
        flag = f"  target {target}" if target else ""
        print(f"{label:<44} {results[0][key]:>13.3f} {results[1][key]:>13.3f}{flag}")
    verdict = {
        "controller alone planar_steps": results[0]["controller_alone_ms"] <= 0.1,
        "controller alone pa10_corner": results[1]["controller_alone_ms"] <= 0.1,
        "full period planar_steps": results[0]["full_period_ms"] <= 2.0,
        "full period pa10_corner": results[1]["full_period_ms"] <= 10.0,
    }
    for key, ok in verdict.items():
        print(f"  {key}: {'met' if ok else 'MISSED'}")
    runs = {} if args.no_runs else experiment_runs()
    for label, seconds in runs.items():
        print(f"whole run: {label:<66} {seconds:8.1f} s" if seconds is not None else label)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_control.json").write_text(
        json.dumps({"periods": results, "targets_met": verdict, "runs_s": runs}, indent=1) + "\n"
    )
    print(f"wrote {out / 'bench_control.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
