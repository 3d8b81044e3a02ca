"""Matplotlib figures: arms with their ellipses, maps with peaks, on the Agg backend."""

import matplotlib
import numpy as np
import pytest
from matplotlib.patches import Ellipse

import avoidman as am
from avoidman.optimize.maps import distribution_map
from avoidman.scene import Polygon, PotentialShells, Scene
from avoidman.viz.plots import (
    draw_planar_arm,
    draw_scene,
    link_color,
    new_figure,
    plot_map,
    save_figure,
)


def test_figures_draw_on_an_agg_canvas():
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    assert isinstance(new_figure().canvas, FigureCanvasAgg)


def test_arm_has_one_filled_ellipse_for_the_complete_link_and_segments_for_partial_ones(planar4):
    q = np.deg2rad([41.0, 105.0, 145.9, 113.6])
    figure = new_figure()
    ax = figure.add_subplot()
    analysis = draw_planar_arm(ax, planar4, q, length_unit=0.01, ellipse_scale=0.5)
    assert analysis.kind.tolist() == ["partial", "complete", "partial", "none"]
    ellipses = [p for p in ax.patches if isinstance(p, Ellipse)]
    assert len(ellipses) == 1
    sigma = analysis.singular_values[1] / 0.01 * 0.5  # link 2, in cm, at the drawing scale
    np.testing.assert_allclose([ellipses[0].width, ellipses[0].height], 2 * sigma, rtol=1e-12)
    np.testing.assert_allclose(ellipses[0].center, analysis.tips[2, :2] / 0.01)
    assert np.allclose(ellipses[0].get_edgecolor()[:3], link_color(2))
    # segments of links 1 and 3: length 2σ·scale, centred at the tips
    for link in (1, 3):
        lines = [
            line
            for line in ax.lines
            if np.allclose(matplotlib.colors.to_rgb(line.get_color()), link_color(link))
            and line.get_linewidth() == 4
        ]
        assert len(lines) == 1
        x, y = lines[0].get_data()
        length = np.hypot(x[1] - x[0], y[1] - y[0])
        expected = 2 * analysis.singular_values[link - 1, 0] / 0.01 * 0.5
        np.testing.assert_allclose(length, expected, rtol=1e-12)
        np.testing.assert_allclose([np.mean(x), np.mean(y)], analysis.tips[link, :2] / 0.01)


def test_map_plot_marks_the_peaks_and_saves_a_png(planar4, tmp_path):
    dmap = distribution_map(planar4, [1.0, 1.0], "amsi", step_deg=6.0, progress=False)
    figure = new_figure()
    ax = figure.add_subplot()
    peaks = plot_map(ax, dmap, peaks=3)
    assert len(peaks) == 3
    marked = [line.get_data() for line in ax.lines]
    for peak, (x, y) in zip(peaks, marked, strict=True):
        np.testing.assert_allclose(np.ravel([x, y]), np.rad2deg(peak.angles))
    image = ax.images[0]
    assert image.get_array().shape == dmap.values.T.shape
    assert np.ma.count_masked(image.get_array()) == (~dmap.reachable).sum()
    save_figure(figure, tmp_path / "map.png")
    assert (tmp_path / "map.png").read_bytes()[:4] == b"\x89PNG"


def test_scene_and_amsip_map_draw(planar4, tmp_path):
    block = Polygon([[0.9, 0.63], [1.6, 0.63], [1.6, 1.2], [0.9, 1.2]])
    scene = Scene(block, PotentialShells(0.05))
    dmap = distribution_map(
        planar4, [1.2, 0.5], "amsip", scene=scene, step_deg=10.0, progress=False
    )
    figure = new_figure()
    left, right = figure.subplots(1, 2)
    plot_map(left, dmap, peaks=0)
    draw_scene(right, scene, length_unit=0.01)
    assert len(right.patches) == 1 and len(right.collections) >= 1
    save_figure(figure, tmp_path / "scene.png")


def test_bad_drawing_inputs_give_clear_errors(planar4):
    ax = new_figure().add_subplot()
    with pytest.raises(ValueError, match="one configuration"):
        draw_planar_arm(ax, planar4, np.zeros((2, 4)))
    with pytest.raises(ValueError, match="ellipse_scale"):
        draw_planar_arm(ax, planar4, np.zeros(4) + 0.3, ellipse_scale=-1)
    analysis = am.analyze(planar4, np.zeros(4) + 0.3)
    with pytest.raises(ValueError, match="another configuration"):
        draw_planar_arm(ax, planar4, np.zeros(4) + 0.4, analysis=analysis)
