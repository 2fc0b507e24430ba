"""Parity with the `polytube` binary: the same numbers, to the last bit."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
from conftest import read_xyz_last, run_cli

import polytube

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    tomllib = None

needs_tomllib = pytest.mark.skipif(tomllib is None, reason="tomllib needs Python 3.11+")


def test_energy_and_forces_equal_the_binary(polytube_bin, cli_run):
    frame = cli_run / "final.xyz"
    out = json.loads(run_cli(polytube_bin, "energy", "--xyz", str(frame), "--forces"))
    x = read_xyz_last(frame)
    model = polytube.Model()
    e, f = model.energy_forces(x)
    assert list(e) == list(polytube.ENERGY_KEYS)
    assert set(out) == {*polytube.ENERGY_KEYS, "forces"}
    for k in polytube.ENERGY_KEYS:
        assert e[k] == out[k], k
    assert np.array_equal(f, np.array(out["forces"]))
    assert np.array_equal(model.forces(x), f)
    assert model.energy(x) == e


def test_a_python_run_equals_the_cli_run(cli_run):
    sim = polytube.Simulation(polytube.Model(), steps=200)
    sim.run()
    assert sim.step_count == 200
    assert np.array_equal(sim.positions, read_xyz_last(cli_run / "final.xyz"))


@needs_tomllib
def test_a_run_from_the_cli_config_equals_the_cli_run(cli_run):
    cfg = tomllib.loads((cli_run / "config.toml").read_text())
    model = polytube.Model(**cfg["model"])
    assert model.to_dict() == cfg["model"]
    sim = polytube.Simulation(model, **cfg["dynamics"])
    assert sim.dynamics == cfg["dynamics"]
    sim.run()
    assert np.array_equal(sim.positions, read_xyz_last(cli_run / "final.xyz"))


@needs_tomllib
def test_a_mixed_precision_run_equals_the_cli_run(polytube_bin, tmp_path):
    out = tmp_path / "mixed"
    sets = ["dynamics.steps=200", "dynamics.precision=mixed", "model.N=4"]
    run_cli(polytube_bin, "run", *[a for s in sets for a in ("--set", s)], "--out", str(out))
    cfg = tomllib.loads((out / "config.toml").read_text())
    assert cfg["dynamics"]["precision"] == "mixed"
    sim = polytube.Simulation(polytube.Model(**cfg["model"]), **cfg["dynamics"])
    assert sim.dynamics == cfg["dynamics"]
    sim.run()
    assert np.array_equal(sim.positions, read_xyz_last(out / "final.xyz"))


def test_replicas_equal_the_cli_replicas(polytube_bin, tmp_path):
    out = tmp_path / "reps"
    run_cli(
        polytube_bin,
        "run",
        "--set",
        "dynamics.steps=50",
        "--set",
        "model.N=4",
        "--replicas",
        "3",
        "--out",
        str(out),
    )
    model = polytube.Model(N=4)
    ens = polytube.Ensemble(model, 3, steps=50)
    ens.run()
    for r in range(3):
        x = read_xyz_last(out / f"replica-{r:03d}" / "final.xyz")
        assert np.array_equal(ens.positions[r], x), r
        sim = polytube.Simulation(model, steps=50, replica=r)
        sim.run()
        assert np.array_equal(sim.positions, x), r


@needs_tomllib
def test_presets_equal_the_cli_presets(polytube_bin):
    """Both read polytube-io's table; this checks the whole run each preset makes."""
    listed = [ln.split()[0] for ln in run_cli(polytube_bin, "presets").splitlines() if ln.strip()]
    assert listed == polytube.Model.preset_names() == polytube.Config.preset_names()
    assert list(polytube.Config.presets()) == listed
    for name in listed:
        cfg = tomllib.loads(run_cli(polytube_bin, "presets", "--show", name))
        assert polytube.Model.preset(name).to_dict() == cfg["model"], name
        assert polytube.Config(preset=name).to_dict() == cfg, name


def test_defaults_equal_the_cli_default_config(polytube_bin, tmp_path):
    """`Model()` and `Simulation(Model())` are the CLI's default run (preset `wobble`),
    steps included; a configuration without a preset differs as documented."""
    if tomllib is None:
        pytest.skip("tomllib needs Python 3.11+")
    cfg = tomllib.loads(run_cli(polytube_bin, "presets", "--show", "wobble"))
    assert polytube.Model().to_dict() == cfg["model"]
    assert polytube.Simulation(polytube.Model()).dynamics == cfg["dynamics"]
    assert polytube.Ensemble(polytube.Model(), 2).dynamics == [cfg["dynamics"]] * 2
    # A configuration without a preset starts from the core's defaults: no clamped ring.
    assert polytube.Config({}).dynamics == {**cfg["dynamics"], "clamp_rings": 0, "steps": 100000}


@needs_tomllib
def test_a_start_lattice_run_equals_the_cli_run(polytube_bin, tmp_path):
    """The 13_3 lattice with its seam: the Simulation of the preset is the CLI's run, and
    the energy and forces of `Model(start=3)` at its last frame the CLI's."""
    out = tmp_path / "seam"
    sets = ["model.N=4", "dynamics.steps=60", "output.trajectory_every=20"]
    flags = [a for s in sets for a in ("--set", s)]
    run_cli(polytube_bin, "run", "--preset", "microtubule-13-3", *flags, "--out", str(out))
    cfg = tomllib.loads((out / "config.toml").read_text())
    assert cfg["model"]["start"] == 3
    model = polytube.Model(**cfg["model"])
    assert model == polytube.Model.preset("microtubule-13-3").replace(N=4)
    assert model.n_vertices == 9 * 13 + 3
    sim = polytube.Simulation.from_config(
        polytube.Config(preset="microtubule-13-3", set=["model.N=4", "dynamics.steps=60"])
    )
    assert sim.model == model and sim.free_start == model.clamped(cfg["dynamics"]["clamp_rings"])
    sim.run()
    assert sim.step_count == 60
    frame = out / "final.xyz"
    x = read_xyz_last(frame)
    assert np.array_equal(sim.positions, x)
    energy = json.loads(
        run_cli(
            polytube_bin,
            "energy",
            "--xyz",
            str(frame),
            "--forces",
            "--config",
            str(out / "config.toml"),
        )
    )
    e, f = polytube.Model(
        start=3, N=4, **{k: v for k, v in cfg["model"].items() if k not in ("start", "N")}
    ).energy_forces(x)
    for k in polytube.ENERGY_KEYS:
        assert e[k] == energy[k], k
    assert np.array_equal(f, np.array(energy["forces"]))
