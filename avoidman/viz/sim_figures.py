"""Figures of a simulation run: S over time, singular values over time, snapshots of the arm."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from .plots import draw_planar_arm, draw_scene, link_color, new_figure, save_figure


def plot_s_over_time(logs: Mapping[str, object], path, symlog: bool = True) -> Path:
    """S(t) of one or several runs (one line each), collisions marked; written to ``path``."""
    figure = new_figure(8, 4.2)
    ax = figure.subplots()
    for label, log in logs.items():
        line = ax.plot(log.t, log.S, label=label, lw=1.4)[0]
        if log.collided.any():
            first = log.t[log.collided][0]
            ax.axvline(first, color=line.get_color(), ls=":", lw=1)
            ax.plot(log.t[log.collided], log.S[log.collided], "x", color=line.get_color(), ms=3)
    ax.axhline(0.0, color="0.3", lw=0.8)
    if symlog:
        ax.set_yscale("symlog", linthresh=100.0)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("AMSIP S")
    ax.set_title("S over time (dotted: first collision; x: colliding steps)")
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    save_figure(figure, path)
    return Path(path)


def plot_singular_values(log, links: Sequence[int], path, length_unit: float = 1.0) -> Path:
    """Singular values of ¹M_i over time, one panel per link (as published for the PA10)."""
    figure = new_figure(7, 1.8 * len(links))
    axes = figure.subplots(len(links), 1, sharex=True)
    axes = np.atleast_1d(axes)
    for ax, link in zip(axes, links, strict=True):
        values = log.sv[:, link - 1, :] / length_unit
        for j in range(values.shape[1]):
            ax.plot(
                log.t,
                values[:, j],
                color=link_color(link),
                lw=1.3,
                alpha=1.0 - 0.3 * j,
                label=f"σ{j + 1}",
            )
        ax.set_ylabel(f"link {link}")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=7, ncols=values.shape[1])
    axes[-1].set_xlabel("time [s]")
    unit = "m" if length_unit == 1.0 else f"{length_unit:g} m"
    axes[0].set_title(f"singular values of the avoidance matrices ¹M_i [{unit}/rad]")
    save_figure(figure, path)
    return Path(path)


def plot_planar_snapshots(
    robot, log, scene, times: Sequence[float], path, length_unit: float = 1.0, columns: int = 4
) -> Path:
    """The arm with its avoidance ellipses at the given times, with the object and the path."""
    rows = int(np.ceil(len(times) / columns))
    figure = new_figure(3.2 * columns, 3.0 * rows)
    axes = figure.subplots(rows, columns)
    axes = np.atleast_1d(axes).ravel()
    for ax, when in zip(axes, times, strict=False):
        k = int(np.argmin(np.abs(log.t - when)))
        if scene is not None:  # a moving world as it was at that time
            draw_scene(ax, scene.at(float(log.t[k])), length_unit=length_unit)
        ax.plot(log.target[:, 0] / length_unit, log.target[:, 1] / length_unit, "k--", lw=0.7)
        draw_planar_arm(ax, robot, log.q[k], length_unit=length_unit, target=log.target[k])
        flag = " collision" if log.collided[k] else ""
        ax.set_title(f"t = {log.t[k]:.0f} s, S = {log.S[k]:.4g}{flag}", fontsize=8)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=6)
    for ax in axes[len(times) :]:
        ax.axis("off")
    save_figure(figure, path)
    return Path(path)
