"""The paper's phenomenological models: the ``polytube theory …`` subcommands, with the
same arguments (as keywords: ``--mu-s`` is ``mu_s``, ``--P`` is ``P``) and the same checks.

Each function returns the object ``polytube theory … --json`` prints, as a dict: numbers
are floats or ints, lists of numbers numpy arrays (``profile["s"]``, ``scan["mu_s"]``,
``rms_y``), other lists (state names) lists. Bad arguments raise
:class:`polytube.PolytubeError` naming the argument. Units: lengths in d, energies in kB·T0,
temperatures in T0, time in τ.

- :func:`three_circle`: the three-circle model of one section (Fig. 4): ΔR, ΔX, energy and
  state at ``mu_s``, and/or a scan over μs;
- :func:`kink`: the confostack kink at the barrier: ℓ, regime, m, ΔE, the profile φ(s);
- :func:`kink_density`: P1 and ΔE from P, or P1 and P from ΔE;
- :func:`rotor`: rigid-rotor diffusion D_φ0, D_φ, D̃, and the bead arc's friction;
- :func:`kink_deflection`: the single short kink model √⟨y²(s)⟩;
- :func:`hinge`: the derived figures of the hinge double well A s⁴ + B s³ + C s².
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from . import _polytube as _p

__all__ = ["hinge", "kink", "kink_deflection", "kink_density", "rotor", "three_circle"]


def _arrays(v: Any) -> Any:
    """Lists of numbers as numpy arrays, recursively."""
    if isinstance(v, dict):
        return {k: _arrays(x) for k, x in v.items()}
    if isinstance(v, list):
        if v and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
            return np.asarray(v)
        return [_arrays(x) for x in v]
    return v


def _out(text: str) -> dict:
    return _arrays(json.loads(text))


def three_circle(
    mu_s: float | None = None,
    *,
    P: int = 13,
    A: float = 3350.0,
    B: float = 2960.0,
    C: float = 290.0,
    scan: tuple[float, float, int] | str | None = None,
    log: bool = False,
) -> dict:
    """The three-circle model of one section (``polytube theory three-circle``): the
    minimum at stretching rigidity ``mu_s`` (kB·T0/d²) — ``delta_r``, ``delta_x``,
    ``energy``, ``state`` — and/or a scan over ``scan = (from, to, steps)`` (or the CLI's
    ``"FROM:TO:STEPS"``), evenly in ln μs with ``log``: ``scan`` with the energy curves
    and the ``transitions`` between states."""
    if isinstance(scan, str):
        parts = scan.split(":")
        try:
            if len(parts) != 3:
                raise ValueError
            scan = (float(parts[0]), float(parts[1]), int(parts[2]))
        except ValueError:
            raise _p.PolytubeError(
                f"scan expects FROM:TO:STEPS (e.g. 100:100000:200), got {scan!r}"
            ) from None
    return _out(_p._three_circle(mu_s, P, A, B, C, scan, log))


def kink(
    cp: float,
    w: float,
    length: float,
    *,
    P: int = 13,
    profile: bool = False,
    points: int = 201,
) -> dict:
    """The confostack kink (``polytube theory kink``) for polymorphic stiffness ``cp``
    (kB·T0·d), barrier density ``w`` (kB·T0/d) and confostack length ``length`` (d, 2N
    for N sections): ``ell``, ``regime``, ``m``, the barriers; with ``profile`` also
    ``profile = {"s": …, "phi": …}`` on ``points`` points of [−L/2, L/2]."""
    return _out(_p._kink(cp, w, length, P, profile, points))


def kink_density(
    *,
    sections: int,
    temperature: float,
    p: float | None = None,
    barrier: float | None = None,
) -> dict:
    """The kink density (``polytube theory kink-density``) of a tube of ``sections``
    sections at ``temperature`` (T0): from the probability ``p`` of at least one kink, or
    from the ``barrier`` ΔE (kB·T0) — exactly one of them."""
    return _out(_p._kink_density(sections, temperature, p, barrier))


def rotor(
    kappa: float,
    sections: int,
    temperature: float,
    *,
    barrier: float = 0.0,
    P: int = 13,
    gamma: float = 1.0,
    mass: float = 1.0,
    from_arc: bool = False,
    clamp_rings: int = 0,
) -> dict:
    """Rigid-rotor diffusion (``polytube theory rotor``) of an arc of curvature ``kappa``
    (1/d) and ``sections`` sections at ``temperature``, over a barrier V = (ΔE/2) cos(Pφ):
    ``xi_perp``, ``xi_phi0``, ``d_phi0``, ``i0``, ``d_phi``, ``d_tilde``; with
    ``from_arc`` also ``arc``, the bead arc's exact friction (``clamp_rings`` left out)."""
    return _out(
        _p._rotor(kappa, sections, temperature, barrier, P, gamma, mass, from_arc, clamp_rings)
    )


def kink_deflection(
    kappa: float,
    sections: int,
    *,
    P: int = 13,
    points_per_d: int = 1,
) -> dict:
    """The single short kink model (``polytube theory kink-deflection``): √⟨y²(s)⟩ over the
    kink positions n = 1 … N for a confostack of curvature ``kappa``: ``s``, ``rms_y``,
    ``max``, ``s_at_max``."""
    return _out(_p._kink_deflection(kappa, sections, P, points_per_d))


def hinge(
    *,
    A: float = 3350.0,
    B: float = 2960.0,
    C: float = 290.0,
    diagonals: str = "crossed",
) -> dict:
    """The hinge double well A s⁴ + B s³ + C s² (``polytube theory hinge``): the curved
    minimum, depth, barrier, curvature, μb2 and the free dimer angle, ``per_hinge`` and for
    the ``lattice``'s split (``diagonals``: ``crossed``, ``zigzag`` or ``uniform``)."""
    return _out(_p._hinge(A, B, C, diagonals))
