"""polytube.run, resume and open_run: the CLI's run directories, byte for byte."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import RUN_FILES, SMALL_CONFIG, read_xyz_last, run_cli

import polytube


def test_a_python_run_writes_the_cli_files_byte_for_byte(cli_small, py_small):
    for name in RUN_FILES:
        assert (py_small / name).read_bytes() == (cli_small / name).read_bytes(), name
    assert json.loads((py_small / "summary.json").read_text())["steps"] == 6000


def test_config_text_dicts_and_paths_resolve_alike(small_config, tmp_path):
    a = polytube.Config(small_config)
    b = polytube.Config(SMALL_CONFIG)
    c = polytube.Config(
        {
            "preset": "wobble",
            "model": {"N": 4},
            "dynamics": {"steps": 6000, "seed": 7},
            "output": {"trajectory_every": 100, "timeseries_every": 10},
        }
    )
    d = polytube.Config(preset="wobble", set=["model.N=4", "dynamics.steps=6000"])
    assert a == b == c
    assert d == c.replace(
        "dynamics.seed=1", "output.trajectory_every=500", "output.timeseries_every=20"
    )
    assert d != c
    assert a.to_dict()["model"]["N"] == 4
    assert a.dynamics["clamp_rings"] == 2
    assert a.model == polytube.Model(N=4)
    assert a.name == "small"
    assert polytube.Model.from_config(str(small_config)) == polytube.Model(N=4)
    assert polytube.Config().to_dict() == polytube.Config(preset="wobble").to_dict()


def test_the_config_toml_is_the_one_the_cli_writes(cli_small, small_config):
    assert polytube.Config(small_config).to_toml() == (cli_small / "config.toml").read_text()
    assert polytube.open_run(cli_small).config == polytube.Config(small_config).to_dict()


def test_simulation_from_config_ends_at_final_xyz(cli_small, small_config):
    sim = polytube.Simulation.from_config(small_config)
    sim.run()
    assert np.array_equal(sim.positions, read_xyz_last(cli_small / "final.xyz"))


def test_a_biased_configuration_runs_under_its_bias_like_the_cli(polytube_bin, tmp_path):
    # An umbrella window: the CLI's run and Simulation.from_config end at the same bits,
    # and both differ from the free run.
    text = SMALL_CONFIG.replace("steps = 6000", "steps = 2000") + (
        '\n[bias]\nkind = "umbrella"\nk = 400.0\nphi0 = 0.2\n'
    )
    cfg = tmp_path / "window.toml"
    cfg.write_text(text)
    out = tmp_path / "window"
    run_cli(polytube_bin, "run", str(cfg), "--out", str(out))
    sim = polytube.Simulation.from_config(str(cfg))
    assert sim.bias_energy is not None and sim.bias_energy >= 0.0
    sim.run()
    assert np.array_equal(sim.positions, read_xyz_last(out / "final.xyz"))
    free = polytube.Simulation.from_config(text.split("[bias]")[0])
    free.run()
    assert free.bias_energy is None
    assert not np.array_equal(free.positions, sim.positions)
    with pytest.raises(ValueError, match="bias"):
        sim.checkpoint()


def test_open_run_reads_frames_timeseries_and_summary(cli_small):
    run = polytube.open_run(cli_small)
    assert run.replicas == [run]
    header = (cli_small / "timeseries.csv").read_text().splitlines()[0].split(",")
    ts = run.timeseries
    assert list(ts.columns if hasattr(ts, "columns") else ts) == header
    step = np.asarray(ts["step"])
    assert step.dtype == np.int64
    assert np.array_equal(step, np.arange(0, 6001, 10))
    assert np.asarray(ts["time"])[-1] == 6.0
    frames = list(run.frames())
    assert [f[0] for f in frames] == list(range(0, 6001, 100))
    step, time, x = frames[-1]
    assert (step, time) == (6000, 6.0)
    assert x.shape == (run.n_vertices, 3) == (117, 3)
    final = run.final_positions
    assert np.array_equal(final, read_xyz_last(cli_small / "final.xyz"))
    # The trajectory's 6 decimals against final.xyz's full precision.
    assert np.max(np.abs(x - final)) <= 5e-7
    *_, s2 = next(run.frames(s2=True))
    assert s2.shape == (117,)
    assert run.summary["steps"] == 6000
    assert run.finished


def test_timeseries_without_pandas_is_a_dict_of_arrays(cli_small, monkeypatch):
    import builtins

    real = builtins.__import__

    def no_pandas(name, *args, **kwargs):
        if name == "pandas":
            raise ImportError("no pandas")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pandas)
    ts = polytube.open_run(cli_small).timeseries
    assert isinstance(ts, dict)
    assert ts["phi"].dtype == np.float64 and len(ts["phi"]) == 601


def test_replicas_equal_the_cli_replicas(polytube_bin, tmp_path):
    cfg = polytube.Config(preset="wobble", set=["model.N=3", "dynamics.steps=300"])
    run = polytube.run(cfg, out=tmp_path / "py", replicas=2, threads=2)
    run_cli(
        polytube_bin,
        "run",
        "--set",
        "model.N=3",
        "--set",
        "dynamics.steps=300",
        "--replicas",
        "2",
        "--out",
        str(tmp_path / "cli"),
    )
    assert len(run.replicas) == 2
    top = "config.toml"
    assert (tmp_path / "py" / top).read_bytes() == (tmp_path / "cli" / top).read_bytes()
    for r in range(2):
        for name in [n for n in RUN_FILES if n != top]:
            a = tmp_path / "py" / f"replica-{r:03d}" / name
            b = tmp_path / "cli" / f"replica-{r:03d}" / name
            assert a.read_bytes() == b.read_bytes(), (r, name)
    assert run.replicas[1].summary["steps"] == 300
    with pytest.raises(polytube.PolytubeError, match="replicas"):
        run.timeseries  # noqa: B018


def test_resume_extends_a_finished_run_like_the_cli(polytube_bin, tmp_path):
    base = ["model.N=3", "dynamics.steps=200"]
    polytube.run(polytube.Config(set=base), out=tmp_path / "py")
    polytube.resume(tmp_path / "py", set=["dynamics.steps=400"])
    sets = [a for s in base for a in ("--set", s)]
    run_cli(polytube_bin, "run", *sets, "--out", str(tmp_path / "cli"))
    run_cli(polytube_bin, "run", "--resume", str(tmp_path / "cli"), "--set", "dynamics.steps=400")
    for name in RUN_FILES:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()


def test_bad_input_raises_polytube_error(tmp_path, py_small):
    with pytest.raises(polytube.PolytubeError, match=r"model\.P"):
        polytube.Config({"model": {"P": 4}})
    with pytest.raises(polytube.PolytubeError, match="unknown key"):
        polytube.Config("[model]\nNN = 3\n")
    with pytest.raises(polytube.PolytubeError, match="cannot read config"):
        polytube.Config(tmp_path / "missing.toml")
    with pytest.raises(polytube.PolytubeError, match="unknown preset"):
        polytube.Model.preset("nope")
    with pytest.raises(polytube.PolytubeError, match="not empty"):
        polytube.run(polytube.Config(set=["dynamics.steps=10"]), out=py_small)
    with pytest.raises(polytube.PolytubeError, match="replicas"):
        polytube.run(None, out=tmp_path / "r", replicas=0)
    with pytest.raises(polytube.PolytubeError, match="not a run directory"):
        polytube.resume(tmp_path)
    with pytest.raises(polytube.PolytubeError):
        polytube.open_run(tmp_path / "nowhere")
    with pytest.raises(polytube.PolytubeError, match="expected a number"):
        polytube.Config({"dynamics": {"T": [1]}})
    for e in [polytube.PolytubeError("x")]:
        assert isinstance(e, ValueError)


def test_force_replaces_a_run(tmp_path):
    cfg = polytube.Config(set=["model.N=2", "dynamics.steps=50"])
    polytube.run(cfg, out=tmp_path / "r")
    run = polytube.run(cfg.replace("dynamics.steps=60"), out=tmp_path / "r", force=True)
    assert run.summary["steps"] == 60


def test_a_run_that_blows_up_raises_blow_up_error(tmp_path):
    cfg = polytube.Config(set=["model.N=2", "dynamics.steps=2000", "dynamics.dt=0.05"])
    with pytest.raises(polytube.BlowUpError, match="blew up"):
        polytube.run(cfg, out=tmp_path / "r")
    assert (tmp_path / "r" / "checkpoint.bin").exists()


def test_threads_are_checked_and_progress_goes_to_stderr(tmp_path, capfd):
    cfg = polytube.Config(set=["model.N=2", "dynamics.steps=20"])
    with pytest.raises(polytube.PolytubeError, match="threads"):
        polytube.run(cfg, out=tmp_path / "a", threads=0)
    polytube.run(cfg, out=tmp_path / "b", replicas=2, threads=1, progress=True)
    assert "replica" in capfd.readouterr().err
