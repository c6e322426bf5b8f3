"""Every example in examples/ runs (so they never rot)."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples").glob("*.py"))


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs(path, tmp_path):
    """The example exits 0: its own asserts (see below) hold, not only that it printed."""
    result = subprocess.run(
        [sys.executable, str(path)], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, result.stdout + result.stderr


def test_every_example_asserts_what_it_shows():
    """An example states its result with a top-level assert, so that running it checks it.

    Also the premise of the test above: the glob found the examples (an empty parametrize
    would pass by running nothing).
    """
    assert EXAMPLES, "no example found in examples/"
    for path in EXAMPLES:
        tree = ast.parse(path.read_text(), filename=str(path))
        assert any(isinstance(node, ast.Assert) for node in tree.body), path.name


def test_readme_scenario_validates_and_runs(tmp_path):
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    block = readme.split("```yaml\n", 1)[1].split("```", 1)[0]
    path = tmp_path / "readme.yaml"
    path.write_text(block)
    from smoothstack.cli import main

    assert main(["validate", str(path)]) == 0
    out = tmp_path / "out"
    assert main(["run", str(path), "-o", str(out), "--duration", "0.5", "--rate", "100", "-q"]) == 0
    assert (out / "index.html").exists()


def test_readme_python_blocks_run():
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    blocks = [b.split("```", 1)[0] for b in readme.split("```python\n")[1:]]
    assert len(blocks) >= 2
    import numpy as np

    namespace: dict = {}
    exec(compile(blocks[0], "README.md", "exec"), namespace)  # noqa: S102 - our own README
    np.testing.assert_allclose(namespace["qdot"], [2, 1, 2], atol=1e-9)
    exec(compile(blocks[1], "README.md", "exec"), namespace)  # noqa: S102
    # The hand's target is its current pose: nothing to do, and nothing done.
    np.testing.assert_allclose(namespace["qdot"], np.zeros(namespace["robot"].nv), atol=1e-9)
