"""Distribution maps: values equal direct evaluation, the EE is on the target, peaks are maxima."""

import itertools

import numpy as np
import pytest
from planar_reference import planar_tips

import avoidman as am
from avoidman import indices as ix
from avoidman.errors import ResourceLimitError
from avoidman.optimize.maps import DistributionMap, distribution_map
from avoidman.optimize.planar_ik import planar_ik
from avoidman.scene import Polygon, PotentialShells, Scene

LENGTHS = [1.0, 1.0, 0.5, 0.3]
TARGET = np.array([1.2, 0.5])  # reachable from p_2 only within 0.2 m <= |t - p_2| <= 0.8 m


@pytest.fixture(scope="module")
def robot():
    return am.load_robot("planar", lengths=LENGTHS, load_geometry=False)


@pytest.fixture(scope="module")
def scene():
    block = Polygon([[0.9, 0.63], [1.6, 0.63], [1.6, 1.2], [0.9, 1.2]], name="block")
    return Scene(block, PotentialShells(0.05), points_per_link=10)


def sample_cells(dmap, count, seed=0):
    cells = np.argwhere(dmap.reachable)
    return cells[np.random.default_rng(seed).choice(len(cells), count, replace=False)]


def direct(index, robot, q, scene, **kwargs):
    if index == "amsi":
        return ix.amsi(robot, q, **kwargs)
    if index == "sv_sum":
        return ix.singular_value_sum(robot, q, **kwargs)
    return ix.amsip(robot, q, scene, **kwargs)


@pytest.mark.parametrize("index", ["amsi", "sv_sum", "amsip"])
@pytest.mark.parametrize("branch", ["+", "-", "best"])
def test_map_values_equal_direct_evaluation_at_the_configuration(robot, scene, index, branch):
    dmap = distribution_map(
        robot,
        TARGET,
        index,
        scene=scene,
        step_deg=3.0,
        branch=branch,
        length_unit=0.01,
        progress=False,
    )
    assert dmap.values.shape == (120, 120)
    cells = sample_cells(dmap, 40, seed=len(index))
    q = np.array([dmap.configuration(i, j) for i, j in cells])
    expected = direct(index, robot, q, scene, length_unit=0.01)
    np.testing.assert_allclose(dmap.values[tuple(cells.T)], expected, rtol=1e-8, atol=1e-6)
    # the EE is on the target (planar kinematics written independently)
    np.testing.assert_allclose(
        planar_tips(LENGTHS, q)[:, -1], np.broadcast_to(TARGET, (40, 2)), atol=1e-12
    )
    # the grid joints are the grid angles
    np.testing.assert_allclose(q[:, 0], dmap.angles[0][cells[:, 0]])
    np.testing.assert_allclose(q[:, 1], dmap.angles[1][cells[:, 1]])


def test_unreachable_cells_are_zero_and_the_mask_is_the_workspace_of_the_last_links(robot):
    dmap = distribution_map(robot, TARGET, "amsi", step_deg=2.0, progress=False)
    q1, q2 = np.meshgrid(*dmap.angles, indexing="ij")
    p2 = np.stack([np.cos(q1) + np.cos(q1 + q2), np.sin(q1) + np.sin(q1 + q2)], axis=-1)
    distance = np.linalg.norm(TARGET - p2, axis=-1)
    inside = (distance <= 0.8 - 1e-9) & (distance >= 0.2 + 1e-9)
    outside = (distance > 0.8 + 1e-9) | (distance < 0.2 - 1e-9)
    assert np.all(dmap.reachable[inside]) and not np.any(dmap.reachable[outside])
    assert outside.sum() > 1000 and inside.sum() > 1000  # both kinds of cells are there
    np.testing.assert_array_equal(dmap.values[~dmap.reachable], 0.0)
    assert np.all(dmap.values[dmap.reachable] > 0)
    # the same reachability as planar_ik, cell by cell
    free = np.stack([q1, q2], axis=-1).reshape(-1, 2)
    _, ok = planar_ik(np.array(LENGTHS), free, TARGET, 1)
    np.testing.assert_array_equal(ok.reshape(dmap.values.shape), dmap.reachable)
    with pytest.raises(ValueError, match="unreachable"):
        dmap.configuration(*np.argwhere(~dmap.reachable)[0])


def test_branches_mirror_the_last_joint_and_best_takes_the_larger(robot):
    maps = {
        b: distribution_map(robot, TARGET, "amsi", step_deg=4.0, branch=b, progress=False)
        for b in ("+", "-", "best")
    }
    for sign, key in ((1, "+"), (-1, "-")):
        cells = sample_cells(maps[key], 20)
        q = np.array([maps[key].configuration(i, j) for i, j in cells])
        assert np.all(sign * q[:, 3] >= 0)
        assert np.all(maps[key].branches[maps[key].reachable] == sign)
    np.testing.assert_allclose(maps["best"].values, np.maximum(maps["+"].values, maps["-"].values))
    won = maps["best"].branches
    assert set(np.unique(won[maps["best"].reachable])) == {-1, 1}
    plus = won == 1
    np.testing.assert_allclose(maps["best"].values[plus], maps["+"].values[plus])
    assert not np.allclose(maps["+"].values, maps["-"].values)


def test_peaks_are_separated_local_maxima_in_decreasing_order(robot):
    dmap = distribution_map(robot, TARGET, "amsi", step_deg=2.0, branch="best", progress=False)
    peaks = dmap.peaks(5, min_separation_deg=30.0)
    assert 1 <= len(peaks) <= 5
    values = np.where(dmap.reachable, dmap.values, -np.inf)
    assert peaks[0].value == pytest.approx(dmap.values.max())
    for peak in peaks:
        i, j = peak.index
        n1, n2 = values.shape
        neighbours = [values[(i + a) % n1, (j + b) % n2] for a in (-1, 0, 1) for b in (-1, 0, 1)]
        assert peak.value >= max(neighbours)
        np.testing.assert_allclose(peak.q, dmap.configuration(i, j))
        assert peak.value == pytest.approx(ix.amsi(robot, peak.q), rel=1e-9)
    assert all(a.value >= b.value for a, b in itertools.pairwise(peaks))
    for a in range(len(peaks)):
        for b in range(a):
            delta = np.abs(np.rad2deg(np.subtract(peaks[a].angles, peaks[b].angles))) % 360
            delta = np.minimum(delta, 360 - delta)
            assert np.hypot(*delta) >= 30.0
    assert "Peak(" in repr(peaks[0])


def test_peaks_wrap_around_the_torus():
    values = np.zeros((36, 36))
    values[0, 0] = 5.0  # a peak at the corner ...
    values[35, 35] = 4.0  # ... and its wrapped neighbour, which is no maximum
    values[18, 18] = 3.0
    robot = am.load_robot("planar", lengths=[1, 1, 1, 1], load_geometry=False)
    axis = np.deg2rad(np.arange(36) * 10.0)
    dmap = DistributionMap(
        robot=robot,
        target=np.array([1.0, 1.0]),
        index="amsi",
        joints=(1, 2),
        values=values,
        angles=(axis, axis),
        reachable=np.ones((36, 36), bool),
        branches=np.ones((36, 36), np.int8),
        free=np.zeros(2),
        length_unit=1.0,
        step_deg=10.0,
        branch="+",
    )
    dmap.configuration = lambda i, j: np.zeros(4)  # the geometry does not matter here
    indices = [p.index for p in dmap.peaks(3, min_separation_deg=15.0)]
    assert indices[:2] == [(0, 0), (18, 18)]
    assert (35, 35) not in indices


def test_more_joints_with_fixed_free_joints():
    robot = am.load_robot("planar", lengths=[0.8, 0.7, 0.6, 0.5, 0.4], load_geometry=False)
    target = np.array([1.0, 0.9])
    dmap = distribution_map(
        robot, target, "sv_sum", joints=(1, 3), fixed={2: 0.4}, step_deg=6.0, progress=False
    )
    cells = sample_cells(dmap, 15)
    q = np.array([dmap.configuration(i, j) for i, j in cells])
    np.testing.assert_allclose(q[:, 1], 0.4)
    np.testing.assert_allclose(
        planar_tips(robot.planar_lengths, q)[:, -1], np.broadcast_to(target, (15, 2)), atol=1e-12
    )
    np.testing.assert_allclose(
        dmap.values[tuple(cells.T)], ix.singular_value_sum(robot, q), rtol=1e-9
    )
    same = distribution_map(
        robot, target, "sv_sum", joints=(1, 3), fixed=[0.0, 0.4, 9.0], step_deg=6.0, progress=False
    )
    np.testing.assert_array_equal(same.values, dmap.values)


def test_amsip_map_has_terms_and_negative_values_near_the_object(robot, scene):
    dmap = distribution_map(
        robot, TARGET, "amsip", scene=scene, step_deg=4.0, length_unit=0.01, ke=2.0, progress=False
    )
    np.testing.assert_allclose(dmap.values, 2.0 * dmap.terms["E"] + dmap.terms["U"])
    assert np.any(dmap.values[dmap.reachable] < 0)
    np.testing.assert_array_equal(dmap.values[~dmap.reachable], 0.0)
    assert "amsip" in repr(dmap) and "reachable=" in repr(dmap)


@pytest.mark.parametrize(
    ("arguments", "error", "message"),
    [
        ({"target": [1.0, 0.5, 0.0]}, ValueError, r"target must have shape \(2,\)"),
        ({"target": [np.nan, 0.5]}, ValueError, "finite"),
        ({"index": "volume"}, ValueError, "unknown index 'volume'"),
        ({"index": "amsip"}, ValueError, "needs a scene"),
        ({"joints": (1, 3)}, ValueError, "joint 3 is not free"),
        ({"joints": (2, 2)}, ValueError, "two different joints"),
        ({"branch": "up"}, ValueError, "branch must be one of"),
        ({"step_deg": 7.0}, ValueError, "divide 360"),
        ({"step_deg": 0}, ValueError, "step_deg"),
        ({"step_deg": 0.01}, ResourceLimitError, "grid points per joint"),
        ({"step_deg": 1j}, ValueError, "step_deg must be real"),
        ({"length_unit": -0.01}, ValueError, "length_unit"),
        ({"ke": 2.0}, TypeError, "takes the options"),
        ({"weights": [1, 1]}, ValueError, "weights"),
    ],
)
def test_bad_inputs_give_clear_errors(robot, arguments, error, message):
    kwargs = {"target": TARGET, "step_deg": 10.0, "progress": False, **arguments}
    with pytest.raises(error, match=message):
        distribution_map(robot, **kwargs)


def test_a_non_planar_robot_is_rejected():
    pa10 = am.load_robot("pa10", load_geometry=False)
    with pytest.raises(ValueError, match="planar arm"):
        distribution_map(pa10, [0.5, 0.5], step_deg=10.0, progress=False)


def run_map_command(argv):
    """``avoidman map ...`` through its own parser (independent of the COMMANDS registry)."""
    import argparse

    from avoidman.cli import map as map_command

    parser = argparse.ArgumentParser(prog="avoidman")
    map_command.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    return args.handler(args)


def test_map_command_writes_a_png_and_prints_the_peaks(tmp_path, capsys):
    out = tmp_path / "map.png"
    argv = ["map", "planar4", "--target", "100", "100", "--unit", "cm", "--step", "5"]
    assert run_map_command([*argv, "--out", str(out), "--no-progress", "--peaks", "2"]) == 0
    assert out.stat().st_size > 10_000 and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = capsys.readouterr().out
    assert "peak 1: amsi = " in text and "peak 2: amsi = " in text and "peak 3" not in text


def test_map_command_amsip_needs_a_scenario(tmp_path):
    with pytest.raises(ValueError, match="needs --scenario"):
        run_map_command(
            [
                "map",
                "planar4",
                "--target",
                "1",
                "1",
                "--index",
                "amsip",
                "--out",
                str(tmp_path / "x.png"),
            ]
        )


def test_both_engines_count_links_that_cross_the_object_between_sample_points():
    # EE at (85, 215) cm beside planar_steps' overhang: some shapes cross it with a link between
    # two of its sample points; each such link adds v_0 on both engines (docs/theory.md §10)
    from avoidman import engine

    scenario = am.load_scenario("planar_steps")
    maps = {}
    for name in ("numpy", "numba"):
        with engine.use_engine(name):
            maps[name] = am.distribution_map(
                scenario.robot,
                [0.85, 2.15],
                index="amsip",
                scene=scenario.scene,
                step_deg=2.0,
                branch="+",
                progress=False,
            )
    np.testing.assert_array_equal(maps["numba"].reachable, maps["numpy"].reachable)
    np.testing.assert_allclose(maps["numba"].values, maps["numpy"].values, rtol=1e-8, atol=1e-6)
    reference = maps["numpy"]
    colliding = np.argwhere(reference.reachable & (reference.terms["U"] <= -40000.0))
    q = np.array([reference.configuration(int(i), int(j)) for i, j in colliding])
    between = scenario.scene.link_collision_term(scenario.robot.tip_positions(q))
    assert np.any(between < 0.0)
