//! The point robot in the plane: a state is `[x, y]`.

use super::StateSpace;
use crate::map::Bounds;
use crate::rng::PlannerRng;

/// A point robot inside axis-aligned bounds.
#[derive(Debug, Clone)]
pub struct Point2Space {
    /// Sampling bounds.
    pub bounds: Bounds,
}

impl Point2Space {
    /// A point space over `bounds`.
    pub fn new(bounds: Bounds) -> Self {
        Point2Space { bounds }
    }
}

/// Length of a 2D polyline (the point space's metric).
pub fn polyline_length(path: &[[f64; 2]]) -> f64 {
    path.windows(2).map(|w| python_dist(&w[0], &w[1])).sum()
}

/// Error-free product: `x * y == hi + lo` exactly.
///
/// `lo` is `fma(x, y, -x*y)`, as CPython computes it. Without `-C target-feature=+fma` Rust's
/// `mul_add` is a call into the runtime (a third of `vector_norm`'s time in an RRT run), so
/// where both factors lie within `2^±480` the same `lo` comes from Dekker's product of
/// Veltkamp halves instead: there neither splitting overflows nor any partial product
/// underflows, so both ways give the exact rounding error of `x * y`, the same number.
#[inline]
fn dl_mul(x: f64, y: f64) -> (f64, f64) {
    let z = x * y;
    const LOW: f64 = f64::from_bits((1023 - 480) << 52); // 2^-480
    const HIGH: f64 = f64::from_bits((1023 + 480) << 52); // 2^480
    let in_range = |v: f64| (LOW..=HIGH).contains(&v.abs());
    if !(in_range(x) && in_range(y)) {
        return (z, x.mul_add(y, -z));
    }
    let (xh, xl) = veltkamp_split(x);
    let (yh, yl) = veltkamp_split(y);
    (z, ((xh * yh - z) + xh * yl + xl * yh) + xl * yl)
}

/// `x` as `hi + lo` exactly, each with at most 26 significant bits (Veltkamp's split).
#[inline]
fn veltkamp_split(x: f64) -> (f64, f64) {
    let c = 134217729.0 * x; // 2^27 + 1
    let hi = c - (c - x);
    (hi, x - hi)
}

/// Error-free sum for `|a| >= |b|`.
fn dl_fast_sum(a: f64, b: f64) -> (f64, f64) {
    let x = a + b;
    (x, (a - x) + b)
}

/// Euclidean distance computed exactly as CPython's `math.dist` (its `vector_norm`,
/// correctly rounded in practice), so planners match Python prototypes bit for bit.
pub fn python_dist(a: &[f64], b: &[f64]) -> f64 {
    if let (Ok(a), Ok(b)) = (<&[f64; 2]>::try_from(a), <&[f64; 2]>::try_from(b)) {
        return python_dist2(a, b);
    }
    python_dist_any(a, b)
}

/// [`python_dist`] in the plane, the point robot's metric (called once or twice an RRT
/// iteration): the same operations in the same order, on two fixed coordinates, so the
/// compiler unrolls them.
#[inline]
pub fn python_dist2(a: &[f64; 2], b: &[f64; 2]) -> f64 {
    let (d0, d1) = ((a[0] - b[0]).abs(), (a[1] - b[1]).abs());
    // As the general loop: the largest by `>` from 0 (a NaN never counts).
    let mut max = 0.0f64;
    if d0 > max {
        max = d0;
    }
    if d1 > max {
        max = d1;
    }
    vector_norm(&mut [d0, d1], max, d0.is_nan() || d1.is_nan())
}

/// [`python_dist`] in any dimension.
fn python_dist_any(a: &[f64], b: &[f64]) -> f64 {
    let mut diffs = [0.0f64; 8];
    let n = a.len().min(b.len());
    if n > diffs.len() {
        // Beyond 8 dimensions fall back to the plain formula (no Python prototype to match).
        return a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt();
    }
    let mut max = 0.0f64;
    let mut found_nan = false;
    for i in 0..n {
        let d = (a[i] - b[i]).abs();
        found_nan |= d.is_nan();
        if d > max {
            max = d;
        }
        diffs[i] = d;
    }
    vector_norm(&mut diffs[..n], max, found_nan)
}

#[inline(always)]
fn vector_norm(vec: &mut [f64], max: f64, found_nan: bool) -> f64 {
    if max.is_infinite() {
        return max;
    }
    if found_nan {
        return f64::NAN;
    }
    if max == 0.0 || vec.len() <= 1 {
        return max;
    }
    let max_e = frexp_exponent(max);
    if max_e < -1023 {
        for x in vec.iter_mut() {
            *x /= f64::MIN_POSITIVE;
        }
        return f64::MIN_POSITIVE * vector_norm(vec, max / f64::MIN_POSITIVE, found_nan);
    }
    let scale = ldexp1(-max_e);
    let (mut csum, mut frac1, mut frac2) = (1.0f64, 0.0f64, 0.0f64);
    for &x in vec.iter() {
        let x = x * scale;
        let (hi, lo) = dl_mul(x, x);
        let (s_hi, s_lo) = dl_fast_sum(csum, hi);
        csum = s_hi;
        frac1 += lo;
        frac2 += s_lo;
    }
    let mut h = (csum - 1.0 + (frac1 + frac2)).sqrt();
    let (hi, lo) = dl_mul(-h, h);
    let (s_hi, s_lo) = dl_fast_sum(csum, hi);
    csum = s_hi;
    frac1 += lo;
    frac2 += s_lo;
    let x = csum - 1.0 + (frac1 + frac2);
    h += x / (2.0 * h);
    h / scale
}

/// The exponent `e` of C's `frexp(x, &e)` for finite `x > 0` (`x = m * 2^e`, `0.5 <= m < 1`).
fn frexp_exponent(x: f64) -> i32 {
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    if biased == 0 {
        // Subnormal: normalise by 2^64 first.
        return frexp_exponent(x * 18446744073709551616.0) - 64;
    }
    biased - 1022
}

/// `2^e` as C's `ldexp(1.0, e)`, for the exponents `vector_norm` uses.
fn ldexp1(e: i32) -> f64 {
    if e > 1023 {
        // 2^e overflows one step; split it.
        return ldexp1(e - 1023) * f64::from_bits((1023u64 + 1023) << 52);
    }
    if e < -1022 {
        return ldexp1(e + 1022) * f64::MIN_POSITIVE;
    }
    f64::from_bits(((e + 1023) as u64) << 52)
}

/// The informed set of a 2D problem: the ellipse with foci start and goal whose transverse
/// diameter is the best cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipse {
    /// Centre (midpoint of the foci).
    pub centre: [f64; 2],
    /// Semi-axes: transverse `c_best / 2`, conjugate `sqrt(c_best^2 - c_min^2) / 2`.
    pub axes: [f64; 2],
    /// Angle of the transverse axis, radians from +x.
    pub angle: f64,
    /// Distance between the foci (the best cost possible).
    pub c_min: f64,
}

impl Ellipse {
    /// The ellipse for foci `start`, `goal` and transverse diameter `c_best`.
    pub fn new(start: [f64; 2], goal: [f64; 2], c_best: f64) -> Self {
        let c_min = python_dist(&start, &goal);
        let centre = [(start[0] + goal[0]) / 2.0, (start[1] + goal[1]) / 2.0];
        let angle = (goal[1] - start[1]).atan2(goal[0] - start[0]);
        let conj = (c_best * c_best - c_min * c_min).max(0.0).sqrt() / 2.0;
        Ellipse { centre, axes: [c_best / 2.0, conj], angle, c_min }
    }

    /// The point at unit-disc coordinates `(u, v)` mapped onto the ellipse.
    pub fn point(&self, u: f64, v: f64) -> [f64; 2] {
        let (x, y) = (self.axes[0] * u, self.axes[1] * v);
        let (s, c) = self.angle.sin_cos();
        [self.centre[0] + c * x - s * y, self.centre[1] + s * x + c * y]
    }
}

impl StateSpace for Point2Space {
    type State = [f64; 2];

    fn name(&self) -> &'static str {
        "point2"
    }

    fn dimension(&self) -> usize {
        2
    }

    fn sample_uniform<R: PlannerRng + ?Sized>(&self, rng: &mut R) -> [f64; 2] {
        let x = rng.uniform(self.bounds.min[0], self.bounds.max[0]);
        let y = rng.uniform(self.bounds.min[1], self.bounds.max[1]);
        [x, y]
    }

    fn distance(&self, a: &[f64; 2], b: &[f64; 2]) -> f64 {
        python_dist2(a, b)
    }

    fn interpolate(&self, a: &[f64; 2], b: &[f64; 2], t: f64) -> [f64; 2] {
        [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
    }

    fn axis_metrics(&self) -> Option<Vec<super::AxisMetric>> {
        Some(vec![super::AxisMetric { weight: 1.0, wraps: false }; 2])
    }

    fn info(&self) -> super::SpaceInfo {
        super::SpaceInfo {
            name: "point2".into(),
            dimension: 2,
            coordinates: vec!["x".into(), "y".into()],
            wraps: vec![false, false],
        }
    }

    /// Direct sampling: a uniform point of the unit disc stretched onto the ellipse with foci
    /// `start` and `goal` and transverse diameter `c_best`, rejected if outside the bounds
    /// (up to 1,000 draws, then a uniform sample of the bounds).
    fn sample_informed<R: PlannerRng + ?Sized>(
        &self,
        rng: &mut R,
        start: &[f64; 2],
        goal: &[f64; 2],
        c_best: f64,
    ) -> [f64; 2] {
        let e = Ellipse::new(*start, *goal, c_best);
        for _ in 0..1000 {
            let r = rng.random().sqrt();
            let phi = std::f64::consts::TAU * rng.random();
            let p = e.point(r * phi.cos(), r * phi.sin());
            if self.bounds.contains(p) {
                return p;
            }
        }
        self.sample_uniform(rng)
    }

    fn workspace_point(&self, s: &[f64; 2]) -> [f64; 2] {
        *s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_distance_equals_the_general_loop() {
        use crate::rng::{ChaChaSource, PlannerRng};
        let mut rng = ChaChaSource::new(11);
        let special = [0.0, -0.0, 1e-310, -5e-324, 1e-300, 1e300, 1.7e308, f64::INFINITY, f64::NEG_INFINITY, f64::NAN];
        let mut pairs: Vec<([f64; 2], [f64; 2])> = Vec::new();
        for &x in &special {
            for &y in &special {
                pairs.push(([x, y], [0.0, 0.0]));
                pairs.push(([x, 1.0], [0.5, y]));
            }
        }
        for _ in 0..100_000 {
            let e = rng.uniform(-40.0, 40.0);
            let p = |r: &mut ChaChaSource| r.uniform(-10.0, 10.0) * 10f64.powf(e);
            pairs.push(([p(&mut rng), p(&mut rng)], [p(&mut rng), p(&mut rng)]));
        }
        for (a, b) in pairs {
            let (fast, general) = (python_dist2(&a, &b), python_dist_any(&a, &b));
            assert!(fast.to_bits() == general.to_bits() || (fast.is_nan() && general.is_nan()), "{a:?} {b:?}");
        }
    }

    #[test]
    fn python_dist_matches_simple_cases() {
        assert_eq!(python_dist(&[0.0, 0.0], &[3.0, 4.0]), 5.0);
        assert_eq!(python_dist(&[1.0, 1.0], &[1.0, 1.0]), 0.0);
        assert_eq!(python_dist(&[0.0, 0.0], &[0.0, -2.5]), 2.5);
        assert!(python_dist(&[0.0, f64::NAN], &[0.0, 0.0]).is_nan());
        assert_eq!(python_dist(&[0.0, 0.0], &[1e-310, 1e-310]), 1.4142135623731e-310);
        // Values printed by CPython 3.11: math.dist((0.5, 0.5), (9.5, 9.5)) and others.
        assert_eq!(python_dist(&[0.5, 0.5], &[9.5, 9.5]), 12.727922061357855);
        assert_eq!(python_dist(&[0.1, 0.2], &[0.3, 0.7]), 0.5385164807134504);
    }

    #[test]
    fn dekker_product_equals_fma() {
        // Factors across the fast path's range, at its edges, and outside it (where
        // `dl_mul` falls back to `mul_add`): the error term must be fma's, bit for bit.
        let mut rng = crate::rng::ChaChaSource::new(11);
        use crate::rng::PlannerRng;
        let mut checked = 0;
        for i in 0..200_000 {
            let e = (rng.uniform(-500.0, 500.0)) as i32;
            let m = rng.uniform(0.5, 1.0) * if i % 3 == 0 { -1.0 } else { 1.0 };
            let x = m * ldexp1(e);
            let y = if i % 2 == 0 { x } else { rng.uniform(-1.0, 1.0) * ldexp1(-(i % 600)) };
            let (z, lo) = dl_mul(x, y);
            assert_eq!(z.to_bits(), (x * y).to_bits());
            assert_eq!(lo.to_bits(), x.mul_add(y, -z).to_bits(), "{x:e} * {y:e}");
            checked += 1;
        }
        for &x in &[0.0, -0.0, 1.0, 0.5, 0.9999999999999999, ldexp1(-480), ldexp1(480), ldexp1(-481)] {
            let (z, lo) = dl_mul(x, x);
            assert_eq!(lo.to_bits(), x.mul_add(x, -z).to_bits(), "{x:e}");
        }
        assert_eq!(checked, 200_000);
    }

    #[test]
    fn frexp_and_ldexp() {
        assert_eq!(frexp_exponent(1.0), 1);
        assert_eq!(frexp_exponent(0.5), 0);
        assert_eq!(frexp_exponent(0.75), 0);
        assert_eq!(frexp_exponent(8.0), 4);
        assert_eq!(ldexp1(-4), 0.0625);
        assert_eq!(ldexp1(3), 8.0);
    }
}
