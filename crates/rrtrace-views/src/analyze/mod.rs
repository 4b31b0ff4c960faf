//! Answers from recordings: summaries, one iteration, one node's life, and diffs.
//! Everything here works on a stream of decoded events (from [`crate::read::McapEvents`], or
//! a [`crate::read::Recording`]'s vector), in one pass and bounded memory.

pub mod compare;
pub mod edges;
pub mod region;
mod snapshot;
pub mod voronoi;

pub use crate::summary::{PathChecks, RegretSummary, RunSummary, SamplerCost};
pub use snapshot::{CollidingSegment, CurrentStep, SnapNode, Snapshot, TunnelEdge};

use crate::event::Event;
use crate::read::{replay, Recording, TreeState};
use crate::recording::RunHeader;
use serde::Serialize;

/// What `inspect` reports about a whole recording: its inputs and what the run amounts to.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordingSummary {
    /// The run's inputs.
    pub header: RunHeader,
    /// The figures (flattened into the same JSON object).
    #[serde(flatten)]
    pub run: RunSummary,
}

/// Summarises a recording.
pub fn summarise(rec: &Recording) -> RecordingSummary {
    summarise_stream(&rec.header, rec.events.iter().cloned())
}

/// Summarises a recording's event stream, in one pass ([`crate::summary::SummaryFold`], the
/// fold the MCAP sink writes as the file's summary record).
pub fn summarise_stream(header: &RunHeader, events: impl IntoIterator<Item = Event<Vec<f64>>>) -> RecordingSummary {
    RecordingSummary { header: header.clone(), run: crate::summary::summarise_events(events) }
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
