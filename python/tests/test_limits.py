"""The CLI's limits and Python's names in every message: sizes, seeds, counts and the
arguments they came from; nothing that would exhaust the interpreter's memory is tried."""

from __future__ import annotations

import numpy as np
import pytest

import polytube
from polytube import Config, Ensemble, Model, PolytubeError, Simulation


def test_lattice_sizes_name_their_real_range_and_the_vertex_cap():
    with pytest.raises(PolytubeError, match=r"`model.N` = -3: expected an integer from 1 to"):
        Model(N=-3)
    with pytest.raises(PolytubeError, match=r"`model.P` = 4: expected an integer from 5 to"):
        Model(P=4)
    with pytest.raises(PolytubeError, match=r"`model.N` = True"):
        Model(N=True)
    # The CLI's cap (polytube-io's MAX_VERTICES), refused before anything is allocated.
    with pytest.raises(PolytubeError, match="a lattice of at most 2000000 vertices"):
        Model(N=100_000, P=1000)
    with pytest.raises(PolytubeError, match="at most 2000000 vertices"):
        Model(N=8).replace(N=100_000, P=1000)


def test_seeds_and_steps_stop_at_the_largest_toml_integer():
    m = Model(N=2)
    assert Simulation(m, seed=2**63 - 1).dynamics["seed"] == 2**63 - 1
    for key in ["seed", "steps"]:
        with pytest.raises(PolytubeError, match=rf"`dynamics.{key}` = 9223372036854775808"):
            Simulation(m, **{key: 2**63})
    with pytest.raises(PolytubeError, match=r"dynamics\.seed"):
        Ensemble(m, 2, seed=[1, 2**63])
    with pytest.raises(PolytubeError, match=r"dynamics\.seed"):
        Simulation(m, seed=-1)


def test_replica_counts_carry_the_cli_cap():
    m = Model(N=2)
    for n in [10**9, 0, -3]:
        with pytest.raises(PolytubeError, match=rf"replicas = {n}: expected an integer from 1 to"):
            Ensemble(m, n)
    with pytest.raises(PolytubeError, match="replicas = 0: expected an integer from 1 to"):
        polytube.run(None, replicas=0)


def test_analysis_bins_and_theory_points_carry_the_cli_caps(cli_small):
    with pytest.raises(PolytubeError, match="bins must be an integer from 7 to 100000"):
        polytube.analyze(cli_small, bins=10**12)
    with pytest.raises(PolytubeError, match="bins = -1: expected an integer from 7 to 100000"):
        polytube.analyze(cli_small, bins=-1)
    with pytest.raises(PolytubeError, match="points must be an integer from 2 to"):
        polytube.theory.kink(1.0, 1.0, 10.0, profile=True, points=10**10)
    with pytest.raises(PolytubeError, match="steps from 2 to"):
        polytube.theory.three_circle(scan=(1.0, 10.0, 10**9))


def test_config_set_takes_a_string_or_a_list():
    assert Config(set="model.N=8").model.N == 8
    assert Config(set=["model.N=8", "dynamics.steps=10"]).dynamics["steps"] == 10
    assert Config(set=("model.N=8",)) == Config(set="model.N=8")
    with pytest.raises(PolytubeError, match=r'set: expected a "table\.key=value" string'):
        Config(set=3)
    with pytest.raises(PolytubeError) as e:
        Config(set="model.P=4")
    assert str(e.value).startswith("set model.P=4: model.P = 4") and "--" not in str(e.value)


def test_messages_name_python_arguments(tmp_path):
    (tmp_path / "x").write_text("x")
    with pytest.raises(PolytubeError) as e:
        polytube.run(None, out=tmp_path, set="dynamics.steps=10")
    assert "--" not in str(e.value) and "force=True" in str(e.value)
    with pytest.raises(PolytubeError, match="threads = 1000000: at most"):
        polytube.run(None, out=tmp_path / "new", threads=10**6)


def test_bad_arrays_are_refused_everywhere():
    m = Model(N=2)
    x = m.reference_positions()
    bad = [x + 0j, np.ones(x.shape, dtype=bool), np.where(np.arange(x.size) == 7, np.nan, 1.0)]
    for arr in bad:
        arr = arr.reshape(x.shape)
        for f in [m.energy, m.forces, m.hinge_sines]:
            with pytest.raises(PolytubeError, match="positions"):
                f(arr)
        with pytest.raises(PolytubeError, match="positions"):
            Simulation(m, positions=arr)
