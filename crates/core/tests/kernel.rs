//! The fast kernel behind `ForceField::compute` agrees with the straightforward reference
//! implementation (`polytube_core::reference`): every term's energy to 1e-12 relative to
//! the total, and the forces to 1e-10 relative to the largest force, on perturbed and
//! folded configurations of every split, with every term on and with each term alone.

mod common;

use common::{partly_folded, perturbed};
use polytube_core::energy::{EnergyTerms, ForceField, Scratch, Term};
use polytube_core::{reference, Diagonals, ModelParams};

fn check(ff: &ForceField, x: &[[f64; 3]], what: &str) {
    let (er, fr) = reference::energy_forces(ff, x);
    let mut f = vec![[0.0; 3]; x.len()];
    let mut scratch = Scratch::default();
    // Twice through the same scratch: reused buffers must not change the result.
    ff.compute(x, &mut f, &mut scratch);
    let e = ff.compute(x, &mut f, &mut scratch);
    let scale = er.total.abs().max(1e-300);
    for (k, (a, b)) in EnergyTerms::KEYS
        .iter()
        .zip(e.values().iter().zip(er.values()))
    {
        assert!(
            (a - b).abs() <= 1e-12 * scale,
            "{what}: {k} = {a:e}, reference {b:e}"
        );
    }
    let fmax = fr
        .iter()
        .flat_map(|v| v.iter())
        .fold(0.0f64, |m, c| m.max(c.abs()));
    // A term without edges here (B1 bending or cooperativity of a single dimer) has no
    // force at all: then the kernel's must be exactly zero too.
    for (i, (a, b)) in f.iter().zip(&fr).enumerate() {
        for c in 0..3 {
            assert!(
                (a[c] - b[c]).abs() <= 1e-10 * fmax || (fmax == 0.0 && a[c] == 0.0),
                "{what}: force {i}.{c} = {:e}, reference {:e}",
                a[c],
                b[c]
            );
        }
    }
    let hs = ff.hinge_sines(x);
    let meshes = scratch.hinge_s.len() / hs.len();
    for (i, s) in hs.iter().enumerate() {
        let mean = (0..meshes)
            .map(|m| scratch.hinge_s[m * hs.len() + i])
            .sum::<f64>()
            / meshes as f64;
        assert!(
            (mean - s).abs() < 1e-13,
            "{what}: hinge {i} sine {mean} vs {s}"
        );
    }
}

#[test]
fn fast_kernel_matches_the_reference_implementation() {
    for d in [Diagonals::Crossed, Diagonals::Zigzag, Diagonals::Uniform] {
        for (p, n) in [(13, 4), (5, 2), (13, 1)] {
            let mp = ModelParams {
                p,
                n,
                diagonals: d,
                mu_b1: 300.0,
                mu_l: 40.0,
                ..ModelParams::default()
            };
            let base = ForceField::new(&mp).unwrap();
            let configs = [
                perturbed(base.lattice(), 0.05, 21),
                partly_folded(base.lattice(), 0.25, 0.03, 22),
            ];
            for (ci, x) in configs.iter().enumerate() {
                check(&base, x, &format!("{d:?} P={p} N={n} config {ci}"));
                for t in Term::ALL {
                    let ff = base.clone().with_terms(&[t]);
                    check(&ff, x, &format!("{d:?} P={p} N={n} config {ci} {t:?}"));
                }
            }
        }
    }
}

#[test]
fn default_parameters_skip_zero_terms_like_the_reference() {
    // The default μb1 = 0: the kernel skips B1 bending, and so does the reference.
    let ff = ForceField::new(&ModelParams {
        n: 5,
        ..ModelParams::default()
    })
    .unwrap();
    let x = partly_folded(ff.lattice(), 0.25, 0.03, 3);
    check(&ff, &x, "defaults");
}
