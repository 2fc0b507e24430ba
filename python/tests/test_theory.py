"""polytube.theory equals `polytube theory … --json`."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import run_cli

import polytube
from polytube import theory


def _same(py, cli, path="") -> None:
    if isinstance(cli, dict):
        assert set(py) == set(cli), path
        for k in cli:
            _same(py[k], cli[k], f"{path}.{k}")
    elif isinstance(cli, list) and cli and all(isinstance(x, (int, float)) for x in cli):
        assert isinstance(py, np.ndarray), path
        assert np.array_equal(py, np.asarray(cli)), path
    elif isinstance(cli, list):
        assert len(py) == len(cli), path
        for i, (a, b) in enumerate(zip(py, cli)):
            _same(a, b, f"{path}[{i}]")
    else:
        assert py == cli, (path, py, cli)


CASES = [
    (["three-circle", "--mu-s", "40000"], lambda: theory.three_circle(40000)),
    (
        ["three-circle", "--scan", "100:100000:30", "--log", "--P", "13"],
        lambda: theory.three_circle(scan=(100, 100000, 30), log=True),
    ),
    (
        ["three-circle", "--mu-s", "1e5", "--scan", "100:200000:12"],
        lambda: theory.three_circle(1e5, scan="100:200000:12"),
    ),
    (
        ["kink", "--cp", "400", "--w", "2", "--length", "40", "--profile", "--points", "11"],
        lambda: theory.kink(400, 2, 40, profile=True, points=11),
    ),
    (["kink", "--cp", "400", "--w", "0.1", "--length", "10"], lambda: theory.kink(400, 0.1, 10)),
    (
        ["kink-density", "--p", "0.3", "--sections", "20", "--temperature", "3"],
        lambda: theory.kink_density(p=0.3, sections=20, temperature=3),
    ),
    (
        ["kink-density", "--barrier", "5", "--sections", "20", "--temperature", "3"],
        lambda: theory.kink_density(barrier=5, sections=20, temperature=3),
    ),
    (
        ["rotor", "--kappa", "0.01", "--sections", "20", "--temperature", "3", "--barrier", "2"],
        lambda: theory.rotor(0.01, 20, 3, barrier=2),
    ),
    (
        [
            "rotor",
            "--kappa",
            "0.01",
            "--sections",
            "5",
            "--temperature",
            "3",
            "--from-arc",
            "--clamp-rings",
            "2",
        ],
        lambda: theory.rotor(0.01, 5, 3, from_arc=True, clamp_rings=2),
    ),
    (
        ["kink-deflection", "--kappa", "0.02", "--sections", "10", "--points-per-d", "2"],
        lambda: theory.kink_deflection(0.02, 10, points_per_d=2),
    ),
    (["hinge"], lambda: theory.hinge()),
    (
        ["hinge", "--A", "3000", "--diagonals", "zigzag"],
        lambda: theory.hinge(A=3000, diagonals="zigzag"),
    ),
]


@pytest.mark.parametrize(("args", "call"), CASES, ids=[" ".join(c[0][:3]) for c in CASES])
def test_theory_equals_the_cli(polytube_bin, args, call):
    cli = json.loads(run_cli(polytube_bin, "theory", *args, "--json"))
    _same(call(), cli)


def test_bad_arguments_raise():
    with pytest.raises(polytube.PolytubeError, match="mu_s"):
        theory.three_circle(-1)
    with pytest.raises(polytube.PolytubeError, match="needs mu_s or scan"):
        theory.three_circle()
    with pytest.raises(polytube.PolytubeError, match="scan"):
        theory.three_circle(scan="1:2")
    with pytest.raises(polytube.PolytubeError, match="exactly one"):
        theory.kink_density(sections=3, temperature=1)
    with pytest.raises(polytube.PolytubeError, match="between 0 and 1"):
        theory.kink_density(p=2, sections=3, temperature=1)
    with pytest.raises(polytube.PolytubeError, match="kappa"):
        theory.rotor(0, 3, 1)
    with pytest.raises(polytube.PolytubeError, match="diagonals"):
        theory.hinge(diagonals="spiral")


def test_results_are_typed_dataclasses():
    import dataclasses

    k = theory.kink(400, 2, 40, profile=True, points=11)
    assert isinstance(k, theory.Kink) and dataclasses.is_dataclass(k)
    assert isinstance(k.profile, theory.KinkProfile) and k.profile.s.shape == (11,)
    assert k.ell == k["ell"] and isinstance(k.regime, str)
    assert theory.kink(400, 2, 40).profile is None
    r = theory.rotor(0.01, 20, 3, barrier=2, from_arc=True)
    assert isinstance(r.arc, theory.RotorArc) and r.d_phi < r.d_phi0
    h = theory.hinge()
    assert isinstance(h.lattice, theory.HingeWell) and h.per_hinge.s_min < 0
    tc = theory.three_circle(40000, scan=(100, 1e5, 5))
    assert isinstance(tc.scan, theory.ThreeCircleScan) and tc.scan.mu_s.shape == (5,)
    assert tc.scan["global"] is tc.scan.global_
    assert theory.kink_density(p=0.3, sections=20, temperature=3).p1 > 0
    assert theory.kink_deflection(0.01, 20).rms_y.shape == theory.kink_deflection(0.01, 20).s.shape
    with pytest.raises(dataclasses.FrozenInstanceError):
        k.ell = 1.0
    assert json.loads(json.dumps(theory.kink_density(p=0.3, sections=20, temperature=3).to_dict()))
