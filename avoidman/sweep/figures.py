"""The summary figures of a sweep: success (95 % Wilson intervals), mean S (95 % t intervals)
and the median smallest non-EE clearance, against each swept parameter, one line per controller.

A spec with nothing swept gets one figure of every controller setting side by side. Rows with
an error are left out; a controller appears in the figure of a parameter only through the rows
that set it.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np

from .stats import mean_interval, wilson

#: (column, axis label, scale) of the three panels.
PANELS = (
    ("success", "success (95 % Wilson)", 100.0),
    ("mean_S", "mean S (95 % t)", 1.0),
    ("min_non_ee_clearance_m", "median min non-EE clearance (cm)", 100.0),
)


def _point(rows: list[dict], column: str, scale: float) -> tuple[float, float, float]:
    """The panel's value and interval over ``rows``."""
    if column == "success":
        wins = sum(bool(r["success"]) for r in rows)
        low, high = wilson(wins, len(rows))
        return scale * wins / len(rows), scale * low, scale * high
    values = [r[column] for r in rows if r[column] is not None]
    if not values:
        return np.nan, np.nan, np.nan
    if column == "mean_S":
        return tuple(scale * v for v in mean_interval(values))
    median = scale * float(np.median(values))
    return median, median, median


def _panels(series: dict, xlabel: str, title: str, path: Path, categorical: bool) -> Path:
    from ..viz.plots import new_figure, save_figure

    figure = new_figure(4.2 * len(PANELS), 3.6)
    axes = figure.subplots(1, len(PANELS))
    labels = (
        sorted({x for points in series.values() for x in points}, key=str) if categorical else None
    )
    for ax, (column, label, scale) in zip(axes, PANELS, strict=True):
        for name, points in series.items():
            xs = sorted(points, key=str) if categorical else sorted(points)
            values = np.array([_point(points[x], column, scale) for x in xs])
            where = [labels.index(x) for x in xs] if categorical else xs
            ax.errorbar(
                where,
                values[:, 0],
                yerr=np.maximum([values[:, 0] - values[:, 1], values[:, 2] - values[:, 0]], 0.0),
                marker="o",
                capsize=3,
                label=name,
                linestyle="none" if categorical else "-",
            )
        ax.set_xlabel(xlabel)
        ax.set_ylabel(label)
        if categorical:
            ax.set_xticks(range(len(labels)), labels, rotation=30, ha="right")
        ax.grid(alpha=0.3)
    axes[0].set_ylim(-5, 105)
    if any(series):
        axes[0].legend(fontsize="small")
    figure.suptitle(title)
    save_figure(figure, path)
    return path


def sweep_figures(rows: list[dict], swept, out: Path, title: str = "") -> list[Path]:
    """Write the figures of ``rows`` (a sweep's runs) into ``out``; return their paths."""
    done = [r for r in rows if not r.get("error")]
    if not done:
        return []
    figures = []
    for name in swept:
        series = defaultdict(lambda: defaultdict(list))
        for r in done:
            value = r.get(name)
            if value is not None:
                series[r["controller"]][value].append(r)
        if series:
            numeric = all(isinstance(x, (int, float)) for p in series.values() for x in p)
            short = name.split(".", 1)[1]
            figures.append(
                _panels(series, short, title, out / f"vs_{short}.png", categorical=not numeric)
            )
    if not swept:
        series = {"": defaultdict(list)}
        for r in done:
            series[""][setting_label(r)].append(r)
        figures.append(_panels(series, "controller", title, out / "controllers.png", True))
    return figures


def setting_label(row: dict) -> str:
    """``controller`` or ``controller(k=v, ...)`` for a row with parameters."""
    import json

    params = json.loads(row["params"]) if row.get("params") else {}
    if not params:
        return row["controller"]
    return f"{row['controller']}({', '.join(f'{k}={v:g}' if isinstance(v, float) else f'{k}={v}' for k, v in params.items())})"
