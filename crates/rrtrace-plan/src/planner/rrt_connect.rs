//! RRT-Connect (Kuffner and LaValle 2000): a start tree and a goal tree. Each iteration
//! extends the active tree one step towards a sample, then the other tree greedily connects
//! towards the new node (steps of `step` until it arrives or is stopped), then they swap.
//!
//! Node ids are global over both trees (the start is 0, the goal 1); every event names its
//! tree. A goal-biased sample is the other tree's root. Goal tolerance is not used: the trees
//! join exactly.

use super::{Outcome, ParamError, PlanResult, Problem, RrtParams};
use crate::collision::MotionChecker;
use crate::emit;
use crate::event::{
    ConnectAttempt, ConnectOutcome, Event, Nearest, NodeAdded, NodeId, OutcomeKind, Sample, SampleSkipped, Steer,
    TreeId, TreesJoined, TreesSwapped,
};
use crate::nn::{KdTree, LinearScan, NearestNeighbors, NnKind};
use crate::rng::PlannerRng;
use crate::sink::EventSink;
use crate::space::{State, StateSpace};
use std::time::Instant;

/// Both trees: states, parents and costs by global id; one nearest-neighbour index per tree.
struct Forest<Q, N> {
    states: Vec<Q>,
    parent: Vec<Option<NodeId>>,
    cost: Vec<f64>,
    /// Global ids of each tree's members, in the order of its index.
    members: [Vec<NodeId>; 2],
    index: [N; 2],
}

impl<Q: State, N: NearestNeighbors> Forest<Q, N> {
    fn add(&mut self, tree: TreeId, state: Q, parent: Option<NodeId>, cost: f64) -> NodeId {
        let id = self.states.len() as NodeId;
        self.index[tree as usize].insert(state.coords());
        self.members[tree as usize].push(id);
        self.states.push(state);
        self.parent.push(parent);
        self.cost.push(cost);
        id
    }

    fn branch(&self, mut k: NodeId) -> Vec<Q> {
        let mut path = vec![self.states[k as usize].clone()];
        while let Some(p) = self.parent[k as usize] {
            path.push(self.states[p as usize].clone());
            k = p;
        }
        path
    }
}

/// Result of one EXTEND step.
enum Step {
    /// A node was added; `true` if it is the target itself.
    Added(NodeId, bool),
    /// The target coincides with the nearest node.
    AtTarget(NodeId),
    /// The edge collides.
    Trapped(NodeId),
}

/// Runs RRT-Connect with RRT's parameters (`explore` is not used: it stops when the trees join).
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
    params.validate()?;
    problem.validate()?;
    super::record_started(
        sink,
        "rrt-connect",
        problem.space.name(),
        rng,
        || super::rrt::params_json(params, problem.goal_tolerance),
        &problem.start,
        &problem.goal,
    );
    Ok(if let (Some(axes), NnKind::KdTree) = (problem.space.axis_metrics(), params.nn) {
        grow(problem, params, rng, sink, [KdTree::with_axes(axes.clone()), KdTree::with_axes(axes)])
    } else {
        grow(problem, params, rng, sink, [LinearScan::default(), LinearScan::default()])
    })
}

fn grow<Sp, Mc, R, S, N>(
    problem: &Problem<'_, Sp, Mc>,
    params: &RrtParams,
    rng: &mut R,
    sink: &mut S,
    index: [N; 2],
) -> PlanResult<Sp::State>
where
    Sp: StateSpace,
    Mc: MotionChecker<Sp::State>,
    R: PlannerRng + ?Sized,
    S: EventSink<Sp::State>,
    N: NearestNeighbors,
{
    let space = problem.space;
    let mut f = Forest { states: Vec::new(), parent: Vec::new(), cost: Vec::new(), members: [vec![], vec![]], index };
    for (tree, root) in [(0u8, &problem.start), (1u8, &problem.goal)] {
        let id = f.add(tree, root.clone(), None, 0.0);
        super::record_root(sink, id, root, tree);
    }
    let clock = Instant::now();
    let mut first_seconds = 0.0;
    let deadline = super::deadline(params.time_limit);
    let mut active: TreeId = 0;
    let mut iterations = 0;
    let mut budget = OutcomeKind::IterationBudget;
    let mut solution = None;
    for it in 1..=params.max_iter {
        if let Some(stop) = super::budget_stop(sink, deadline) {
            budget = stop;
            break;
        }
        iterations = it;
        let goal_biased = rng.random() < params.goal_bias;
        let other = 1 - active;
        let sample = if goal_biased {
            f.states[other as usize].clone()
        } else {
            super::sampler::draw(&params.sampler, space, problem.checker, rng, it, active, sink)
        };
        emit!(sink, Event::Sample(Sample { iteration: it, state: sample.clone(), goal_biased, tree: active }));
        let step = extend(problem, params, &mut f, active, &sample, None, it, sink);
        let new = match step {
            Step::Added(id, _) => Some(id),
            Step::AtTarget(node) => {
                emit!(sink, Event::SampleSkipped(SampleSkipped { iteration: it, node, tree: active }));
                None
            }
            Step::Trapped(_) => None,
        };
        if let Some(new) = new {
            let target = f.states[new as usize].clone();
            if let Some((a, b)) = connect(problem, params, &mut f, other, &target, it, sink) {
                // a: node of `other` next to `new`; orient as (start tree node, goal tree node).
                let (s_node, g_node) = if active == 0 { (new, a) } else { (a, new) };
                let mut path = f.branch(s_node);
                path.reverse();
                if b {
                    // `a` coincides with the target: do not repeat the state.
                    path.pop();
                }
                path.extend(f.branch(g_node));
                let length = space.path_length(&path);
                emit!(
                    sink,
                    Event::TreesJoined(TreesJoined {
                        iteration: it,
                        start_node: s_node,
                        goal_node: g_node,
                        cost: length
                    })
                );
                first_seconds = clock.elapsed().as_secs_f64();
                solution = Some((path, length, it));
                break;
            }
        }
        active = other;
        emit!(sink, Event::TreesSwapped(TreesSwapped { iteration: it, active }));
    }
    let nodes = f.states.len() as u64;
    let (outcome, first) = match solution {
        Some((path, length, at)) => (Outcome::Solved { path, length }, Some(at)),
        None => (Outcome::NoSolution { budget }, None),
    };
    let interrupted = budget == OutcomeKind::Interrupted;
    super::record_finished(sink, iterations, nodes, &outcome, interrupted);
    PlanResult { interrupted, ..PlanResult::first_path(outcome, iterations, nodes, first, first_seconds) }
}

/// EXTEND: one step of `tree` towards `target`, from its nearest node (or from `from` when
/// given: during CONNECT the last added node is the nearest).
#[allow(clippy::too_many_arguments)]
fn extend<Sp, Mc, S, N>(
    problem: &Problem<'_, Sp, Mc>,
    params: &RrtParams,
    f: &mut Forest<Sp::State, N>,
    tree: TreeId,
    target: &Sp::State,
    from: Option<NodeId>,
    it: u64,
    sink: &mut S,
) -> Step
where
    Sp: StateSpace,
    Mc: MotionChecker<Sp::State>,
    S: EventSink<Sp::State>,
    N: NearestNeighbors,
{
    let (space, checker) = (problem.space, problem.checker);
    let (near, d) = match from {
        Some(id) => (id, space.distance(&f.states[id as usize], target)),
        None => {
            let members = &f.members[tree as usize];
            let states = &f.states;
            let dist = |k: u32| space.distance(&states[members[k as usize] as usize], target);
            let Some((k, d)) = f.index[tree as usize].nearest(target.coords(), &dist) else {
                return Step::Trapped(0);
            };
            let near = members[k as usize];
            emit!(sink, Event::Nearest(Nearest { iteration: it, node: near, distance: d, tree }));
            (near, d)
        }
    };
    if d == 0.0 {
        return Step::AtTarget(near);
    }
    let origin = f.states[near as usize].clone();
    let mut steered = space.steer(&origin, target, d, params.step);
    // A full step lands exactly on the target (so the trees can meet exactly).
    if !steered.truncated {
        steered.state = target.clone();
    }
    let (new, arrived) = (steered.state.clone(), !steered.truncated);
    emit!(sink, Event::Steer(Steer { iteration: it, from: near, state: new.clone(), truncated: !arrived, tree }));
    if !checker.steered_free(&origin, &steered) {
        super::record_rejection(sink, checker, it, near, &origin, &new, tree);
        return Step::Trapped(near);
    }
    // A full step is the target itself, whose distance from `origin` is `d`.
    let edge = if arrived { d } else { space.distance(&origin, &new) };
    let cost = f.cost[near as usize] + edge;
    let id = f.add(tree, new.clone(), Some(near), cost);
    emit!(sink, Event::NodeAdded(NodeAdded { iteration: it, node: id, parent: Some(near), state: new, cost, tree }));
    Step::Added(id, arrived)
}

/// CONNECT: `tree` steps greedily towards `target` (the other tree's new node) until
/// it arrives or is stopped. Returns the node of `tree` at the joining edge, and whether that
/// node is the target state itself, when it arrived.
#[allow(clippy::too_many_arguments)]
fn connect<Sp, Mc, S, N>(
    problem: &Problem<'_, Sp, Mc>,
    params: &RrtParams,
    f: &mut Forest<Sp::State, N>,
    tree: TreeId,
    target: &Sp::State,
    it: u64,
    sink: &mut S,
) -> Option<(NodeId, bool)>
where
    Sp: StateSpace,
    Mc: MotionChecker<Sp::State>,
    S: EventSink<Sp::State>,
    N: NearestNeighbors,
{
    let mut steps = 0u32;
    let mut last: Option<NodeId> = None;
    let (outcome, joined) = loop {
        match extend(problem, params, f, tree, target, last, it, sink) {
            Step::Added(id, reached) => {
                steps += 1;
                last = Some(id);
                if reached {
                    break (ConnectOutcome::Reached, Some((id, true)));
                }
            }
            Step::AtTarget(id) => break (ConnectOutcome::Reached, Some((id, true))),
            Step::Trapped(id) => {
                last = last.or(Some(id));
                break (if steps == 0 { ConnectOutcome::Trapped } else { ConnectOutcome::Advanced }, None);
            }
        }
    };
    emit!(
        sink,
        Event::ConnectAttempt(ConnectAttempt {
            iteration: it,
            tree,
            target: target.clone(),
            steps,
            outcome,
            last: last.unwrap_or(0),
        })
    );
    joined
}
