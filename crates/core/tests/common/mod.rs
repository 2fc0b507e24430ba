//! Shared test helpers: perturbed and folded configurations, the numerical check of
//! forces.
#![allow(dead_code)]

use polytube_core::energy::ForceField;
use polytube_core::lattice::Lattice;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The reference positions with every coordinate displaced by a Gaussian of width `sigma`.
pub fn perturbed(lat: &Lattice, sigma: f64, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    lat.reference
        .iter()
        .map(|r| {
            let mut q = *r;
            for c in q.iter_mut() {
                let g: f64 = rng.sample(StandardNormal);
                *c += sigma * g;
            }
            q
        })
        .collect()
}

/// A partly folded tube: on every other dimer, the hinge-ring vertices of a cluster of
/// columns are pulled towards the axis by `depth` (a partial confoplex), then noise.
pub fn partly_folded(lat: &Lattice, depth: f64, sigma: f64, seed: u64) -> Vec<[f64; 3]> {
    let mut x = perturbed(lat, sigma, seed);
    let p = lat.p;
    for n in (0..lat.n).step_by(2) {
        let k = 2 * n + 1;
        for j in 0..p.div_ceil(2) {
            let i = lat.vertex(k, j + n);
            let r = x[i];
            let rho = (r[0] * r[0] + r[1] * r[1]).sqrt();
            let f = (rho - depth) / rho;
            x[i] = [r[0] * f, r[1] * f, r[2]];
        }
    }
    x
}

/// max |F_numeric − F_analytic| over every coordinate of `x`, F_numeric = −∂E/∂x by
/// central differences of `energy` with Richardson extrapolation, (4 D(h/2) − D(h))/3
/// (error O(h⁴)), h = 10⁻⁴.
pub fn worst_force_error(
    x: &[[f64; 3]],
    f: &[[f64; 3]],
    energy: impl Fn(&[[f64; 3]]) -> f64,
) -> f64 {
    let mut worst = 0.0f64;
    let mut y = x.to_vec();
    let d = |y: &mut Vec<[f64; 3]>, i: usize, c: usize, h: f64| {
        let x0 = y[i][c];
        y[i][c] = x0 + h;
        let ep = energy(y);
        y[i][c] = x0 - h;
        let em = energy(y);
        y[i][c] = x0;
        (ep - em) / (2.0 * h)
    };
    let h = 1e-4;
    for i in 0..x.len() {
        for c in 0..3 {
            let num = (4.0 * d(&mut y, i, c, h / 2.0) - d(&mut y, i, c, h)) / 3.0;
            worst = worst.max((-num - f[i][c]).abs());
        }
    }
    worst
}

/// max |F_numeric − F_analytic| / max |F_analytic| of `ff`'s total energy at `x`
/// ([`worst_force_error`]), and max |F_analytic|.
pub fn relative_force_error(ff: &ForceField, x: &[[f64; 3]]) -> (f64, f64) {
    let (_, f) = ff.energy_forces(x);
    let fmax = f
        .iter()
        .flat_map(|v| v.iter())
        .fold(0.0f64, |m, c| m.max(c.abs()));
    let worst = worst_force_error(x, &f, |y| ff.energy(y).total);
    (worst / fmax.max(1e-300), fmax)
}
