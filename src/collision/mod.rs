//! Collision checking: "does this short motion collide?", the tutorial's second requirement.
//!
//! [`MotionChecker`] is what planners call. [`ObstacleWorld`] holds a map's obstacles as
//! parry2d shapes behind a bounding-volume hierarchy (broad phase), and [`PointRobot`]
//! checks straight edges of a point robot against it exactly.

mod world;

pub use world::{ObstacleWorld, PointRobot};

/// Why a motion was rejected.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Collision {
    /// Index of the obstacle hit (its position in the map file).
    pub obstacle: u32,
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
}
