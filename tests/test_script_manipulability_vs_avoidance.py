"""scripts/manipulability_vs_avoidance.py: the measures it plots, against closed forms."""

import json
import sys
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from planar_reference import planar_jacobians

import avoidman as am

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import manipulability_vs_avoidance as script

ROBOT = am.load_robot("planar", lengths=list(script.LENGTHS), load_geometry=False)


@settings(max_examples=40, deadline=None)
@given(q=st.lists(st.floats(-3.0, 3.0), min_size=4, max_size=4))
def test_link_two_areas_are_the_closed_form_manipulability_and_the_avoidance_ellipse(q):
    q = np.array(q)
    manip, avoid = script.link_areas(ROBOT, q[None])
    # J_2 of a planar arm: σ1 σ2 = l1 l2 |sin q2|
    # (a σ2 below the rank tolerance, ~1e-10 m/rad, counts as zero)
    np.testing.assert_allclose(manip[0, 1], np.pi * 0.25 * 0.25 * abs(np.sin(q[1])), atol=1e-9)
    jac = planar_jacobians(np.array(script.LENGTHS), q)
    if np.linalg.svd(jac[-1], compute_uv=False)[-1] < 1e-6:
        return  # the EE Jacobian is singular: the projector is ill-defined
    m2 = jac[1] @ (np.eye(4) - np.linalg.pinv(jac[-1]) @ jac[-1])
    sigma = np.linalg.svd(m2, compute_uv=False)
    np.testing.assert_allclose(avoid[0, 1], np.pi * sigma[0] * sigma[1], rtol=1e-7, atol=1e-9)


def test_sweep_keeps_the_ee_on_the_axis_and_writes_the_published_json(tmp_path):
    out = tmp_path / "mva.json"
    assert (
        script.main(["--out", str(tmp_path), "--json", str(out), "--step", "0.05", "--quiet"]) == 0
    )
    data = json.loads(out.read_text())
    assert data["ranks"] == [1, 2, 1, 0]
    sweep = data["sweep"]
    x = np.array(sweep["x"])
    np.testing.assert_allclose(x, np.round(np.arange(0.0, 1.0 + 1e-9, 0.05), 10), atol=1e-9)
    q = np.array(sweep["q"])
    ee = ROBOT.tip_positions(q)[:, -1, :2]
    inside = x <= 0.95
    # each sample is the control period nearest x: periods are 0.33 mm of path apart
    np.testing.assert_allclose(ee[:, 0], sweep["ee_x"], atol=1e-12)
    np.testing.assert_allclose(ee[inside, 0], x[inside], atol=2e-4)
    np.testing.assert_allclose(ee[inside, 1], 0.0, atol=5e-5)  # the printed shape: 0.03 mm off
    k = int(np.argmin(np.abs(x - 0.3)))
    np.testing.assert_allclose(q[k], script.Q_SWEEP_START, atol=1e-12)
    manip, avoid = script.link_areas(ROBOT, q)
    np.testing.assert_allclose(sweep["manipulability_link2"], manip[:, 1], rtol=1e-12)
    np.testing.assert_allclose(sweep["avoidance_link2"], avoid[:, 1], rtol=1e-12)
    for name in ("fig7_3_7_4.png", "fig7_5_7_7.png", "sweep.png"):
        assert (tmp_path / name).stat().st_size > 10_000
