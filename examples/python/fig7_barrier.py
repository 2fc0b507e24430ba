"""Fig. 7 of the paper from Python: the barrier V(φ) of the rotating confostack.

Runs the clamped tube at the preset that carries the paper's barrier (`wobble-barrier`:
μs = 7·10⁴, μc = 1600, from an arc) as an ensemble of replicas in SIMD lanes, with
reporters writing the run directory `polytube run --replicas` writes and showing
progress; analyses it as `polytube analyze` does, with its figures (`barrier.png`, V(φ)
over φ mod 2π/P, among them), and prints the barrier ΔE with its standard error.

    python examples/python/fig7_barrier.py [OUT_DIR] [--sections N] [--steps S] [--replicas R]

The defaults are N = 20, 2·10⁵ steps and 4 replicas; the standard error printed says
how far such a run pins ΔE down (REPRODUCTION.md's ΔE = 11.2 at N = 20, T = 3 comes from
longer runs). OUT_DIR (default: a new temporary folder) receives `run/` (its replicas
and `run/analysis/`).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import polytube


def main(argv: list[str] | None = None) -> polytube.Analysis:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", type=Path, default=None)
    ap.add_argument("--sections", type=int, default=20, help="N (default 20)")
    ap.add_argument("--steps", type=int, default=200_000, help="steps per replica")
    ap.add_argument("--replicas", type=int, default=4)
    args = ap.parse_args(argv)
    out = args.out or Path(tempfile.mkdtemp(prefix="polytube-fig7-"))
    out.mkdir(parents=True, exist_ok=True)

    config = polytube.Config(
        preset="wobble-barrier",
        set=[f"model.N={args.sections}", f"dynamics.steps={args.steps}"],
    )
    # Replicas 0…R−1 of the configuration in SIMD lanes: what `polytube run --replicas R`
    # runs, bit for bit; the RunReporter writes its files (out/run/replica-NNN).
    ens = polytube.Ensemble(config.model, args.replicas, **config.dynamics)
    run_dir = out / "run"
    ens.run(
        reporters=[
            polytube.RunReporter(run_dir, config=config),
            polytube.ProgressReporter(),
        ]
    )

    # `polytube analyze run/`: the report, the summary and the CLI's figures.
    a = polytube.analyze(run_dir, figures=True)
    print(a.summary(), end="")
    b = a["barrier"]
    if b.get("delta_e") is not None:
        e, kt = b["delta_e"], b["delta_e_kt"]
        print(
            f"Fig. 7: ΔE = {e['value']:.3g} ± {e['se'] or float('nan'):.2g} kB·T0 "
            f"({kt['value']:.3g} kT) over {b['samples']} samples; "
            f"V(φ) drawn in {run_dir / 'analysis' / 'barrier.png'}"
        )
    return a


if __name__ == "__main__":
    main()
