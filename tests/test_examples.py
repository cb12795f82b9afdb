"""Every example runs headless and writes its pictures, so none can rot."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parent.parent / "examples").glob("[0-9]*.py"))


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs(tmp_path, script):
    proc = subprocess.run([sys.executable, str(script)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "X server" not in proc.stderr, proc.stderr[-3000:]  # quiet headless
    pictures = list((tmp_path / "output").glob("*.png")) + list(
        (tmp_path / "output").glob("*.gif"))
    assert pictures, "the example wrote no picture"
    for pic in pictures:
        assert pic.stat().st_size > 1000
