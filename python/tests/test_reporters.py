"""Reporters: a Simulation with a RunReporter leaves the CLI's run directory, byte for
byte; the protocol for the user's own reporters; progress."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
from conftest import RUN_FILES, run_cli

import polytube

# The summary's numbers that are the same however the run was made (not the wall times).
SAME = ["steps", "time", "energy", "mean_kinetic_temperature", "phi_change", "rings"]


def same_files(a, b):
    for name in RUN_FILES:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    sa = json.loads((a / "summary.json").read_text())
    sb = json.loads((b / "summary.json").read_text())
    assert {k: sa[k] for k in SAME} == {k: sb[k] for k in SAME}


def test_a_simulation_with_a_run_reporter_writes_the_cli_directory(
    polytube_bin, cli_small, small_config, tmp_path
):
    cfg = polytube.Config(small_config)
    sim = polytube.Simulation.from_config(cfg)
    rep = polytube.RunReporter(tmp_path / "run", config=cfg)
    assert rep.every == 10  # gcd of the time series' 10 and the trajectory's 100
    assert sim.run(reporters=[rep]) == 6000
    same_files(tmp_path / "run", cli_small)
    assert rep.summaries[0]["steps"] == 6000
    run = polytube.open_run(tmp_path / "run")
    assert run.finished and len(run.timeseries["step"]) == 601
    # `polytube analyze` reads it as it reads the CLI's run: the same numbers.
    a, b = tmp_path / "a", tmp_path / "b"
    ours = json.loads(
        run_cli(polytube_bin, "analyze", str(tmp_path / "run"), "--json", "--out", str(a))
    )
    cli = json.loads(run_cli(polytube_bin, "analyze", str(cli_small), "--json", "--out", str(b)))
    assert ours["diffusion"] == cli["diffusion"] and ours["barrier"] == cli["barrier"]


def test_sim_reporters_stop_and_the_cli_resumes_to_the_same_bytes(
    polytube_bin, cli_small, small_config, tmp_path
):
    cfg = polytube.Config(small_config)
    sim = polytube.Simulation.from_config(cfg)
    sim.reporters.append(polytube.RunReporter(tmp_path / "run", config=cfg))
    sim.run(2345)
    assert (tmp_path / "run" / "checkpoint.bin").exists()
    assert not (tmp_path / "run" / "summary.json").exists()
    run_cli(polytube_bin, "run", "--resume", str(tmp_path / "run"))
    same_files(tmp_path / "run", cli_small)


def test_a_run_continued_in_python_equals_one_run(cli_small, small_config, tmp_path):
    cfg = polytube.Config(small_config)
    sim = polytube.Simulation.from_config(cfg)
    sim.reporters = [polytube.RunReporter(tmp_path / "run", config=cfg)]
    sim.run(1000)
    sim.step(7)
    sim.run()
    same_files(tmp_path / "run", cli_small)


def test_python_resume_completes_a_reporter_directory(cli_small, small_config, tmp_path):
    cfg = polytube.Config(small_config)
    sim = polytube.Simulation.from_config(cfg)
    sim.run(3000, reporters=[polytube.RunReporter(tmp_path / "run", config=cfg)])
    polytube.resume(tmp_path / "run")
    same_files(tmp_path / "run", cli_small)


def test_an_ensemble_writes_one_directory_per_replica(polytube_bin, small_config, tmp_path):
    run_cli(
        polytube_bin, "run", str(small_config), "--replicas", "3", "--out", str(tmp_path / "cli")
    )
    cfg = polytube.Config(small_config)
    ens = polytube.Ensemble(cfg.model, 3, **cfg.dynamics)
    ens.run(reporters=[polytube.RunReporter(tmp_path / "py", config=cfg)])
    cli, py = tmp_path / "cli", tmp_path / "py"
    assert (py / "config.toml").read_bytes() == (cli / "config.toml").read_bytes()
    for r in range(3):
        d = f"replica-{r:03d}"
        for name in RUN_FILES[1:]:
            assert (py / d / name).read_bytes() == (cli / d / name).read_bytes(), (d, name)
    assert polytube.open_run(py).finished


def test_a_run_reporter_without_config_writes_the_simulation_and_output_keywords(tmp_path):
    model = polytube.Model(N=3)
    sim = polytube.Simulation(model, steps=300, seed=5)
    rep = polytube.RunReporter(tmp_path / "run", timeseries_every=50, trajectory_every=150)
    sim.run(reporters=[rep])
    run = polytube.open_run(tmp_path / "run")
    assert run.config["model"] == model.to_dict()
    assert run.config["dynamics"] == sim.dynamics
    assert run.config["output"]["timeseries_every"] == 50
    assert list(run.timeseries["step"]) == [0, 50, 100, 150, 200, 250, 300]
    assert [f[0] for f in run.frames()] == [0, 150, 300]
    assert np.array_equal(run.final_positions, sim.positions)


def test_running_past_the_steps_extends_the_directory(tmp_path):
    sim = polytube.Simulation(polytube.Model(N=3), steps=200)
    rep = polytube.RunReporter(tmp_path / "run", timeseries_every=100, trajectory_every=100)
    sim.run(reporters=[rep])
    sim.run(100, reporters=[rep])
    run = polytube.open_run(tmp_path / "run")
    assert run.config["dynamics"]["steps"] == 300
    assert run.summary["steps"] == 300
    assert list(run.timeseries["step"]) == [0, 100, 200, 300]


def test_run_reporter_refusals(tmp_path, small_config):
    cfg = polytube.Config(small_config)
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("x")
    sim = polytube.Simulation.from_config(cfg)
    with pytest.raises(polytube.PolytubeError, match="not empty") as e:
        sim.run(10, reporters=[polytube.RunReporter(tmp_path / "full", config=cfg)])
    assert "force=True" in str(e.value) and "--" not in str(e.value)
    other = polytube.Simulation(polytube.Model(N=5))
    with pytest.raises(polytube.PolytubeError, match=r"config's \[model\]"):
        other.run(10, reporters=[polytube.RunReporter(tmp_path / "a", config=cfg)])
    sim.step(3)
    with pytest.raises(polytube.PolytubeError, match="begins at step 0"):
        sim.run(10, reporters=[polytube.RunReporter(tmp_path / "b", config=cfg)])
    with pytest.raises(polytube.PolytubeError, match="replica=2"):
        polytube.Simulation(polytube.Model(N=3), replica=2).run(
            1, reporters=[polytube.RunReporter(tmp_path / "c")]
        )
    with pytest.raises(polytube.PolytubeError, match="streams"):
        polytube.Ensemble(polytube.Model(N=3), [1, 2]).run(
            1, reporters=[polytube.RunReporter(tmp_path / "d")]
        )
    with pytest.raises(polytube.PolytubeError, match="timeseries_every"):
        polytube.RunReporter(tmp_path / "e", timeseries_every=-1)


def test_polytube_run_into_a_full_directory_names_python_arguments(tmp_path):
    (tmp_path / "x").write_text("x")
    with pytest.raises(polytube.PolytubeError) as e:
        polytube.run(None, out=tmp_path, set=["dynamics.steps=10"])
    msg = str(e.value)
    assert "--" not in msg and "force=True" in msg and "polytube.resume" in msg


class Recorder:
    def __init__(self, every):
        self.every = every
        self.calls = []

    def setup(self, sim, steps):
        self.calls.append(("setup", sim.step_count, steps))

    def report(self, sim):
        self.calls.append(("report", sim.step_count, sim.energies["total"]))

    def finish(self, sim):
        self.calls.append(("finish", sim.step_count))


def test_the_reporter_protocol():
    sim = polytube.Simulation(polytube.Model(N=3), steps=1000)
    rec, rec2 = Recorder(100), Recorder(250)
    assert isinstance(rec, polytube.Reporter)
    sim.reporters.append(rec)
    sim.run(500, reporters=[rec2])
    steps = [c[1] for c in rec.calls if c[0] == "report"]
    assert steps == [0, 100, 200, 300, 400, 500]
    assert [c[1] for c in rec2.calls if c[0] == "report"] == [0, 250, 500]
    assert rec.calls[0] == ("setup", 0, 500) and rec.calls[-1] == ("finish", 500)
    # A second call does not report its start again, and the multiples go on.
    sim.run(150)
    assert [c[1] for c in rec.calls if c[0] == "report"][-2:] == [500, 600]
    # Reporting does not change the trajectory.
    ref = polytube.Simulation(polytube.Model(N=3), steps=1000)
    ref.run(650)
    assert np.array_equal(ref.positions, sim.positions)


def test_bad_reporters_are_refused():
    sim = polytube.Simulation(polytube.Model(N=3))
    with pytest.raises(polytube.PolytubeError, match=r"reporters\[0\]"):
        sim.run(1, reporters=[object()])
    with pytest.raises(polytube.PolytubeError, match="reporters"):
        sim.run(1, reporters=3)


def test_an_interrupted_run_calls_finish_and_a_failing_one_does_not():
    class Stop(Recorder):
        def report(self, sim):
            super().report(sim)
            if sim.step_count == 200:
                raise KeyboardInterrupt

    sim = polytube.Simulation(polytube.Model(N=3))
    rec = Stop(100)
    with pytest.raises(KeyboardInterrupt):
        sim.run(500, reporters=[rec])
    assert rec.calls[-1] == ("finish", 200)

    class Fail(Recorder):
        def report(self, sim):
            raise RuntimeError("no")

        def abort(self, sim):
            self.calls.append(("abort", sim.step_count))

    rec = Fail(10)
    with pytest.raises(RuntimeError):
        sim.run(50, reporters=[rec])
    assert rec.calls == [("setup", 200, 50), ("abort", 210)]


def test_a_blown_up_run_keeps_its_last_checkpoint_and_resumes(tmp_path):
    sim = polytube.Simulation(polytube.Model(N=3), steps=400, dt=0.5)
    rep = polytube.RunReporter(tmp_path / "run", timeseries_every=10, checkpoint_every=10)
    with pytest.raises(polytube.BlowUpError):
        sim.run(reporters=[rep])
    assert (tmp_path / "run" / "checkpoint.bin").exists()
    # The lock is released: the directory can be taken up again in this process (where it
    # blows up again, from its last good checkpoint).
    with pytest.raises(polytube.BlowUpError):
        polytube.resume(tmp_path / "run")


def test_progress_lines():
    buf = io.StringIO()
    sim = polytube.Simulation(polytube.Model(N=3))
    sim.run(1000, reporters=[polytube.ProgressReporter(file=buf, tqdm=False)])
    lines = buf.getvalue().splitlines()
    assert len(lines) == 11, lines
    assert lines[0].startswith("step 100: 100 of 1000 (10 %)")
    assert lines[-1].startswith("1000 steps in ")


def test_progress_bar_with_tqdm():
    pytest.importorskip("tqdm")
    buf = io.StringIO()
    ens = polytube.Ensemble(polytube.Model(N=3), 2)
    ens.run(300, reporters=[polytube.ProgressReporter(file=buf, tqdm=True)])
    assert "300/300" in buf.getvalue()
