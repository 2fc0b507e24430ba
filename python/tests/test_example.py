"""The worked examples of examples/python run and draw their figures."""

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


def test_fig7_barrier_runs_at_a_tiny_size(tmp_path, capsys):
    """Fig. 7 from Python: a Simulation ensemble with reporters, `analyze(figures=True)`."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "fig7_barrier", REPO / "examples" / "python" / "fig7_barrier.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    a = module.main([str(tmp_path), "--sections", "3", "--steps", "4000", "--replicas", "2"])
    run = tmp_path / "run"
    assert [p.name for p in sorted(run.glob("replica-*"))] == ["replica-000", "replica-001"]
    assert (run / "analysis" / "analysis.json").exists()
    assert (run / "analysis" / "barrier.png").stat().st_size > 1000
    assert "barrier.png" in a["plots"] and a["barrier"]["samples"] > 0
    assert "Fig. 7: ΔE = " in capsys.readouterr().out
