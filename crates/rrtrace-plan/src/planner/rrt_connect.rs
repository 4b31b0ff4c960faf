//! RRT-Connect (Kuffner and LaValle 2000): a start tree and a goal tree. Each iteration
//! extends the active tree one step towards a sample, then the other tree greedily connects
//! towards the new node (steps of `step` until it arrives or is stopped), then they swap.
//!
//! Node ids are global over both trees (the start is 0, the goal 1); every event names its
//! tree. A goal-biased sample is the other tree's root. Goal tolerance is not used: the trees
//! join exactly.

use super::executor::{execute, Answer, Budget, Cx, RunHeader, Step, StepPlanner};
use super::{ParamError, PlanResult, Problem, RrtParams};
use crate::collision::MotionChecker;
use crate::emit;
use crate::event::{
    ConnectAttempt, ConnectOutcome, Event, Nearest, NodeAdded, NodeId, Sample, SampleSkipped, Steer, TreeId,
    TreesJoined, TreesSwapped,
};
use crate::nn::{KdTree, LinearScan, NearestNeighbors, NnKind};
use crate::rng::PlannerRng;
use crate::sink::EventSink;
use crate::space::{State, StateSpace};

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
enum Extend {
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
    let header = RunHeader {
        planner: "rrt-connect",
        space: problem.space.name(),
        params: || super::rrt::params_json(params, problem.goal_tolerance),
        start: &problem.start,
        goal: &problem.goal,
    };
    let budget = Budget { max_iter: params.max_iter, time_limit: params.time_limit, stop_at_first: true };
    Ok(if let (Some(axes), NnKind::KdTree) = (problem.space.axis_metrics(), params.nn) {
        let index = [KdTree::with_axes(axes.clone()), KdTree::with_axes(axes)];
        execute(Connect::new(problem, params, index), header, budget, rng, sink)
    } else {
        execute(
            Connect::new(problem, params, [LinearScan::default(), LinearScan::default()]),
            header,
            budget,
            rng,
            sink,
        )
    })
}

/// RRT-Connect's state between iterations.
struct Connect<'p, Sp: StateSpace, Mc, N> {
    problem: &'p Problem<'p, Sp, Mc>,
    params: &'p RrtParams,
    forest: Forest<Sp::State, N>,
    /// The tree that extends this iteration.
    active: TreeId,
    solution: Option<(Vec<Sp::State>, f64)>,
}

impl<'p, Sp: StateSpace, Mc: MotionChecker<Sp::State>, N: NearestNeighbors> Connect<'p, Sp, Mc, N> {
    fn new(problem: &'p Problem<'p, Sp, Mc>, params: &'p RrtParams, index: [N; 2]) -> Self {
        let mut forest =
            Forest { states: Vec::new(), parent: Vec::new(), cost: Vec::new(), members: [vec![], vec![]], index };
        forest.add(0, problem.start.clone(), None, 0.0);
        forest.add(1, problem.goal.clone(), None, 0.0);
        Connect { problem, params, forest, active: 0, solution: None }
    }
}

impl<Sp: StateSpace, Mc: MotionChecker<Sp::State>, N: NearestNeighbors> StepPlanner<Sp::State>
    for Connect<'_, Sp, Mc, N>
{
    fn begin<R: PlannerRng + ?Sized, S: EventSink<Sp::State>>(&mut self, cx: &mut Cx<'_, R, S>) -> Step {
        super::record_root(cx.sink, 0, &self.problem.start, 0);
        super::record_root(cx.sink, 1, &self.problem.goal, 1);
        Step::Continue
    }

    fn step<R: PlannerRng + ?Sized, S: EventSink<Sp::State>>(&mut self, cx: &mut Cx<'_, R, S>) -> Step {
        let (problem, params, f, it) = (self.problem, self.params, &mut self.forest, cx.iteration());
        let (active, other) = (self.active, 1 - self.active);
        let goal_biased = cx.rng.random() < params.goal_bias;
        let sample = if goal_biased {
            f.states[other as usize].clone()
        } else {
            super::sampler::draw(&params.sampler, problem.space, problem.checker, cx.rng, it, active, cx.sink)
        };
        emit!(cx.sink, Event::Sample(Sample { iteration: it, state: sample.clone(), goal_biased, tree: active }));
        let new = match extend(problem, params, f, active, &sample, None, it, cx.sink) {
            Extend::Added(id, _) => Some(id),
            Extend::AtTarget(node) => {
                emit!(cx.sink, Event::SampleSkipped(SampleSkipped { iteration: it, node, tree: active }));
                None
            }
            Extend::Trapped(_) => None,
        };
        if let Some(new) = new {
            let target = f.states[new as usize].clone();
            if let Some((a, b)) = connect(problem, params, f, other, &target, it, cx.sink) {
                // a: node of `other` next to `new`; orient as (start tree node, goal tree node).
                let (s_node, g_node) = if active == 0 { (new, a) } else { (a, new) };
                let mut path = f.branch(s_node);
                path.reverse();
                if b {
                    // `a` coincides with the target: do not repeat the state.
                    path.pop();
                }
                path.extend(f.branch(g_node));
                let length = problem.space.path_length(&path);
                emit!(
                    cx.sink,
                    Event::TreesJoined(TreesJoined {
                        iteration: it,
                        start_node: s_node,
                        goal_node: g_node,
                        cost: length
                    })
                );
                self.solution = Some((path, length));
                cx.solved(length);
                return Step::Done;
            }
        }
        self.active = other;
        emit!(cx.sink, Event::TreesSwapped(TreesSwapped { iteration: it, active: other }));
        Step::Continue
    }

    fn finish<R: PlannerRng + ?Sized, S: EventSink<Sp::State>>(self, _cx: &mut Cx<'_, R, S>) -> Answer<Sp::State> {
        Answer { path: self.solution, nodes: self.forest.states.len() as u64, queries: Vec::new() }
    }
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
) -> Extend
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
                return Extend::Trapped(0);
            };
            let near = members[k as usize];
            emit!(sink, Event::Nearest(Nearest { iteration: it, node: near, distance: d, tree }));
            (near, d)
        }
    };
    if d == 0.0 {
        return Extend::AtTarget(near);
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
        return Extend::Trapped(near);
    }
    // A full step is the target itself, whose distance from `origin` is `d`.
    let edge = if arrived { d } else { space.distance(&origin, &new) };
    let cost = f.cost[near as usize] + edge;
    let id = f.add(tree, new.clone(), Some(near), cost);
    emit!(sink, Event::NodeAdded(NodeAdded { iteration: it, node: id, parent: Some(near), state: new, cost, tree }));
    Extend::Added(id, arrived)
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
            Extend::Added(id, reached) => {
                steps += 1;
                last = Some(id);
                if reached {
                    break (ConnectOutcome::Reached, Some((id, true)));
                }
            }
            Extend::AtTarget(id) => break (ConnectOutcome::Reached, Some((id, true))),
            Extend::Trapped(id) => {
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
