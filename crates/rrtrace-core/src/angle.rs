//! Angles that wrap in (-pi, pi]: headings and revolute joints.

/// The angle `a` wrapped into (-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if a > -PI && a <= PI {
        return a;
    }
    let r = a - TAU * ((a + PI) / TAU).floor();
    // r is in [-pi, pi); -pi maps to pi.
    if r <= -PI {
        r + TAU
    } else {
        r
    }
}

/// The signed shortest turn from angle `a` to angle `b`, in [-pi, pi].
pub fn angle_diff(a: f64, b: f64) -> f64 {
    wrap_angle(b - a)
}

/// `(sin a, cos a)` from `libm` (a port of musl's): the same bits on every platform, unlike
/// the system math library, so configurations computed with it (an arm's joints, a
/// footprint's vertices) are recorded identically everywhere.
pub fn sin_cos(a: f64) -> (f64, f64) {
    libm::sincos(a)
}
