"""Randomized study of the controllers on N seeded random recess objects, through the sweep.

    python scripts/preview_study.py [--n 100] [--seed 0] [--workers 2] [--scheduler ADDRESS]
                                    [--controllers a,b,c] [--option NAME=VALUE] [--out DIR]

Evidence that the outcome of ``planar_tracking.py`` does not depend on one hand-made object.
The study is the bundled sweep spec ``static_study`` (``avoidman sweep static_study --out DIR``
runs it as it is) with this script's N (default the spec's 100), seed, controllers and family
options (``--option NAME=VALUE``, repeatable, over the spec's ``options``): the instances are the static
recess family of :mod:`avoidman.studies.recess` (its docstring gives the draws, the skip rules
and the seeds; instance i of seed s is drawn from ``numpy.random.default_rng([s, i])``, so an
instance does not depend on N).

Each kept instance runs every controller asked for (default: every registered controller but
``stoppage``, which is not a tracking method, and ``oracle``, which is ``planning`` on a static
world) from the same start shape, each through :func:`avoidman.studies.run`. A run *succeeds*
when no link segment ever meets the object and the EE stays within 1 mm of the path. The table
gives, per controller, the success rate with its 95 % Wilson interval, the collisions, the mean
over instances of the run's mean S with a 95 % t interval (a colliding run's mean is dominated
by its -40000 points; ``summary.json`` has the mean over the successful runs too), the median
over instances of the run's smallest non-EE clearance and the mean loop period; then the paired
comparisons of every controller against multiple preview and against the best baseline
(instances where exactly one of the two succeeds, exact two-sided McNemar p).

The draws and runs are tasks on Dask (:mod:`avoidman.sweep.runner`: a LocalCluster of one
single-threaded worker per core by default, or ``--scheduler``), resumable in DIR (default
``out/preview_study/seed<s>_n<N>_<digest>``); the table is the same for every number of
workers. Measured on the 2-core machine: 1.5 to 4 s per 50 s run; N = 100 × 4 controllers took
12 minutes on 2 processes of the former multiprocessing pool (727 s wall, 1315 s of runs).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

from avoidman.control import controller_names
from avoidman.errors import InputError
from avoidman.studies import make_family
from avoidman.sweep.report import report
from avoidman.sweep.runner import run_sweep
from avoidman.sweep.spec import ControllerSetting, load_spec

#: Registered controllers a study leaves out by default (see the module docstring).
NOT_STUDIED = ("stoppage", "oracle")


#: The table's order; other registered controllers follow in registration order.
ORDER = ("none", "single", "multiple", "planning", "closest", "qp", "preview_qp")


def default_controllers() -> list[str]:
    names = [name for name in controller_names() if name not in NOT_STUDIED]
    return sorted(names, key=lambda n: ORDER.index(n) if n in ORDER else len(ORDER))


def controller_list(text: str) -> list[str]:
    names = [name.strip() for name in text.split(",") if name.strip()]
    unknown = [name for name in names if name not in controller_names()]
    if unknown or not names:
        raise argparse.ArgumentTypeError(
            f"unknown controller {unknown[0]!r}; choose among {', '.join(controller_names())}"
            if unknown
            else "no controller given"
        )
    return names


def study_spec(n, seed: int, controllers, name: str = "static_study", options=None):
    """The bundled spec ``name`` with this N (``None``: the spec's), seed and controllers, and
    the family's ``options`` (a dict) set over the spec's."""
    spec = load_spec(name)
    n = len(spec.indices) if n is None else n
    settings = tuple({**s, **(options or {})} for s in spec.family_settings)
    return dataclasses.replace(
        spec,
        seeds=(seed,),
        indices=tuple(range(n)),
        family_settings=settings,
        settings=tuple(ControllerSetting(name) for name in controllers),
    )


def family_option(text: str) -> tuple[str, float]:
    """``NAME=VALUE`` of ``--option``: a family option and its number."""
    name, sep, value = text.partition("=")
    try:
        if not sep or not name:
            raise ValueError
        return name.strip(), float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected NAME=NUMBER, got {text!r}") from None


def run_study(argv, description: str, spec_name: str, defaults, out_root: str):
    """Parse the command line, run the bundled spec ``spec_name`` with its N, seed and
    controllers (default ``defaults``) through the sweep and print its report: ``(result,
    controllers)``. Output in ``--out`` or ``out/<out_root>/seed<s>_n<N>_<digest>``."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--n", type=int, default=None, help="instances drawn (default: the spec's)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--workers", type=int, default=None, help="local worker processes (default: one per core)"
    )
    parser.add_argument("--scheduler", metavar="ADDRESS", help="tcp://HOST:PORT of a scheduler")
    parser.add_argument(
        "--controllers",
        type=controller_list,
        default=None,
        help="comma-separated registered controllers (default: " + ",".join(defaults) + ")",
    )
    parser.add_argument(
        "--option",
        type=family_option,
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a family option over the spec's (repeatable), e.g. fov_memory=1",
    )
    parser.add_argument("--out", default=None, help="output directory (see the docstring)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    if (args.n is not None and args.n < 1) or args.seed < 0:
        parser.error("--n must be >= 1 and --seed >= 0")
    controllers = args.controllers or list(defaults)
    spec = study_spec(args.n, args.seed, controllers, spec_name, dict(args.option))
    try:
        for options in spec.family_settings:
            make_family(spec.family, **options)
    except InputError as error:
        parser.error(f"--option: {error}")
    out = args.out or f"out/{out_root}/seed{args.seed}_n{len(spec.indices)}_{spec.digest[:8]}"
    result = run_sweep(
        spec, out, scheduler=args.scheduler, workers=args.workers, progress=not args.quiet
    )
    report(result)
    return result, controllers


def main(argv=None) -> int:
    description = __doc__.splitlines()[0]
    run_study(argv, description, "static_study", default_controllers(), "preview_study")
    return 0


if __name__ == "__main__":
    sys.exit(main())
