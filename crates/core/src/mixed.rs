//! Mixed precision (`dynamics.precision = "mixed"`): the force kernel in single precision,
//! everything else in double.
//!
//! Each step the positions are rounded to `f32` relative to a fixed origin, the centroid
//! of the reference cylinder (so that the rounding error is set by the tube's half-length,
//! not by how far it sits from the coordinate origin; the energy is translation
//! invariant), the kernel (`kernel.rs`, the same source as in double precision) runs
//! on `f32` lanes, and the forces, the hinge sines and the energies come back as `f64`.
//! The energies are summed in `f64` inside the kernel ([`crate::lanes::Real::Wide`]);
//! positions, velocities, the noise, the integrator and the bias stay in double precision
//! and draw the same noise streams as a double-precision run. Sixteen `f32` lanes fill an
//! AVX-512 register where eight `f64` do, so an ensemble runs its replicas sixteen to a
//! group ([`crate::ensemble::lanes_for`]).
//!
//! What it costs in accuracy: a force carries a relative error of a few single-precision
//! units (≈ 10⁻⁷) and, through the rounded positions, an absolute one of about μ·ε₃₂·L
//! for a spring of rigidity μ in a tube of half-length L. The force is then not exactly
//! the gradient of an energy, so at γ = 0, T = 0 the energy drifts by Σ Δt v·δF over the
//! steps; REPRODUCTION.md's mixed-precision section measures that drift and compares
//! mixed and double runs' observables. Not for what needs exact gradients: ground
//! states, minimisation and force checks run in double precision always (they do not use
//! this module).
//!
//! A mixed-precision run is as reproducible as a double one: lane `r` of an ensemble
//! performs the same IEEE operations as one [`crate::Simulation`] in mixed precision, so
//! it gives the same bits whatever the grouping, the threads or the instruction set.

use crate::energy::{ForceField, Term};
use crate::kernel::Work;
use crate::lanes::{Narrowing, Real, Slab};

/// The single-precision copies the mixed kernel works on, reused from step to step.
#[derive(Debug, Clone)]
pub(crate) struct Mixed<W: Narrowing> {
    /// The rounded positions and the single-precision forces, in one allocation.
    xf: Slab<[W::Narrow; 3], 2>,
    hinge_s: Vec<W::Narrow>,
    work: Work<W::Narrow>,
}

impl<W: Narrowing> Default for Mixed<W> {
    fn default() -> Self {
        Mixed {
            xf: Slab::default(),
            hinge_s: Vec::new(),
            work: Work::default(),
        }
    }
}

impl<W: Narrowing> Mixed<W> {
    /// Energies by term, forces into `f` and hinge sines into `hinge_s` at `x`, the kernel
    /// in single precision.
    #[inline(always)]
    pub(crate) fn compute(
        &mut self,
        ff: &ForceField,
        x: &[[W; 3]],
        f: &mut [[W; 3]],
        hinge_s: &mut Vec<W>,
    ) -> [W; Term::COUNT] {
        let o = ff.centroid();
        if self.xf.lens() != [x.len(); 2] {
            self.xf = Slab::new([x.len(); 2]);
        }
        let [nx, nf] = self.xf.split();
        for (out, p) in nx.iter_mut().zip(x) {
            *out = [
                p[0].narrow_from(o[0]),
                p[1].narrow_from(o[1]),
                p[2].narrow_from(o[2]),
            ];
        }
        let e = ff.compute_lanes(nx, nf, &mut self.work, &mut self.hinge_s);
        for (out, q) in f.iter_mut().zip(nf.iter()) {
            *out = [q[0].widen(), q[1].widen(), q[2].widen()];
        }
        hinge_s.resize(self.hinge_s.len(), W::splat(0.0));
        for (out, s) in hinge_s.iter_mut().zip(&self.hinge_s) {
            *out = s.widen();
        }
        e
    }
}
