//! RRT (LaValle 1998) exactly as the tutorial's `rrt`: sample with goal bias, nearest,
//! steer by at most `step`, check the edge, add, test the goal ("within tolerance and visible").

use super::executor::{execute, Answer, Budget, Cx, RunHeader, Step, StepPlanner};
use super::{ParamError, PlanResult, Problem};
use crate::collision::MotionChecker;
use crate::emit;
use crate::event::{
    Event, GoalReached, LazyEdge, LazyStatus, Nearest, NodeAdded, NodeId, NodesPruned, Sample, SampleSkipped, Steer,
};
use crate::nn::{KdTree, LinearScan, NearestNeighbors, NnKind};
use crate::rng::PlannerRng;
use crate::sink::EventSink;
use crate::space::{State, StateSpace};
use serde::{Deserialize, Serialize};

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
    let header = RunHeader {
        planner: if lazy { "lazy-rrt" } else { "rrt" },
        space: problem.space.name(),
        params: || params_json(params, problem.goal_tolerance),
        start: &problem.start,
        goal: &problem.goal,
    };
    let budget = Budget { max_iter: params.max_iter, time_limit: params.time_limit, stop_at_first: !params.explore };
    Ok(if let (Some(axes), NnKind::KdTree) = (problem.space.axis_metrics(), params.nn) {
        execute(Rrt::new(problem, params, lazy, KdTree::with_axes(axes)), header, budget, rng, sink)
    } else {
        execute(Rrt::new(problem, params, lazy, LinearScan::default()), header, budget, rng, sink)
    })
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

/// RRT's (and lazy RRT's) state between iterations.
struct Rrt<'p, Sp: StateSpace, Mc, N> {
    problem: &'p Problem<'p, Sp, Mc>,
    params: &'p RrtParams,
    lazy: bool,
    tree: Tree<Sp::State>,
    index: N,
    /// Lazy: nodes removed with a subtree whose edge was found in collision.
    removed: Vec<bool>,
    /// Whether each node's edge from its parent has been checked (always, when not lazy).
    checked: Vec<bool>,
    /// The path found and its length.
    solution: Option<(Vec<Sp::State>, f64)>,
}

impl<'p, Sp: StateSpace, Mc: MotionChecker<Sp::State>, N: NearestNeighbors> Rrt<'p, Sp, Mc, N> {
    fn new(problem: &'p Problem<'p, Sp, Mc>, params: &'p RrtParams, lazy: bool, mut index: N) -> Self {
        index.insert(problem.start.coords());
        Rrt {
            problem,
            params,
            lazy,
            tree: Tree::new(problem.start.clone()),
            index,
            removed: vec![false],
            checked: vec![true],
            solution: None,
        }
    }

    /// Adds the goal to the tree as a child of `parent` with `cost`, and records it.
    fn add_goal<S: EventSink<Sp::State>>(&mut self, parent: NodeId, cost: f64, it: u64, sink: &mut S) -> NodeId {
        let goal = &self.problem.goal;
        let node = self.tree.len() as NodeId;
        self.index.insert(goal.coords());
        self.tree.push(goal.clone(), parent, cost);
        self.removed.push(false);
        emit!(
            sink,
            Event::NodeAdded(NodeAdded {
                iteration: it,
                node,
                parent: Some(parent),
                state: goal.clone(),
                cost,
                tree: 0
            })
        );
        node
    }

    /// The tree's path to `goal_id` is the solution.
    fn solved<R: ?Sized, S>(&mut self, goal_id: NodeId, cx: &mut Cx<'_, R, S>) {
        let path = trace_path(&self.tree, goal_id);
        let length = self.problem.space.path_length(&path);
        self.solution = Some((path, length));
        cx.solved(length);
    }

    /// Lazy: a candidate path through `new_id` (of cost `new_cost`, near the goal): the goal
    /// joins unchecked, then the path's unchecked edges are checked from the root; the first in
    /// collision goes, with the subtree below it.
    fn lazy_candidate<R: ?Sized, S: EventSink<Sp::State>>(
        &mut self,
        new_id: NodeId,
        new_cost: f64,
        cx: &mut Cx<'_, R, S>,
    ) {
        let (space, checker, goal) = (self.problem.space, self.problem.checker, &self.problem.goal);
        let it = cx.iteration();
        let goal_cost = new_cost + space.distance(self.tree.state(new_id), goal);
        let goal_id = self.add_goal(new_id, goal_cost, it, cx.sink);
        self.checked.push(false);
        emit!(
            cx.sink,
            Event::LazyEdge(LazyEdge { iteration: it, from: new_id, to: goal_id, status: LazyStatus::Deferred })
        );
        let mut ids = vec![goal_id];
        while let Some(p) = self.tree.parent(*ids.last().unwrap_or(&0)) {
            ids.push(p);
        }
        ids.reverse();
        for w in ids.windows(2) {
            let (p, c) = (w[0], w[1]);
            if self.checked[c as usize] {
                continue;
            }
            let (a, b) = (self.tree.state(p), self.tree.state(c));
            if checker.motion_free(a, b) {
                self.checked[c as usize] = true;
                emit!(cx.sink, Event::LazyEdge(LazyEdge { iteration: it, from: p, to: c, status: LazyStatus::Valid }));
                continue;
            }
            emit!(cx.sink, Event::LazyEdge(LazyEdge { iteration: it, from: p, to: c, status: LazyStatus::Removed }));
            super::record_rejection(cx.sink, checker, it, p, a, b, 0);
            // Children come after their parents: one pass collects the subtree.
            let mut pruned = Vec::new();
            for k in c as usize..self.tree.len() {
                let below = k == c as usize
                    || self.tree.parent(k as NodeId).is_some_and(|q| self.removed[q as usize] && q >= c);
                if below && !self.removed[k] {
                    self.removed[k] = true;
                    pruned.push(k as NodeId);
                }
            }
            emit!(cx.sink, Event::NodesPruned(NodesPruned { iteration: it, nodes: pruned }));
            return;
        }
        emit!(cx.sink, Event::GoalReached(GoalReached { iteration: it, node: goal_id, cost: goal_cost }));
        self.solved(goal_id, cx);
    }
}

impl<Sp: StateSpace, Mc: MotionChecker<Sp::State>, N: NearestNeighbors> StepPlanner<Sp::State> for Rrt<'_, Sp, Mc, N> {
    fn begin<R: PlannerRng + ?Sized, S: EventSink<Sp::State>>(&mut self, cx: &mut Cx<'_, R, S>) -> Step {
        super::record_root(cx.sink, 0, &self.problem.start, 0);
        Step::Continue
    }

    #[inline]
    fn step<R: PlannerRng + ?Sized, S: EventSink<Sp::State>>(&mut self, cx: &mut Cx<'_, R, S>) -> Step {
        let (space, checker, goal) = (self.problem.space, self.problem.checker, &self.problem.goal);
        let (params, lazy, it) = (self.params, self.lazy, cx.iteration());
        // The tutorial draws random() for the bias test even when the bias is 0.
        let goal_biased = cx.rng.random() < params.goal_bias;
        let sample = if goal_biased {
            goal.clone()
        } else {
            super::sampler::draw(&params.sampler, space, checker, cx.rng, it, 0, cx.sink)
        };
        emit!(cx.sink, Event::Sample(Sample { iteration: it, state: sample.clone(), goal_biased, tree: 0 }));
        let (tree, removed) = (&self.tree, &self.removed);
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
        let found = if lazy {
            self.index.nearest_bounded(sample.coords(), &dist)
        } else {
            self.index.nearest(sample.coords(), &dist)
        };
        let Some((near, d)) = found.filter(|(_, d)| d.is_finite()) else {
            return Step::Done;
        };
        emit!(cx.sink, Event::Nearest(Nearest { iteration: it, node: near, distance: d, tree: 0 }));
        if d == 0.0 {
            emit!(cx.sink, Event::SampleSkipped(SampleSkipped { iteration: it, node: near, tree: 0 }));
            return Step::Continue;
        }
        let from = self.tree.state(near);
        let steered = space.steer(from, &sample, d, params.step);
        let new = steered.state.clone();
        emit!(
            cx.sink,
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
            super::record_rejection(cx.sink, checker, it, near, from, &new, 0);
            return Step::Continue;
        }
        let new_id = self.tree.len() as NodeId;
        // An untruncated step lands on the sample itself as a rule, whose distance is `d`.
        let edge = if super::same_state(&new, &sample) { d } else { space.distance(from, &new) };
        let new_cost = self.tree.cost(near) + edge;
        self.index.insert(new.coords());
        self.tree.push(new.clone(), near, new_cost);
        self.removed.push(false);
        self.checked.push(!lazy);
        emit!(
            cx.sink,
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
                cx.sink,
                Event::LazyEdge(LazyEdge { iteration: it, from: near, to: new_id, status: LazyStatus::Deferred })
            );
        }
        if self.solution.is_some() || space.distance(&new, goal) > self.problem.goal_tolerance {
            return Step::Continue;
        }
        if lazy {
            self.lazy_candidate(new_id, new_cost, cx);
        } else if checker.motion_free(&new, goal) {
            let goal_cost = new_cost + space.distance(&new, goal);
            let goal_id = self.add_goal(new_id, goal_cost, it, cx.sink);
            self.checked.push(true);
            emit!(cx.sink, Event::GoalReached(GoalReached { iteration: it, node: goal_id, cost: goal_cost }));
            self.solved(goal_id, cx);
        } else {
            super::record_rejection(cx.sink, checker, it, new_id, &new, goal, 0);
        }
        Step::Continue
    }

    fn finish<R: PlannerRng + ?Sized, S: EventSink<Sp::State>>(self, _cx: &mut Cx<'_, R, S>) -> Answer<Sp::State> {
        Answer { path: self.solution, nodes: self.tree.len() as u64, queries: Vec::new() }
    }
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
