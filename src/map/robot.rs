//! The robot a map names (`[robot]`), and its workspace geometry: the footprint of a rigid
//! body at a pose, and the links of a planar arm by forward kinematics.

use super::{MapError, Validator, MAX_POLYGON_POINTS};
use serde::Deserialize;
use std::f64::consts::PI;
use std::ops::Range;
use toml::Spanned;

/// The most links an arm may have.
pub const MAX_ARM_LINKS: usize = 32;

/// Which robot moves, and its shape. A map without `[robot]` has a point robot.
#[derive(Debug, Clone, PartialEq, serde::Serialize, Default)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum RobotSpec {
    /// A point: configurations `[x, y]`.
    #[default]
    Point,
    /// A disc of `radius` (translation only): configurations `[x, y]`.
    Disk {
        /// Radius (> 0).
        radius: f64,
    },
    /// A rigid polygon in SE(2): configurations `[x, y, theta]`.
    Polygon {
        /// The footprint's vertices in the robot frame (the reference point is the origin).
        points: Vec<[f64; 2]>,
    },
    /// A planar serial chain: configurations are one angle per joint.
    Arm(ArmSpec),
}

/// A planar serial arm: joint `i` sits at the end of link `i - 1` (joint 0 at `base`), and
/// its angle is relative to the previous link (0 along +x for the first).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ArmSpec {
    /// Where joint 0 sits in the workspace.
    pub base: [f64; 2],
    /// Link lengths (> 0).
    pub links: Vec<f64>,
    /// Half-thickness of each link (0: links are segments).
    pub link_radius: f64,
    /// Whether non-adjacent links may not touch.
    pub self_collision: bool,
    /// Optional joint limits `[lo, hi]` within (-pi, pi]; without limits angles wrap.
    pub limits: Option<Vec<[f64; 2]>>,
}

impl ArmSpec {
    /// Joint positions `base, j1, ..., end effector` for joint angles `q` (forward kinematics).
    pub fn joint_positions(&self, q: &[f64]) -> Vec<[f64; 2]> {
        let mut out = Vec::with_capacity(self.links.len() + 1);
        let (mut p, mut heading) = (self.base, 0.0f64);
        out.push(p);
        for (l, a) in self.links.iter().zip(q) {
            heading += a;
            let (s, c) = crate::angle::sin_cos(heading);
            p = [p[0] + l * c, p[1] + l * s];
            out.push(p);
        }
        out
    }

    /// The reach of the arm beyond joint `i`: the farthest any point of links `i..` can be
    /// from joint `i` (the sum of their lengths, plus the link radius).
    pub fn reach_from(&self, i: usize) -> f64 {
        self.links[i.min(self.links.len())..].iter().sum::<f64>() + self.link_radius
    }

    /// The limits of joint `i`, if any.
    pub fn limit(&self, i: usize) -> Option<[f64; 2]> {
        self.limits.as_ref().and_then(|l| l.get(i).copied())
    }
}

impl RobotSpec {
    /// `point`, `disk`, `polygon` or `arm`.
    pub fn kind(&self) -> &'static str {
        match self {
            RobotSpec::Point => "point",
            RobotSpec::Disk { .. } => "disk",
            RobotSpec::Polygon { .. } => "polygon",
            RobotSpec::Arm(_) => "arm",
        }
    }

    /// Number of coordinates of a configuration.
    pub fn dimension(&self) -> usize {
        match self {
            RobotSpec::Point | RobotSpec::Disk { .. } => 2,
            RobotSpec::Polygon { .. } => 3,
            RobotSpec::Arm(a) => a.links.len(),
        }
    }

    /// What a configuration is written as, for messages.
    pub fn configuration_form(&self) -> String {
        match self {
            RobotSpec::Point | RobotSpec::Disk { .. } => "[x, y]".into(),
            RobotSpec::Polygon { .. } => "[x, y, theta]".into(),
            RobotSpec::Arm(a) => format!("{} joint angles", a.links.len()),
        }
    }

    /// The farthest any point of the footprint is from its reference point (0 for a point; for
    /// an arm, its full reach).
    pub fn radius(&self) -> f64 {
        match self {
            RobotSpec::Point => 0.0,
            RobotSpec::Disk { radius } => *radius,
            RobotSpec::Polygon { points } => points.iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max),
            RobotSpec::Arm(a) => a.reach_from(0),
        }
    }

    /// The footprint polygon at pose `[x, y, theta]` (polygon robots).
    pub fn footprint_at(points: &[[f64; 2]], pose: &[f64]) -> Vec<[f64; 2]> {
        let (s, c) = crate::angle::sin_cos(pose.get(2).copied().unwrap_or(0.0));
        let (x, y) = (pose.first().copied().unwrap_or(0.0), pose.get(1).copied().unwrap_or(0.0));
        points.iter().map(|p| [x + c * p[0] - s * p[1], y + s * p[0] + c * p[1]]).collect()
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRobot {
    kind: Spanned<String>,
    radius: Option<Spanned<f64>>,
    points: Option<Spanned<Vec<[f64; 2]>>>,
    base: Option<Spanned<[f64; 2]>>,
    links: Option<Spanned<Vec<f64>>>,
    link_radius: Option<Spanned<f64>>,
    self_collision: Option<bool>,
    limits: Option<Spanned<Vec<[f64; 2]>>>,
}

impl RawRobot {
    pub(super) fn validate(&self, v: &Validator<'_>, span: Range<usize>) -> Result<RobotSpec, MapError> {
        let kind = self.kind.get_ref().as_str();
        let unused = |name: &str, present: bool| -> Result<(), MapError> {
            if present {
                return v.err(span.clone(), format!("robot.{name}"), format!("is not used by a {kind} robot"));
            }
            Ok(())
        };
        match kind {
            "point" | "disk" | "polygon" => {
                unused("base", self.base.is_some())?;
                unused("links", self.links.is_some())?;
                unused("link_radius", self.link_radius.is_some())?;
                unused("self_collision", self.self_collision.is_some())?;
                unused("limits", self.limits.is_some())?;
            }
            _ => {}
        }
        match kind {
            "point" => {
                unused("radius", self.radius.is_some())?;
                unused("points", self.points.is_some())?;
                Ok(RobotSpec::Point)
            }
            "disk" => {
                unused("points", self.points.is_some())?;
                let Some(r) = &self.radius else { return v.err(span, "robot.radius", "a disk robot needs `radius`") };
                Ok(RobotSpec::Disk { radius: v.positive(r, "robot.radius")? })
            }
            "polygon" => {
                unused("radius", self.radius.is_some())?;
                let Some(p) = &self.points else {
                    return v.err(span, "robot.points", "a polygon robot needs `points` (its footprint)");
                };
                let points = p.get_ref();
                if points.len() < 3 || points.len() > MAX_POLYGON_POINTS {
                    return v.err(
                        p.span(),
                        "robot.points",
                        format!("a footprint needs 3 to {MAX_POLYGON_POINTS} vertices, got {}", points.len()),
                    );
                }
                for (i, q) in points.iter().enumerate() {
                    if !q.iter().all(|c| c.is_finite() && c.abs() <= 1e6) {
                        return v.err(
                            p.span(),
                            format!("robot.points[{i}]"),
                            format!("must be finite numbers within ±1e6, got {q:?}"),
                        );
                    }
                }
                if let Some((i, j)) = super::obstacle::self_intersection(points) {
                    return v.err(p.span(), "robot.points", format!("the footprint's edges {i} and {j} cross"));
                }
                if !is_convex(points) {
                    return v.err(
                        p.span(),
                        "robot.points",
                        "the footprint must be convex (split a non-convex robot into convex parts: not supported yet)",
                    );
                }
                let area: f64 = (0..points.len())
                    .map(|i| {
                        let (a, b) = (points[i], points[(i + 1) % points.len()]);
                        a[0] * b[1] - b[0] * a[1]
                    })
                    .sum();
                if area == 0.0 {
                    return v.err(p.span(), "robot.points", "the footprint has zero area");
                }
                // The collision checker builds the footprint as parry's convex hull: a polygon
                // it cannot build (too thin to have a hull) is refused here, not later.
                let verts: Vec<parry2d_f64::math::Vector> =
                    points.iter().map(|q| parry2d_f64::math::Vector::new(q[0], q[1])).collect();
                if parry2d_f64::shape::ConvexPolygon::from_convex_hull(&verts).is_none() {
                    return v.err(p.span(), "robot.points", "the footprint is too thin to have a convex hull");
                }
                Ok(RobotSpec::Polygon { points: points.clone() })
            }
            "arm" => {
                unused("radius", self.radius.is_some())?;
                unused("points", self.points.is_some())?;
                let Some(base) = &self.base else { return v.err(span, "robot.base", "an arm needs `base = [x, y]`") };
                let base = v.point(base, "robot.base")?;
                let Some(links) = &self.links else {
                    return v.err(span, "robot.links", "an arm needs `links = [l1, l2, ...]`");
                };
                let lens = links.get_ref();
                if lens.is_empty() || lens.len() > MAX_ARM_LINKS {
                    return v.err(
                        links.span(),
                        "robot.links",
                        format!("an arm needs 1 to {MAX_ARM_LINKS} links, got {}", lens.len()),
                    );
                }
                for (i, l) in lens.iter().enumerate() {
                    if !(l.is_finite() && *l > 0.0 && *l <= 1e6) {
                        return v.err(
                            links.span(),
                            format!("robot.links[{i}]"),
                            format!("must be in (0, 1e6], got {l}"),
                        );
                    }
                }
                let link_radius = match &self.link_radius {
                    Some(r) if *r.get_ref() == 0.0 => 0.0,
                    Some(r) => v.positive(r, "robot.link_radius")?,
                    None => 0.0,
                };
                let limits = match &self.limits {
                    None => None,
                    Some(l) => {
                        if l.get_ref().len() != lens.len() {
                            return v.err(
                                l.span(),
                                "robot.limits",
                                format!("needs one [lo, hi] per joint ({}), got {}", lens.len(), l.get_ref().len()),
                            );
                        }
                        for (i, [lo, hi]) in l.get_ref().iter().enumerate() {
                            if !(lo.is_finite() && hi.is_finite() && -PI <= *lo && lo < hi && *hi <= PI) {
                                return v.err(
                                    l.span(),
                                    format!("robot.limits[{i}]"),
                                    format!("must satisfy -pi <= lo < hi <= pi, got [{lo}, {hi}]"),
                                );
                            }
                        }
                        Some(l.get_ref().clone())
                    }
                };
                Ok(RobotSpec::Arm(ArmSpec {
                    base,
                    links: lens.clone(),
                    link_radius,
                    self_collision: self.self_collision.unwrap_or(true),
                    limits,
                }))
            }
            other => v.err(
                self.kind.span(),
                "robot.kind",
                format!("unknown robot kind {other:?} (expected point, disk, polygon or arm)"),
            ),
        }
    }
}

/// Whether the polygon turns the same way at every vertex (collinear vertices allowed).
pub(crate) fn is_convex(points: &[[f64; 2]]) -> bool {
    let n = points.len();
    let mut sign = 0.0f64;
    for i in 0..n {
        let (a, b, c) = (points[i], points[(i + 1) % n], points[(i + 2) % n]);
        let cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]);
        if cross != 0.0 {
            if sign != 0.0 && cross.signum() != sign {
                return false;
            }
            sign = cross.signum();
        }
    }
    true
}
