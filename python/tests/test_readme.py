"""The package README's example (python/README.md) is python/examples/landing_map.py, and it runs (when matplotlib is
installed; the package does not need it)."""

import os
import subprocess
import sys

import pytest

from conftest import REPO


def test_readme_example_runs(tmp_path):
    code = (REPO / "python" / "examples" / "landing_map.py").read_text()
    assert code in (REPO / "python" / "README.md").read_text()
    pytest.importorskip("matplotlib")
    env = {**os.environ, "MPLBACKEND": "Agg"}
    subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, check=True, timeout=300)
    assert (tmp_path / "landing_map.png").stat().st_size > 10_000
