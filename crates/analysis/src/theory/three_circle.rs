//! The three-circle model of one section of the tube (paper Sec. III B 1, Fig. 4;
//! docs/theory.md).
//!
//! A section is three parallel circles; the middle one, C₂ (the hinge bonds B₂), may shrink
//! its radius by ΔR and shift its centre by ΔX (both in d). Its energy, in kB·T0, is
//!
//!   E(ΔR, ΔX) = μs (2π ΔR)²/(2P) + (P/2π) ∮ (A sin⁴α + B sin³α + C sin²α) dϕ,
//!   sin α = −2 (ΔR − ΔX cos ϕ),
//!
//! with μs in kB·T0/d² and A, B, C in kB·T0. (The paper writes μs/26 for P = 13 and no
//! prefactor on the integral; P/2π makes it the sum over the P hinges.)
//! The integrand is a polynomial of degree 4 in cos ϕ, so the uniform rule with
//! [`QUADRATURE_POINTS`] ≥ 5 nodes is exact ([`energy`]); averaging the powers of cos ϕ
//! gives the closed form ([`energy_analytic`]), with a = ΔR, b = ΔX:
//!
//!   E = (2π²μs/P) a² + P [16A (a⁴ + 3a²b² + 3b⁴/8) − 8B (a³ + 3ab²/2) + 4C (a² + b²/2)].
//!
//! Minimisation over the quadrant a, b ≥ 0: E is a polynomial, so its global minimum is
//! one of its Karush–Kuhn–Tucker points, and [`minimise`] lists all of them: the origin;
//! on b = 0 the roots of 64PA a² − 24PB a + 8PC + 4π²μs/P; on a = 0, b² = −C/(6A); inside,
//! ∂E/∂b = 0 gives b² = Ba/A − 4a² − C/(6A), and ∂E/∂a = 0 becomes the cubic
//!
//!   −320PA a³ + 120PB a² + (4π²μs/P − 8PC − 12PB²/A) a + 2PBC/A = 0.
//!
//! [`minimise_numeric`] is a second, independent route (a coarse grid over the box that
//! must contain the minimum, then projected Newton on the quadrature energy); the tests
//! hold the two against each other. States: cylinder (ΔR = ΔX = 0), full confoplex
//! (ΔX = 0 < ΔR), partial confoplex (ΔX > 0). [`scan`] follows the minima along μs
//! (Fig. 4) and locates the changes of state by bisection.

use super::poly;
use super::{require_at_least, require_finite, require_nonnegative, require_positive};
use super::{Result, TheoryError};
use serde::Serialize;
use std::f64::consts::PI;

/// Nodes of the uniform quadrature over ϕ; ≥ 5 makes it exact for this integrand.
pub const QUADRATURE_POINTS: usize = 8;

/// ΔR or ΔX at or below this (in d) counts as zero when naming the state.
pub const STATE_TOLERANCE: f64 = 1e-8;

/// Parameters of the three-circle model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ThreeCircleParams {
    /// Stretching rigidity μs of C₂, kB·T0/d² (≥ 0).
    pub mu_s: f64,
    /// Number of protofilaments P (≥ 1); default 13.
    pub p: u32,
    /// Quartic hinge coefficient A, kB·T0 (> 0 so that E is bounded below); default 3350.
    pub a: f64,
    /// Cubic hinge coefficient B, kB·T0; default 2960.
    pub b: f64,
    /// Quadratic hinge coefficient C, kB·T0; default 290.
    pub c: f64,
}

impl Default for ThreeCircleParams {
    /// The default hinge coefficients and P = 13, with μs = 4·10⁴.
    fn default() -> Self {
        Self {
            mu_s: 4e4,
            p: 13,
            a: 3350.0,
            b: 2960.0,
            c: 290.0,
        }
    }
}

impl ThreeCircleParams {
    /// Checks the domain: μs ≥ 0, P ≥ 1, A > 0, B and C finite.
    pub fn validate(&self) -> Result<()> {
        require_nonnegative("mu_s", self.mu_s)?;
        require_at_least("P", self.p, 1, "at least 1")?;
        require_positive("A", self.a)?;
        require_finite("B", self.b)?;
        require_finite("C", self.c)
    }

    fn pf(&self) -> f64 {
        f64::from(self.p)
    }

    /// Coefficient of ΔR² in the stretching energy, 2π²μs/P.
    fn stretch(&self) -> f64 {
        2.0 * PI * PI * self.mu_s / self.pf()
    }

    /// Half-width t₀ of the region a² + b²/2 ≤ t₀² outside which E > 0 = E(cylinder):
    /// with q = ⟨u⁴⟩ ≥ ⟨u²⟩², |⟨u³⟩| ≤ q^{3/4}, ⟨u²⟩ ≤ q^{1/2}, E_b ≥ P t²(16A t² − 8|B| t
    /// − 4|C⁻|) for t = q^{1/4}, positive beyond the root t₀.
    fn search_radius(&self) -> f64 {
        let cneg = self.c.min(0.0).abs();
        let t0 = (8.0 * self.b.abs() + (64.0 * self.b * self.b + 256.0 * self.a * cneg).sqrt())
            / (32.0 * self.a);
        t0.max(1e-6) * 1.01
    }
}

/// Which state of the section a minimum is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SectionState {
    /// ΔR = ΔX = 0: the straight cylinder.
    Cylinder,
    /// ΔX > 0: a partial confoplex (C₂ shifted).
    Partial,
    /// ΔX = 0 < ΔR: the full, catenoid-like confoplex.
    Full,
}

impl SectionState {
    /// Names the state of (ΔR, ΔX), with [`STATE_TOLERANCE`] as zero.
    pub fn classify(delta_r: f64, delta_x: f64) -> Self {
        if delta_x > STATE_TOLERANCE {
            SectionState::Partial
        } else if delta_r > STATE_TOLERANCE {
            SectionState::Full
        } else {
            SectionState::Cylinder
        }
    }

    /// "cylinder", "partial" or "full".
    pub fn as_str(&self) -> &'static str {
        match self {
            SectionState::Cylinder => "cylinder",
            SectionState::Partial => "partial",
            SectionState::Full => "full",
        }
    }
}

/// A minimum of the three-circle energy.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ThreeCircleMinimum {
    /// ΔR, in d.
    pub delta_r: f64,
    /// ΔX, in d.
    pub delta_x: f64,
    /// E(ΔR, ΔX), in kB·T0 (the cylinder has E = 0).
    pub energy: f64,
    /// The state of (ΔR, ΔX).
    pub state: SectionState,
}

impl ThreeCircleMinimum {
    fn new(p: &ThreeCircleParams, delta_r: f64, delta_x: f64) -> Self {
        Self {
            delta_r,
            delta_x,
            energy: energy_analytic(p, delta_r, delta_x),
            state: SectionState::classify(delta_r, delta_x),
        }
    }
}

/// The hinge integrand f(x) = A x⁴ + B x³ + C x² and its first two derivatives.
fn hinge(p: &ThreeCircleParams, x: f64) -> (f64, f64, f64) {
    let (a, b, c) = (p.a, p.b, p.c);
    (
        x * x * (c + x * (b + x * a)),
        x * (2.0 * c + x * (3.0 * b + x * 4.0 * a)),
        2.0 * c + x * (6.0 * b + x * 12.0 * a),
    )
}

/// E(ΔR, ΔX) with the bending integral by the uniform [`QUADRATURE_POINTS`]-point rule
/// (exact here). kB·T0. Inputs unchecked: validate the parameters first.
pub fn energy(p: &ThreeCircleParams, delta_r: f64, delta_x: f64) -> f64 {
    energy_grad_hess(p, delta_r, delta_x).0
}

/// E, ∇E and the Hessian by quadrature; the numerical minimiser works on these.
fn energy_grad_hess(p: &ThreeCircleParams, a: f64, b: f64) -> (f64, [f64; 2], [f64; 3]) {
    let n = QUADRATURE_POINTS;
    let w = p.pf() / n as f64;
    let k = p.stretch();
    let (mut e, mut ga, mut gb, mut haa, mut hab, mut hbb) =
        (k * a * a, 2.0 * k * a, 0.0, 2.0 * k, 0.0, 0.0);
    for i in 0..n {
        let cphi = (2.0 * PI * i as f64 / n as f64).cos();
        let x = -2.0 * (a - b * cphi);
        let (f, f1, f2) = hinge(p, x);
        e += w * f;
        ga += w * f1 * -2.0;
        gb += w * f1 * 2.0 * cphi;
        haa += w * f2 * 4.0;
        hab += w * f2 * -4.0 * cphi;
        hbb += w * f2 * 4.0 * cphi * cphi;
    }
    (e, [ga, gb], [haa, hab, hbb])
}

/// E(ΔR, ΔX) in closed form (module doc). kB·T0. Inputs unchecked.
pub fn energy_analytic(p: &ThreeCircleParams, delta_r: f64, delta_x: f64) -> f64 {
    let (a, b) = (delta_r, delta_x);
    let (a2, b2) = (a * a, b * b);
    p.stretch() * a2
        + p.pf()
            * (16.0 * p.a * (a2 * a2 + 3.0 * a2 * b2 + 0.375 * b2 * b2)
                - 8.0 * p.b * (a2 * a + 1.5 * a * b2)
                + 4.0 * p.c * (a2 + 0.5 * b2))
}

/// The minimum restricted to ΔX = 0 (the cylinder or a full confoplex): the lowest of
/// ΔR = 0 and the positive roots of 64PA ΔR² − 24PB ΔR + 8PC + 4π²μs/P.
pub fn minimise_full(p: &ThreeCircleParams) -> Result<ThreeCircleMinimum> {
    p.validate()?;
    let pf = p.pf();
    let mut best = ThreeCircleMinimum::new(p, 0.0, 0.0);
    for a in poly::quadratic_roots(
        8.0 * pf * p.c + 2.0 * p.stretch(),
        -24.0 * pf * p.b,
        64.0 * pf * p.a,
    ) {
        if a > 0.0 {
            let m = ThreeCircleMinimum::new(p, a, 0.0);
            if m.energy < best.energy {
                best = m;
            }
        }
    }
    Ok(best)
}

/// Global minimum of E over ΔR ≥ 0, ΔX ≥ 0, by enumerating every KKT point of the
/// polynomial (module doc) and keeping the lowest. Exact to rounding.
pub fn minimise(p: &ThreeCircleParams) -> Result<ThreeCircleMinimum> {
    let mut best = minimise_full(p)?;
    let pf = p.pf();
    let consider = |a: f64, b2: f64, best: &mut ThreeCircleMinimum| {
        if a >= 0.0 && b2 > 0.0 {
            let m = ThreeCircleMinimum::new(p, a, b2.sqrt());
            if m.energy < best.energy {
                *best = m;
            }
        }
    };
    // Edge ΔR = 0.
    consider(0.0, -p.c / (6.0 * p.a), &mut best);
    // Interior.
    let cubic = [
        2.0 * pf * p.b * p.c / p.a,
        2.0 * p.stretch() - 8.0 * pf * p.c - 12.0 * pf * p.b * p.b / p.a,
        120.0 * pf * p.b,
        -320.0 * pf * p.a,
    ];
    let radius = p.search_radius();
    for a in poly::real_roots_in(&cubic, 0.0, radius) {
        consider(
            a,
            p.b * a / p.a - 4.0 * a * a - p.c / (6.0 * p.a),
            &mut best,
        );
    }
    Ok(best)
}

/// Projected Newton descent on the quadrature energy from z, keeping ΔR, ΔX ≥ 0.
fn refine(p: &ThreeCircleParams, mut z: [f64; 2]) -> [f64; 2] {
    for _ in 0..300 {
        let (e0, g, h) = energy_grad_hess(p, z[0], z[1]);
        let free = [z[0] > 0.0 || g[0] < 0.0, z[1] > 0.0 || g[1] < 0.0];
        let mut d = [0.0; 2];
        match free {
            [true, true] => {
                let det = h[0] * h[2] - h[1] * h[1];
                if h[0] > 0.0 && det > 0.0 {
                    d = [
                        (-g[0] * h[2] + g[1] * h[1]) / det,
                        (g[0] * h[1] - g[1] * h[0]) / det,
                    ];
                } else {
                    d = [-g[0], -g[1]];
                }
            }
            [true, false] => d[0] = if h[0] > 0.0 { -g[0] / h[0] } else { -g[0] },
            [false, true] => d[1] = if h[2] > 0.0 { -g[1] / h[2] } else { -g[1] },
            [false, false] => break,
        }
        let mut t = 1.0;
        let mut next = z;
        let mut accepted = false;
        while t > 1e-30 {
            next = [(z[0] + t * d[0]).max(0.0), (z[1] + t * d[1]).max(0.0)];
            let decrease = g[0] * (next[0] - z[0]) + g[1] * (next[1] - z[1]);
            if energy(p, next[0], next[1]) <= e0 + 1e-4 * decrease {
                accepted = true;
                break;
            }
            t *= 0.5;
        }
        let step = (next[0] - z[0]).abs() + (next[1] - z[1]).abs();
        if !accepted {
            break;
        }
        z = next;
        if step <= 1e-15 * (1.0 + z[0] + z[1]) {
            break;
        }
    }
    z
}

/// Global minimum over ΔR, ΔX ≥ 0 by a second route: a 61 × 61 grid over the box that
/// must hold it (a² + b²/2 ≤ t₀², see the source), then projected Newton from every
/// local minimum of the grid, on the quadrature energy. Agrees with [`minimise`] to
/// rounding except within ~1e-6 of a continuous transition, where E is flat in ΔX.
pub fn minimise_numeric(p: &ThreeCircleParams) -> Result<ThreeCircleMinimum> {
    p.validate()?;
    let n = 61;
    let r = p.search_radius();
    let (amax, bmax) = (r, r * 2f64.sqrt());
    let grid: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    energy(
                        p,
                        amax * i as f64 / (n - 1) as f64,
                        bmax * j as f64 / (n - 1) as f64,
                    )
                })
                .collect()
        })
        .collect();
    let mut best: Option<ThreeCircleMinimum> = None;
    for i in 0..n {
        for j in 0..n {
            let e = grid[i][j];
            let is_local_min = (i.saturating_sub(1)..=(i + 1).min(n - 1))
                .all(|ii| (j.saturating_sub(1)..=(j + 1).min(n - 1)).all(|jj| grid[ii][jj] >= e));
            if !is_local_min {
                continue;
            }
            let z = refine(
                p,
                [
                    amax * i as f64 / (n - 1) as f64,
                    bmax * j as f64 / (n - 1) as f64,
                ],
            );
            let m = ThreeCircleMinimum {
                delta_r: z[0],
                delta_x: z[1],
                energy: energy(p, z[0], z[1]),
                state: SectionState::classify(z[0], z[1]),
            };
            if !matches!(best, Some(b) if b.energy <= m.energy) {
                best = Some(m);
            }
        }
    }
    best.ok_or_else(|| TheoryError::NoSolution("three-circle grid found no minimum".into()))
}

/// A grid of μs values: `steps` values from `from` to `to` inclusive, evenly spaced in μs
/// or (with `log`) in ln μs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MuGrid {
    /// First μs, kB·T0/d² (≥ 0; > 0 for a log grid).
    pub from: f64,
    /// Last μs, kB·T0/d² (> from).
    pub to: f64,
    /// Number of values (≥ 2).
    pub steps: usize,
    /// Evenly spaced in ln μs rather than μs.
    pub log: bool,
}

impl MuGrid {
    /// The μs values, after checking the grid.
    pub fn values(&self) -> Result<Vec<f64>> {
        require_nonnegative("scan from", self.from)?;
        require_positive("scan to", self.to)?;
        if self.to <= self.from {
            return Err(TheoryError::InvalidParameter {
                name: "scan to",
                requirement: "greater than the scan's first value",
                value: self.to,
            });
        }
        if self.steps < 2 {
            return Err(TheoryError::InvalidParameter {
                name: "scan steps",
                requirement: "at least 2",
                value: self.steps as f64,
            });
        }
        if self.log {
            require_positive("scan from (log grid)", self.from)?;
        }
        let last = (self.steps - 1) as f64;
        Ok((0..self.steps)
            .map(|i| {
                let t = i as f64 / last;
                if self.log {
                    (self.from.ln() + t * (self.to.ln() - self.from.ln())).exp()
                } else {
                    self.from + t * (self.to - self.from)
                }
            })
            .collect())
    }
}

/// A change of the global ground state along μs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StateTransition {
    /// μs at the change (bisection to ~1e-12 relative), kB·T0/d².
    pub mu_s: f64,
    /// State just below this μs.
    pub from: SectionState,
    /// State just above it.
    pub to: SectionState,
}

/// The energy curves of Fig. 4 along a μs grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ThreeCircleScan {
    /// The μs values, kB·T0/d².
    pub mu_s: Vec<f64>,
    /// Energy restricted to the cylinder (ΔR = ΔX = 0): identically 0, kB·T0.
    pub cylinder: Vec<f64>,
    /// Minimum restricted to ΔX = 0 (full confoplex, or the cylinder where lower), kB·T0.
    pub full: Vec<f64>,
    /// ΔR of that restricted minimum, d.
    pub full_delta_r: Vec<f64>,
    /// Unrestricted (global) minimum, kB·T0.
    pub global: Vec<f64>,
    /// ΔR of the global minimum, d.
    pub delta_r: Vec<f64>,
    /// ΔX of the global minimum, d.
    pub delta_x: Vec<f64>,
    /// The state of the global minimum.
    pub state: Vec<SectionState>,
    /// Where the global state changes, in increasing μs.
    pub transitions: Vec<StateTransition>,
}

fn state_at(p: &ThreeCircleParams, mu_s: f64) -> Result<SectionState> {
    Ok(minimise(&ThreeCircleParams { mu_s, ..*p })?.state)
}

/// Bisects [lo, hi] (states s_lo ≠ s_hi) for every change of state, pushing them in order.
fn find_transitions(
    p: &ThreeCircleParams,
    (mut lo, s_lo): (f64, SectionState),
    (hi, s_hi): (f64, SectionState),
    out: &mut Vec<StateTransition>,
    depth: u32,
) -> Result<()> {
    let mut right = hi;
    let mut s_right = s_hi;
    for _ in 0..200 {
        let mid = 0.5 * (lo + right);
        if mid <= lo || mid >= right || right - lo <= 1e-13 * right.abs() {
            break;
        }
        let s = state_at(p, mid)?;
        if s == s_lo {
            lo = mid;
        } else {
            right = mid;
            s_right = s;
        }
    }
    out.push(StateTransition {
        mu_s: 0.5 * (lo + right),
        from: s_lo,
        to: s_right,
    });
    if s_right != s_hi && depth < 4 {
        find_transitions(p, (right, s_right), (hi, s_hi), out, depth + 1)?;
    }
    Ok(())
}

/// Minima along a μs grid (Fig. 4): the cylinder, the ΔX = 0 restricted and the global
/// minimum at each μs, and the μs at which the global state changes, located by
/// bisection between grid points. `p.mu_s` is ignored.
pub fn scan(p: &ThreeCircleParams, grid: &MuGrid) -> Result<ThreeCircleScan> {
    let mus = grid.values()?;
    let mut out = ThreeCircleScan {
        mu_s: mus.clone(),
        cylinder: Vec::new(),
        full: Vec::new(),
        full_delta_r: Vec::new(),
        global: Vec::new(),
        delta_r: Vec::new(),
        delta_x: Vec::new(),
        state: Vec::new(),
        transitions: Vec::new(),
    };
    for &mu_s in &mus {
        let q = ThreeCircleParams { mu_s, ..*p };
        let full = minimise_full(&q)?;
        let global = minimise(&q)?;
        out.cylinder.push(energy_analytic(&q, 0.0, 0.0));
        out.full.push(full.energy);
        out.full_delta_r.push(full.delta_r);
        out.global.push(global.energy);
        out.delta_r.push(global.delta_r);
        out.delta_x.push(global.delta_x);
        out.state.push(global.state);
    }
    for i in 1..mus.len() {
        if out.state[i] != out.state[i - 1] {
            find_transitions(
                p,
                (mus[i - 1], out.state[i - 1]),
                (mus[i], out.state[i]),
                &mut out.transitions,
                0,
            )?;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(mu_s: f64) -> ThreeCircleParams {
        ThreeCircleParams {
            mu_s,
            ..Default::default()
        }
    }

    /// A plain midpoint rule with many nodes: a third, brute-force evaluation of E.
    fn energy_brute(p: &ThreeCircleParams, a: f64, b: f64) -> f64 {
        let n = 20_000;
        let mut s = 0.0;
        for i in 0..n {
            let phi = 2.0 * PI * (i as f64 + 0.5) / n as f64;
            let x = -2.0 * (a - b * phi.cos());
            s += p.a * x.powi(4) + p.b * x.powi(3) + p.c * x.powi(2);
        }
        p.mu_s * (2.0 * PI * a).powi(2) / (2.0 * p.pf())
            + p.pf() / (2.0 * PI) * s * (2.0 * PI / n as f64)
    }

    #[test]
    fn quadrature_matches_closed_form_and_brute_force() {
        let p = ThreeCircleParams {
            mu_s: 12_345.0,
            p: 11,
            a: 2000.0,
            b: -1500.0,
            c: 123.0,
        };
        for (a, b) in [(0.0, 0.0), (0.3, 0.0), (0.0, 0.2), (0.17, 0.41), (1.3, 0.9)] {
            let e_q = energy(&p, a, b);
            let e_a = energy_analytic(&p, a, b);
            let e_b = energy_brute(&p, a, b);
            let scale = e_a.abs().max(1.0);
            assert!(
                (e_q - e_a).abs() < 1e-12 * scale,
                "({a}, {b}): {e_q} vs {e_a}"
            );
            assert!(
                (e_b - e_a).abs() < 1e-9 * scale,
                "({a}, {b}): {e_b} vs {e_a}"
            );
        }
        // Five nodes are still exact; four are not (cos⁴ aliases).
        let mut q5 = 0.0;
        let mut q4 = 0.0;
        for (n, q) in [(5usize, &mut q5), (4, &mut q4)] {
            for i in 0..n {
                *q += (2.0 * PI * i as f64 / n as f64).cos().powi(4) / n as f64;
            }
        }
        assert!((q5 - 0.375).abs() < 1e-15 && (q4 - 0.375).abs() > 0.1);
    }

    #[test]
    fn analytic_and_numeric_minimisers_agree() {
        let mut mu = 100.0;
        while mu < 2e5 {
            let p = params(mu);
            let exact = minimise(&p).unwrap();
            let numeric = minimise_numeric(&p).unwrap();
            let scale = exact.energy.abs().max(1e-3);
            assert!(
                (exact.energy - numeric.energy).abs() < 1e-9 * scale,
                "μs = {mu}: {exact:?} vs {numeric:?}"
            );
            assert!(numeric.energy >= exact.energy - 1e-9 * scale, "μs = {mu}");
            assert!((exact.delta_r - numeric.delta_r).abs() < 1e-5, "μs = {mu}");
            assert!((exact.delta_x - numeric.delta_x).abs() < 1e-4, "μs = {mu}");
            mu *= 1.37;
        }
        // Other coefficients, including C < 0 (the cylinder unstable) and B < 0.
        for (a, b, c, mu_s) in [
            (1000.0, 500.0, -50.0, 300.0),
            (3000.0, -2500.0, 200.0, 1000.0),
            (500.0, 0.0, 10.0, 10.0),
        ] {
            let p = ThreeCircleParams {
                mu_s,
                p: 13,
                a,
                b,
                c,
            };
            let exact = minimise(&p).unwrap();
            let numeric = minimise_numeric(&p).unwrap();
            assert!(
                (exact.energy - numeric.energy).abs() < 1e-9 * exact.energy.abs().max(1e-3),
                "{p:?}: {exact:?} vs {numeric:?}"
            );
        }
    }

    #[test]
    fn limits_of_the_stretching_rigidity() {
        // μs = 0: the full state sits at the hinge minimum s* = −2ΔR of A s⁴ + B s³ + C s²
        // unless ΔX lowers it; the restricted minimum must be there.
        let full = minimise_full(&params(0.0)).unwrap();
        let s_star = (-3.0 * 2960.0 - (9.0 * 2960.0f64.powi(2) - 32.0 * 3350.0 * 290.0).sqrt())
            / (8.0 * 3350.0);
        assert!((full.delta_r + s_star / 2.0).abs() < 1e-12);
        // Huge μs: the cylinder.
        let m = minimise(&params(1e7)).unwrap();
        assert_eq!(m.state, SectionState::Cylinder);
        assert_eq!(m.energy, 0.0);
        // ΔX = 0 restricted full state vanishes when C + π²μs/(2P²) ≥ B²/(4A).
        let mu_full_cyl = (2960.0f64.powi(2) / (4.0 * 3350.0) - 290.0) * 2.0 * 169.0 / (PI * PI);
        assert_eq!(
            minimise_full(&params(mu_full_cyl * 1.001)).unwrap().state,
            SectionState::Cylinder
        );
        assert_eq!(
            minimise_full(&params(mu_full_cyl * 0.999)).unwrap().state,
            SectionState::Full
        );
    }

    #[test]
    fn scan_finds_the_three_states_and_bisects_transitions() {
        let grid = MuGrid {
            from: 100.0,
            to: 1e5,
            steps: 40,
            log: true,
        };
        let s = scan(&ThreeCircleParams::default(), &grid).unwrap();
        assert_eq!(s.mu_s.len(), 40);
        assert!(s.cylinder.iter().all(|&e| e == 0.0));
        for i in 0..40 {
            assert!(s.global[i] <= s.full[i] + 1e-9 && s.full[i] <= 1e-12);
        }
        let states: Vec<_> = s.transitions.iter().map(|t| (t.from, t.to)).collect();
        assert_eq!(
            states,
            vec![
                (SectionState::Full, SectionState::Partial),
                (SectionState::Partial, SectionState::Cylinder)
            ],
            "{:?}",
            s.transitions
        );
        for t in &s.transitions {
            let below = minimise(&params(t.mu_s * (1.0 - 1e-9))).unwrap();
            let above = minimise(&params(t.mu_s * (1.0 + 1e-9))).unwrap();
            assert_eq!((below.state, above.state), (t.from, t.to), "{t:?}");
        }
        // A finer grid finds the same transitions.
        let fine = scan(
            &ThreeCircleParams::default(),
            &MuGrid { steps: 400, ..grid },
        )
        .unwrap();
        for (a, b) in s.transitions.iter().zip(&fine.transitions) {
            assert!((a.mu_s - b.mu_s).abs() < 1e-9 * a.mu_s);
        }
    }

    #[test]
    fn invalid_inputs_are_errors() {
        assert!(minimise(&params(-1.0)).is_err());
        assert!(minimise(&ThreeCircleParams {
            a: 0.0,
            ..Default::default()
        })
        .is_err());
        assert!(minimise(&ThreeCircleParams {
            p: 0,
            ..Default::default()
        })
        .is_err());
        assert!(MuGrid {
            from: 10.0,
            to: 5.0,
            steps: 3,
            log: false
        }
        .values()
        .is_err());
        assert!(MuGrid {
            from: 0.0,
            to: 5.0,
            steps: 3,
            log: true
        }
        .values()
        .is_err());
        assert!(MuGrid {
            from: 0.0,
            to: 5.0,
            steps: 1,
            log: false
        }
        .values()
        .is_err());
    }
}
