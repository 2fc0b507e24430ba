//! The S-start lattice (docs/model.md, *The S-start lattice and its seam*): its counts,
//! indices, rest lengths, rims and hinge tables; the reference is stress-free with every
//! B3 sine sin(2π/P); energies and forces are exact (central differences, and the fast
//! kernel against the reference implementation) for S = 1, 2, 3 and every split; the
//! dynamics, the ground-state search and the umbrella bias run on it.

mod common;

use common::{partly_folded, perturbed, relative_force_error, worst_force_error};
use polytube_core::bias::{end_point, BiasParams, Umbrella};
use polytube_core::energy::{EnergyTerms, ForceField, Scratch, Term};
use polytube_core::ground_state::{search, SearchOptions};
use polytube_core::lattice::{EdgeKind, Lattice};
use polytube_core::{
    reference, Diagonals, DynamicsParams, IntegratorKind, ModelParams, Simulation,
};

const SPLITS: [Diagonals; 3] = [Diagonals::Crossed, Diagonals::Zigzag, Diagonals::Uniform];

fn params(p: usize, n: usize, start: usize, d: Diagonals) -> ModelParams {
    // Every rigidity non-zero, so that each term is exercised (the default μb1 and μl
    // are 0).
    ModelParams {
        p,
        n,
        start,
        diagonals: d,
        mu_b1: 300.0,
        mu_l: 40.0,
        ..ModelParams::default()
    }
}

fn length(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2) + (b[2] - a[2]).powi(2)).sqrt()
}

#[test]
fn counts_follow_the_spec() {
    for (p, n) in [(13, 3), (5, 2), (14, 2)] {
        for s in 0..=(p - 1).min(2 * n) {
            for d in SPLITS {
                let l = Lattice::with_start(p, n, s, d);
                let m = d.meshes();
                let what = format!("P={p} N={n} S={s} {d:?}");
                assert_eq!(l.vertex_count(), (2 * n + 1) * p + s, "{what}");
                assert_eq!(l.reference.len(), l.vertex_count(), "{what}");
                assert_eq!(params(p, n, s, d).vertex_count(), l.vertex_count());
                assert_eq!(l.b1.len(), (n + 1) * p, "{what}");
                assert_eq!(l.b2.len(), n * p, "{what}");
                assert_eq!(l.b3.len(), 2 * n * p + s, "{what}");
                assert_eq!(l.b4.len(), 2 * n * p * m, "{what}");
                assert_eq!(l.rest_lengths().len(), l.edges().count(), "{what}");
                for mesh in &l.meshes {
                    assert_eq!(mesh.triangles.len(), 4 * n * p, "{what}");
                    assert_eq!(mesh.b1.len(), (n - 1) * p, "{what}");
                    assert_eq!(mesh.b2.len(), n * p, "{what}");
                    assert_eq!(mesh.b3.len(), 2 * n * p - s, "{what}");
                    assert_eq!(mesh.b4.len(), 2 * n * p, "{what}");
                }
                // Every vertex is in some triangle.
                let mut used = vec![false; l.vertex_count()];
                for t in l.meshes.iter().flat_map(|m| &m.triangles) {
                    t.iter().for_each(|&v| used[v as usize] = true);
                }
                assert!(used.iter().all(|&u| u), "{what}");
            }
        }
    }
}

#[test]
fn indices_partners_rings_and_columns() {
    let (p, n, s) = (13, 3, 3);
    let l = Lattice::with_start(p, n, s, Diagonals::Crossed);
    let q = s as f64 / p as f64;
    for k in 0..=2 * n {
        assert_eq!(l.ring(k).len(), p);
        for j in 0..p {
            let v = l.vertex(k, j);
            assert_eq!(v, k * p + j, "vertices k ≤ 2N keep k·P + j");
            assert_eq!(l.ring(k)[j] as usize, v);
            assert_eq!(l.column(j)[k] as usize, v);
            let z = l.reference[v][2];
            assert!(
                (z - (k as f64 + j as f64 * q)).abs() < 1e-14,
                "({k}, {j}): z = {z}"
            );
        }
    }
    // Column 0's S extra vertices, after the others, in ring order.
    assert_eq!(l.column(0).len(), 2 * n + 1 + s);
    for k in 2 * n + 1..=2 * n + s {
        let v = l.vertex(k, 0);
        assert_eq!(v, (2 * n + 1) * p + (k - 2 * n - 1));
        assert_eq!(l.reference[v], [l.radius, 0.0, k as f64]);
    }
    assert_eq!(l.right_partner(4, 5), l.vertex(4, 6));
    assert_eq!(l.right_partner(4, p - 1), l.vertex(4 + s, 0));
    assert_eq!(l.end_ring(), l.ring(2 * n));
    // Hinge (n, j) is the B2 edge (2n+1, j)–r(2n+1, j), and hinge ring n its P hinges.
    for nn in 0..n {
        for j in 0..p {
            let h = l.hinge_ring(nn)[j] as usize;
            assert_eq!(h, nn * p + j);
            let e = l.b2[h];
            let want = [l.vertex(2 * nn + 1, j), l.right_partner(2 * nn + 1, j)];
            assert_eq!([e[0] as usize, e[1] as usize], want);
            for mesh in &l.meshes {
                assert_eq!([mesh.b2[h].u, mesh.b2[h].v], e);
            }
        }
    }
    // Clamped vertices: k < clamp_rings in every column, the first in vertex order.
    for c in 0..=2 * n + 1 {
        assert_eq!(l.clamped(c), c * p);
        for j in 0..p {
            for (k, &v) in l.column(j).iter().enumerate() {
                assert_eq!((v as usize) < l.clamped(c), k < c, "({k}, {j}) c = {c}");
            }
        }
    }
}

#[test]
fn rest_lengths_are_the_reference_lengths() {
    for s in 0..=3 {
        for d in SPLITS {
            let (p, n) = (13, 3);
            let l = Lattice::with_start(p, n, s, d);
            let q = s as f64 / p as f64;
            for ((kind, [a, b]), &l0) in l.edges().zip(l.rest_lengths()) {
                let len = length(l.reference[a as usize], l.reference[b as usize]);
                assert!(
                    (len - l0).abs() < 1e-12,
                    "S={s} {d:?} {kind:?}: {len} vs {l0}"
                );
                let want: &[f64] = match kind {
                    EdgeKind::B1 | EdgeKind::B2 => &[(1.0 + q * q).sqrt()],
                    EdgeKind::B3 => &[1.0],
                    EdgeKind::B4 => &[
                        (1.0 + (1.0 + q).powi(2)).sqrt(),
                        (1.0 + (1.0 - q).powi(2)).sqrt(),
                    ],
                };
                assert!(want.contains(&l0), "S={s} {kind:?}: {l0}");
                if s == 0 {
                    // The symmetric lattice's rest lengths are d and √2 d to the bit.
                    let exact = if kind == EdgeKind::B4 {
                        std::f64::consts::SQRT_2
                    } else {
                        1.0
                    };
                    assert_eq!(l0.to_bits(), exact.to_bits());
                }
            }
        }
    }
}

#[test]
fn rims_are_column_0_below_ring_s_and_above_ring_2n() {
    for s in 1..=3 {
        for d in SPLITS {
            let (p, n) = (13, 3);
            let l = Lattice::with_start(p, n, s, d);
            let mut rims: Vec<[u32; 2]> =
                l.b3.iter()
                    .copied()
                    .filter(|e| {
                        l.meshes
                            .iter()
                            .all(|m| !m.b3.iter().any(|b| [b.u, b.v] == *e))
                    })
                    .collect();
            rims.sort();
            let mut want: Vec<[u32; 2]> = (0..s)
                .chain(2 * n..2 * n + s)
                .map(|k| [l.vertex(k, 0) as u32, l.vertex(k + 1, 0) as u32])
                .collect();
            want.sort();
            assert_eq!(rims, want, "S={s} {d:?}");
        }
    }
}

#[test]
fn triangles_point_outward() {
    for s in 0..=3 {
        for d in SPLITS {
            let l = Lattice::with_start(13, 3, s, d);
            let r = &l.reference;
            for mesh in &l.meshes {
                for t in &mesh.triangles {
                    let [a, b, c] = t.map(|i| r[i as usize]);
                    let (u, v) = (
                        [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
                        [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
                    );
                    let nrm = [
                        u[1] * v[2] - u[2] * v[1],
                        u[2] * v[0] - u[0] * v[2],
                        u[0] * v[1] - u[1] * v[0],
                    ];
                    let centre = [(a[0] + b[0] + c[0]) / 3.0, (a[1] + b[1] + c[1]) / 3.0];
                    assert!(
                        nrm[0] * centre[0] + nrm[1] * centre[1] > 0.0,
                        "S={s} {d:?} {t:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn hinge_neighbours_cross_the_last_protofilament_only_for_even_s() {
    let (p, n) = (13, 4);
    for s in 0..=5 {
        let l = Lattice::with_start(p, n, s, Diagonals::Zigzag);
        let nb = &l.hinge_neighbours;
        let mut pairs = 0;
        for nn in 0..n {
            for j in 0..p {
                let h = nb[nn * p + j];
                assert_eq!(h.above, (nn + 1 < n).then(|| ((nn + 1) * p + j) as u32));
                assert_eq!(h.below, (nn > 0).then(|| ((nn - 1) * p + j) as u32));
                let right = if j + 1 < p {
                    Some((nn * p + j + 1) as u32)
                } else if s % 2 == 0 && nn + s / 2 < n {
                    Some(((nn + s / 2) * p) as u32)
                } else {
                    None
                };
                assert_eq!(h.right, right, "S={s} ({nn}, {j})");
                if let Some(r) = h.right {
                    pairs += 1;
                    assert_eq!(nb[r as usize].left, Some((nn * p + j) as u32));
                    // Lateral pairs share a vertex: the right end of the left hinge.
                    let (a, b) = (l.b2[nn * p + j], l.b2[r as usize]);
                    assert_eq!(a[1], b[0], "S={s} ({nn}, {j})");
                }
            }
        }
        let across = if s % 2 == 0 { n - s / 2 } else { 0 };
        assert_eq!(pairs, n * (p - 1) + across, "S={s}");
        let lefts = nb.iter().filter(|h| h.left.is_some()).count();
        assert_eq!(lefts, pairs);
    }
}

#[test]
fn the_reference_is_stress_free_with_b3_sines_sin_2pi_over_p() {
    for (p, n) in [(13, 3), (14, 2)] {
        for s in 1..=3 {
            for d in SPLITS {
                let ff = ForceField::new(&params(p, n, s, d)).unwrap();
                let x = ff.lattice().reference.clone();
                let (e, f) = ff.energy_forces(&x);
                for (k, v) in EnergyTerms::KEYS.iter().zip(e.values()) {
                    assert!(v.abs() < 1e-18, "P={p} S={s} {d:?} {k} = {v}");
                }
                let fmax = f
                    .iter()
                    .flat_map(|v| v.iter())
                    .fold(0.0f64, |m, c| m.max(c.abs()));
                assert!(fmax < 1e-9, "P={p} S={s} {d:?}: force {fmax}");
                let [s1, s2, s3, s4] = ff.sines(&x);
                let s30 = (2.0 * std::f64::consts::PI / p as f64).sin();
                assert_eq!(s3.len(), (2 * n * p - s) * d.meshes());
                for b in &s3 {
                    assert!((b - s30).abs() < 1e-14, "P={p} S={s} {d:?} B3 {b}");
                }
                for b in s1.iter().chain(&s2).chain(&s4) {
                    assert!(b.abs() < 1e-14, "P={p} S={s} {d:?}: {b}");
                }
            }
        }
    }
}

#[test]
fn forces_match_central_differences_at_s_1_2_3_for_every_split() {
    for (p, n) in [(13, 2), (5, 2)] {
        for s in 1..=3 {
            for d in SPLITS {
                let base = ForceField::new(&params(p, n, s, d)).unwrap();
                let configs = [
                    perturbed(base.lattice(), 0.05, 31),
                    partly_folded(base.lattice(), 0.25, 0.03, 32),
                ];
                for (ci, x) in configs.iter().enumerate() {
                    let mut sets: Vec<Vec<Term>> = Term::ALL.iter().map(|&t| vec![t]).collect();
                    sets.push(Term::ALL.to_vec());
                    for set in sets {
                        let ff = base.clone().with_terms(&set);
                        let (err, fmax) = relative_force_error(&ff, x);
                        let what = format!("P={p} N={n} S={s} {d:?} config {ci} {set:?}");
                        assert!(fmax > 0.0, "{what}: zero force");
                        assert!(err < 1e-6, "{what}: relative error {err:e}");
                    }
                }
            }
        }
    }
}

#[test]
fn the_kernel_matches_the_reference_implementation_at_s_1_2_3() {
    for s in 1..=3 {
        for d in SPLITS {
            let base = ForceField::new(&params(13, 3, s, d)).unwrap();
            let x = partly_folded(base.lattice(), 0.25, 0.03, 41);
            for set in Term::ALL
                .iter()
                .map(|&t| vec![t])
                .chain([Term::ALL.to_vec()])
            {
                let ff = base.clone().with_terms(&set);
                let what = format!("S={s} {d:?} {set:?}");
                let (er, fr) = reference::energy_forces(&ff, &x);
                let mut f = vec![[0.0; 3]; x.len()];
                let e = ff.compute(&x, &mut f, &mut Scratch::default());
                let scale = er.total.abs().max(1e-300);
                for (k, (a, b)) in EnergyTerms::KEYS
                    .iter()
                    .zip(e.values().iter().zip(er.values()))
                {
                    assert!((a - b).abs() <= 1e-12 * scale, "{what}: {k} {a:e} vs {b:e}");
                }
                let fmax = fr
                    .iter()
                    .flat_map(|v| v.iter())
                    .fold(0.0f64, |m, c| m.max(c.abs()));
                for (a, b) in f.iter().zip(&fr) {
                    for c in 0..3 {
                        assert!((a[c] - b[c]).abs() <= 1e-10 * fmax, "{what}: force");
                    }
                }
            }
        }
    }
}

#[test]
fn the_lateral_coupling_pairs_the_seam_only_for_even_s() {
    // Every hinge at its own sine: the lateral energy is the sum over the table's pairs.
    let (p, n) = (13, 3);
    for s in 1..=4 {
        let ff = ForceField::new(&ModelParams {
            mu_l: 7.0,
            ..params(p, n, s, Diagonals::Zigzag)
        })
        .unwrap()
        .with_terms(&[Term::Lateral]);
        let x = partly_folded(ff.lattice(), 0.25, 0.03, 51);
        let e = ff.energy(&x).lateral();
        let hs = ff.hinge_sines(&x);
        let mut want = 0.0;
        for nn in 0..n {
            for j in 0..p - 1 {
                want += 7.0 * (hs[nn * p + j] - hs[nn * p + j + 1]).powi(2);
            }
            if s % 2 == 0 && nn + s / 2 < n {
                want += 7.0 * (hs[nn * p + p - 1] - hs[(nn + s / 2) * p]).powi(2);
            }
        }
        assert!((e - want).abs() < 1e-12 * want, "S={s}: {e} vs {want}");
    }
}

#[test]
fn every_integrator_runs_on_the_13_3_lattice() {
    let m = ModelParams {
        n: 4,
        start: 3,
        ..ModelParams::default()
    };
    for integrator in [
        IntegratorKind::Bbk,
        IntegratorKind::Baoab,
        IntegratorKind::Gjf,
    ] {
        let dy = DynamicsParams {
            integrator,
            t: 0.3,
            clamp_rings: 2,
            steps: 3000,
            ..DynamicsParams::default()
        };
        let mut sim = Simulation::new(&m, &dy, 0, None).unwrap();
        sim.run(3000).unwrap();
        let x = sim.positions();
        let lat = sim.force_field().lattice();
        // The clamped rings stayed, the rest moved, and the run kept its temperature.
        assert_eq!(&x[..2 * 13], &lat.reference[..2 * 13]);
        assert!(x[lat.vertex(2 * 4 + 3, 0)] != lat.reference[lat.vertex(2 * 4 + 3, 0)]);
        assert!(sim.overstretched().is_none());
        // One frame's T_kin over n_free vertices scatters by T √(2/(3 n_free)) about T
        // (after 3 τ at γ = 1, the start at rest is forgotten to e⁻⁶): 5σ. (At T = 0.3
        // no hinge folds in 3 τ; at T = 3 folding ones would heat the tube.)
        let nfree = (lat.vertex_count() - lat.clamped(2)) as f64;
        let sigma = dy.t * (2.0 / (3.0 * nfree)).sqrt();
        let t = sim.kinetic_temperature();
        assert!(
            (t - dy.t).abs() < 5.0 * sigma,
            "{integrator:?}: T_kin = {t} ± {sigma}"
        );
        // The potential energy stays thermal (about ½ kB T per coordinate; a folded hinge
        // would take it below 0 by ~100 kB·T0).
        let e = sim.energy().total;
        assert!(e > 0.0 && e < 3.0 * nfree * dy.t, "{integrator:?}: E = {e}");
    }
}

#[test]
fn the_ground_state_search_runs_on_the_13_3_lattice() {
    let m = ModelParams {
        n: 2,
        start: 3,
        mu_s: 2e4,
        mu_c: 0.0,
        ..ModelParams::default()
    };
    let gs = search(
        &m,
        &SearchOptions {
            random_starts: 1,
            ..SearchOptions::default()
        },
    )
    .unwrap();
    let cylinder = &gs.candidates[0];
    assert_eq!(cylinder.start, "cylinder");
    assert!(
        cylinder.energy.total.abs() < 1e-9,
        "{}",
        cylinder.energy.total
    );
    let best = gs.best();
    assert!(best.minimize.converged);
    assert_eq!(best.rings.len(), 2);
    assert_eq!(
        best.pattern.iter().map(|r| r.len()).collect::<Vec<_>>(),
        [13, 13]
    );
    // The hinge double well's curved minimum is far below the straight cylinder.
    assert!(best.energy.total < -100.0, "{}", best.energy.total);
}

#[test]
fn the_umbrella_acts_on_ring_2n_at_s_3() {
    let m = params(13, 3, 3, Diagonals::Crossed);
    let ff = ForceField::new(&m).unwrap();
    let lat = ff.lattice();
    let u = Umbrella::new(&BiasParams::umbrella(50.0, 0.4), lat)
        .unwrap()
        .unwrap();
    let end: Vec<usize> = lat.end_ring().iter().map(|&v| v as usize).collect();
    assert_eq!(u.vertices().collect::<Vec<_>>(), end);
    let mut x = perturbed(lat, 0.02, 61);
    polytube_core::bias::bend_towards(&mut x, lat, 2, 0.9);
    // The end point is the mean of ring 2N.
    let c = end_point(&x, end[0], 13);
    for i in 0..3 {
        let mean = end.iter().map(|&v| x[v][i]).sum::<f64>() / 13.0;
        assert!((c[i] - mean).abs() < 1e-15);
    }
    let b = u.eval(&x).unwrap();
    assert!((b.phi - c[1].atan2(c[0])).abs() < 1e-15);
    assert!(b.energy > 0.0);
    // Its forces are the exact gradient of its energy.
    let mut f = vec![[0.0; 3]; x.len()];
    u.apply(&x, &mut f).unwrap();
    let worst = worst_force_error(&x, &f, |y| u.energy(y).unwrap());
    let fmax = f
        .iter()
        .flat_map(|v| v.iter())
        .fold(0.0f64, |m, c| m.max(c.abs()));
    assert!(fmax > 0.0 && worst < 1e-6 * fmax, "{worst} of {fmax}");
}

#[test]
fn the_start_number_is_validated() {
    for (p, n, s, ok) in [
        (13, 20, 3, true),
        (13, 20, 12, true),
        (13, 20, 13, false),
        (13, 1, 3, false),
        (13, 1, 2, true),
    ] {
        let m = ModelParams {
            p,
            n,
            start: s,
            ..ModelParams::default()
        };
        let r = m.validate();
        assert_eq!(r.is_ok(), ok, "P={p} N={n} S={s}");
        if let Err(e) = r {
            assert_eq!(e.key, "model.start");
            assert!(e.to_string().contains("an integer from 0 to"), "{e}");
        }
    }
}

#[test]
fn every_vertex_gets_a_hinge_sine_at_s_greater_than_0() {
    let (p, n) = (13, 3);
    for s in 1..=4 {
        let ff = ForceField::new(&params(p, n, s, Diagonals::Zigzag)).unwrap();
        let lat = ff.lattice();
        // Equal hinge sines give every vertex that value.
        let flat = ff.vertex_hinge_sines(&vec![0.25; lat.hinge_count()]);
        assert_eq!(flat.len(), lat.vertex_count());
        assert!(flat.iter().all(|&v| v == 0.25), "S={s}");
        // Distinct ones: a hinge-ring vertex of column 0 averages the hinges that meet
        // there, one for S odd (the seam), two for S even (one across the tube).
        let hs: Vec<f64> = (0..lat.hinge_count()).map(|h| h as f64).collect();
        let v = ff.vertex_hinge_sines(&hs);
        let at = |k: usize, j: usize| v[lat.vertex(k, j)];
        assert_eq!(at(3, 5), 0.5 * ((p + 5) as f64 + (p + 4) as f64));
        let want = if s % 2 == 1 || s / 2 > 1 {
            p as f64
        } else {
            0.5 * (p as f64 + (p - 1) as f64)
        };
        assert_eq!(at(3, 0), want, "S={s}");
        // Column 0's vertices above ring 2N take the value across the last protofilament.
        for k in 2 * n + 1..=2 * n + s {
            assert_eq!(at(k, 0), at(k - s, p - 1), "S={s} k={k}");
        }
    }
}
