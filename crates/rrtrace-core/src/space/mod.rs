//! State spaces: what a configuration is, how to sample one, measure distance and steer.
//!
//! The tutorial's first requirement on the world ("a way to sample configurations").
//! Planners are generic over [`StateSpace`]: [`Point2Space`] (point and disk robots),
//! [`Se2Space`] (a rigid body), [`JointSpace`] (an arm) and [`CarSpace`] (a car, kinodynamic) plug in without touching the
//! planners or the event model.

mod car;
mod joints;
mod point2;
mod se2;

pub use car::{reeds_shepp_length, CarControl, CarMetric, CarSpace};
pub use joints::JointSpace;
pub use point2::{polyline_length, python_dist, python_dist2, Ellipse, Point2Space};
pub use se2::Se2Space;

use crate::rng::PlannerRng;
use serde::{de::DeserializeOwned, Serialize};
use std::fmt::Debug;

/// A configuration. Recorded as a flat array of numbers (its [`coords`](State::coords)).
pub trait State: Clone + Debug + PartialEq + Serialize + DeserializeOwned + Send + Sync + 'static {
    /// The configuration as numbers, in the space's own order.
    fn coords(&self) -> &[f64];
    /// The configuration with these numbers; `None` if there are not the right number of them.
    fn from_coords(c: &[f64]) -> Option<Self>;
    /// Whether `Serialize` writes exactly [`coords`](State::coords) as a sequence of `f64`
    /// (as arrays and `Vec<f64>` do): the MCAP sink then encodes the hot events without
    /// serde (the same bytes). `false`, the safe answer, for any other type.
    const SERIALIZES_AS_COORDS: bool = false;
}

impl State for [f64; 2] {
    const SERIALIZES_AS_COORDS: bool = true;
    fn coords(&self) -> &[f64] {
        self
    }
    fn from_coords(c: &[f64]) -> Option<Self> {
        c.try_into().ok()
    }
}

impl State for [f64; 3] {
    const SERIALIZES_AS_COORDS: bool = true;
    fn coords(&self) -> &[f64] {
        self
    }
    fn from_coords(c: &[f64]) -> Option<Self> {
        c.try_into().ok()
    }
}

impl State for Vec<f64> {
    const SERIALIZES_AS_COORDS: bool = true;
    fn coords(&self) -> &[f64] {
        self
    }
    fn from_coords(c: &[f64]) -> Option<Self> {
        Some(c.to_vec())
    }
}

/// The result of steering from one state towards another: the local path the planner
/// proposes to add, which the motion checker then checks as a whole.
#[derive(Debug, Clone, PartialEq)]
pub struct Steered<Q> {
    /// The new state, at most `step` from the origin.
    pub state: Q,
    /// Whether the step was cut short (the target was farther than `step`).
    pub truncated: bool,
    /// States the local path passes through between the origin and `state`, in order; empty
    /// for the straight-line local path of a geometric space (the space's `interpolate`). A
    /// kinodynamic space's simulated trajectory lists its integration states here.
    pub via: Vec<Q>,
}

/// How one coordinate enters the metric: `distance(a, b)^2 >= sum_i (weight_i * gap(a_i, b_i))^2`
/// (up to rounding), where `gap` is `|a_i - b_i|`, or the shorter way round the circle for a
/// coordinate that wraps in (-pi, pi]. Every metric here is that weighted norm exactly.
/// Indexes prune subtrees with it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisMetric {
    /// Weight of the coordinate in the metric.
    pub weight: f64,
    /// Whether the coordinate is an angle wrapping in (-pi, pi].
    pub wraps: bool,
}

/// What a recording says about its configuration space.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct SpaceInfo {
    /// The space's name (`point2`, `se2`, `joints7`).
    pub name: String,
    /// Number of coordinates.
    pub dimension: usize,
    /// Coordinate names, in order (`x`, `y`, `theta`, `q1`, ...).
    pub coordinates: Vec<String>,
    /// Which coordinates are angles wrapping in (-pi, pi].
    pub wraps: Vec<bool>,
}

pub use crate::angle::{angle_diff, wrap_angle};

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

    /// Moves from `from` towards `to` by at most `step` (the tutorial's `t = min(1, step / d)`),
    /// given `d = distance(from, to)` already computed by the caller. The default is the
    /// straight local path of a geometric space.
    fn steer(&self, from: &Self::State, to: &Self::State, d: f64, step: f64) -> Steered<Self::State> {
        let t = if d > 0.0 { (step / d).min(1.0) } else { 1.0 };
        Steered { state: self.interpolate(from, to, t), truncated: t < 1.0, via: Vec::new() }
    }

    /// Per-coordinate lower bounds of the metric (see [`AxisMetric`]), so a k-d tree can prune;
    /// `None` when the metric has no such bound (nearest neighbours then scan linearly).
    fn axis_metrics(&self) -> Option<Vec<AxisMetric>>;

    /// Name, dimension, coordinate names and wrapping, as recorded in a file's header.
    fn info(&self) -> SpaceInfo;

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
