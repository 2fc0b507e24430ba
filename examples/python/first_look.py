"""A first look at the wobbling tube from Python.

Builds the clamped wobbling tube (the `wobble` preset, shortened to N = 8 sections), runs
it for 10⁵ steps (a few seconds), analyses the run as `polytube analyze` does, and draws
four figures with matplotlib: the end's azimuth φ(t), the barrier V(φ), the kymograph of
the hinge sines and a snapshot of the last frame coloured by the hinge sine.

    python examples/python/first_look.py [OUT_DIR]

OUT_DIR (default: a new temporary folder) receives the run directory `run/` and the PNG
files. Needs numpy and matplotlib besides polytube.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

import polytube


def main(argv: list[str]) -> Path:
    out = Path(argv[1]) if len(argv) > 1 else Path(tempfile.mkdtemp(prefix="polytube-"))
    out.mkdir(parents=True, exist_ok=True)

    # The run: the wobble preset (T = 3, μc = 50, two rings clamped) with N = 8.
    config = polytube.Config(
        preset="wobble",
        set=[
            "model.N=8",
            "dynamics.steps=100000",
            # Start in the curved state (from a cylinder the tube first takes some 50 τ
            # to buckle into it).
            'dynamics.initial="arc"',
            "output.trajectory_every=200",
            "output.timeseries_every=20",
        ],
    )
    model = config.model
    print(f"{model}: {model.n_vertices} vertices, {config.dynamics['steps']} steps")
    run = polytube.run(config, out=out / "run", force=True)
    s = run.summary
    print(f"ran {s['steps']} steps in {s['wall_seconds']:.1f} s → {run.path}")

    # The analysis: a dict with the content of analysis.json, and the figures' data; the
    # first 20 000 steps are left out as equilibration.
    a = polytube.analyze(run.path, skip=20000)
    d_phi = (a["diffusion"] or {}).get("d_phi")
    barrier = a["barrier"] or {}
    if d_phi:
        print(f"D_phi = {d_phi['value']:.3g} ± {d_phi['se'] or float('nan'):.2g} rad²/τ")
    if barrier.get("delta_e_kt"):
        print(f"barrier ΔE = {barrier['delta_e_kt']['value']:.3g} kB·T")
    for w in a["warnings"]:
        print("warning:", w)

    # φ(t): the end's azimuth, unwrapped (timeseries.csv's own column).
    ts = run.timeseries
    fig, ax = plt.subplots(figsize=(7, 3))
    ax.plot(np.asarray(ts["time"]), np.asarray(ts["phi"]), lw=0.6)
    ax.set_xlabel("t (τ)")
    ax.set_ylabel("φ (rad)")
    ax.set_title("azimuth of the free end")
    fig.tight_layout()
    fig.savefig(out / "phi_t.png", dpi=120)
    plt.close(fig)

    # V(φ) over one period 2π/P: the analysis's estimate, else −ln of the histogram.
    period = 2 * np.pi / model.P
    fig, ax = plt.subplots(figsize=(5, 3))
    if barrier.get("v_kt"):
        ax.plot(barrier["bin_centres"], barrier["v_kt"], "o-", ms=3)
    else:
        h = a.histogram.astype(float)
        centres = (np.arange(len(h)) + 0.5) * period / len(h)
        with np.errstate(divide="ignore"):
            v = -np.log(h / h.max())
        ax.plot(centres, v, "o-", ms=3)
    ax.set_xlim(0, period)
    ax.set_xlabel("φ mod 2π/P (rad)")
    ax.set_ylabel("V(φ) (kB·T)")
    ax.set_title("barrier of the end's azimuth")
    fig.tight_layout()
    fig.savefig(out / "barrier.png", dpi=120)
    plt.close(fig)

    # The kymograph: hinge (n, j) against time; s2 < 0 is the curved state, blue in the
    # blue-white-red map that `polytube analyze` and `render` use too (RdBu reversed).
    if a.kymograph is not None:
        k = a.kymograph.reshape(model.N * model.P, -1)
        t0, t1 = a.kymograph_t[0], a.kymograph_t[-1]
        fig, ax = plt.subplots(figsize=(7, 3.5))
        im = ax.imshow(
            k,
            aspect="auto",
            origin="lower",
            extent=(t0, t1, -0.5, k.shape[0] - 0.5),
            cmap="RdBu_r",
            vmin=-0.7,
            vmax=0.7,
            interpolation="nearest",
        )
        ax.set_xlabel("t (τ)")
        ax.set_ylabel("hinge n·P + j")
        fig.colorbar(im, ax=ax, label="hinge sine s2")
        ax.set_title("kymograph of the hinge sines")
        fig.tight_layout()
        fig.savefig(out / "kymograph.png", dpi=120)
        plt.close(fig)

    # A snapshot of the last frame, coloured by the hinge sine of each vertex.
    *_, (step, time, x, s2) = run.frames(s2=True)
    fig = plt.figure(figsize=(4, 6))
    ax = fig.add_subplot(projection="3d")
    sc = ax.scatter(x[:, 0], x[:, 1], x[:, 2], c=s2, cmap="RdBu_r", vmin=-0.7, vmax=0.7, s=12)
    ax.set_box_aspect((np.ptp(x[:, 0]), np.ptp(x[:, 1]), np.ptp(x[:, 2])))
    ax.set_title(f"step {step}, t = {time:g} τ")
    fig.colorbar(sc, ax=ax, shrink=0.6, label="s2")
    fig.savefig(out / "snapshot.png", dpi=120)
    plt.close(fig)

    print(f"figures in {out}")
    return out


if __name__ == "__main__":
    main(sys.argv)
