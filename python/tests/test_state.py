"""State you can set: T, positions and velocities (checked), a temperature ramp, and
state arrays that refuse to be written into."""

from __future__ import annotations

import numpy as np
import pytest

import polytube
from polytube import Ensemble, Model, PolytubeError, Simulation

SMALL = {"P": 13, "N": 3}


def test_setting_t_is_the_run_at_that_t():
    m = Model(**SMALL)
    a = Simulation(m, T=3.0, integrator="baoab")
    a.T = 5.0
    assert a.T == 5.0 and a.dynamics["T"] == 5.0
    a.run(300)
    b = Simulation(m, T=5.0, integrator="baoab")
    b.run(300)
    assert np.array_equal(a.positions, b.positions)
    c = Simulation(m, T=3.0, integrator="baoab")
    c.run(300)
    assert not np.array_equal(a.positions, c.positions)
    # It is part of the state a checkpoint carries.
    assert Simulation.restore(a.checkpoint()).T == 5.0
    with pytest.raises(PolytubeError, match=r"dynamics\.T"):
        a.T = -1.0
    assert a.T == 5.0


def test_setting_positions_and_velocities():
    m = Model(**SMALL)
    sim = Simulation(m)
    sim.run(100)
    x = np.array(sim.positions)
    x[sim.free_start :] *= 1.001
    sim.positions = x
    assert np.array_equal(sim.positions, x)
    moved = Simulation(m, positions=x)
    assert np.array_equal(sim.forces, moved.forces)
    assert sim.step_count == 100
    v = np.zeros_like(x)
    sim.velocities = v
    assert not sim.velocities.any() and sim.kinetic_temperature() == 0.0
    # Checked: shape, finiteness, dtype, and the clamped rows keep their values.
    with pytest.raises(PolytubeError, match=r"expected shape \(91, 3\), got \(90, 3\)"):
        sim.positions = x[:-1]
    y = x.copy()
    y[50, 1] = np.nan
    with pytest.raises(PolytubeError, match=r"positions: \[50, 1\] = NaN"):
        sim.positions = y
    y = x.copy()
    y[0, 0] += 1
    with pytest.raises(PolytubeError, match="row 0 is a clamped vertex"):
        sim.positions = y
    w = v.copy()
    w[3, 2] = 1.0
    with pytest.raises(PolytubeError, match="row 3 is a clamped vertex"):
        sim.velocities = w
    with pytest.raises(PolytubeError, match="booleans"):
        sim.velocities = np.zeros((91, 3), dtype=bool)
    assert np.array_equal(sim.positions, x)


def test_state_arrays_are_read_only():
    sim = Simulation(Model(**SMALL))
    ens = Ensemble(Model(**SMALL), 2)
    for arr in [sim.positions, sim.velocities, sim.forces, ens.positions, ens.T]:
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 1.0
    # A copy is writeable and, set back, is the new state.
    x = sim.positions.copy()
    x[-1, 2] += 0.01
    sim.positions = x
    assert sim.positions[-1, 2] == x[-1, 2]


def test_ensemble_setters_equal_the_simulations_setters():
    m = Model(**SMALL)
    ens = Ensemble(m, 3, integrator="gjf")
    ens.run(100)
    ens.T = [1.0, 2.0, 4.0]
    assert list(ens.T) == [1.0, 2.0, 4.0]
    x = np.array(ens.positions)
    x[:, -1] += 0.01
    ens.positions = x
    ens.run(100)
    for r, t in enumerate([1.0, 2.0, 4.0]):
        s = Simulation(m, integrator="gjf", replica=r)
        s.run(100)
        s.T = t
        y = np.array(s.positions)
        y[-1] += 0.01
        s.positions = y
        s.run(100)
        assert np.array_equal(ens.positions[r], s.positions), r
    ens.T = 2.5
    assert list(ens.T) == [2.5] * 3
    with pytest.raises(PolytubeError, match="one value per replica"):
        ens.T = [1.0, 2.0]
    with pytest.raises(PolytubeError, match=r"positions\[1\]: row 0 is a clamped"):
        y = np.array(ens.positions)
        y[1, 0, 0] += 1
        ens.positions = y


def test_a_temperature_ramp(tmp_path):
    sim = Simulation(Model(**SMALL), T=1.0)
    seen = []

    class Watch:
        every = 100

        def report(self, s):
            seen.append((s.step_count, s.T))

    ramp = polytube.TemperatureRamp(2.0, 4.0, every=100)
    sim.run(400, reporters=[ramp, Watch()])
    assert seen == [(0, 2.0), (100, 2.5), (200, 3.0), (300, 3.5), (400, 4.0)]
    # A run directory records one T: a RunReporter refuses the ramp.
    with pytest.raises(PolytubeError, match=r"\[dynamics\] changed"):
        Simulation(Model(**SMALL), steps=400).run(
            400,
            reporters=[
                polytube.TemperatureRamp(2.0, 4.0, every=100),
                polytube.RunReporter(tmp_path / "run", timeseries_every=100),
            ],
        )
