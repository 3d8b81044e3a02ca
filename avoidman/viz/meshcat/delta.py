"""Sending a frame as what changed: transforms and visibility flags not sent before."""

from __future__ import annotations

import numpy as np
from meshcat.commands import SetProperty
from meshcat.path import Path as MeshcatPath

from .transport import Connection

_UNSENT = np.full((4, 4), np.nan)
"""Compares unequal to every matrix: a node whose transform was never sent."""


class Delta:
    """The last transform and visibility flag sent for every node; sends only changes.

    A frame's transforms are compared with the last sent in one numpy pass (the same paths
    as the previous frame: one array comparison), and only the changed ones are packed and
    sent, in one batch.
    """

    def __init__(self, conn: Connection, root: MeshcatPath) -> None:
        self.conn = conn
        self.root = root
        self.sent: dict[str, np.ndarray] = {}
        """The last transform sent, by node path relative to the root."""
        self.flags: dict[str, bool] = {}
        self._full: dict[str, str] = {}
        self._last_paths: tuple[str, ...] | None = None
        self._last_matrices: np.ndarray | None = None

    def __repr__(self) -> str:
        return f"Delta(transforms={len(self.sent)}, flags={len(self.flags)})"

    def full_path(self, relative: str) -> str:
        full = self._full.get(relative)
        if full is None:
            full = self._full[relative] = self.root.append(relative).lower()
        return full

    def transforms(self, paths: tuple[str, ...], matrices: np.ndarray) -> None:
        """Send the transforms (k, 4, 4) of nodes that changed since they were last sent."""
        if not paths:
            return
        if paths == self._last_paths:
            previous = self._last_matrices
        else:
            previous = np.stack([self.sent.get(p, _UNSENT) for p in paths])
        changed = np.flatnonzero(np.any(matrices != previous, axis=(1, 2)))  # NaN: never sent
        if len(changed):
            for k in changed.tolist():
                self.sent[paths[k]] = matrices[k]
            full = [self.full_path(paths[k]) for k in changed.tolist()]
            self.conn.send_transforms(full, matrices[changed])
        self._last_paths, self._last_matrices = paths, matrices

    def visible(self, relative: str, flag: bool) -> None:
        """Send a node's visibility if it changed."""
        if self.flags.get(relative) != flag:
            self.flags[relative] = flag
            self.conn.send(SetProperty("visible", flag, self.root.append(relative)))
