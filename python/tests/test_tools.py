"""The CLI's tools from Python: the same reports and files as the subcommands."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import RUN_FILES, read_xyz_last, run_cli

import polytube

SETS = ["model.N=2", "dynamics.clamp_rings=2"]


def cli_sets():
    return [a for s in SETS for a in ("--set", s)]


def test_minimize_is_polytube_minimize(polytube_bin, tmp_path):
    out = tmp_path / "min.xyz"
    cli = json.loads(run_cli(polytube_bin, "minimize", *cli_sets(), "--out", str(out)))
    m = polytube.minimize(set=SETS)
    assert m.report == cli and m.converged and m.max_force < 1e-6
    assert np.array_equal(m.positions, read_xyz_last(out))
    # From given positions, with the clamped rings held.
    x = np.array(m.positions)
    x[-1] += 0.01
    again = polytube.minimize(set=SETS, positions=x)
    assert again.converged and np.array_equal(again.positions[:26], x[:26])
    with pytest.raises(polytube.PolytubeError, match="ftol = 0: expected a number > 0"):
        polytube.minimize(set=SETS, ftol=0)


def test_ground_state_is_polytube_ground_state(polytube_bin):
    cli = json.loads(run_cli(polytube_bin, "ground-state", *cli_sets(), "--random", "1", "--json"))
    gs = polytube.ground_state(set=SETS, random_starts=1)
    assert gs.candidates == cli["candidates"] and gs.best == cli["best"]
    assert gs.s_curved == cli["s_curved"]
    assert gs.best_candidate["start"] == cli["candidates"][cli["best"]]["start"]
    table = run_cli(polytube_bin, "ground-state", *cli_sets(), "--random", "1")
    assert gs.table == table
    assert gs.positions.shape == (65, 3)


SWEEP = """\
version = 1
name = "tiny"
base = "wobble"
replicas = 2
seed = 3
[set]
"dynamics.steps" = 300
"output.trajectory_every" = 100
"output.timeseries_every" = 50
[grid]
"model.N" = [2, 3]
"""


def test_a_sweep_is_polytube_sweep(polytube_bin, tmp_path):
    plan = tmp_path / "tiny.toml"
    plan.write_text(SWEEP)
    folder, points = polytube.sweep_plan(plan, out=tmp_path / "py")
    assert folder == tmp_path / "py" and [p.params for p in points] == [
        {"model.N": 2},
        {"model.N": 3},
    ]
    assert polytube.sweep_plan(SWEEP, out=tmp_path / "py")[1] == points
    collected = polytube.sweep(plan, out=tmp_path / "py")
    run_cli(polytube_bin, "sweep", str(plan), "--out", str(tmp_path / "cli"))
    cli = json.loads((tmp_path / "cli" / "collected.json").read_text())
    assert collected["folder"] == str(tmp_path / "py")
    assert len(collected["points"]) == len(cli["points"]) == 2
    compared = 0
    for name in RUN_FILES:
        for f in (tmp_path / "cli").rglob(name):
            rel = f.relative_to(tmp_path / "cli")
            assert (tmp_path / "py" / rel).read_bytes() == f.read_bytes(), rel
            compared += 1
    assert compared == 2 + 4 * 4  # a config.toml per point, four files per replica
    assert polytube.collect(tmp_path / "py")["points"] == collected["points"]


UMBRELLA = """\
version = 1
name = "umbrella-tiny"
base = "wobble"
windows = 3
range = "period"
start = 0.0
k = 800.0
steps = 2000
discard = 0.1
bins = 12
[set]
"model.N" = 3
"output.trajectory_every" = 0
"output.timeseries_every" = 10
"""


def test_umbrella_is_polytube_umbrella(polytube_bin, tmp_path):
    plan = tmp_path / "u.toml"
    plan.write_text(UMBRELLA)
    assert polytube.umbrella(plan, out=tmp_path / "set", setup_only=True) is None
    assert (tmp_path / "set" / "plan.toml").exists()
    rep = polytube.umbrella(plan, out=tmp_path / "py")
    run_cli(polytube_bin, "umbrella", str(plan), "--out", str(tmp_path / "cli"))
    cli = json.loads((tmp_path / "cli" / "umbrella.json").read_text())
    ours = json.loads((tmp_path / "py" / "umbrella.json").read_text())
    assert ours["delta_e"] == cli["delta_e"] and ours["wham"] == cli["wham"]
    assert rep["delta_e"] == cli["delta_e"] and rep["folder"] == str(tmp_path / "py")
    # The figure and tables, as the command writes them, to the byte.
    for name in ("umbrella.png", "umbrella.svg", "umbrella.csv"):
        ours, theirs = tmp_path / "py" / name, tmp_path / "cli" / name
        assert ours.read_bytes() == theirs.read_bytes(), name
    again = polytube.umbrella(plan, out=tmp_path / "py", analyze_only=True)
    assert again["delta_e"] == rep["delta_e"]
