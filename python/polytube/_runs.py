"""Run directories: :func:`run` and :func:`resume` write them as ``polytube run`` does (the
same files, byte for byte), :func:`open_run` reads them back."""

from __future__ import annotations

import json
import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any, Union

import numpy as np

from ._polytube import (
    Config,
    PolytubeError,
    _Frames,
    _read_timeseries,
    _resume,
    _run,
    _run_config,
)

PathLike = Union[str, "os.PathLike[str]"]

CONFIG = "config.toml"
TRAJECTORY = "trajectory.xyz"
TIMESERIES = "timeseries.csv"
CHECKPOINT = "checkpoint.bin"
FINAL = "final.xyz"
SUMMARY = "summary.json"


def run(
    config: Any = None,
    out: PathLike | None = None,
    *,
    replicas: int = 1,
    threads: int | None = None,
    force: bool = False,
    progress: bool = False,
    preset: str | None = None,
    set: str | Sequence[str] = (),
) -> Run:
    """Runs ``config`` into the run directory ``out``, as ``polytube run CONFIG --out OUT``
    does: the same ``config.toml``, ``trajectory.xyz``, ``timeseries.csv``,
    ``checkpoint.bin`` and ``final.xyz``, byte for byte, and ``summary.json``.

    ``config`` is a path to a TOML file, TOML text, a dict of the file's shape, a
    :class:`Config`, or ``None`` for the default preset; ``preset`` and ``set``
    (``["dynamics.steps=1000"]``) are ``--preset`` and ``--set``. ``out=None`` makes
    ``runs/NAME-TIMESTAMP`` as the CLI does. ``replicas`` independent replicas go to
    ``out/replica-000`` … on ``threads`` threads (default: all cores). ``force`` replaces
    the files of a non-empty directory. ``progress`` prints a line to standard error
    every 10 s and one per finished replica.

    The GIL is released while the run goes on in a background thread. Ctrl-C stops every
    replica at the step it reached, with a checkpoint, and raises ``KeyboardInterrupt``:
    ``polytube.resume(out)`` or ``polytube run --resume OUT`` then completes the run to
    the bytes of an uninterrupted one. Returns the :class:`Run` (``open_run(out)``).
    """
    path, _summaries = _run(
        config,
        None if out is None else os.fspath(out),
        replicas,
        threads,
        force,
        progress,
        preset,
        set,
    )
    return Run(path)


def resume(
    dir: PathLike,
    *,
    threads: int | None = None,
    progress: bool = False,
    set: str | Sequence[str] = (),
) -> Run:
    """Continues the stopped run in ``dir`` from its checkpoints, as ``polytube run
    --resume DIR``; ``set=["dynamics.steps=2000000"]`` extends a finished run (only
    ``dynamics.steps`` and the checkpoint and progress settings may change). Ctrl-C
    behaves as in :func:`run`. Returns the :class:`Run`."""
    _resume(os.fspath(dir), threads, progress, set)
    return Run(dir)


def _is_replica(p: Path) -> bool:
    name = p.name
    return p.is_dir() and name.startswith("replica-") and name[8:].isdigit() and len(name) >= 11


class Run:
    """A run directory written by ``polytube run`` or :func:`run` (see ``open_run``).

    - ``path``: the directory;
    - ``config``: the resolved configuration as a dict (``version``, ``model``,
      ``dynamics``, ``output``); ``config_object`` the :class:`Config`;
    - ``replicas``: the replica runs, ``[self]`` for a run of one replica;
    - ``timeseries``: the rows of ``timeseries.csv``, a pandas DataFrame when pandas is
      installed, else a dict of numpy arrays; the columns are the CSV header's, ``step``
      int64 and the rest float64;
    - ``frames()``: the frames of ``trajectory.xyz``, ``(step, time, positions)`` with
      positions ``(n_vertices, 3)`` float64; ``final_positions`` the full-precision
      ``final.xyz``;
    - ``summary``: ``summary.json`` as a dict (``None`` while the run is not finished);
    - ``step``: the step its checkpoint holds (``None`` without one).

    For a run of several replicas, the per-replica files are read from
    ``run.replicas[r]``.
    """

    def __init__(self, path: PathLike):
        self.path = Path(path)
        if not self.path.is_dir():
            raise PolytubeError(f"`{self.path}`: no such run directory")
        self.config_object: Config = _run_config(os.fspath(self.path))
        self.config: dict = self.config_object.to_dict()
        reps = sorted(p for p in self.path.iterdir() if _is_replica(p))
        if reps and not (self.path / TIMESERIES).exists():
            self.replicas = [Run(p) for p in reps]
        else:
            self.replicas = [self]

    def __repr__(self) -> str:
        return f"Run({str(self.path)!r}, replicas={len(self.replicas)})"

    @property
    def model(self):
        """The run's :class:`Model`."""
        return self.config_object.model

    @property
    def n_vertices(self) -> int:
        return self.model.n_vertices

    def _own(self, name: str) -> Path:
        if len(self.replicas) > 1:
            raise PolytubeError(
                f"`{self.path}` holds {len(self.replicas)} replicas: read "
                f"`{name}` of one of them, run.replicas[r]"
            )
        p = self.path / name
        if not p.is_file():
            raise PolytubeError(f"`{p}`: no such file (the run wrote none yet)")
        return p

    @property
    def timeseries(self):
        """The time series: a pandas DataFrame (or, without pandas, a dict of arrays)
        whose columns are those of ``timeseries.csv``, in order."""
        header, values = _read_timeseries(os.fspath(self._own(TIMESERIES)))
        cols: dict[str, np.ndarray] = {}
        for i, name in enumerate(header):
            col = values[:, i]
            cols[name] = col.astype(np.int64) if name == "step" else col.copy()
        try:
            import pandas as pd
        except ImportError:
            return cols
        return pd.DataFrame(cols, columns=header)

    def frames(self, file: str = TRAJECTORY, *, s2: bool = False) -> Iterator[tuple]:
        """Iterates over the frames of ``trajectory.xyz`` (or ``file``, e.g.
        ``"final.xyz"``), read one by one: ``(step, time, positions)``, or with
        ``s2=True`` ``(step, time, positions, s2)`` with the per-vertex hinge sine."""
        reader = _Frames(os.fspath(self._own(file)), self.n_vertices)
        for step, time, x, s in reader:
            yield (step, time, x, s) if s2 else (step, time, x)

    @property
    def final_positions(self) -> np.ndarray:
        """The positions of ``final.xyz`` (the same bits as the simulation's)."""
        for _, _, x in self.frames(FINAL):
            return x
        raise PolytubeError(f"`{self.path / FINAL}`: no frame")

    @property
    def summary(self) -> dict | None:
        """``summary.json`` as a dict, ``None`` before the run finished."""
        p = self.path / SUMMARY
        if len(self.replicas) > 1 or not p.is_file():
            return None
        return json.loads(p.read_text())

    @property
    def finished(self) -> bool:
        """Whether every replica wrote its ``summary.json``."""
        return all((r.path / SUMMARY).is_file() for r in self.replicas)


def open_run(dir: PathLike) -> Run:
    """The run directory ``dir`` (written by ``polytube run`` or :func:`run`), to read
    its configuration, time series, frames and summary: a :class:`Run`."""
    return Run(dir)
