"""Engines: compiled (numba) kernels for the analysis and the GA's indices, numpy as reference."""

from .dispatch import amsi_values, breed, ee_kinematics, kinematics, potential
from .select import (
    ENGINE_VARIABLE,
    ENGINES,
    active_engine,
    compiled,
    numba_available,
    use_engine,
)

__all__ = [
    "ENGINES",
    "ENGINE_VARIABLE",
    "active_engine",
    "amsi_values",
    "breed",
    "compiled",
    "ee_kinematics",
    "kinematics",
    "numba_available",
    "potential",
    "use_engine",
]
