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


# ----------------------------------------------------------------------------- moving worlds


def _square(center, half, name):
    c = np.asarray(center, float)
    return Polygon(c + half * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]), name=name)


@pytest.fixture(scope="module")
def hidden_world():
    """A planar arm, a path along y = 1 m, and objects the camera (0.25 m) sees at some times
    only: one beside the path ahead, one that appears later, one far from the path that moves
    in, and one never seen (far below the path, near the base's side)."""
    from avoidman.scene import ConstantVelocity, DynamicScene, MovingObject

    robot = am.load_robot("planar", lengths=[1, 1, 1, 1], load_geometry=False)
    path = Polyline(np.array([[0.6, 1.0], [1.6, 1.0]]), speed=0.1)
    scene = DynamicScene(
        [
            _square([1.3, 1.25], 0.05, "ahead"),  # 0.2 m off the path at x = 1.3
            MovingObject(_square([0.9, 1.2], 0.03, "late"), t_on=1.5),
            MovingObject(_square([0.95, 2.0], 0.05, "falling"), ConstantVelocity([0.0, -0.2])),
            _square([-1.2, -0.8], 0.1, "hidden"),
        ],
        PotentialShells(0.05),
    )
    return robot, path, scene


def brute_visible(obj, path, t, horizon, radius, samples=3000):
    """Visibility by a dense sampling of r_d([t, t + horizon]) (independent of sim.fov)."""
    times = np.linspace(t, min(t + horizon, path.duration), samples)
    return float(np.min(obj.signed_distance(path.position(times)))) <= radius


def shapes_reachable(root):
    import gc

    from avoidman.scene import Box, Mesh, Sphere

    seen, stack, found = set(), [root], []
    while stack:
        obj = stack.pop()
        if id(obj) in seen or isinstance(obj, (type, np.ndarray, str, bytes, int, float)):
            continue
        seen.add(id(obj))
        if isinstance(obj, (Polygon, Box, Sphere, Mesh)):
            found.append(obj)
        stack.extend(gc.get_referents(obj))
    return found


class Probe(NoPreview):
    """An on-line controller that records every working object it can reach."""

    name = "probe"
    horizon = 3.0

    def reset(self, context):
        super().reset(context)
        self.log = [(0.0, shapes_reachable(context))]

    def command(self, t, q, window, state=None):
        window.predict(t + self.horizon)
        self.log.append((t, shapes_reachable(window) + shapes_reachable(self)))
        return super().command(t, q, window, state)


def test_nothing_unseen_reaches_an_on_line_controller(hidden_world):
    from avoidman.sim.fov import PathFieldOfView

    robot, path, scene = hidden_world
    probe = Probe()
    fov = PathFieldOfView(0.25)
    q0 = am.optimize.planar_ik(np.ones(4), np.array([0.4, 1.2]), path.position(0.0))[0]
    log = simulate(robot, path, probe, scene=scene, fov=fov, q0=q0, duration=4.0, progress=False)
    names_seen = set()
    for t, reached in probe.log:
        world = {o.name: o for o in scene.at(t).objects}
        for shape in reached:
            truth = world[shape.name]  # present at t, so not something that has not appeared
            assert brute_visible(truth, path, t, probe.horizon, 0.25), (t, shape.name)
            names_seen.add(shape.name)
    assert names_seen == {"ahead", "late", "falling"}  # each seen at some time, "hidden" never
    counts = {len({s.name for s in r}) for _, r in probe.log}
    assert max(counts) >= 2 and log.visible_objects.max() >= 2


def test_off_line_controllers_get_the_world_at_t0_and_the_oracle_the_true_one(hidden_world):
    robot, path, scene = hidden_world

    class Offline(NoPreview):
        name = "offline probe"
        offline = True

    class Oracle(Offline):
        name = "oracle probe"
        oracle = True

    q0 = am.optimize.planar_ik(np.ones(4), np.array([0.4, 1.2]), path.position(0.0))[0]
    offline, oracle = Offline(), Oracle()
    for controller in (offline, oracle):
        simulate(robot, path, controller, scene=scene, q0=q0, duration=0.2, progress=False)
    known = offline.context.scene
    assert sorted(o.name for o in known.objects) == ["ahead", "falling", "hidden"]  # no "late"
    assert not known.moving and known.at(3.0) is known  # frozen at its t = 0 poses
    assert oracle.context.scene is scene


def test_collisions_are_measured_against_the_true_moving_world(hidden_world):
    from avoidman.scene import ConstantVelocity, DynamicScene, MovingObject

    robot, path, _ = hidden_world
    q0 = am.optimize.planar_ik(np.ones(4), np.array([0.4, 1.2]), path.position(0.0))[0]
    tips = robot.tip_positions(q0)
    joint = tips[2, :2]  # a disc that drives into the standing arm's joint 2 at t = 1 s
    disc = MovingObject(
        _square(joint + np.array([0.3, 0.0]), 0.05, "ram"), ConstantVelocity([-0.3, 0.0])
    )
    scene = DynamicScene([disc], PotentialShells(0.05))
    log = simulate(robot, path, NoPreview(), scene=scene, q0=q0, duration=2.0, progress=False)
    first = log.summary()["first_collision_time_s"]
    # its edge starts 0.25 m from joint 2, beyond the shells (0.15 m), and closes at 0.3 m/s
    assert not log.collided[0] and log.U[0] == 0.0
    assert first is not None and 0.3 < first <= 0.25 / 0.3 + 1e-9
    assert log.collisions[0].object_name == "ram"
    assert log.U[round(first * 30)] <= -40000.0


def test_logged_clearance_is_the_exact_link_distance(planar_case):
    robot, path, scene = planar_case
    log = simulate(robot, path, NoPreview(), scene=scene, duration=6.0, progress=False, seed=1)
    exact = scene.link_distances(log.tips).distance  # (steps, n)
    np.testing.assert_array_equal(log.link_clearance, exact)
    np.testing.assert_array_equal(log.clearance, exact.min(axis=1))
    np.testing.assert_array_equal(log.clearance_non_ee, exact[:, :-1].min(axis=1))
    # never more clearance than a dense sampling of the logged shapes finds
    dense = scene.signed_distance(am.scene.points_along_links(log.tips, 1000)).min(axis=(1, 2))
    assert np.all(log.clearance <= dense + 1e-12)
    np.testing.assert_array_equal(log.collided, log.clearance <= 0.0)
    summary = log.summary()
    assert summary["min_clearance_m"] == pytest.approx(float(log.clearance.min()))
    assert summary["min_non_ee_clearance_m"] == pytest.approx(float(log.clearance_non_ee.min()))
    free = simulate(robot, path, NoPreview(), duration=1.0, progress=False, seed=1)
    assert free.summary()["min_clearance_m"] is None  # no working object: no clearance


def test_a_link_crossing_a_post_between_its_sample_points_is_a_collision(planar_case):
    robot, path, _ = planar_case
    q0 = am.optimize.planar_ik(np.ones(4), np.array([0.3, 0.4]), np.array([1.0, 1.0]))[0]
    tips = robot.tip_positions(q0)
    # a 1 cm post across link 2, centred between its 5th and 6th sample points
    centre = tips[1, :2] + (4.5 / 9) * (tips[2, :2] - tips[1, :2])
    along = (tips[2, :2] - tips[1, :2]) / np.linalg.norm(tips[2, :2] - tips[1, :2])
    across = np.array([-along[1], along[0]])
    signs = ((-1, -1), (1, -1), (1, 1), (-1, 1))
    corners = [centre + 0.005 * sa * along + 0.2 * sb * across for sa, sb in signs]
    post = Scene([Polygon(np.array(corners))])
    assert np.all(post.point_distances(tips) > 0.0)
    log = simulate(robot, path, NoPreview(), scene=post, q0=q0, duration=0.1, progress=False)
    assert log.collided[0] and log.collisions[0].link == 2
    assert log.summary()["first_collision_time_s"] == 0.0
    assert log.clearance[0] == pytest.approx(-0.005, abs=1e-9)
    assert log.U[0] <= post.shells.collision_value


def test_non_ee_clearance_leaves_out_every_link_that_ends_at_the_ee():
    # the PA10's link 7 has length 0, so its link 6 ends at the EE point too
    robot = am.load_robot("pa10", load_geometry=False)
    q0 = np.array([0.3, 0.6, 0.2, 1.2, 0.1, 0.8, 0.0])
    start = robot.ee_position(q0)
    path = Polyline(np.array([start, start + np.array([0.0, 0.05, 0.0])]), speed=0.05)
    wall = Scene([am.scene.Box(start + np.array([0.0, 0.0, 0.12]), [1.0, 1.0, 0.1])])
    log = simulate(robot, path, NoPreview(), scene=wall, q0=q0, duration=0.5, progress=False)
    np.testing.assert_array_equal(log.clearance_non_ee, log.link_clearance[:, :5].min(axis=1))
    assert np.all(log.clearance <= log.clearance_non_ee)


def test_a_camera_with_memory_keeps_the_standing_objects_it_saw_and_nothing_else(hidden_world):
    """With ``memory=True`` each period's window holds what is in view and the standing objects
    seen before: every object in it was in view at that or an earlier period (dense sampling),
    "ahead" stays after it leaves the view, the moving "falling" only while in view."""
    from avoidman.sim.fov import PathFieldOfView

    robot, path, scene = hidden_world

    class Windows(NoPreview):
        name = "window probe"
        horizon = 3.0

        def reset(self, context):
            super().reset(context)
            self.log = []

        def command(self, t, q, window, state=None):
            self.log.append((t, [o.name for o in window.scene.objects]))
            return super().command(t, q, window, state)

    probe = Windows()
    fov = PathFieldOfView(0.25, memory=True)
    q0 = am.optimize.planar_ik(np.ones(4), np.array([0.4, 1.2]), path.position(0.0))[0]
    simulate(robot, path, probe, scene=scene, fov=fov, q0=q0, duration=10.0, progress=False)
    seen, recalled = set(), set()
    for t, names in probe.log:
        world = {o.name: o for o in scene.at(t).objects}
        in_view = {  # dense sampling overstates the distance by half its step (0.05 mm here)
            name for name, o in world.items() if brute_visible(o, path, t, probe.horizon, 0.2501)
        }
        seen |= in_view
        for name in names:
            assert name in seen, (t, name)  # never something not seen before
            if name not in in_view:
                assert name != "falling", t  # a moving object is not remembered
                recalled.add(name)
    assert "hidden" not in seen and "ahead" in recalled
