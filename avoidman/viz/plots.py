"""Matplotlib figures: planar arms with their avoidance ellipses, distribution maps with peaks.

Everything draws on the Agg backend through :func:`new_figure` (a ``Figure`` with an Agg canvas,
never pyplot), so no window is ever opened and the user's pyplot backend is left alone.

Colours:

- links: dark grey lines; joints: white discs with a dark edge; the base: a black square; the EE:
  a red dot; a target: a red ``+``.
- avoidance ellipses, one colour per link from matplotlib's ``tab10`` cycle (link 1 blue, link 2
  orange, link 3 green, link 4 red, …): a *complete* ellipse (rank m) is a filled, half-transparent
  ellipse with an edge of the same colour; a *partial* one (rank 1) is a thick segment of length
  2σ_1 through the tip; rank 0 draws nothing.
- working objects: light grey fill with a dark edge; potential shells: dotted grey contours of the
  signed distance at Δh, 2Δh, ….
- maps: ``viridis`` over the reachable cells, unreachable cells light grey; for AMSIP the scale
  starts at 0 and cells with S < 0 (too close or colliding) are black. Peaks are white circles
  numbered 1, 2, … by value.
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.patches import Ellipse
from matplotlib.patches import Polygon as PolygonPatch

from .._validation import check_nonnegative, check_positive
from ..analysis import AvoidanceAnalysis, analyze
from ..errors import InputError
from ..scene import Polygon, Scene

#: Colour cycle of the per-link ellipses.
LINK_COLORS = tuple(matplotlib.colormaps["tab10"].colors)

#: Default drawing scale of the ellipses: semi-axis drawn = ``ellipse_scale · σ``.
DEFAULT_ELLIPSE_SCALE = 0.25


def new_figure(width: float = 6.4, height: float = 4.8, dpi: int = 100) -> Figure:
    """A matplotlib ``Figure`` on an Agg canvas (no pyplot, no window)."""
    figure = Figure(figsize=(width, height), dpi=dpi, layout="constrained")
    FigureCanvasAgg(figure)
    return figure


def save_figure(figure: Figure, path, dpi: int | None = None) -> None:
    """Write ``figure`` to ``path`` (the format follows the suffix, e.g. ``.png``)."""
    figure.savefig(path, dpi=dpi)


def link_color(link: int) -> tuple[float, float, float]:
    """The colour of link ``link`` (1-based) in every figure."""
    return LINK_COLORS[(link - 1) % len(LINK_COLORS)]


def draw_planar_arm(
    ax,
    robot,
    q,
    analysis: AvoidanceAnalysis | None = None,
    ellipse_scale: float = DEFAULT_ELLIPSE_SCALE,
    length_unit: float = 1.0,
    ellipses: bool = True,
    target=None,
    alpha: float = 0.35,
):
    """Draw a planar arm in the xy-plane with the avoidance ellipse of every link at its tip.

    The ellipse of link i is ``{tip_i + s · U diag(σ) u : ‖u‖ ≤ 1}`` with s = ``ellipse_scale``,
    σ and U the semi-axes and directions of ¹M_i (docs/theory.md §3). Semi-axes are velocities (per
    radian), so the scale only decides how large they look; it is the same for every link, so
    links compare.

    Args:
        ax: a matplotlib ``Axes``.
        robot: a planar :class:`~avoidman.kinematics.Robot` (joints about z).
        q: configuration (n,).
        analysis: a precomputed :func:`avoidman.analyze` of q (computed when None).
        ellipse_scale: drawing scale of the semi-axes (plotted length per σ, both in
            ``length_unit``).
        length_unit: metres per plotted unit (0.01 plots centimetres).
        ellipses: draw the avoidance ellipses.
        target: optional EE target (2,) in metres, drawn as a red ``+``.
        alpha: fill transparency of complete ellipses.

    Returns:
        The analysis used (so callers can print its numbers).

    Raises:
        InputError: q of the wrong shape, an analysis of another configuration, a bad scale.
    """
    q = robot.check_q(q)
    if q.ndim != 1:
        raise InputError(f"draw_planar_arm draws one configuration, got q of shape {q.shape}")
    ellipse_scale = check_nonnegative(ellipse_scale, "ellipse_scale")
    length_unit = check_positive(length_unit, "length_unit")
    if analysis is None:
        analysis = analyze(robot, q)
    elif analysis.q.shape != q.shape or not np.allclose(analysis.q, q):
        raise InputError("analysis belongs to another configuration than q")
    points = analysis.tips[:, :2] / length_unit
    if ellipses:
        for i in range(1, robot.n):
            _draw_link_ellipse(ax, analysis, i, points[i], ellipse_scale / length_unit, alpha)
    ax.plot(points[:, 0], points[:, 1], "-", color="0.2", lw=3, solid_capstyle="round", zorder=3)
    ax.plot(points[1:-1, 0], points[1:-1, 1], "o", ms=7, mfc="white", mec="0.2", zorder=4)
    ax.plot(points[0, 0], points[0, 1], "s", ms=9, color="black", zorder=4)
    ax.plot(points[-1, 0], points[-1, 1], "o", ms=6, color="red", zorder=5)
    if target is not None:
        draw_target(ax, target, length_unit)
    ax.set_aspect("equal")
    return analysis


def _draw_link_ellipse(ax, analysis, link: int, center, scale: float, alpha: float) -> None:
    draw_ellipse(ax, analysis.ellipsoid(link), center, scale, link_color(link), alpha)


def draw_ellipse(
    ax,
    ellipsoid,
    center,
    scale: float = 1.0,
    color="0.3",
    alpha: float = 0.35,
    fill: bool = True,
    lw: float = 1.5,
    zorder: int = 2,
) -> None:
    """One planar ellipsoid at ``center``: a filled ellipse (rank 2), a segment (rank 1), or nothing.

    The drawn set is ``{center + s · U diag(r) u : ‖u‖ ≤ 1}`` with s = ``scale`` and r, U the
    ellipsoid's radii and rotation (an avoidance ellipsoid, docs/theory.md §3, or a classical
    manipulability ellipsoid, §4). A segment has length 2 s r_1 along the first axis.

    Args:
        ax: a matplotlib ``Axes``.
        ellipsoid: an :class:`~avoidman.nullspace.Ellipsoid` whose first two task rows are x, y.
        center: (2,) where to draw it, in plotted units.
        scale: plotted length per unit of the radii.
        color: edge and fill colour.
        alpha: fill transparency of a full ellipse (``fill=False``: an outline only).
        fill: fill a full ellipse.
        lw: line width of the outline (a segment is drawn ``lw + 2.5`` thick).
        zorder: drawing order.
    """
    if ellipsoid.rank == 0:
        return
    sigma = np.asarray(ellipsoid.radii) * scale
    axes = np.asarray(ellipsoid.rotation)[:2, :2]
    center = np.asarray(center, dtype=float)[:2]
    if ellipsoid.rank >= 2:
        angle = np.degrees(np.arctan2(axes[1, 0], axes[0, 0]))
        ax.add_patch(
            Ellipse(
                center,
                width=2 * sigma[0],
                height=2 * sigma[1],
                angle=angle,
                facecolor=to_rgba(color, alpha) if fill else "none",
                edgecolor=color,
                lw=lw,
                zorder=zorder,
            )
        )
    else:
        half = axes[:, 0] * sigma[0]
        ax.plot(
            [center[0] - half[0], center[0] + half[0]],
            [center[1] - half[1], center[1] + half[1]],
            "-",
            color=color,
            lw=lw + 2.5,
            solid_capstyle="butt",
            zorder=zorder,
        )


def draw_target(ax, target, length_unit: float = 1.0) -> None:
    """A red ``+`` at the EE target (metres)."""
    target = np.asarray(target, dtype=float) / length_unit
    ax.plot(target[0], target[1], "+", color="red", ms=14, mew=2, zorder=6)


def draw_scene(ax, scene: Scene, length_unit: float = 1.0, shells: bool = True) -> None:
    """The polygons of a planar scene, filled, and the boundaries of its potential shells.

    Args:
        ax: a matplotlib ``Axes``.
        scene: an :class:`avoidman.scene.Scene` whose objects are polygons.
        length_unit: metres per plotted unit.
        shells: draw the shell boundaries (contours of the signed distance).
    """
    polygons = [obj for obj in scene.objects if isinstance(obj, Polygon)]
    for polygon in polygons:
        ax.add_patch(
            PolygonPatch(
                polygon.vertices / length_unit,
                closed=True,
                facecolor="0.85",
                edgecolor="0.3",
                lw=1.2,
                zorder=1,
            )
        )
    if shells and polygons and scene.shells.n_shells > 0:
        low = np.min([p.bounds[0] for p in polygons], axis=0) - scene.shells.outer_radius * 1.2
        high = np.max([p.bounds[1] for p in polygons], axis=0) + scene.shells.outer_radius * 1.2
        x = np.linspace(low[0], high[0], 300)
        y = np.linspace(low[1], high[1], 300)
        grid = np.stack(np.meshgrid(x, y), axis=-1)
        distance = scene.signed_distance(grid)
        ax.contour(
            x / length_unit,
            y / length_unit,
            distance,
            levels=scene.shells.boundaries[1:],
            colors="0.5",
            linestyles=":",
            linewidths=0.8,
            zorder=1,
        )


def plot_map(
    ax,
    dmap,
    peaks: int | Sequence = 4,
    cmap: str = "viridis",
    colorbar: bool = True,
    min_separation_deg: float = 20.0,
    title: str | None = None,
):
    """A distribution map as a heat map over the two grid joints (degrees), with its peaks.

    Args:
        ax: a matplotlib ``Axes``.
        dmap: a :class:`~avoidman.optimize.maps.DistributionMap`.
        peaks: how many peaks to mark (``dmap.peaks(peaks)``), or a list of
            :class:`~avoidman.optimize.maps.Peak`, or 0 for none.
        cmap: colormap of the reachable values.
        colorbar: add a colour bar.
        min_separation_deg: peak separation when ``peaks`` is a count.
        title: axes title (default: the index and target).

    Returns:
        The peaks drawn (a list).
    """
    values = np.ma.masked_array(dmap.values, mask=~dmap.reachable)
    colors = matplotlib.colormaps[cmap].with_extremes(bad="0.85")
    vmin = None
    if dmap.index == "amsip":
        colors = colors.with_extremes(under="black")
        vmin = 0.0
    degrees = [np.rad2deg(a) for a in dmap.angles]
    step = [d[1] - d[0] if d.size > 1 else 360.0 for d in degrees]
    extent = [
        degrees[0][0] - step[0] / 2,
        degrees[0][-1] + step[0] / 2,
        degrees[1][0] - step[1] / 2,
        degrees[1][-1] + step[1] / 2,
    ]
    image = ax.imshow(
        values.T,
        origin="lower",
        extent=extent,
        cmap=colors,
        vmin=vmin,
        aspect="auto",
        interpolation="nearest",
    )
    if colorbar:
        bar = ax.figure.colorbar(image, ax=ax, extend="min" if vmin is not None else "neither")
        bar.set_label(_INDEX_LABELS.get(dmap.index, dmap.index))
    if isinstance(peaks, (int, np.integer)):
        peaks = dmap.peaks(int(peaks), min_separation_deg) if peaks > 0 else []
    for number, peak in enumerate(peaks, start=1):
        x, y = np.rad2deg(peak.angles)
        ax.plot(x, y, "o", ms=10, mfc="none", mec="white", mew=2)
        ax.annotate(
            str(number),
            (x, y),
            xytext=(6, 6),
            textcoords="offset points",
            color="white",
            fontsize=9,
            fontweight="bold",
        )
    j1, j2 = dmap.joints
    ax.set_xlabel(f"q{j1} [deg]")
    ax.set_ylabel(f"q{j2} [deg]")
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    if title is None:
        unit = _unit_name(dmap.length_unit)
        target = ", ".join(f"{x / dmap.length_unit:g}" for x in dmap.target)
        title = f"{_INDEX_LABELS.get(dmap.index, dmap.index)}, EE at ({target}) {unit}"
    ax.set_title(title)
    return list(peaks)


_INDEX_LABELS = {"amsi": "¹E (AMSI)", "sv_sum": "¹E′ (singular-value sum)", "amsip": "¹S (AMSIP)"}


def _unit_name(length_unit: float) -> str:
    return {1.0: "m", 0.01: "cm", 0.001: "mm"}.get(float(length_unit), f"x {length_unit:g} m")
