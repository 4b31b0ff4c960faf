//! What the visual sinks draw, derived from events: the tree in fixed-size chunks,
//! rejected edges, the current iteration's sample/nearest/steer, the path and counters.
//!
//! Both the Foxglove scene (MCAP) and the Rerun view are built from [`Frame`]s, so they
//! show the same thing. Only the chunk being filled is kept in memory: older chunks never
//! change (RRT node parents are fixed), which keeps memory bounded by the tree itself.

use crate::event::{Event, NodeId, ShortcutOutcome};
use crate::space::State;

/// Edges per tree (and rejected-edge) chunk: one entity each, re-sent while it fills.
pub const TREE_CHUNK: usize = 64;

/// A drawn segment.
pub type Seg = [[f64; 2]; 2];

/// Counters shown as time series.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Stats {
    /// Iteration.
    pub iteration: u64,
    /// Nodes in the tree.
    pub nodes: u64,
    /// Samples drawn so far.
    pub samples: u64,
    /// Edges rejected so far.
    pub rejections: u64,
    /// Samples skipped so far (coincident with a node).
    pub skipped: u64,
    /// Length of the path once found.
    pub path_length: Option<f64>,
}

/// A chunk of segments that changed this iteration: its index and full contents.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Chunk {
    /// Chunk index.
    pub index: usize,
    /// Every segment in the chunk.
    pub segments: Vec<Seg>,
    /// Every node position in the chunk (tree chunks only).
    pub points: Vec<[f64; 2]>,
}

/// Everything that changed in one iteration.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Frame {
    /// Iteration.
    pub iteration: u64,
    /// The tree chunk that grew, if any.
    pub tree: Option<Chunk>,
    /// The rejected-edge chunk that grew, if any.
    pub rejected: Option<Chunk>,
    /// This iteration's sample and whether it was the goal.
    pub sample: Option<([f64; 2], bool)>,
    /// This iteration's nearest node position.
    pub nearest: Option<[f64; 2]>,
    /// This iteration's steer segment.
    pub steer: Option<Seg>,
    /// Edges rejected this iteration, with contact points.
    pub rejected_now: Vec<(Seg, Option<[f64; 2]>)>,
    /// The final path (in the last frame, when solved).
    pub path: Option<Vec<[f64; 2]>>,
    /// Counters after this iteration.
    pub stats: Stats,
}

/// The shortcut view after one shortcut event (on the `shortcut` timeline).
#[derive(Debug, Clone, PartialEq)]
pub struct ShortcutView {
    /// Step on the shortcut timeline (attempt number; tries + 1 at the end).
    pub step: u32,
    /// The attempted segment and its outcome (none for the final event).
    pub attempt: Option<(Seg, ShortcutOutcome)>,
    /// The path as it stands after this step.
    pub path: Vec<[f64; 2]>,
    /// Its length.
    pub length: f64,
}

/// Turns the event stream into frames.
#[derive(Debug, Default)]
pub struct SceneTracker {
    node_xy: Vec<[f64; 2]>,
    tree_chunk: Chunk,
    rejected_chunk: Chunk,
    rejected_total: usize,
    frame: Frame,
    tree_dirty: bool,
    rejected_dirty: bool,
    started: bool,
    shortcut_path: Vec<[f64; 2]>,
}

/// The workspace point drawn for a state: its first two coordinates.
pub fn xy<Q: State>(q: &Q) -> [f64; 2] {
    let c = q.coords();
    [c.first().copied().unwrap_or(0.0), c.get(1).copied().unwrap_or(0.0)]
}

impl SceneTracker {
    /// A tracker with an empty tree.
    pub fn new() -> Self {
        Self::default()
    }

    /// Feeds one event. Returns the previous iteration's frame when `event` starts a new one.
    pub fn push<Q: State>(&mut self, event: &Event<Q>) -> Option<Frame> {
        let it = event.iteration();
        let done = if self.started && it != self.frame.iteration { Some(self.take_frame(it)) } else { None };
        if !self.started {
            self.started = true;
            self.frame.iteration = it;
        }
        self.apply(event);
        done
    }

    /// Applies a shortcut event to the shortcut view (call [`finish`](Self::finish) first:
    /// shortcut events come after the planner's last iteration).
    pub fn shortcut<Q: State>(&mut self, event: &Event<Q>) -> Option<ShortcutView> {
        match event {
            Event::ShortcutAttempt(e) => {
                let (i, j) = (e.i as usize, e.j as usize);
                let seg = match (self.shortcut_path.get(i), self.shortcut_path.get(j)) {
                    (Some(a), Some(b)) => Some(([*a, *b], e.outcome)),
                    _ => None,
                };
                if e.outcome == ShortcutOutcome::Accepted && i < j && j <= self.shortcut_path.len() {
                    self.shortcut_path.drain(i + 1..j);
                }
                Some(ShortcutView { step: e.attempt, attempt: seg, path: self.shortcut_path.clone(), length: e.length })
            }
            Event::ShortcutFinished(e) => {
                self.shortcut_path = e.path.iter().map(xy).collect();
                Some(ShortcutView {
                    step: e.tries + 1,
                    attempt: None,
                    path: self.shortcut_path.clone(),
                    length: e.length,
                })
            }
            _ => None,
        }
    }

    /// The last frame (call after the final event).
    pub fn finish(&mut self) -> Option<Frame> {
        if !self.started {
            return None;
        }
        self.started = false;
        let it = self.frame.iteration;
        Some(self.take_frame(it))
    }

    fn take_frame(&mut self, next_iteration: u64) -> Frame {
        let mut f = std::mem::take(&mut self.frame);
        if self.tree_dirty {
            f.tree = Some(self.tree_chunk.clone());
        }
        if self.rejected_dirty {
            f.rejected = Some(self.rejected_chunk.clone());
        }
        self.tree_dirty = false;
        self.rejected_dirty = false;
        self.frame.stats = f.stats;
        self.frame.stats.iteration = next_iteration;
        self.frame.iteration = next_iteration;
        f
    }

    fn apply<Q: State>(&mut self, event: &Event<Q>) {
        let f = &mut self.frame;
        match event {
            Event::Sample(e) => {
                f.sample = Some((xy(&e.state), e.goal_biased));
                f.stats.samples += 1;
            }
            Event::Nearest(e) => f.nearest = self.node_xy.get(e.node as usize).copied(),
            Event::SampleSkipped(_) => f.stats.skipped += 1,
            Event::Steer(e) => {
                if let Some(a) = self.node_xy.get(e.from as usize) {
                    f.steer = Some([*a, xy(&e.state)]);
                }
            }
            Event::EdgeRejected(e) => {
                let a = self.node_xy.get(e.from as usize).copied().unwrap_or_else(|| xy(&e.to));
                let seg = [a, xy(&e.to)];
                f.rejected_now.push((seg, e.contact));
                f.stats.rejections += 1;
                let index = self.rejected_total / TREE_CHUNK;
                if index != self.rejected_chunk.index || self.rejected_chunk.segments.is_empty() {
                    self.rejected_chunk = Chunk { index, segments: Vec::new(), points: Vec::new() };
                }
                self.rejected_chunk.segments.push(seg);
                self.rejected_total += 1;
                self.rejected_dirty = true;
            }
            Event::NodeAdded(e) => self.add_node(e.node, e.parent, xy(&e.state)),
            Event::Finished(e) if !e.path.is_empty() => {
                f.path = Some(e.path.iter().map(xy).collect());
                self.shortcut_path = e.path.iter().map(xy).collect();
                f.stats.path_length = e.path_length;
            }
            Event::GoalReached(e) => f.stats.path_length = Some(e.cost),
            _ => {}
        }
    }

    fn add_node(&mut self, node: NodeId, parent: Option<NodeId>, p: [f64; 2]) {
        let id = node as usize;
        if self.node_xy.len() <= id {
            self.node_xy.resize(id + 1, p);
        }
        self.node_xy[id] = p;
        let index = id / TREE_CHUNK;
        if index != self.tree_chunk.index || (self.tree_chunk.points.is_empty() && self.tree_chunk.segments.is_empty())
        {
            self.tree_chunk = Chunk { index, segments: Vec::new(), points: Vec::new() };
        }
        self.tree_chunk.points.push(p);
        if let Some(a) = parent.and_then(|q| self.node_xy.get(q as usize)) {
            self.tree_chunk.segments.push([*a, p]);
        }
        self.tree_dirty = true;
        self.frame.stats.nodes = self.node_xy.len() as u64;
    }
}
