"""Ctrl-C during polytube.run leaves a directory that resumes to an uninterrupted run."""

from __future__ import annotations

import os
import signal
import sys
import threading

import pytest
from conftest import run_cli

import polytube
from polytube import _polytube

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")

# About a second of steps (N = 4, ~50 000 steps/s), interrupted after 0.3 s.
SETS = ["model.N=4", "dynamics.steps=60000", "output.trajectory_every=1000"]
FILES = ["config.toml", "trajectory.xyz", "timeseries.csv", "final.xyz", "checkpoint.bin"]


def test_ctrl_c_leaves_a_resumable_directory(polytube_bin, tmp_path):
    out = tmp_path / "interrupted"
    timer = threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            polytube.run(polytube.Config(set=SETS), out=out)
    finally:
        timer.cancel()
    assert _polytube._stop_requested() is None  # the flag is cleared for the next run
    assert (out / "checkpoint.bin").exists()
    assert not (out / "summary.json").exists()
    assert not polytube.open_run(out).finished

    run_cli(polytube_bin, "run", "--resume", str(out))
    whole = tmp_path / "whole"
    run_cli(polytube_bin, "run", *[a for s in SETS for a in ("--set", s)], "--out", str(whole))
    for name in FILES:
        assert (out / name).read_bytes() == (whole / name).read_bytes(), name

    # And the next run in this process is not stopped by a stale flag.
    run = polytube.run(polytube.Config(set=["model.N=2", "dynamics.steps=20"]), out=tmp_path / "n")
    assert run.summary["steps"] == 20
