"""Steps per second driven from Python against `polytube bench`, and the cost of a call.

    python python/bench.py [--steps 20000] [--bin target/release/polytube]

Measures, at the CLI benchmark's point (default model, N = 20, two rings clamped, T = 3,
bbk), for both splits: `Simulation.run(n)` (one call), `Simulation.step(1)` in a Python
loop, an 8-replica `Ensemble`, and `Model.energy(x)` / `Model.forces(x)` per call; then
runs `polytube bench --quick --json` (if the binary is found) for the same points.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import polytube


def best_of(f, repeat: int = 3) -> float:
    """The shortest of `repeat` timings of f(), in seconds."""
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t)
    return best


def sim_for(diagonals: str) -> polytube.Simulation:
    return polytube.Simulation(polytube.Model(N=20, diagonals=diagonals), clamp_rings=2)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20_000)
    default_bin = os.environ.get(
        "POLYTUBE_BIN", str(Path(__file__).resolve().parents[1] / "target/release/polytube")
    )
    ap.add_argument("--bin", default=default_bin)
    args = ap.parse_args()
    n = args.steps
    rows = []
    for d in ["zigzag", "crossed"]:
        sim = sim_for(d)
        sim.run(n // 10 + 1)  # warm-up, as the CLI does
        t = best_of(lambda sim=sim: sim.run(n))
        rows.append((f"Simulation.run({n}), {d}", n / t))
        k = max(n // 10, 100)
        t = best_of(lambda sim=sim, k=k: [sim.step() for _ in range(k)])
        rows.append((f"Simulation.step() x {k} in Python, {d}", k / t))
        ens = polytube.Ensemble(sim.model, 8, clamp_rings=2)
        ens.run(n // 10 + 1)
        t = best_of(lambda ens=ens: ens.run(n // 4), repeat=2)
        rows.append((f"Ensemble(8, simd={ens.simd}).run, {d}", 8 * (n // 4) / t))
    for name, sps in rows:
        print(f"{name:<48} {sps:>10.0f} steps/s  {1e6 / sps:>8.2f} µs/step")

    model = polytube.Model()
    x = sim_for("crossed").positions
    calls = 2000
    for what, f in [
        ("Model.energy(x)", model.energy),
        ("Model.forces(x)", model.forces),
        ("Model.hinge_sines(x)", model.hinge_sines),
    ]:
        t = best_of(lambda f=f: [f(x) for _ in range(calls)])
        print(f"{what + ', N = 20, crossed':<48} {1e6 * t / calls:>10.1f} µs/call")
    tiny = polytube.Model(P=5, N=1)
    y = tiny.reference_positions()
    t = best_of(lambda: [tiny.energy(y) for _ in range(calls)])
    print(f"{'Model.energy(x), P = 5, N = 1 (overhead)':<48} {1e6 * t / calls:>10.1f} µs/call")
    sim = sim_for("crossed")
    t = best_of(lambda: [sim.positions for _ in range(calls)])
    print(f"{'Simulation.positions (copy), N = 20':<48} {1e6 * t / calls:>10.2f} µs/call")

    if not Path(args.bin).exists():
        print(f"(no CLI binary at {args.bin}: build it with `cargo build --release`)")
        return 0
    out = subprocess.run(
        [args.bin, "bench", "--quick", "--json", "--steps", str(n)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    data = json.loads(out)
    points = data["points"] if isinstance(data, dict) and "points" in data else data
    print("polytube bench --quick:")
    for p in points:
        print(f"  {p['case']:<46} {p['steps_per_second']:>10.0f} steps/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
