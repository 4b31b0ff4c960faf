//! The world as it stood at an iteration, as drawn: the replayed tree
//! ([`crate::read::TreeState`], the one fold of a recording) with each node's drawn position,
//! the rejected edges so far, every sample so far and the iteration's own steps. Renders and
//! analyses start here.

use crate::event::{Event, NodeId};
use crate::read::TreeState;
use crate::scenario::View;
use crate::summary::SamplerCost;

/// An edge that passes through an obstacle, as drawn: its ends and where it crosses.
pub type TunnelEdge = ([[f64; 2]; 2], [f64; 2]);

/// A path segment the certified re-check rejects, as drawn, with where it first touches.
pub type CollidingSegment = ([[f64; 2]; 2], Option<[f64; 2]>);

/// A rejected edge as drawn: from, to, and the contact point when known.
pub type RejectedEdge = ([f64; 2], [f64; 2], Option<[f64; 2]>);

/// One tree node as it stands, as drawn (built from the tree and the drawn position).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SnapNode {
    /// Position (the first two coordinates of the state).
    pub at: [f64; 2],
    /// Parent, `None` for a root.
    pub parent: Option<NodeId>,
    /// Cost from its root.
    pub cost: f64,
    /// Iteration it was added.
    pub added_at: u64,
    /// Which tree it belongs to (0 = start tree; 1 = goal tree for bidirectional planners).
    pub tree: u8,
    /// Pruned (Informed RRT*): no longer part of the tree.
    pub pruned: bool,
}

/// What happened in the snapshot's own iteration.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CurrentStep {
    /// The sample drawn.
    pub sample: Option<[f64; 2]>,
    /// Whether it was the goal (goal bias).
    pub goal_biased: bool,
    /// The nearest node selected.
    pub nearest: Option<NodeId>,
    /// The steered state.
    pub steer: Option<[f64; 2]>,
    /// The edge rejected this iteration, with its contact point.
    pub rejected: Option<RejectedEdge>,
    /// The node added this iteration.
    pub added: Option<NodeId>,
    /// Nodes rewired this iteration (RRT*).
    pub rewired: Vec<NodeId>,
    /// The near set of this iteration's new state and its radius (RRT*).
    pub near: Option<(f64, Vec<NodeId>)>,
    /// The rejected trajectory of this iteration, as drawn (kinodynamic: up to the state that
    /// collides; empty for a straight edge).
    pub rejected_curve: Vec<[f64; 2]>,
    /// Where this iteration's rejected sampler tries started (bridge / Gaussian samplers).
    pub sampler_rejects: Vec<[f64; 2]>,
}

/// The state of a run after the events of iterations `0..=iteration`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Snapshot {
    /// The iteration it stands at.
    pub iteration: u64,
    /// The tree, roadmap and solution after the events applied (the one fold).
    pub tree: TreeState,
    /// Each node's position as drawn (the view's point of its state), by id.
    drawn: Vec<[f64; 2]>,
    /// Rejected edges so far: (from, to, contact).
    pub rejected: Vec<RejectedEdge>,
    /// Every sample so far (heatmaps), with whether it was goal-biased.
    pub samples: Vec<([f64; 2], bool)>,
    /// The steps of `iteration` itself.
    pub current: CurrentStep,
    /// The solution path once found (the final one, from `finished`, once reached).
    pub path: Vec<[f64; 2]>,
    /// The shortcut path, once the run has finished.
    pub shortcut: Vec<[f64; 2]>,
    /// Start and goal, from `run_started`.
    pub start_goal: Option<([f64; 2], [f64; 2])>,
    /// Answered queries' paths (PRM), by query index.
    pub query_paths: Vec<Vec<[f64; 2]>>,
    /// Cells expanded so far (grid A*), by centre, and the cell size.
    pub expanded: Vec<[f64; 2]>,
    /// Grid cell size (grid A*).
    pub grid_resolution: Option<f64>,
    /// The informed set (Informed RRT*), once a solution exists.
    pub ellipse: Option<crate::event::EllipseChanged>,
    /// How configurations are drawn (the recording's robot).
    pub view: View,
    /// Start and goal configurations (robots with a body).
    pub start_goal_states: Option<(Vec<f64>, Vec<f64>)>,
    /// The path's configurations (robots with a body).
    pub path_states: Vec<Vec<f64>>,
    /// The shortcut path's configurations (robots with a body).
    pub shortcut_states: Vec<Vec<f64>>,
    /// This iteration's steered configuration (robots with a body).
    pub steer_state: Option<Vec<f64>>,
    /// The path's length as recorded (`finished`), in the space's metric.
    pub path_length: Option<f64>,
    /// The shortcut path's length as recorded.
    pub shortcut_length: Option<f64>,
    /// Accepted edges that pass through an obstacle (set by the caller from
    /// [`crate::analyze::edges::find_tunnels`]): the edge as drawn and where it crosses.
    pub tunnels: Vec<TunnelEdge>,
    /// Kinodynamic planners: the simulated trajectory into each node as drawn (after its
    /// parent, ending at the node), by node id; empty for a straight edge.
    pub curves: Vec<Vec<[f64; 2]>>,
    /// Kinodynamic planners: each rejected edge's trajectory up to the colliding state, aligned
    /// with `rejected`; empty for a straight edge.
    pub rejected_curves: Vec<Vec<[f64; 2]>>,
    /// This iteration's simulated trajectory (from node, states after it), waiting for the
    /// node it adds or the rejection it ends in.
    pending_curve: Option<(NodeId, Vec<[f64; 2]>)>,
    /// The solution as a trajectory (kinodynamic planners): times and states.
    pub trajectory: Option<crate::event::PathTrajectory<Vec<f64>>>,
    /// Where the rejected sampler tries started, so far (as recorded: up to 32 a sample).
    pub sampler_rejects: Vec<[f64; 2]>,
    /// The narrow-passage sampler's cost so far; `None` for uniform sampling.
    pub sampler_cost: Option<SamplerCost>,
    /// The smoothed, time-parameterised solution (`--v-max`, `--a-max`), once recorded.
    pub timed: Option<crate::event::TimedTrajectory<Vec<f64>>>,
    /// Its positions as drawn.
    pub timed_path: Vec<[f64; 2]>,
    /// `rrtrace replan`: every cycle so far (the world then, the stale check, the path).
    pub replan_cycles: Vec<crate::event::ReplanCycle<Vec<f64>>>,
    /// Where the robot collided: `(position, without replanning)`.
    pub collisions: Vec<([f64; 2], bool)>,
    /// How replanning ended, once recorded.
    pub replan_end: Option<crate::event::ReplanFinished>,
    /// Segments of the run's paths that the certified check finds colliding
    /// (`path_checked`), as drawn, with where each first touches.
    pub path_collisions: Vec<CollidingSegment>,
    /// The robot's configuration where each colliding path segment or tunnelling edge first
    /// touches (robots with a body; drawn as its footprint there).
    pub collision_poses: Vec<Vec<f64>>,
}

impl Snapshot {
    /// Replays `events` up to and including iteration `n` (shortcut events belong to the last
    /// iteration: they are included when `n` is at or past it). Past the run's end, the
    /// snapshot stands at its last iteration.
    pub fn at(events: impl IntoIterator<Item = Event<Vec<f64>>>, n: u64) -> Snapshot {
        Self::at_in(View::default(), events, n)
    }

    /// An empty snapshot drawing configurations through `view`.
    pub fn new(view: View) -> Snapshot {
        Snapshot { view, ..Snapshot::default() }
    }

    /// [`Snapshot::at`], drawing configurations through `view` (the recording's robot).
    pub fn at_in(view: View, events: impl IntoIterator<Item = Event<Vec<f64>>>, n: u64) -> Snapshot {
        let mut s = Snapshot::new(view);
        for e in events {
            if e.iteration() > n {
                break;
            }
            s.apply(&e);
        }
        s
    }

    /// Applies one event (in file order): the tree takes it in, then what is drawn.
    pub fn apply(&mut self, e: &Event<Vec<f64>>) {
        if e.iteration() != self.iteration {
            self.iteration = e.iteration();
            self.current = CurrentStep::default();
        }
        self.tree.apply(e);
        let body = self.view.has_body();
        let view = &self.view;
        let xy = |q: &[f64]| view.point(q);
        match e {
            Event::RunStarted(r) => {
                self.start_goal = Some((xy(&r.start), xy(&r.goal)));
                if body {
                    self.start_goal_states = Some((r.start.clone(), r.goal.clone()));
                }
            }
            Event::SamplerTries(t) => {
                let points: Vec<[f64; 2]> = t.rejected.iter().map(|q| xy(q)).collect();
                self.sampler_rejects.extend_from_slice(&points);
                self.current.sampler_rejects = points;
                SamplerCost::count(&mut self.sampler_cost, t);
            }
            Event::Sample(s) => {
                self.samples.push((xy(&s.state), s.goal_biased));
                self.current.sample = Some(xy(&s.state));
                self.current.goal_biased = s.goal_biased;
            }
            Event::Nearest(n) => self.current.nearest = Some(n.node),
            Event::Steer(s) => {
                self.current.steer = Some(xy(&s.state));
                if body {
                    self.steer_state = Some(s.state.clone());
                }
            }
            Event::TrajectorySimulated(t) => {
                let upto = t.first_collision.map_or(t.states.len(), |k| k as usize + 1).min(t.states.len());
                let pts = t.states[..upto].iter().skip(1).map(|q| xy(q)).collect();
                self.pending_curve = Some((t.from, pts));
            }
            Event::EdgeRejected(r) => {
                let from = self.node_at(r.from);
                let edge = (from, xy(&r.to), r.contact);
                self.rejected.push(edge);
                self.current.rejected = Some(edge);
                let curve = match self.pending_curve.take() {
                    Some((f, pts)) if f == r.from => pts,
                    _ => Vec::new(),
                };
                self.current.rejected_curve = curve.clone();
                self.rejected_curves.push(curve);
            }
            Event::NodeAdded(a) => self.node_added(a),
            Event::GoalReached(_) | Event::BestCost(_) | Event::TreesJoined(_) => self.solution_changed(),
            Event::PathTrajectory(t) => {
                self.path = t.states.iter().map(|q| xy(q)).collect();
                if body {
                    self.path_states = t.states.clone();
                }
                self.trajectory = Some((**t).clone());
            }
            Event::Finished(f) if !f.path.is_empty() => {
                self.path_length = f.path_length;
                // A trajectory, when recorded, is the path as driven: keep it.
                if self.trajectory.is_none() {
                    self.path = f.path.iter().map(|q| xy(q)).collect();
                    if body {
                        self.path_states = f.path.clone();
                    }
                }
            }
            Event::TimedTrajectory(t) => {
                self.timed_path = t.positions.iter().map(|q| xy(q)).collect();
                self.timed = Some((**t).clone());
            }
            Event::ReplanCycle(c) => self.replan_cycles.push((**c).clone()),
            Event::RobotCollided(c) => self.collisions.push((xy(&c.robot), c.baseline)),
            Event::ReplanFinished(f) => self.replan_end = Some((**f).clone()),
            Event::ShortcutFinished(s) => {
                self.shortcut = s.path.iter().map(|q| xy(q)).collect();
                self.shortcut_length = Some(s.length);
                if body {
                    self.shortcut_states = s.path.clone();
                }
            }
            Event::Rewired(r) => self.current.rewired.push(r.node),
            Event::EllipseChanged(e) => self.ellipse = Some(e.clone()),
            Event::NearSet(n) => self.current.near = Some((n.radius, n.nodes.clone())),
            Event::GridBuilt(g) => self.grid_resolution = Some(g.resolution),
            Event::QueryResult(q) => {
                let path: Vec<[f64; 2]> = q.path.iter().map(|p| xy(p)).collect();
                if q.query == 0 && !path.is_empty() {
                    self.path = path.clone();
                    self.path_length = q.cost;
                    if body {
                        self.path_states = q.path.clone();
                    }
                }
                self.query_paths.push(path);
            }
            Event::CellExpanded(c) => self.expanded.push(c.at),
            Event::PathChecked(p) => self.path_checked(p),
            _ => {}
        }
    }

    /// What `path_checked` draws: each colliding segment of the path it names.
    fn path_checked(&mut self, p: &crate::event::PathChecked) {
        use crate::event::CheckedPath;
        let path = match p.path {
            // The planner's path as `finished` recorded it (the drawn path may be a trajectory).
            CheckedPath::Planner => self.query_paths.first().filter(|q| !q.is_empty()).unwrap_or(&self.path),
            CheckedPath::Shortcut => &self.shortcut,
            CheckedPath::Query => match self.query_paths.get(p.query as usize) {
                Some(q) => q,
                None => return,
            },
        };
        let drawn: Vec<_> = p
            .colliding
            .iter()
            .filter_map(|c| {
                let i = c.segment as usize;
                Some(([*path.get(i)?, *path.get(i + 1)?], c.contact))
            })
            .collect();
        self.path_collisions.extend(drawn);
        // The footprint where each segment first touches, from the path's full states.
        let states = match p.path {
            CheckedPath::Planner => &self.path_states,
            CheckedPath::Shortcut => &self.shortcut_states,
            CheckedPath::Query => return,
        };
        let poses: Vec<Vec<f64>> = p
            .colliding
            .iter()
            .filter_map(|c| {
                let i = c.segment as usize;
                let (a, b) = (states.get(i)?, states.get(i + 1)?);
                Some(self.view.pose_near(a, b, c.contact?))
            })
            .collect();
        self.collision_poses.extend(poses);
    }

    /// What `node_added` draws: the node's position, and the trajectory into it.
    fn node_added(&mut self, a: &crate::event::NodeAdded<Vec<f64>>) {
        // The tree ignores an id out of order (an unchecked stream): so does the drawing.
        if self.tree.len() != self.drawn.len() + 1 {
            return;
        }
        self.drawn.push(self.view.point(&a.state));
        let id = a.node as usize;
        if let Some((f, pts)) = self.pending_curve.take() {
            if Some(f) == a.parent {
                if id >= self.curves.len() {
                    self.curves.resize(id + 1, Vec::new());
                }
                self.curves[id] = pts;
            }
        }
        self.current.added = Some(a.node);
    }

    /// The solution changed (`goal_reached`, `best_cost`, `trees_joined`): redraw its path.
    fn solution_changed(&mut self) {
        let Some((ids, to_goal)) = self.tree.solution_nodes() else { return };
        let mut path: Vec<[f64; 2]> = Vec::with_capacity(ids.len() + 1);
        for (k, &id) in ids.iter().enumerate() {
            let parent = self.tree.node(id).and_then(|n| n.parent);
            // A simulated edge is drawn as its trajectory (which ends at the node).
            match self.curves.get(id as usize).filter(|c| !c.is_empty() && k > 0 && parent == Some(ids[k - 1])) {
                Some(c) => path.extend_from_slice(c),
                None => {
                    let p = self.node_at(id);
                    if path.last() != Some(&p) {
                        path.push(p);
                    }
                }
            }
        }
        if let (true, Some((_, goal))) = (to_goal, self.start_goal) {
            path.push(goal);
        }
        self.path = path;
        if self.view.has_body() {
            self.path_states = self.tree.solution_states();
        }
    }

    /// Node `id` as drawn, if it was added.
    pub fn node(&self, id: NodeId) -> Option<SnapNode> {
        let (n, &at) = (self.tree.node(id)?, self.drawn.get(id as usize)?);
        Some(SnapNode { at, parent: n.parent, cost: n.cost, added_at: n.added_at, tree: n.tree, pruned: n.pruned })
    }

    /// Every node as drawn, by id (pruned ones included: ids stay indices).
    pub fn nodes(&self) -> impl Iterator<Item = SnapNode> + '_ {
        (0..self.drawn.len() as NodeId).filter_map(|k| self.node(k))
    }

    /// Nodes added so far.
    pub fn node_count(&self) -> usize {
        self.drawn.len()
    }

    /// The roadmap's edges still in it (PRM; lazy PRM drops those found in collision), by ends.
    pub fn roadmap(&self) -> impl Iterator<Item = (NodeId, NodeId)> + '_ {
        self.tree.roadmap().iter().filter(|l| l.live()).map(|l| (l.a, l.b))
    }

    /// Iteration the goal was first reached.
    pub fn solved_at(&self) -> Option<u64> {
        self.tree.first_solution()
    }

    /// Node `id`'s configuration (robots with a body draw it), if it was added.
    pub fn node_state(&self, id: NodeId) -> Option<&[f64]> {
        self.tree.node(id).map(|n| n.state.as_slice())
    }

    /// The robot's outline at node `id` (empty if unknown, or for a point robot).
    pub fn outline_at(&self, id: NodeId) -> Vec<[f64; 2]> {
        match self.node_state(id) {
            Some(q) if self.view.has_body() => self.view.outline(q),
            _ => Vec::new(),
        }
    }

    /// Outlines of the robot along the planner's path (the shortcut path when there is no
    /// other): at most `max` ghosts, spread evenly over the waypoints, first and last included.
    pub fn ghosts(&self, max: usize) -> Vec<Vec<[f64; 2]>> {
        let states = if self.path_states.len() >= 2 { &self.path_states } else { &self.shortcut_states };
        if states.is_empty() || max == 0 {
            return Vec::new();
        }
        let n = states.len();
        let picks: Vec<usize> = if n <= max {
            (0..n).collect()
        } else {
            let mut v: Vec<usize> = (0..max).map(|k| k * (n - 1) / (max - 1).max(1)).collect();
            v.dedup();
            v
        };
        picks.into_iter().map(|i| self.view.outline(&states[i])).collect()
    }

    /// Position of node `id` as drawn (the origin if unknown).
    pub fn node_at(&self, id: NodeId) -> [f64; 2] {
        self.drawn.get(id as usize).copied().unwrap_or([0.0, 0.0])
    }

    /// Node positions as drawn, by id (pruned nodes included: ids stay indices).
    pub fn positions(&self) -> Vec<[f64; 2]> {
        self.drawn.clone()
    }

    /// Positions of the nodes still in the tree (not pruned).
    pub fn live_positions(&self) -> Vec<[f64; 2]> {
        self.tree.live().filter_map(|(k, _)| self.drawn.get(k as usize).copied()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::event::{NodeAdded, Sample};

    #[test]
    fn replays_up_to_the_iteration() {
        let add = |it, node, parent, x: f64| {
            Event::NodeAdded(NodeAdded { iteration: it, node, parent, state: vec![x, 0.0], cost: x, tree: 0 })
        };
        let sample =
            |it, x: f64| Event::Sample(Sample { iteration: it, state: vec![x, 1.0], goal_biased: false, tree: 0 });
        let events = vec![
            add(0, 0, None, 0.0),
            sample(1, 1.0),
            add(1, 1, Some(0), 1.0),
            sample(2, 2.0),
            add(2, 2, Some(1), 2.0),
        ];
        let s = Snapshot::at(events.clone(), 1);
        assert_eq!(s.node_count(), 2);
        assert_eq!(s.samples.len(), 1);
        assert_eq!(s.current.sample, Some([1.0, 1.0]));
        assert_eq!(s.current.added, Some(1));
        assert_eq!(s.node(1).map(|n| n.at), Some([1.0, 0.0]));
        let s = Snapshot::at(events, 5);
        assert_eq!(s.tree.branch(2), vec![0, 1, 2]);
        assert_eq!(s.node_count(), 3);
    }
}
