"""The worked example examples/python/first_look.py runs and draws its figures."""

from __future__ import annotations

import subprocess
import sys

import pytest
from conftest import REPO

EXAMPLE = REPO / "examples" / "python" / "first_look.py"


def test_first_look_runs(tmp_path):
    pytest.importorskip("matplotlib")
    p = subprocess.run(
        [sys.executable, str(EXAMPLE), str(tmp_path)],
        capture_output=True,
        text=True,
        check=False,
        timeout=600,
    )
    assert p.returncode == 0, p.stderr
    for name in ["phi_t.png", "barrier.png", "kymograph.png", "snapshot.png"]:
        assert (tmp_path / name).stat().st_size > 1000, name
    assert (tmp_path / "run" / "summary.json").exists()
    assert "D_phi" in p.stdout or "warning" in p.stdout
