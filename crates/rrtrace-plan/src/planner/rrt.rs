//! RRT (LaValle 1998) exactly as the tutorial's `rrt`: sample with goal bias, nearest,
//! steer by at most `step`, check the edge, add, test the goal ("within tolerance and visible").

use super::{Outcome, ParamError, PlanResult, Problem};
use crate::collision::MotionChecker;
use crate::emit;
use crate::event::{
    Event, GoalReached, LazyEdge, LazyStatus, Nearest, NodeAdded, NodeId, NodesPruned, OutcomeKind, Sample,
    SampleSkipped, Steer,
};
use crate::nn::{KdTree, LinearScan, NearestNeighbors, NnKind};
use crate::rng::PlannerRng;
use crate::sink::EventSink;
use crate::space::{State, StateSpace};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// RRT parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RrtParams {
    /// Maximum step from the nearest node towards the sample (eta).
    pub step: f64,
    /// Probability of sampling the goal instead of a uniform state.
    pub goal_bias: f64,
    /// Iteration budget.
    pub max_iter: u64,
    /// Optional wall-clock budget in seconds (makes the stopping point machine-dependent).
    pub time_limit: Option<f64>,
    /// Keep growing after the goal is reached, until the budget (for timing and coverage).
    pub explore: bool,
    /// Nearest-neighbour index.
    pub nn: NnKind,
    /// Where samples come from (uniform unless a narrow-passage sampler is asked for).
    #[serde(default)]
    pub sampler: super::sampler::Sampler,
}

impl Default for RrtParams {
    /// The tutorial's defaults: step 0.5, goal bias 0.05, 5000 iterations.
    fn default() -> Self {
        RrtParams {
            step: 0.5,
            goal_bias: 0.05,
            max_iter: 5000,
            time_limit: None,
            explore: false,
            nn: NnKind::KdTree,
            sampler: super::sampler::Sampler::Uniform,
        }
    }
}

impl RrtParams {
    /// Checks every parameter; the error names the one at fault.
    pub fn validate(&self) -> Result<(), ParamError> {
        if !(self.step.is_finite() && self.step > 0.0) {
            return Err(ParamError::new("step", format!("must be a finite number > 0, got {}", self.step)));
        }
        self.sampler.validate()?;
        super::validate_budget(self.goal_bias, self.max_iter, self.time_limit)
    }
}

/// The planner parameters as recorded in `run_started`.
pub fn params_json(params: &RrtParams, goal_tol: f64) -> serde_json::Value {
    serde_json::json!({
        "step": params.step,
        "goal_bias": params.goal_bias,
        "goal_tol": goal_tol,
        "max_iter": params.max_iter,
        "time_limit": params.time_limit,
        "explore": params.explore,
        "nn": params.nn,
    })
}

/// Runs RRT. Deterministic for a given problem, parameters and random stream (unless
/// `time_limit` stops it). Every step goes to `sink`.
pub fn plan<Sp, Mc, R, S>(
    problem: &Problem<'_, Sp, Mc>,
    params: &RrtParams,
    rng: &mut R,
    sink: &mut S,
) -> Result<PlanResult<Sp::State>, ParamError>
where
    Sp: StateSpace,
    Mc: MotionChecker<Sp::State>,
    R: PlannerRng + ?Sized,
    S: EventSink<Sp::State>,
{
    plan_named(problem, params, false, rng, sink)
}

/// Lazy RRT: the tree grows with only its new states checked; each edge is deferred until a
/// candidate path to the goal exists, then the path's unchecked edges are checked from the
/// root, and the first in collision is removed with the subtree below it.
pub fn plan_lazy<Sp, Mc, R, S>(
    problem: &Problem<'_, Sp, Mc>,
    params: &RrtParams,
    rng: &mut R,
    sink: &mut S,
) -> Result<PlanResult<Sp::State>, ParamError>
where
    Sp: StateSpace,
    Mc: MotionChecker<Sp::State>,
    R: PlannerRng + ?Sized,
    S: EventSink<Sp::State>,
{
    plan_named(problem, params, true, rng, sink)
}

fn plan_named<Sp, Mc, R, S>(
    problem: &Problem<'_, Sp, Mc>,
    params: &RrtParams,
    lazy: bool,
    rng: &mut R,
    sink: &mut S,
) -> Result<PlanResult<Sp::State>, ParamError>
where
    Sp: StateSpace,
    Mc: MotionChecker<Sp::State>,
    R: PlannerRng + ?Sized,
    S: EventSink<Sp::State>,
{
    params.validate()?;
    problem.validate()?;
    super::record_started(
        sink,
        if lazy { "lazy-rrt" } else { "rrt" },
        problem.space.name(),
        rng,
        || params_json(params, problem.goal_tolerance),
        &problem.start,
        &problem.goal,
    );
    let result = if let (Some(axes), NnKind::KdTree) = (problem.space.axis_metrics(), params.nn) {
        grow(problem, params, lazy, rng, sink, KdTree::with_axes(axes))
    } else {
        grow(problem, params, lazy, rng, sink, LinearScan::default())
    };
    Ok(result)
}

/// The tree, one record a node: the nearest node's state, read for the distance to the
/// sample, brings its cost along in the same cache line (one miss an iteration, not two).
struct Tree<Q> {
    nodes: Vec<TreeNode<Q>>,
}

struct TreeNode<Q> {
    state: Q,
    cost: f64,
    parent: Option<NodeId>,
}

impl<Q> Tree<Q> {
    fn new(root: Q) -> Self {
        Tree { nodes: vec![TreeNode { state: root, cost: 0.0, parent: None }] }
    }
    fn push(&mut self, state: Q, parent: NodeId, cost: f64) {
        self.nodes.push(TreeNode { state, cost, parent: Some(parent) });
    }
    fn len(&self) -> usize {
        self.nodes.len()
    }
    fn state(&self, k: NodeId) -> &Q {
        &self.nodes[k as usize].state
    }
    fn cost(&self, k: NodeId) -> f64 {
        self.nodes[k as usize].cost
    }
    fn parent(&self, k: NodeId) -> Option<NodeId> {
        self.nodes[k as usize].parent
    }
}

fn grow<Sp, Mc, R, S, N>(
    problem: &Problem<'_, Sp, Mc>,
    params: &RrtParams,
    lazy: bool,
    rng: &mut R,
    sink: &mut S,
    mut index: N,
) -> PlanResult<Sp::State>
where
    Sp: StateSpace,
    Mc: MotionChecker<Sp::State>,
    R: PlannerRng + ?Sized,
    S: EventSink<Sp::State>,
    N: NearestNeighbors,
{
    let (space, checker, goal) = (problem.space, problem.checker, &problem.goal);
    let mut tree = Tree::new(problem.start.clone());
    // Lazy: nodes removed with a subtree whose edge was found in collision, and whether each
    // node's edge from its parent has been checked (always, when not lazy).
    let mut removed: Vec<bool> = vec![false];
    let mut checked: Vec<bool> = vec![true];
    index.insert(problem.start.coords());
    super::record_root(sink, 0, &problem.start, 0);
    let clock = Instant::now();
    let mut first_seconds = 0.0;
    let deadline = super::deadline(params.time_limit);
    let mut solution: Option<(Vec<Sp::State>, f64, u64)> = None;
    let mut iterations = 0u64;
    let mut budget = OutcomeKind::IterationBudget;
    for it in 1..=params.max_iter {
        if let Some(stop) = super::budget_stop(sink, deadline) {
            budget = stop;
            break;
        }
        iterations = it;
        // The tutorial draws random() for the bias test even when the bias is 0.
        let goal_biased = rng.random() < params.goal_bias;
        let sample = if goal_biased {
            goal.clone()
        } else {
            super::sampler::draw(&params.sampler, space, checker, rng, it, 0, sink)
        };
        emit!(sink, Event::Sample(Sample { iteration: it, state: sample.clone(), goal_biased, tree: 0 }));
        let dist = |id: NodeId| {
            // Only lazy RRT removes nodes (and reading the flags costs a cache miss a query).
            if lazy && removed[id as usize] {
                f64::INFINITY
            } else {
                space.distance(tree.state(id), &sample)
            }
        };
        // Lazy: removed nodes measure infinite, which the index's own norm does not know, so
        // every node that could beat the best is measured.
        let found =
            if lazy { index.nearest_bounded(sample.coords(), &dist) } else { index.nearest(sample.coords(), &dist) };
        let Some((near, d)) = found.filter(|(_, d)| d.is_finite()) else {
            break;
        };
        emit!(sink, Event::Nearest(Nearest { iteration: it, node: near, distance: d, tree: 0 }));
        if d == 0.0 {
            emit!(sink, Event::SampleSkipped(SampleSkipped { iteration: it, node: near, tree: 0 }));
            continue;
        }
        let from = tree.state(near);
        let steered = space.steer(from, &sample, d, params.step);
        let new = steered.state.clone();
        emit!(
            sink,
            Event::Steer(Steer {
                iteration: it,
                from: near,
                state: new.clone(),
                truncated: steered.truncated,
                tree: 0
            })
        );
        let admitted = if lazy { checker.state_free(&new) } else { checker.steered_free(from, &steered) };
        if !admitted {
            super::record_rejection(sink, checker, it, near, from, &new, 0);
            continue;
        }
        let new_id = tree.len() as NodeId;
        // An untruncated step lands on the sample itself as a rule, whose distance is `d`.
        let edge = if super::same_state(&new, &sample) { d } else { space.distance(from, &new) };
        let new_cost = tree.cost(near) + edge;
        index.insert(new.coords());
        tree.push(new.clone(), near, new_cost);
        removed.push(false);
        checked.push(!lazy);
        emit!(
            sink,
            Event::NodeAdded(NodeAdded {
                iteration: it,
                node: new_id,
                parent: Some(near),
                state: new.clone(),
                cost: new_cost,
                tree: 0
            })
        );
        if lazy {
            emit!(
                sink,
                Event::LazyEdge(LazyEdge { iteration: it, from: near, to: new_id, status: LazyStatus::Deferred })
            );
        }
        if lazy && solution.is_none() && space.distance(&new, goal) <= problem.goal_tolerance {
            // A candidate path: the goal joins unchecked, then the path's unchecked edges are
            // checked from the root; the first in collision goes, with the subtree below it.
            let goal_cost = new_cost + space.distance(&new, goal);
            let goal_id = add_goal(&mut tree, &mut index, goal, new_id, goal_cost, it, sink);
            removed.push(false);
            checked.push(false);
            emit!(
                sink,
                Event::LazyEdge(LazyEdge { iteration: it, from: new_id, to: goal_id, status: LazyStatus::Deferred })
            );
            let mut ids = vec![goal_id];
            while let Some(p) = tree.parent(*ids.last().unwrap_or(&0)) {
                ids.push(p);
            }
            ids.reverse();
            let mut valid = true;
            for w in ids.windows(2) {
                let (p, c) = (w[0], w[1]);
                if checked[c as usize] {
                    continue;
                }
                let (a, b) = (tree.state(p), tree.state(c));
                if checker.motion_free(a, b) {
                    checked[c as usize] = true;
                    emit!(sink, Event::LazyEdge(LazyEdge { iteration: it, from: p, to: c, status: LazyStatus::Valid }));
                    continue;
                }
                emit!(sink, Event::LazyEdge(LazyEdge { iteration: it, from: p, to: c, status: LazyStatus::Removed }));
                super::record_rejection(sink, checker, it, p, a, b, 0);
                // Children come after their parents: one pass collects the subtree.
                let mut pruned = Vec::new();
                for k in c as usize..tree.len() {
                    let below =
                        k == c as usize || tree.parent(k as NodeId).is_some_and(|q| removed[q as usize] && q >= c);
                    if below && !removed[k] {
                        removed[k] = true;
                        pruned.push(k as NodeId);
                    }
                }
                emit!(sink, Event::NodesPruned(NodesPruned { iteration: it, nodes: pruned }));
                valid = false;
                break;
            }
            if valid {
                emit!(sink, Event::GoalReached(GoalReached { iteration: it, node: goal_id, cost: goal_cost }));
                let path = trace_path(&tree, goal_id);
                let length = space.path_length(&path);
                first_seconds = clock.elapsed().as_secs_f64();
                solution = Some((path, length, it));
                if !params.explore {
                    break;
                }
            }
            continue;
        }
        if !lazy && solution.is_none() && space.distance(&new, goal) <= problem.goal_tolerance {
            if checker.motion_free(&new, goal) {
                let goal_cost = new_cost + space.distance(&new, goal);
                let goal_id = add_goal(&mut tree, &mut index, goal, new_id, goal_cost, it, sink);
                removed.push(false);
                checked.push(true);
                emit!(sink, Event::GoalReached(GoalReached { iteration: it, node: goal_id, cost: goal_cost }));
                let path = trace_path(&tree, goal_id);
                let length = space.path_length(&path);
                if solution.is_none() {
                    first_seconds = clock.elapsed().as_secs_f64();
                }
                solution = Some((path, length, it));
                if !params.explore {
                    break;
                }
            } else {
                super::record_rejection(sink, checker, it, new_id, &new, goal, 0);
            }
        }
    }
    let nodes = tree.len() as u64;
    let (outcome, first) = match solution {
        Some((path, length, at)) => (Outcome::Solved { path, length }, Some(at)),
        None => (Outcome::NoSolution { budget }, None),
    };
    let interrupted = budget == OutcomeKind::Interrupted;
    super::record_finished(sink, iterations, nodes, &outcome, interrupted);
    PlanResult { interrupted, ..PlanResult::first_path(outcome, iterations, nodes, first, first_seconds) }
}

/// Adds the goal to the tree as a child of `parent` with `cost`, and records it.
fn add_goal<Q: State, N: NearestNeighbors, S: EventSink<Q>>(
    tree: &mut Tree<Q>,
    index: &mut N,
    goal: &Q,
    parent: NodeId,
    cost: f64,
    it: u64,
    sink: &mut S,
) -> NodeId {
    let node = tree.len() as NodeId;
    index.insert(goal.coords());
    tree.push(goal.clone(), parent, cost);
    emit!(
        sink,
        Event::NodeAdded(NodeAdded { iteration: it, node, parent: Some(parent), state: goal.clone(), cost, tree: 0 })
    );
    node
}

fn trace_path<Q: Clone>(tree: &Tree<Q>, mut k: NodeId) -> Vec<Q> {
    let mut path = vec![tree.state(k).clone()];
    while let Some(p) = tree.parent(k) {
        path.push(tree.state(p).clone());
        k = p;
    }
    path.reverse();
    path
}
