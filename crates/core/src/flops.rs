//! Floating-point operations of one step, counted rather than estimated: the force kernel
//! and the integrators are generic over the lane type ([`crate::lanes::Real`]), so running
//! them once on [`Counted`], a number that tallies every +, −, ×, ÷ and √ it takes part
//! in, gives the exact count of the step's arithmetic for a model, whatever the lattice
//! and the terms switched on. The count is per replica; a packed step performs it once per
//! lane. Negation is not counted (a sign flip), nor are the comparisons and integer
//! operations of the noise; a ÷ or √ counts as one operation although it costs several
//! cycles. `polytube bench` turns the count into FLOP/s.

use crate::integrate::{self, StepConsts};
use crate::kernel::Work;
use crate::lanes::Real;
use crate::params::{DynamicsParams, IntegratorKind, ModelParams, ParamError};
use crate::ForceField;
use std::cell::Cell;
use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

thread_local! {
    static TALLY: Cell<u64> = const { Cell::new(0) };
}

fn tick() {
    TALLY.with(|t| t.set(t.get() + 1));
}

/// An `f64` that counts the operations it takes part in (on this thread).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Counted(pub f64);

macro_rules! counted {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for Counted {
            type Output = Counted;
            #[inline]
            fn $f(self, o: Counted) -> Counted {
                tick();
                Counted(self.0 $op o.0)
            }
        }
    };
}
counted!(Add, add, +);
counted!(Sub, sub, -);
counted!(Mul, mul, *);
counted!(Div, div, /);

impl Neg for Counted {
    type Output = Counted;
    fn neg(self) -> Counted {
        Counted(-self.0)
    }
}

impl AddAssign for Counted {
    fn add_assign(&mut self, o: Counted) {
        *self = *self + o;
    }
}

impl SubAssign for Counted {
    fn sub_assign(&mut self, o: Counted) {
        *self = *self - o;
    }
}

impl Real for Counted {
    type Wide = Counted;
    fn widen(self) -> Counted {
        self
    }
    fn splat(x: f64) -> Counted {
        Counted(x)
    }
    fn sqrt(self) -> Counted {
        tick();
        Counted(self.0.sqrt())
    }
}

/// The operations of `f` on this thread.
fn count(f: impl FnOnce()) -> u64 {
    let before = TALLY.with(Cell::get);
    f();
    TALLY.with(Cell::get) - before
}

/// The floating-point operations of one step of one replica.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepFlops {
    /// The force kernel: every energy term and its forces.
    pub forces: u64,
    /// The integrator's updates of positions and velocities (free vertices only).
    pub integrator: u64,
}

impl StepFlops {
    /// Forces and integrator together.
    pub fn total(&self) -> u64 {
        self.forces + self.integrator
    }
}

/// Counts the operations of one step of `model` under `dynamics` (its integrator and
/// clamped rings), at the reference cylinder.
pub fn step_flops(model: &ModelParams, dynamics: &DynamicsParams) -> Result<StepFlops, ParamError> {
    let ff = ForceField::new(model)?;
    dynamics.validate(model)?;
    let x: Vec<[Counted; 3]> = ff
        .lattice()
        .reference
        .iter()
        .map(|p| p.map(Counted))
        .collect();
    let nv = x.len();
    let mut f = vec![[Counted(0.0); 3]; nv];
    let mut work = Work::<Counted>::default();
    let mut hinge_s = Vec::new();
    let forces = count(|| {
        ff.compute_lanes(&x, &mut f, &mut work, &mut hinge_s);
    });
    let k = StepConsts::new(dynamics);
    let fs = ff.lattice().clamped(dynamics.clamp_rings);
    let (mut xs, mut vs) = (x[fs..].to_vec(), vec![[Counted(0.0); 3]; nv - fs]);
    let (fr, zr) = (&f[fs..], vec![[Counted(0.0); 3]; nv - fs]);
    let integrator = count(|| match dynamics.integrator {
        IntegratorKind::Bbk => {
            integrate::bbk_first(&k, &mut xs, &mut vs, fr, &zr);
            integrate::bbk_second(&k, &mut vs, fr, &zr);
        }
        IntegratorKind::Baoab => {
            integrate::baoab_first(&k, &mut xs, &mut vs, fr, &zr);
            integrate::kick(&k, &mut vs, fr);
        }
        IntegratorKind::Gjf => {
            integrate::gjf_first(&k, &mut xs, &mut vs, fr, &zr);
            integrate::kick(&k, &mut vs, fr);
        }
    });
    Ok(StepFlops { forces, integrator })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Diagonals;

    #[test]
    fn the_count_follows_the_lattice_and_the_integrator() {
        let d = DynamicsParams::default();
        let m = |n, diagonals| ModelParams {
            n,
            diagonals,
            ..ModelParams::default()
        };
        let z10 = step_flops(&m(10, Diagonals::Zigzag), &d).unwrap();
        let z20 = step_flops(&m(20, Diagonals::Zigzag), &d).unwrap();
        let c20 = step_flops(&m(20, Diagonals::Crossed), &d).unwrap();
        // Every term costs the same per section: the count grows linearly with N.
        let z30 = step_flops(&m(30, Diagonals::Zigzag), &d).unwrap();
        assert_eq!(z30.total() - z20.total(), z20.total() - z10.total());
        // The crossed split evaluates the bending terms on two meshes.
        assert!(c20.forces > z20.forces && c20.forces < 2 * z20.forces);
        assert_eq!(c20.integrator, z20.integrator);
        // The bbk half-steps: 7 operations per coordinate in the first (v + (f − mγv +
        // Γ)h, then x + v Δt), 4 in the second; over the free vertices.
        let free = ((20 * 2 + 1) * 13 - d.clamp_rings * 13) as u64;
        let bbk = DynamicsParams {
            integrator: IntegratorKind::Bbk,
            ..d.clone()
        };
        let b = step_flops(&m(20, Diagonals::Zigzag), &bbk).unwrap();
        assert_eq!(b.integrator, free * 3 * (7 + 4));
        // The lateral coupling, per hinge of each mesh: s − s_right, its square, the sum,
        // 2μl·ds, into dE/ds; s_left − s, 2μl·it, out of dE/ds (8); per mesh μl·sum and
        // its addition to the term (2).
        let l = |d| ModelParams {
            mu_l: 10.0,
            ..m(20, d)
        };
        for (split, base) in [(Diagonals::Zigzag, z20), (Diagonals::Crossed, c20)] {
            let with = step_flops(&l(split), &d).unwrap();
            let meshes = split.meshes() as u64;
            assert_eq!(
                with.forces - base.forces,
                meshes * (8 * 20 * 13 + 2),
                "{split:?}"
            );
        }
    }
}
