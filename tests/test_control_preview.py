"""Tests of avoidman.control.preview: the GA's scoring scene of the preview controllers."""

import numpy as np
import pytest

import avoidman as am
from avoidman.control import ControlContext, MultiplePreview, SinglePreview
from avoidman.errors import InputError
from avoidman.scene import Polygon, PotentialShells, Scene

PLANAR = am.load_robot("planar", lengths=[1.0, 1.0, 1.0, 1.0], load_geometry=False)
SQUARE = Polygon([[1.0, 1.0], [1.6, 1.0], [1.6, 1.6], [1.0, 1.6]], name="square")
SCENE = Scene(SQUARE, PotentialShells(0.1))
Q0 = np.array([0.4, 0.5, -0.3, -0.6])


class Window:
    """A camera that shows ``scene`` now and predicts ``later`` for every future time."""

    def __init__(self, scene, later, target):
        self.scene, self.later, self.velocities = scene, later, ()
        self.target = np.asarray(target, dtype=float)

    def position(self, t):
        t = np.asarray(t, dtype=float)
        return np.broadcast_to(self.target, t.shape + self.target.shape).copy()

    def predict(self, t):
        return self.later


def started(margin, scene=SCENE, seed=4):
    controller = MultiplePreview(shell_margin=margin)
    controller.reset(ControlContext(PLANAR, scene, q0=Q0.copy(), dt=1 / 30, seed=seed))
    return controller


def test_the_ga_scores_with_the_first_shell_widened_by_the_margin():
    controller = started(0.04)
    scored = controller.ga.scene
    assert scored is not SCENE and scored.objects == SCENE.objects
    np.testing.assert_allclose(scored.shells.boundaries, [0.0, 0.14, 0.24, 0.34])
    target = PLANAR.ee_position(Q0)[PLANAR.task_rows]
    window = Window(SCENE, SCENE, target)
    command = controller.command(0.0, Q0, window)
    # each offered shape's fitness is its AMSIP against the widened shells, not the scene's
    for shape, fitness in zip(command.future_shapes, command.future_fitness, strict=True):
        wide = am.amsip(PLANAR, shape[None], scored)[0]
        assert fitness == pytest.approx(wide, rel=1e-9, abs=1e-9)
    population = controller.ga.step_many(np.repeat(target[None], 1, axis=0))[0]
    assert population.fitness == pytest.approx(
        am.amsip(PLANAR, population.q[None], scored)[0], rel=1e-9, abs=1e-9
    )


def test_the_scored_scene_is_made_once_per_scene_and_none_without_a_margin():
    controller = started(0.02)
    moved = Scene(Polygon(SQUARE.vertices + 0.05, name="square"), PotentialShells(0.1))
    first, again = controller.scored_scene(moved), controller.scored_scene(moved)
    assert first is again and first.shells.margin == 0.02 and first.objects == moved.objects
    assert controller.scored_scene(None) is None
    plain = started(0.0)
    assert plain.ga.scene is SCENE and plain.scored_scene(moved) is moved


def test_predicted_scenes_are_scored_widened_too():
    """In a world the camera predicts (a moved object), every future shape is scored against the
    prediction with the widened shells."""
    controller = started(0.05)
    later = Scene(Polygon(SQUARE.vertices - [0.3, 0.0], name="square"), PotentialShells(0.1))
    target = PLANAR.ee_position(Q0)[PLANAR.task_rows]
    command = controller.command(0.0, Q0, Window(SCENE, later, target))
    scored = controller.scored_scene(later)
    for shape, fitness in zip(command.future_shapes, command.future_fitness, strict=True):
        assert fitness == pytest.approx(am.amsip(PLANAR, shape[None], scored)[0], abs=1e-9)


def test_a_margin_keeps_the_offered_shapes_further_out():
    """After 60 generations the best shape of the plain score lies inside the widened shells'
    reach (0.3 + 0.15 m: only the plain shells' 0.3 m matter to it); the widened score's best
    has left that reach."""
    target = PLANAR.ee_position(Q0)[PLANAR.task_rows]
    clearance = {}
    for margin in (0.0, 0.15):
        controller = started(margin, seed=2)
        for _ in range(60):
            best = controller.ga.step_many(target[None])[0]
        tips = PLANAR.tip_positions(best.q)
        clearance[margin] = float(np.min(SCENE.link_distances(tips[None]).distance))
    reach = SCENE.shells.widened(0.15).outer_radius
    assert clearance[0.0] < reach < clearance[0.15]


@pytest.mark.parametrize("margin", [-0.01, np.nan, "2cm"])
def test_a_bad_margin_is_refused_by_name(margin):
    with pytest.raises(InputError, match="shell_margin"):
        MultiplePreview(shell_margin=margin)
    with pytest.raises(InputError, match="shell_margin"):
        SinglePreview(shell_margin=margin)
