"""The ``avoidman`` command: one sub-command per module of this package."""

from __future__ import annotations

import argparse
import importlib
import sys

#: Sub-command modules; each defines ``register(subparsers)`` that adds its parser and sets
#: ``handler`` (a function of the parsed arguments returning an exit code).
COMMANDS = ("robots", "analyze", "map", "simulate", "view", "demo", "sweep")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="avoidman",
        description="Avoidance manipulability of redundant robot arms, on Pinocchio.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    subparsers.required = True
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; errors in the input become one-line messages."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.handler(args) or 0)
    except (ValueError, FileNotFoundError, KeyError) as error:
        message = error.args[0] if error.args else str(error)
        print(f"avoidman {args.command}: error: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
