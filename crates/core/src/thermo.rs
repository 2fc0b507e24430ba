//! Temperature estimators: kinetic (in [`crate::Simulation`]) and configurational.
//!
//! The configurational temperature kB T_conf = ⟨|∇E|²⟩ / ⟨∇²E⟩ (Rugh 1997; Butler et al.
//! 1998) holds in any canonical ensemble and tests that an integrator samples positions
//! correctly, independently of velocities. ∇²E (the trace of the Hessian) of the bending
//! terms has no compact closed form, so it is estimated without bias by Hutchinson's
//! method: tr H = E[zᵀ H z] for random z with independent ±1 entries, with
//! H z = (∇E(x + εz) − ∇E(x − εz)) / 2ε + O(ε²).

use crate::energy::{ForceField, Scratch};
use crate::vec3::{norm2, V3};
use rand::Rng;

/// |∇E|² over the free vertices (from `forces` = −∇E).
pub fn grad2(forces: &[V3], free_start: usize) -> f64 {
    forces[free_start..].iter().map(|f| norm2(*f)).sum()
}

/// The Hessian of the energy applied to `z` over the free coordinates,
/// H z = −(F(x + εz) − F(x − εz)) / 2ε + O(ε²) (zero on the first `free_start` vertices).
pub fn hessian_vector(ff: &ForceField, x: &[V3], z: &[V3], free_start: usize, eps: f64) -> Vec<V3> {
    let nv = x.len();
    let shifted = |sign: f64| -> Vec<V3> {
        x.iter()
            .zip(z)
            .enumerate()
            .map(|(i, (a, b))| {
                if i < free_start {
                    *a
                } else {
                    [
                        a[0] + sign * eps * b[0],
                        a[1] + sign * eps * b[1],
                        a[2] + sign * eps * b[2],
                    ]
                }
            })
            .collect()
    };
    let mut scratch = Scratch::default();
    let (mut fp, mut fm) = (vec![[0.0; 3]; nv], vec![[0.0; 3]; nv]);
    ff.compute(&shifted(1.0), &mut fp, &mut scratch);
    ff.compute(&shifted(-1.0), &mut fm, &mut scratch);
    let mut hz = vec![[0.0; 3]; nv];
    for i in free_start..nv {
        for c in 0..3 {
            hz[i][c] = -(fp[i][c] - fm[i][c]) / (2.0 * eps);
        }
    }
    hz
}

/// An unbiased estimate of ∇²E over the free coordinates at `x`, from `probes` Rademacher
/// vectors and central differences of step `eps`.
pub fn laplacian_hutchinson<R: Rng>(
    ff: &ForceField,
    x: &[V3],
    free_start: usize,
    probes: usize,
    eps: f64,
    rng: &mut R,
) -> f64 {
    let mut z = vec![[0.0; 3]; x.len()];
    let mut acc = 0.0;
    for _ in 0..probes {
        for zi in z[free_start..].iter_mut() {
            for c in zi.iter_mut() {
                *c = if rng.gen::<bool>() { 1.0 } else { -1.0 };
            }
        }
        let hz = hessian_vector(ff, x, &z, free_start, eps);
        acc += z
            .iter()
            .zip(&hz)
            .map(|(a, b)| a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
            .sum::<f64>();
    }
    acc / probes as f64
}
