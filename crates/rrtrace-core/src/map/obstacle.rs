//! Obstacle shapes as written in map files.

use super::{MapError, Validator};
use serde::Deserialize;
use std::ops::Range;
use toml::Spanned;

/// One obstacle. Touching an obstacle counts as collision (as in the tutorial).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "shape", rename_all = "lowercase")]
pub enum Obstacle {
    /// A disc.
    Circle {
        /// Centre.
        center: [f64; 2],
        /// Radius (> 0).
        radius: f64,
    },
    /// An axis-aligned rectangle.
    Rect {
        /// Lower-left corner.
        min: [f64; 2],
        /// Upper-right corner.
        max: [f64; 2],
    },
    /// A simple polygon (convex or not), vertices in order, either orientation.
    Polygon {
        /// At least three vertices.
        points: Vec<[f64; 2]>,
    },
    /// A zero-thickness wall from `a` to `b`.
    Segment {
        /// One end.
        a: [f64; 2],
        /// Other end.
        b: [f64; 2],
    },
}

/// The tutorial's `seg_hits_circle`, bit for bit: does segment `p`-`q` touch the disc?
pub fn segment_hits_circle(p: [f64; 2], q: [f64; 2], center: [f64; 2], radius: f64) -> bool {
    let ([x1, y1], [x2, y2], [cx, cy]) = (p, q, center);
    let (dx, dy) = (x2 - x1, y2 - y1);
    let l2 = dx * dx + dy * dy;
    let t = if l2 == 0.0 { 0.0 } else { (((cx - x1) * dx + (cy - y1) * dy) / l2).clamp(0.0, 1.0) };
    // Python's `x ** 2` on floats is exactly `x * x`.
    let (ex, ey) = (x1 + t * dx - cx, y1 + t * dy - cy);
    ex * ex + ey * ey <= radius * radius
}

fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Whether `p` lies on the closed segment `a`-`b`.
pub(crate) fn point_on_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> bool {
    orient(a, b, p) == 0.0
        && p[0] >= a[0].min(b[0])
        && p[0] <= a[0].max(b[0])
        && p[1] >= a[1].min(b[1])
        && p[1] <= a[1].max(b[1])
}

/// Whether `p` lies inside or on the border of the polygon (even-odd rule).
pub fn point_in_polygon(p: [f64; 2], pts: &[[f64; 2]]) -> bool {
    let n = pts.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (pts[i], pts[(i + 1) % n]);
        if point_on_segment(p, a, b) {
            return true;
        }
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    inside
}

impl Obstacle {
    /// The shape's name as written in map files.
    pub fn shape_name(&self) -> &'static str {
        match self {
            Obstacle::Circle { .. } => "circle",
            Obstacle::Rect { .. } => "rect",
            Obstacle::Polygon { .. } => "polygon",
            Obstacle::Segment { .. } => "segment",
        }
    }

    /// Whether a point lies inside the obstacle or on its border.
    pub fn contains_point(&self, p: [f64; 2]) -> bool {
        match self {
            Obstacle::Circle { center, radius } => segment_hits_circle(p, p, *center, *radius),
            Obstacle::Rect { min, max } => p[0] >= min[0] && p[0] <= max[0] && p[1] >= min[1] && p[1] <= max[1],
            Obstacle::Polygon { points } => point_in_polygon(p, points),
            Obstacle::Segment { a, b } => point_on_segment(p, *a, *b),
        }
    }

    /// Axis-aligned bounding box `(min, max)`.
    pub fn aabb(&self) -> ([f64; 2], [f64; 2]) {
        let of = |pts: &[[f64; 2]]| {
            let mut lo = [f64::INFINITY; 2];
            let mut hi = [f64::NEG_INFINITY; 2];
            for p in pts {
                for k in 0..2 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
            (lo, hi)
        };
        match self {
            Obstacle::Circle { center, radius } => {
                ([center[0] - radius, center[1] - radius], [center[0] + radius, center[1] + radius])
            }
            Obstacle::Rect { min, max } => (*min, *max),
            Obstacle::Polygon { points } => of(points),
            Obstacle::Segment { a, b } => of(&[*a, *b]),
        }
    }
}

impl Obstacle {
    /// The same shape translated by `d` (a moving obstacle at one of its offsets).
    pub fn translated(&self, d: [f64; 2]) -> Obstacle {
        let m = |p: &[f64; 2]| [p[0] + d[0], p[1] + d[1]];
        match self {
            Obstacle::Circle { center, radius } => Obstacle::Circle { center: m(center), radius: *radius },
            Obstacle::Rect { min, max } => Obstacle::Rect { min: m(min), max: m(max) },
            Obstacle::Polygon { points } => Obstacle::Polygon { points: points.iter().map(m).collect() },
            Obstacle::Segment { a, b } => Obstacle::Segment { a: m(a), b: m(b) },
        }
    }
}

/// An obstacle table as written; every field optional so errors can say which one is missing.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawObstacle {
    shape: Spanned<String>,
    center: Option<Spanned<[f64; 2]>>,
    radius: Option<Spanned<f64>>,
    min: Option<Spanned<[f64; 2]>>,
    max: Option<Spanned<[f64; 2]>>,
    points: Option<Spanned<Vec<Spanned<[f64; 2]>>>>,
    a: Option<Spanned<[f64; 2]>>,
    b: Option<Spanned<[f64; 2]>>,
    motion: Option<Spanned<Vec<Spanned<[f64; 3]>>>>,
    repeat: Option<Spanned<String>>,
}

impl RawObstacle {
    /// The obstacle's motion (`motion`, `repeat`), if it has one; `index` is its place in
    /// `obstacles`.
    pub(super) fn validate_motion(
        &self,
        v: &Validator<'_>,
        field: &str,
        index: usize,
    ) -> Result<Option<super::motion::Motion>, MapError> {
        use super::motion::{Motion, Repeat, MAX_KEYFRAMES};
        let Some(raw) = &self.motion else {
            if let Some(r) = &self.repeat {
                return v.err(r.span(), format!("{field}.repeat"), "only an obstacle with a `motion` repeats it");
            }
            return Ok(None);
        };
        let frames = raw.get_ref();
        if frames.len() < 2 || frames.len() > MAX_KEYFRAMES {
            return v.err(
                raw.span(),
                format!("{field}.motion"),
                format!("a motion has 2 to {MAX_KEYFRAMES} keyframes [t, dx, dy], got {}", frames.len()),
            );
        }
        let mut keyframes = Vec::with_capacity(frames.len());
        for (i, f) in frames.iter().enumerate() {
            let k = *f.get_ref();
            let at = format!("{field}.motion[{i}]");
            if !k.iter().all(|c| c.is_finite() && c.abs() <= super::MAX_COORDINATE) {
                return v.err(f.span(), at, format!("keyframe numbers must be finite, got {k:?}"));
            }
            if i == 0 && k != [0.0, 0.0, 0.0] {
                return v.err(
                    f.span(),
                    at,
                    format!("the first keyframe must be [0.0, 0.0, 0.0] (the shape as written is where it is at time 0), got {k:?}"),
                );
            }
            if let Some(prev) = keyframes.last().map(|p: &[f64; 3]| p[0]) {
                if k[0] <= prev {
                    return v.err(f.span(), at, format!("keyframe times must increase: {} follows {prev}", k[0]));
                }
            }
            keyframes.push(k);
        }
        let repeat = match &self.repeat {
            None => Repeat::Hold,
            Some(r) => Repeat::from_name(r.get_ref()).map_or_else(
                || {
                    v.err(
                        r.span(),
                        format!("{field}.repeat"),
                        format!("unknown repeat {:?}; expected \"hold\", \"loop\" or \"reverse\"", r.get_ref()),
                    )
                },
                Ok,
            )?,
        };
        Ok(Some(Motion { obstacle: index, keyframes, repeat }))
    }

    pub(super) fn validate(&self, v: &Validator<'_>, field: &str, span: Range<usize>) -> Result<Obstacle, MapError> {
        let present: [(&str, Option<Range<usize>>); 7] = [
            ("center", self.center.as_ref().map(|s| s.span())),
            ("radius", self.radius.as_ref().map(|s| s.span())),
            ("min", self.min.as_ref().map(|s| s.span())),
            ("max", self.max.as_ref().map(|s| s.span())),
            ("points", self.points.as_ref().map(|s| s.span())),
            ("a", self.a.as_ref().map(|s| s.span())),
            ("b", self.b.as_ref().map(|s| s.span())),
        ];
        let shape = self.shape.get_ref().as_str();
        let wanted: &[&str] = match shape {
            "circle" => &["center", "radius"],
            "rect" => &["min", "max"],
            "polygon" => &["points"],
            "segment" => &["a", "b"],
            other => {
                return v.err(
                    self.shape.span(),
                    format!("{field}.shape"),
                    format!("unknown shape {other:?}; expected one of \"circle\", \"rect\", \"polygon\", \"segment\""),
                )
            }
        };
        for (name, sp) in &present {
            match sp {
                Some(sp) if !wanted.contains(name) => {
                    return v.err(
                        sp.clone(),
                        format!("{field}.{name}"),
                        format!("not a field of a {shape} (it takes {})", wanted.join(", ")),
                    )
                }
                None if wanted.contains(name) => {
                    return v.err(span, format!("{field}.{name}"), format!("missing field `{name}` for a {shape}"))
                }
                _ => {}
            }
        }
        let pt = |p: &Option<Spanned<[f64; 2]>>, name: &str| match p {
            Some(p) => v.point(p, &format!("{field}.{name}")),
            None => v.err(span.clone(), format!("{field}.{name}"), "missing"),
        };
        match shape {
            "circle" => {
                let center = pt(&self.center, "center")?;
                let radius = match &self.radius {
                    Some(r) => v.positive(r, &format!("{field}.radius"))?,
                    None => return v.err(span, format!("{field}.radius"), "missing"),
                };
                Ok(Obstacle::Circle { center, radius })
            }
            "rect" => {
                let (min, max) = (pt(&self.min, "min")?, pt(&self.max, "max")?);
                if !(min[0] < max[0] && min[1] < max[1]) {
                    return v.err(
                        span,
                        format!("{field}.max"),
                        format!("rect is empty or inverted: min {min:?}, max {max:?}"),
                    );
                }
                Ok(Obstacle::Rect { min, max })
            }
            "polygon" => {
                let Some(raw) = &self.points else {
                    return v.err(span, format!("{field}.points"), "missing");
                };
                let points = raw
                    .get_ref()
                    .iter()
                    .enumerate()
                    .map(|(i, p)| v.point(p, &format!("{field}.points[{i}]")))
                    .collect::<Result<Vec<_>, _>>()?;
                if points.len() < 3 {
                    return v.err(
                        raw.span(),
                        format!("{field}.points"),
                        format!("a polygon needs at least 3 points, got {}", points.len()),
                    );
                }
                if points.len() > super::MAX_POLYGON_POINTS {
                    return v.err(
                        raw.span(),
                        format!("{field}.points"),
                        format!(
                            "a polygon may have at most {} points, got {}",
                            super::MAX_POLYGON_POINTS,
                            points.len()
                        ),
                    );
                }
                if let Some((i, j)) = self_intersection(&points) {
                    return v.err(
                        raw.span(),
                        format!("{field}.points"),
                        format!(
                            "polygon is self-intersecting: edge {i} ({:?} to {:?}) meets edge {j} ({:?} to {:?}); \
                             list the vertices in boundary order, or split it into simple polygons",
                            points[i],
                            points[(i + 1) % points.len()],
                            points[j],
                            points[(j + 1) % points.len()]
                        ),
                    );
                }
                let area2: f64 = (0..points.len())
                    .map(|i| {
                        let (a, b) = (points[i], points[(i + 1) % points.len()]);
                        a[0] * b[1] - a[1] * b[0]
                    })
                    .sum();
                if area2 == 0.0 {
                    return v.err(raw.span(), format!("{field}.points"), "polygon has zero area");
                }
                Ok(Obstacle::Polygon { points })
            }
            _ => {
                let (a, b) = (pt(&self.a, "a")?, pt(&self.b, "b")?);
                if a == b {
                    return v.err(span, format!("{field}.b"), "segment has zero length");
                }
                Ok(Obstacle::Segment { a, b })
            }
        }
    }
}

/// The first pair of polygon edges (i < j, edge k from vertex k to k + 1) that meet other than
/// at the vertex adjacent edges share; a repeated vertex counts (its zero-length edge meets both
/// neighbours). `None` for a simple polygon.
pub(crate) fn self_intersection(points: &[[f64; 2]]) -> Option<(usize, usize)> {
    let n = points.len();
    let edge = |k: usize| (points[k], points[(k + 1) % n]);
    if let Some(k) = (0..n).find(|&k| edge(k).0 == edge(k).1) {
        return Some((k, (k + 1) % n));
    }
    for i in 0..n {
        for j in i + 1..n {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            if adjacent {
                // Neighbours share a vertex; they overlap only if they fold back along each other.
                let (a, b) = edge(i);
                let (c, d) = edge(j);
                let (p, q, r) = if j == i + 1 { (a, b, d) } else { (b, a, c) };
                if orient(p, q, r) == 0.0 && dot_sub(q, p, r) > 0.0 {
                    return Some((i, j));
                }
                continue;
            }
            let ((a, b), (c, d)) = (edge(i), edge(j));
            if segments_meet(a, b, c, d) {
                return Some((i, j));
            }
        }
    }
    None
}

/// (p - q) . (r - q): positive when p and r lie on the same side of the shared vertex q.
fn dot_sub(q: [f64; 2], p: [f64; 2], r: [f64; 2]) -> f64 {
    (p[0] - q[0]) * (r[0] - q[0]) + (p[1] - q[1]) * (r[1] - q[1])
}

/// Whether closed segments ab and cd share a point.
fn segments_meet(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let (o1, o2, o3, o4) = (orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b));
    if ((o1 > 0.0 && o2 < 0.0) || (o1 < 0.0 && o2 > 0.0)) && ((o3 > 0.0 && o4 < 0.0) || (o3 < 0.0 && o4 > 0.0)) {
        return true;
    }
    point_on_segment(c, a, b) || point_on_segment(d, a, b) || point_on_segment(a, c, d) || point_on_segment(b, c, d)
}

#[cfg(test)]
mod tests {
    use super::Obstacle;

    #[test]
    fn translation_moves_every_point() {
        let o = Obstacle::Rect { min: [0.0, 0.0], max: [1.0, 1.0] }.translated([2.0, 3.0]);
        assert_eq!(o, Obstacle::Rect { min: [2.0, 3.0], max: [3.0, 4.0] });
    }

    use super::self_intersection;

    #[test]
    fn finds_crossing_touching_and_folded_edges() {
        // A bow tie: edges 0 and 2 cross.
        assert_eq!(self_intersection(&[[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 2.0]]), Some((0, 2)));
        // Simple polygons, convex and not.
        assert_eq!(self_intersection(&[[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]), None);
        assert_eq!(self_intersection(&[[0.0, 6.0], [4.0, 6.0], [4.0, 9.0], [2.0, 7.0], [0.0, 9.0]]), None);
        // A vertex touching a non-adjacent edge.
        assert!(self_intersection(&[[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [2.0, 0.0], [0.0, 4.0]]).is_some());
        // A repeated vertex, and a spike folding back along its neighbour.
        assert!(self_intersection(&[[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]]).is_some());
        assert!(self_intersection(&[[0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [0.0, 1.0]]).is_some());
    }
}
