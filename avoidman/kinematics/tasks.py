"""Task selectors U: which rows of the world-aligned spatial velocity [v; ω] a task controls."""

from __future__ import annotations

import numpy as np

from ..errors import InputError

#: Rows of the 6-D spatial velocity ``[vx, vy, vz, ωx, ωy, ωz]`` (LOCAL_WORLD_ALIGNED) per task.
TASK_ROWS: dict[str, tuple[int, ...]] = {
    "xy": (0, 1),
    "xyz": (0, 1, 2),
    "xy+rz": (0, 1, 5),
    "xyz+rpy": (0, 1, 2, 3, 4, 5),
    "full": (0, 1, 2, 3, 4, 5),
}


def task_rows(task: str) -> np.ndarray:
    """Row indices of the selector U for ``task`` (docs/theory.md §2).

    Args:
        task: one of ``"xy"``, ``"xyz"``, ``"xy+rz"``, ``"xyz+rpy"``, ``"full"``.

    Returns:
        Integer array of the m selected rows of ``[v; ω]``.

    Raises:
        InputError: unknown task name (the message lists the choices).
    """
    if not isinstance(task, str) or task not in TASK_ROWS:
        raise InputError(
            f"unknown task {task!r}; choose one of {', '.join(TASK_ROWS)}", name="task"
        )
    return np.array(TASK_ROWS[task], dtype=int)
