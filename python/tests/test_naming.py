"""One naming rule: properties for state, methods for computations, the same names in
Simulation and Ensemble; short reprs."""

from __future__ import annotations

import inspect

import numpy as np

import polytube
from polytube import Ensemble, Model, Simulation


def kinds(cls):
    out = {}
    for name, value in inspect.getmembers(cls):
        if name.startswith("_"):
            continue
        out[name] = "property" if inspect.isdatadescriptor(value) else "method"
    return out


def test_simulation_and_ensemble_share_names_and_kinds():
    sim, ens = kinds(Simulation), kinds(Ensemble)
    # Only what one replica or many have alone differs.
    assert set(sim) - set(ens) == {
        "bias_energy",
        "copy",
        "free_start",
        "replica",
        "vertex_hinge_sines",
        "from_config",
    }
    assert set(ens) - set(sim) == {"lanes", "replicas", "simd", "simulation"}
    for name in set(sim) & set(ens):
        assert sim[name] == ens[name], name
    state = [
        "positions",
        "velocities",
        "forces",
        "energies",
        "T",
        "step_count",
        "time",
        "dynamics",
        "model",
        "precision",
        "reporters",
    ]
    for name in state:
        assert sim[name] == "property", name
    for name in ["hinge_sines", "kinetic_temperature", "run", "step", "checkpoint"]:
        assert sim[name] == "method", name


def test_the_ensemble_names_are_the_simulations():
    m = Model(N=2)
    ens = Ensemble(m, 2)
    ens.run(20)
    sim = Simulation(m, replica=1)
    sim.run(20)
    assert ens.kinetic_temperature()[1] == sim.kinetic_temperature()
    assert ens.energies["total"][1] == sim.energies["total"]
    assert np.array_equal(ens.hinge_sines()[1], sim.hinge_sines())


def test_reprs_are_short_and_analysis_has_a_summary(cli_small):
    a = polytube.analyze(cli_small)
    assert len(repr(a)) < 200 and repr(a).startswith("Analysis(replicas=1, P=13, N=4")
    text = a.summary()
    assert text.startswith("1 run(s): P = 13, N = 4") and "D_phi" in text
    assert "--" not in text
    for obj in [
        Model(),
        Simulation(Model(N=2)),
        Ensemble(Model(N=2), 2),
        polytube.Config(),
        polytube.open_run(cli_small),
        polytube.RunReporter("x"),
        polytube.ProgressReporter(),
    ]:
        assert len(repr(obj)) < 300, type(obj)


def test_an_analysis_repr_shows_the_start_number(tmp_path):
    cfg = polytube.Config(
        preset="microtubule-13-3",
        set=[
            "model.N=2",
            "dynamics.steps=400",
            "output.trajectory_every=100",
            "output.timeseries_every=10",
            "output.progress=false",
        ],
    )
    polytube.run(cfg, out=tmp_path / "run")
    a = polytube.analyze(tmp_path / "run", skip=0)
    assert repr(a).startswith("Analysis(replicas=1, P=13, N=2, start=3, keys="), repr(a)
