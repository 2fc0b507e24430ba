"""The CLI's tools from Python: :func:`minimize`, :func:`ground_state`, :func:`sweep`
(with :func:`sweep_plan` and :func:`collect`) and :func:`umbrella`, by the library
functions ``polytube minimize``, ``ground-state``, ``sweep`` and ``umbrella`` call."""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Union

import numpy as np

from ._polytube import _collect, _ground_state, _minimize, _sweep, _sweep_plan, _umbrella

PathLike = Union[str, "os.PathLike[str]"]


@dataclass(frozen=True)
class Minimized:
    """A minimisation's end: ``positions`` ``(n_vertices, 3)``, whether it ``converged``
    (largest force component below ``ftol``), the ``steps`` taken, the ``max_force``,
    the ``energy`` by term and the ring states (``rings``); ``report`` is the JSON object
    ``polytube minimize`` prints."""

    positions: np.ndarray
    converged: bool
    steps: int
    max_force: float
    energy: dict[str, float]
    rings: list[str]
    report: dict[str, Any] = field(repr=False)


def minimize(
    config: Any = None,
    positions: Any = None,
    *,
    preset: str | None = None,
    set: str | Sequence[str] = (),
    ftol: float = 1e-6,
    max_steps: int = 50_000,
) -> Minimized:
    """Minimises the energy of the configuration's model (FIRE, as ``polytube
    minimize``) from ``positions`` (default: the reference lattice), its clamped rings
    (``dynamics.clamp_rings``) held; ``config``, ``preset`` and ``set`` as for
    :class:`Config`. Returns a :class:`Minimized`."""
    text, x = _minimize(config, positions, preset, set, ftol, max_steps)
    r = json.loads(text)
    return Minimized(
        positions=x,
        converged=r["converged"],
        steps=r["steps"],
        max_force=r["max_force"],
        energy=r["energy"],
        rings=r["rings"],
        report=r,
    )


@dataclass(frozen=True)
class GroundState:
    """A ground-state search: every minimised start (``candidates``, dicts with
    ``start``, ``energy``, ``minimize``, ``rings``, ``pattern``), the index of the
    lowest converged one (``best``), its ``positions``, the curved minimum ``s_curved``
    of the hinge well, and ``table``, what ``polytube ground-state`` prints."""

    candidates: list[dict[str, Any]]
    best: int
    positions: np.ndarray
    s_curved: float | None
    table: str = field(repr=False)

    @property
    def best_candidate(self) -> dict[str, Any]:
        """The lowest candidate."""
        return self.candidates[self.best]


def ground_state(
    config: Any = None,
    *,
    preset: str | None = None,
    set: str | Sequence[str] = (),
    random_starts: int = 4,
    seed: int = 1,
    ftol: float = 1e-6,
) -> GroundState:
    """Searches the ground state of the configuration's model as ``polytube
    ground-state`` does: every systematic start shape and ``random_starts`` random ones
    (from ``seed``), minimised with the clamped rings held. Returns a
    :class:`GroundState`."""
    text, table, x = _ground_state(config, preset, set, random_starts, seed, ftol)
    r = json.loads(text)
    return GroundState(
        candidates=r["candidates"],
        best=r["best"],
        positions=x,
        s_curved=r["s_curved"],
        table=table,
    )


def _plan_arg(plan: PathLike) -> str:
    return os.fspath(plan) if isinstance(plan, os.PathLike) else plan


@dataclass(frozen=True)
class SweepPoint:
    """One point of a sweep plan: its ``index``, its parameter values (``params``) and its
    resolved configuration (``config``, ``config.toml`` text)."""

    index: int
    params: dict[str, Any]
    config: str = field(repr=False)


def sweep_plan(plan: PathLike, out: PathLike | None = None) -> tuple[Path, list[SweepPoint]]:
    """The folder (``sweeps/NAME`` unless ``out``) and the points of a sweep plan (a path
    to its file or its TOML text), read and checked as ``polytube sweep PLAN
    --list-tasks`` does; nothing is written."""
    folder, points = _sweep_plan(_plan_arg(plan), None if out is None else os.fspath(out))
    return Path(folder), [SweepPoint(i, json.loads(p), c) for i, p, c in points]


def sweep(
    plan: PathLike,
    out: PathLike | None = None,
    *,
    threads: int | None = None,
    progress: bool = False,
) -> dict[str, Any]:
    """Runs a sweep plan as ``polytube sweep PLAN``: sets its folder up, runs every point
    (finished ones skipped, started ones continued; Ctrl-C stops them resumably) and
    collects them. Returns ``collected.json`` as a dict, with ``"folder"`` added."""
    folder, collected = _sweep(
        _plan_arg(plan), None if out is None else os.fspath(out), threads, progress
    )
    data = json.loads(Path(collected).read_text())
    return {**data, "folder": folder}


def collect(dir: PathLike) -> dict[str, Any]:
    """Collects a sweep folder as ``polytube sweep collect DIR``: ``collected.json``."""
    return json.loads(Path(_collect(os.fspath(dir))).read_text())


def umbrella(
    plan: PathLike,
    out: PathLike | None = None,
    *,
    threads: int | None = None,
    plain: Sequence[PathLike] = (),
    setup_only: bool = False,
    analyze_only: bool = False,
    progress: bool = False,
) -> dict[str, Any] | None:
    """Umbrella sampling along φ as ``polytube umbrella PLAN``: the plan's windows (a
    sweep over ``bias.phi0``) set up, run and joined by WHAM into V(φ), ΔE and its
    extremes, written as ``umbrella.json`` in the folder (``sweeps/NAME`` unless
    ``out``); ``plain`` run directories give the plain histogram's estimate beside it.
    ``setup_only`` only writes the folder (None is returned), ``analyze_only`` joins
    windows already run. The figure ``umbrella.png``/``.svg`` and the table
    ``umbrella.csv`` (over the turn also ``umbrella_extremes.csv``) are written beside it,
    as the command writes them. Returns ``umbrella.json`` as a dict, with ``"folder"``
    added."""
    folder, text = _umbrella(
        _plan_arg(plan),
        None if out is None else os.fspath(out),
        threads,
        [os.fspath(p) for p in plain],
        setup_only,
        analyze_only,
        progress,
    )
    if text is None:
        return None
    return {**json.loads(text), "folder": folder}
