//! Answers from recordings: summaries, one iteration, one node's life, and diffs.
//! Everything here works on a stream of decoded events (from [`crate::read::McapEvents`], or
//! a [`crate::read::Recording`]'s vector), in one pass and bounded memory.

pub mod compare;
pub mod edges;
pub mod region;
mod snapshot;
pub mod voronoi;

pub use snapshot::{CollidingSegment, CurrentStep, SamplerCost, SnapNode, Snapshot, TunnelEdge};

use crate::event::{Event, EventKind, OutcomeKind};
use crate::read::{replay, Recording, TreeState};
use crate::recording::RunHeader;
use serde::Serialize;
use std::collections::BTreeMap;

/// What `inspect` reports about a whole recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordingSummary {
    /// The run's inputs.
    pub header: RunHeader,
    /// The run's outcome as `plan` and `bench` name it: the planner's, or `path_collides` for
    /// a run whose path the certified re-check rejects; `unfinished` without a `finished`
    /// event (a killed run). In JSON: `outcome`.
    #[serde(rename = "outcome")]
    pub verdict: &'static str,
    /// The planner's own outcome (`None` if the recording has no `finished` event, e.g. a
    /// killed run). In JSON: `planner_outcome` (`outcome` is the verdict).
    #[serde(rename = "planner_outcome")]
    pub outcome: Option<OutcomeKind>,
    /// Iterations recorded.
    pub iterations: u64,
    /// Nodes added.
    pub nodes: u64,
    /// Events per kind.
    pub counts: BTreeMap<String, u64>,
    /// Rejected edges / steer attempts; for planners we did not write, which report motion
    /// checks and no steps, invalid motion checks / motion checks.
    pub rejection_rate: f64,
    /// What `rejection_rate` is a share of: `"steps"` or `"motion checks"`.
    pub rejection_of: &'static str,
    /// Iteration at which the goal was first reached.
    pub first_solution_iteration: Option<u64>,
    /// Raw path length.
    pub path_length: Option<f64>,
    /// Shortcut path length.
    pub shortcut_length: Option<f64>,
    /// Kinodynamic planners: metric regret over the recording, when it holds any.
    pub regret: Option<RegretSummary>,
    /// Narrow-passage samplers: what the samples cost, when the recording holds any.
    pub sampler: Option<SamplerCost>,
    /// The time-parameterised trajectory's duration and the stop-at-every-waypoint one.
    pub timed: Option<(f64, f64)>,
    /// Lazy planners: edges deferred, checked late and free, checked late and removed.
    pub lazy: Option<[u64; 3]>,
    /// `rrtrace replan`: how it ended, and the cycles that were stale.
    pub replan: Option<(crate::event::ReplanFinished, u32)>,
    /// Runs whose check was not certified: what the certified checker found going over
    /// their paths (`path_checked`), when the recording holds any.
    pub path_checks: Option<PathChecks>,
}

/// What the `path_checked` events of a recording say.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct PathChecks {
    /// Paths checked.
    pub paths: u64,
    /// Of those, paths with a colliding segment.
    pub colliding_paths: u64,
    /// Colliding segments over all paths.
    pub colliding_segments: u64,
    /// The first colliding segments, up to [`PathChecks::LISTED`]: (path, query, segment).
    pub first: Vec<(crate::event::CheckedPath, u32, crate::event::PathCollision)>,
    /// The smallest clearance over the paths.
    pub min_clearance: Option<f64>,
}

impl PathChecks {
    /// How many colliding segments the summary lists.
    pub const LISTED: usize = 8;

    /// Whether a checked path collides: the run did not solve the problem.
    pub fn collides(&self) -> bool {
        self.colliding_paths > 0
    }
}

/// Metric regret over a recording (kinodynamic RRT's `metric_regret`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RegretSummary {
    /// Iterations measured.
    pub iterations: u64,
    /// Mean of `chosen_reach - best_reach`.
    pub mean: f64,
    /// The largest.
    pub max: f64,
    /// Share of iterations in which another node would have got closer.
    pub positive_share: f64,
}

/// Summarises a recording.
pub fn summarise(rec: &Recording) -> RecordingSummary {
    summarise_stream(&rec.header, rec.events.iter().cloned())
}

/// Summarises a recording's event stream, in one pass.
pub fn summarise_stream(header: &RunHeader, events: impl IntoIterator<Item = Event<Vec<f64>>>) -> RecordingSummary {
    // Counted by kind (no string per event), named at the end.
    let mut by_kind = vec![0u64; EventKind::ALL.len()];
    let (mut shortcut_length, mut iterations, mut invalid_motions) = (None, 0, 0u64);
    let (mut regret_n, mut regret_sum, mut regret_max, mut regret_pos) = (0u64, 0.0f64, 0.0f64, 0u64);
    let mut sampler: Option<SamplerCost> = None;
    let mut timed = None;
    let (mut replan, mut stale) = (None, 0u32);
    let mut path_checks: Option<PathChecks> = None;
    let mut count = |e: &Event<Vec<f64>>, _: &TreeState| {
        if let Some(n) = by_kind.get_mut(e.kind() as usize) {
            *n += 1;
        }
        match e {
            Event::Sample(s) => iterations = iterations.max(s.iteration),
            Event::Finished(f) => iterations = f.iteration,
            Event::ShortcutFinished(s) => shortcut_length = Some(s.length),
            Event::MotionChecked(m) if !m.valid => invalid_motions += 1,
            Event::TimedTrajectory(t) => timed = Some((t.duration, t.stop_and_go_duration)),
            Event::ReplanCycle(c) => stale += u32::from(c.stale),
            Event::ReplanFinished(f) => replan = Some(f.clone()),
            Event::PathChecked(p) => {
                let c = path_checks.get_or_insert_with(PathChecks::default);
                c.paths += 1;
                c.colliding_paths += u64::from(!p.colliding.is_empty());
                c.colliding_segments += p.colliding.len() as u64;
                let room = PathChecks::LISTED.saturating_sub(c.first.len());
                c.first.extend(p.colliding.iter().take(room).map(|s| (p.path, p.query, s.clone())));
                c.min_clearance = Some(c.min_clearance.map_or(p.min_clearance, |m| m.min(p.min_clearance)));
            }
            Event::SamplerTries(t) => {
                let c =
                    sampler.get_or_insert_with(|| SamplerCost { sampler: t.sampler.clone(), ..SamplerCost::default() });
                c.samples += 1;
                c.tries += u64::from(t.tries);
                c.state_checks += u64::from(t.state_checks);
                c.fallbacks += u64::from(t.fallback);
            }
            Event::MetricRegret(r) => {
                let x = r.chosen_reach - r.best_reach;
                if x.is_finite() {
                    regret_n += 1;
                    regret_sum += x;
                    regret_max = regret_max.max(x);
                    regret_pos += u64::from(x > 0.0);
                }
            }
            _ => {}
        }
    };
    let tree = replay(events, &mut [&mut count]);
    let regret = (regret_n > 0).then(|| RegretSummary {
        iterations: regret_n,
        mean: regret_sum / regret_n as f64,
        max: regret_max,
        positive_share: regret_pos as f64 / regret_n as f64,
    });
    let counts: BTreeMap<String, u64> =
        EventKind::ALL.iter().zip(by_kind).map(|(k, n)| (k.name().to_string(), n)).collect();
    let steer = counts.get("steer").copied().unwrap_or(0);
    let rejected = counts.get("edge_rejected").copied().unwrap_or(0);
    let motions = counts.get("motion_checked").copied().unwrap_or(0);
    let (rejection_rate, rejection_of) = match (steer, motions) {
        (0, m) if m > 0 => (invalid_motions as f64 / m as f64, "motion checks"),
        (0, _) => (0.0, "steps"),
        (s, _) => (rejected as f64 / s as f64, "steps"),
    };
    let lazy = (counts.get("lazy_edge").copied().unwrap_or(0) > 0).then(|| tree.lazy_counts());
    let outcome = tree.ending().map(|f| f.outcome);
    let verdict = match (&path_checks, outcome) {
        (Some(c), _) if c.collides() => "path_collides",
        (_, Some(o)) => o.name(),
        (_, None) => "unfinished",
    };
    RecordingSummary {
        header: header.clone(),
        verdict,
        outcome,
        iterations,
        nodes: tree.len() as u64,
        rejection_rate,
        rejection_of,
        counts,
        first_solution_iteration: tree.first_solution(),
        path_length: tree.ending().and_then(|f| f.path_length),
        shortcut_length,
        regret,
        sampler,
        timed,
        lazy,
        replan: replan.map(|f| (f, stale)),
        path_checks,
    }
}

/// Every event of iteration `n`, in order (planner events only: shortcut events carry the
/// final iteration and are listed by `--iter` of that iteration too).
pub fn iteration_events(events: impl IntoIterator<Item = Event<Vec<f64>>>, n: u64) -> Vec<Event<Vec<f64>>> {
    events.into_iter().filter(|e| e.iteration() == n && !matches!(e, Event::RunStarted(_))).collect()
}

/// A node's life in a recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NodeLife {
    /// The node.
    pub node: u32,
    /// Iteration it was added.
    pub added_at: u64,
    /// Its parent.
    pub parent: Option<u32>,
    /// Its state.
    pub state: Vec<f64>,
    /// Its cost when added.
    pub cost: f64,
    /// Which tree (0 start, 1 goal).
    pub tree: u8,
    /// Parent and cost changes after it was added (RRT* rewires and propagation):
    /// (iteration, new parent, new cost).
    pub changes: Vec<(u64, Option<u32>, f64)>,
    /// Children, with the iteration each became one (added, or rewired to it).
    pub children: Vec<(u32, u64)>,
    /// Children it lost to rewiring: (child, iteration).
    pub lost_children: Vec<(u32, u64)>,
    /// Iterations in which it was the nearest node.
    pub nearest_in: Vec<u64>,
    /// Rejected edges from it: (iteration, obstacle).
    pub rejected: Vec<(u64, Option<u32>)>,
    /// Whether it lies on the final path.
    pub on_path: bool,
}

/// The life of node `id`, or `None` if no such node was added.
pub fn node_life(events: impl IntoIterator<Item = Event<Vec<f64>>>, id: u32) -> Option<NodeLife> {
    let mut life: Option<NodeLife> = None;
    let mut follow = |e: &Event<Vec<f64>>, tree: &TreeState| {
        if let Event::NodeAdded(n) = e {
            if n.node == id && tree.node(id).is_some() {
                life = Some(NodeLife {
                    node: id,
                    added_at: n.iteration,
                    parent: n.parent,
                    state: n.state.clone(),
                    cost: n.cost,
                    tree: n.tree,
                    changes: Vec::new(),
                    children: Vec::new(),
                    lost_children: Vec::new(),
                    nearest_in: Vec::new(),
                    rejected: Vec::new(),
                    on_path: false,
                });
                return;
            }
        }
        let Some(l) = life.as_mut() else { return };
        match e {
            Event::NodeAdded(n) if n.parent == Some(id) => l.children.push((n.node, n.iteration)),
            Event::Rewired(r) => {
                if r.node == id {
                    l.changes.push((r.iteration, Some(r.new_parent), r.new_cost));
                }
                if r.new_parent == id {
                    l.children.push((r.node, r.iteration));
                }
                if r.old_parent == id {
                    l.lost_children.push((r.node, r.iteration));
                }
            }
            Event::CostsPropagated(c) if c.nodes.contains(&id) => {
                if let Some(n) = tree.node(id) {
                    l.changes.push((c.iteration, n.parent, n.cost));
                }
            }
            Event::Nearest(n) if n.node == id => l.nearest_in.push(n.iteration),
            Event::EdgeRejected(r) if r.from == id => l.rejected.push((r.iteration, r.obstacle)),
            _ => {}
        }
    };
    let tree = replay(events, &mut [&mut follow]);
    life.map(|mut l| {
        l.on_path = tree.ending().is_some_and(|f| f.path.contains(&l.state));
        l
    })
}

/// One row of diff context: event index, left event, right event (`None` past a file's end).
pub type ContextRow = (usize, Option<Event<Vec<f64>>>, Option<Event<Vec<f64>>>);

/// How two recordings differ.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diff {
    /// Inputs that differ: (field, left, right).
    pub inputs: Vec<(String, String, String)>,
    /// Index of the first differing event, if the event streams differ.
    pub first_divergence: Option<usize>,
    /// Events in each file.
    pub lengths: (usize, usize),
    /// Events around the first divergence: (index, left, right); `None` past a file's end.
    #[serde(skip)]
    pub context: Vec<ContextRow>,
}

impl Diff {
    /// Whether the recordings are the same (same inputs and events).
    pub fn is_identical(&self) -> bool {
        self.inputs.is_empty() && self.first_divergence.is_none()
    }
}

/// The inputs (planner, rng, seed, map, version, each parameter) that differ between two headers.
pub fn input_differences(ha: &RunHeader, hb: &RunHeader) -> Vec<(String, String, String)> {
    let mut inputs = Vec::new();
    let mut field = |name: &str, x: String, y: String| {
        if x != y {
            inputs.push((name.to_string(), x, y));
        }
    };
    field("planner", ha.planner.clone(), hb.planner.clone());
    field("rng", ha.rng.clone(), hb.rng.clone());
    field("seed", ha.seed.to_string(), hb.seed.to_string());
    field("map", format!("{} ({})", ha.map_name, ha.map_hash), format!("{} ({})", hb.map_name, hb.map_hash));
    field("rrtrace_version", ha.rrtrace_version.clone(), hb.rrtrace_version.clone());
    let (pa, pb) = (ha.params.as_object(), hb.params.as_object());
    let keys: std::collections::BTreeSet<&String> = pa.iter().chain(pb.iter()).flat_map(|m| m.keys()).collect();
    for k in keys {
        let get = |p: Option<&serde_json::Map<String, serde_json::Value>>| {
            p.and_then(|m| m.get(k)).map_or("-".to_string(), |v| v.to_string())
        };
        field(&format!("params.{k}"), get(pa), get(pb));
    }
    inputs
}

/// Compares the inputs and the events of two recordings (strictly: every field of every event).
pub fn diff(a: &Recording, b: &Recording) -> Diff {
    diff_streams(&a.header, &b.header, a.events.iter().cloned(), b.events.iter().cloned(), 3, false)
}

/// Whether two events are the same; with `inputs_reported`, the inputs that `run_started`
/// repeats (rng, seed, parameters) are left out, since the input differences list them.
pub fn same_event(x: &Option<Event<Vec<f64>>>, y: &Option<Event<Vec<f64>>>, inputs_reported: bool) -> bool {
    match (x, y) {
        (Some(Event::RunStarted(a)), Some(Event::RunStarted(b))) if inputs_reported => {
            a.planner == b.planner && a.space == b.space && a.start == b.start && a.goal == b.goal
        }
        _ => x == y,
    }
}

/// Compares two event streams in one pass, keeping `context` events either side of the first
/// divergence (memory: the context window only). With `inputs_reported`, `run_started`'s copy
/// of the inputs is not compared (they are in [`Diff::inputs`]), so the first divergence is the
/// first planner step that differs.
pub fn diff_streams(
    ha: &RunHeader,
    hb: &RunHeader,
    a: impl IntoIterator<Item = Event<Vec<f64>>>,
    b: impl IntoIterator<Item = Event<Vec<f64>>>,
    context: usize,
    inputs_reported: bool,
) -> Diff {
    let (mut a, mut b) = (a.into_iter(), b.into_iter());
    let mut window: std::collections::VecDeque<ContextRow> = std::collections::VecDeque::new();
    let mut first_divergence = None;
    let (mut na, mut nb) = (0usize, 0usize);
    let mut after = 0usize;
    for i in 0.. {
        let (x, y) = (a.next(), b.next());
        if x.is_none() && y.is_none() {
            break;
        }
        na += usize::from(x.is_some());
        nb += usize::from(y.is_some());
        if first_divergence.is_none() {
            if !same_event(&x, &y, inputs_reported) {
                first_divergence = Some(i);
            }
            window.push_back((i, x, y));
            if first_divergence.is_none() && window.len() > context {
                window.pop_front();
            }
        } else if after < context {
            after += 1;
            window.push_back((i, x, y));
        }
    }
    let context = if first_divergence.is_some() { window.into_iter().collect() } else { Vec::new() };
    Diff { inputs: input_differences(ha, hb), first_divergence, lengths: (na, nb), context }
}

/// One event as a line of text: `#index it=N kind {payload json}`.
pub fn event_line(index: usize, e: &Event<Vec<f64>>) -> String {
    let payload = e.payload_json().ok().and_then(|v| String::from_utf8(v).ok()).unwrap_or_default();
    format!("#{index} it={} {} {payload}", e.iteration(), e.kind().name())
}
