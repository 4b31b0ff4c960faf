//! RRT* (Karaman and Frazzoli 2011) exactly as the tutorial's `rrt_star`: steer as RRT, then
//! choose the cheapest collision-free parent in the near set, add, rewire the near set
//! through the new node, and propagate the cost change to the rewired node's descendants.
//!
//! It is anytime: it runs to the budget, recording a `best_cost` event whenever the best
//! solution improves. The goal is not added to the tree: the solution is the cheapest node
//! within the goal tolerance that sees the goal, plus that last segment (the tutorial's
//! `best`). `propagate: false` reproduces the bug the tutorial warns about: descendants keep
//! stale costs.

use super::executor::{execute, Answer, Budget, Cx, RunHeader, Step, StepPlanner};
use super::{ParamError, PlanResult, Problem, RrtParams};
use crate::collision::MotionChecker;
use crate::emit;
use crate::event::{
    BestCost, CandidateOutcome, CostsPropagated, EllipseChanged, Event, NearSet, Nearest, NodeAdded, NodeId,
    NodesPruned, ParentCandidate, Rewired, Sample, SampleSkipped, Steer,
};
use crate::nn::{KdTree, LinearScan, NearestNeighbors, NnKind};
use crate::rng::PlannerRng;
use crate::sink::EventSink;
use crate::space::{State, StateSpace};
use serde::{Deserialize, Serialize};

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
    /// The radius never exceeds this many steps (the tutorial's 2).
    #[serde(default = "two_steps")]
    pub radius_cap: f64,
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
            radius_cap: 2.0,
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
        if !(self.radius_cap.is_finite() && self.radius_cap > 0.0) {
            return Err(ParamError::new("radius_cap", format!("must be a finite number > 0, got {}", self.radius_cap)));
        }
        Ok(())
    }

    /// The near-set radius with `n` nodes in a `d`-dimensional space.
    pub fn radius(&self, n: usize, d: usize) -> f64 {
        let cap = self.radius_cap * self.base.step;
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
            o.insert("radius_cap".into(), self.radius_cap.into());
            if self.informed {
                o.insert("informed".into(), true.into());
            }
        }
        v
    }
}

fn two_steps() -> f64 {
    2.0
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
    let header = RunHeader {
        planner: if params.informed { "informed-rrt-star" } else { "rrt-star" },
        space: problem.space.name(),
        params: || params.to_json(problem.goal_tolerance),
        start: &problem.start,
        goal: &problem.goal,
    };
    let budget = Budget { max_iter: params.base.max_iter, time_limit: params.base.time_limit, stop_at_first: false };
    Ok(if let (Some(axes), NnKind::KdTree) = (problem.space.axis_metrics(), params.base.nn) {
        execute(Star::new(problem, params, KdTree::with_axes(axes)), header, budget, rng, sink)
    } else {
        execute(Star::new(problem, params, LinearScan::default()), header, budget, rng, sink)
    })
}

/// RRT*'s (and Informed RRT*'s) state between iterations.
struct Star<'p, Sp: StateSpace, Mc, N> {
    problem: &'p Problem<'p, Sp, Mc>,
    params: &'p RrtStarParams,
    t: StarTree<Sp::State>,
    index: N,
    /// Goal candidates: nodes within the goal tolerance that see the goal (positions never change).
    is_candidate: Vec<bool>,
    /// Nodes whose cost dropped (or that joined) this iteration. Costs only ever drop, so the
    /// best solution can only change through one of them: checking these instead of every
    /// candidate keeps the step independent of how many nodes crowd the goal region.
    touched: Vec<NodeId>,
    /// The best solution: its cost and the candidate it ends at.
    best: Option<(f64, NodeId)>,
    /// Scratch for propagation.
    stack: Vec<NodeId>,
    updated: Vec<(NodeId, f64)>,
}

impl<'p, Sp: StateSpace, Mc: MotionChecker<Sp::State>, N: NearestNeighbors> Star<'p, Sp, Mc, N> {
    fn new(problem: &'p Problem<'p, Sp, Mc>, params: &'p RrtStarParams, mut index: N) -> Self {
        index.insert(problem.start.coords());
        let t = StarTree {
            states: vec![problem.start.clone()],
            parent: vec![None],
            cost: vec![0.0],
            kids: vec![vec![]],
            pruned: vec![false],
        };
        let mut star = Star {
            problem,
            params,
            t,
            index,
            is_candidate: vec![false],
            touched: Vec::new(),
            best: None,
            stack: Vec::new(),
            updated: Vec::new(),
        };
        if star.sees_goal(&problem.start) {
            star.is_candidate[0] = true;
            star.touched.push(0);
        }
        star
    }

    fn sees_goal(&self, q: &Sp::State) -> bool {
        let (space, goal) = (self.problem.space, &self.problem.goal);
        space.distance(q, goal) <= self.problem.goal_tolerance && self.problem.checker.motion_free(q, goal)
    }

    /// Choose parent: the cheapest collision-free one in `near` (id order, first on ties),
    /// starting from nearest node `i` at `c_init`.
    fn choose_parent<S: EventSink<Sp::State>>(
        &self,
        near: &[NodeId],
        (i, c_init): (NodeId, f64),
        new: &Sp::State,
        it: u64,
        sink: &mut S,
    ) -> (NodeId, f64) {
        let (space, checker) = (self.problem.space, self.problem.checker);
        let (mut p_best, mut c_best) = (i, c_init);
        for &k in near.iter().filter(|&&k| k != i) {
            let q = &self.t.states[k as usize];
            let c = self.t.cost[k as usize] + space.distance(q, new);
            let outcome = if c < c_best {
                if checker.motion_free(q, new) {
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
        (p_best, c_best)
    }

    /// Rewires the near set through the new node `id` (at `new`, cost `c_new`), propagating
    /// each cost change to the rewired node's descendants.
    fn rewire<S: EventSink<Sp::State>>(&mut self, near: &[NodeId], id: NodeId, c_new: f64, it: u64, sink: &mut S) {
        let (space, checker) = (self.problem.space, self.problem.checker);
        let t = &mut self.t;
        for &k in near {
            let q = &t.states[k as usize];
            let new = &t.states[id as usize];
            let c = c_new + space.distance(new, q);
            if !(c < t.cost[k as usize] && checker.motion_free(new, q)) {
                continue;
            }
            let Some(old_parent) = t.parent[k as usize] else { continue };
            t.kids[old_parent as usize].retain(|&x| x != k);
            t.kids[id as usize].push(k);
            let old_cost = t.cost[k as usize];
            t.parent[k as usize] = Some(id);
            t.cost[k as usize] = c;
            self.touched.push(k);
            self.updated.clear();
            if self.params.propagate {
                self.stack.clear();
                self.stack.push(k);
                while let Some(u) = self.stack.pop() {
                    for j in 0..t.kids[u as usize].len() {
                        let v = t.kids[u as usize][j];
                        let cv = t.cost[u as usize] + space.distance(&t.states[u as usize], &t.states[v as usize]);
                        t.cost[v as usize] = cv;
                        self.updated.push((v, cv));
                        self.touched.push(v);
                        self.stack.push(v);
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
                    propagated: self.updated.len() as u32,
                })
            );
            if !self.updated.is_empty() && super::recording_on(sink) {
                sink.record(&Event::CostsPropagated(CostsPropagated {
                    iteration: it,
                    root: k,
                    nodes: self.updated.iter().map(|u| u.0).collect(),
                    costs: self.updated.iter().map(|u| u.1).collect(),
                }));
            }
        }
    }

    /// The best solution as it stands (costs may have dropped through rewiring): the cheapest
    /// touched candidate, the smallest id on ties; noted when it improves.
    fn update_best<R: ?Sized, S: EventSink<Sp::State>>(&mut self, cx: &mut Cx<'_, R, S>) {
        let (space, goal, it) = (self.problem.space, &self.problem.goal, cx.iteration());
        let (t, is_candidate) = (&self.t, &self.is_candidate);
        let now = self
            .touched
            .drain(..)
            .filter(|&k| is_candidate[k as usize] && !t.pruned[k as usize])
            .map(|k| (t.cost[k as usize] + space.distance(&t.states[k as usize], goal), k))
            .fold(None, |acc: Option<(f64, NodeId)>, x| match acc {
                Some(a) if a.0 < x.0 || (a.0 == x.0 && a.1 <= x.1) => Some(a),
                _ => Some(x),
            });
        let Some((c, k)) = now else { return };
        if self.best.is_some_and(|b| c >= b.0) {
            return;
        }
        self.best = Some((c, k));
        cx.solved(c);
        emit!(cx.sink, Event::BestCost(BestCost { iteration: it, node: k, cost: c }));
        if self.params.informed {
            informed_update(self.problem, &mut self.t, &mut self.index, c, it, cx.sink);
        }
    }
}

impl<Sp: StateSpace, Mc: MotionChecker<Sp::State>, N: NearestNeighbors> StepPlanner<Sp::State> for Star<'_, Sp, Mc, N> {
    fn begin<R: PlannerRng + ?Sized, S: EventSink<Sp::State>>(&mut self, cx: &mut Cx<'_, R, S>) -> Step {
        super::record_root(cx.sink, 0, &self.problem.start, 0);
        Step::Continue
    }

    #[inline]
    fn step<R: PlannerRng + ?Sized, S: EventSink<Sp::State>>(&mut self, cx: &mut Cx<'_, R, S>) -> Step {
        let (problem, params, it) = (self.problem, self.params, cx.iteration());
        let (space, checker, goal, p) = (problem.space, problem.checker, &problem.goal, &params.base);
        let goal_biased = cx.rng.random() < p.goal_bias;
        let sample = match self.best {
            _ if goal_biased => goal.clone(),
            Some((c, _)) if params.informed => space.sample_informed(cx.rng, &problem.start, goal, c),
            _ => super::sampler::draw(&p.sampler, space, checker, cx.rng, it, 0, cx.sink),
        };
        emit!(cx.sink, Event::Sample(Sample { iteration: it, state: sample.clone(), goal_biased, tree: 0 }));
        let t = &self.t;
        let dist = |id: NodeId| {
            if t.pruned[id as usize] {
                f64::INFINITY
            } else {
                space.distance(&t.states[id as usize], &sample)
            }
        };
        let Some((i, d)) = self.index.nearest(sample.coords(), &dist) else { return Step::Done };
        emit!(cx.sink, Event::Nearest(Nearest { iteration: it, node: i, distance: d, tree: 0 }));
        if d == 0.0 {
            emit!(cx.sink, Event::SampleSkipped(SampleSkipped { iteration: it, node: i, tree: 0 }));
            return Step::Continue;
        }
        let from = &t.states[i as usize];
        let steered = space.steer(from, &sample, d, p.step);
        let new = steered.state.clone();
        emit!(
            cx.sink,
            Event::Steer(Steer { iteration: it, from: i, state: new.clone(), truncated: steered.truncated, tree: 0 })
        );
        if !checker.steered_free(from, &steered) {
            super::record_rejection(cx.sink, checker, it, i, from, &new, 0);
            return Step::Continue;
        }
        // Near set, in id order (the tutorial's list comprehension).
        let n = t.states.len();
        let r = params.radius(n, space.dimension());
        let near = self.index.within(new.coords(), r, &|k: NodeId| {
            if t.pruned[k as usize] {
                f64::INFINITY
            } else {
                space.distance(&t.states[k as usize], &new)
            }
        });
        emit!(cx.sink, Event::NearSet(NearSet { iteration: it, radius: r, nodes: near.clone() }));
        // An untruncated step lands on the sample itself as a rule, whose distance is `d`.
        let edge = if super::same_state(&new, &sample) { d } else { space.distance(from, &new) };
        let (p_best, c_best) = self.choose_parent(&near, (i, t.cost[i as usize] + edge), &new, it, cx.sink);
        let id = n as NodeId;
        self.index.insert(new.coords());
        let t = &mut self.t;
        t.states.push(new.clone());
        t.parent.push(Some(p_best));
        t.cost.push(c_best);
        t.kids.push(Vec::new());
        t.pruned.push(false);
        t.kids[p_best as usize].push(id);
        emit!(
            cx.sink,
            Event::NodeAdded(NodeAdded {
                iteration: it,
                node: id,
                parent: Some(p_best),
                state: new.clone(),
                cost: c_best,
                tree: 0
            })
        );
        self.rewire(&near, id, c_best, it, cx.sink);
        self.is_candidate.push(false);
        if self.sees_goal(&new) {
            self.is_candidate[id as usize] = true;
            self.touched.push(id);
        }
        self.update_best(cx);
        Step::Continue
    }

    fn finish<R: PlannerRng + ?Sized, S: EventSink<Sp::State>>(self, _cx: &mut Cx<'_, R, S>) -> Answer<Sp::State> {
        let (space, goal) = (self.problem.space, &self.problem.goal);
        let path = self.best.map(|(_, k)| {
            let mut path = vec![goal.clone()];
            let mut cur = Some(k);
            while let Some(u) = cur {
                path.push(self.t.states[u as usize].clone());
                cur = self.t.parent[u as usize];
            }
            path.reverse();
            let length = space.path_length(&path);
            (path, length)
        });
        Answer { path, nodes: self.t.states.len() as u64, queries: Vec::new() }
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
