//! Closed-form distances between a segment and the obstacle primitives, for the queries an
//! arm makes by the thousand per edge (one per link per checked state): no allocation, no
//! dynamic dispatch, no iteration. Property-tested against parry's general queries.

use crate::map::obstacle_geometry::point_in_polygon;

type P = [f64; 2];

fn sub(a: P, b: P) -> P {
    [a[0] - b[0], a[1] - b[1]]
}

fn dot(a: P, b: P) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn cross(a: P, b: P) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// The squared distance from `p` to the segment `a`-`b`.
fn point_segment_distance2(p: P, a: P, b: P) -> f64 {
    let ab = sub(b, a);
    let l2 = dot(ab, ab);
    let t = if l2 > 0.0 { (dot(sub(p, a), ab) / l2).clamp(0.0, 1.0) } else { 0.0 };
    let d = sub(p, [a[0] + t * ab[0], a[1] + t * ab[1]]);
    dot(d, d)
}

/// The distance from `p` to the segment `a`-`b`.
pub fn point_segment_distance(p: P, a: P, b: P) -> f64 {
    point_segment_distance2(p, a, b).sqrt()
}

/// Whether the closed segments `a`-`b` and `c`-`d` share a point (touching counts).
pub fn segments_intersect(a: P, b: P, c: P, d: P) -> bool {
    let (d1, d2) = (cross(sub(b, a), sub(c, a)), cross(sub(b, a), sub(d, a)));
    let (d3, d4) = (cross(sub(d, c), sub(a, c)), cross(sub(d, c), sub(b, c)));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
        return true;
    }
    // Collinear or touching cases: an endpoint on the other segment.
    let on = |p: P, q: P, r: P, o: f64| o == 0.0 && point_segment_distance2(r, p, q) == 0.0;
    on(a, b, c, d1) || on(a, b, d, d2) || on(c, d, a, d3) || on(c, d, b, d4)
}

/// The distance between the segments `a`-`b` and `c`-`d` (0 when they meet).
pub fn segment_segment_distance(a: P, b: P, c: P, d: P) -> f64 {
    if segments_intersect(a, b, c, d) {
        return 0.0;
    }
    point_segment_distance2(a, c, d)
        .min(point_segment_distance2(b, c, d))
        .min(point_segment_distance2(c, a, b))
        .min(point_segment_distance2(d, a, b))
        .sqrt()
}

/// The distance from the segment `a`-`b` to the filled polygon `points` (convex or not; 0 when
/// the segment meets or lies inside it).
pub fn segment_polygon_distance(a: P, b: P, points: &[P]) -> f64 {
    if points.is_empty() {
        return f64::INFINITY;
    }
    if point_in_polygon(a, points) || point_in_polygon(b, points) {
        return 0.0;
    }
    let n = points.len();
    let mut best = f64::INFINITY;
    for i in 0..n {
        best = best.min(segment_segment_distance(a, b, points[i], points[(i + 1) % n]));
        if best == 0.0 {
            break;
        }
    }
    best
}

/// The distance from the segment `a`-`b` to the filled disc at `center` of `radius`.
pub fn segment_disc_distance(a: P, b: P, center: P, radius: f64) -> f64 {
    (point_segment_distance(center, a, b) - radius).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{ChaChaSource, PlannerRng};
    use parry2d_f64::math::{Pose, Vector};
    use parry2d_f64::shape::{Ball, ConvexPolygon, Segment};

    fn v(p: P) -> Vector {
        Vector::new(p[0], p[1])
    }

    #[test]
    fn closed_forms_agree_with_parry() {
        let mut rng = ChaChaSource::new(7);
        let pt = |rng: &mut ChaChaSource| [rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0)];
        for _ in 0..20_000 {
            let (a, b, c, d) = (pt(&mut rng), pt(&mut rng), pt(&mut rng), pt(&mut rng));
            let (s1, s2) = (Segment::new(v(a), v(b)), Segment::new(v(c), v(d)));
            let want = parry2d_f64::query::distance(&Pose::IDENTITY, &s1, &Pose::IDENTITY, &s2).unwrap().distance;
            let got = segment_segment_distance(a, b, c, d);
            assert!((got - want).abs() < 1e-9, "{a:?}-{b:?} to {c:?}-{d:?}: {got} vs parry {want}");
            let r = rng.uniform(0.01, 1.0);
            let want = parry2d_f64::query::distance(&Pose::IDENTITY, &s1, &Pose::from_translation(v(c)), &Ball::new(r))
                .unwrap()
                .distance
                .max(0.0);
            assert!((segment_disc_distance(a, b, c, r) - want).abs() < 1e-9);
            let square = [c, [c[0] + 0.5, c[1]], [c[0] + 0.5, c[1] + 0.4], [c[0], c[1] + 0.4]];
            let poly = ConvexPolygon::from_convex_hull(&square.map(v)).unwrap();
            let want =
                parry2d_f64::query::distance(&Pose::IDENTITY, &s1, &Pose::IDENTITY, &poly).unwrap().distance.max(0.0);
            assert!((segment_polygon_distance(a, b, &square) - want).abs() < 1e-9, "{a:?}-{b:?} to {square:?}");
        }
    }

    #[test]
    fn touching_and_collinear_segments_meet() {
        assert!(segments_intersect([0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.0, 1.0]));
        assert!(segments_intersect([0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [3.0, 0.0]));
        assert!(!segments_intersect([0.0, 0.0], [1.0, 0.0], [1.5, 0.0], [3.0, 0.0]));
        assert_eq!(segment_segment_distance([0.0, 0.0], [1.0, 0.0], [1.5, 0.0], [3.0, 0.0]), 0.5);
        // A segment wholly inside a polygon is at distance 0.
        let square = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]];
        assert_eq!(segment_polygon_distance([1.0, 1.0], [2.0, 2.0], &square), 0.0);
    }
}
