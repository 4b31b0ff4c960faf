//! What the visual sinks draw, derived from events: the tree in fixed-size chunks,
//! rejected edges, the current iteration's sample/nearest/steer, the path and counters.
//!
//! Both the Foxglove scene (MCAP) and the Rerun view are built from [`Frame`]s, so they
//! show the same thing. The tracker keeps each node's position, parent and tree (memory
//! bounded by the tree itself). The chunk that is filling is re-sent only every [`FRESH`]
//! edges (and when it completes); the edges added since then go in one small `fresh` entity,
//! re-sent each iteration, so a view always shows the whole tree while the data sent per
//! iteration stays a few edges (re-sending the whole filling chunk cost ~32 edges an
//! iteration). A chunk is also rebuilt and re-sent when one of its nodes is rewired (RRT*) or
//! pruned, so old chunks change only when their edges do.

use crate::event::{Event, NodeId, ShortcutOutcome};
use crate::space::State;
use crate::view::View;

/// Edges per tree (and rejected-edge) chunk: one entity each, re-sent while it fills.
pub const TREE_CHUNK: usize = 64;

/// The filling chunk's entity is re-sent every this many of its edges; the rest are `fresh`.
pub const FRESH: usize = 8;

/// A drawn segment.
pub type Seg = [[f64; 2]; 2];

/// Counters shown as time series.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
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
    /// Best solution cost so far (RRT*).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub best_cost: Option<f64>,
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
    /// Edges of goal-tree nodes (bidirectional planners; empty otherwise).
    pub goal_segments: Vec<Seg>,
    /// Positions of goal-tree nodes.
    pub goal_points: Vec<[f64; 2]>,
}

/// Everything that changed in one iteration.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Frame {
    /// Iteration.
    pub iteration: u64,
    /// Tree chunks that changed (a node added, or rewired), by index.
    pub tree: Vec<Chunk>,
    /// Rejected-edge chunks re-sent this iteration (every [`FRESH`] rejections, and when full).
    pub rejected: Vec<Chunk>,
    /// The tree's edges not yet in a chunk entity, when they changed (may be empty: clear it).
    pub fresh: Option<Chunk>,
    /// The rejected edges not yet in a chunk entity, when they changed (may be empty).
    pub rejected_fresh: Option<Chunk>,
    /// This iteration's sample and whether it was the goal.
    pub sample: Option<([f64; 2], bool)>,
    /// This iteration's nearest node position.
    pub nearest: Option<[f64; 2]>,
    /// Where this iteration's rejected sampler tries started (bridge / Gaussian samplers).
    pub sampler_rejects: Vec<[f64; 2]>,
    /// This iteration's steer segment.
    pub steer: Option<Seg>,
    /// Edges rejected this iteration, with contact points.
    pub rejected_now: Vec<(Seg, Option<[f64; 2]>)>,
    /// Edges created by rewiring this iteration (RRT*).
    pub rewired_now: Vec<Seg>,
    /// The roadmap-edge chunks that grew (PRM), each with its full contents.
    pub roadmap: Vec<Chunk>,
    /// Query paths answered this iteration (PRM): (query index, path).
    pub query_paths: Vec<(u32, Vec<[f64; 2]>)>,
    /// The chunks of expanded cells that grew (grid A*), each with its full contents.
    pub expanded: Vec<CellChunk>,
    /// The informed set's outline, when it changed this iteration (Informed RRT*).
    pub ellipse: Option<Vec<[f64; 2]>>,
    /// The final path (in the last frame, when solved).
    pub path: Option<Vec<[f64; 2]>>,
    /// The robot drawn this iteration (robots with a body): its outline at the nearest node
    /// and at the steered state, each with whether the outline is closed.
    pub robot_now: Vec<(Vec<[f64; 2]>, bool)>,
    /// Outlines of the robot along the final path (in the last frame, when solved).
    pub ghosts: Vec<(Vec<[f64; 2]>, bool)>,
    /// Counters after this iteration.
    pub stats: Stats,
}

/// A chunk of expanded grid cells (grid A*): their centres and the cell size.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CellChunk {
    /// Chunk index.
    pub index: usize,
    /// Cell centres, in expansion order.
    pub points: Vec<[f64; 2]>,
    /// Cell size.
    pub cell: f64,
}

/// Cells per expanded-cell chunk.
pub const CELL_CHUNK: usize = 64;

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

/// Puts `chunk` in `list`, replacing the entry with the same index (kept in first-seen order).
fn put_chunk<C: Clone>(list: &mut Vec<C>, chunk: &C, index: impl Fn(&C) -> usize) {
    let i = index(chunk);
    match list.iter_mut().find(|c| index(c) == i) {
        Some(slot) => slot.clone_from(chunk),
        None => list.push(chunk.clone()),
    }
}

/// Turns the event stream into frames.
#[derive(Debug, Default)]
pub struct SceneTracker {
    node_xy: Vec<[f64; 2]>,
    node_parent: Vec<Option<NodeId>>,
    node_tree: Vec<u8>,
    node_pruned: Vec<bool>,
    cells: CellChunk,
    cells_total: usize,
    roadmap_chunk: Chunk,
    roadmap_total: usize,
    dirty_chunks: std::collections::BTreeSet<usize>,
    rejected_chunk: Chunk,
    rejected_total: usize,
    frame: Frame,
    rejected_dirty: bool,
    /// Rejected edges of the current chunk already sent in its entity.
    rejected_published: usize,
    /// The rejected-fresh range last sent: (chunk, from, to).
    rejected_fresh_sent: (usize, usize, usize),
    /// Nodes `0..published_end` are in sent chunk entities; the rest are fresh.
    published_end: usize,
    /// The fresh node range last sent.
    fresh_sent: (usize, usize),
    started: bool,
    shortcut_path: Vec<[f64; 2]>,
    view: View,
    /// Full configurations by node id, kept only for robots with a body.
    node_states: Vec<Vec<f64>>,
    /// Kinodynamic edges: the simulated trajectory into each node, thinned to at most
    /// [`CURVE_POINTS`] interior points (empty: a straight edge).
    node_curve: Vec<Vec<[f64; 2]>>,
    /// This iteration's simulated trajectory (from node, interior points), until its node is added.
    pending_curve: Option<(NodeId, Vec<[f64; 2]>)>,
    /// The solution's trajectory states (kinodynamic planners), once recorded.
    trajectory: Option<Vec<Vec<f64>>>,
    /// A frame is drawn every this many iterations (0 and 1: every iteration).
    frame_every: u64,
}

/// Interior points a simulated edge keeps when drawn (the rest are thinned out).
pub const CURVE_POINTS: usize = 8;

/// How many ghosts of the robot the final frame draws along the path, at most.
pub const MAX_GHOSTS: usize = 24;

impl SceneTracker {
    /// A tracker with an empty tree, for a point robot.
    pub fn new() -> Self {
        Self::default()
    }

    /// A tracker drawing configurations through `view` (the recording's robot).
    pub fn with_view(view: View) -> Self {
        SceneTracker { view, ..Self::default() }
    }

    /// Draws a frame every `k` iterations instead of every one: a frame then holds everything
    /// that changed since the last (chunks, paths, counters), with the highlights (sample,
    /// nearest, steer, this iteration's rejections and rewires, the robot) of its own last
    /// iteration. Iteration `i` is drawn by the frame of group `i.div_ceil(k)`, so the frames
    /// fall on multiples of `k` (and on the last iteration).
    pub fn frame_every(mut self, k: u64) -> Self {
        self.set_frame_every(k);
        self
    }

    /// As [`SceneTracker::frame_every`], in place (before the first event).
    pub fn set_frame_every(&mut self, k: u64) {
        self.frame_every = k.max(1);
    }

    /// The group of frames iteration `it` belongs to (see [`SceneTracker::frame_every`]).
    pub fn frame_group(&self, it: u64) -> u64 {
        it.div_ceil(self.frame_every.max(1))
    }

    /// The view configurations are drawn through.
    pub fn view(&self) -> &View {
        &self.view
    }

    fn outline_of(&self, q: &[f64]) -> (Vec<[f64; 2]>, bool) {
        (self.view.outline(q), self.view.outline_closed())
    }

    /// Feeds one event. Returns the previous iteration's frame when `event` starts a new one.
    pub fn push<Q: State>(&mut self, event: &Event<Q>) -> Option<Frame> {
        let it = event.iteration();
        let mut done = None;
        if self.started && it != self.frame.iteration {
            if self.frame_group(it) != self.frame_group(self.frame.iteration) {
                done = Some(self.take_frame(it));
            } else {
                self.next_iteration_in_frame(it);
            }
        }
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
                let view = &self.view;
                self.shortcut_path = e.path.iter().map(|q| view.point(q.coords())).collect();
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

    /// Moves on to iteration `it` within the same frame: the highlights start afresh.
    fn next_iteration_in_frame(&mut self, it: u64) {
        let f = &mut self.frame;
        f.iteration = it;
        f.stats.iteration = it;
        f.sample = None;
        f.nearest = None;
        f.sampler_rejects.clear();
        f.steer = None;
        f.rejected_now.clear();
        f.rewired_now.clear();
        f.robot_now.clear();
    }

    fn take_frame(&mut self, next_iteration: u64) -> Frame {
        let mut f = std::mem::take(&mut self.frame);
        let dirty = std::mem::take(&mut self.dirty_chunks);
        let len = self.node_xy.len();
        for &c in &dirty {
            self.published_end = self.published_end.max(((c + 1) * TREE_CHUNK).min(len));
        }
        f.tree = dirty.into_iter().map(|c| self.build_chunk(c)).collect();
        let fresh = (self.published_end.min(len), len);
        if fresh != self.fresh_sent {
            let index = fresh.0 / TREE_CHUNK;
            f.fresh = Some(self.build_range(index, fresh.0, fresh.1));
            self.fresh_sent = fresh;
        }
        if self.rejected_dirty {
            f.rejected.push(self.rejected_chunk.clone());
            self.rejected_published = self.rejected_chunk.segments.len();
        }
        self.rejected_dirty = false;
        let r = (self.rejected_chunk.index, self.rejected_published, self.rejected_chunk.segments.len());
        let r_sent = self.rejected_fresh_sent;
        // Changed, unless both the old and the new range are empty.
        if r != r_sent && !(r.1 == r.2 && r_sent.1 == r_sent.2) {
            let segments = self.rejected_chunk.segments[r.1..r.2].to_vec();
            f.rejected_fresh = Some(Chunk { index: r.0, segments, ..Chunk::default() });
        }
        self.rejected_fresh_sent = r;
        self.frame.stats = f.stats;
        self.frame.stats.iteration = next_iteration;
        self.frame.iteration = next_iteration;
        f
    }

    /// What a robot with a body adds to the frame: its outline where it stands (nearest,
    /// steer), the configuration of every node, and ghosts along the solution.
    fn apply_body<Q: State>(&mut self, event: &Event<Q>) {
        let body = self.view.has_body();
        match event {
            Event::Nearest(e) if body => {
                if let Some(q) = self.node_states.get(e.node as usize) {
                    let o = self.outline_of(q);
                    self.frame.robot_now.push(o);
                }
            }
            Event::Steer(e) if body => {
                let o = self.outline_of(e.state.coords());
                self.frame.robot_now.push(o);
            }
            Event::NodeAdded(e) if body => {
                let id = e.node as usize;
                if self.node_states.len() <= id {
                    self.node_states.resize(id + 1, Vec::new());
                }
                self.node_states[id] = e.state.coords().to_vec();
            }
            Event::Finished(e) if body && !e.path.is_empty() => {
                let states: Vec<Vec<f64>> = match &self.trajectory {
                    Some(t) => t.clone(),
                    None => e.path.iter().map(|q| q.coords().to_vec()).collect(),
                };
                let n = states.len();
                let step = n.div_ceil(MAX_GHOSTS).max(1);
                let mut picks: Vec<usize> = (0..n).step_by(step).collect();
                if picks.last() != Some(&(n - 1)) {
                    picks.push(n - 1);
                }
                self.frame.ghosts = picks.into_iter().map(|i| self.outline_of(&states[i])).collect();
            }
            _ => {}
        }
    }

    fn apply<Q: State>(&mut self, event: &Event<Q>) {
        self.apply_body(event);
        let view = &self.view;
        let xy = |q: &Q| view.point(q.coords());
        let f = &mut self.frame;
        match event {
            Event::Sample(e) => {
                f.sample = Some((xy(&e.state), e.goal_biased));
                f.stats.samples += 1;
            }
            Event::SamplerTries(e) => f.sampler_rejects = e.rejected.iter().map(xy).collect(),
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
                    let done = std::mem::replace(&mut self.rejected_chunk, Chunk { index, ..Chunk::default() });
                    if self.rejected_dirty {
                        // Completed in this same iteration: send it before starting the next.
                        f.rejected.push(done);
                        self.rejected_dirty = false;
                    }
                    self.rejected_published = 0;
                }
                self.rejected_chunk.segments.push(seg);
                self.rejected_total += 1;
                let k = self.rejected_chunk.segments.len();
                if k.is_multiple_of(FRESH) || k == TREE_CHUNK {
                    self.rejected_dirty = true;
                }
            }
            Event::TrajectorySimulated(t) => {
                // Interior points only (the ends are the nodes), thinned evenly.
                let inner = t.states.len().saturating_sub(2);
                let step = inner.div_ceil(CURVE_POINTS).max(1);
                let pts = (1..=inner).step_by(step).map(|i| xy(&t.states[i])).collect();
                self.pending_curve = Some((t.from, pts));
            }
            Event::PathTrajectory(t) => {
                self.trajectory = Some(t.states.iter().map(|q| q.coords().to_vec()).collect());
            }
            Event::NodeAdded(e) => {
                let p = xy(&e.state);
                if let Some((from, pts)) = self.pending_curve.take() {
                    if Some(from) == e.parent {
                        let id = e.node as usize;
                        if self.node_curve.len() <= id {
                            self.node_curve.resize(id + 1, Vec::new());
                        }
                        self.node_curve[id] = pts;
                    }
                }
                self.add_node(e.node, e.parent, p, e.tree)
            }
            Event::Rewired(e) => {
                let id = e.node as usize;
                if id < self.node_parent.len() {
                    self.node_parent[id] = Some(e.new_parent);
                    self.dirty_chunks.insert(id / TREE_CHUNK);
                    if let Some(a) = self.node_xy.get(e.new_parent as usize) {
                        self.frame.rewired_now.push([*a, self.node_xy[id]]);
                    }
                }
            }
            Event::BestCost(e) => self.frame.stats.best_cost = Some(e.cost),
            Event::GridBuilt(e) => self.cells.cell = e.resolution,
            Event::RoadmapEdge(e) => {
                let (a, b) = (self.node_xy.get(e.a as usize), self.node_xy.get(e.b as usize));
                if let (Some(a), Some(b)) = (a, b) {
                    let seg = [*a, *b];
                    let index = self.roadmap_total / TREE_CHUNK;
                    if index != self.roadmap_chunk.index || self.roadmap_chunk.segments.is_empty() {
                        self.roadmap_chunk = Chunk { index, ..Chunk::default() };
                    }
                    self.roadmap_chunk.segments.push(seg);
                    self.roadmap_total += 1;
                    put_chunk(&mut f.roadmap, &self.roadmap_chunk, |c| c.index);
                }
            }
            Event::QueryResult(e) => {
                let path: Vec<[f64; 2]> = e.path.iter().map(&xy).collect();
                if e.query == 0 {
                    f.stats.path_length = e.cost;
                }
                put_chunk(&mut f.query_paths, &(e.query, path), |q| q.0 as usize);
            }
            Event::CellExpanded(e) => {
                let index = self.cells_total / CELL_CHUNK;
                if index != self.cells.index {
                    self.cells = CellChunk { index, points: Vec::new(), cell: self.cells.cell };
                }
                self.cells.points.push(e.at);
                self.cells_total += 1;
                put_chunk(&mut f.expanded, &self.cells, |c| c.index);
            }
            Event::NodesPruned(e) => {
                for &k in &e.nodes {
                    if let Some(p) = self.node_pruned.get_mut(k as usize) {
                        *p = true;
                        self.dirty_chunks.insert(k as usize / TREE_CHUNK);
                    }
                }
            }
            Event::EllipseChanged(e) => {
                let (s, c) = e.angle.sin_cos();
                self.frame.ellipse = Some(
                    (0..=64)
                        .map(|k| {
                            let a = k as f64 / 64.0 * std::f64::consts::TAU;
                            let (x, y) = (e.axes[0] * a.cos(), e.axes[1] * a.sin());
                            [e.centre[0] + c * x - s * y, e.centre[1] + s * x + c * y]
                        })
                        .collect(),
                );
            }
            Event::TreesJoined(e) => self.frame.stats.path_length = Some(e.cost),
            Event::Finished(e) if !e.path.is_empty() => {
                f.path = Some(match &self.trajectory {
                    Some(t) => t.iter().map(|q| view.point(q)).collect(),
                    None => e.path.iter().map(&xy).collect(),
                });
                self.shortcut_path = e.path.iter().map(&xy).collect();
                f.stats.path_length = e.path_length;
            }
            Event::GoalReached(e) => f.stats.path_length = Some(e.cost),
            _ => {}
        }
    }

    fn add_node(&mut self, node: NodeId, parent: Option<NodeId>, p: [f64; 2], tree: u8) {
        let id = node as usize;
        if self.node_xy.len() <= id {
            self.node_xy.resize(id + 1, p);
            self.node_parent.resize(id + 1, None);
            self.node_tree.resize(id + 1, 0);
            self.node_pruned.resize(id + 1, false);
        }
        self.node_xy[id] = p;
        self.node_parent[id] = parent;
        self.node_tree[id] = tree;
        // Nodes in their chunk after this one (ids are dense): the chunk is re-sent every
        // FRESH nodes and when full; in between the node is fresh.
        let k = id % TREE_CHUNK + 1;
        if k.is_multiple_of(FRESH) || k == TREE_CHUNK || id < self.published_end {
            self.dirty_chunks.insert(id / TREE_CHUNK);
        }
        self.frame.stats.nodes = self.node_xy.len() as u64;
    }

    /// Chunk `index` as it stands: its nodes in id order, each with the edge from its parent.
    pub fn build_chunk(&self, index: usize) -> Chunk {
        self.build_range(index, index * TREE_CHUNK, (index + 1) * TREE_CHUNK)
    }

    /// Nodes `from..to` (as far as they exist), labelled chunk `index`.
    fn build_range(&self, index: usize, from: usize, to: usize) -> Chunk {
        let mut c = Chunk { index, ..Chunk::default() };
        let end = to.min(self.node_xy.len());
        for id in (from.min(end)..end).filter(|&id| !self.node_pruned[id]) {
            let p = self.node_xy[id];
            let Some(a) = self.node_parent[id].and_then(|q| self.node_xy.get(q as usize)).copied() else {
                if self.node_tree[id] == 0 {
                    c.points.push(p);
                } else {
                    c.goal_points.push(p);
                }
                continue;
            };
            // A simulated edge goes through its trajectory's points.
            let curve = self.node_curve.get(id).map_or(&[][..], |v| v.as_slice());
            let mut prev = a;
            let segs = curve.iter().chain(std::iter::once(&p)).map(|&q| {
                let seg = [prev, q];
                prev = q;
                seg
            });
            if self.node_tree[id] == 0 {
                c.points.push(p);
                c.segments.extend(segs);
            } else {
                c.goal_points.push(p);
                c.goal_segments.extend(segs);
            }
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::event::{EdgeRejected, NodeAdded};
    use std::collections::BTreeMap;

    /// After every frame, the latest contents of the chunk entities plus the fresh entity are
    /// exactly the edges added so far (and likewise for rejected edges), while a frame sends
    /// at most a chunk plus the fresh edges, not the whole filling chunk each time.
    #[test]
    fn chunks_plus_fresh_always_show_the_whole_tree() {
        let (frames, mean) = show_whole_tree(1);
        assert_eq!(frames, 1000);
        assert!(mean < 20.0, "edges sent per frame: {mean}");
    }

    /// The same with a frame every 7 iterations: the frames fall on the multiples of 7 (and
    /// the last iteration), and each still shows the whole tree.
    #[test]
    fn frames_every_k_iterations_still_show_the_whole_tree() {
        let (frames, _) = show_whole_tree(7);
        // Iteration 0, then one frame for each group of 7 iterations up to 999.
        assert_eq!(frames, 1 + 999usize.div_ceil(7));
    }

    /// Feeds 1000 iterations of nodes and rejections to a tracker drawing every `k`
    /// iterations, checking every frame; returns the frames and the mean edges sent per frame.
    fn show_whole_tree(k: u64) -> (usize, f64) {
        let mut t = SceneTracker::new().frame_every(k);
        let mut iterations = Vec::new();
        let (mut tree, mut rejected): (BTreeMap<usize, Vec<Seg>>, BTreeMap<usize, Vec<Seg>>) = Default::default();
        let (mut fresh, mut rejected_fresh): (Vec<Seg>, Vec<Seg>) = Default::default();
        let (mut want, mut want_rejected): (Vec<Seg>, Vec<Seg>) = Default::default();
        let mut pts: Vec<[f64; 2]> = Vec::new();
        let mut sent_per_frame = Vec::new();
        let mut check = |f: Frame, want: &[Seg], want_rejected: &[Seg]| {
            iterations.push(f.iteration);
            let mut sent = 0;
            for c in f.tree {
                sent += c.segments.len();
                tree.insert(c.index, c.segments);
            }
            for c in f.rejected {
                rejected.insert(c.index, c.segments);
            }
            if let Some(c) = f.fresh {
                sent += c.segments.len();
                fresh = c.segments;
            }
            if let Some(c) = f.rejected_fresh {
                rejected_fresh = c.segments;
            }
            sent_per_frame.push(sent);
            let mut shown: Vec<Seg> = tree.values().flatten().copied().chain(fresh.iter().copied()).collect();
            let mut all = want.to_vec();
            let key = |s: &Seg| s.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
            shown.sort_by_key(key);
            all.sort_by_key(key);
            assert_eq!(shown, all, "tree shown at iteration {}", f.iteration);
            let mut shown_r: Vec<Seg> =
                rejected.values().flatten().copied().chain(rejected_fresh.iter().copied()).collect();
            let mut all_r = want_rejected.to_vec();
            shown_r.sort_by_key(key);
            all_r.sort_by_key(key);
            assert_eq!(shown_r, all_r, "rejections shown at iteration {}", f.iteration);
        };
        for it in 0..1000u64 {
            // Up to three nodes an iteration (as RRT-Connect adds), and some rejections.
            for k in 0..(it % 3 + 1) {
                let id = pts.len() as u32;
                let p = [it as f64, k as f64];
                let parent = if id == 0 { None } else { Some((id * 7 + 3) % id) };
                if let Some(q) = parent {
                    want.push([pts[q as usize], p]);
                }
                pts.push(p);
                let e: Event<[f64; 2]> =
                    Event::NodeAdded(NodeAdded { iteration: it, node: id, parent, state: p, cost: 0.0, tree: 0 });
                if let Some(f) = t.push(&e) {
                    check(f, &want[..want.len() - usize::from(parent.is_some())], &want_rejected);
                }
            }
            for _ in 0..(it % 4 == 1) as usize * (1 + it as usize % 3) {
                let from = (it as u32 * 13) % pts.len() as u32;
                let to = [it as f64 + 0.5, -1.0];
                let e: Event<[f64; 2]> = Event::EdgeRejected(EdgeRejected {
                    iteration: it,
                    from,
                    to,
                    obstacle: None,
                    contact: None,
                    tree: 0,
                });
                let before = want_rejected.clone();
                want_rejected.push([pts[from as usize], to]);
                if let Some(f) = t.push(&e) {
                    check(f, &want, &before);
                }
            }
        }
        if let Some(f) = t.finish() {
            check(f, &want, &want_rejected);
        }
        assert!(iterations.iter().all(|&i| i % k == 0 || i == 999), "frames at {iterations:?}");
        let mean = sent_per_frame.iter().sum::<usize>() as f64 / sent_per_frame.len() as f64;
        (sent_per_frame.len(), mean)
    }
}
