//! Kinodynamic RRT for the car, as the tutorial describes it: "the steer step simulates the
//! system forward under a sampled or chosen control for a short duration, so every edge is a
//! feasible trajectory. Nodes then hold full state, including velocity." Plain RRT: it never
//! rewires.
//!
//! Each iteration samples a state (goal-biased), takes the nearest node under the space's
//! metric, simulates every candidate control from it for `duration` and keeps the one whose
//! end state the metric puts nearest the sample, then checks that whole trajectory with the
//! certified checker (every piece between integration states, the footprint at its heading).
//! A trajectory that enters the goal region ends there. Costs are times.
//!
//! Observability: the candidates and their scores ([`ControlsSampled`]), the simulated
//! trajectory with its first colliding state ([`TrajectorySimulated`]), and, when recording,
//! the metric's regret ([`MetricRegret`]): how much closer to the sample another node would
//! have got than the one the metric chose, the number behind "a poor metric makes the tree
//! extend from nodes that cannot reach the sample".

use super::executor::{execute, Answer, Budget, Cx, RunHeader, Step, StepPlanner};
use super::{ParamError, PlanResult};
use crate::collision::MotionChecker;
use crate::emit;
use crate::event::{
    ControlsSampled, EdgeRejected, Event, GoalReached, MetricRegret, Nearest, NodeAdded, NodeId, PathTrajectory,
    Sample, SampleSkipped, Steer, TrajectorySimulated,
};
use crate::nn::{KdTree, LinearScan, NearestNeighbors, NnKind};
use crate::rng::PlannerRng;
use crate::sink::EventSink;
use crate::space::{CarControl, CarSpace, StateSpace};
use serde::{Deserialize, Serialize};

/// Which controls a steer tries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControlSet {
    /// `k` controls drawn uniformly from `[-max_accel, max_accel] x [-max_steer, max_steer]`.
    Random(u32),
    /// The nine extremes and zeros: `{-max_accel, 0, max_accel} x {-max_steer, 0, max_steer}`.
    Fixed,
}

/// Kinodynamic RRT parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KinoRrtParams {
    /// Probability of sampling the goal state instead of a uniform one.
    pub goal_bias: f64,
    /// Iteration budget.
    pub max_iter: u64,
    /// Optional wall-clock budget, seconds.
    pub time_limit: Option<f64>,
    /// Nearest-neighbour index.
    pub nn: NnKind,
    /// How long each candidate control is simulated, seconds.
    pub duration: f64,
    /// The candidate controls.
    pub controls: ControlSet,
    /// Nodes (nearest the sample by position) metric regret compares the chosen one with;
    /// 0: no regret measured. Measured only when recording.
    pub regret_nodes: u32,
    /// Where samples come from (uniform unless a narrow-passage sampler is asked for).
    #[serde(default)]
    pub sampler: super::sampler::Sampler,
}

/// The most candidate controls per steer.
pub const MAX_CONTROLS: u32 = 1000;

impl KinoRrtParams {
    /// Checks every parameter; the error names the one at fault.
    pub fn validate(&self, space: &CarSpace) -> Result<(), ParamError> {
        super::validate_budget(self.goal_bias, self.max_iter, self.time_limit)?;
        let most = 10_000.0 * space.car.dt;
        if !(self.duration.is_finite() && self.duration > 0.0 && self.duration <= most) {
            return Err(ParamError::new(
                "duration",
                format!("must be in (0, {most}] seconds (10,000 integration steps), got {}", self.duration),
            ));
        }
        if let ControlSet::Random(k) = self.controls {
            if !(1..=MAX_CONTROLS).contains(&k) {
                return Err(ParamError::new("controls", format!("must be in 1..={MAX_CONTROLS}, got {k}")));
            }
        }
        if self.regret_nodes > 10_000 {
            return Err(ParamError::new("regret_nodes", format!("must be at most 10000, got {}", self.regret_nodes)));
        }
        Ok(())
    }
}

struct Tree {
    states: Vec<[f64; 4]>,
    parent: Vec<Option<NodeId>>,
    cost: Vec<f64>,
    /// The control and duration of the edge into each node (the root's is unused).
    edge: Vec<(CarControl, f64)>,
}

/// Runs kinodynamic RRT from `start` to the goal region around `goal` (position within
/// `goal_tolerance`, heading and speed within the car's tolerances). Deterministic for a given
/// problem, parameters and random stream (unless `time_limit` stops it).
#[allow(clippy::too_many_arguments)]
pub fn plan<Mc, R, S>(
    space: &CarSpace,
    checker: &Mc,
    start: [f64; 4],
    goal: [f64; 4],
    goal_tolerance: f64,
    params: &KinoRrtParams,
    params_json: serde_json::Value,
    rng: &mut R,
    sink: &mut S,
) -> Result<PlanResult<[f64; 4]>, ParamError>
where
    Mc: MotionChecker<[f64; 4]>,
    R: PlannerRng + ?Sized,
    S: EventSink<[f64; 4]>,
{
    params.validate(space)?;
    if !checker.state_free(&start) {
        return Err(ParamError::new("start", "lies inside an obstacle"));
    }
    if !(goal_tolerance.is_finite() && goal_tolerance > 0.0) {
        return Err(ParamError::new("goal_tol", format!("must be a finite number > 0, got {goal_tolerance}")));
    }
    let header =
        RunHeader { planner: "kino-rrt", space: space.name(), params: || params_json, start: &start, goal: &goal };
    let budget = Budget { max_iter: params.max_iter, time_limit: params.time_limit, stop_at_first: true };
    let problem = KinoProblem { space, checker, start, goal, goal_tolerance };
    Ok(match (space.axis_metrics(), params.nn) {
        (Some(axes), NnKind::KdTree) => {
            execute(Kino::new(problem, params, KdTree::with_axes(axes)), header, budget, rng, sink)
        }
        _ => execute(Kino::new(problem, params, LinearScan::default()), header, budget, rng, sink),
    })
}

/// The car's planning query.
struct KinoProblem<'p, Mc> {
    space: &'p CarSpace,
    checker: &'p Mc,
    start: [f64; 4],
    goal: [f64; 4],
    goal_tolerance: f64,
}

/// Kinodynamic RRT's state between iterations.
struct Kino<'p, Mc, N> {
    problem: KinoProblem<'p, Mc>,
    params: &'p KinoRrtParams,
    tree: Tree,
    index: N,
    /// The node that entered the goal region.
    reached: Option<NodeId>,
}

impl<'p, Mc: MotionChecker<[f64; 4]>, N: NearestNeighbors> Kino<'p, Mc, N> {
    fn new(problem: KinoProblem<'p, Mc>, params: &'p KinoRrtParams, mut index: N) -> Self {
        let start = problem.start;
        let tree = Tree { states: vec![start], parent: vec![None], cost: vec![0.0], edge: vec![([0.0; 2], 0.0)] };
        index.insert(&start);
        Kino { problem, params, tree, index, reached: None }
    }

    /// Records what a steer from `near` towards `sample` tried and chose, and the
    /// trajectory it simulated (`failure`: where it first fails).
    #[allow(clippy::too_many_arguments)]
    fn record_steer<S: EventSink<[f64; 4]>>(
        &self,
        it: u64,
        near: NodeId,
        sample: &[f64; 4],
        candidates: (&[CarControl], &[[f64; 4]], &[f64], usize),
        (states, duration): (&[[f64; 4]], f64),
        failure: Option<(u32, Option<u32>)>,
        sink: &mut S,
    ) {
        if !super::recording_on(sink) {
            return;
        }
        let (space, params) = (self.problem.space, self.params);
        let (controls, ends, scores, chosen) = candidates;
        let end = *states.last().unwrap_or(&self.tree.states[near as usize]);
        sink.record(&Event::ControlsSampled(Box::new(ControlsSampled {
            iteration: it,
            from: near,
            duration: params.duration,
            controls: controls.to_vec(),
            ends: ends.to_vec(),
            scores: scores.to_vec(),
            chosen: chosen as u32,
        })));
        sink.record(&Event::Steer(Steer { iteration: it, from: near, state: end, truncated: false, tree: 0 }));
        if params.regret_nodes > 0 {
            sink.record(&Event::MetricRegret(regret(it, space, &self.tree, near, ends, controls, sample, params)));
        }
        sink.record(&Event::TrajectorySimulated(Box::new(TrajectorySimulated {
            iteration: it,
            from: near,
            control: controls[chosen],
            duration,
            dt: space.car.dt,
            states: states.to_vec(),
            valid: failure.is_none(),
            first_collision: failure.map(|f| f.0),
            obstacle: failure.and_then(|f| f.1),
        })));
        if let Some((at, obstacle)) = failure {
            let hit = states[at as usize];
            sink.record(&Event::EdgeRejected(EdgeRejected {
                iteration: it,
                from: near,
                to: end,
                obstacle,
                contact: Some([hit[0], hit[1]]),
                tree: 0,
            }));
        }
    }
}

impl<Mc: MotionChecker<[f64; 4]>, N: NearestNeighbors> StepPlanner<[f64; 4]> for Kino<'_, Mc, N> {
    fn begin<R: PlannerRng + ?Sized, S: EventSink<[f64; 4]>>(&mut self, cx: &mut Cx<'_, R, S>) -> Step {
        let p = &self.problem;
        super::record_root(cx.sink, 0, &p.start, 0);
        if p.space.in_goal_region(&p.start, &p.goal, p.goal_tolerance) {
            self.reached = Some(0);
            cx.solved(0.0);
            return Step::Done;
        }
        Step::Continue
    }

    fn step<R: PlannerRng + ?Sized, S: EventSink<[f64; 4]>>(&mut self, cx: &mut Cx<'_, R, S>) -> Step {
        let (p, params, it) = (&self.problem, self.params, cx.iteration());
        let (space, checker, goal) = (p.space, p.checker, p.goal);
        let goal_biased = cx.rng.random() < params.goal_bias;
        let sample = if goal_biased {
            goal
        } else {
            super::sampler::draw(&params.sampler, space, checker, cx.rng, it, 0, cx.sink)
        };
        emit!(cx.sink, Event::Sample(Sample { iteration: it, state: sample, goal_biased, tree: 0 }));
        let tree = &self.tree;
        let dist = |id: NodeId| space.distance(&tree.states[id as usize], &sample);
        let Some((near, d)) = self.index.nearest_bounded(&sample, &dist) else { return Step::Done };
        emit!(cx.sink, Event::Nearest(Nearest { iteration: it, node: near, distance: d, tree: 0 }));
        if d == 0.0 {
            emit!(cx.sink, Event::SampleSkipped(SampleSkipped { iteration: it, node: near, tree: 0 }));
            return Step::Continue;
        }
        let from = tree.states[near as usize];
        let controls = candidates(space, params.controls, cx.rng);
        let trajectories: Vec<Vec<[f64; 4]>> =
            controls.iter().map(|&c| space.simulate(&from, c, params.duration)).collect();
        let ends: Vec<[f64; 4]> = trajectories.iter().map(|t| *t.last().unwrap_or(&from)).collect();
        let scores: Vec<f64> = ends.iter().map(|e| space.distance(e, &sample)).collect();
        let chosen = (0..scores.len()).fold(0, |best, i| if scores[i] < scores[best] { i } else { best });
        let control = controls[chosen];
        let mut states = Vec::with_capacity(trajectories[chosen].len() + 1);
        states.push(from);
        states.extend_from_slice(&trajectories[chosen]);
        // A trajectory that enters the goal region stops there.
        let entered = states.iter().skip(1).position(|s| space.in_goal_region(s, &goal, p.goal_tolerance));
        let mut duration = params.duration;
        if let Some(k) = entered {
            states.truncate(k + 2);
            duration = space.time_of(k + 1, params.duration);
        }
        let end = *states.last().unwrap_or(&from);
        let failure = first_failure(space, checker, &states);
        let tried = (&controls[..], &ends[..], &scores[..], chosen);
        self.record_steer(it, near, &sample, tried, (&states, duration), failure, cx.sink);
        if failure.is_some() {
            return Step::Continue;
        }
        let id = self.tree.states.len() as NodeId;
        let cost = self.tree.cost[near as usize] + duration;
        self.index.insert(&end);
        let tree = &mut self.tree;
        tree.states.push(end);
        tree.parent.push(Some(near));
        tree.cost.push(cost);
        tree.edge.push((control, duration));
        emit!(
            cx.sink,
            Event::NodeAdded(NodeAdded { iteration: it, node: id, parent: Some(near), state: end, cost, tree: 0 })
        );
        if entered.is_none() {
            return Step::Continue;
        }
        emit!(cx.sink, Event::GoalReached(GoalReached { iteration: it, node: id, cost }));
        self.reached = Some(id);
        cx.solved(cost);
        Step::Done
    }

    fn finish<R: PlannerRng + ?Sized, S: EventSink<[f64; 4]>>(self, cx: &mut Cx<'_, R, S>) -> Answer<[f64; 4]> {
        let (tree, space) = (&self.tree, self.problem.space);
        let path = self.reached.map(|id| {
            let chain = chain_to(tree, id);
            if super::recording_on(cx.sink) {
                cx.sink.record(&Event::PathTrajectory(Box::new(path_trajectory(space, tree, &chain, cx.iteration()))));
            }
            let path: Vec<[f64; 4]> = chain.iter().map(|&k| tree.states[k as usize]).collect();
            (path, tree.cost[id as usize])
        });
        Answer { path, nodes: tree.states.len() as u64, queries: Vec::new() }
    }
}

/// The candidate controls of one steer (drawing from `rng` for a random set).
fn candidates<R: PlannerRng + ?Sized>(space: &CarSpace, set: ControlSet, rng: &mut R) -> Vec<CarControl> {
    let (a, d) = (space.car.max_accel, space.car.max_steer);
    match set {
        ControlSet::Random(k) => (0..k).map(|_| [rng.uniform(-a, a), rng.uniform(-d, d)]).collect(),
        ControlSet::Fixed => [-a, 0.0, a].iter().flat_map(|&acc| [-d, 0.0, d].map(|s| [acc, s])).collect(),
    }
}

/// Where the trajectory `states` (the node's state first) first fails: the index of the first
/// state outside the bounds or whose piece from the previous state collides, with the obstacle.
fn first_failure<Mc: MotionChecker<[f64; 4]>>(
    space: &CarSpace,
    checker: &Mc,
    states: &[[f64; 4]],
) -> Option<(u32, Option<u32>)> {
    let bounds = space.bounds();
    for (i, w) in states.windows(2).enumerate() {
        if !bounds.contains([w[1][0], w[1][1]]) {
            return Some((i as u32 + 1, None));
        }
        if !checker.motion_free(&w[0], &w[1]) {
            let obstacle = checker.first_collision(&w[0], &w[1]).and_then(|c| c.obstacle);
            return Some((i as u32 + 1, obstacle));
        }
    }
    None
}

/// Node ids from the root to `k`.
fn chain_to(tree: &Tree, mut k: NodeId) -> Vec<NodeId> {
    let mut chain = vec![k];
    while let Some(p) = tree.parent[k as usize] {
        chain.push(p);
        k = p;
    }
    chain.reverse();
    chain
}

/// The path's trajectory, re-simulated from each edge's control (the simulation is
/// deterministic: the same states as the tree's edges).
fn path_trajectory(space: &CarSpace, tree: &Tree, chain: &[NodeId], iteration: u64) -> PathTrajectory<[f64; 4]> {
    let mut times = vec![0.0];
    let mut states = vec![tree.states[chain[0] as usize]];
    let (mut controls, mut durations) = (Vec::new(), Vec::new());
    for w in chain.windows(2) {
        let (control, duration) = tree.edge[w[1] as usize];
        let t0 = *times.last().unwrap_or(&0.0);
        let from = tree.states[w[0] as usize];
        for (i, s) in space.simulate(&from, control, duration).into_iter().enumerate() {
            times.push(t0 + space.time_of(i + 1, duration));
            states.push(s);
        }
        controls.push(control);
        durations.push(duration);
    }
    PathTrajectory { iteration, times, states, controls, durations }
}

/// The iteration's metric regret: the chosen node against the `regret_nodes` nodes nearest
/// the sample by position, each simulated under the same candidate controls, measured by the
/// weighted state norm from the sample.
#[allow(clippy::too_many_arguments)]
fn regret(
    iteration: u64,
    space: &CarSpace,
    tree: &Tree,
    chosen: NodeId,
    chosen_ends: &[[f64; 4]],
    controls: &[CarControl],
    sample: &[f64; 4],
    params: &KinoRrtParams,
) -> MetricRegret {
    let reach_of_ends = |ends: &mut dyn Iterator<Item = [f64; 4]>| {
        ends.map(|e| space.weighted_distance(&e, sample)).fold(f64::INFINITY, f64::min)
    };
    let chosen_reach = reach_of_ends(&mut chosen_ends.iter().copied());
    let mut by_position: Vec<(f64, NodeId)> = tree
        .states
        .iter()
        .enumerate()
        .map(|(i, s)| ((s[0] - sample[0]).hypot(s[1] - sample[1]), i as NodeId))
        .collect();
    let k = (params.regret_nodes as usize).min(by_position.len());
    if k < by_position.len() {
        by_position.select_nth_unstable_by(k, |a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        by_position.truncate(k);
    }
    by_position.sort_by_key(|&(_, id)| id);
    let (mut best, mut best_reach, mut nodes) = (chosen, chosen_reach, 1u32);
    for &(_, id) in &by_position {
        if id == chosen {
            continue;
        }
        nodes += 1;
        let from = tree.states[id as usize];
        let reach = reach_of_ends(
            &mut controls.iter().map(|&c| *space.simulate(&from, c, params.duration).last().unwrap_or(&from)),
        );
        if reach < best_reach {
            (best, best_reach) = (id, reach);
        }
    }
    MetricRegret { iteration, chosen, chosen_reach, best, best_reach, nodes }
}
