"""Output paths named on the command line, checked before any work starts.

A run that cannot write its results is refused at once (an
:class:`~avoidman.errors.InputError` naming the option), not after the work is done.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable
from pathlib import Path

from ..errors import InputError


def check_output_dir(path, option: str) -> Path:
    """Make sure an output directory exists and can be written; the directory.

    Raises:
        InputError: the path is an existing file, or the directory cannot be created or written.
    """
    path = Path(path)
    existing = next((p for p in (path, *path.parents) if p.exists()), None)
    if existing is not None and not existing.is_dir():
        where = "" if existing == path else f" (in {path})"
        raise InputError(f"{existing} is an existing file, not a directory{where}", name=option)
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as error:
        raise InputError(f"cannot write in {path} ({error.strerror})", name=option) from None
    return path


def check_output_file(path, option: str, suffixes: Iterable[str] | None = None) -> Path:
    """Make sure an output file can be written where it is named (its directory created).

    Args:
        path: the file.
        option: the option that named it (for the message).
        suffixes: the accepted suffixes (e.g. ``(".png", ".pdf")``), lower case; ``None``
            accepts any name.

    Raises:
        InputError: the path is a directory, a file that cannot be written, a file in a
            directory that cannot be created or written, or has none of ``suffixes``.
    """
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{path} is a directory, not a file", name=option)
    if suffixes is not None:
        accepted = tuple(suffixes)
        if path.suffix.lower() not in accepted:
            raise InputError(
                f"{path} must name a file ending in {', '.join(accepted)} (it is written "
                "exactly there)",
                name=option,
            )
    if path.exists() and not os.access(path, os.W_OK):
        raise InputError(f"cannot write {path} (not writable)", name=option)
    check_output_dir(path.parent, option)
    return path
