"""scripts/stoppage.py: the reconstructed EE path and a short run of each case."""

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import stoppage as script


def test_circle_path_stays_on_its_circle_and_its_velocity_is_the_derivative():
    start, pivot = np.array([0.7, -0.02]), np.array([0.2, 0.1])
    path = script.circle_path(start, pivot, 0.02, 30.0)
    t = np.linspace(0.0, 30.0, 301)
    radius = np.linalg.norm(path.position(t) - pivot, axis=-1)
    np.testing.assert_allclose(radius, np.linalg.norm(start - pivot), atol=1e-12)
    np.testing.assert_allclose(path.position(0.0), start, atol=1e-12)
    h = 1e-6
    numeric = (path.position(t[1:-1] + h) - path.position(t[1:-1] - h)) / (2 * h)
    np.testing.assert_allclose(path.velocity(t[1:-1]), numeric, atol=1e-8)
    # (the path stands still from its end on)
    np.testing.assert_allclose(np.linalg.norm(path.velocity(t[:-1]), axis=-1), 0.02, atol=1e-12)
    # clockwise: the cross product of radius and velocity points down
    offset, velocity = path.position(t[:-1]) - pivot, path.velocity(t[:-1])
    assert np.all(offset[:, 0] * velocity[:, 1] - offset[:, 1] * velocity[:, 0] < 0)


def test_case_7_11_stops_links_3_4_5_in_order_and_writes_its_files(tmp_path):
    out = tmp_path / "stops.json"
    code = script.main(
        [
            *("--case", "7.11", "--out", str(tmp_path), "--json", str(out), "--duration", "9"),
            *("--export-html", str(tmp_path / "replay.html"), "--quiet"),
        ]
    )
    assert code == 0
    data = json.loads(out.read_text())
    assert [s["link"] for s in data["stops"]] == [3, 4, 5]
    assert data["final_ranks"][:2] == [1, 1] and not any(data["final_ranks"][2:])
    assert all(d["verdict"] == "full" for d in data["stop_details"])
    assert max(d["tip_drift_m"] for d in data["stop_details"]) < 1e-5
    assert data["max_tracking_error_up_to_last_stop_m"] < 1e-3
    for name in ("stages.png", "timeline.png", "log.npz", "summary.json", "stoppage.json"):
        assert (tmp_path / name).is_file(), name
    assert (tmp_path / "replay.html").stat().st_size > 100_000
