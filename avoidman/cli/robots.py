"""``avoidman robots``: what load_robot accepts."""

from __future__ import annotations

from ..kinematics import available_robots


def register(subparsers) -> None:
    parser = subparsers.add_parser("robots", help="list the robots that can be loaded")
    parser.set_defaults(handler=run)


def run(args) -> int:
    choices = available_robots()
    width = max(len(name) for name in choices)
    for name, description in choices.items():
        print(f"{name:<{width}}  {description}")
    return 0
