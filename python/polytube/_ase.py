"""``polytube.to_ase``: a frame as an ``ase.Atoms``, with the model's neutral species."""

from __future__ import annotations

from typing import Any

import numpy as np

from ._polytube import PolytubeError


def to_ase(
    positions: Any,
    model: Any = None,
    *,
    s2: Any = None,
    clamp_rings: int | None = None,
    time: float | None = None,
    step: int | None = None,
):
    """The frame ``positions`` (``(n_vertices, 3)``, in d) as an ``ase.Atoms``.

    Every vertex is the neutral species ``X`` with mass 1.0 set explicitly (the model's
    bead mass m = 1; the CLI's files label clamped and free vertices ``B`` and ``C``,
    which ASE would read as boron and carbon, with their masses). ``atoms.arrays["s2"]``
    is the per-vertex hinge sine: ``s2`` when given, else computed from the positions with
    ``model`` (:meth:`Model.vertex_hinge_sines`, as the trajectories' ``s2`` column).
    With ``clamp_rings``, ``atoms.arrays["clamped"]`` marks the clamped vertices (the
    first ``model.clamped(clamp_rings)`` in vertex order); ``time`` (τ) and ``step`` go
    into ``atoms.info`` as ``Time`` and ``Step``.
    No periodic box. Raises ``ImportError`` when ASE is not installed.
    """
    try:
        import ase
    except ImportError as e:
        raise ImportError(
            "polytube.to_ase needs ASE (the Atomic Simulation Environment): pip install ase"
        ) from e
    x = np.asarray(positions, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != 3:
        raise PolytubeError(f"positions: expected shape (n_vertices, 3), got {x.shape}")
    n = len(x)
    atoms = ase.Atoms(symbols=["X"] * n, positions=x, pbc=False)
    atoms.set_masses(np.ones(n))
    if s2 is None and model is not None:
        s2 = model.vertex_hinge_sines(x)
    if s2 is not None:
        s2 = np.asarray(s2, dtype=np.float64)
        if s2.shape != (n,):
            raise PolytubeError(f"s2: expected shape ({n},), got {s2.shape}")
        atoms.arrays["s2"] = s2
    if clamp_rings is not None:
        if model is None:
            raise PolytubeError("clamp_rings needs the model (for P)")
        atoms.arrays["clamped"] = np.arange(n) < model.clamped(clamp_rings)
    if time is not None:
        atoms.info["Time"] = float(time)
    if step is not None:
        atoms.info["Step"] = int(step)
    return atoms
