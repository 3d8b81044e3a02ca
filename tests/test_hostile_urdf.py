"""Malformed URDFs reaching avoidman through the command line and through scenario files.

The documents are those of tests/test_urdf_validation.py (where load_robot's answer to each is
checked); here each must give one line naming the file on the command line (exit 2), and a
ScenarioError at the key ``robot.name`` naming the URDF in a scenario.
"""

from __future__ import annotations

import pytest
from hostile import assert_cli_refuses
from test_urdf_validation import MALFORMED, arm, joint, limit_tag

from avoidman.errors import ScenarioError
from avoidman.scenario import load_scenario

# What the arm of test_urdf_validation.arm() must not carry on its chain.
CHAIN = [
    ("lower > upper", arm(first=joint("j1", "base", "l1", limit=limit_tag(lower=1, upper=-1)))),
    ("lower == upper", arm(first=joint("j1", "base", "l1", limit=limit_tag(lower=0, upper=0)))),
    ("zero axis", arm(first=joint("j1", "base", "l1", axis="0 0 0"))),
    ("NaN axis", arm(first=joint("j1", "base", "l1", axis="nan 0 1"))),
    ("negative velocity", arm(first=joint("j1", "base", "l1", limit=limit_tag(velocity=-1)))),
    ("no limit", arm(first=joint("j1", "base", "l1", limit=""))),
    ("floating joint", arm(first=joint("j1", "base", "l1", kind="floating", limit=""))),
    ("planar joint", arm(first=joint("j1", "base", "l1", kind="planar", limit=""))),
    ("mimic on the chain", arm(first=joint("j1", "base", "l1", extra="<mimic joint='j2'/>"))),
    ("NaN origin", arm(first=joint("j1", "base", "l1", xyz="nan 0 0"))),
    ("2-number origin", arm(first=joint("j1", "base", "l1", xyz="0 0"))),
]

DOCUMENTS = [(case, document) for case, document, _ in MALFORMED] + CHAIN


@pytest.mark.parametrize(("case", "document"), DOCUMENTS, ids=[d[0] for d in DOCUMENTS])
def test_the_command_line_refuses_a_malformed_urdf_in_one_line(tmp_path, capsys, case, document):
    path = tmp_path / "arm.urdf"
    path.write_text(document)
    assert_cli_refuses(["analyze", path, "--q", "0", "0", "0"], [str(path)], capsys)


@pytest.mark.parametrize(("case", "document"), DOCUMENTS, ids=[d[0] for d in DOCUMENTS])
def test_a_scenario_naming_a_malformed_urdf_is_refused_at_its_robot(tmp_path, case, document):
    (tmp_path / "arm.urdf").write_text(document)
    file = tmp_path / "case.toml"
    file.write_text(
        "[scenario]\nname = 'u'\n[robot]\nname = 'arm.urdf'\n"
        "[[objects]]\ntype = 'box'\ncenter = [5, 5, 5]\nsize = [1, 1, 1]\n"
        "[path]\ntype = 'polyline'\npoints = [[0.1, 0, 0.2], [0.1, 0.05, 0.2]]\nspeed = 0.01\n"
    )
    with pytest.raises(ScenarioError) as caught:
        load_scenario(file)
    assert caught.value.key == "robot.name"
    assert "arm.urdf" in caught.value.problem
