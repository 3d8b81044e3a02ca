"""Bad input to the library: a typed error from avoidman.errors that names the argument, or
correct acceptance. Never a deep numpy or Pinocchio traceback, a MemoryError or a hang."""

from __future__ import annotations

import numpy as np
import pytest
from hostile import assert_raises

import avoidman as am
from avoidman import _validation as v
from avoidman import indices as ix
from avoidman.control import ClosestPoint, ControlContext, make_controller
from avoidman.errors import (
    AvoidmanError,
    FrameNotFound,
    InputError,
    ResourceLimitError,
    RobotLoadError,
    WrongTypeError,
)
from avoidman.optimize.ga import OneStepGA
from avoidman.optimize.maps import distribution_map
from avoidman.scene import Box, Mesh, Polygon, PotentialShells, Scene, Sphere
from avoidman.sim import Polyline, simulate

ACCEPT = None
DEEP = [0.0]
for _ in range(5000):
    DEEP = [DEEP]

Q4 = np.array([0.3, 0.4, 0.5, 0.6])
Q7 = np.array([0.1, 0.5, 0.0, 1.0, 0.0, 0.7, 0.0])
BLOCK = [[1.1, 0.2], [1.5, 0.2], [1.5, 0.9], [1.1, 0.9]]
PATH = Polyline([[1.0, 1.0], [1.6, 1.0]], 0.1)


@pytest.fixture(scope="module")
def w(planar4, pa10):
    """The objects the cases act on."""
    return {
        "p": planar4,
        "r": pa10,
        "scene": Scene(Polygon(BLOCK), PotentialShells(0.05)),
        "batch": am.analyze(pa10, pa10.random_configurations(3, seed=0)),
        "one": am.analyze(pa10, Q7),
        "none": make_controller("none"),
    }


def sim(w, **kwargs):
    """A tenth of a second of the planar arm without preview, with ``kwargs``."""
    options = {"duration": 0.1, "progress": False, **kwargs}
    return simulate(options.pop("robot", w["p"]), options.pop("path", PATH), w["none"], **options)


# (id, call of the objects, the error class or ACCEPT, words the message must hold)
CASES = [
    # ------------------------------------------------------------ configurations of a Robot
    ("complex q", lambda w: w["p"].tip_positions(Q4 + 1j), InputError, ["real", "complex"]),
    ("complex q, zero imaginary", lambda w: w["p"].jacobians(Q4 + 0j), InputError, ["real"]),
    ("short q", lambda w: w["p"].tip_positions(np.zeros(3)), InputError, ["shape", "(4,)"]),
    ("scalar q", lambda w: w["p"].tip_positions(0.0), InputError, ["shape"]),
    ("NaN q", lambda w: w["p"].ee_position([np.nan] * 4), InputError, ["finite"]),
    ("inf q", lambda w: w["p"].kinematics([np.inf] * 4), InputError, ["finite"]),
    ("string q", lambda w: w["p"].tip_positions("abcd"), InputError, ["q"]),
    ("boolean q", lambda w: w["p"].tip_positions([True] * 4), InputError, ["q"]),
    ("None q", lambda w: w["p"].tip_positions(None), InputError, ["q"]),
    ("ragged q", lambda w: w["p"].tip_positions([[1, 2], [3]]), InputError, ["q"]),
    ("deep q", lambda w: w["p"].tip_positions(DEEP), InputError, ["q"]),
    ("object q", lambda w: w["p"].tip_positions([1, 2, 3, None]), InputError, ["q"]),
    ("batch of wrong width", lambda w: w["r"].jacobians(np.zeros((5, 6))), InputError, ["(B, 7)"]),
    ("q of 1e300", lambda w: w["p"].tip_positions([1e300] * 4), ACCEPT, []),
    ("a batch of q", lambda w: w["r"].jacobians(np.zeros((2, 3, 7))), ACCEPT, []),
    ("count -1", lambda w: w["r"].random_configurations(-1), InputError, ["count"]),
    ("count 2.5", lambda w: w["r"].random_configurations(2.5), InputError, ["count"]),
    ("count 10**9", lambda w: w["r"].random_configurations(10**9), ResourceLimitError, ["count"]),
    ("seed -1", lambda w: w["r"].random_configurations(3, seed=-1), InputError, ["seed"]),
    ("seed 1.5", lambda w: w["r"].random_configurations(3, seed=1.5), InputError, ["seed"]),
    ("point link 0", lambda w: w["r"].point_jacobian(Q7, 0, 0.5), InputError, ["link"]),
    ("point link 8", lambda w: w["r"].point_jacobian(Q7, 8, 0.5), InputError, ["link"]),
    ("point s 1.5", lambda w: w["r"].point_jacobian(Q7, 3, 1.5), InputError, ["s"]),
    ("point s nan", lambda w: w["r"].point_jacobian(Q7, 3, np.nan), InputError, ["s"]),
    ("to_pinocchio complex", lambda w: w["r"].to_pinocchio(Q7 * 1j), InputError, ["real"]),
    # ---------------------------------------------------------------------------- load_robot
    ("robot name 5", lambda w: am.load_robot(5), InputError, ["robot name"]),
    ("unknown robot", lambda w: am.load_robot("nothing"), RobotLoadError, ["unknown robot"]),
    ("close name", lambda w: am.load_robot("pa1O"), RobotLoadError, ["did you mean 'pa10'"]),
    ("missing urdf", lambda w: am.load_robot("/no/such.urdf"), RobotLoadError, ["such.urdf"]),
    ("planar w/o lengths", lambda w: am.load_robot("planar"), InputError, ["lengths"]),
    (
        "lengths 1e300",
        lambda w: am.load_robot("planar", lengths=[1e300] * 4),
        InputError,
        ["lengths"],
    ),
    ("lengths 0", lambda w: am.load_robot("planar", lengths=[0, 1, 1]), InputError, ["lengths"]),
    ("lengths -1", lambda w: am.load_robot("planar", lengths=[-1, 1, 1]), InputError, ["length"]),
    ("lengths nan", lambda w: am.load_robot("planar", lengths=[np.nan, 1]), InputError, ["length"]),
    ("lengths complex", lambda w: am.load_robot("planar", lengths=[1j, 1]), InputError, ["length"]),
    ("lengths string", lambda w: am.load_robot("planar", lengths="abc"), InputError, ["length"]),
    (
        "201 joints",
        lambda w: am.load_robot("planar", lengths=[1] * 201),
        ResourceLimitError,
        ["200"],
    ),
    ("lengths on pa10", lambda w: am.load_robot("pa10", lengths=[1]), InputError, ["lengths"]),
    ("task xyzw", lambda w: am.load_robot("pa10", task="xyzw"), InputError, ["unknown task"]),
    ("ee frame", lambda w: am.load_robot("pa10", ee_frame="nope"), FrameNotFound, ["nope"]),
    (
        "tip frames str",
        lambda w: am.load_robot("pa10", tip_frames="link_S2"),
        InputError,
        ["tip_frames"],
    ),
    ("base yaw nan", lambda w: am.load_robot("pa10", base_yaw_deg=np.nan), InputError, ["yaw"]),
    (
        "base position 2",
        lambda w: am.load_robot("pa10", base_position=[0, 0]),
        InputError,
        ["base pose"],
    ),
    (
        "planar 200 joints",
        lambda w: am.load_robot("planar", lengths=[0.01] * 200, load_geometry=False),
        ACCEPT,
        [],
    ),
    # ------------------------------------------------------------------------------- analyze
    ("analyze complex", lambda w: am.analyze(w["r"], Q7 + 1j), InputError, ["real"]),
    ("analyze short", lambda w: am.analyze(w["r"], Q7[:6]), InputError, ["shape"]),
    ("analyze nan", lambda w: am.analyze(w["r"], Q7 * np.nan), InputError, ["finite"]),
    ("analyze rtol -1", lambda w: am.analyze(w["r"], Q7, rtol=-1), InputError, ["rtol"]),
    ("analyze rtol nan", lambda w: am.analyze(w["r"], Q7, rtol=np.nan), InputError, ["rtol"]),
    ("analyze a name", lambda w: am.analyze("pa10", Q7), InputError, ["robot"]),
    ("batch ellipsoid", lambda w: w["batch"].ellipsoid(2), InputError, ["index", "(3,)"]),
    ("batch ellipsoid far", lambda w: w["batch"].ellipsoid(3, (3,)), InputError, ["index"]),
    ("batch ellipsoid 2-D", lambda w: w["batch"].ellipsoid(3, (0, 0)), InputError, ["index"]),
    ("batch ellipsoid (1,)", lambda w: w["batch"].ellipsoid(3, (1,)), ACCEPT, []),
    ("batch ellipsoid 1", lambda w: w["batch"].ellipsoid(3, 1), ACCEPT, []),
    ("single ellipsoid (0,)", lambda w: w["one"].ellipsoid(3, (0,)), InputError, ["no batch"]),
    ("ellipsoid link 0", lambda w: w["one"].ellipsoid(0), InputError, ["link"]),
    ("ellipsoid link 8", lambda w: w["one"].ellipsoid(8), InputError, ["between 1 and 7"]),
    ("ellipsoid link 2.0", lambda w: w["one"].ellipsoid(2.0), InputError, ["1-based"]),
    ("ellipsoid link True", lambda w: w["one"].ellipsoid(True), InputError, ["1-based"]),
    ("plural link 0", lambda w: am.plural(w["r"], Q7, [0]), InputError, ["link"]),
    ("plural repeat", lambda w: am.plural(w["r"], Q7, [3, 3]), InputError, ["repeat"]),
    ("plural string", lambda w: am.plural(w["r"], Q7, ["a"]), InputError, ["1-based"]),
    ("plural ok", lambda w: am.plural(w["r"], Q7, [3, 4]), ACCEPT, []),
    # ------------------------------------------------------------------------------- indices
    ("amsi weights 2", lambda w: ix.amsi(w["p"], Q4, weights=[1, 1]), InputError, ["weights"]),
    ("amsi weights -1", lambda w: ix.amsi(w["p"], Q4, weights=[-1, 1, 1]), InputError, ["weights"]),
    ("amsi unit 0", lambda w: ix.amsi(w["p"], Q4, length_unit=0), InputError, ["length_unit"]),
    (
        "amsi unit nan",
        lambda w: ix.amsi(w["p"], Q4, length_unit=np.nan),
        InputError,
        ["length_unit"],
    ),
    ("amsi complex", lambda w: ix.amsi(w["p"], Q4 * 1j), InputError, ["real"]),
    ("amsi target 3-D", lambda w: ix.amsi(w["p"], Q4, target=[1, 1, 1]), InputError, ["target"]),
    ("amsip ke -1", lambda w: ix.amsip(w["p"], Q4, w["scene"], ke=-1), InputError, ["ke"]),
    ("amsip ku inf", lambda w: ix.amsip(w["p"], Q4, w["scene"], ku=np.inf), InputError, ["ku"]),
    ("amsip no scene", lambda w: ix.amsip(w["p"], Q4, None), WrongTypeError, ["scene"]),
    ("potential str scene", lambda w: ix.potential(w["p"], Q4, "scene"), WrongTypeError, ["scene"]),
    (
        "manipulability unit",
        lambda w: ix.manipulability(w["p"], Q4, length_unit=-1),
        InputError,
        ["length_unit"],
    ),
    ("sv sum ok", lambda w: ix.singular_value_sum(w["p"], Q4), ACCEPT, []),
    # --------------------------------------------------------------------------------- scene
    (
        "points per link 1e7",
        lambda w: Scene(Polygon(BLOCK), points_per_link=10**7),
        ResourceLimitError,
        ["per_link"],
    ),
    (
        "points per link 1",
        lambda w: Scene(Polygon(BLOCK), points_per_link=1),
        InputError,
        ["per_link"],
    ),
    ("scene of a string", lambda w: Scene("block"), WrongTypeError, []),
    ("polygon 2 vertices", lambda w: Polygon([[0, 0], [1, 1]]), InputError, ["vertices"]),
    ("polygon collinear", lambda w: Polygon([[0, 0], [1, 1], [2, 2]]), InputError, ["zero area"]),
    (
        "polygon bowtie",
        lambda w: Polygon([[0, 0], [1, 1], [1, 0], [0, 1]]),
        InputError,
        ["self-intersecting"],
    ),
    (
        "polygon 1e300",
        lambda w: Polygon([[1e300, 0], [1, 0], [1, 1]]),
        InputError,
        ["vertices", "within"],
    ),
    ("polygon complex", lambda w: Polygon([[1j, 0], [1, 0], [1, 1]]), InputError, ["real"]),
    ("polygon repeated", lambda w: Polygon([[0, 0], [0, 0], [1, 1]]), InputError, ["coincide"]),
    ("polygon name 5", lambda w: Polygon(BLOCK, name=5), WrongTypeError, ["name"]),
    ("box size 0", lambda w: Box([0, 0, 0], [0, 1, 1]), InputError, ["size"]),
    ("box size 1e300", lambda w: Box([0, 0, 0], [1e300, 1, 1]), InputError, ["size"]),
    ("box center nan", lambda w: Box([np.nan, 0, 0], [1, 1, 1]), InputError, ["center"]),
    (
        "box skew rotation",
        lambda w: Box([0, 0, 0], [1, 1, 1], np.diag([1, 1, 2])),
        InputError,
        ["rotation"],
    ),
    (
        "box mirror",
        lambda w: Box([0, 0, 0], [1, 1, 1], np.diag([1, 1, -1])),
        InputError,
        ["rotation"],
    ),
    ("sphere radius -1", lambda w: Sphere([0, 0, 0], -1), InputError, ["radius"]),
    ("sphere radius inf", lambda w: Sphere([0, 0, 0], np.inf), InputError, ["radius"]),
    ("sphere radius 1e300", lambda w: Sphere([0, 0, 0], 1e300), InputError, ["radius"]),
    ("sphere center 2-D", lambda w: Sphere([0, 0], 1), InputError, ["center"]),
    ("mesh open", lambda w: Mesh(np.eye(4)[:, :3], [[0, 1, 2]] * 4), InputError, ["triangles"]),
    (
        "mesh float triangles",
        lambda w: Mesh(np.eye(4)[:, :3], np.ones((4, 3))),
        InputError,
        ["triangles"],
    ),
    ("shells 0", lambda w: PotentialShells(0), InputError, ["thickness"]),
    ("shells values up", lambda w: PotentialShells(0.1, (1, 2)), InputError, ["values"]),
    ("distance complex", lambda w: w["scene"].signed_distance([[1j, 0, 0]]), InputError, ["real"]),
    ("distance 4-D", lambda w: w["scene"].signed_distance([[1, 0, 0, 0]]), InputError, ["shape"]),
    # ----------------------------------------------------------------------------- polylines
    ("polyline 1 point", lambda w: Polyline([[0, 0]], 1.0), InputError, ["points"]),
    ("polyline speed 0", lambda w: Polyline([[0, 0], [1, 0]], 0.0), InputError, ["speed"]),
    ("polyline speed nan", lambda w: Polyline([[0, 0], [1, 0]], np.nan), InputError, ["speed"]),
    ("polyline speed -1", lambda w: Polyline([[0, 0], [1, 0]], -1), InputError, ["speed"]),
    ("polyline repeat", lambda w: Polyline([[0, 0], [0, 0]], 1), InputError, ["coincide"]),
    ("polyline complex", lambda w: Polyline([[0, 0], [1j, 0]], 1), InputError, ["real"]),
    (
        "polyline 2e5 points",
        lambda w: Polyline(np.arange(400_000.0).reshape(-1, 2), 1),
        ResourceLimitError,
        ["path points"],
    ),
    ("polyline deep", lambda w: Polyline(DEEP, 1), InputError, ["points"]),
    ("position at nan", lambda w: PATH.position(np.nan), InputError, ["t"]),
    # ------------------------------------------------------------------------------ simulate
    ("kp -50", lambda w: sim(w, kp=-50), InputError, ["kp"]),
    ("kp nan", lambda w: sim(w, kp=np.nan), InputError, ["kp"]),
    ("kp 3 rows", lambda w: sim(w, kp=[1, 2, 3]), InputError, ["kp"]),
    ("kp complex", lambda w: sim(w, kp=1j), InputError, ["kp"]),
    ("kp per row", lambda w: sim(w, kp=[5.0, 10.0]), ACCEPT, []),
    ("duration inf", lambda w: sim(w, duration=np.inf), InputError, ["duration"]),
    ("duration nan", lambda w: sim(w, duration=np.nan), InputError, ["duration"]),
    ("duration -1", lambda w: sim(w, duration=-1), InputError, ["duration"]),
    ("duration 0", lambda w: sim(w, duration=0), InputError, ["duration"]),
    ("duration str", lambda w: sim(w, duration="1"), InputError, ["duration"]),
    (
        "rate x duration",
        lambda w: sim(w, dt=1e-9, duration=1e9),
        ResourceLimitError,
        ["control periods"],
    ),
    ("2e6 periods", lambda w: sim(w, dt=1e-3, duration=2000.0), ResourceLimitError, ["1000000"]),
    ("seed -1", lambda w: sim(w, seed=-1), InputError, ["seed"]),
    ("seed None", lambda w: sim(w, seed=None), InputError, ["seed"]),
    ("dt 0", lambda w: sim(w, dt=0.0), InputError, ["dt"]),
    ("dt nan", lambda w: sim(w, dt=np.nan), InputError, ["dt"]),
    ("substeps 0", lambda w: sim(w, substeps=0), InputError, ["substeps"]),
    ("substeps 10**9", lambda w: sim(w, substeps=10**9), ResourceLimitError, ["substeps"]),
    (
        "path 3-D",
        lambda w: sim(w, path=Polyline([[1, 1, 0], [1.6, 1, 0]], 0.1)),
        InputError,
        ["path", "coordinates"],
    ),
    ("path a string", lambda w: sim(w, path="abc"), InputError, ["path"]),
    ("path array", lambda w: sim(w, path=np.zeros((2, 2))), InputError, ["path"]),
    (
        "path 1e300 m/s",
        lambda w: sim(w, path=Polyline([[1, 1], [1.6, 1]], 1e300)),
        InputError,
        ["path speed", "cannot follow"],
    ),
    (
        "path 100 m/s",
        lambda w: sim(w, path=Polyline([[1, 1], [1.6, 1]], 100.0)),
        InputError,
        ["path speed", "joint velocity limits"],
    ),
    (
        "non-redundant",
        lambda w: sim(w, robot=am.load_robot("planar", lengths=[1, 1])),
        InputError,
        ["redundant"],
    ),
    ("pa10 on a planar path", lambda w: sim(w, robot=w["r"]), InputError, ["coordinates"]),
    ("q0 short", lambda w: sim(w, q0=np.zeros(3)), InputError, ["q0"]),
    ("q0 complex", lambda w: sim(w, q0=Q4 * 1j), InputError, ["q0", "real"]),
    ("q0 off the path", lambda w: sim(w, q0=np.zeros(4)), InputError, ["q0"]),
    ("a short run", lambda w: sim(w), ACCEPT, []),
    # ------------------------------------------------------------------------ GA and maps
    (
        "population 1e8",
        lambda w: OneStepGA(w["p"], population=100_000_000),
        ResourceLimitError,
        ["population"],
    ),
    ("population 1", lambda w: OneStepGA(w["p"], population=1), InputError, ["population"]),
    ("mutation 2", lambda w: OneStepGA(w["p"], mutation_rate=2.0), InputError, ["probability"]),
    ("ga seed -1", lambda w: OneStepGA(w["p"], seed=-1), InputError, ["seed"]),
    (
        "map step 0.01",
        lambda w: distribution_map(w["p"], [1, 1], step_deg=0.01, progress=False),
        ResourceLimitError,
        ["3600"],
    ),
    (
        "map joints (1, 1)",
        lambda w: distribution_map(w["p"], [1, 1], joints=(1, 1)),
        InputError,
        ["different"],
    ),
    ("map target nan", lambda w: distribution_map(w["p"], [np.nan, 1]), InputError, ["target"]),
    ("map target 3-D", lambda w: distribution_map(w["p"], [1, 1, 1]), InputError, ["target"]),
    ("map index", lambda w: distribution_map(w["p"], [1, 1], index="x"), InputError, ["index"]),
    ("map option", lambda w: distribution_map(w["p"], [1, 1], ke=1.0), WrongTypeError, ["ke"]),
    ("map of the pa10", lambda w: distribution_map(w["r"], [1, 1]), InputError, ["planar"]),
    # --------------------------------------------------------------------------- controllers
    ("unknown controller", lambda w: make_controller("bogus"), InputError, ["bogus"]),
    ("unknown parameter", lambda w: make_controller("closest", speed=1), InputError, ["speed"]),
    ("horizon -1", lambda w: make_controller("multiple", horizon=-1), InputError, ["horizon"]),
    ("weights 0", lambda w: make_controller("multiple", weights=[0.0]), InputError, ["weights"]),
    ("kv -1", lambda w: make_controller("single", kv=-1), InputError, ["kv"]),
    (
        "ga population",
        lambda w: make_controller("single", population=10**8).reset(ControlContext(w["p"])),
        ResourceLimitError,
        ["population"],
    ),
    (
        "influence 0",
        lambda w: ClosestPoint(influence_distance=0.0),
        InputError,
        ["influence_distance"],
    ),
    # -------------------------------------------------------------- the shared validation
    ("positive complex", lambda w: v.check_positive(1j, "x"), InputError, ["x", "real"]),
    ("positive bool", lambda w: v.check_positive(True, "x"), InputError, ["x"]),
    ("positive str", lambda w: v.check_positive("1", "x"), InputError, ["x"]),
    ("positive 0", lambda w: v.check_positive(0, "x"), InputError, ["x"]),
    ("positive inf", lambda w: v.check_positive(np.inf, "x"), InputError, ["x"]),
    ("positive big int", lambda w: v.check_positive(10**400, "x"), InputError, ["x"]),
    ("nonnegative -0.1", lambda w: v.check_nonnegative(-0.1, "x"), InputError, ["x"]),
    ("number nan", lambda w: v.check_number(np.nan, "x"), InputError, ["x"]),
    ("count 2.0", lambda w: v.check_count(2.0, "n"), InputError, ["n"]),
    ("count bool", lambda w: v.check_count(True, "n"), InputError, ["n"]),
    ("count limit", lambda w: v.check_count(11, "n", limit=10), ResourceLimitError, ["n", "10"]),
    ("seed bool", lambda w: v.check_seed(True), InputError, ["seed"]),
    ("seed huge ok", lambda w: v.check_seed(2**70), ACCEPT, []),
    ("probability 1.5", lambda w: v.check_probability(1.5, "p"), InputError, ["p"]),
    ("probability nan", lambda w: v.check_probability(np.nan, "p"), InputError, ["p"]),
    (
        "choice",
        lambda w: v.check_choice("amsy", ["amsi"], "index"),
        InputError,
        ["did you mean 'amsi'"],
    ),
    ("choice unhashable", lambda w: v.check_choice([1], ["amsi"], "index"), InputError, ["index"]),
    ("float array deep", lambda w: v.as_float_array(DEEP, "a"), InputError, ["a"]),
    ("float array 1e400", lambda w: v.finite_array([10**400], "a"), InputError, ["a"]),
    ("shape", lambda w: v.check_shape(np.zeros((2, 3)), (None, 2), "a"), InputError, ["(k, 2)"]),
    ("links 0", lambda w: v.check_links([0], 4), InputError, ["between 1 and 4"]),
]


@pytest.mark.parametrize(("case", "call", "error", "words"), CASES, ids=[c[0] for c in CASES])
def test_bad_library_input_gets_a_typed_error_naming_it(w, case, call, error, words):
    if error is ACCEPT:
        call(w)
        return
    assert issubclass(error, AvoidmanError)
    assert_raises(lambda: call(w), error, words)
