"""polytube.analyze equals `polytube analyze`'s analysis.json."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import run_cli

import polytube


def _strip(report: dict) -> dict:
    """The report without what names files: the paths given and the replicas'
    directories, and the figures (drawn by the CLI only)."""
    r = json.loads(json.dumps(report))
    r["inputs"].pop("given")
    for rep in r["inputs"]["replicas"]:
        rep.pop("dir")
    r.pop("plots")
    r["unavailable"] = {k: v for k, v in r["unavailable"].items() if not k.startswith("plots.")}
    return r


def _same(a, b, path="") -> None:
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), path
        for k in a:
            _same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and math.isnan(a):
        assert isinstance(b, float) and math.isnan(b), path
    else:
        assert a == b, (path, a, b)


def test_analyze_equals_the_cli(polytube_bin, cli_small, tmp_path):
    cli = json.loads(
        run_cli(polytube_bin, "analyze", str(cli_small), "--json", "--out", str(tmp_path / "a"))
    )
    a = polytube.analyze(cli_small, out=tmp_path / "py")
    assert isinstance(a, dict)
    _same(_strip(a), _strip(cli))
    written = json.loads((tmp_path / "py" / "analysis.json").read_text())
    assert written == json.loads(json.dumps(a.report))
    assert a["format"] == "polytube-analysis/1"


def test_analyze_options_reach_the_pipeline(polytube_bin, cli_small, tmp_path):
    args = ["--skip", "1000", "--bins", "20", "--kink-orientation", "weighted"]
    cli = json.loads(
        run_cli(polytube_bin, "analyze", str(cli_small), *args, "--json", "--out", str(tmp_path))
    )
    a = polytube.analyze([cli_small], skip=1000, bins=20, kink_orientation="weighted")
    _same(_strip(a), _strip(cli))


def test_the_figures_data_are_arrays(cli_small):
    a = polytube.analyze(cli_small)
    n, p = 4, 13
    assert a.kymograph.ndim == 3 and a.kymograph.shape[:2] == (n, p)
    assert a.kymograph_t.shape == (a.kymograph.shape[2] + 1,)
    assert np.all(np.abs(a.kymograph) < 1)
    assert set(a.kink_tracks) == {"t", "ring", "sign"}
    assert len(a.phi_t) == 1 and a.phi_t[0].shape[1] == 2
    assert a.histogram.sum() > 0 and len(a.histogram) == 50
    assert a.kink_track_frames > 0


def test_bad_options_raise(cli_small, tmp_path):
    with pytest.raises(polytube.PolytubeError, match="bins"):
        polytube.analyze(cli_small, bins=3)
    with pytest.raises(polytube.PolytubeError, match="kink_orientation"):
        polytube.analyze(cli_small, kink_orientation="sideways")
    with pytest.raises(polytube.PolytubeError, match="fit_range"):
        polytube.analyze(cli_small, fit_range=(2.0, 1.0))
    with pytest.raises(polytube.PolytubeError, match="not a run directory"):
        polytube.analyze(tmp_path)


def test_figures_are_the_cli_figures(polytube_bin, cli_small, tmp_path):
    a = polytube.analyze(cli_small, figures=True, out=tmp_path / "py")
    run_cli(polytube_bin, "analyze", str(cli_small), "--out", str(tmp_path / "cli"))
    cli = sorted(p.name for p in (tmp_path / "cli").iterdir())
    assert sorted(p.name for p in (tmp_path / "py").iterdir()) == cli
    assert sorted(a["plots"]) == sorted(n for n in cli if n != "analysis.json")
    for name in a["plots"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    assert polytube.analyze(cli_small)["plots"] == []
