//! Golden trajectories: N = 2, T = 3, seed 42, replica 1, 300 steps of each integrator
//! from the default start, a few coordinates, a velocity and the energy as exact bits
//! (`f64::to_bits`). Any change of a bit anywhere on the way (the kernel's order of
//! operations, the integrators, the seeding, the noise, a dependency's upgrade) fails
//! here, and would have broken the bit-for-bit continuation of old checkpoints.

use polytube_core::{DynamicsParams, Ensemble, IntegratorKind, ModelParams, Simulation};

type Golden = (IntegratorKind, u64, [(usize, [u64; 3]); 4], [u64; 3]);

#[rustfmt::skip]
const GOLDEN: [Golden; 3] = [
    (
        IntegratorKind::Bbk,
        0x405592263e3b258f,
        [
            (0, [0x4000cb9196d7e577, 0x3f90a74054853f2f, 0xbf9d239fc44230d6]),
            (7, [0xc00071e9cc19cef2, 0xbfde27eb1bb88c57, 0x3f730bd04d31868b]),
            (32, [0xc00031f63eec38e1, 0x3fe1dd19bec4be1f, 0x3ffff5354faf72a1]),
            (64, [0x3ffd78b3bc315ee6, 0xbfee974771e7f6a9, 0x400fc21f693c2729]),
        ],
        [0xbfe4c77e1f6dda4f, 0x3feab028e47dafac, 0x3fcab3d2600c585b],
    ),
    (
        IntegratorKind::Baoab,
        0x40555992aac06fd6,
        [
            (0, [0x4000c6bd1bcd34fa, 0x3f92d3a69bfda868, 0xbf9e782ff983447a]),
            (7, [0xc00077f0eb644fd6, 0xbfde31ad8d295ee8, 0x3f7939a3f1ce6973]),
            (32, [0xc000347fc9d319f3, 0x3fe1debe6afcf90c, 0x3ffffc0346fdf4a4]),
            (64, [0x3ffd7cf729c685a0, 0xbfee85c30cdbb5a5, 0x400fc19a92dc7273]),
        ],
        [0xbfe89bcb2897031f, 0x3fecc07d47a3f955, 0x3fd08e3824ecd324],
    ),
    (
        IntegratorKind::Gjf,
        0x40555992c4864539,
        [
            (0, [0x4000c6bd1bd7147f, 0x3f92d3a6a7e99930, 0xbf9e783008dfebf5]),
            (7, [0xc00077f0eb828ab2, 0xbfde31ad8c31e051, 0x3f7939a3fa0436f5]),
            (32, [0xc000347fc9d1f4a9, 0x3fe1debe6bf9ee8c, 0x3ffffc0346fb016e]),
            (64, [0x3ffd7cf729a9c33c, 0xbfee85c30c7ccee9, 0x400fc19a92bb0222]),
        ],
        [0xbfe89bcb3c5cf264, 0x3fecc07d5630c076, 0x3fd08e382d15650e],
    ),
];

fn setup(integrator: IntegratorKind) -> (ModelParams, DynamicsParams) {
    let model = ModelParams {
        n: 2,
        ..ModelParams::default()
    };
    let dynamics = DynamicsParams {
        t: 3.0,
        seed: 42,
        integrator,
        ..DynamicsParams::default()
    };
    (model, dynamics)
}

fn bits(v: [f64; 3]) -> [u64; 3] {
    v.map(f64::to_bits)
}

#[test]
fn short_trajectories_are_pinned_to_the_bit() {
    for (integrator, energy, xs, v_last) in GOLDEN {
        let (model, dynamics) = setup(integrator);
        let mut sim = Simulation::new(&model, &dynamics, 1, None).unwrap();
        sim.run(300).unwrap();
        let x = sim.positions();
        assert_eq!(x.len(), 65);
        for (i, want) in xs {
            assert_eq!(bits(x[i]), want, "{integrator:?}: vertex {i}");
        }
        assert_eq!(
            bits(sim.velocities()[64]),
            v_last,
            "{integrator:?}: velocity"
        );
        assert_eq!(
            sim.energy().total.to_bits(),
            energy,
            "{integrator:?}: energy"
        );

        // The same replica in an ensemble's lanes, and continued from a checkpoint.
        let mut ens = Ensemble::new(&model, &dynamics, &[0, 1], None).unwrap();
        ens.run(300).unwrap();
        assert_eq!(bits(ens.positions(1)[64]), xs[3].1, "{integrator:?}: lane");
        let mut half = Simulation::new(&model, &dynamics, 1, None).unwrap();
        half.run(150).unwrap();
        let mut resumed = Simulation::from_checkpoint(half.checkpoint()).unwrap();
        resumed.run(150).unwrap();
        assert_eq!(
            bits(resumed.positions()[7]),
            xs[1].1,
            "{integrator:?}: resumed"
        );
    }
}
