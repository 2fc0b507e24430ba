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
    let nv = x.len();
    let mut y = x.to_vec();
    let mut fp = vec![[0.0; 3]; nv];
    let mut fm = vec![[0.0; 3]; nv];
    let mut z = vec![[0.0; 3]; nv];
    let mut scratch = Scratch::default();
    let mut acc = 0.0;
    for _ in 0..probes {
        for zi in z[free_start..].iter_mut() {
            for c in zi.iter_mut() {
                *c = if rng.gen::<bool>() { 1.0 } else { -1.0 };
            }
        }
        for i in free_start..nv {
            for c in 0..3 {
                y[i][c] = x[i][c] + eps * z[i][c];
            }
        }
        ff.compute(&y, &mut fp, &mut scratch);
        for i in free_start..nv {
            for c in 0..3 {
                y[i][c] = x[i][c] - eps * z[i][c];
            }
        }
        ff.compute(&y, &mut fm, &mut scratch);
        // zᵀ H z = −zᵀ (F(x+εz) − F(x−εz)) / 2ε.
        let mut q = 0.0;
        for i in free_start..nv {
            for c in 0..3 {
                q -= z[i][c] * (fp[i][c] - fm[i][c]);
            }
        }
        acc += q / (2.0 * eps);
    }
    acc / probes as f64
}
