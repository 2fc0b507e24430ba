//! Real roots of small real polynomials p(x) = c₀ + c₁ x + … + c_n xⁿ (coefficients in
//! increasing order).
//!
//! [`real_roots_in`] finds every real root in an interval by recursion on the derivative:
//! the roots of p′ split the interval into pieces on which p is monotonic, and each piece
//! with a sign change holds exactly one root, found by bisection. Roots at which p′ also
//! vanishes (double roots) are taken where |p| is at rounding level. This is slow for
//! high degree but exact to rounding and never misses a simple root, which is what the
//! three-circle and hinge minimisations need (degree ≤ 4). [`quadratic_roots`] is the
//! closed form, written to avoid cancellation.

/// p(x) by Horner's rule; `c` in increasing order of degree.
pub fn eval(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ci| acc * x + ci)
}

/// The coefficients of p′.
pub fn derivative(c: &[f64]) -> Vec<f64> {
    c.iter()
        .enumerate()
        .skip(1)
        .map(|(i, &ci)| i as f64 * ci)
        .collect()
}

/// Σ |cᵢ| |x|ⁱ: the scale of the rounding error of [`eval`] at x.
fn magnitude(c: &[f64], x: f64) -> f64 {
    c.iter()
        .rev()
        .fold(0.0, |acc, &ci| acc * x.abs() + ci.abs())
}

/// Real roots of c₀ + c₁ x + c₂ x², in increasing order (the stable form
/// q = −(c₁ + sign(c₁)√Δ)/2, x = q/c₂ and c₀/q). A double root is returned once.
pub fn quadratic_roots(c0: f64, c1: f64, c2: f64) -> Vec<f64> {
    if c2 == 0.0 {
        return if c1 != 0.0 { vec![-c0 / c1] } else { vec![] };
    }
    let disc = c1 * c1 - 4.0 * c2 * c0;
    if disc < 0.0 {
        return vec![];
    }
    if disc == 0.0 {
        return vec![-c1 / (2.0 * c2)];
    }
    let sign = if c1 >= 0.0 { 1.0 } else { -1.0 };
    let q = -0.5 * (c1 + sign * disc.sqrt());
    let mut r = vec![q / c2];
    if q != 0.0 {
        r.push(c0 / q);
    } else {
        r.push(-r[0]);
    }
    r.sort_by(f64::total_cmp);
    r
}

/// Every real root of p in [lo, hi], in increasing order.
pub fn real_roots_in(c: &[f64], lo: f64, hi: f64) -> Vec<f64> {
    let mut deg = c.len();
    while deg > 0 && c[deg - 1] == 0.0 {
        deg -= 1;
    }
    let c = &c[..deg];
    if deg <= 1 || lo > hi {
        return vec![];
    }
    if deg == 2 {
        let x = -c[0] / c[1];
        return if (lo..=hi).contains(&x) {
            vec![x]
        } else {
            vec![]
        };
    }
    let mut knots = vec![lo];
    knots.extend(real_roots_in(&derivative(c), lo, hi));
    knots.push(hi);
    let near_zero = |x: f64| eval(c, x).abs() <= 64.0 * f64::EPSILON * magnitude(c, x);
    let mut roots: Vec<f64> = Vec::new();
    let push = |x: f64, roots: &mut Vec<f64>| {
        let tol = 1e-12 * x.abs().max(1.0);
        match roots.last() {
            Some(&r) if (x - r).abs() <= tol => {}
            _ => roots.push(x),
        }
    };
    for w in knots.windows(2) {
        let (mut a, mut b) = (w[0], w[1]);
        if near_zero(a) {
            push(a, &mut roots);
            continue;
        }
        let (fa, fb) = (eval(c, a), eval(c, b));
        if near_zero(b) || fa.signum() == fb.signum() {
            continue;
        }
        for _ in 0..200 {
            let mid = 0.5 * (a + b);
            if mid <= a || mid >= b {
                break;
            }
            if eval(c, mid).signum() == fa.signum() {
                a = mid;
            } else {
                b = mid;
            }
        }
        push(0.5 * (a + b), &mut roots);
    }
    if let Some(&last) = knots.last() {
        if near_zero(last) {
            push(last, &mut roots);
        }
    }
    roots
}

/// Every real root of p, in increasing order (searched within the Cauchy bound
/// 1 + max |cᵢ/c_n|).
pub fn real_roots(c: &[f64]) -> Vec<f64> {
    let mut deg = c.len();
    while deg > 0 && c[deg - 1] == 0.0 {
        deg -= 1;
    }
    if deg <= 1 {
        return vec![];
    }
    let lead = c[deg - 1];
    let bound = 1.0
        + c[..deg - 1]
            .iter()
            .fold(0.0_f64, |m, &ci| m.max((ci / lead).abs()));
    real_roots_in(&c[..deg], -bound, bound)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roots_of_products_of_known_factors() {
        // (x − 1)(x + 2)(x − 0.5) = x³ + 0.5x² − 2.5x + 1
        let r = real_roots(&[1.0, -2.5, 0.5, 1.0]);
        assert_eq!(r.len(), 3);
        for (x, want) in r.iter().zip([-2.0, 0.5, 1.0]) {
            assert!((x - want).abs() < 1e-13, "{x} vs {want}");
        }
        // (x² + 1)(x − 3): one real root.
        let r = real_roots(&[-3.0, 1.0, -3.0, 1.0]);
        assert_eq!(r.len(), 1);
        assert!((r[0] - 3.0).abs() < 1e-13);
        // Double root: (x − 2)² (x + 1) = x³ − 3x² + 4.
        let r = real_roots(&[4.0, 0.0, -3.0, 1.0]);
        assert_eq!(r.len(), 2, "{r:?}");
        assert!((r[0] + 1.0).abs() < 1e-12 && (r[1] - 2.0).abs() < 1e-7);
        // Quartic with four roots 0.1, 0.2, 0.3, 0.4.
        let c = [0.0024, -0.05, 0.35, -1.0, 1.0];
        let r = real_roots(&c);
        assert_eq!(r.len(), 4);
        for (x, want) in r.iter().zip([0.1, 0.2, 0.3, 0.4]) {
            assert!((x - want).abs() < 1e-12);
        }
        assert_eq!(real_roots_in(&c, 0.15, 0.35).len(), 2);
    }

    #[test]
    fn quadratic_closed_form_is_stable() {
        let r = quadratic_roots(1.0, -1e8, 1.0);
        assert!((r[0] - 1e-8).abs() < 1e-22 && (r[1] - 1e8).abs() < 1e-6);
        let r = quadratic_roots(-6.0, 1.0, 1.0);
        assert!((r[0] + 3.0).abs() < 1e-15 && (r[1] - 2.0).abs() < 1e-15);
        assert!(quadratic_roots(1.0, 0.0, 1.0).is_empty());
        assert_eq!(quadratic_roots(1.0, 2.0, 1.0), vec![-1.0]);
    }
}
