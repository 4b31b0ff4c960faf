//! Planners. Each is a pure function of its problem, parameters and random source,
//! generic over an [`EventSink`](crate::sink::EventSink) that sees every step, and each is a
//! step function run by the one [`executor`], which owns budgets, timing and the run's first
//! and last events.

pub mod executor;
pub mod grid_astar;
pub mod kino_rrt;
pub mod prm;
pub mod rrt;
pub mod rrt_connect;
pub mod rrt_star;
pub mod sampler;

pub use rrt::{plan as plan_rrt, RrtParams};
pub use rrt_connect::plan as plan_rrt_connect;
pub use rrt_star::{plan as plan_rrt_star, RrtStarParams};

use crate::collision::MotionChecker;
use crate::event::OutcomeKind;
use crate::space::StateSpace;

pub use rrtrace_core::sink::recording_on;

/// Checks the budget parameters every sampling planner shares; the error names the one at fault.
pub(crate) fn validate_budget(goal_bias: f64, max_iter: u64, time_limit: Option<f64>) -> Result<(), ParamError> {
    if !(0.0..=1.0).contains(&goal_bias) {
        return Err(ParamError::new("goal_bias", format!("must be in [0, 1], got {goal_bias}")));
    }
    if max_iter == 0 {
        return Err(ParamError::new("max_iter", "must be at least 1"));
    }
    if let Some(t) = time_limit {
        if !(t.is_finite() && t > 0.0) {
            return Err(ParamError::new("time_limit", format!("must be a finite number of seconds > 0, got {t}")));
        }
    }
    Ok(())
}

/// Whether two states have the same coordinates bit for bit (so the same state, and the
/// same distance to anything: a distance measured to one serves for the other).
pub(crate) fn same_state<Q: crate::space::State>(a: &Q, b: &Q) -> bool {
    let (a, b) = (a.coords(), b.coords());
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// A planning query: a space, a collision checker, start, goal and goal tolerance.
#[derive(Debug)]
pub struct Problem<'a, Sp: StateSpace, Mc> {
    /// The configuration space.
    pub space: &'a Sp,
    /// The collision checker.
    pub checker: &'a Mc,
    /// Start state (must be collision-free).
    pub start: Sp::State,
    /// Goal state.
    pub goal: Sp::State,
    /// A node within this distance of the goal that can see it connects to it.
    pub goal_tolerance: f64,
}

impl<Sp: StateSpace, Mc: MotionChecker<Sp::State>> Problem<'_, Sp, Mc> {
    /// Checks that start and goal are collision-free.
    pub fn validate(&self) -> Result<(), ParamError> {
        if !self.checker.state_free(&self.start) {
            return Err(ParamError::new("start", "lies inside an obstacle"));
        }
        if !self.checker.state_free(&self.goal) {
            return Err(ParamError::new("goal", "lies inside an obstacle"));
        }
        if !(self.goal_tolerance.is_finite() && self.goal_tolerance > 0.0) {
            return Err(ParamError::new(
                "goal_tol",
                format!("must be a finite number > 0, got {}", self.goal_tolerance),
            ));
        }
        Ok(())
    }
}

/// A parameter is out of range. Names the parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("parameter `{name}`: {message}")]
pub struct ParamError {
    /// The parameter (`step`, `goal_bias`, ...).
    pub name: String,
    /// What is wrong with it.
    pub message: String,
}

impl ParamError {
    /// A new error about parameter `name`.
    pub fn new(name: impl Into<String>, message: impl Into<String>) -> Self {
        ParamError { name: name.into(), message: message.into() }
    }
}

/// How a run ended. "No solution within the budget" is an outcome, not an error.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome<Q> {
    /// A path from start to goal.
    Solved {
        /// Waypoints, start first, goal last.
        path: Vec<Q>,
        /// Its length.
        length: f64,
    },
    /// No path within the budget; which budget ran out.
    NoSolution {
        /// [`OutcomeKind::IterationBudget`] or [`OutcomeKind::TimeBudget`].
        budget: OutcomeKind,
    },
}

/// What a run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanResult<Q> {
    /// Solved or not.
    pub outcome: Outcome<Q>,
    /// Iterations run.
    pub iterations: u64,
    /// Nodes in the tree (including start, and the goal when connected).
    pub nodes: u64,
    /// Iteration at which the first path was found.
    pub first_solution_iteration: Option<u64>,
    /// The solution's cost as the planner computed it (RRT*: the tutorial's `best`, from the
    /// tree's recorded costs, stale without propagation; others: the path length).
    pub best_cost: Option<f64>,
    /// Wall-clock seconds from the start of planning to the first path.
    pub first_solution_seconds: Option<f64>,
    /// Every improvement of the solution: (iteration, cost). One entry for planners that stop
    /// at their first path; the anytime curve for RRT*.
    pub improvements: Vec<(u64, f64)>,
    /// Multi-query planners (PRM): every query's answer, the map's own first.
    pub queries: Vec<QueryAnswer<Q>>,
    /// Stopped from outside before the budget ran out (the outcome then holds the best path
    /// so far, or no solution with budget [`OutcomeKind::Interrupted`]).
    pub interrupted: bool,
}

/// One query's answer from a multi-query planner.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct QueryAnswer<Q> {
    /// The query's start.
    pub start: Q,
    /// The query's goal.
    pub goal: Q,
    /// The path, if found.
    pub path: Option<Vec<Q>>,
    /// Its cost.
    pub cost: Option<f64>,
}

impl<Q> Outcome<Q> {
    /// The outcome kind.
    pub fn kind(&self) -> OutcomeKind {
        match self {
            Outcome::Solved { .. } => OutcomeKind::Solved,
            Outcome::NoSolution { budget } => *budget,
        }
    }

    /// The path's length, if solved.
    pub fn length(&self) -> Option<f64> {
        match self {
            Outcome::Solved { length, .. } => Some(*length),
            Outcome::NoSolution { .. } => None,
        }
    }
}

impl<Q> PlanResult<Q> {
    /// The result of a planner that stops at its first path (found at `first`, after
    /// `first_seconds`): its best cost is that path's length.
    pub fn first_path(
        outcome: Outcome<Q>,
        iterations: u64,
        nodes: u64,
        first: Option<u64>,
        first_seconds: f64,
    ) -> Self {
        let best_cost = outcome.length();
        PlanResult {
            outcome,
            iterations,
            nodes,
            first_solution_iteration: first,
            best_cost,
            first_solution_seconds: first.map(|_| first_seconds),
            improvements: first.iter().copied().zip(best_cost).collect(),
            queries: Vec::new(),
            interrupted: false,
        }
    }
}

/// Records the `finished` event of a run ending with `outcome`.
pub(crate) fn record_finished<Q: Clone, S: crate::sink::EventSink<Q>>(
    sink: &mut S,
    iterations: u64,
    nodes: u64,
    outcome: &Outcome<Q>,
    interrupted: bool,
) {
    if recording_on(sink) {
        let path = match outcome {
            Outcome::Solved { path, .. } => path.clone(),
            Outcome::NoSolution { .. } => Vec::new(),
        };
        sink.record(&crate::event::Event::Finished(crate::event::Finished {
            iteration: iterations,
            outcome: if interrupted { OutcomeKind::Interrupted } else { outcome.kind() },
            nodes,
            path,
            path_length: outcome.length(),
        }));
    }
}

/// Records an edge from node `from_id` (at `from`) to `to` that failed its check, with the
/// obstacle it hits first and the contact point (computed only when recording).
#[allow(clippy::too_many_arguments)]
pub(crate) fn record_rejection<Q: Clone, Mc: MotionChecker<Q>, S: crate::sink::EventSink<Q>>(
    sink: &mut S,
    checker: &Mc,
    iteration: u64,
    from_id: crate::event::NodeId,
    from: &Q,
    to: &Q,
    tree: crate::event::TreeId,
) {
    if recording_on(sink) {
        let hit = checker.first_collision(from, to);
        sink.record(&crate::event::Event::EdgeRejected(crate::event::EdgeRejected {
            iteration,
            from: from_id,
            to: to.clone(),
            obstacle: hit.and_then(|h| h.obstacle),
            contact: hit.and_then(|h| h.contact),
            tree,
        }));
    }
}

/// Records a root node (no parent, cost 0) of `tree` at iteration 0.
pub(crate) fn record_root<Q: Clone, S: crate::sink::EventSink<Q>>(
    sink: &mut S,
    node: crate::event::NodeId,
    state: &Q,
    tree: crate::event::TreeId,
) {
    if recording_on(sink) {
        sink.record(&crate::event::Event::NodeAdded(crate::event::NodeAdded {
            iteration: 0,
            node,
            parent: None,
            state: state.clone(),
            cost: 0.0,
            tree,
        }));
    }
}

impl<Q> PlanResult<Q> {
    /// The same result, marked interrupted when `interrupted`.
    pub fn interrupted_if(mut self, interrupted: bool) -> Self {
        self.interrupted = interrupted;
        self
    }

    /// The path, if solved.
    pub fn path(&self) -> Option<&[Q]> {
        match &self.outcome {
            Outcome::Solved { path, .. } => Some(path),
            Outcome::NoSolution { .. } => None,
        }
    }
    /// The outcome kind.
    pub fn outcome_kind(&self) -> OutcomeKind {
        if self.interrupted {
            return OutcomeKind::Interrupted;
        }
        match &self.outcome {
            Outcome::Solved { .. } => OutcomeKind::Solved,
            Outcome::NoSolution { budget } => *budget,
        }
    }
}
