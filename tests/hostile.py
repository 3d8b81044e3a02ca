"""Helpers of the bad-input corpus (tests/test_hostile_*.py): run a case, check its outcome.

Every case has one of two outcomes: a clear error (the right type, a message that names the
option, key or file at fault, on one line for the command line) or correct acceptance.
"""

from __future__ import annotations

import pytest

from avoidman.cli import main


def cli(argv: list[str], capsys) -> tuple[int, str, str]:
    """Run ``avoidman argv`` in-process: (exit code, stdout, stderr)."""
    code = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def assert_cli_refuses(argv: list[str], words: list[str], capsys) -> str:
    """The command exits 2 with one line on stderr that holds every one of ``words``."""
    code, _, err = cli(argv, capsys)
    lines = err.strip().splitlines()
    assert code == 2, (code, err)
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for word in words:
        assert word in lines[0], (word, lines[0])
    return lines[0]


def assert_raises(call, error: type[Exception], words: list[str]) -> Exception:
    """``call()`` raises ``error`` (exactly that class or a subclass) naming every word."""
    with pytest.raises(error) as caught:
        call()
    message = str(caught.value)
    for word in words:
        assert word in message, (word, message)
    return caught.value
