"""The live view's command-line options: port, pacing, hold, browser."""

from __future__ import annotations

import contextlib
import math
import signal
import sys
import threading

from ..errors import InputError, ViewerError
from .output import check_output_dir, check_output_file  # noqa: F401 - the commands' checks


def add_port_options(parser) -> None:
    """``--port`` and ``--open``."""
    parser.add_argument(
        "--port", type=int, default=None, help="first web port to try (default 7000, then up)"
    )
    parser.add_argument("--open", action="store_true", help="open the URL in the default browser")


def add_hold_options(parser, what: str) -> None:
    """``--hold SECONDS`` and ``--no-hold``: how long the view is served after ``what``."""
    hold = parser.add_mutually_exclusive_group()
    hold.add_argument(
        "--hold",
        type=float,
        default=None,
        metavar="SECONDS",
        help=f"after {what}, keep serving the view this long (default: until Ctrl-C)",
    )
    hold.add_argument(
        "--no-hold", dest="no_hold", action="store_true", help=f"exit as soon as {what} is done"
    )


def add_pace_options(parser) -> None:
    """``--speed X`` and ``--fast``: the pace of a run with the live view."""
    pace = parser.add_mutually_exclusive_group()
    pace.add_argument(
        "--speed",
        type=float,
        default=1.0,
        metavar="X",
        help="with the live view, run at X times real time (default 1: real time)",
    )
    pace.add_argument(
        "--fast", action="store_true", help="with the live view, run as fast as possible"
    )


def check_live_options(args) -> None:
    """Reject a bad ``--port``, ``--hold`` or ``--speed`` before anything runs.

    Raises:
        InputError: a port outside 1..65535, a negative or non-finite hold, a speed that is
            not a finite positive number.
    """
    port = getattr(args, "port", None)
    if port is not None and not 1 <= port <= 65535:
        raise InputError(f"must be a port number 1..65535, got {port}", name="--port")
    hold = getattr(args, "hold", None)
    if hold is not None and (not math.isfinite(hold) or hold < 0):
        raise InputError(f"must be a number of seconds >= 0, got {hold}", name="--hold")
    speed = getattr(args, "speed", None)
    if speed is not None and (not math.isfinite(speed) or speed <= 0):
        raise InputError(f"must be a finite positive number, got {speed}", name="--speed")


@contextlib.contextmanager
def stop_on_interrupt():
    """Within: the first Ctrl-C sets the yielded event (the run stops after its period and
    writes what it recorded); a second one interrupts at once."""
    stop = threading.Event()
    previous = signal.getsignal(signal.SIGINT)

    def request(signum, frame) -> None:
        if stop.is_set():
            raise KeyboardInterrupt
        stop.set()
        print("\nstopping after this step (Ctrl-C again to abort)", file=sys.stderr, flush=True)

    main_thread = threading.current_thread() is threading.main_thread()
    if main_thread:
        signal.signal(signal.SIGINT, request)
    try:
        yield stop
    finally:
        if main_thread:
            signal.signal(signal.SIGINT, previous)


def hold(viewer, args, what: str, command: str) -> int:
    """Serve the view after a run as the options say, in one line; the exit code.

    ``--no-hold`` (or a headless view) returns at once; else it serves for ``--hold``
    seconds or until Ctrl-C. A server that stops meanwhile is an error (exit 1).
    """
    if getattr(args, "no_hold", False) or not viewer.live:
        return 0
    seconds = getattr(args, "hold", None)
    viewer.flush(5.0)  # the whole scene (and the recording) on the server before saying so
    how = "until Ctrl-C" if seconds is None else f"for {seconds:g} s (Ctrl-C stops sooner)"
    print(f"serving {what} at {viewer.url} {how}", flush=True)
    try:
        viewer.serve(seconds)
    except KeyboardInterrupt:
        pass
    except ViewerError as error:
        print(f"avoidman {command}: error: {error}", file=sys.stderr)
        return 1
    return 0
