//! PRM (Kavraki et al. 1996), multi-query: a roadmap of collision-free samples, each new
//! milestone connected to its `k` nearest earlier ones by checked edges (as OMPL's PRM
//! grows it), then every query answered by A* on the same roadmap.
//!
//! Iterations: one per draw while building (a draw inside an obstacle adds nothing), then
//! one per query. A query's start and goal join the roadmap as nodes connected the same way.

use super::{Outcome, ParamError, PlanResult, QueryAnswer};
use crate::collision::MotionChecker;
use crate::emit;
use crate::event::{
    Event, LazyEdge, LazyStatus, NodeAdded, NodeId, OutcomeKind, QueryExpansion, QueryResult, RoadmapEdge, Sample,
};
use crate::nn::{KdTree, LinearScan, NearestNeighbors};
use crate::rng::PlannerRng;
use crate::sink::EventSink;
use crate::space::{State, StateSpace};
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::time::Instant;

/// PRM parameters.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PrmParams {
    /// Milestones (collision-free samples) to place.
    pub nodes: u64,
    /// Each milestone connects to this many nearest earlier ones.
    pub k: u32,
    /// Instead of `k`: connect to every earlier milestone within this distance.
    pub radius: Option<f64>,
    /// Draw budget while building.
    pub max_draws: u64,
    /// Where milestones are drawn from (uniform unless a narrow-passage sampler is asked for).
    #[serde(default)]
    pub sampler: super::sampler::Sampler,
    /// Lazy PRM: connect milestones unchecked; check only the edges of a query's candidate
    /// path, remove those in collision and search again.
    #[serde(default)]
    pub lazy: bool,
    /// Wall-clock budget for the whole run, seconds: the build and every query's search stop
    /// at it (a query not answered by then has no path).
    #[serde(default)]
    pub time_limit: Option<f64>,
}

impl PrmParams {
    /// Checks the parameters, naming the one at fault.
    pub fn validate(&self) -> Result<(), ParamError> {
        if self.nodes == 0 {
            return Err(ParamError::new("prm_nodes", "must be at least 1"));
        }
        if self.k == 0 {
            return Err(ParamError::new("k", "must be at least 1"));
        }
        if let Some(r) = self.radius {
            if !(r.is_finite() && r > 0.0) {
                return Err(ParamError::new("prm_radius", format!("must be a finite number > 0, got {r}")));
            }
        }
        super::validate_budget(0.0, self.max_draws, self.time_limit)
    }
}

/// The roadmap: states, adjacency and the nearest-neighbour index over the states.
struct Roadmap<Q> {
    states: Vec<Q>,
    adj: Vec<Vec<(NodeId, f64)>>,
    index: Box<dyn NearestNeighbors>,
    /// Edges are added unchecked (lazy PRM).
    lazy: bool,
    /// Lazy PRM: the edges checked so far and found free, as (smaller id, larger id).
    valid: std::collections::BTreeSet<(NodeId, NodeId)>,
}

impl<Q: State> Roadmap<Q> {
    /// Adds `q` and connects it to its `k` nearest existing nodes (smallest id on ties), or
    /// with `radius` to every node within it, nearest first.
    #[allow(clippy::too_many_arguments)]
    fn add<Sp, Mc, S>(
        &mut self,
        space: &Sp,
        checker: &Mc,
        q: Q,
        (k, radius): (u32, Option<f64>),
        it: u64,
        sink: &mut S,
    ) -> NodeId
    where
        Sp: StateSpace<State = Q>,
        Mc: MotionChecker<Q>,
        S: EventSink<Q>,
    {
        let id = self.states.len() as NodeId;
        let states = &self.states;
        let dist = |j: NodeId| space.distance(&states[j as usize], &q);
        let near: Vec<(f64, NodeId)> = match radius {
            Some(r) => {
                let mut within: Vec<(f64, NodeId)> =
                    self.index.within(q.coords(), r, &dist).into_iter().map(|j| (dist(j), j)).collect();
                within.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                within
            }
            None => self.index.k_nearest(q.coords(), k as usize, &dist),
        };
        emit!(
            sink,
            Event::NodeAdded(NodeAdded { iteration: it, node: id, parent: None, state: q.clone(), cost: 0.0, tree: 0 })
        );
        self.index.insert(q.coords());
        self.states.push(q.clone());
        self.adj.push(Vec::new());
        for (d, j) in near {
            let other = self.states[j as usize].clone();
            if self.lazy {
                self.adj[id as usize].push((j, d));
                self.adj[j as usize].push((id, d));
                emit!(sink, Event::RoadmapEdge(RoadmapEdge { iteration: it, a: id, b: j, length: d }));
                emit!(sink, Event::LazyEdge(LazyEdge { iteration: it, from: id, to: j, status: LazyStatus::Deferred }));
            } else if checker.motion_free(&q, &other) {
                self.adj[id as usize].push((j, d));
                self.adj[j as usize].push((id, d));
                emit!(sink, Event::RoadmapEdge(RoadmapEdge { iteration: it, a: id, b: j, length: d }));
            } else {
                super::record_rejection(sink, checker, it, id, &q, &other, 0);
            }
        }
        id
    }
}

#[derive(PartialEq)]
struct Open {
    f: f64,
    seq: u64,
    node: NodeId,
    g: f64,
}
impl Eq for Open {}
impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        o.f.total_cmp(&self.f).then(o.seq.cmp(&self.seq))
    }
}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// Runs PRM: builds the roadmap, then answers `queries` (start, goal) in order.
pub fn plan<Sp, Mc, R, S>(
    space: &Sp,
    checker: &Mc,
    queries: &[(Sp::State, Sp::State)],
    params: &PrmParams,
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
    let Some((start, goal)) = queries.first().cloned() else {
        return Err(ParamError::new("queries", "PRM needs at least one query"));
    };
    super::record_started(
        sink,
        if params.lazy { "lazy-prm" } else { "prm" },
        space.name(),
        rng,
        || {
            let mut p = serde_json::json!({"prm_nodes": params.nodes, "k": params.k, "radius": params.radius,
                "max_iter": params.max_draws, "queries": queries.len()});
            if let (Some(t), Some(o)) = (params.time_limit, p.as_object_mut()) {
                o.insert("time_limit".into(), t.into());
            }
            p
        },
        &start,
        &goal,
    );
    let clock = Instant::now();
    let deadline = super::deadline(params.time_limit);
    let index: Box<dyn NearestNeighbors> = match space.axis_metrics() {
        Some(axes) => Box::new(KdTree::with_axes(axes)),
        None => Box::new(LinearScan::default()),
    };
    let mut map = Roadmap {
        states: Vec::new(),
        adj: Vec::new(),
        index,
        lazy: params.lazy,
        valid: std::collections::BTreeSet::new(),
    };
    let mut it = 0;
    let mut placed = 0;
    // Why the run stopped early (an interrupt, the time budget), if it did.
    let mut stopped: Option<OutcomeKind> = None;
    while placed < params.nodes && it < params.max_draws {
        if let Some(why) = super::budget_stop(sink, deadline) {
            stopped = Some(why);
            break;
        }
        it += 1;
        let q = super::sampler::draw(&params.sampler, space, checker, rng, it, 0, sink);
        emit!(sink, Event::Sample(Sample { iteration: it, state: q.clone(), goal_biased: false, tree: 0 }));
        if checker.state_free(&q) {
            map.add(space, checker, q, (params.k, params.radius), it, sink);
            placed += 1;
        }
    }
    let mut answers = Vec::new();
    for (qi, (s, g)) in queries.iter().enumerate() {
        if stopped.is_some() {
            break; // stopped while building, or out of time: later queries are not answered
        }
        it += 1;
        let a = map.add(space, checker, s.clone(), (params.k, params.radius), it, sink);
        let b = map.add(space, checker, g.clone(), (params.k, params.radius), it, sink);
        let search = Search { query: qi as u32, iteration: it, deadline };
        let (mut path_ids, mut cost, mut expansions) = astar(space, &map, a, b, &search, sink, &mut stopped);
        // Lazy: check the candidate's unchecked edges in order; remove the first in collision
        // and search again (each round removes an edge, so this ends).
        while let (true, Some(ids), None) = (map.lazy, &path_ids, stopped) {
            let bad = ids.windows(2).map(|w| (w[0], w[1])).find(|&(u, v)| {
                let key = (u.min(v), u.max(v));
                if map.valid.contains(&key) {
                    return false;
                }
                let (qa, qb) = (&map.states[u as usize], &map.states[v as usize]);
                if checker.motion_free(qa, qb) {
                    map.valid.insert(key);
                    emit!(sink, Event::LazyEdge(LazyEdge { iteration: it, from: u, to: v, status: LazyStatus::Valid }));
                    false
                } else {
                    true
                }
            });
            let Some((u, v)) = bad else { break };
            emit!(sink, Event::LazyEdge(LazyEdge { iteration: it, from: u, to: v, status: LazyStatus::Removed }));
            let (qa, qb) = (map.states[u as usize].clone(), map.states[v as usize].clone());
            super::record_rejection(sink, checker, it, u, &qa, &qb, 0);
            map.adj[u as usize].retain(|&(w, _)| w != v);
            map.adj[v as usize].retain(|&(w, _)| w != u);
            let (p, c, e) = astar(space, &map, a, b, &search, sink, &mut stopped);
            path_ids = p;
            cost = c;
            expansions += e;
        }
        let path: Option<Vec<Sp::State>> =
            path_ids.map(|ids| ids.iter().map(|&k| map.states[k as usize].clone()).collect());
        emit!(
            sink,
            Event::QueryResult(QueryResult {
                iteration: it,
                query: qi as u32,
                start_node: a,
                goal_node: b,
                found: path.is_some(),
                cost,
                path: path.clone().unwrap_or_default(),
                expansions,
            })
        );
        answers.push(QueryAnswer { start: s.clone(), goal: g.clone(), path, cost });
    }
    let first = answers.first();
    let outcome = match first.and_then(|a| a.path.as_ref().zip(a.cost)) {
        Some((p, _)) => Outcome::Solved { path: p.clone(), length: space.path_length(p) },
        None => Outcome::NoSolution { budget: stopped.unwrap_or(OutcomeKind::IterationBudget) },
    };
    let interrupted = stopped == Some(OutcomeKind::Interrupted);
    let nodes = map.states.len() as u64;
    super::record_finished(sink, it, nodes, &outcome, interrupted);
    let best_cost = first.and_then(|a| a.cost);
    let solved_at = best_cost.map(|_| it);
    Ok(PlanResult {
        outcome,
        iterations: it,
        nodes,
        first_solution_iteration: solved_at,
        best_cost,
        first_solution_seconds: solved_at.map(|_| clock.elapsed().as_secs_f64()),
        improvements: solved_at.iter().copied().zip(best_cost).collect(),
        queries: answers,
        interrupted,
    })
}

/// One query's search: which query, at which iteration, and the run's deadline.
struct Search {
    query: u32,
    iteration: u64,
    deadline: Option<Instant>,
}

/// A* from `a` to `b` on the roadmap, straight-line heuristic. Returns the node path, its
/// cost and the expansions; stops early (no path) when the run's budget says so, setting
/// `stopped` to why.
fn astar<Sp, S>(
    space: &Sp,
    map: &Roadmap<Sp::State>,
    a: NodeId,
    b: NodeId,
    search: &Search,
    sink: &mut S,
    stopped: &mut Option<OutcomeKind>,
) -> (Option<Vec<NodeId>>, Option<f64>, u32)
where
    Sp: StateSpace,
    S: EventSink<Sp::State>,
{
    let n = map.states.len();
    let h = |k: NodeId| space.distance(&map.states[k as usize], &map.states[b as usize]);
    let mut g = vec![f64::INFINITY; n];
    let mut came = vec![NodeId::MAX; n];
    let mut closed = vec![false; n];
    let mut open = BinaryHeap::new();
    g[a as usize] = 0.0;
    open.push(Open { f: h(a), seq: 0, node: a, g: 0.0 });
    let (mut seq, mut expansions) = (0u64, 0u32);
    let (query, it) = (search.query, search.iteration);
    while let Some(Open { node: u, g: gu, .. }) = open.pop() {
        if closed[u as usize] || gu > g[u as usize] {
            continue;
        }
        if let Some(why) = super::budget_stop(sink, search.deadline) {
            *stopped = Some(why);
            return (None, None, expansions);
        }
        closed[u as usize] = true;
        expansions += 1;
        emit!(sink, Event::QueryExpansion(QueryExpansion { iteration: it, query, node: u, g: gu, f: gu + h(u) }));
        if u == b {
            let mut path = vec![b];
            while let Some(&k) = path.last() {
                if k == a {
                    break;
                }
                path.push(came[k as usize]);
            }
            path.reverse();
            return (Some(path), Some(gu), expansions);
        }
        for &(v, w) in &map.adj[u as usize] {
            let gv = gu + w;
            if !closed[v as usize] && gv < g[v as usize] {
                g[v as usize] = gv;
                came[v as usize] = u;
                seq += 1;
                open.push(Open { f: gv + h(v), seq, node: v, g: gv });
            }
        }
    }
    (None, None, expansions)
}
