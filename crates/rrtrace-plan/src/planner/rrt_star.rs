//! RRT* (Karaman and Frazzoli 2011) exactly as the tutorial's `rrt_star`: steer as RRT, then
//! choose the cheapest collision-free parent in the near set, add, rewire the near set
//! through the new node, and propagate the cost change to the rewired node's descendants.
//!
//! It is anytime: it runs to the budget, recording a `best_cost` event whenever the best
//! solution improves. The goal is not added to the tree: the solution is the cheapest node
//! within the goal tolerance that sees the goal, plus that last segment (the tutorial's
//! `best`). `propagate: false` reproduces the bug the tutorial warns about: descendants keep
//! stale costs.

use super::{Outcome, ParamError, PlanResult, Problem, RrtParams};
use crate::collision::MotionChecker;
use crate::emit;
use crate::event::{
    BestCost, CandidateOutcome, CostsPropagated, EllipseChanged, Event, NearSet, Nearest, NodeAdded, NodeId,
    NodesPruned, OutcomeKind, ParentCandidate, Rewired, Sample, SampleSkipped, Steer,
};
use crate::nn::{KdTree, LinearScan, NearestNeighbors, NnKind};
use crate::rng::PlannerRng;
use crate::sink::EventSink;
use crate::space::{State, StateSpace};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// How the near-set radius counts nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RadiusForm {
    /// `gamma * (log n / n)^(1/d)` with n the nodes in the tree.
    #[default]
    Standard,
    /// The tutorial's `gamma * sqrt(log(n + 1) / (n + 1))` (python mode).
    Tutorial,
}

/// RRT* parameters: RRT's plus the near-set constant and propagation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RrtStarParams {
    /// Step, goal bias, budget, index (`explore` is implied: RRT* runs to the budget).
    pub base: RrtParams,
    /// Near-set constant gamma (the tutorial's 6.0).
    pub gamma: f64,
    /// Update descendants' costs after a rewire (off only to show the bug).
    pub propagate: bool,
    /// Which radius formula.
    pub radius_form: RadiusForm,
    /// Informed RRT* (Gammell et al. 2014): once a solution exists, sample the ellipse of
    /// states that could improve it, and prune nodes that cannot.
    pub informed: bool,
}

impl Default for RrtStarParams {
    fn default() -> Self {
        RrtStarParams {
            base: RrtParams { max_iter: 3000, ..RrtParams::default() },
            gamma: 6.0,
            propagate: true,
            radius_form: RadiusForm::Standard,
            informed: false,
        }
    }
}

impl RrtStarParams {
    /// Checks every parameter; the error names the one at fault.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.base.validate()?;
        if !(self.gamma.is_finite() && self.gamma > 0.0) {
            return Err(ParamError::new("gamma", format!("must be a finite number > 0, got {}", self.gamma)));
        }
        Ok(())
    }

    /// The near-set radius with `n` nodes in a `d`-dimensional space.
    pub fn radius(&self, n: usize, d: usize) -> f64 {
        let cap = 2.0 * self.base.step;
        let n = match self.radius_form {
            RadiusForm::Standard => n as f64,
            RadiusForm::Tutorial => (n + 1) as f64,
        };
        let ratio = n.ln() / n;
        let shrink = if d == 2 { ratio.sqrt() } else { ratio.powf(1.0 / d as f64) };
        (self.gamma * shrink).min(cap)
    }

    /// The parameters as recorded in `run_started`.
    pub fn to_json(&self, goal_tol: f64) -> serde_json::Value {
        let mut v = super::rrt::params_json(&self.base, goal_tol);
        if let Some(o) = v.as_object_mut() {
            o.insert("gamma".into(), self.gamma.into());
            o.insert("propagate".into(), self.propagate.into());
            o.insert("radius_form".into(), serde_json::to_value(self.radius_form).unwrap_or_default());
            if self.informed {
                o.insert("informed".into(), true.into());
            }
        }
        v
    }
}

/// The tree with children lists (for propagation) and pruned flags.
struct StarTree<Q> {
    states: Vec<Q>,
    parent: Vec<Option<NodeId>>,
    cost: Vec<f64>,
    kids: Vec<Vec<NodeId>>,
    /// Pruned nodes (Informed RRT*): invisible to nearest and near-set searches.
    pruned: Vec<bool>,
}

/// Runs RRT* to the budget. Deterministic for a given problem, parameters and random stream
/// (unless `time_limit` stops it).
pub fn plan<Sp, Mc, R, S>(
    problem: &Problem<'_, Sp, Mc>,
    params: &RrtStarParams,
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
        if params.informed { "informed-rrt-star" } else { "rrt-star" },
        problem.space.name(),
        rng,
        || params.to_json(problem.goal_tolerance),
        &problem.start,
        &problem.goal,
    );
    Ok(if let (Some(axes), NnKind::KdTree) = (problem.space.axis_metrics(), params.base.nn) {
        grow(problem, params, rng, sink, KdTree::with_axes(axes))
    } else {
        grow(problem, params, rng, sink, LinearScan::default())
    })
}

fn grow<Sp, Mc, R, S, N>(
    problem: &Problem<'_, Sp, Mc>,
    params: &RrtStarParams,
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
    let p = &params.base;
    let mut t = StarTree {
        states: vec![problem.start.clone()],
        parent: vec![None],
        cost: vec![0.0],
        kids: vec![vec![]],
        pruned: vec![false],
    };
    index.insert(problem.start.coords());
    super::record_root(sink, 0, &problem.start, 0);
    // Goal candidates: nodes within the goal tolerance that see the goal (positions never change).
    let sees_goal = |q: &Sp::State| space.distance(q, goal) <= problem.goal_tolerance && checker.motion_free(q, goal);
    let mut is_candidate: Vec<bool> = vec![false];
    if sees_goal(&problem.start) {
        is_candidate[0] = true;
    }
    // Nodes whose cost dropped (or that joined) this iteration. Costs only ever drop, so the
    // best solution can only change through one of them: checking these instead of every
    // candidate keeps the step independent of how many nodes crowd the goal region.
    let mut touched: Vec<NodeId> = if is_candidate[0] { vec![0] } else { Vec::new() };
    let mut best: Option<(f64, NodeId)> = None;
    let mut first = None;
    let clock = Instant::now();
    let mut first_seconds = None;
    let mut improvements = Vec::new();
    let deadline = super::deadline(p.time_limit);
    let mut budget = OutcomeKind::IterationBudget;
    let mut iterations = 0;
    let mut stack: Vec<NodeId> = Vec::new();
    let mut updated: Vec<(NodeId, f64)> = Vec::new();
    for it in 1..=p.max_iter {
        if let Some(stop) = super::budget_stop(sink, deadline) {
            budget = stop;
            break;
        }
        iterations = it;
        let goal_biased = rng.random() < p.goal_bias;
        let sample = match best {
            _ if goal_biased => goal.clone(),
            Some((c, _)) if params.informed => space.sample_informed(rng, &problem.start, goal, c),
            _ => super::sampler::draw(&p.sampler, space, problem.checker, rng, it, 0, sink),
        };
        emit!(sink, Event::Sample(Sample { iteration: it, state: sample.clone(), goal_biased, tree: 0 }));
        let dist = |id: NodeId| {
            if t.pruned[id as usize] {
                f64::INFINITY
            } else {
                space.distance(&t.states[id as usize], &sample)
            }
        };
        let Some((i, d)) = index.nearest(sample.coords(), &dist) else { break };
        emit!(sink, Event::Nearest(Nearest { iteration: it, node: i, distance: d, tree: 0 }));
        if d == 0.0 {
            emit!(sink, Event::SampleSkipped(SampleSkipped { iteration: it, node: i, tree: 0 }));
            continue;
        }
        let from = t.states[i as usize].clone();
        let steered = space.steer(&from, &sample, d, p.step);
        let new = steered.state.clone();
        emit!(
            sink,
            Event::Steer(Steer { iteration: it, from: i, state: new.clone(), truncated: steered.truncated, tree: 0 })
        );
        if !checker.steered_free(&from, &steered) {
            super::record_rejection(sink, checker, it, i, &from, &new, 0);
            continue;
        }
        // Near set, in id order (the tutorial's list comprehension).
        let n = t.states.len();
        let r = params.radius(n, space.dimension());
        let near = index.within(new.coords(), r, &|k: NodeId| {
            if t.pruned[k as usize] {
                f64::INFINITY
            } else {
                space.distance(&t.states[k as usize], &new)
            }
        });
        emit!(sink, Event::NearSet(NearSet { iteration: it, radius: r, nodes: near.clone() }));
        // Choose parent: the cheapest collision-free one, first on ties.
        // An untruncated step lands on the sample itself as a rule, whose distance is `d`.
        let edge = if super::same_state(&new, &sample) { d } else { space.distance(&from, &new) };
        let mut c_best = t.cost[i as usize] + edge;
        let mut p_best = i;
        for &k in near.iter().filter(|&&k| k != i) {
            let q = &t.states[k as usize];
            let c = t.cost[k as usize] + space.distance(q, &new);
            let outcome = if c < c_best {
                if checker.motion_free(q, &new) {
                    c_best = c;
                    p_best = k;
                    CandidateOutcome::Accepted
                } else {
                    CandidateOutcome::RejectedCollision
                }
            } else {
                CandidateOutcome::RejectedCost
            };
            emit!(sink, Event::ParentCandidate(ParentCandidate { iteration: it, candidate: k, cost: c, outcome }));
        }
        let id = n as NodeId;
        index.insert(new.coords());
        t.states.push(new.clone());
        t.parent.push(Some(p_best));
        t.cost.push(c_best);
        t.kids.push(Vec::new());
        t.pruned.push(false);
        t.kids[p_best as usize].push(id);
        emit!(
            sink,
            Event::NodeAdded(NodeAdded {
                iteration: it,
                node: id,
                parent: Some(p_best),
                state: new.clone(),
                cost: c_best,
                tree: 0
            })
        );
        // Rewire the near set through the new node.
        for &k in &near {
            let q = t.states[k as usize].clone();
            let c = c_best + space.distance(&new, &q);
            if !(c < t.cost[k as usize] && checker.motion_free(&new, &q)) {
                continue;
            }
            let Some(old_parent) = t.parent[k as usize] else { continue };
            t.kids[old_parent as usize].retain(|&x| x != k);
            t.kids[id as usize].push(k);
            let old_cost = t.cost[k as usize];
            t.parent[k as usize] = Some(id);
            t.cost[k as usize] = c;
            touched.push(k);
            updated.clear();
            if params.propagate {
                stack.clear();
                stack.push(k);
                while let Some(u) = stack.pop() {
                    for j in 0..t.kids[u as usize].len() {
                        let v = t.kids[u as usize][j];
                        let cv = t.cost[u as usize] + space.distance(&t.states[u as usize], &t.states[v as usize]);
                        t.cost[v as usize] = cv;
                        updated.push((v, cv));
                        touched.push(v);
                        stack.push(v);
                    }
                }
            }
            emit!(
                sink,
                Event::Rewired(Rewired {
                    iteration: it,
                    node: k,
                    old_parent,
                    new_parent: id,
                    old_cost,
                    new_cost: c,
                    propagated: updated.len() as u32,
                })
            );
            if !updated.is_empty() && super::recording_on(sink) {
                sink.record(&Event::CostsPropagated(CostsPropagated {
                    iteration: it,
                    root: k,
                    nodes: updated.iter().map(|u| u.0).collect(),
                    costs: updated.iter().map(|u| u.1).collect(),
                }));
            }
        }
        is_candidate.push(false);
        if sees_goal(&new) {
            is_candidate[id as usize] = true;
            touched.push(id);
        }
        // The best solution as it stands (costs may have dropped through rewiring): the
        // cheapest touched candidate, the smallest id on ties.
        let now = touched
            .drain(..)
            .filter(|&k| is_candidate[k as usize] && !t.pruned[k as usize])
            .map(|k| (t.cost[k as usize] + space.distance(&t.states[k as usize], goal), k))
            .fold(None, |acc: Option<(f64, NodeId)>, x| match acc {
                Some(a) if a.0 < x.0 || (a.0 == x.0 && a.1 <= x.1) => Some(a),
                _ => Some(x),
            });
        if let Some((c, k)) = now {
            if best.is_none_or(|b| c < b.0) {
                best = Some((c, k));
                first.get_or_insert(it);
                first_seconds.get_or_insert_with(|| clock.elapsed().as_secs_f64());
                improvements.push((it, c));
                emit!(sink, Event::BestCost(BestCost { iteration: it, node: k, cost: c }));
                if params.informed {
                    informed_update(problem, &mut t, &mut index, c, it, sink);
                }
            }
        }
    }
    let nodes = t.states.len() as u64;
    let outcome = match best {
        Some((_, k)) => {
            let mut path = vec![goal.clone()];
            let mut cur = Some(k);
            while let Some(u) = cur {
                path.push(t.states[u as usize].clone());
                cur = t.parent[u as usize];
            }
            path.reverse();
            let length = space.path_length(&path);
            Outcome::Solved { path, length }
        }
        None => Outcome::NoSolution { budget },
    };
    let interrupted = budget == OutcomeKind::Interrupted;
    super::record_finished(sink, iterations, nodes, &outcome, interrupted);
    PlanResult {
        interrupted,
        outcome,
        iterations,
        nodes,
        first_solution_iteration: first,
        best_cost: best.map(|b| b.0),
        first_solution_seconds: first_seconds,
        improvements,
        queries: Vec::new(),
    }
}

/// Informed RRT*: records the new ellipse and prunes every node that cannot improve a
/// solution of cost `c_best` (outside the ellipse, with no descendant inside it).
fn informed_update<Sp, Mc, S, N>(
    problem: &Problem<'_, Sp, Mc>,
    t: &mut StarTree<Sp::State>,
    index: &mut N,
    c_best: f64,
    it: u64,
    sink: &mut S,
) where
    Sp: StateSpace,
    Mc: MotionChecker<Sp::State>,
    S: EventSink<Sp::State>,
    N: NearestNeighbors,
{
    let space = problem.space;
    let e =
        crate::space::Ellipse::new(space.workspace_point(&problem.start), space.workspace_point(&problem.goal), c_best);
    emit!(
        sink,
        Event::EllipseChanged(EllipseChanged {
            iteration: it,
            c_best,
            c_min: e.c_min,
            centre: e.centre,
            axes: e.axes,
            angle: e.angle,
        })
    );
    // Pre-order from the root; reversed, every node comes before its ancestors.
    let mut order = Vec::with_capacity(t.states.len());
    let mut stack = vec![0 as NodeId];
    while let Some(u) = stack.pop() {
        order.push(u);
        stack.extend(t.kids[u as usize].iter().copied());
    }
    let mut pruned = Vec::new();
    for &u in order.iter().rev() {
        let q = &t.states[u as usize];
        let f_hat = space.distance(&problem.start, q) + space.distance(q, &problem.goal);
        if u == 0 || f_hat <= c_best || !t.kids[u as usize].is_empty() {
            continue;
        }
        t.pruned[u as usize] = true;
        index.remove(u, q.coords());
        if let Some(p) = t.parent[u as usize] {
            t.kids[p as usize].retain(|&x| x != u);
        }
        pruned.push(u);
    }
    if !pruned.is_empty() {
        pruned.sort_unstable();
        emit!(sink, Event::NodesPruned(NodesPruned { iteration: it, nodes: pruned.clone() }));
    }
}
