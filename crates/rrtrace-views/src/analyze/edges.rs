//! The tunnelling check: every edge a recording accepted, re-checked with the certified
//! checker. An edge accepted by a discretised check can pass straight through a thin wall
//! (the tutorial's "edge tunnelling" failure); this finds each one, with where it crosses.

use crate::collision::MotionChecker;
use crate::event::{Event, NodeId};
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
    // Node states by id: bounded by the file (the reader checked ids are dense).
    let mut nodes: Vec<Option<Sp::State>> = Vec::new();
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
    for e in events {
        match &e {
            Event::NodeAdded(n) => {
                let Some(q) = state(&n.state) else { continue };
                let id = n.node as usize;
                if nodes.len() <= id {
                    nodes.resize(id + 1, None);
                }
                if let Some(Some(p)) = n.parent.and_then(|p| nodes.get(p as usize)) {
                    let p = p.clone();
                    check(&mut report, n.iteration, EdgeKind::Tree, (n.parent.unwrap_or(0), n.node), &p, &q);
                }
                nodes[id] = Some(q);
            }
            Event::Rewired(r) => {
                if let (Some(Some(a)), Some(Some(b))) = (nodes.get(r.new_parent as usize), nodes.get(r.node as usize)) {
                    let (a, b) = (a.clone(), b.clone());
                    check(&mut report, r.iteration, EdgeKind::Rewire, (r.new_parent, r.node), &a, &b);
                }
            }
            Event::RoadmapEdge(r) => {
                if let (Some(Some(a)), Some(Some(b))) = (nodes.get(r.a as usize), nodes.get(r.b as usize)) {
                    let (a, b) = (a.clone(), b.clone());
                    check(&mut report, r.iteration, EdgeKind::Roadmap, (r.a, r.b), &a, &b);
                }
            }
            Event::ShortcutFinished(s) => {
                let path: Vec<Sp::State> = s.path.iter().filter_map(|q| state(q)).collect();
                for (k, w) in path.windows(2).enumerate() {
                    check(&mut report, s.iteration, EdgeKind::Shortcut, (k as NodeId, k as NodeId + 1), &w[0], &w[1]);
                }
            }
            _ => {}
        }
    }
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
