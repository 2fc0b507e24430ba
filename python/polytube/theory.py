"""The paper's phenomenological models: the ``polytube theory …`` subcommands, with the
same arguments (as keywords: ``--mu-s`` is ``mu_s``, ``--P`` is ``P``) and the same checks.

Each function returns the object ``polytube theory … --json`` prints as a typed, frozen
dataclass (:class:`ThreeCircle`, :class:`Kink`, :class:`KinkDensity`, :class:`Rotor`,
:class:`KinkDeflection`, :class:`Hinge`, their parts :class:`ThreeCircleScan`,
:class:`KinkProfile`, :class:`RotorArc`, :class:`HingeWell`): a field per key (``None``
where the object has none, e.g. ``Kink.profile`` without ``profile=True``), numbers as
floats or ints, lists of numbers as numpy arrays (``kink.profile.s``, ``scan.mu_s``,
``rms_y``), other lists (state names) as lists. ``to_dict()`` gives the object back, and
``result["key"]`` / ``keys()`` read it as the dict it was. Bad arguments raise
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

import dataclasses
import json
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from . import _polytube as _p

__all__ = [
    "Hinge",
    "HingeWell",
    "Kink",
    "KinkDeflection",
    "KinkDensity",
    "KinkProfile",
    "Rotor",
    "RotorArc",
    "ThreeCircle",
    "ThreeCircleScan",
    "hinge",
    "kink",
    "kink_deflection",
    "kink_density",
    "rotor",
    "three_circle",
]


class _Result:
    """What every theory result has: ``to_dict()``, and a dict's read access to the keys
    the CLI's object has (``result["ell"]``, ``keys()``, ``in``, iteration)."""

    _parts: ClassVar[dict[str, type]] = {}

    @classmethod
    def _of(cls, d: dict) -> Any:
        names = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
        unknown = set(d) - names
        if unknown:  # the CLI's object and these fields are one list: refuse a drift
            raise RuntimeError(f"{cls.__name__}: unexpected keys {sorted(unknown)}")
        values = {}
        for name in names:
            v = d.get(name)
            part = cls._parts.get(name)
            values[name] = part._of(v) if part is not None and isinstance(v, dict) else v
        obj = cls(**values)
        object.__setattr__(obj, "_keys", tuple(k for k in d))
        return obj

    def keys(self) -> tuple[str, ...]:
        return self._keys  # type: ignore[attr-defined]

    def __iter__(self):
        return iter(self.keys())

    def __len__(self) -> int:
        return len(self.keys())

    def __contains__(self, key: object) -> bool:
        return key in self.keys()

    def __getitem__(self, key: str) -> Any:
        if key not in self.keys():
            raise KeyError(key)
        return getattr(self, key)

    def to_dict(self) -> dict:
        """The object ``polytube theory … --json`` prints (arrays as numpy arrays)."""
        out = {}
        for k in self.keys():
            v = getattr(self, k)
            out[k] = v.to_dict() if isinstance(v, _Result) else v
        return out


@dataclass(frozen=True, eq=False)
class ThreeCircleScan(_Result):
    """The scan over μs: per μs the three states' energies, the global one's state and
    ΔR, ΔX, the full confoplex's ΔR; the ``transitions`` between states."""

    mu_s: np.ndarray
    cylinder: np.ndarray
    full: np.ndarray
    full_delta_r: np.ndarray
    delta_r: np.ndarray
    delta_x: np.ndarray
    state: list
    transitions: list
    # `global` is a keyword: the field is `global_`, the key `global`.
    global_: np.ndarray | None = None

    @classmethod
    def _of(cls, d: dict) -> Any:
        order = list(d)
        d = dict(d)
        g = d.pop("global", None)
        obj = super()._of(d)
        object.__setattr__(obj, "global_", g)
        object.__setattr__(obj, "_keys", tuple(order))
        return obj

    def __getitem__(self, key: str) -> Any:
        return self.global_ if key == "global" else super().__getitem__(key)

    def to_dict(self) -> dict:
        return {k: self[k] for k in self.keys()}


@dataclass(frozen=True, eq=False)
class ThreeCircle(_Result):
    """The three-circle model of one section: the minimum at ``mu_s`` (``delta_r``,
    ``delta_x``, ``energy``, ``state``; ``None`` without ``mu_s``) and the ``scan``."""

    P: int
    A: float
    B: float
    C: float
    mu_s: float | None = None
    delta_r: float | None = None
    delta_x: float | None = None
    energy: float | None = None
    state: str | None = None
    scan: ThreeCircleScan | None = None
    _parts: ClassVar[dict[str, type]] = {"scan": ThreeCircleScan}


@dataclass(frozen=True, eq=False)
class KinkProfile(_Result):
    """The kink's profile φ(s) on [−L/2, L/2]."""

    s: np.ndarray
    phi: np.ndarray


@dataclass(frozen=True, eq=False)
class Kink(_Result):
    """The confostack kink at the barrier: its length ``ell``, ``regime``, the elliptic
    parameter ``m``, the barriers, and the ``profile`` (with ``profile=True``)."""

    cp: float
    w: float
    length: float
    P: int
    cp_tilde: float
    critical_length: float
    ell: float
    regime: str
    m: float | None = None
    m_complement: float | None = None
    barrier: float | None = None
    barrier_closed_form: float | None = None
    barrier_plateau: float | None = None
    barrier_uniform: float | None = None
    profile: KinkProfile | None = None
    _parts: ClassVar[dict[str, type]] = {"profile": KinkProfile}


@dataclass(frozen=True, eq=False)
class KinkDensity(_Result):
    """The kink density: P (at least one kink), P1 (a kink per section), ΔE and the mean
    number of kinks."""

    sections: int
    temperature: float
    p: float | None = None
    p1: float | None = None
    barrier: float | None = None
    mean_kinks: float | None = None


@dataclass(frozen=True, eq=False)
class RotorArc(_Result):
    """The bead arc's exact friction and diffusion (``from_arc=True``), beside the
    centerline's and the continuum's."""

    clamp_rings: int
    xi_beads: float
    xi_centerline: float
    xi_continuum: float
    d_beads: float
    d_centerline: float
    d_continuum: float


@dataclass(frozen=True, eq=False)
class Rotor(_Result):
    """Rigid-rotor diffusion: frictions, D_φ0, I0 of the barrier, D_φ and D̃."""

    xi_perp: float
    xi_phi0: float
    d_phi0: float
    bessel_argument: float
    i0: float
    d_phi: float
    d_tilde: float
    arc: RotorArc | None = None
    _parts: ClassVar[dict[str, type]] = {"arc": RotorArc}


@dataclass(frozen=True, eq=False)
class KinkDeflection(_Result):
    """The single short kink model: √⟨y²(s)⟩ (``rms_y``) on ``s``, its maximum."""

    kappa: float
    sections: int
    P: int
    kink_positions: np.ndarray
    s: np.ndarray
    rms_y: np.ndarray
    max: float
    s_at_max: float


@dataclass(frozen=True, eq=False)
class HingeWell(_Result):
    """The double well A s⁴ + B s³ + C s² with coefficients a, b, c: its curved minimum,
    depth, barrier, curvature, μb2 and the free dimer angle."""

    a: float
    b: float
    c: float
    multiplicity: int
    s_min: float | None = None
    s_barrier: float | None = None
    depth: float | None = None
    barrier: float | None = None
    curvature: float | None = None
    mu_b2: float | None = None
    free_dimer_angle_deg: float | None = None


@dataclass(frozen=True, eq=False)
class Hinge(_Result):
    """The hinge double well ``per_hinge`` and for the ``lattice``'s split."""

    diagonals: str
    per_hinge: HingeWell
    lattice: HingeWell
    _parts: ClassVar[dict[str, type]] = {"per_hinge": HingeWell, "lattice": HingeWell}


def _arrays(v: Any) -> Any:
    """Lists of numbers as numpy arrays, recursively."""
    if isinstance(v, dict):
        return {k: _arrays(x) for k, x in v.items()}
    if isinstance(v, list):
        if v and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
            return np.asarray(v)
        return [_arrays(x) for x in v]
    return v


def _out(cls: type, text: str) -> Any:
    return cls._of(_arrays(json.loads(text)))


def three_circle(
    mu_s: float | None = None,
    *,
    P: int = 13,
    A: float = 3350.0,
    B: float = 2960.0,
    C: float = 290.0,
    scan: tuple[float, float, int] | str | None = None,
    log: bool = False,
) -> ThreeCircle:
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
    return _out(ThreeCircle, _p._three_circle(mu_s, P, A, B, C, scan, log))


def kink(
    cp: float,
    w: float,
    length: float,
    *,
    P: int = 13,
    profile: bool = False,
    points: int = 201,
) -> Kink:
    """The confostack kink (``polytube theory kink``) for polymorphic stiffness ``cp``
    (kB·T0·d), barrier density ``w`` (kB·T0/d) and confostack length ``length`` (d, 2N
    for N sections): ``ell``, ``regime``, ``m``, the barriers; with ``profile`` also
    ``profile = {"s": …, "phi": …}`` on ``points`` points of [−L/2, L/2]."""
    return _out(Kink, _p._kink(cp, w, length, P, profile, points))


def kink_density(
    *,
    sections: int,
    temperature: float,
    p: float | None = None,
    barrier: float | None = None,
) -> KinkDensity:
    """The kink density (``polytube theory kink-density``) of a tube of ``sections``
    sections at ``temperature`` (T0): from the probability ``p`` of at least one kink, or
    from the ``barrier`` ΔE (kB·T0) — exactly one of them."""
    return _out(KinkDensity, _p._kink_density(sections, temperature, p, barrier))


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
) -> Rotor:
    """Rigid-rotor diffusion (``polytube theory rotor``) of an arc of curvature ``kappa``
    (1/d) and ``sections`` sections at ``temperature``, over a barrier V = (ΔE/2) cos(Pφ):
    ``xi_perp``, ``xi_phi0``, ``d_phi0``, ``i0``, ``d_phi``, ``d_tilde``; with
    ``from_arc`` also ``arc``, the bead arc's exact friction (``clamp_rings`` left out)."""
    return _out(
        Rotor,
        _p._rotor(kappa, sections, temperature, barrier, P, gamma, mass, from_arc, clamp_rings),
    )


def kink_deflection(
    kappa: float,
    sections: int,
    *,
    P: int = 13,
    points_per_d: int = 1,
) -> KinkDeflection:
    """The single short kink model (``polytube theory kink-deflection``): √⟨y²(s)⟩ over the
    kink positions n = 1 … N for a confostack of curvature ``kappa``: ``s``, ``rms_y``,
    ``max``, ``s_at_max``."""
    return _out(KinkDeflection, _p._kink_deflection(kappa, sections, P, points_per_d))


def hinge(
    *,
    A: float = 3350.0,
    B: float = 2960.0,
    C: float = 290.0,
    diagonals: str = "crossed",
) -> Hinge:
    """The hinge double well A s⁴ + B s³ + C s² (``polytube theory hinge``): the curved
    minimum, depth, barrier, curvature, μb2 and the free dimer angle, ``per_hinge`` and for
    the ``lattice``'s split (``diagonals``: ``crossed``, ``zigzag`` or ``uniform``)."""
    return _out(Hinge, _p._hinge(A, B, C, diagonals))
