"""The simulation loop and the controllers: tracking, null space, camera window, limits."""

import numpy as np
import pytest

import avoidman as am
from avoidman.control import MultiplePreview, NoPreview, PathPlanning, SinglePreview
from avoidman.scene import Polygon, PotentialShells, Scene
from avoidman.sim.loop import simulate
from avoidman.sim.paths import Polyline
from avoidman.sim.window import OutsideWindowError, PreviewWindow


@pytest.fixture(scope="module")
def planar_case():
    robot = am.load_robot("planar", lengths=[1, 1, 1, 1], load_geometry=False)
    path = Polyline(np.array([[1.0, 1.0], [1.6, 1.0], [1.6, 1.5]]), speed=0.1)
    scene = Scene(
        [Polygon(np.array([[1.1, 0.2], [1.5, 0.2], [1.5, 0.9], [1.1, 0.9]]))],
        shells=PotentialShells(0.05),
    )
    return robot, path, scene


CONTROLLERS = [
    lambda: NoPreview(),
    lambda: NoPreview(gradient_gain=1e-7),
    lambda: SinglePreview(horizon=3.0),
    lambda: MultiplePreview(horizon=1.5),
    lambda: PathPlanning(sample_period=1.0, map_step_deg=6.0),
]


@pytest.mark.parametrize("make", CONTROLLERS)
def test_every_controller_tracks_the_path_and_keeps_the_null_space(planar_case, make):
    robot, path, scene = planar_case
    log = simulate(robot, path, make(), scene=scene, duration=6.0, progress=False, seed=1)
    assert log.steps == 181
    assert np.max(log.tracking_error) < 1e-3
    assert np.max(log.null_leak) < 1e-9  # L_n v never changes the EE velocity
    summary = log.summary()
    for key in (
        "controller",
        "collided",
        "first_collision_time_s",
        "min_S",
        "mean_S",
        "max_tracking_error_m",
        "max_joint_speed_rad_s",
        "saturated_steps",
        "wall_time_s",
    ):
        assert key in summary
    np.testing.assert_allclose(log.tips[:, -1, :2], log.target, atol=1e-3)


class StrictWindow(PreviewWindow):
    """A camera window that also records the furthest time read relative to t."""

    furthest = 0.0

    def _check(self, times):
        times = super()._check(times)
        StrictWindow.furthest = max(StrictWindow.furthest, float(np.max(times - self.t)))
        return times


def test_preview_controllers_read_the_path_only_inside_their_window(planar_case):
    robot, path, scene = planar_case
    controller = MultiplePreview(horizon=1.0, weights=(0.5, 0.5))
    StrictWindow.furthest = 0.0
    simulate(
        robot,
        path,
        controller,
        scene=scene,
        duration=2.0,
        progress=False,
        window_factory=StrictWindow,
    )
    assert 0.0 < StrictWindow.furthest <= 2.0 + 1e-9
    assert controller.context.path is None  # the whole path is only for off-line planners
    window = PreviewWindow(path, 1.0, 0.5)
    with pytest.raises(OutsideWindowError, match="outside the camera window"):
        window.position(1.6)
    with pytest.raises(OutsideWindowError):
        window.position(0.5)


def test_joint_limits_hold_and_saturation_is_logged():
    robot = am.load_robot("pa10", load_geometry=False)
    q0 = np.array([0.3, 0.6, 0.2, 1.2, 0.1, 0.8, 0.0])
    start = robot.ee_position(q0)
    path = Polyline(np.array([start, start + np.array([0.0, 0.15, 0.0])]), speed=0.05)

    class Violent(NoPreview):
        name = "violent"

        def command(self, t, q, window, state=None):  # drives S3 hard against its limit
            from avoidman.control import Command

            return Command(np.array([0.0, 0.0, 50.0, 0.0, 0.0, 0.0, 0.0]))

    log = simulate(robot, path, Violent(), q0=q0, duration=3.0, progress=False)
    assert log.summary()["saturated_steps"] > 0
    assert np.all(log.q <= robot.upper + 1e-12) and np.all(log.q >= robot.lower - 1e-12)
    assert np.all(np.abs(log.qdot) <= robot.velocity_limit * (1 + 1e-9))


def test_collisions_are_logged_with_time_link_and_point(planar_case):
    robot, path, _ = planar_case
    # an object right on the first links of the initial shape
    q0 = am.optimize.planar_ik(np.ones(4), np.array([0.3, 0.4]), np.array([1.0, 1.0]))[0]
    tips = robot.tip_positions(q0)
    middle = 0.5 * (tips[1] + tips[2])[:2]
    blocker = Scene([Polygon(middle + 0.05 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]))])
    log = simulate(robot, path, NoPreview(), scene=blocker, q0=q0, duration=1.0, progress=False)
    assert log.collided[0] and log.collisions
    first = log.collisions[0]
    assert first.time == 0.0 and first.link == 2
    stopped = simulate(
        robot,
        path,
        NoPreview(),
        scene=blocker,
        q0=q0,
        duration=1.0,
        progress=False,
        stop_on_collision=True,
    )
    assert stopped.steps == 1


def test_a_start_off_the_path_is_refused(planar_case):
    robot, path, _ = planar_case
    with pytest.raises(ValueError, match="away from the path start"):
        simulate(robot, path, NoPreview(), q0=np.zeros(4), duration=1.0, progress=False)
