"""The ``avoidman`` command: one sub-command per module of this package.

Error policy: bad input (an :class:`~avoidman.errors.AvoidmanError`, or a command line argparse
refuses) prints one line on stderr and exits 2; anything else is a bug and shows its traceback.
"""

from __future__ import annotations

import argparse
import faulthandler
import importlib
import signal
import sys

from ..errors import AvoidmanError

#: Sub-command modules; each defines ``register(subparsers)`` that adds its parser and sets
#: ``handler`` (a function of the parsed arguments returning an exit code).
COMMANDS = ("robots", "analyze", "map", "simulate", "view", "demo", "sweep")

#: Exit code of bad input.
USAGE_ERROR = 2


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line: ``avoidman <command>: error: ...``."""

    def error(self, message: str):
        self.exit(USAGE_ERROR, f"{self.prog}: error: {one_line(message)} (see {self.prog} -h)\n")


def one_line(text: object) -> str:
    """``text`` on a single line (a message that spans lines is joined with spaces)."""
    return " ".join(str(text).split())


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="avoidman",
        description="Avoidance manipulability of redundant robot arms, on Pinocchio.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    subparsers.required = True
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; the exit code.

    Bad input — an :class:`~avoidman.errors.AvoidmanError` or an argument argparse refuses — is
    one line on stderr and exit code 2; any other exception is a bug and propagates (traceback).
    """
    if hasattr(signal, "SIGUSR1"):  # `kill -USR1 PID` prints every thread's stack, for a hang
        try:
            faulthandler.register(signal.SIGUSR1, all_threads=True)
        except (AttributeError, OSError, ValueError):  # a stderr without a file (captured)
            pass
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as stop:  # argparse: --help (0) or a refused argument (2)
        return stop.code if isinstance(stop.code, int) else USAGE_ERROR
    try:
        return int(args.handler(args) or 0)
    except AvoidmanError as error:
        print(f"avoidman {args.command}: error: {one_line(error)}", file=sys.stderr)
        return USAGE_ERROR
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
