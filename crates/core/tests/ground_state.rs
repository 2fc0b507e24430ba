//! Ring classification on constructed shapes, and the search on a single ring.

use polytube_core::ground_state::{
    classify_ring, curved_minimum, search, RingState, SearchOptions,
};
use polytube_core::ModelParams;

#[test]
fn the_curved_minimum_is_the_lower_root_of_the_well() {
    // docs/model.md, *The hinge*: s* = −0.5892 for A, B, C = 3350, 2960, 290.
    let s = curved_minimum(3350.0, 2960.0, 290.0).unwrap();
    assert!((s + 0.5892).abs() < 1e-4, "{s}");
    let d = 4.0 * 3350.0 * s * s * s + 3.0 * 2960.0 * s * s + 2.0 * 290.0 * s;
    assert!(d.abs() < 1e-9);
    assert_eq!(curved_minimum(1.0, 0.0, 1.0), None);
}

#[test]
fn rings_are_classified_from_their_hinge_sines() {
    let sc = curved_minimum(3350.0, 2960.0, 290.0);
    assert_eq!(classify_ring(&[0.01; 13], sc), RingState::Cylinder);
    assert_eq!(classify_ring(&[-0.58; 13], sc), RingState::Full);
    let mut partial = [0.02; 13];
    partial[3..8].iter_mut().for_each(|s| *s = -0.5);
    assert_eq!(classify_ring(&partial, sc), RingState::Partial);
    // Just past halfway to the minimum counts as curved, just before it does not.
    assert_eq!(classify_ring(&[-0.30; 13], sc), RingState::Full);
    assert_eq!(classify_ring(&[-0.29; 13], sc), RingState::Cylinder);
}

#[test]
fn the_search_reports_every_start_and_keeps_the_lowest() {
    let model = ModelParams {
        n: 1,
        mu_c: 0.0,
        ..ModelParams::default()
    };
    let gs = search(&model, &SearchOptions::default()).unwrap();
    assert!(gs.candidates.len() >= 8);
    assert!(gs.candidates.iter().all(|c| c.minimize.converged));
    let best = gs.best().energy.total;
    assert!(gs.candidates.iter().all(|c| c.energy.total >= best));
    // The cylinder start stays the cylinder: it is a local minimum.
    let cyl = &gs.candidates[0];
    assert_eq!(cyl.rings, vec![RingState::Cylinder]);
    assert!(cyl.energy.total.abs() < 1e-9);
    // The best state found at μs = 4·10⁴ has a lower energy than the cylinder.
    assert!(best < -1.0, "{best}");
}

#[test]
fn initial_shapes_fold_the_hinges_they_say() {
    use polytube_core::ground_state::initial_shape;
    use polytube_core::{ForceField, InitialShape};
    let model = ModelParams {
        n: 4,
        ..ModelParams::default()
    };
    let ff = ForceField::new(&model).unwrap();
    let sc = curved_minimum(model.a, model.b, model.c);
    let states = |shape| {
        let x = initial_shape(&ff, shape, 1);
        polytube_core::ground_state::classify_rings(&ff.hinge_sines(&x), ff.lattice(), sc)
    };
    assert!(states(InitialShape::Cylinder)
        .iter()
        .all(|r| *r == RingState::Cylinder));
    assert!(states(InitialShape::Full)
        .iter()
        .all(|r| *r == RingState::Full));
    for s in [InitialShape::Arc, InitialShape::Zigzag, InitialShape::Helix] {
        assert!(states(s).iter().all(|r| *r == RingState::Partial), "{s:?}");
    }
}
