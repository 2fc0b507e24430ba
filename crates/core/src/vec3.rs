//! Small 3-vector helpers on `[f64; 3]`, inlined into the force loops.

/// A 3-vector.
pub type V3 = [f64; 3];

/// a − b.
#[inline(always)]
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// a + b.
#[inline(always)]
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// k·a.
#[inline(always)]
pub fn scale(k: f64, a: V3) -> V3 {
    [k * a[0], k * a[1], k * a[2]]
}

/// a · b.
#[inline(always)]
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// |a|².
#[inline(always)]
pub fn norm2(a: V3) -> f64 {
    dot(a, a)
}

/// a × b.
#[inline(always)]
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// acc += k·a.
#[inline(always)]
pub fn add_scaled(acc: &mut V3, k: f64, a: V3) {
    acc[0] += k * a[0];
    acc[1] += k * a[1];
    acc[2] += k * a[2];
}
