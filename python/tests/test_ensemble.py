"""Ensemble: replicas in SIMD lanes equal single runs, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from polytube import Ensemble, Model, PolytubeError, Simulation

SMALL = {"P": 7, "N": 3}


@pytest.mark.parametrize("integrator", ["bbk", "baoab", "gjf"])
def test_replicas_equal_single_runs(integrator):
    m = Model(**SMALL)
    ens = Ensemble(m, replicas=10, seed=4, integrator=integrator, initial="random")
    assert len(ens) == 10 and ens.replicas == list(range(10))
    ens.step(150)
    x, v, f = ens.positions, ens.velocities, ens.forces
    assert x.shape == v.shape == f.shape == (10, m.n_vertices, 3)
    e = ens.energies
    assert e["total"].shape == (10,)
    s = ens.hinge_sines()
    assert s.shape == (10, m.N, m.P)
    for r in range(10):
        sim = Simulation(m, seed=4, integrator=integrator, initial="random", replica=r)
        sim.step(150)
        assert np.array_equal(x[r], sim.positions), r
        assert np.array_equal(v[r], sim.velocities), r
        assert np.array_equal(f[r], sim.forces), r
        assert {k: e[k][r] for k in e} == sim.energies, r
        assert np.array_equal(s[r], sim.hinge_sines()), r
    assert ens.kinetic_temperature().shape == (10,)


def test_mixed_replicas_equal_single_runs():
    """20 replicas: a full group of 16 lanes and a partial one of 4."""
    m = Model(**SMALL)
    assert Ensemble(m, 3).lanes == 8 and Ensemble(m, 3).precision == "f64"
    ens = Ensemble(m, replicas=20, seed=4, initial="random", precision="mixed")
    assert ens.lanes == 16 and ens.precision == "mixed"
    assert all(d["precision"] == "mixed" for d in ens.dynamics)
    assert 'precision="mixed", lanes=16' in repr(ens)
    ens.step(200)
    x, v, f, e = ens.positions, ens.velocities, ens.forces, ens.energies
    for r in range(20):
        sim = Simulation(m, seed=4, initial="random", replica=r, precision="mixed")
        sim.step(200)
        assert np.array_equal(x[r], sim.positions), r
        assert np.array_equal(v[r], sim.velocities), r
        assert np.array_equal(f[r], sim.forces), r
        assert {k: e[k][r] for k in e} == sim.energies, r
    one = ens.simulation(17)
    assert one.precision == "mixed"
    one.step(50)
    ens.step(50)
    assert np.array_equal(one.positions, ens.positions[17])
    # A checkpoint resumes in mixed precision, bit for bit.
    again = Ensemble.restore(ens.checkpoint())
    assert (again.precision, again.lanes) == ("mixed", 16)
    ens.step(100)
    again.step(100)
    assert np.array_equal(again.positions, ens.positions)
    assert np.array_equal(again.velocities, ens.velocities)


def test_streams_temperatures_and_seeds_per_replica():
    m = Model(**SMALL)
    ens = Ensemble(m, replicas=[5, 2, 9], T=[0.0, 1.0, 3.0], seed=[1, 2, 3])
    ens.step(40)
    assert ens.replicas == [5, 2, 9]
    assert [d["T"] for d in ens.dynamics] == [0.0, 1.0, 3.0]
    for r, (stream, t, seed) in enumerate([(5, 0.0, 1), (2, 1.0, 2), (9, 3.0, 3)]):
        sim = Simulation(m, replica=stream, T=t, seed=seed)
        sim.step(40)
        assert np.array_equal(ens.positions[r], sim.positions), r
    one = ens.simulation(2)
    assert (one.replica, one.step_count, one.dynamics["T"]) == (9, 40, 3.0)
    assert np.array_equal(one.positions, ens.positions[2])


@pytest.mark.parametrize("precision", ["f64", "mixed"])
def test_every_simd_level_gives_the_same_bits(precision):
    m = Model(**SMALL)
    results = {}
    for level in ["baseline", "avx2", "avx512"]:
        try:
            ens = Ensemble(m, 3, simd=level, precision=precision)
        except PolytubeError:
            continue  # not on this CPU
        assert ens.simd == level
        ens.step(60)
        results[level] = ens.positions
    assert "baseline" in results
    for x in results.values():
        assert np.array_equal(x, results["baseline"])
    with pytest.raises(PolytubeError, match="expected baseline, avx2 or avx512"):
        Ensemble(m, 2, simd="neon")


def test_checkpoint_and_callbacks():
    m = Model(**SMALL)
    ens = Ensemble(m, 4, seed=9)
    seen = []
    ens.run(60, every=20, callback=lambda s, e: seen.append((s, e.step_count)))
    assert seen == [(20, 20), (40, 40), (60, 60)]
    data = ens.checkpoint()
    again = Ensemble.restore(data)
    ens.step(77)
    again.step(77)
    assert again.step_count == ens.step_count == 137
    assert np.array_equal(again.positions, ens.positions)
    assert np.array_equal(again.velocities, ens.velocities)
    with pytest.raises(PolytubeError, match="expected one of an Ensemble"):
        Ensemble.restore(Simulation(m).checkpoint())


def test_bad_input():
    m = Model(**SMALL)
    with pytest.raises(PolytubeError, match="replicas = 0: expected an integer from 1 to"):
        Ensemble(m, 0)
    with pytest.raises(PolytubeError, match=r"one value per replica \(3\), got 2"):
        Ensemble(m, 3, T=[1.0, 2.0])
    with pytest.raises(PolytubeError, match=r"`dynamics\.dt` = 0"):
        Ensemble(m, 2, dt=0.0)
    with pytest.raises(ValueError) as err:
        Ensemble(m, 2, precision="single")
    assert isinstance(err.value, PolytubeError)
    assert str(err.value) == """`dynamics.precision` = "single": expected one of f64, mixed"""
    with pytest.raises(PolytubeError, match="replica 4: expected 0 ≤ r < 4"):
        Ensemble(m, 4).simulation(4)
    with pytest.raises(PolytubeError, match=r"expected shape \(49, 3\)"):
        Ensemble(m, 2, positions=np.zeros((3, 3)))
