//! The tunnelling check: every edge a recording accepted, re-checked with the certified
//! checker. An edge accepted by a discretised check can pass straight through a thin wall
//! (the tutorial's "edge tunnelling" failure); this finds each one, with where it crosses.

use crate::collision::MotionChecker;
use crate::event::{Event, NodeId};
use crate::read::{replay, TreeState};
use crate::scenario::Scenario;
use crate::space::{State, StateSpace};
use serde::Serialize;

/// Which kind of accepted edge a tunnel is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EdgeKind {
    /// A tree edge (parent to new node).
    Tree,
    /// An edge made by an RRT* rewire.
    Rewire,
    /// A PRM roadmap edge.
    Roadmap,
    /// A segment of the shortcut path.
    Shortcut,
}

/// An accepted edge that passes through an obstacle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tunnel {
    /// Iteration the edge was accepted at.
    pub iteration: u64,
    /// What kind of edge.
    pub kind: EdgeKind,
    /// One end (the parent; for shortcut segments, the waypoint index).
    pub from: NodeId,
    /// The other end (the new node; for shortcut segments, the waypoint index).
    pub to: NodeId,
    /// The obstacle it passes through (`None`: the robot meets itself).
    pub obstacle: Option<u32>,
    /// Where: the robot's reference point at the first state along the edge in contact.
    pub crossing: [f64; 2],
    /// The edge's ends as drawn (the robot's reference point).
    pub segment: [[f64; 2]; 2],
}

/// What [`find_tunnels`] found.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct EdgeReport {
    /// Accepted edges re-checked.
    pub edges_checked: u64,
    /// Those that pass through an obstacle, in file order.
    pub tunnels: Vec<Tunnel>,
}

/// Re-checks every accepted edge of a recording (`events`, decoded) with the certified checker
/// of `scenario` (its robot and metric; the recorded edge check is not used).
pub fn find_tunnels(scenario: &Scenario<'_>, events: impl IntoIterator<Item = Event<Vec<f64>>>) -> EdgeReport {
    let certified = scenario.recertified();
    crate::with_problem!(&certified, |space, checker| scan(&space, &checker, events))
}

fn scan<Sp, Mc>(space: &Sp, checker: &Mc, events: impl IntoIterator<Item = Event<Vec<f64>>>) -> EdgeReport
where
    Sp: StateSpace,
    Mc: MotionChecker<Sp::State>,
{
    let mut report = EdgeReport::default();
    // A recording's header may claim another dimension than its embedded map's robot has:
    // states of the wrong length are skipped, never handed to the checker.
    let state = |c: &[f64]| if c.len() == space.dimension() { Sp::State::from_coords(c) } else { None };
    let check =
        |report: &mut EdgeReport, it: u64, kind: EdgeKind, ids: (NodeId, NodeId), a: &Sp::State, b: &Sp::State| {
            report.edges_checked += 1;
            if checker.motion_free(a, b) {
                return;
            }
            let hit = checker.first_collision(a, b);
            let (pa, pb) = (space.workspace_point(a), space.workspace_point(b));
            report.tunnels.push(Tunnel {
                iteration: it,
                kind,
                from: ids.0,
                to: ids.1,
                obstacle: hit.and_then(|h| h.obstacle),
                crossing: hit.and_then(|h| h.contact).unwrap_or(pa),
                segment: [pa, pb],
            });
        };
    // An accepted edge between two nodes of the tree (as the replay holds them).
    let edge = |report: &mut EdgeReport, tree: &TreeState, it: u64, kind: EdgeKind, (a, b): (NodeId, NodeId)| {
        let (Some(qa), Some(qb)) = (tree.node(a), tree.node(b)) else { return };
        if let (Some(qa), Some(qb)) = (state(&qa.state), state(&qb.state)) {
            check(report, it, kind, (a, b), &qa, &qb);
        }
    };
    let mut scan_event = |e: &Event<Vec<f64>>, tree: &TreeState| match e {
        Event::NodeAdded(n) => {
            if let Some(p) = tree.node(n.node).and_then(|node| node.parent) {
                edge(&mut report, tree, n.iteration, EdgeKind::Tree, (p, n.node));
            }
        }
        Event::Rewired(r) => edge(&mut report, tree, r.iteration, EdgeKind::Rewire, (r.new_parent, r.node)),
        Event::RoadmapEdge(r) => edge(&mut report, tree, r.iteration, EdgeKind::Roadmap, (r.a, r.b)),
        Event::ShortcutFinished(s) => {
            let path: Vec<Sp::State> = s.path.iter().filter_map(|q| state(q)).collect();
            for (k, w) in path.windows(2).enumerate() {
                check(&mut report, s.iteration, EdgeKind::Shortcut, (k as NodeId, k as NodeId + 1), &w[0], &w[1]);
            }
        }
        _ => {}
    };
    replay(events, &mut [&mut scan_event]);
    report
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::event::NodeAdded;

    #[test]
    fn states_of_the_wrong_length_are_skipped() {
        // A hostile recording: an arm map embedded, but 3-coordinate states (the header can
        // claim any dimension). Re-checking must not index past the states.
        let map = crate::map::Map::parse(include_str!("../../../../maps/arm7.toml"), "arm7.toml").unwrap();
        let sc = Scenario::certified(&map).unwrap();
        let add = |node, parent, state: Vec<f64>| {
            Event::NodeAdded(NodeAdded { iteration: node as u64, node, parent, state, cost: 0.0, tree: 0 })
        };
        let events = vec![add(0, None, vec![0.0; 3]), add(1, Some(0), vec![0.1; 3]), add(2, Some(0), vec![0.0; 9])];
        let report = find_tunnels(&sc, events);
        assert_eq!(report.edges_checked, 0);
    }
}
