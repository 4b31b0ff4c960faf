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
    /// A car (kinematic bicycle): states `[x, y, theta, v]` of its rear axle's centre.
    Car(CarSpec),
}

/// A car-like robot: a rectangle whose reference point is the middle of the rear axle,
/// moving by the kinematic bicycle model (`x' = v cos theta`, `y' = v sin theta`,
/// `theta' = v tan(steer) / wheelbase`, `v' = accel`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CarSpec {
    /// Body length, bumper to bumper.
    pub length: f64,
    /// Body width.
    pub width: f64,
    /// Distance from the rear bumper to the rear axle (default: `(length - wheelbase) / 2`).
    pub rear_overhang: f64,
    /// Distance between the axles.
    pub wheelbase: f64,
    /// Largest steering angle, radians, in (0, pi/2).
    pub max_steer: f64,
    /// Lowest speed (negative: the car can reverse).
    pub v_min: f64,
    /// Highest speed.
    pub v_max: f64,
    /// Largest acceleration magnitude.
    pub max_accel: f64,
    /// Integration step of the simulation (fixed-step RK4), seconds.
    pub dt: f64,
    /// The goal region's heading tolerance, radians.
    pub heading_tolerance: f64,
    /// The goal region's speed tolerance.
    pub speed_tolerance: f64,
}

impl CarSpec {
    /// The footprint in the car's frame (x forward from the rear axle).
    pub fn footprint(&self) -> Vec<[f64; 2]> {
        let (back, front, half) = (-self.rear_overhang, self.length - self.rear_overhang, self.width / 2.0);
        vec![[back, -half], [front, -half], [front, half], [back, half]]
    }

    /// The smallest turning radius of the rear axle's centre: `wheelbase / tan(max_steer)`.
    pub fn turning_radius(&self) -> f64 {
        self.wheelbase / self.max_steer.tan()
    }

    /// Whether the car can drive backwards (`v_min < 0`).
    pub fn reverses(&self) -> bool {
        self.v_min < 0.0
    }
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
            RobotSpec::Car(_) => "car",
        }
    }

    /// Number of coordinates of a configuration.
    pub fn dimension(&self) -> usize {
        match self {
            RobotSpec::Point | RobotSpec::Disk { .. } => 2,
            RobotSpec::Polygon { .. } => 3,
            RobotSpec::Arm(a) => a.links.len(),
            RobotSpec::Car(_) => 4,
        }
    }

    /// What a configuration is written as, for messages.
    pub fn configuration_form(&self) -> String {
        match self {
            RobotSpec::Point | RobotSpec::Disk { .. } => "[x, y]".into(),
            RobotSpec::Polygon { .. } => "[x, y, theta]".into(),
            RobotSpec::Arm(a) => format!("{} joint angles", a.links.len()),
            RobotSpec::Car(_) => "[x, y, theta, v]".into(),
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
            RobotSpec::Car(c) => c.footprint().iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max),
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
    length: Option<Spanned<f64>>,
    width: Option<Spanned<f64>>,
    rear_overhang: Option<Spanned<f64>>,
    wheelbase: Option<Spanned<f64>>,
    max_steer: Option<Spanned<f64>>,
    v_min: Option<Spanned<f64>>,
    v_max: Option<Spanned<f64>>,
    max_accel: Option<Spanned<f64>>,
    dt: Option<Spanned<f64>>,
    heading_tolerance: Option<Spanned<f64>>,
    speed_tolerance: Option<Spanned<f64>>,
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
        if kind != "car" {
            for (name, present) in [
                ("length", self.length.is_some()),
                ("width", self.width.is_some()),
                ("rear_overhang", self.rear_overhang.is_some()),
                ("wheelbase", self.wheelbase.is_some()),
                ("max_steer", self.max_steer.is_some()),
                ("v_min", self.v_min.is_some()),
                ("v_max", self.v_max.is_some()),
                ("max_accel", self.max_accel.is_some()),
                ("dt", self.dt.is_some()),
                ("heading_tolerance", self.heading_tolerance.is_some()),
                ("speed_tolerance", self.speed_tolerance.is_some()),
            ] {
                unused(name, present)?;
            }
        }
        match kind {
            "point" | "disk" | "polygon" | "car" => {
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
                self.polygon(v, span)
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
            "car" => {
                unused("radius", self.radius.is_some())?;
                unused("points", self.points.is_some())?;
                self.car(v, span)
            }
            other => v.err(
                self.kind.span(),
                "robot.kind",
                format!("unknown robot kind {other:?} (expected point, disk, polygon, arm or car)"),
            ),
        }
    }
}

impl RawRobot {
    /// A polygon robot's footprint: 3 to [`MAX_POLYGON_POINTS`] finite vertices, simple,
    /// convex, with area and a convex hull parry can build.
    fn polygon(&self, v: &Validator<'_>, span: Range<usize>) -> Result<RobotSpec, MapError> {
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
}

impl RawRobot {
    fn car(&self, v: &Validator<'_>, span: Range<usize>) -> Result<RobotSpec, MapError> {
        let need = |x: &Option<Spanned<f64>>, name: &str, what: &str| -> Result<f64, MapError> {
            match x {
                Some(x) => v.positive(x, &format!("robot.{name}")),
                None => v.err(span.clone(), format!("robot.{name}"), format!("a car needs `{name}` ({what})")),
            }
        };
        let length = need(&self.length, "length", "body length")?;
        let width = need(&self.width, "width", "body width")?;
        let wheelbase = need(&self.wheelbase, "wheelbase", "distance between the axles")?;
        let max_steer = need(&self.max_steer, "max_steer", "largest steering angle, radians")?;
        let v_max = need(&self.v_max, "v_max", "highest speed")?;
        let max_accel = need(&self.max_accel, "max_accel", "largest acceleration")?;
        let finite = |x: &Option<Spanned<f64>>, name: &str, default: f64| -> Result<(f64, Range<usize>), MapError> {
            match x {
                Some(x) if x.get_ref().is_finite() && x.get_ref().abs() <= 1e6 => Ok((*x.get_ref(), x.span())),
                Some(x) => {
                    v.err(x.span(), format!("robot.{name}"), format!("must be a finite number, got {}", x.get_ref()))
                }
                None => Ok((default, span.clone())),
            }
        };
        let (v_min, v_min_span) = finite(&self.v_min, "v_min", 0.0)?;
        if v_min >= v_max {
            return v.err(v_min_span, "robot.v_min", format!("must be below v_max ({v_max}), got {v_min}"));
        }
        if max_steer >= 1.5 {
            return v.err(span, "robot.max_steer", format!("must be below 1.5 rad (86 degrees), got {max_steer}"));
        }
        if length > 1e6 || width > 1e6 || wheelbase > length {
            return v.err(
                span,
                "robot.wheelbase",
                format!("must fit in the body: wheelbase {wheelbase} is longer than the length {length}"),
            );
        }
        let (rear_overhang, ro_span) = finite(&self.rear_overhang, "rear_overhang", (length - wheelbase) / 2.0)?;
        if !(0.0..=length).contains(&rear_overhang) {
            return v.err(ro_span, "robot.rear_overhang", format!("must lie in [0, length], got {rear_overhang}"));
        }
        // The checker builds the rectangle as parry's convex hull: one too thin to have a hull
        // (a width of 1e-300) is refused here, not later.
        let half = width / 2.0;
        let corners = [
            [-rear_overhang, -half],
            [length - rear_overhang, -half],
            [length - rear_overhang, half],
            [-rear_overhang, half],
        ];
        let verts: Vec<parry2d_f64::math::Vector> =
            corners.iter().map(|q| parry2d_f64::math::Vector::new(q[0], q[1])).collect();
        if parry2d_f64::shape::ConvexPolygon::from_convex_hull(&verts).is_none() {
            return v.err(span, "robot.width", "the car's rectangle is too thin to have a convex hull");
        }
        let dt = match &self.dt {
            Some(x) => v.positive(x, "robot.dt")?,
            None => 0.05,
        };
        if dt > 10.0 {
            return v.err(span, "robot.dt", format!("must be at most 10 s, got {dt}"));
        }
        let heading_tolerance = match &self.heading_tolerance {
            Some(x) => v.positive(x, "robot.heading_tolerance")?,
            None => 0.3,
        };
        let speed_tolerance = match &self.speed_tolerance {
            Some(x) => v.positive(x, "robot.speed_tolerance")?,
            None => v_max - v_min,
        };
        Ok(RobotSpec::Car(CarSpec {
            length,
            width,
            rear_overhang,
            wheelbase,
            max_steer,
            v_min,
            v_max,
            max_accel,
            dt,
            heading_tolerance,
            speed_tolerance,
        }))
    }
}

/// Whether the polygon turns the same way at every vertex (collinear vertices allowed).
pub fn is_convex(points: &[[f64; 2]]) -> bool {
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
