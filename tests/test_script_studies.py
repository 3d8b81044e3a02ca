"""scripts/preview_study.py and scripts/dynamic_study.py: the study's spec from the command line."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import dynamic_study
import preview_study


def test_options_are_set_over_the_bundled_specs_and_n_defaults_to_the_specs():
    spec = preview_study.study_spec(None, 3, ["qp"], "dynamic_study", {"fov_memory": 1.0})
    assert len(spec.indices) == 280 and spec.seeds == (3,)
    (settings,) = spec.family_settings
    assert settings["fov_memory"] == 1.0 and settings["fov_radius_cm"] == 40.0
    assert [s.name for s in spec.settings] == ["qp"]
    plain = preview_study.study_spec(5, 0, ["qp"], "dynamic_study")
    assert plain.indices == tuple(range(5)) and "fov_memory" not in plain.family_settings[0]
    assert (
        plain.digest
        != preview_study.study_spec(5, 0, ["qp"], "dynamic_study", {"fov_memory": 1.0}).digest
    )


@pytest.mark.parametrize(
    ("argument", "message"),
    [
        ("fov_memry=1", "family 'dynamic' has no option 'fov_memry'"),
        ("fov_memory", "expected NAME=NUMBER"),
        ("fov_memory=yes", "expected NAME=NUMBER"),
    ],
)
def test_a_bad_option_is_refused_before_any_run(argument, message, tmp_path, capsys):
    with pytest.raises(SystemExit):
        dynamic_study.main(["--n", "1", "--option", argument, "--out", str(tmp_path / "out")])
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
