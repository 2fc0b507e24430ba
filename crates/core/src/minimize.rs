//! Energy minimisation at T = 0 with FIRE (Bitzek et al., PRL 97, 170201 (2006)).
//!
//! FIRE is damped molecular dynamics whose velocity is steered towards the force and whose
//! time step grows while the power P = F·v stays positive; on P ≤ 0 it stops, halves the
//! step and starts again. It needs only forces, copes with the stiff stretching modes of
//! this lattice (μs ≈ 10⁴–10⁵ against bending ≈ 10³), and its convergence test is the
//! largest force component over the free vertices, the criterion the issue asks for.

use crate::bend::{bend_geometry, BendGeom};
use crate::energy::{EnergyTerms, ForceField, Scratch};
use crate::lattice::BendEdge;
use crate::params::ParamError;
use crate::reference::scatter;
use crate::vec3::{cross, dot, norm2, sub, V3};
use serde::{Deserialize, Serialize};

/// Settings of the minimiser.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MinimizeOptions {
    /// Converged when every force component on a free vertex is below this (kB·T0/d).
    pub ftol: f64,
    /// Give up after this many iterations.
    pub max_steps: usize,
    /// Initial time step (τ, with unit masses).
    pub dt: f64,
    /// Largest time step.
    pub dt_max: f64,
}

impl Default for MinimizeOptions {
    fn default() -> Self {
        MinimizeOptions {
            ftol: 1e-6,
            max_steps: 2_000_000,
            dt: 1e-3,
            dt_max: 5e-3,
        }
    }
}

/// What a minimisation reached.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MinimizeReport {
    /// The energy at the end, by term.
    pub energy: EnergyTerms,
    /// Largest force component on a free vertex at the end.
    pub max_force: f64,
    /// Iterations taken.
    pub steps: usize,
    /// Whether `max_force < ftol`.
    pub converged: bool,
}

fn max_component(f: &[V3]) -> f64 {
    f.iter().flat_map(|v| v.iter()).fold(
        0.0f64,
        |m, c| if c.is_nan() { f64::NAN } else { m.max(c.abs()) },
    )
}

/// Minimises the energy from `x` in place, holding the first `fixed` vertices still.
pub fn minimize(
    ff: &ForceField,
    x: &mut [V3],
    fixed: usize,
    opts: &MinimizeOptions,
) -> MinimizeReport {
    minimize_observed(ff, x, fixed, opts, &mut |_, _| {})
}

/// Iterations between two calls of the observer of [`minimize_observed`].
pub const OBSERVE_EVERY: usize = 1024;

/// [`minimize`], calling `observe(iterations, largest force)` every [`OBSERVE_EVERY`]
/// iterations (for a progress display); the iterations and their result are the same.
pub fn minimize_observed(
    ff: &ForceField,
    x: &mut [V3],
    fixed: usize,
    opts: &MinimizeOptions,
    observe: &mut dyn FnMut(usize, f64),
) -> MinimizeReport {
    fire(ff, x, fixed, opts, observe, &mut |_, _| {})
}

/// [`minimize`] of the energy plus a restraint: `restraint(x, f)` adds the restraint's
/// forces to the lattice's forces `f` at `x` (a hinge held near a sine, say). The report's
/// energy is the lattice's alone; convergence is on the total force.
pub fn minimize_restrained(
    ff: &ForceField,
    x: &mut [V3],
    fixed: usize,
    opts: &MinimizeOptions,
    restraint: &mut dyn FnMut(&[V3], &mut [V3]),
) -> MinimizeReport {
    fire(ff, x, fixed, opts, &mut |_, _| {}, restraint)
}

/// A harmonic restraint ½ k (s_h − target)² on the sine s_h of one hinge h (the mean over
/// the meshes, as [`ForceField::hinge_sines`]), for [`minimize_restrained`]: it holds a
/// hinge on a path while the rest of the lattice relaxes. Its gradient is the hinge law's,
/// the dihedral geometry of docs/model.md through the same code as the forces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HingeRestraint {
    hinge: usize,
    k: f64,
    target: f64,
}

impl HingeRestraint {
    /// The restraint of hinge `hinge` (an index of [`crate::Lattice::hinge_ring`]) of
    /// `lattice` towards the sine `target`, stiffness `k` (kB·T0); an error names what is
    /// out of range.
    pub fn new(
        lattice: &crate::Lattice,
        hinge: usize,
        k: f64,
        target: f64,
    ) -> Result<HingeRestraint, ParamError> {
        let count = lattice.hinge_count();
        if hinge >= count {
            return Err(ParamError {
                key: "hinge".into(),
                value: hinge.to_string(),
                expected: format!("a hinge index below the lattice's {count}"),
            });
        }
        for (key, x, ok) in [
            ("k", k, k.is_finite() && k >= 0.0),
            ("target", target, (-1.0..=1.0).contains(&target)),
        ] {
            if !ok {
                return Err(ParamError {
                    key: key.into(),
                    value: x.to_string(),
                    expected: if key == "k" {
                        "a finite number ≥ 0".into()
                    } else {
                        "a sine, from −1 to 1".into()
                    },
                });
            }
        }
        Ok(HingeRestraint { hinge, k, target })
    }

    /// Adds the restraint's forces at `x` to `forces`; returns its energy and the hinge's
    /// sine.
    pub fn apply(&self, ff: &ForceField, x: &[V3], forces: &mut [V3]) -> (f64, f64) {
        let meshes = &ff.lattice().meshes;
        let w = 1.0 / meshes.len() as f64;
        let geom: Vec<(BendEdge, BendGeom)> = meshes
            .iter()
            .map(|mesh| {
                let e = mesh.b2[self.hinge];
                let normal = |t: u32| {
                    let tri = mesh.triangles[t as usize];
                    let a = x[tri[0] as usize];
                    cross(sub(x[tri[1] as usize], a), sub(x[tri[2] as usize], a))
                };
                let (na, nb) = (normal(e.ta), normal(e.tb));
                // The edge's two triangles as a mesh of two.
                let local = BendEdge { ta: 0, tb: 1, ..e };
                let g = bend_geometry(x, &[na, nb], &[1.0 / norm2(na), 1.0 / norm2(nb)], &local);
                (local, g)
            })
            .collect();
        let s = geom.iter().map(|(_, g)| g.s).sum::<f64>() * w;
        let d = s - self.target;
        for (e, g) in &geom {
            scatter(forces, e, g, self.k * d * w);
        }
        (0.5 * self.k * d * d, s)
    }
}

/// The FIRE loop of [`minimize_observed`] and [`minimize_restrained`].
fn fire(
    ff: &ForceField,
    x: &mut [V3],
    fixed: usize,
    opts: &MinimizeOptions,
    observe: &mut dyn FnMut(usize, f64),
    restraint: &mut dyn FnMut(&[V3], &mut [V3]),
) -> MinimizeReport {
    const N_MIN: usize = 5;
    const F_INC: f64 = 1.1;
    const F_DEC: f64 = 0.5;
    const ALPHA0: f64 = 0.1;
    const F_ALPHA: f64 = 0.99;
    let nv = x.len();
    let mut f = vec![[0.0; 3]; nv];
    let mut v = vec![[0.0; 3]; nv];
    let mut scratch = Scratch::default();
    let mut energy = ff.compute(x, &mut f, &mut scratch);
    restraint(x, &mut f);
    let mut dt = opts.dt;
    let mut alpha = ALPHA0;
    let mut since_negative = 0usize;
    let mut steps = 0;
    let mut fmax = max_component(&f[fixed..]);
    // A NaN force ends the loop: it is neither finite nor below the tolerance.
    while steps < opts.max_steps && fmax.is_finite() && fmax >= opts.ftol {
        // Semi-implicit Euler MD step, then the FIRE mixing of v towards F.
        for i in fixed..nv {
            for c in 0..3 {
                v[i][c] += dt * f[i][c];
                x[i][c] += dt * v[i][c];
            }
        }
        energy = ff.compute(x, &mut f, &mut scratch);
        restraint(x, &mut f);
        fmax = max_component(&f[fixed..]);
        let (mut power, mut vv, mut ff2) = (0.0, 0.0, 0.0);
        for i in fixed..nv {
            power += dot(f[i], v[i]);
            vv += norm2(v[i]);
            ff2 += norm2(f[i]);
        }
        if power > 0.0 {
            let k = if ff2 > 0.0 {
                alpha * (vv / ff2).sqrt()
            } else {
                0.0
            };
            for i in fixed..nv {
                for c in 0..3 {
                    v[i][c] = (1.0 - alpha) * v[i][c] + k * f[i][c];
                }
            }
            since_negative += 1;
            if since_negative > N_MIN {
                dt = (dt * F_INC).min(opts.dt_max);
                alpha *= F_ALPHA;
            }
        } else {
            // Uphill: stop, step back half of the last move, shrink the step.
            for i in fixed..nv {
                for c in 0..3 {
                    x[i][c] -= 0.5 * dt * v[i][c];
                }
                v[i] = [0.0; 3];
            }
            energy = ff.compute(x, &mut f, &mut scratch);
            restraint(x, &mut f);
            fmax = max_component(&f[fixed..]);
            dt *= F_DEC;
            alpha = ALPHA0;
            since_negative = 0;
        }
        steps += 1;
        if steps.is_multiple_of(OBSERVE_EVERY) {
            observe(steps, fmax);
        }
    }
    MinimizeReport {
        energy,
        max_force: fmax,
        steps,
        converged: fmax < opts.ftol,
    }
}
