"""Simulation: stepping, callbacks, checkpoints, interrupts, errors."""

from __future__ import annotations

import copy
import os
import re
import signal
import sys
import threading
import time

import numpy as np
import pytest

import polytube
from polytube import BlowUpError, Model, PolytubeError, Simulation

SMALL = {"P": 7, "N": 3}


def small(**kw) -> Simulation:
    return Simulation(Model(**SMALL), **kw)


def state(sim: Simulation):
    return sim.step_count, sim.positions, sim.velocities, sim.forces


def same(a: Simulation, b: Simulation) -> bool:
    return (
        a.step_count == b.step_count
        and np.array_equal(a.positions, b.positions)
        and np.array_equal(a.velocities, b.velocities)
        and np.array_equal(a.forces, b.forces)
        and a.energies == b.energies
    )


def test_defaults_and_properties():
    sim = Simulation(Model())
    d = sim.dynamics
    assert d == {
        "T": 3.0,
        "gamma": 1.0,
        "m": 1.0,
        "dt": 0.001,
        "integrator": "bbk",
        "seed": 1,
        "clamp_rings": 2,
        "steps": 20000,
        "initial": "cylinder",
        "precision": "f64",
    }
    assert sim.precision == "f64" and 'precision="f64"' in repr(sim)
    assert (sim.step_count, sim.time, sim.replica, sim.free_start) == (0, 0.0, 0, 26)
    assert sim.model == Model()
    assert sim.positions.shape == sim.velocities.shape == (533, 3)
    assert np.array_equal(sim.positions, Model().reference_positions())
    assert not sim.velocities.any()
    assert sim.hinge_sines().shape == (20, 13)
    assert sim.vertex_hinge_sines().shape == (533,)
    assert "step_count=0" in repr(sim)
    # Read-only copies: writing into them raises instead of being lost.
    x = sim.positions
    with pytest.raises(ValueError, match="read-only"):
        x[:] = 0
    assert sim.positions.any()


def test_steps_are_deterministic_and_chunking_does_not_matter():
    a, b = small(), small()
    a.step(300)
    for _ in range(3):
        b.run(100)
    for _ in range(7):
        b.step()
    b.step(0)
    assert a.step_count == 300 and b.step_count == 307
    a.step(7)
    assert same(a, b)
    assert a.time == pytest.approx(0.307)
    e = a.energies
    assert e == Model(**SMALL).energy(a.positions)
    assert a.kinetic_temperature() > 0
    # Clamped rings never move.
    ref = Model(**SMALL).reference_positions()
    assert np.array_equal(a.positions[: a.free_start], ref[: a.free_start])


@pytest.mark.parametrize("integrator", ["bbk", "baoab", "gjf"])
def test_checkpoint_continues_bit_for_bit(integrator):
    sim = small(integrator=integrator, initial="random", seed=5)
    sim.step(123)
    data = sim.checkpoint()
    assert isinstance(data, bytes) and data[:8] == b"PTUBSIM2"
    again = Simulation.restore(data)
    assert same(sim, again)
    assert again.dynamics == sim.dynamics and again.replica == sim.replica
    sim.step(250)
    again.step(250)
    assert same(sim, again)
    twin = sim.copy()
    sim.step(10)
    twin.step(10)
    assert same(sim, twin)
    assert same(sim, copy.deepcopy(sim))


def test_mixed_precision_runs_close_to_f64():
    a = small(seed=3, initial="random")
    b = small(seed=3, initial="random", precision="mixed")
    assert b.precision == "mixed" and b.dynamics["precision"] == "mixed"
    assert 'precision="mixed"' in repr(b)
    assert np.array_equal(a.positions, b.positions)  # the same start
    a.step(300)
    b.step(300)
    assert a.step_count == b.step_count == 300
    # Single-precision forces: not the same bits, but close over a short run.
    assert not np.array_equal(a.positions, b.positions)
    assert np.abs(a.positions - b.positions).max() < 1e-4
    assert np.abs(a.forces - b.forces).max() < 1e-3 * np.abs(a.forces).max()
    # Deterministic: another mixed run of the same seed has the same bits.
    c = small(seed=3, initial="random", precision="mixed")
    c.step(300)
    assert same(b, c)
    # The precision comes along from a configuration too.
    cfg = polytube.Config(set=["model.P=7", "model.N=3", "dynamics.precision=mixed"])
    assert cfg.dynamics["precision"] == "mixed"
    assert Simulation.from_config(cfg).precision == "mixed"


@pytest.mark.parametrize("integrator", ["bbk", "baoab", "gjf"])
def test_mixed_checkpoint_continues_bit_for_bit(integrator):
    sim = small(integrator=integrator, initial="random", seed=5, precision="mixed")
    sim.step(123)
    again = Simulation.restore(sim.checkpoint())
    assert again.precision == "mixed"
    assert again.dynamics == sim.dynamics and again.replica == sim.replica
    assert same(sim, again)
    sim.step(250)
    again.step(250)
    assert same(sim, again)
    # Its forces are still the single-precision kernel's, not the double one's.
    exact = again.model.forces(again.positions)
    assert not np.array_equal(again.forces, exact)
    assert np.abs(again.forces - exact).max() < 1e-3 * np.abs(exact).max()


def test_bad_checkpoints_raise():
    data = small().checkpoint()
    with pytest.raises(PolytubeError, match="bad magic"):
        Simulation.restore(b"nonsense" + data[8:])
    with pytest.raises(PolytubeError, match="truncated"):
        Simulation.restore(data[:-5])
    corrupt = bytearray(data)
    corrupt[-1] ^= 0xFF
    with pytest.raises(PolytubeError, match="checksum"):
        Simulation.restore(bytes(corrupt))
    with pytest.raises(PolytubeError, match="expected one of a Simulation"):
        Simulation.restore(polytube.Ensemble(Model(**SMALL), 2).checkpoint())
    with pytest.raises(PolytubeError, match="not a polytube checkpoint"):
        Simulation.restore(b"")


def test_callbacks_see_the_right_steps():
    sim = small()
    seen = []

    def cb(step, s):
        assert s is sim
        assert s.step_count == step
        seen.append((step, s.positions))

    assert sim.run(100, every=25, callback=cb) == 100
    assert [s for s, _ in seen] == [25, 50, 75, 100]
    ref = small()
    ref.step(50)
    assert np.array_equal(seen[1][1], ref.positions)
    seen.clear()
    sim.step(5)
    sim.run(50, every=20, callback=cb)  # absolute multiples of `every`
    assert [s for s, _ in seen] == [120, 140]
    assert sim.step_count == 155
    # Returning False stops; None (or anything else) goes on.
    seen.clear()
    assert sim.run(1000, every=10, callback=lambda s, _: s < 185) == 35
    assert sim.step_count == 190
    # A callback may step the simulation itself: its steps shift the multiples.
    seen.clear()
    sim.run(20, every=10, callback=lambda s, x: (seen.append(s), x.step(1)))
    assert seen == [200, 210]
    assert sim.step_count == 212


def test_callback_exceptions_propagate():
    sim = small()

    def cb(step, s):
        if step == 30:
            raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        sim.run(100, every=10, callback=cb)
    assert sim.step_count == 30
    sim.step(1)


def test_bad_dynamics_raise_the_core_message():
    m = Model(**SMALL)
    cases = [
        ({"dt": 0.0}, "`dynamics.dt` = 0: expected a finite number > 0"),
        ({"T": -1.0}, "`dynamics.T` = -1: expected a finite number ≥ 0"),
        ({"m": float("nan")}, "`dynamics.m` = NaN"),
        ({"clamp_rings": 8}, "`dynamics.clamp_rings` = 8: expected an integer ≤ 2N+1 = 7"),
        ({"clamp_rings": -1}, "`dynamics.clamp_rings` = -1"),
        ({"integrator": "euler"}, '`dynamics.integrator` = "euler": expected one of bbk'),
        ({"initial": "sphere"}, '`dynamics.initial` = "sphere": expected one of cylinder'),
        ({"precision": "f32"}, '`dynamics.precision` = "f32": expected one of f64, mixed'),
        ({"seed": -1}, "`dynamics.seed` = -1: expected an integer"),
        ({"replica": 2**64}, "`replica` = 18446744073709551616"),
        ({"positions": np.zeros((5, 3))}, r"positions: expected shape \(49, 3\), got \(5, 3\)"),
    ]
    for kw, msg in cases:
        with pytest.raises(PolytubeError, match=msg if "positions" in kw else re.escape(msg)):
            Simulation(m, **kw)
    with pytest.raises(TypeError):
        Simulation("not a model")
    sim = Simulation(m)
    with pytest.raises(PolytubeError, match="every = 0"):
        sim.run(10, every=0, callback=lambda s, x: None)
    with pytest.raises(PolytubeError, match="give `every`"):
        sim.run(10, callback=lambda s, x: None)
    with pytest.raises(PolytubeError, match="`n` = -1"):
        sim.step(-1)
    assert sim.step_count == 0


def test_initial_positions_and_shapes():
    m = Model(**SMALL)
    x = m.reference_positions() * 1.001
    sim = Simulation(m, positions=x, clamp_rings=1)
    # Clamped rings are reset to the reference, the rest is as given.
    assert np.array_equal(sim.positions[7:], x[7:])
    assert np.array_equal(sim.positions[:7], m.reference_positions()[:7])
    for shape in ["full", "arc", "zigzag", "helix", "random"]:
        s = Simulation(m, initial=shape)
        assert not np.array_equal(s.positions, m.reference_positions()), shape


def test_blow_up_raises_and_keeps_the_state():
    sim = small(dt=0.5)
    with pytest.raises(BlowUpError, match="blew up at step") as err:
        sim.step(10_000)
    assert isinstance(err.value, RuntimeError)
    assert 0 < sim.step_count < 10_000


def test_non_finite_start_positions_are_bad_input():
    m = Model(**SMALL)
    x = m.reference_positions()
    x[-1, 2] = np.inf
    with pytest.raises(PolytubeError, match=r"positions: \[\d+, 2\] = inf"):
        Simulation(m, positions=x)
    with pytest.raises(PolytubeError, match=r"positions: \[\d+, 2\] = inf"):
        polytube.Ensemble(m, 2, positions=x)


def test_zero_temperature_is_deterministic_and_cold():
    a, b = small(T=0.0, seed=1), small(T=0.0, seed=2)
    a.step(50)
    b.step(50)
    assert same(a, b)
    # No noise: only the reference's round-off forces move the beads.
    assert np.abs(a.velocities).max() < 1e-9


def test_gil_is_released_while_stepping():
    sim = Simulation(Model(N=20))
    t = time.perf_counter()
    sim.step(200)
    per_step = (time.perf_counter() - t) / 200
    n = max(200, int(1.0 / per_step))  # about one second
    ticks = 0
    worker = threading.Thread(target=sim.step, args=(n,))
    worker.start()
    busy = 0
    while worker.is_alive():
        time.sleep(0.002)
        ticks += 1
        try:  # between chunks a consistent snapshot, during one a clean error
            assert sim.positions.shape == (533, 3)
        except RuntimeError as e:
            assert "borrowed" in str(e)
            busy += 1
    worker.join()
    assert busy > 0
    assert sim.step_count == 200 + n
    # Holding the GIL, the loop would tick once a chunk (about 20 times a second).
    assert ticks > 100, ticks


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_interrupts_a_long_run_and_leaves_it_usable():
    sim = Simulation(Model(N=20))
    timer = threading.Timer(0.3, os.kill, args=(os.getpid(), signal.SIGINT))
    t = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        sim.run(10**9)
    elapsed = time.perf_counter() - t
    timer.join()
    assert elapsed < 1.5, elapsed
    reached = sim.step_count
    assert 0 < reached < 10**9
    # The state is the run's at the step reached.
    ref = Simulation(Model(N=20))
    ref.step(reached)
    assert np.array_equal(ref.positions, sim.positions)
    sim.step(3)
    assert sim.step_count == reached + 3
