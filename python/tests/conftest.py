"""Shared fixtures: the `polytube` binary (for the parity tests) and XYZ reading."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]


def find_binary() -> str | None:
    """The `polytube` binary: $POLYTUBE_BIN, else target/release/polytube of this
    repository, else `polytube` on the PATH."""
    env = os.environ.get("POLYTUBE_BIN")
    if env:
        return env
    built = REPO / "target" / "release" / "polytube"
    if built.exists():
        return str(built)
    return shutil.which("polytube")


@pytest.fixture(scope="session")
def polytube_bin() -> str:
    exe = find_binary()
    if exe is None:
        if os.environ.get("POLYTUBE_REQUIRE_BIN"):
            pytest.fail("POLYTUBE_REQUIRE_BIN is set but no polytube binary was found")
        pytest.skip(
            "the polytube binary was not found: build it with `cargo build --release` "
            "or point POLYTUBE_BIN at it"
        )
    return exe


def run_cli(exe: str, *args: str) -> str:
    """Runs the binary; its stdout (a failure shows its stderr)."""
    p = subprocess.run([exe, *args], capture_output=True, text=True, check=False)
    assert p.returncode == 0, f"polytube {' '.join(args)} failed:\n{p.stderr}"
    return p.stdout


def read_xyz_last(path: Path) -> np.ndarray:
    """The positions of the last frame of a (plain or extended) XYZ file, parsed with
    Python's float(), which reads the CLI's shortest round-trip output exactly."""
    lines = path.read_text().splitlines()
    frames = []
    i = 0
    while i < len(lines) and lines[i].strip():
        n = int(lines[i])
        rows = [ln.split() for ln in lines[i + 2 : i + 2 + n]]
        frames.append(np.array([[float(v) for v in r[1:4]] for r in rows]))
        i += n + 2
    return frames[-1]


@pytest.fixture(scope="session")
def cli_run(polytube_bin: str, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 200-step run of the CLI's default preset (`wobble`)."""
    out = tmp_path_factory.mktemp("cli") / "run"
    run_cli(polytube_bin, "run", "--set", "dynamics.steps=200", "--out", str(out))
    return out


# A short run that still has a few frames, rows and transitions for the analysis: P = 13,
# N = 4, 6000 steps (about 0.2 s), from the default preset.
SMALL_CONFIG = """\
preset = "wobble"

[model]
N = 4

[dynamics]
steps = 6000
seed = 7

[output]
trajectory_every = 100
timeseries_every = 10
"""

# The files of a run directory that are the same bytes however it was made (not
# summary.json, which has wall-clock times).
RUN_FILES = ["config.toml", "trajectory.xyz", "timeseries.csv", "final.xyz", "checkpoint.bin"]


@pytest.fixture(scope="session")
def small_config(tmp_path_factory: pytest.TempPathFactory) -> Path:
    p = tmp_path_factory.mktemp("config") / "small.toml"
    p.write_text(SMALL_CONFIG)
    return p


@pytest.fixture(scope="session")
def cli_small(polytube_bin: str, small_config: Path, tmp_path_factory) -> Path:
    """The CLI's run of SMALL_CONFIG."""
    out = tmp_path_factory.mktemp("cli-small") / "run"
    run_cli(polytube_bin, "run", str(small_config), "--out", str(out))
    return out


@pytest.fixture(scope="session")
def py_small(small_config: Path, tmp_path_factory) -> Path:
    """polytube.run's run of SMALL_CONFIG."""
    import polytube

    out = tmp_path_factory.mktemp("py-small") / "run"
    polytube.run(small_config, out=out)
    return out
