"""Benchmarks of avoidman against the tools a robotics user would otherwise use."""

from .core import Record, Settings, Target, Timing, format_table
from .machine import machine_info
from .runner import FAMILIES, run_all

__all__ = [
    "FAMILIES",
    "Record",
    "Settings",
    "Target",
    "Timing",
    "format_table",
    "machine_info",
    "run_all",
]
