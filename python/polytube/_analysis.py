"""``polytube.analyze``: the analysis of ``polytube analyze`` from Python."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Union

import numpy as np

from ._polytube import _analyze

PathLike = Union[str, "os.PathLike[str]"]


class Analysis(dict):
    """The analysis of run directories: a dict with the content of ``analysis.json`` (what
    ``polytube analyze --json`` prints; ``plots`` lists the figures' files, empty unless
    ``figures=True``), with
    the data behind the figures as attributes:

    - ``kymograph``: the hinge sines of the first replica binned in time, ``(N, P,
      columns)`` float64 (the mean sine of hinge (n, j) over each time bin), or ``None``;
      ``kymograph_t`` the ``columns + 1`` bin edges in τ;
    - ``kink_tracks``: the counted kinks of the first replica's first frames, a dict of
      arrays ``t`` (τ), ``ring`` and ``sign`` (±1);
    - ``phi_t`` and ``endpoint``: per replica, ``(n, 2)`` arrays of (t, φ) and (X, Y),
      thinned;
    - ``transitions``: the transition states, a dict of arrays ``replica``, ``t``,
      ``phi``, ``x``, ``y``;
    - ``histogram``: the counts of φ mod 2π/P over ``inputs.options.bins`` bins
      (``barrier.bin_centres`` and ``barrier.v_kt`` give V(φ) when it was estimated);
    - ``plot_data``: all of it, as returned by the Rust side.

    ``summary()`` is the text ``polytube analyze`` prints; the repr is one line.
    """

    def __init__(self, report: dict, plots: dict, summary: str = ""):
        super().__init__(report)
        self._summary = summary
        self.plot_data = plots
        self.phi_t: list[np.ndarray] = plots["phi_t"]
        self.endpoint: list[np.ndarray] = plots["endpoint"]
        self.transitions: dict[str, np.ndarray] = plots["transitions"]
        self.histogram: np.ndarray = plots["histogram"]
        self.kink_tracks: dict[str, np.ndarray] = plots["kink_marks"]
        self.kink_track_frames: int = plots["kink_track_frames"]
        kym = plots["kymograph"]
        if kym is None:
            self.kymograph = None
            self.kymograph_t = None
        else:
            model = report["inputs"]["model"]
            n, p = model["N"], model["P"]
            values = kym["values"]
            self.kymograph = values.reshape(n, p, values.shape[1])
            t0, t1 = kym["t_extent"]
            self.kymograph_t = np.linspace(t0, t1, values.shape[1] + 1)

    @property
    def report(self) -> dict:
        """The report as a plain dict (``analysis.json``)."""
        return dict(self)

    def summary(self) -> str:
        """The summary ``polytube analyze`` prints (without ``--json``)."""
        return self._summary

    def __repr__(self) -> str:
        inputs = self.get("inputs", {})
        model = inputs.get("model", {})
        replicas = len(inputs.get("replicas") or [])
        start = f", start={model['start']}" if model.get("start") else ""
        return (
            f"Analysis(replicas={replicas}, P={model.get('P')}, N={model.get('N')}{start}, "
            f"keys={len(self)}; summary() for the numbers, dict(a) for the report)"
        )


def analyze(
    dirs: PathLike | Sequence[PathLike],
    *,
    skip: int | None = None,
    fit_range: tuple[float, float] | None = None,
    bins: int = 50,
    kink_threshold: float | None = None,
    kink_orientation: str = "classified",
    out: PathLike | None = None,
    figures: bool = False,
) -> Analysis:
    """Analyses one or several run directories (replicas pooled) as ``polytube analyze``
    does, with its options: ``skip`` (steps of equilibration dropped; default 10 %),
    ``fit_range=(t_min, t_max)`` of D_φ in τ, ``bins`` of V(φ), ``kink_threshold``
    (protofilament spacings) and ``kink_orientation`` (``"classified"`` or
    ``"weighted"``). With ``out``, ``analysis.json`` is written there. With
    ``figures=True`` the CLI's figures are drawn too (the same PNG and SVG files, by the
    same code), into ``out`` or, as ``polytube analyze`` does, ``DIR/analysis`` of the
    first directory; the report's ``plots`` lists them. Returns an :class:`Analysis`: a
    dict of the report, with the figures' data as attributes.
    """
    if isinstance(dirs, (str, os.PathLike)):
        dirs = [dirs]
    paths = [os.fspath(d) for d in dirs]
    report, plots, summary = _analyze(
        paths,
        skip,
        None if fit_range is None else (float(fit_range[0]), float(fit_range[1])),
        bins,
        kink_threshold,
        kink_orientation,
        None if out is None else os.fspath(out),
        figures,
    )
    return Analysis(report, plots, summary)
