"""polytube.to_ase: neutral species, mass 1, the hinge sine as an array."""

from __future__ import annotations

import numpy as np
import pytest

import polytube


def test_to_ase(py_small):
    ase = pytest.importorskip("ase")
    run = polytube.open_run(py_small)
    step, time, x, s2 = list(run.frames(s2=True))[-1]
    model = run.model
    atoms = polytube.to_ase(x, model, time=time, step=step, clamp_rings=2)
    assert isinstance(atoms, ase.Atoms)
    assert np.array_equal(atoms.positions, x)
    assert set(atoms.get_chemical_symbols()) == {"X"}
    assert np.array_equal(atoms.get_masses(), np.ones(len(x)))
    # The trajectory's s2 column (6 decimals) is the model's per-vertex hinge sine.
    assert np.max(np.abs(atoms.arrays["s2"] - s2)) < 2e-6
    assert atoms.arrays["clamped"].sum() == 2 * model.P
    assert atoms.info["Time"] == time and atoms.info["Step"] == step
    given = polytube.to_ase(x, s2=s2)
    assert np.array_equal(given.arrays["s2"], s2)
    with pytest.raises(polytube.PolytubeError, match="shape"):
        polytube.to_ase(x[:, :2])


def test_to_ase_without_ase_says_so(monkeypatch):
    import builtins

    real = builtins.__import__

    def no_ase(name, *args, **kwargs):
        if name == "ase":
            raise ImportError("no ase")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_ase)
    with pytest.raises(ImportError, match="pip install ase"):
        polytube.to_ase(np.zeros((3, 3)))
