"""Make ``docs/viewer.png``, the README screenshot of the live meshcat view.

It takes the code path of ``tests/test_browser.py``: a :class:`~avoidman.viz.meshcat.Viewer`
on the planar 4-link arm at q = (0.4, 0.4, 0.4, 0.4) rad (link 1 and 3 partial, link 2 complete),
photographed by headless Chromium through the tests' helper ``tests/chromium.py``
(``snapshot``), and it checks the legend colours the same way (``count_color_pixels``).

    python scripts/screenshot_viewer.py [--out docs/viewer.png] [--robot planar4] [--q 0.4 ...]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import avoidman as am
from avoidman.viz.meshcat import COLOR_COMPLETE, COLOR_PARTIAL, LEGEND, Viewer

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from chromium import count_color_pixels, snapshot  # noqa: E402  (the tests' browser helper)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "viewer.png")
    parser.add_argument("--robot", default="planar4")
    parser.add_argument("--q", type=float, nargs="+", help="radians (default 0.4 for every joint)")
    parser.add_argument("--scale", type=float, default=None, help="ellipsoid scale (robot default)")
    parser.add_argument("--manipulability", action="store_true")
    parser.add_argument("--html", action="store_true", help="photograph the HTML export instead")
    args = parser.parse_args(argv)

    robot = am.load_robot(args.robot)
    q = np.full(robot.n, 0.4) if args.q is None else np.asarray(args.q, dtype=float)
    analysis = am.analyze(robot, q)
    with Viewer(
        robot, quiet=True, ellipsoid_scale=args.scale, show_manipulability=args.manipulability
    ) as viewer:
        viewer.display(q, analysis, force=True)
        png = snapshot(viewer, args.out, html=args.html)
    print(f"wrote {png.relative_to(ROOT) if png.is_relative_to(ROOT) else png}")
    print("kinds:", ", ".join(f"link {i + 1}: {k}" for i, k in enumerate(analysis.kind)))
    counts = {
        "complete": count_color_pixels(png, COLOR_COMPLETE),
        "partial": count_color_pixels(png, COLOR_PARTIAL),
    }
    print("pixels:", ", ".join(f"{k} {v}" for k, v in counts.items()))
    print("legend:")
    for text, color in LEGEND.items():
        print(f"  #{color:06x}  {text}")
    missing = [k for k in counts if k in set(analysis.kind) and counts[k] < 400]
    if missing:
        print(
            f"error: no {' or '.join(missing)} ellipsoid visible in the screenshot", file=sys.stderr
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
