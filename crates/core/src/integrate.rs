//! The half-steps of the three integrators on any lane type ([`Real`]), over the free
//! vertices only, shared by [`crate::Simulation`] (`f64`) and [`crate::ensemble::Ensemble`]
//! (SIMD lanes) so that both perform the same operations in the same order.
//!
//! Each function is one fused loop over flat slices of equal length (no bounds checks in
//! the loop, and the compiler vectorises it). The noise is drawn beforehand into a
//! buffer, in vertex and then component order, from each replica's own stream
//! ([`fill_normal`]): the same numbers, in the same order, as drawing them inside the
//! loop. The formulas and their derivation are on [`crate::dynamics`].

use crate::lanes::Real;

/// Constants of one integrator step, computed once from the dynamics parameters with the
/// same operations as the formulas on [`crate::dynamics`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct StepConsts {
    /// Δt/2m.
    pub h: f64,
    /// m γ.
    pub mg: f64,
    /// Δt.
    pub dt: f64,
    /// 1/(1 + γΔt/2) (bbk).
    pub damp: f64,
    /// Noise width of one component: bbk 2 kB T m γ/Δt (as σ), baoab √((1 − e^(−2γΔt)) kB T/m),
    /// gjf √(2 m γ kB T Δt).
    pub sigma: f64,
    /// baoab: e^(−γΔt) and Δt/2.
    pub c1: f64,
    pub half_dt: f64,
    /// gjf: bΔt, bΔt²/2m, bΔt/2m, aΔt/2m (as (Δt/2m)·a), b/m, a.
    pub g_bdt: f64,
    pub g_ff: f64,
    pub g_fb: f64,
    pub g_va: f64,
    pub g_vb: f64,
    pub g_a: f64,
}

impl StepConsts {
    pub(crate) fn new(d: &crate::DynamicsParams) -> StepConsts {
        let (dt, m, g) = (d.dt, d.m, d.gamma);
        let h = dt / (2.0 * m);
        let b = 1.0 / (1.0 + 0.5 * g * dt);
        let a = (1.0 - 0.5 * g * dt) * b;
        let c1 = (-g * dt).exp();
        let sigma = match d.integrator {
            crate::IntegratorKind::Bbk => (2.0 * d.t * d.m * d.gamma / d.dt).sqrt(),
            crate::IntegratorKind::Baoab => ((1.0 - c1 * c1) * d.t / m).sqrt(),
            crate::IntegratorKind::Gjf => (2.0 * m * g * d.t * dt).sqrt(),
        };
        StepConsts {
            h,
            mg: m * g,
            dt,
            damp: 1.0 / (1.0 + 0.5 * g * dt),
            sigma,
            c1,
            half_dt: 0.5 * dt,
            g_bdt: b * dt,
            g_ff: b * dt * dt / (2.0 * m),
            g_fb: b * dt / (2.0 * m),
            g_va: dt / (2.0 * m) * a,
            g_vb: b / m,
            g_a: a,
        }
    }
}

/// bbk, first half: v½ = v + (f − mγ v + Γn) Δt/2m; r' = r + v½ Δt.
#[inline(always)]
pub(crate) fn bbk_first<R: Real>(
    k: &StepConsts,
    x: &mut [[R; 3]],
    v: &mut [[R; 3]],
    f: &[[R; 3]],
    gamma_n: &[[R; 3]],
) {
    let (h, mg, dt) = (R::splat(k.h), R::splat(k.mg), R::splat(k.dt));
    for (((x, v), f), p) in x.iter_mut().zip(v.iter_mut()).zip(f).zip(gamma_n) {
        for c in 0..3 {
            let w = v[c] + (f[c] - mg * v[c] + p[c]) * h;
            v[c] = w;
            x[c] += w * dt;
        }
    }
}

/// bbk, second half: v' = (v½ + (f' + Γn+1) Δt/2m)/(1 + γΔt/2).
#[inline(always)]
pub(crate) fn bbk_second<R: Real>(
    k: &StepConsts,
    v: &mut [[R; 3]],
    f: &[[R; 3]],
    gamma_n1: &[[R; 3]],
) {
    let (h, damp) = (R::splat(k.h), R::splat(k.damp));
    for ((v, f), p) in v.iter_mut().zip(f).zip(gamma_n1) {
        for c in 0..3 {
            v[c] = (v[c] + (f[c] + p[c]) * h) * damp;
        }
    }
}

/// baoab before the force call: B v += f Δt/2m; A r += v Δt/2; O v = e^(−γΔt) v + σ ξ;
/// A r += v Δt/2.
#[inline(always)]
pub(crate) fn baoab_first<R: Real>(
    k: &StepConsts,
    x: &mut [[R; 3]],
    v: &mut [[R; 3]],
    f: &[[R; 3]],
    noise: &[[R; 3]],
) {
    let (h, hdt, c1) = (R::splat(k.h), R::splat(k.half_dt), R::splat(k.c1));
    for (((x, v), f), z) in x.iter_mut().zip(v.iter_mut()).zip(f).zip(noise) {
        for c in 0..3 {
            let mut w = v[c] + f[c] * h;
            x[c] += hdt * w;
            w = c1 * w + z[c];
            x[c] += hdt * w;
            v[c] = w;
        }
    }
}

/// The closing kick of baoab and gjf: v += f Δt/2m.
#[inline(always)]
pub(crate) fn kick<R: Real>(k: &StepConsts, v: &mut [[R; 3]], f: &[[R; 3]]) {
    let h = R::splat(k.h);
    for (v, f) in v.iter_mut().zip(f) {
        for c in 0..3 {
            v[c] += f[c] * h;
        }
    }
}

/// gjf before the force call: r' = r + bΔt v + bΔt²/(2m) f + bΔt/(2m) β;
/// v = a v + Δt/(2m) a f + (b/m) β (the old force's share of the new velocity).
#[inline(always)]
pub(crate) fn gjf_first<R: Real>(
    k: &StepConsts,
    x: &mut [[R; 3]],
    v: &mut [[R; 3]],
    f: &[[R; 3]],
    beta: &[[R; 3]],
) {
    let (bdt, ff, fb) = (R::splat(k.g_bdt), R::splat(k.g_ff), R::splat(k.g_fb));
    let (a, va, vb) = (R::splat(k.g_a), R::splat(k.g_va), R::splat(k.g_vb));
    for (((x, v), f), b) in x.iter_mut().zip(v.iter_mut()).zip(f).zip(beta) {
        for c in 0..3 {
            x[c] += bdt * v[c] + ff * f[c] + fb * b[c];
            v[c] = a * v[c] + va * f[c] + vb * b[c];
        }
    }
}
