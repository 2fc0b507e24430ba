"""Reporters: what ``Simulation.run`` and ``Ensemble.run`` report to, OpenMM's way.

A reporter is any object with

- ``every``: the steps between two reports (an int; 0 for none), read after ``setup``;
- ``report(sim)``: called after every step that is a multiple of ``every`` (the absolute
  step count, ``sim.step_count``), and with the state a run starts from when it stands at
  step 0;

and optionally ``setup(sim, steps)`` (when a ``run`` or ``step`` call begins, with the
number of steps it will take), ``finish(sim)`` (when it ends, or is interrupted by
Ctrl-C) and ``abort(sim)`` (instead of ``finish`` after an error such as a blow-up).
``sim`` is the ``Simulation`` or ``Ensemble``. Reporters are given to ``run(n,
reporters=[...])`` or kept in ``sim.reporters`` (a list, reported to by every ``run`` and
``step`` call, before those given to ``run``).

Built in: :class:`RunReporter` (the run directory ``polytube run`` writes, byte for byte)
and :class:`ProgressReporter` (a tqdm bar when tqdm is installed, else text lines).
"""

from __future__ import annotations

import sys
import time
from typing import Any, Protocol, TextIO, runtime_checkable

from ._polytube import RunReporter

__all__ = ["ProgressReporter", "Reporter", "RunReporter", "TemperatureRamp"]


@runtime_checkable
class Reporter(Protocol):
    """The reporter protocol (see the module's documentation): ``every`` and
    ``report(sim)``; ``setup(sim, steps)`` and ``finish(sim)`` are optional."""

    every: int

    def report(self, sim: Any) -> None: ...


class ProgressReporter:
    """Shows a run call's progress: a tqdm bar when tqdm is installed (``tqdm=None``) or
    asked for (``tqdm=True``), else a line to ``file`` (standard error) at every report.

    ``every`` defaults to a hundredth of the call's steps with a bar, a tenth with lines.
    """

    def __init__(
        self,
        every: int | None = None,
        *,
        file: TextIO | None = None,
        tqdm: bool | None = None,
    ):
        if every is not None and (not isinstance(every, int) or every < 1):
            raise ValueError(f"every = {every!r}: expected an integer ≥ 1")
        self._every = every
        self.every = every or 1
        self._file = file
        self._want_bar = tqdm
        self._bar: Any = None

    def setup(self, sim: Any, steps: int) -> None:
        self._bar = None
        if self._want_bar is not False:
            try:
                from tqdm.auto import tqdm
            except ImportError:
                if self._want_bar:
                    raise ImportError(
                        "ProgressReporter(tqdm=True) needs tqdm: pip install tqdm"
                    ) from None
            else:
                self._bar = tqdm(total=steps, unit="step", file=self._file)
        share = 100 if self._bar is not None else 10
        self.every = self._every or max(1, steps // share)
        self._steps = steps
        self._first = sim.step_count
        self._start = time.perf_counter()

    def _out(self) -> TextIO:
        return self._file if self._file is not None else sys.stderr

    def report(self, sim: Any) -> None:
        done = sim.step_count - self._first
        if self._bar is not None:
            self._bar.update(done - self._bar.n)
            return
        if done == 0:
            return
        dt = time.perf_counter() - self._start
        rate = done / dt if dt > 0 else float("inf")
        left = (self._steps - done) / rate if rate > 0 else 0.0
        pct = 100 * done / self._steps if self._steps else 100.0
        print(
            f"step {sim.step_count}: {done} of {self._steps} ({pct:.0f} %), "
            f"{rate:.0f} steps/s, {left:.0f} s left",
            file=self._out(),
            flush=True,
        )

    def finish(self, sim: Any) -> None:
        done = sim.step_count - self._first
        if self._bar is not None:
            self._bar.update(done - self._bar.n)
            self._bar.close()
            self._bar = None
            return
        dt = time.perf_counter() - self._start
        print(
            f"{done} steps in {dt:.2f} s (step {sim.step_count})",
            file=self._out(),
            flush=True,
        )

    def __repr__(self) -> str:
        return f"ProgressReporter(every={self._every})"


class TemperatureRamp:
    """A reporter that sets ``sim.T`` from ``start`` to ``end`` linearly in the step count,
    every ``every`` steps, over the run call's steps (or ``steps`` from the call's first
    step; past them ``T`` stays ``end``). ``setup`` sets ``T = start``.

    A run directory records one temperature: a :class:`RunReporter` refuses a run whose
    ``T`` changes (its ``config.toml`` would not describe it)."""

    def __init__(self, start: float, end: float, *, every: int = 100, steps: int | None = None):
        if not isinstance(every, int) or every < 1:
            raise ValueError(f"every = {every!r}: expected an integer ≥ 1")
        if steps is not None and (not isinstance(steps, int) or steps < 1):
            raise ValueError(f"steps = {steps!r}: expected an integer ≥ 1")
        self.start, self.end, self.every, self._steps = float(start), float(end), every, steps

    def temperature(self, step: int) -> float:
        """The ramp's T at ``step`` (after ``setup``)."""
        f = min(1.0, max(0.0, (step - self._first) / self._n)) if self._n else 1.0
        return self.start + (self.end - self.start) * f

    def setup(self, sim: Any, steps: int) -> None:
        self._first = sim.step_count
        self._n = self._steps if self._steps is not None else steps
        sim.T = self.start

    def report(self, sim: Any) -> None:
        sim.T = self.temperature(sim.step_count)

    def __repr__(self) -> str:
        return f"TemperatureRamp({self.start}, {self.end}, every={self.every})"
