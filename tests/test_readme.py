"""The README's library example runs as written (the illustrative URDF path aside)."""

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


@pytest.mark.skipif(not README.is_file(), reason="README.md is not beside the tests")
def test_readme_library_example_runs():
    text = README.read_text()
    block = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    code = "\n".join(line for line in block.splitlines() if "arm.urdf" not in line)
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    assert namespace["a"].M.shape == (4, 2, 4)
