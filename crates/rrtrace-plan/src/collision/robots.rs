//! Robots with a body: a disk, a rigid polygon in SE(2) and a planar arm, plus the checker
//! that turns any body into a [`MotionChecker`] with a chosen edge check.
//!
//! **Certified edge checks** (the default) never accept a motion that touches an obstacle.
//! A point's and a disk's straight motions are tested exactly (the segment, or the capsule the
//! disk sweeps). Other bodies use conservative advancement: at parameter `t` of the local path
//! the body's clearance `c` (its exact distance to the nearest obstacle, from parry) is measured;
//! no point of the body moves farther than `M * dt` while the parameter advances by `dt`
//! ([`Body::sweep_bound`] is `M`), so the body cannot touch anything before `t + c / M`, and the
//! check jumps there. A clearance below [`CONTACT_TOLERANCE`], or more than
//! [`MAX_ADVANCEMENT_STEPS`] steps, counts as a collision: the check may reject a free motion
//! that grazes an obstacle, never accept one that touches it.

use super::{Collision, MotionChecker, ObstacleWorld, PointRobot};
use crate::map::{ArmSpec, Obstacle};
use crate::space::StateSpace;
use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::shape::{Ball, Capsule, ConvexPolygon};

/// Clearance at or below which a body counts as touching (conservative advancement).
pub const CONTACT_TOLERANCE: f64 = 1e-9;

/// Steps after which conservative advancement gives up and reports a collision.
pub const MAX_ADVANCEMENT_STEPS: usize = 10_000;

/// Clearances reported along a path are measured up to this far (workspace units); a farther
/// obstacle reports this.
pub const CLEARANCE_CUTOFF: f64 = 1e3;

/// The most states a discrete or derived check looks at on one edge (a resolution or an
/// obstacle feature from a file cannot make one edge check take unbounded time).
pub const MAX_DISCRETE_STEPS: f64 = 100_000.0;

/// A robot's geometry at a configuration, as the checkers need it.
pub trait Body<Q> {
    /// The first thing the body touches at `q` (lowest obstacle id; `obstacle: None` for a
    /// self-collision), with the body's reference point as the contact; `None` if free.
    fn collision_at(&self, q: &Q) -> Option<Collision>;
    /// Whether the body is free at `q`.
    fn free_at(&self, q: &Q) -> bool {
        self.collision_at(q).is_none()
    }
    /// A lower bound on how far any point of the body can move from `q` before it touches an
    /// obstacle (or, for self-collision, another link), when below `cutoff`; else `cutoff`.
    /// With the obstacle it was measured to (`None`: another link, or nothing within `cutoff`).
    fn clearance(&self, q: &Q, cutoff: f64) -> (f64, Option<u32>);
    /// An upper bound on how far any point of the body moves along the local path `a`-`b`.
    fn sweep_bound(&self, a: &Q, b: &Q) -> f64;
    /// One step of conservative advancement at `q`, the state at parameter `t` of the local
    /// path `a`-`b`: how far the parameter can advance before the body can touch anything,
    /// the clearance it was measured from (at or below [`CONTACT_TOLERANCE`]: touching) and
    /// the obstacle nearest. The default divides the whole body's clearance by its sweep
    /// bound; bodies with parts that move at different speeds (an arm) do better per part.
    fn safe_step(&self, q: &Q, a: &Q, b: &Q, t: f64) -> (f64, f64, Option<u32>) {
        let m = self.sweep_bound(a, b);
        let (c, near) = self.clearance(q, m * (1.0 - t) + 1.0);
        (if m > 0.0 { c / m } else { f64::INFINITY }, c, near)
    }
    /// The body's thickness: the smallest width any of its parts has (0 for a point or a
    /// chain of segments). Used to derive a check resolution.
    fn thickness(&self) -> f64;
    /// An exact test of the straight motion `a`-`b`, when the body has one.
    fn exact_motion_free(&self, _a: &Q, _b: &Q) -> Option<bool> {
        None
    }
    /// The exact first collision of the motion `a`-`b`, when the body has one.
    fn exact_first_collision(&self, _a: &Q, _b: &Q) -> Option<Option<Collision>> {
        None
    }
    /// The exact smallest clearance along the motion `a`-`b` (below `cutoff`; else
    /// `cutoff`), when the body has one.
    fn exact_motion_clearance(&self, _a: &Q, _b: &Q, _cutoff: f64) -> Option<f64> {
        None
    }
    /// The body's own certified check of the motion `a`-`b`, when it has one better than
    /// conservative advancement (an arm's per-link bisection): `Some(None)` when free, else
    /// `Some(Some((t, obstacle)))`, a parameter it could not certify (touching there, or
    /// too close to tell). With `earliest`, the earliest such parameter it can find, for an
    /// explanation (slower).
    fn certified_motion(&self, _a: &Q, _b: &Q, _earliest: bool) -> Option<Option<(f64, Option<u32>)>> {
        None
    }
}

fn v(p: [f64; 2]) -> Vector {
    Vector::new(p[0], p[1])
}

impl Body<[f64; 2]> for PointRobot<'_> {
    fn collision_at(&self, q: &[f64; 2]) -> Option<Collision> {
        self.world.segment_first_hit(*q, *q).map(|c| Collision { contact: Some(*q), ..c })
    }
    fn free_at(&self, q: &[f64; 2]) -> bool {
        self.world.segment_free(*q, *q)
    }
    fn clearance(&self, q: &[f64; 2], cutoff: f64) -> (f64, Option<u32>) {
        self.world.shape_clearance(&Ball::new(0.0), &Pose::from_translation(v(*q)), *q, cutoff)
    }
    fn sweep_bound(&self, a: &[f64; 2], b: &[f64; 2]) -> f64 {
        (b[0] - a[0]).hypot(b[1] - a[1])
    }
    fn thickness(&self) -> f64 {
        0.0
    }
    fn exact_motion_free(&self, a: &[f64; 2], b: &[f64; 2]) -> Option<bool> {
        Some(self.world.segment_free(*a, *b))
    }
    fn exact_first_collision(&self, a: &[f64; 2], b: &[f64; 2]) -> Option<Option<Collision>> {
        Some(self.world.segment_first_hit(*a, *b))
    }
    fn exact_motion_clearance(&self, a: &[f64; 2], b: &[f64; 2], cutoff: f64) -> Option<f64> {
        let segment = Capsule::new(v(*a), v(*b), 0.0);
        Some(self.world.shape_clearance(&segment, &Pose::IDENTITY, *a, cutoff).0)
    }
}

/// A disc of `radius` translating in the plane.
#[derive(Debug)]
pub struct DiskRobot<'w> {
    /// The obstacles.
    pub world: &'w ObstacleWorld,
    /// The disc's radius.
    pub radius: f64,
}

impl Body<[f64; 2]> for DiskRobot<'_> {
    fn collision_at(&self, q: &[f64; 2]) -> Option<Collision> {
        let obstacle = self.world.shape_first_hit(&Ball::new(self.radius), &Pose::from_translation(v(*q)), *q)?;
        Some(Collision { obstacle: Some(obstacle), contact: Some(*q) })
    }
    fn clearance(&self, q: &[f64; 2], cutoff: f64) -> (f64, Option<u32>) {
        self.world.shape_clearance(&Ball::new(self.radius), &Pose::from_translation(v(*q)), *q, cutoff)
    }
    fn sweep_bound(&self, a: &[f64; 2], b: &[f64; 2]) -> f64 {
        (b[0] - a[0]).hypot(b[1] - a[1])
    }
    fn thickness(&self) -> f64 {
        2.0 * self.radius
    }
    /// The swept region of a translating disc is the capsule around the segment: the motion
    /// is free exactly when the capsule touches nothing (every obstacle at distance > radius).
    fn exact_motion_free(&self, a: &[f64; 2], b: &[f64; 2]) -> Option<bool> {
        let capsule = Capsule::new(v(*a), v(*b), self.radius);
        Some(self.world.shape_free(&capsule, &Pose::IDENTITY, *a))
    }
    /// The capsule's distance to the obstacles is the disc's smallest clearance along the way.
    fn exact_motion_clearance(&self, a: &[f64; 2], b: &[f64; 2], cutoff: f64) -> Option<f64> {
        let capsule = Capsule::new(v(*a), v(*b), self.radius);
        Some(self.world.shape_clearance(&capsule, &Pose::IDENTITY, *a, cutoff).0)
    }
}

/// A rigid convex polygon moving in SE(2): configurations `[x, y, theta]`.
#[derive(Debug)]
pub struct PolygonRobot<'w> {
    /// The obstacles.
    pub world: &'w ObstacleWorld,
    footprint: ConvexPolygon,
    first_vertex: [f64; 2],
    radius: f64,
    width: f64,
}

impl<'w> PolygonRobot<'w> {
    /// The robot with footprint `points` (robot frame, convex: the map checks that; collinear
    /// vertices are dropped by the hull); `None` if parry finds no hull (a degenerate polygon).
    pub fn new(world: &'w ObstacleWorld, points: &[[f64; 2]]) -> Option<Self> {
        let verts: Vec<Vector> = points.iter().map(|p| v(*p)).collect();
        let footprint = ConvexPolygon::from_convex_hull(&verts)?;
        let radius = points.iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max);
        Some(PolygonRobot { world, footprint, first_vertex: points[0], radius, width: polygon_width(points) })
    }

    fn pose(q: &[f64; 3]) -> Pose {
        Pose::new(Vector::new(q[0], q[1]), q[2])
    }

    fn probe(&self, q: &[f64; 3]) -> [f64; 2] {
        let (s, c) = crate::angle::sin_cos(q[2]);
        let p = self.first_vertex;
        [q[0] + c * p[0] - s * p[1], q[1] + s * p[0] + c * p[1]]
    }
}

impl Body<[f64; 3]> for PolygonRobot<'_> {
    fn collision_at(&self, q: &[f64; 3]) -> Option<Collision> {
        let obstacle = self.world.shape_first_hit(&self.footprint, &Self::pose(q), self.probe(q))?;
        Some(Collision { obstacle: Some(obstacle), contact: Some([q[0], q[1]]) })
    }
    fn clearance(&self, q: &[f64; 3], cutoff: f64) -> (f64, Option<u32>) {
        self.world.shape_clearance(&self.footprint, &Self::pose(q), self.probe(q), cutoff)
    }
    /// Every point `p` of the footprint moves at most `|dxy| + |p| * |dtheta|` (translation plus
    /// the arc of rotation about the reference point).
    fn sweep_bound(&self, a: &[f64; 3], b: &[f64; 3]) -> f64 {
        (b[0] - a[0]).hypot(b[1] - a[1]) + self.radius * crate::angle::angle_diff(a[2], b[2]).abs()
    }
    fn thickness(&self) -> f64 {
        self.width
    }
}

/// A car's rectangle among the obstacles: states `[x, y, theta, v]` (the speed does not
/// change the body).
///
/// Its local paths are the pieces of a simulated trajectory between consecutive integration
/// states, arcs of constant curvature that the checker follows along the SE(2) chord. Along
/// such a piece the heading changes linearly in the arc parameter, exactly as along the chord,
/// and the arc's points are at most `s * dtheta` from the chord's (arc length `s`, turn
/// `dtheta`): so the certified check demands a clearance above that margin at every
/// advancement step, and a motion it accepts is free along the arc too.
#[derive(Debug)]
pub struct CarBody<'w> {
    /// The footprint (a convex rectangle, reference point on the rear axle).
    pub body: PolygonRobot<'w>,
}

impl CarBody<'_> {
    fn pose(q: &[f64; 4]) -> [f64; 3] {
        [q[0], q[1], q[2]]
    }

    /// How far the arc from `a` to `b` (constant curvature, tangent to the headings) can be
    /// from the SE(2) chord between them: `s * |dtheta|`, `s` the arc length.
    pub fn arc_margin(a: &[f64; 4], b: &[f64; 4]) -> f64 {
        let chord = (b[0] - a[0]).hypot(b[1] - a[1]);
        let turn = crate::angle::angle_diff(a[2], b[2]).abs();
        if turn < 1e-12 {
            return 0.0;
        }
        let half = (turn / 2.0).min(std::f64::consts::FRAC_PI_2);
        let s = chord * half / libm::sin(half);
        s * turn
    }
}

impl Body<[f64; 4]> for CarBody<'_> {
    fn collision_at(&self, q: &[f64; 4]) -> Option<Collision> {
        self.body.collision_at(&Self::pose(q))
    }
    fn clearance(&self, q: &[f64; 4], cutoff: f64) -> (f64, Option<u32>) {
        self.body.clearance(&Self::pose(q), cutoff)
    }
    fn sweep_bound(&self, a: &[f64; 4], b: &[f64; 4]) -> f64 {
        self.body.sweep_bound(&Self::pose(a), &Self::pose(b))
    }
    /// The polygon's step, with the clearance less the arc margin of `a`-`b`.
    fn safe_step(&self, q: &[f64; 4], a: &[f64; 4], b: &[f64; 4], t: f64) -> (f64, f64, Option<u32>) {
        let m = self.sweep_bound(a, b);
        let margin = Self::arc_margin(a, b);
        let (c, near) = self.clearance(q, m * (1.0 - t) + margin + 1.0);
        let c = c - margin;
        (if m > 0.0 { c.max(0.0) / m } else { f64::INFINITY }, c, near)
    }
    fn thickness(&self) -> f64 {
        self.body.thickness()
    }
}

/// A planar serial arm among the obstacles (joint angles relative to the previous link).
#[derive(Debug)]
pub struct ArmRobot<'w> {
    /// The obstacles.
    pub world: &'w ObstacleWorld,
    /// The arm.
    pub arm: ArmSpec,
}

impl ArmRobot<'_> {
    /// The clearance of link `k` (joints `p[k]`-`p[k + 1]`) when below `cutoff`: the distance
    /// from its centre segment less the link radius (exact for a capsule; closed forms).
    fn link_clearance(&self, p: &[[f64; 2]], k: usize, cutoff: f64) -> (f64, Option<u32>) {
        let r = self.arm.link_radius;
        let (d, o) = self.world.segment_clearance(p[k], p[k + 1], cutoff + r);
        ((d - r).max(0.0).min(cutoff), o)
    }

    /// The joint's turn along `a`-`b` (the shorter way for a wrapping joint).
    fn turn(&self, i: usize, a: &[f64], b: &[f64]) -> f64 {
        match self.arm.limit(i) {
            Some(_) => b[i] - a[i],
            None => crate::angle::angle_diff(a[i], b[i]),
        }
    }

    /// How far any point of link `k` moves along `a`-`b`, at most: joint `i <= k` turning by
    /// `dq_i` moves it by at most `|dq_i|` times its distance from joint `i`, itself at most
    /// the lengths of links `i..=k` plus the radius.
    fn link_sweep(&self, k: usize, a: &[f64], b: &[f64]) -> f64 {
        let r = self.arm.link_radius;
        (0..=k).map(|i| self.turn(i, a, b).abs() * (self.arm.links[i..=k].iter().sum::<f64>() + r)).sum()
    }

    /// How fast links `i < j` can close in on each other along `a`-`b`: only the joints
    /// between them change their relative pose (see [`super::chain`]).
    fn pair_sweep(&self, i: usize, j: usize, a: &[f64], b: &[f64]) -> f64 {
        (i + 1..=j).map(|l| self.turn(l, a, b).abs() * self.arm.links[l..=j].iter().sum::<f64>()).sum()
    }

    /// Pairs of links that may not touch (non-adjacent), when self-collision is on.
    fn self_pairs(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        let n = if self.arm.self_collision { self.arm.links.len() } else { 0 };
        (0..n).flat_map(move |i| (i + 2..n).map(move |j| (i, j)))
    }

    fn link_distance(&self, p: &[[f64; 2]], i: usize, j: usize) -> f64 {
        super::segment::segment_segment_distance(p[i], p[i + 1], p[j], p[j + 1]) - 2.0 * self.arm.link_radius
    }

    fn turns(&self, a: &[f64], b: &[f64]) -> Vec<f64> {
        (0..self.arm.links.len()).map(|i| self.turn(i, a, b)).collect()
    }
}

impl Body<Vec<f64>> for ArmRobot<'_> {
    fn collision_at(&self, q: &Vec<f64>) -> Option<Collision> {
        let p = self.arm.joint_positions(q);
        let tip = p.last().copied();
        for i in 0..self.arm.links.len() {
            if let Some(obstacle) = self.world.capsule_first_hit(p[i], p[i + 1], self.arm.link_radius) {
                return Some(Collision { obstacle: Some(obstacle), contact: tip });
            }
        }
        for (i, j) in self.self_pairs() {
            if self.link_distance(&p, i, j) <= CONTACT_TOLERANCE {
                return Some(Collision { obstacle: None, contact: tip });
            }
        }
        None
    }
    fn clearance(&self, q: &Vec<f64>, cutoff: f64) -> (f64, Option<u32>) {
        let p = self.arm.joint_positions(q);
        let mut best = (cutoff, None);
        for i in 0..self.arm.links.len() {
            let (d, o) = self.link_clearance(&p, i, best.0);
            if d < best.0 {
                best = (d, o);
            }
            if best.0 <= 0.0 {
                return best;
            }
        }
        // Two links close in on each other at most twice as fast as either moves.
        for (i, j) in self.self_pairs() {
            let d = self.link_distance(&p, i, j).max(0.0) / 2.0;
            if d < best.0 {
                best = (d, None);
            }
        }
        best
    }
    /// Joint `i` turning by `dq_i` moves any point beyond it by at most `|dq_i|` times its
    /// distance from the joint, itself at most the reach of the links after it.
    fn sweep_bound(&self, a: &Vec<f64>, b: &Vec<f64>) -> f64 {
        (0..self.arm.links.len()).map(|i| self.turn(i, a, b).abs() * self.arm.reach_from(i)).sum()
    }

    /// Per link: link `k`'s clearance over link `k`'s own sweep bound (links near the base
    /// move little); per pair of links that may not meet, their distance over the sum of their
    /// sweeps. The smallest of these is the safe step.
    fn safe_step(&self, q: &Vec<f64>, a: &Vec<f64>, b: &Vec<f64>, t: f64) -> (f64, f64, Option<u32>) {
        let p = self.arm.joint_positions(q);
        let n = self.arm.links.len();
        let sweeps: Vec<f64> = (0..n).map(|k| self.link_sweep(k, a, b)).collect();
        let (mut step, mut clearance, mut near) = (f64::INFINITY, f64::INFINITY, None);
        for (k, &sweep) in sweeps.iter().enumerate() {
            let (c, o) = self.link_clearance(&p, k, sweep * (1.0 - t) + 1.0);
            if c < clearance {
                (clearance, near) = (c, o);
            }
            if c <= CONTACT_TOLERANCE {
                return (0.0, c, o);
            }
            if sweep > 0.0 {
                step = step.min(c / sweep);
            }
        }
        for (i, j) in self.self_pairs() {
            let d = self.link_distance(&p, i, j).max(0.0);
            if d <= CONTACT_TOLERANCE {
                return (0.0, d, None);
            }
            clearance = clearance.min(d);
            let m = self.pair_sweep(i, j, a, b);
            if m > 0.0 {
                step = step.min(d / m);
            }
        }
        (step, clearance, near)
    }
    fn thickness(&self) -> f64 {
        2.0 * self.arm.link_radius
    }

    /// Per-link bisection ([`super::chain`]); for an explanation, the earliest of 16 states
    /// before the parameter it stopped at that collides.
    fn certified_motion(&self, a: &Vec<f64>, b: &Vec<f64>, earliest: bool) -> Option<Option<(f64, Option<u32>)>> {
        let turn = self.turns(a, b);
        let found = super::chain::ChainEdge::new(&self.arm, self.world, a, turn.clone()).check();
        let Some(contact) = found else { return Some(None) };
        if !earliest {
            return Some(Some((contact.t, contact.obstacle)));
        }
        const SCAN: usize = 16;
        let first = (0..=SCAN).find_map(|s| {
            let t = contact.t * s as f64 / SCAN as f64;
            let q: Vec<f64> = a.iter().zip(&turn).map(|(x, d)| x + t * d).collect();
            self.collision_at(&q).map(|c| (t, c.obstacle))
        });
        Some(Some(first.unwrap_or((contact.t, contact.obstacle))))
    }
}

/// How edges (local paths) are checked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EdgeMode {
    /// Never accepts a motion that touches an obstacle (exact, or conservative advancement).
    Certified,
    /// States every `resolution` (in the space's metric) along the edge, each checked alone.
    Discrete(f64),
    /// Checkpoints such that no point of the robot moves more than this (workspace units)
    /// between two of them, each measured for clearance: the edge passes when the clearance
    /// at every checkpoint covers the motion to its neighbours (see
    /// [`RobotChecker::checkpoints_cover`]). Sound: it never accepts an edge that touches.
    Derived(f64),
}

/// The smallest width of a polygon: for each edge, the farthest vertex from its line; the
/// smallest of those (exact for convex polygons, a bound for others).
pub fn polygon_width(points: &[[f64; 2]]) -> f64 {
    let n = points.len();
    (0..n)
        .map(|i| {
            let (a, b) = (points[i], points[(i + 1) % n]);
            let len = (b[0] - a[0]).hypot(b[1] - a[1]);
            if len == 0.0 {
                return f64::INFINITY;
            }
            points
                .iter()
                .map(|p| ((b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])).abs() / len)
                .fold(0.0, f64::max)
        })
        .fold(f64::INFINITY, f64::min)
}

/// An obstacle's smallest feature: a disc's diameter, a rectangle's shorter side, a polygon's
/// width; 0 for a wall segment.
pub fn obstacle_feature(o: &Obstacle) -> f64 {
    match o {
        Obstacle::Circle { radius, .. } => 2.0 * radius,
        Obstacle::Rect { min, max } => (max[0] - min[0]).min(max[1] - min[1]),
        Obstacle::Polygon { points } => polygon_width(points),
        Obstacle::Segment { .. } => 0.0,
    }
}

/// The `derived` check's step: the most any point of the robot moves between two
/// checkpoints. The check measures clearance at each checkpoint (see
/// [`RobotChecker::checkpoints_cover`]), so it is sound whatever the step; the step decides
/// what it can pass. An edge passes when the clearances at neighbouring checkpoints add up to
/// the step, so a robot `robot_thickness` across can cross a gap `g` wide only if the step is
/// below `g - robot_thickness`: the step is a quarter of the free width of the narrowest gap
/// the robot fits through (between two obstacles, or an obstacle and a side of the bounds),
/// so an edge up to three eighths of that width off the gap's middle still passes. It is never more
/// than the tutorial's rule, the smallest obstacle feature (a disc's diameter, a rectangle's
/// shorter side; walls have none), nor, with no feature and no gap, a twentieth of the
/// bounds' diagonal.
pub fn derived_step(obstacles: &[Obstacle], world: &ObstacleWorld, bounds: [[f64; 2]; 2], robot_thickness: f64) -> f64 {
    let diagonal = (bounds[1][0] - bounds[0][0]).hypot(bounds[1][1] - bounds[0][1]);
    let fallback = if diagonal.is_finite() && diagonal > 0.0 { diagonal / 20.0 } else { 1.0 };
    let feature = obstacles.iter().map(obstacle_feature).filter(|f| *f > 0.0).fold(f64::INFINITY, f64::min);
    let feature = if feature.is_finite() { feature } else { fallback };
    let thickness = robot_thickness.max(0.0);
    let step = match world.narrowest_gap(bounds, thickness, thickness + 4.0 * feature) {
        Some(gap) => ((gap - thickness) / 4.0).min(feature),
        None => feature,
    };
    if step.is_finite() && step > 0.0 {
        step
    } else {
        fallback
    }
}

/// A body plus its space's local paths, checked in a chosen [`EdgeMode`].
#[derive(Debug)]
pub struct RobotChecker<'a, Sp, B> {
    /// The configuration space (its `interpolate` is the local path).
    pub space: &'a Sp,
    /// The robot.
    pub body: B,
    /// How edges are checked.
    pub mode: EdgeMode,
}

impl<Sp: StateSpace, B: Body<Sp::State>> RobotChecker<'_, Sp, B> {
    /// Conservative advancement along `a`-`b`: the first parameter at which the body may
    /// touch something (with the obstacle it is closest to there), or `None` if the whole
    /// motion is free.
    pub fn advance(&self, a: &Sp::State, b: &Sp::State) -> Option<(f64, Option<u32>)> {
        let mut t = 0.0f64;
        let mut last = None;
        for _ in 0..MAX_ADVANCEMENT_STEPS {
            let q = self.space.interpolate(a, b, t);
            let (dt, c, near) = self.body.safe_step(&q, a, b, t);
            last = near;
            if c <= CONTACT_TOLERANCE {
                return Some((t, near));
            }
            if t >= 1.0 {
                return None;
            }
            t = (t + dt).min(1.0);
        }
        Some((t, last))
    }

    /// The smallest clearance at the states conservative advancement visits along `a`-`b`
    /// (0 once it touches): exact for bodies with an exact test (a point, a disc), else the
    /// clearance measured at each visited state, which only bounds the minimum between them
    /// from above. Clearances are measured up to `cutoff`.
    pub fn swept_clearance(&self, a: &Sp::State, b: &Sp::State, cutoff: f64) -> f64 {
        if let Some(c) = self.body.exact_motion_clearance(a, b, cutoff) {
            return c.max(0.0);
        }
        let mut t = 0.0f64;
        let mut least = cutoff;
        for _ in 0..MAX_ADVANCEMENT_STEPS {
            let q = self.space.interpolate(a, b, t);
            let (dt, c, _) = self.body.safe_step(&q, a, b, t);
            least = least.min(self.body.clearance(&q, cutoff).0.min(c.max(0.0)));
            if c <= CONTACT_TOLERANCE || t >= 1.0 {
                break;
            }
            t = (t + dt).min(1.0);
        }
        least.max(0.0)
    }

    /// The parameters of the states a discrete or derived check looks at (`k / n`).
    fn discrete_steps(&self, a: &Sp::State, b: &Sp::State) -> Option<u64> {
        let n = match self.mode {
            EdgeMode::Certified => return None,
            EdgeMode::Discrete(res) => (self.space.distance(a, b) / res).ceil(),
            EdgeMode::Derived(step) => (self.body.sweep_bound(a, b) / step).ceil(),
        };
        // Bounded: a tiny resolution (or step) read from a file costs at most
        // MAX_DISCRETE_STEPS state checks per edge (a derived check then rejects an edge its
        // checkpoints cannot cover, rather than accept it).
        Some(n.clamp(1.0, MAX_DISCRETE_STEPS) as u64)
    }

    /// The derived check of `a`-`b` at the `n + 1` checkpoints `t_k = k / n`: the first
    /// parameter it cannot vouch for (with the obstacle nearest there), or `None` if the
    /// checkpoints cover the motion.
    ///
    /// At each checkpoint the body's [`Body::safe_step`] gives a parameter radius `r_k`
    /// within which, either way along the local path, no point of the body can reach an
    /// obstacle (its clearance over how fast its points move: the bound conservative
    /// advancement relies on). The motion is free when those intervals cover `[0, 1]`:
    /// `r_k + r_{k+1} >= 1 / n` for every pair of neighbours, and no checkpoint touches.
    /// Unlike a plain state check this never accepts an edge that clips a corner or jumps a
    /// wall between checkpoints; unlike advancement its cost is fixed (`n + 1` clearance
    /// queries), and it rejects edges whose clearance is too small for the step.
    pub fn checkpoints_cover(&self, a: &Sp::State, b: &Sp::State, n: u64) -> Option<(f64, Option<u32>)> {
        let gap = 1.0 / n as f64;
        let mut prev: Option<(f64, f64)> = None; // (t, r) of the previous checkpoint
        for k in 0..=n {
            let t = k as f64 * gap;
            let q = self.space.interpolate(a, b, t);
            let (r, c, near) = self.body.safe_step(&q, a, b, t);
            if c <= CONTACT_TOLERANCE {
                return Some((t, near));
            }
            if let Some((t0, r0)) = prev {
                // Not covered: the first parameter no checkpoint vouches for.
                if r0 + r < gap * (1.0 + 1e-9) {
                    return Some(((t0 + r0).min(t), near));
                }
            }
            prev = Some((t, r));
        }
        None
    }

    /// The first colliding parameter of the motion under this checker's mode, with the
    /// obstacle there when known (for a derived check: the first parameter it cannot vouch
    /// for, which may be free).
    fn first_colliding_t(&self, a: &Sp::State, b: &Sp::State) -> Option<(f64, Option<u32>)> {
        match (self.mode, self.discrete_steps(a, b)) {
            (_, None) => self.body.certified_motion(a, b, false).unwrap_or_else(|| self.advance(a, b)),
            (EdgeMode::Derived(_), Some(n)) => self.checkpoints_cover(a, b, n),
            (_, Some(n)) => (1..=n).find_map(|k| {
                let t = k as f64 / n as f64;
                self.body.collision_at(&self.space.interpolate(a, b, t)).map(|c| (t, c.obstacle))
            }),
        }
    }
}

impl<Sp: StateSpace, B: Body<Sp::State>> MotionChecker<Sp::State> for RobotChecker<'_, Sp, B> {
    fn state_free(&self, q: &Sp::State) -> bool {
        self.body.free_at(q)
    }

    fn state_collision(&self, q: &Sp::State) -> Option<Collision> {
        self.body.collision_at(q)
    }

    fn motion_clearance(&self, a: &Sp::State, b: &Sp::State) -> Option<f64> {
        Some(self.swept_clearance(a, b, CLEARANCE_CUTOFF))
    }

    fn motion_free(&self, a: &Sp::State, b: &Sp::State) -> bool {
        if self.mode == EdgeMode::Certified {
            if let Some(free) = self.body.exact_motion_free(a, b) {
                return free;
            }
        }
        self.first_colliding_t(a, b).is_none()
    }

    fn first_collision(&self, a: &Sp::State, b: &Sp::State) -> Option<Collision> {
        if self.mode == EdgeMode::Certified {
            if let Some(hit) = self.body.exact_first_collision(a, b) {
                return hit;
            }
            if self.body.exact_motion_free(a, b) == Some(true) {
                return None;
            }
        }
        // The contact is the robot's reference point at the first colliding state (for the
        // certified check: where advancement came within tolerance of the obstacle).
        let earliest = match self.mode {
            EdgeMode::Certified => self.body.certified_motion(a, b, true),
            _ => None,
        };
        let (t, obstacle) = match earliest {
            Some(found) => found?,
            None => self.first_colliding_t(a, b)?,
        };
        let q = self.space.interpolate(a, b, t);
        let obstacle = self.body.collision_at(&q).map_or(obstacle, |c| c.obstacle);
        Some(Collision { obstacle, contact: Some(self.space.workspace_point(&q)) })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::Bounds;
    use crate::rng::{ChaChaSource, PlannerRng};
    use crate::space::{JointSpace, Point2Space, Se2Space};

    fn wall() -> ObstacleWorld {
        ObstacleWorld::new(&[Obstacle::Segment { a: [5.0, 0.0], b: [5.0, 8.5] }])
    }
    const B: Bounds = Bounds { min: [0.0, 0.0], max: [10.0, 10.0] };

    #[test]
    fn disk_capsule_check_is_exact_and_discrete_tunnels() {
        let w = wall();
        let sp = Point2Space::new(B);
        let exact = RobotChecker { space: &sp, body: DiskRobot { world: &w, radius: 0.1 }, mode: EdgeMode::Certified };
        let coarse =
            RobotChecker { space: &sp, body: DiskRobot { world: &w, radius: 0.1 }, mode: EdgeMode::Discrete(1.0) };
        let (a, b) = ([4.8, 2.0], [5.2, 2.0]);
        assert!(!exact.motion_free(&a, &b));
        assert!(coarse.motion_free(&a, &b), "a coarse check only looks at the far end");
        // Clearance exactly the radius counts as touching; a hair more is free.
        assert!(!exact.motion_free(&[4.9, 9.0], &[4.9, 1.0]));
        assert!(exact.motion_free(&[4.8999, 9.0], &[4.8999, 1.0]));
        let hit = exact.first_collision(&a, &b).unwrap();
        assert_eq!(hit.obstacle, Some(0));
    }

    #[test]
    fn advancement_never_accepts_a_touching_motion() {
        // Random SE(2) motions of a long bar among thin walls: whenever conservative
        // advancement calls a motion free, a fine sampling of it (with the exact shape test)
        // finds no contact; and motions it rejects mostly do collide.
        let w = ObstacleWorld::new(&[
            Obstacle::Segment { a: [5.0, 0.0], b: [5.0, 4.0] },
            Obstacle::Segment { a: [5.0, 6.0], b: [5.0, 10.0] },
            Obstacle::Circle { center: [2.0, 7.0], radius: 0.5 },
        ]);
        let sp = Se2Space::new(B, 1.0);
        let pts = [[-1.0, -0.1], [1.0, -0.1], [1.0, 0.1], [-1.0, 0.1]];
        let robot = PolygonRobot::new(&w, &pts).unwrap();
        let checker = RobotChecker { space: &sp, body: robot, mode: EdgeMode::Certified };
        let mut rng = ChaChaSource::new(5);
        let (mut free, mut rejected) = (0, 0);
        for _ in 0..400 {
            let a = sp.sample_uniform(&mut rng);
            let b = [a[0] + rng.uniform(-1.5, 1.5), a[1] + rng.uniform(-1.5, 1.5), rng.uniform(-3.1, 3.1)];
            if !checker.state_free(&a) {
                continue;
            }
            if checker.motion_free(&a, &b) {
                free += 1;
                for k in 0..=2000 {
                    let q = sp.interpolate(&a, &b, k as f64 / 2000.0);
                    assert!(checker.state_free(&q), "accepted {a:?} -> {b:?} collides at {q:?}");
                }
            } else {
                rejected += 1;
            }
        }
        assert!(free > 50 && rejected > 20, "free {free}, rejected {rejected}");
    }

    #[test]
    fn a_footprint_with_a_collinear_vertex_builds() {
        // Convex with a vertex in the middle of an edge: the hull drops it (this once panicked).
        let w = wall();
        let pts = [[-0.5, -0.2], [0.0, -0.2], [0.5, -0.2], [0.5, 0.2], [-0.5, 0.2]];
        let robot = PolygonRobot::new(&w, &pts).expect("a hull");
        assert!(robot.free_at(&[2.0, 2.0, 0.0]) && !robot.free_at(&[5.0, 2.0, 0.0]));
    }

    #[test]
    fn arm_links_and_self_collision() {
        let w = ObstacleWorld::new(&[Obstacle::Segment { a: [0.0, 2.5], b: [3.0, 2.5] }]);
        let arm = ArmSpec {
            base: [0.0, 0.0],
            links: vec![1.0, 1.0, 1.0],
            link_radius: 0.0,
            self_collision: true,
            limits: None,
        };
        let sp = JointSpace::new(arm.clone());
        let robot = ArmRobot { world: &w, arm };
        let checker = RobotChecker { space: &sp, body: robot, mode: EdgeMode::Certified };
        assert!(checker.state_free(&vec![0.0, 0.0, 0.0]));
        assert!(!checker.state_free(&vec![std::f64::consts::FRAC_PI_2, 0.0, 0.0]), "reaches through the wall");
        // Folded back on itself: link 2 lies along link 0.
        let folded = vec![0.0, std::f64::consts::PI, std::f64::consts::PI];
        assert_eq!(checker.body.collision_at(&folded).map(|c| c.obstacle), Some(None));
        // Sweeping up from along +x hits the wall.
        assert!(!checker.motion_free(&vec![0.0, 0.0, 0.0], &vec![1.4, 0.0, 0.0]));
        assert!(checker.motion_free(&vec![0.0, 0.0, 0.0], &vec![0.5, 0.0, 0.0]));
    }

    /// Draws `tries` random motions from `draw`; for each the derived check calls free, a
    /// dense sampling (every 1/4000 of the motion, and the exact test where the body has one)
    /// finds no contact. Returns (derived free, plain state checks at the same step free but
    /// colliding): the second shows the world does trap a check that only looks at states.
    fn derived_is_sound<Sp, B>(
        sp: &Sp,
        body: impl Fn() -> B,
        step: f64,
        tries: usize,
        mut draw: impl FnMut(&mut ChaChaSource) -> (Sp::State, Sp::State),
    ) -> (usize, usize)
    where
        Sp: StateSpace,
        B: Body<Sp::State>,
    {
        let derived = RobotChecker { space: sp, body: body(), mode: EdgeMode::Derived(step) };
        let plain = RobotChecker { space: sp, body: body(), mode: EdgeMode::Discrete(step) };
        let mut rng = ChaChaSource::new(11);
        let (mut free, mut fooled) = (0, 0);
        let collides = |a: &Sp::State, b: &Sp::State| {
            derived.body.exact_motion_free(a, b) == Some(false)
                || (0..=4000).any(|k| !derived.state_free(&sp.interpolate(a, b, k as f64 / 4000.0)))
        };
        for _ in 0..tries {
            let (a, b) = draw(&mut rng);
            if !derived.state_free(&a) {
                continue;
            }
            let truly_collides = collides(&a, &b);
            if derived.motion_free(&a, &b) {
                free += 1;
                assert!(!truly_collides, "derived accepted {a:?} -> {b:?}, which collides");
            }
            // The same states checked one by one, `step` apart in the space's metric.
            let n = (derived.body.sweep_bound(&a, &b) / step).ceil().max(1.0) as u64;
            let states_free = (1..=n).all(|k| plain.state_free(&sp.interpolate(&a, &b, k as f64 / n as f64)));
            fooled += usize::from(states_free && truly_collides);
        }
        (free, fooled)
    }

    #[test]
    fn derived_never_accepts_a_motion_that_clips_a_corner_or_jumps_a_wall() {
        // A disc past the corners of a slot (0.28 tall through a 2-wide wall) and through
        // zero-width fences, with the step the old rule took (the smallest feature, 2.0).
        let slot = [
            Obstacle::Rect { min: [4.0, 0.0], max: [6.0, 4.86] },
            Obstacle::Rect { min: [4.0, 5.14], max: [6.0, 10.0] },
            Obstacle::Segment { a: [8.0, 0.0], b: [8.0, 10.0] },
        ];
        let w = ObstacleWorld::new(&slot);
        let sp = Point2Space::new(B);
        let (free, fooled) = derived_is_sound(
            &sp,
            || DiskRobot { world: &w, radius: 0.1 },
            2.0,
            3000,
            |rng| {
                let a = [rng.uniform(2.5, 9.5), rng.uniform(3.5, 6.5)];
                let len = rng.uniform(0.5, 6.0);
                let th = rng.uniform(-3.2, 3.2);
                (a, [a[0] + len * th.cos(), a[1] + len * th.sin()])
            },
        );
        assert!(free > 100 && fooled > 100, "free {free}, states alone fooled {fooled}");
        // A point among walls (no thickness: the old rule had no step to offer).
        let (free, fooled) = derived_is_sound(
            &sp,
            || PointRobot { world: &w },
            1.0,
            2000,
            |rng| {
                let a = [rng.uniform(0.5, 9.5), rng.uniform(0.5, 9.5)];
                (a, [rng.uniform(0.5, 9.5), rng.uniform(0.5, 9.5)])
            },
        );
        assert!(free > 100 && fooled > 20, "free {free}, states alone fooled {fooled}");
    }

    #[test]
    fn derived_is_sound_for_rotating_polygons_and_arm_links() {
        let fences = [
            Obstacle::Segment { a: [5.0, 0.0], b: [5.0, 4.0] },
            Obstacle::Segment { a: [5.0, 6.0], b: [5.0, 10.0] },
            Obstacle::Circle { center: [2.0, 7.0], radius: 0.5 },
        ];
        let w = ObstacleWorld::new(&fences);
        let sp = Se2Space::new(B, 1.0);
        let pts = [[-1.0, -0.1], [1.0, -0.1], [1.0, 0.1], [-1.0, 0.1]];
        let bar = || PolygonRobot::new(&w, &pts).expect("a convex bar");
        let (free, fooled) = derived_is_sound(&sp, bar, 1.0, 1500, |rng| {
            let a = sp.sample_uniform(rng);
            (a, [a[0] + rng.uniform(-3.0, 3.0), a[1] + rng.uniform(-3.0, 3.0), rng.uniform(-3.1, 3.1)])
        });
        assert!(free > 50 && fooled > 10, "bar: free {free}, states alone fooled {fooled}");
        // A 3-link arm sweeping past a thin wall; long motions (shortcut edges) included.
        let wall = ObstacleWorld::new(&[Obstacle::Segment { a: [0.5, 2.0], b: [3.0, 2.0] }]);
        let arm = ArmSpec {
            base: [0.0, 0.0],
            links: vec![1.0, 1.0, 1.0],
            link_radius: 0.05,
            self_collision: true,
            limits: None,
        };
        let sp = JointSpace::new(arm.clone());
        let robot = || ArmRobot { world: &wall, arm: arm.clone() };
        let (free, fooled) = derived_is_sound(&sp, robot, 1.5, 1500, |rng| {
            let q = |rng: &mut ChaChaSource| (0..3).map(|_| rng.uniform(-3.1, 3.1)).collect::<Vec<f64>>();
            (q(rng), q(rng))
        });
        assert!(free > 20 && fooled > 10, "arm: free {free}, states alone fooled {fooled}");
    }

    #[test]
    fn the_derived_step_comes_from_the_narrowest_gap_the_robot_fits() {
        let bounds = [[0.0, 0.0], [10.0, 10.0]];
        let slot = [
            Obstacle::Rect { min: [4.0, 0.0], max: [6.0, 4.86] },
            Obstacle::Rect { min: [4.0, 5.14], max: [6.0, 10.0] },
        ];
        let w = ObstacleWorld::new(&slot);
        // A disc 0.2 across in a 0.28 gap: a quarter of the 0.08 free width.
        assert!((derived_step(&slot, &w, bounds, 0.2) - 0.02).abs() < 1e-9);
        // Too wide for the slot: the slot does not count; the next gap, 4.0 between the wall
        // and the bounds' left side, does (a quarter of 4.0 - 0.3).
        assert!((derived_step(&slot, &w, bounds, 0.3) - 0.925).abs() < 1e-9);
        // A robot too wide for every gap (the widest, 5.14, lies above the lower wall): the
        // smallest feature, 2.0.
        assert!((derived_step(&slot, &w, bounds, 5.2) - 2.0).abs() < 1e-9);
        // No obstacles: a twentieth of the diagonal.
        let none = ObstacleWorld::new(&[]);
        assert!((derived_step(&[], &none, bounds, 0.2) - 200f64.sqrt() / 20.0).abs() < 1e-9);
    }
}
