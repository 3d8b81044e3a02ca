"""What the benchmark ran on: CPU model, cores, load, Python, numpy and its BLAS, Pinocchio."""

from __future__ import annotations

import os
import platform
import re
from pathlib import Path

import numpy as np


def cpu_model() -> str:
    """The CPU's model name from ``/proc/cpuinfo`` (``platform.processor()`` elsewhere)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def blas() -> str:
    """numpy's BLAS/LAPACK (``numpy.show_config``) and its threads (threadpoolctl, if installed)."""
    name = "unknown"
    version = None
    try:
        config = np.show_config(mode="dicts").get("Build Dependencies", {}).get("blas", {})
        version = config.get("version")
        name = f"{config.get('name', 'unknown')} {version or ''}".strip()
        arch = re.search(
            r"DYNAMIC_ARCH|NO_AFFINITY|MAX_THREADS=\d+", config.get("openblas configuration", "")
        )
        if arch:
            name += f" ({config['openblas configuration'].split(maxsplit=2)[-1]})"
    except (TypeError, AttributeError):  # numpy < 1.26: show_config has no mode
        pass
    try:
        from threadpoolctl import threadpool_info
    except ImportError:
        return f"{name}; threads: unknown (threadpoolctl not installed)"
    for pool in threadpool_info():
        if pool.get("user_api") == "blas" and (version is None or pool.get("version") == version):
            return (
                f"{name}; {pool.get('num_threads')} threads "
                f"({pool.get('threading_layer', '?')}, threadpoolctl)"
            )
    return name


def cpu_flags() -> str:
    """The SIMD extensions numpy and BLAS may use (from ``/proc/cpuinfo``)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("flags"):
                flags = set(line.split(":", 1)[1].split())
                wanted = ("sse4_2", "avx", "avx2", "fma", "avx512f")
                return " ".join(f for f in wanted if f in flags) or "none of sse4_2/avx/avx2"
    except OSError:
        pass
    return "unknown"


def load_average() -> str:
    try:
        return ", ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:  # pragma: no cover - not on Linux
        return "unknown"


def machine_info() -> dict[str, str]:
    """A flat description of the machine and the libraries, for the table's header."""
    import pinocchio

    info = {
        "cpu": cpu_model(),
        "cpu flags": cpu_flags(),
        "cores": str(os.cpu_count()),
        "load average (1, 5, 15 min) at start": load_average(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numpy blas": blas(),
        "pinocchio": pinocchio.__version__,
        "platform": platform.platform(),
    }
    info.update(engine_info())
    try:
        import roboticstoolbox

        info["roboticstoolbox-python"] = roboticstoolbox.__version__
    except ImportError:
        info["roboticstoolbox-python"] = "not installed"
    return info


def engine_info() -> dict[str, str]:
    """The engine in force, numba's version, its threads and threading layer."""
    from ..engine import active_engine, numba_available

    info = {"engine": active_engine()}
    if not numba_available():
        info["numba"] = "not installed (numpy engine only)"
        return info
    import numba

    from ..engine.calls import threads

    info["numba"] = f"{numba.__version__}, {threads()} threads (numba.get_num_threads)"
    return info


def format_machine(info: dict[str, str]) -> str:
    width = max(len(k) for k in info)
    return "\n".join(f"{key.ljust(width)}  {value}" for key, value in info.items())
