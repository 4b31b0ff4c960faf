//! Collision checking: "does this short motion collide?", the tutorial's second requirement.
//!
//! [`MotionChecker`] is what planners call. [`ObstacleWorld`] holds a map's obstacles as
//! parry2d shapes behind a bounding-volume hierarchy (broad phase). Each robot is a [`Body`]
//! ([`PointRobot`], [`DiskRobot`], [`PolygonRobot`], [`ArmRobot`]); a [`RobotChecker`] joins a
//! body, its space's local paths and an [`EdgeMode`] (certified, discrete or derived).

pub mod chain;
mod robots;
pub mod segment;
mod world;

pub use robots::{
    derived_step, obstacle_feature, polygon_width, ArmRobot, Body, CarBody, DiskRobot, EdgeMode, PolygonRobot,
    RobotChecker, CLEARANCE_CUTOFF, CONTACT_TOLERANCE, MAX_ADVANCEMENT_STEPS, MAX_DISCRETE_STEPS,
};
pub use world::{ObstacleWorld, PointRobot};

/// Why a motion was rejected.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Collision {
    /// Index of the obstacle hit (its position in the map file); `None` for a robot touching
    /// itself (an arm's links).
    pub obstacle: Option<u32>,
    /// Where the motion first touches the obstacle, in workspace coordinates, when known.
    pub contact: Option<[f64; 2]>,
}

/// Answers collision queries for states of type `Q`.
pub trait MotionChecker<Q> {
    /// Whether a single state is collision-free.
    fn state_free(&self, q: &Q) -> bool;
    /// Whether the straight motion from `a` to `b` is collision-free (touching collides).
    fn motion_free(&self, a: &Q, b: &Q) -> bool;
    /// The first obstacle the motion from `a` to `b` hits, with the contact point; `None` if free.
    /// Slower than [`motion_free`](MotionChecker::motion_free): called only to explain a rejection.
    fn first_collision(&self, a: &Q, b: &Q) -> Option<Collision>;
    /// What a single state touches (the lowest obstacle id; `obstacle: None` for a robot
    /// touching itself), or `None` if it is free.
    fn state_collision(&self, q: &Q) -> Option<Collision> {
        if self.state_free(q) {
            None
        } else {
            Some(self.first_collision(q, q).unwrap_or(Collision { obstacle: None, contact: None }))
        }
    }
    /// The smallest clearance along the motion `a`-`b` (0 where it touches), when this checker
    /// can measure one; `None` when it cannot.
    fn motion_clearance(&self, _a: &Q, _b: &Q) -> Option<f64> {
        None
    }
    /// Whether the local path a planner steered along is collision-free: `from`, then each
    /// state of `steered.via`, then `steered.state`, each consecutive pair a motion.
    fn steered_free(&self, from: &Q, steered: &crate::space::Steered<Q>) -> bool {
        let mut prev = from;
        for q in steered.via.iter().chain(std::iter::once(&steered.state)) {
            if !self.motion_free(prev, q) {
                return false;
            }
            prev = q;
        }
        true
    }
}

/// Counts the queries a planner makes of a checker (state and motion checks), passing each
/// to `inner`: how lazy and eager planners are compared. Explanations of rejections
/// (`first_collision`, asked only when recording) are not counted.
#[derive(Debug)]
pub struct CountingChecker<'a, C> {
    /// The checker that answers.
    pub inner: &'a C,
    /// State checks so far.
    pub states: std::cell::Cell<u64>,
    /// Motion (edge) checks so far.
    pub motions: std::cell::Cell<u64>,
}

impl<'a, C> CountingChecker<'a, C> {
    /// Counts the queries made of `inner`.
    pub fn new(inner: &'a C) -> Self {
        CountingChecker { inner, states: std::cell::Cell::new(0), motions: std::cell::Cell::new(0) }
    }
}

impl<Q, C: MotionChecker<Q>> MotionChecker<Q> for CountingChecker<'_, C> {
    fn state_free(&self, q: &Q) -> bool {
        self.states.set(self.states.get() + 1);
        self.inner.state_free(q)
    }
    fn motion_free(&self, a: &Q, b: &Q) -> bool {
        self.motions.set(self.motions.get() + 1);
        self.inner.motion_free(a, b)
    }
    fn first_collision(&self, a: &Q, b: &Q) -> Option<Collision> {
        self.inner.first_collision(a, b)
    }
    fn motion_clearance(&self, a: &Q, b: &Q) -> Option<f64> {
        self.inner.motion_clearance(a, b)
    }
    fn steered_free(&self, from: &Q, steered: &crate::space::Steered<Q>) -> bool {
        self.motions.set(self.motions.get() + 1 + steered.via.len() as u64);
        self.inner.steered_free(from, steered)
    }
}
