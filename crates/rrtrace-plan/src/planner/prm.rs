//! PRM (Kavraki et al. 1996), multi-query: a roadmap of collision-free samples, each new
//! milestone connected to its `k` nearest earlier ones by checked edges (as OMPL's PRM
//! grows it), then every query answered by A* on the same roadmap.
//!
//! Iterations: one per draw while building (a draw inside an obstacle adds nothing), then
//! one per query. A query's start and goal join the roadmap as nodes connected the same way.

use super::executor::{execute, Answer, Budget, Cx, RunHeader, Step, StepPlanner};
use super::{ParamError, PlanResult, QueryAnswer};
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
    let Some((start, goal)) = queries.first() else {
        return Err(ParamError::new("queries", "PRM needs at least one query"));
    };
    let header = RunHeader {
        planner: if params.lazy { "lazy-prm" } else { "prm" },
        space: space.name(),
        params: || {
            let mut p = serde_json::json!({"prm_nodes": params.nodes, "k": params.k, "radius": params.radius,
                "max_iter": params.max_draws, "queries": queries.len()});
            if let (Some(t), Some(o)) = (params.time_limit, p.as_object_mut()) {
                o.insert("time_limit".into(), t.into());
            }
            p
        },
        start,
        goal,
    };
    // The draws, then one iteration a query.
    let max_iter = params.max_draws.saturating_add(queries.len() as u64);
    let budget = Budget { max_iter, time_limit: params.time_limit, stop_at_first: false };
    let index: Box<dyn NearestNeighbors> = match space.axis_metrics() {
        Some(axes) => Box::new(KdTree::with_axes(axes)),
        None => Box::new(LinearScan::default()),
    };
    let map = Roadmap { states: Vec::new(), adj: Vec::new(), index, lazy: params.lazy, valid: Default::default() };
    let prm = Prm { space, checker, queries, params, map, draws: 0, placed: 0, answers: Vec::new() };
    Ok(execute(prm, header, budget, rng, sink))
}

/// PRM's state between iterations.
struct Prm<'p, Sp: StateSpace, Mc> {
    space: &'p Sp,
    checker: &'p Mc,
    queries: &'p [(Sp::State, Sp::State)],
    params: &'p PrmParams,
    map: Roadmap<Sp::State>,
    /// Draws so far.
    draws: u64,
    /// Milestones placed so far.
    placed: u64,
    /// The queries answered so far, in order.
    answers: Vec<QueryAnswer<Sp::State>>,
}

impl<Sp: StateSpace, Mc: MotionChecker<Sp::State>> Prm<'_, Sp, Mc> {
    /// Answers the next query on the roadmap; `Err` with why when the budget stopped its search.
    fn query<R: ?Sized, S: EventSink<Sp::State>>(&mut self, cx: &mut Cx<'_, R, S>) -> Result<(), OutcomeKind> {
        let (space, checker, params, it) = (self.space, self.checker, self.params, cx.iteration());
        let qi = self.answers.len();
        let (s, g) = &self.queries[qi];
        let map = &mut self.map;
        let a = map.add(space, checker, s.clone(), (params.k, params.radius), it, cx.sink);
        let b = map.add(space, checker, g.clone(), (params.k, params.radius), it, cx.sink);
        let search = Search { query: qi as u32, from: a, to: b };
        let mut stopped = None;
        let (mut path_ids, mut cost, mut expansions) = astar(space, map, &search, cx, &mut stopped);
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
                    emit!(
                        cx.sink,
                        Event::LazyEdge(LazyEdge { iteration: it, from: u, to: v, status: LazyStatus::Valid })
                    );
                    false
                } else {
                    true
                }
            });
            let Some((u, v)) = bad else { break };
            emit!(cx.sink, Event::LazyEdge(LazyEdge { iteration: it, from: u, to: v, status: LazyStatus::Removed }));
            let (qa, qb) = (map.states[u as usize].clone(), map.states[v as usize].clone());
            super::record_rejection(cx.sink, checker, it, u, &qa, &qb, 0);
            map.adj[u as usize].retain(|&(w, _)| w != v);
            map.adj[v as usize].retain(|&(w, _)| w != u);
            let (p, c, e) = astar(space, map, &search, cx, &mut stopped);
            path_ids = p;
            cost = c;
            expansions += e;
        }
        let path: Option<Vec<Sp::State>> =
            path_ids.map(|ids| ids.iter().map(|&k| map.states[k as usize].clone()).collect());
        emit!(
            cx.sink,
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
        if let (0, Some(c)) = (qi, cost) {
            cx.solved(c);
        }
        self.answers.push(QueryAnswer { start: s.clone(), goal: g.clone(), path, cost });
        stopped.map_or(Ok(()), Err)
    }
}

impl<Sp: StateSpace, Mc: MotionChecker<Sp::State>> StepPlanner<Sp::State> for Prm<'_, Sp, Mc> {
    fn begin<R: PlannerRng + ?Sized, S: EventSink<Sp::State>>(&mut self, _cx: &mut Cx<'_, R, S>) -> Step {
        Step::Continue
    }

    fn step<R: PlannerRng + ?Sized, S: EventSink<Sp::State>>(&mut self, cx: &mut Cx<'_, R, S>) -> Step {
        let (space, checker, params, it) = (self.space, self.checker, self.params, cx.iteration());
        if self.placed < params.nodes && self.draws < params.max_draws {
            self.draws += 1;
            let q = super::sampler::draw(&params.sampler, space, checker, cx.rng, it, 0, cx.sink);
            emit!(cx.sink, Event::Sample(Sample { iteration: it, state: q.clone(), goal_biased: false, tree: 0 }));
            if checker.state_free(&q) {
                self.map.add(space, checker, q, (params.k, params.radius), it, cx.sink);
                self.placed += 1;
            }
            return Step::Continue;
        }
        match self.query(cx) {
            Err(why) => Step::Stopped(why),
            Ok(()) if self.answers.len() == self.queries.len() => Step::Done,
            Ok(()) => Step::Continue,
        }
    }

    fn finish<R: PlannerRng + ?Sized, S: EventSink<Sp::State>>(self, _cx: &mut Cx<'_, R, S>) -> Answer<Sp::State> {
        let path = self.answers.first().and_then(|a| a.path.clone()).map(|p| {
            let length = self.space.path_length(&p);
            (p, length)
        });
        Answer { path, nodes: self.map.states.len() as u64, queries: self.answers }
    }
}

/// One query's search: which query, from and to which roadmap nodes.
struct Search {
    query: u32,
    from: NodeId,
    to: NodeId,
}

/// A* from `search.from` to `search.to` on the roadmap, straight-line heuristic. Returns the
/// node path, its cost and the expansions; stops early (no path) when the run's budget says
/// so, setting `stopped` to why.
fn astar<Sp, R, S>(
    space: &Sp,
    map: &Roadmap<Sp::State>,
    search: &Search,
    cx: &mut Cx<'_, R, S>,
    stopped: &mut Option<OutcomeKind>,
) -> (Option<Vec<NodeId>>, Option<f64>, u32)
where
    Sp: StateSpace,
    R: ?Sized,
    S: EventSink<Sp::State>,
{
    let (a, b) = (search.from, search.to);
    let n = map.states.len();
    let h = |k: NodeId| space.distance(&map.states[k as usize], &map.states[b as usize]);
    let mut g = vec![f64::INFINITY; n];
    let mut came = vec![NodeId::MAX; n];
    let mut closed = vec![false; n];
    let mut open = BinaryHeap::new();
    g[a as usize] = 0.0;
    open.push(Open { f: h(a), seq: 0, node: a, g: 0.0 });
    let (mut seq, mut expansions) = (0u64, 0u32);
    let (query, it) = (search.query, cx.iteration());
    while let Some(Open { node: u, g: gu, .. }) = open.pop() {
        if closed[u as usize] || gu > g[u as usize] {
            continue;
        }
        if let Some(why) = cx.budget_stop() {
            *stopped = Some(why);
            return (None, None, expansions);
        }
        closed[u as usize] = true;
        expansions += 1;
        emit!(cx.sink, Event::QueryExpansion(QueryExpansion { iteration: it, query, node: u, g: gu, f: gu + h(u) }));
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
