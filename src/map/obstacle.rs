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
pub(crate) fn point_in_polygon(p: [f64; 2], pts: &[[f64; 2]]) -> bool {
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
}

impl RawObstacle {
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
