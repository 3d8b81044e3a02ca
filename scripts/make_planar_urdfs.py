"""Regenerate the bundled planar URDFs robots/planar4.urdf and robots/planar7.urdf."""

from __future__ import annotations

import pathlib
import sys

REPO_ROOT = pathlib.Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

from avoidman.kinematics.planar_urdf import write_planar_urdf  # noqa: E402

#: name -> link lengths in metres (docs/theory.md §7: 4 × 100 cm; 7 × 0.2 m).
BUNDLED_PLANAR = {
    "planar4": [1.0] * 4,
    "planar7": [0.2] * 7,
}


def main() -> None:
    """Write every bundled planar URDF into ``robots/`` at the repository root."""
    for name, lengths in BUNDLED_PLANAR.items():
        path = write_planar_urdf(lengths, REPO_ROOT / "robots" / f"{name}.urdf", name=name)
        print(f"wrote {path.relative_to(REPO_ROOT)} ({len(lengths)} links, lengths {lengths} m)")


if __name__ == "__main__":
    main()
