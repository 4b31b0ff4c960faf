//! The one fold of a recording: the tree (or roadmap) as it stands after each event, and a
//! [`replay`] that hands every reader each event together with that tree.
//!
//! What an event does to the tree is written here once: `node_added` adds a node,
//! `rewired` and `costs_propagated` change parents and costs, `nodes_pruned` takes nodes out,
//! `roadmap_edge` and `lazy_edge` build and thin a roadmap, `goal_reached`, `trees_joined`,
//! `best_cost` and a `query_result` for the map's own query set the current solution, and
//! `finished` ends the run. Readers (the snapshot, the summary, a node's life, the region
//! report, the tunnelling check, the Voronoi analysis) are [`Observer`]s: they keep what only
//! they need and read the rest from the [`TreeState`].
//!
//! Events are expected in file order and already checked by
//! [`super::validate::Validator`] (every reader in this crate checks them). On an unchecked
//! stream nothing panics and nothing is allocated beyond the events themselves: an event
//! naming a node that does not exist changes nothing, and a `node_added` whose id is not the
//! next one is ignored rather than padding the tree out to it.

use crate::event::{Event, LazyStatus, NodeId, OutcomeKind, TreeId};
use std::borrow::Borrow;
use std::collections::HashMap;

/// One node as it stands.
#[derive(Debug, Clone, PartialEq)]
pub struct TreeNode {
    /// Its configuration.
    pub state: Vec<f64>,
    /// Its parent (`None` for a root, and for every roadmap node).
    pub parent: Option<NodeId>,
    /// Its cost from its root, as last recorded (rewires and propagation update it).
    pub cost: f64,
    /// Which tree it belongs to (0 = start tree, 1 = goal tree).
    pub tree: TreeId,
    /// The iteration it was added in.
    pub added_at: u64,
    /// Taken out of the tree (Informed RRT*'s pruning, lazy RRT's removed subtrees).
    pub pruned: bool,
    /// Lazy RRT: the status of the edge from its parent, once one was recorded.
    pub edge: Option<LazyStatus>,
}

/// One roadmap edge (PRM).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadmapLink {
    /// One end (the newer node).
    pub a: NodeId,
    /// The other end.
    pub b: NodeId,
    /// Its length.
    pub length: f64,
    /// Lazy PRM: its status (`Removed`: found in collision and taken out of the roadmap).
    pub status: Option<LazyStatus>,
}

impl RoadmapLink {
    /// Whether it is still part of the roadmap.
    pub fn live(&self) -> bool {
        self.status != Some(LazyStatus::Removed)
    }
}

/// Where the current solution's path runs.
#[derive(Debug, Clone, PartialEq)]
pub enum SolutionPath {
    /// Along the tree to a node at the goal (`goal_reached`).
    ToNode(NodeId),
    /// Along the tree to a node, then straight to the goal (`best_cost`, RRT*).
    ToGoalFrom(NodeId),
    /// Along the start tree to `start_node`, then back along the goal tree from `goal_node`
    /// (`trees_joined`, RRT-Connect).
    Joined {
        /// The start tree's node at the joining edge.
        start_node: NodeId,
        /// The goal tree's node at the joining edge.
        goal_node: NodeId,
    },
    /// Through the roadmap, as the query's answer lists it (`query_result`, PRM).
    Listed(Vec<Vec<f64>>),
}

/// The current solution.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// The iteration it was found (or last improved) in.
    pub iteration: u64,
    /// Its cost as recorded.
    pub cost: f64,
    /// Where it runs.
    pub path: SolutionPath,
}

/// How the run ended (`finished`).
#[derive(Debug, Clone, PartialEq)]
pub struct Ending {
    /// The iteration it ended in.
    pub iteration: u64,
    /// Why it stopped.
    pub outcome: OutcomeKind,
    /// The final path (empty when unsolved).
    pub path: Vec<Vec<f64>>,
    /// Its length.
    pub path_length: Option<f64>,
}

/// The tree, the roadmap and the solution after the events applied so far.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TreeState {
    iteration: u64,
    events: u64,
    start_goal: Option<(Vec<f64>, Vec<f64>)>,
    nodes: Vec<TreeNode>,
    roadmap: Vec<RoadmapLink>,
    /// Roadmap edges by their ends (smaller id first), for `lazy_edge`.
    roadmap_index: HashMap<(NodeId, NodeId), usize>,
    lazy: [u64; 3],
    solution: Option<Solution>,
    first_solution: Option<u64>,
    ending: Option<Ending>,
}

fn ends(a: NodeId, b: NodeId) -> (NodeId, NodeId) {
    (a.min(b), a.max(b))
}

impl TreeState {
    /// An empty tree, before `run_started`.
    pub fn new() -> Self {
        Self::default()
    }

    /// Takes one event (in file order) into the tree.
    pub fn apply(&mut self, e: &Event<Vec<f64>>) {
        self.iteration = e.iteration();
        self.events += 1;
        match e {
            Event::RunStarted(r) => self.start_goal = Some((r.start.clone(), r.goal.clone())),
            Event::NodeAdded(a) if a.node as usize == self.nodes.len() => self.nodes.push(TreeNode {
                state: a.state.clone(),
                parent: a.parent.filter(|&p| (p as usize) < self.nodes.len()),
                cost: a.cost,
                tree: a.tree,
                added_at: a.iteration,
                pruned: false,
                edge: None,
            }),
            Event::Rewired(r) if (r.new_parent as usize) < self.nodes.len() => {
                if let Some(n) = self.nodes.get_mut(r.node as usize) {
                    n.parent = Some(r.new_parent);
                    n.cost = r.new_cost;
                }
            }
            Event::CostsPropagated(c) => {
                for (&k, &cost) in c.nodes.iter().zip(&c.costs) {
                    if let Some(n) = self.nodes.get_mut(k as usize) {
                        n.cost = cost;
                    }
                }
            }
            Event::NodesPruned(p) => {
                for &k in &p.nodes {
                    if let Some(n) = self.nodes.get_mut(k as usize) {
                        n.pruned = true;
                    }
                }
            }
            Event::RoadmapEdge(r) if self.has(r.a) && self.has(r.b) => {
                self.roadmap_index.insert(ends(r.a, r.b), self.roadmap.len());
                self.roadmap.push(RoadmapLink { a: r.a, b: r.b, length: r.length, status: None });
            }
            Event::LazyEdge(l) => self.lazy_edge(l),
            Event::GoalReached(g) if self.has(g.node) => self.solved(g.iteration, g.cost, SolutionPath::ToNode(g.node)),
            Event::BestCost(b) if self.has(b.node) => {
                self.solved(b.iteration, b.cost, SolutionPath::ToGoalFrom(b.node))
            }
            Event::TreesJoined(j) if self.has(j.start_node) && self.has(j.goal_node) => self.solved(
                j.iteration,
                j.cost,
                SolutionPath::Joined { start_node: j.start_node, goal_node: j.goal_node },
            ),
            Event::QueryResult(q) if q.query == 0 && q.found && !q.path.is_empty() => {
                let cost = q.cost.unwrap_or(f64::NAN);
                self.solved(q.iteration, cost, SolutionPath::Listed(q.path.clone()))
            }
            Event::Finished(f) => {
                self.ending = Some(Ending {
                    iteration: f.iteration,
                    outcome: f.outcome,
                    path: f.path.clone(),
                    path_length: f.path_length,
                })
            }
            _ => {}
        }
    }

    fn has(&self, id: NodeId) -> bool {
        (id as usize) < self.nodes.len()
    }

    fn solved(&mut self, iteration: u64, cost: f64, path: SolutionPath) {
        self.first_solution.get_or_insert(iteration);
        self.solution = Some(Solution { iteration, cost, path });
    }

    fn lazy_edge(&mut self, l: &crate::event::LazyEdge) {
        if let Some(n) = self.lazy.get_mut(l.status as usize) {
            *n += 1;
        }
        match self.roadmap_index.get(&ends(l.from, l.to)) {
            // Lazy PRM: a roadmap edge.
            Some(&k) => {
                if let Some(link) = self.roadmap.get_mut(k) {
                    link.status = Some(l.status);
                }
            }
            // Lazy RRT: the tree edge into `to` (its parent is `from`).
            None => {
                if let Some(n) = self.nodes.get_mut(l.to as usize).filter(|n| n.parent == Some(l.from)) {
                    n.edge = Some(l.status);
                }
            }
        }
    }

    /// The iteration of the last event applied.
    pub fn iteration(&self) -> u64 {
        self.iteration
    }

    /// Events applied.
    pub fn events(&self) -> u64 {
        self.events
    }

    /// The start and goal configurations, from `run_started`.
    pub fn start_goal(&self) -> Option<(&[f64], &[f64])> {
        self.start_goal.as_ref().map(|(s, g)| (s.as_slice(), g.as_slice()))
    }

    /// Every node added so far, by id (pruned ones included: ids stay indices).
    pub fn nodes(&self) -> &[TreeNode] {
        &self.nodes
    }

    /// Node `id`, if it was added.
    pub fn node(&self, id: NodeId) -> Option<&TreeNode> {
        self.nodes.get(id as usize)
    }

    /// Nodes added so far.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether no node was added yet.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The nodes still in the tree, with their ids.
    pub fn live(&self) -> impl Iterator<Item = (NodeId, &TreeNode)> {
        self.nodes.iter().enumerate().filter(|(_, n)| !n.pruned).map(|(k, n)| (k as NodeId, n))
    }

    /// Every roadmap edge recorded, removed ones included (see [`RoadmapLink::live`]).
    pub fn roadmap(&self) -> &[RoadmapLink] {
        &self.roadmap
    }

    /// Lazy edges recorded by status: deferred, checked late and free, checked late and removed.
    pub fn lazy_counts(&self) -> [u64; 3] {
        self.lazy
    }

    /// The current solution, once one was found.
    pub fn solution(&self) -> Option<&Solution> {
        self.solution.as_ref()
    }

    /// The iteration the first solution was found in.
    pub fn first_solution(&self) -> Option<u64> {
        self.first_solution
    }

    /// How the run ended, once `finished` was applied.
    pub fn ending(&self) -> Option<&Ending> {
        self.ending.as_ref()
    }

    /// The nodes from the root of `id`'s tree down to `id`, root first (empty if `id` does
    /// not exist). Bounded by the tree's size, so a cycle in a corrupt stream ends.
    pub fn branch(&self, id: NodeId) -> Vec<NodeId> {
        let mut out = Vec::new();
        let mut cur = self.has(id).then_some(id);
        while let Some(k) = cur {
            if out.len() > self.nodes.len() {
                break;
            }
            out.push(k);
            cur = self.nodes.get(k as usize).and_then(|n| n.parent);
        }
        out.reverse();
        out
    }

    /// Edges between `id` and its root (0 for a root).
    pub fn depth(&self, id: NodeId) -> usize {
        self.branch(id).len().saturating_sub(1)
    }

    /// The current solution's nodes in order from the start, and whether the goal follows
    /// them as a last waypoint of its own (`best_cost`); `None` without a solution, or for a
    /// roadmap query's (whose path is listed, see [`TreeState::solution_states`]).
    pub fn solution_nodes(&self) -> Option<(Vec<NodeId>, bool)> {
        match &self.solution.as_ref()?.path {
            SolutionPath::ToNode(n) => Some((self.branch(*n), false)),
            SolutionPath::ToGoalFrom(n) => Some((self.branch(*n), true)),
            SolutionPath::Joined { start_node, goal_node } => {
                let mut path = self.branch(*start_node);
                let mut back = self.branch(*goal_node);
                back.reverse();
                path.extend(back);
                Some((path, false))
            }
            SolutionPath::Listed(_) => None,
        }
    }

    /// The current solution's configurations from start to goal (empty without one). Where
    /// the two trees' nodes at a joining edge coincide, the state appears once.
    pub fn solution_states(&self) -> Vec<Vec<f64>> {
        if let Some(SolutionPath::Listed(path)) = self.solution.as_ref().map(|s| &s.path) {
            return path.clone();
        }
        let Some((ids, to_goal)) = self.solution_nodes() else { return Vec::new() };
        let mut out: Vec<Vec<f64>> = Vec::with_capacity(ids.len() + 1);
        for q in ids.iter().filter_map(|&k| self.node(k)).map(|n| &n.state) {
            if out.last() != Some(q) {
                out.push(q.clone());
            }
        }
        if let (true, Some((_, goal))) = (to_goal, self.start_goal()) {
            out.push(goal.to_vec());
        }
        out
    }
}

/// A reader that follows a replay: it sees each event after the tree took it in.
pub trait Observer {
    /// One event, and the tree as it stands after it.
    fn observe(&mut self, event: &Event<Vec<f64>>, tree: &TreeState);
}

impl<F: FnMut(&Event<Vec<f64>>, &TreeState)> Observer for F {
    fn observe(&mut self, event: &Event<Vec<f64>>, tree: &TreeState) {
        self(event, tree)
    }
}

/// Runs `events` (in file order, owned or borrowed) through one [`TreeState`], handing each
/// observer every event with the tree after it; returns the tree at the end. One pass:
/// memory is the tree plus what the observers keep.
pub fn replay<E: Borrow<Event<Vec<f64>>>>(
    events: impl IntoIterator<Item = E>,
    observers: &mut [&mut dyn Observer],
) -> TreeState {
    let mut tree = TreeState::new();
    for e in events {
        let e = e.borrow();
        tree.apply(e);
        for o in observers.iter_mut() {
            o.observe(e, &tree);
        }
    }
    tree
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::event::{BestCost, LazyEdge, NodeAdded, NodesPruned, Rewired, RoadmapEdge, RunStarted, TreesJoined};

    fn add(iteration: u64, node: NodeId, parent: Option<NodeId>, x: f64, tree: TreeId) -> Event<Vec<f64>> {
        Event::NodeAdded(NodeAdded { iteration, node, parent, state: vec![x, 0.0], cost: x, tree })
    }

    fn started() -> Event<Vec<f64>> {
        Event::RunStarted(Box::new(RunStarted {
            iteration: 0,
            planner: "rrt_star".into(),
            space: "point2".into(),
            rng: "chacha".into(),
            seed: 0,
            params: serde_json::Value::Null,
            start: vec![0.0, 0.0],
            goal: vec![9.0, 0.0],
        }))
    }

    #[test]
    fn rewires_prunes_and_solutions_change_the_tree() {
        let rewired = Event::Rewired(Rewired {
            iteration: 3,
            node: 2,
            old_parent: 1,
            new_parent: 0,
            old_cost: 2.0,
            new_cost: 1.5,
            propagated: 0,
        });
        let best = Event::BestCost(BestCost { iteration: 3, node: 2, cost: 8.5 });
        let pruned = Event::NodesPruned(NodesPruned { iteration: 4, nodes: vec![1] });
        let events = vec![started(), add(0, 0, None, 0.0, 0), add(1, 1, Some(0), 1.0, 0), add(2, 2, Some(1), 2.0, 0)];
        let mut seen = Vec::new();
        let mut watch = |e: &Event<Vec<f64>>, t: &TreeState| seen.push((e.kind(), t.len()));
        let mut tree = replay(&events, &mut [&mut watch]);
        assert_eq!(seen.last(), Some(&(crate::event::EventKind::NodeAdded, 3)));
        assert_eq!(tree.branch(2), vec![0, 1, 2]);
        assert_eq!(tree.depth(2), 2);
        for e in [&rewired, &best, &pruned] {
            tree.apply(e);
        }
        assert_eq!(tree.branch(2), vec![0, 2]);
        assert_eq!(tree.node(2).map(|n| n.cost), Some(1.5));
        assert_eq!(tree.first_solution(), Some(3));
        assert_eq!(tree.solution_states(), vec![vec![0.0, 0.0], vec![2.0, 0.0], vec![9.0, 0.0]]);
        assert_eq!(tree.live().map(|(k, _)| k).collect::<Vec<_>>(), vec![0, 2]);
    }

    #[test]
    fn joined_trees_give_one_path_and_roadmap_edges_can_be_removed() {
        let mut tree = TreeState::new();
        for e in [started(), add(0, 0, None, 0.0, 0), add(0, 1, None, 4.0, 1), add(1, 2, Some(0), 2.0, 0)] {
            tree.apply(&e);
        }
        tree.apply(&add(1, 3, Some(1), 2.0, 1));
        tree.apply(&Event::TreesJoined(TreesJoined { iteration: 1, start_node: 2, goal_node: 3, cost: 4.0 }));
        assert_eq!(tree.solution_nodes(), Some((vec![0, 2, 3, 1], false)));
        // The two ends of the joining edge coincide: one waypoint.
        assert_eq!(tree.solution_states(), vec![vec![0.0, 0.0], vec![2.0, 0.0], vec![4.0, 0.0]]);
        tree.apply(&Event::RoadmapEdge(RoadmapEdge { iteration: 2, a: 2, b: 0, length: 2.0 }));
        let removed = LazyEdge { iteration: 2, from: 0, to: 2, status: LazyStatus::Removed };
        tree.apply(&Event::LazyEdge(removed));
        assert_eq!(tree.roadmap().iter().filter(|l| l.live()).count(), 0);
        assert_eq!(tree.lazy_counts(), [0, 0, 1]);
    }

    #[test]
    fn an_unchecked_stream_cannot_grow_the_tree_out_of_order() {
        let mut tree = TreeState::new();
        tree.apply(&add(0, 4_000_000_000, None, 0.0, 0));
        tree.apply(&add(0, 0, Some(7), 0.0, 0));
        assert_eq!(tree.len(), 1);
        assert_eq!(tree.node(0).and_then(|n| n.parent), None);
        assert!(tree.branch(9).is_empty());
    }
}
