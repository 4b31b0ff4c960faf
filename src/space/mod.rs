//! State spaces: what a configuration is, how to sample one, measure distance and steer.
//!
//! The tutorial's first requirement on the world ("a way to sample configurations").
//! Planners are generic over [`StateSpace`], so a disk robot, SE(2) or an arm plug in
//! without touching the planners or the event model.

mod point2;

pub use point2::{python_dist, Ellipse, Point2Space};

use crate::rng::PlannerRng;
use serde::{de::DeserializeOwned, Serialize};
use std::fmt::Debug;

/// A configuration. Recorded as a flat array of numbers (its [`coords`](State::coords)).
pub trait State: Clone + Debug + PartialEq + Serialize + DeserializeOwned + Send + Sync + 'static {
    /// The configuration as numbers, in the space's own order.
    fn coords(&self) -> &[f64];
}

impl State for [f64; 2] {
    fn coords(&self) -> &[f64] {
        self
    }
}

impl State for Vec<f64> {
    fn coords(&self) -> &[f64] {
        self
    }
}

/// The result of steering from one state towards another.
#[derive(Debug, Clone, PartialEq)]
pub struct Steered<Q> {
    /// The new state, at most `step` from the origin.
    pub state: Q,
    /// Whether the step was cut short (the target was farther than `step`).
    pub truncated: bool,
}

/// A configuration space.
pub trait StateSpace {
    /// The configuration type.
    type State: State;

    /// A short name recorded in files (`"point2"`).
    fn name(&self) -> &'static str;

    /// Number of coordinates in a state.
    fn dimension(&self) -> usize;

    /// A uniform sample of the space, drawn coordinate by coordinate from `rng`.
    fn sample_uniform<R: PlannerRng + ?Sized>(&self, rng: &mut R) -> Self::State;

    /// The metric used for nearest-neighbour search and path length.
    fn distance(&self, a: &Self::State, b: &Self::State) -> f64;

    /// The state a fraction `t` of the way from `a` to `b`.
    fn interpolate(&self, a: &Self::State, b: &Self::State, t: f64) -> Self::State;

    /// Moves from `from` towards `to` by at most `step` (the tutorial's `t = min(1, step / d)`).
    fn steer(&self, from: &Self::State, to: &Self::State, step: f64) -> Steered<Self::State> {
        let d = self.distance(from, to);
        let t = if d > 0.0 { (step / d).min(1.0) } else { 1.0 };
        Steered { state: self.interpolate(from, to, t), truncated: t < 1.0 }
    }

    /// Whether [`distance`](StateSpace::distance) is the Euclidean distance of the coordinates,
    /// so a k-d tree over them can prune by per-axis differences.
    fn is_euclidean(&self) -> bool;

    /// Where the state is drawn in the 2D views (the robot's reference point).
    fn workspace_point(&self, s: &Self::State) -> [f64; 2];

    /// A sample of the informed set `{x : d(start, x) + d(x, goal) <= c_best}` within the
    /// sampling bounds (Informed RRT*). The default rejects uniform samples (up to 10,000
    /// draws, then returns the last draw); spaces that can sample the set directly override it.
    fn sample_informed<R: PlannerRng + ?Sized>(
        &self,
        rng: &mut R,
        start: &Self::State,
        goal: &Self::State,
        c_best: f64,
    ) -> Self::State {
        let mut x = self.sample_uniform(rng);
        for _ in 0..10_000 {
            if self.distance(start, &x) + self.distance(&x, goal) <= c_best {
                break;
            }
            x = self.sample_uniform(rng);
        }
        x
    }

    /// Length of a path under the space's metric.
    fn path_length(&self, path: &[Self::State]) -> f64 {
        path.windows(2).map(|w| self.distance(&w[0], &w[1])).sum()
    }
}
