//! Checks on decoded events: what a recording says must be true of the world it carries.

use crate::common::{plan_into, rrtrace, show};
use rrtrace::collision::{Collision, MotionChecker};
use rrtrace::event::{Event, OutcomeKind, ShortcutOutcome};
use rrtrace::map::Map;
use rrtrace::read::{read_mcap, Recording};
use rrtrace::run::RunSpec;
use rrtrace::scenario::Scenario;
use rrtrace::space::{State, StateSpace};
use std::collections::HashMap;

/// The recorded run's own space and checker (its robot and edge check), asked about states
/// given as numbers.
struct Oracle<'m>(Scenario<'m>);

impl Oracle<'_> {
    fn motion_free(&self, a: &[f64], b: &[f64]) -> bool {
        rrtrace::with_problem!(&self.0, |_space, checker| checker
            .motion_free(&State::from_coords(a).unwrap(), &State::from_coords(b).unwrap()))
    }
    fn state_free(&self, q: &[f64]) -> bool {
        self.motion_free(q, q)
    }
    fn first_collision(&self, a: &[f64], b: &[f64]) -> Option<Collision> {
        rrtrace::with_problem!(&self.0, |_space, checker| checker
            .first_collision(&State::from_coords(a).unwrap(), &State::from_coords(b).unwrap()))
    }
    fn distance(&self, a: &[f64], b: &[f64]) -> f64 {
        rrtrace::with_problem!(&self.0, |space, _checker| space
            .distance(&State::from_coords(a).unwrap(), &State::from_coords(b).unwrap()))
    }
    fn in_bounds(&self, q: &[f64]) -> bool {
        match self.0.map.robot {
            rrtrace::map::RobotSpec::Arm(_) => q.iter().all(|a| a.abs() <= std::f64::consts::PI),
            _ => self.0.map.bounds.contains([q[0], q[1]]),
        }
    }
}

/// Every invariant of a recording (any planner of the RRT family, any robot); returns the outcome.
pub fn check_recording(rec: &Recording) -> OutcomeKind {
    let map = Map::parse(&rec.header.map_source, "embedded map").expect("the embedded map parses");
    let spec = RunSpec::from_header(&rec.header).expect("the header rebuilds the run");
    let world = Oracle(spec.scenario(&map).expect("the recorded scenario builds"));
    let mut nodes: HashMap<u32, (Vec<f64>, Option<u32>)> = HashMap::new();
    let (mut samples, mut max_iter_seen) = (0u64, 0u64);
    let mut finished = None;
    let mut shortcut: Vec<Vec<f64>> = Vec::new();
    let mut shortcut_done = false;
    assert!(matches!(rec.events.first(), Some(Event::RunStarted(_))), "a recording starts with run_started");
    let planner = rec.header.planner.as_str();
    let (tree_planner, roadmap) = (planner.contains("rrt"), planner == "prm");
    for e in &rec.events {
        assert!(e.iteration() >= max_iter_seen || matches!(e, Event::Finished(_)), "iterations never go back: {e:?}");
        max_iter_seen = max_iter_seen.max(e.iteration());
        match e {
            Event::Sample(s) => {
                samples += 1;
                if roadmap {
                    assert!(s.iteration >= samples, "at most one sample per iteration, in order");
                } else {
                    assert_eq!(s.iteration, samples, "one sample per iteration, in order");
                }
                let p = s.state.clone();
                assert!(world.in_bounds(&p), "sample inside the bounds: {p:?}");
            }
            Event::NodeAdded(n) => {
                let p = n.state.clone();
                assert!(nodes.insert(n.node, (p.clone(), n.parent)).is_none(), "node ids are unique");
                assert_eq!(n.node as usize, nodes.len() - 1, "node ids are dense, in order");
                assert!(world.state_free(&p), "node {} lies in free space", n.node);
                match n.parent {
                    None if roadmap => {}
                    None if n.tree == 0 => assert_eq!(p, map.start, "the start tree's root is the start"),
                    None => assert_eq!(p, map.goal, "the goal tree's root is the goal"),
                    Some(parent) => {
                        let a = &nodes[&parent].0;
                        assert!(world.motion_free(a, &p), "node {} edge {a:?}-{p:?} is collision-free", n.node);
                    }
                }
            }
            Event::RoadmapEdge(r) => {
                let (a, b) = (&nodes[&r.a].0, &nodes[&r.b].0);
                assert!(world.motion_free(a, b), "roadmap edge {a:?}-{b:?} is collision-free");
            }
            Event::CellExpanded(c) => {
                assert!(world.state_free(&c.at), "expanded cell centre {:?} is free", c.at);
                assert!(c.f >= c.g, "f = g + h with h >= 0");
            }
            Event::Rewired(r) => {
                let (a, b) = (&nodes[&r.new_parent].0, &nodes[&r.node].0);
                assert!(world.motion_free(a, b), "rewired edge {a:?}-{b:?} is collision-free");
                assert!(r.new_cost < r.old_cost, "a rewire lowers the cost");
                nodes.get_mut(&r.node).unwrap().1 = Some(r.new_parent);
            }
            Event::EdgeRejected(r) => {
                let a = &nodes[&r.from].0;
                let b = &r.to;
                assert!(!world.motion_free(a, b), "rejected edge {a:?}-{b:?} really collides");
                let hit = world.first_collision(a, b).unwrap();
                assert_eq!(hit.obstacle, r.obstacle, "the obstacle recorded is the one hit first");
                if let Some(o) = r.obstacle {
                    assert!((o as usize) < map.obstacles.len());
                }
            }
            Event::Finished(f) => {
                finished = Some(f.clone());
                shortcut = f.path.clone();
            }
            Event::ShortcutAttempt(a) => {
                assert!(finished.is_some(), "shortcutting comes after the planner");
                let (i, j) = (a.i as usize, a.j as usize);
                assert!(i < j && j < shortcut.len(), "attempt indices within the path");
                let free = world.motion_free(&shortcut[i], &shortcut[j]);
                match a.outcome {
                    ShortcutOutcome::Adjacent => assert_eq!(j - i, 1),
                    ShortcutOutcome::Collision => {
                        assert!(j - i > 1 && !free, "a collision verdict collides")
                    }
                    ShortcutOutcome::Accepted => {
                        assert!(j - i > 1 && free, "an accepted shortcut is free");
                        shortcut.drain(i + 1..j);
                    }
                }
                assert_eq!(a.waypoints as usize, shortcut.len());
            }
            Event::ShortcutFinished(sf) => {
                let path = sf.path.clone();
                assert_eq!(path, shortcut, "the final shortcut path is the replayed one");
                assert_eq!(path.first(), Some(&map.start));
                assert_eq!(path.last(), Some(&map.goal));
                for w in path.windows(2) {
                    assert!(world.motion_free(&w[0], &w[1]), "shortcut segment is free");
                }
                let raw = finished.as_ref().and_then(|f| f.path_length).unwrap();
                assert!(sf.length <= raw + 1e-12, "shortcutting never lengthens the path");
                shortcut_done = true;
            }
            _ => {}
        }
    }
    let f = finished.expect("a recording ends with finished");
    if tree_planner {
        assert_eq!(f.iteration, samples, "sample events == iterations");
    }
    if planner != "astar" {
        assert_eq!(f.nodes as usize, nodes.len(), "node_added events == nodes");
    }
    assert_eq!(shortcut_done, f.outcome == OutcomeKind::Solved, "solved runs are shortcut");
    if f.outcome == OutcomeKind::Solved {
        let path = f.path.clone();
        assert_eq!(path.first(), Some(&map.start), "path starts at the start");
        assert_eq!(path.last(), Some(&map.goal), "path ends at the goal");
        let mut length = 0.0;
        for w in path.windows(2) {
            assert!(world.motion_free(&w[0], &w[1]), "path segment {:?}-{:?} is collision-free", w[0], w[1]);
            length += world.distance(&w[0], &w[1]);
            if rec.header.planner != "rrt" {
                continue;
            }
            // Continuity (RRT): each waypoint is the tree parent of the next. (A state can be in
            // the tree twice: a full step onto the goal adds it, then the goal connection.)
            assert!(nodes.values().any(|(p, _)| *p == w[1]), "waypoints are tree nodes");
            let joined = nodes.values().any(|(p, parent)| *p == w[1] && parent.map(|id| &nodes[&id].0) == Some(&w[0]));
            assert!(joined, "consecutive waypoints {:?} -> {:?} are joined by a tree edge", w[0], w[1]);
        }
        assert!((length - f.path_length.unwrap()).abs() < 1e-9);
    } else {
        assert!(f.path.is_empty() && f.path_length.is_none());
    }
    f.outcome
}

#[test]
fn recordings_of_every_bundled_map_hold_their_invariants() {
    let dir = tempfile::tempdir().unwrap();
    for (map, seed) in [("tutorial", "0"), ("tutorial", "7"), ("corridor", "1"), ("thin_wall", "0"), ("cluttered", "2")]
    {
        let (out, mcap, _) = plan_into(dir.path(), map, &format!("maps/{map}.toml"), &["--seed", seed]);
        assert_eq!(out.status.code(), Some(0), "{map}: {}", show(&out));
        let rec = read_mcap(&mcap).unwrap();
        assert_eq!(check_recording(&rec), OutcomeKind::Solved, "{map} seed {seed}");
        assert_eq!(rec.header.seed.to_string(), seed);
        assert_eq!(rec.header.map_name, map);
    }
}

#[test]
fn golden_recordings_hold_their_invariants() {
    for name in [
        "tutorial",
        "corridor",
        "tutorial_rrt_connect",
        "tutorial_rrt_star",
        "tutorial_informed_rrt_star",
        "tutorial_prm",
        "tutorial_astar",
        "thin_wall_disk",
        "se2_doorway_rrt_connect",
        "arm7_rrt",
        "arm7_rrt_connect",
    ] {
        let rec = read_mcap(crate::common::root().join(format!("recordings/{name}.mcap"))).unwrap();
        assert_eq!(check_recording(&rec), OutcomeKind::Solved);
    }
}

#[test]
fn unsolvable_map_exits_3_and_still_records() {
    let dir = tempfile::tempdir().unwrap();
    let (out, mcap, rrd) = plan_into(dir.path(), "walled", "maps/walled_goal.toml", &["--max-iter", "800", "--json"]);
    assert_eq!(out.status.code(), Some(3), "{}", show(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["solved"], false);
    assert_eq!(json["outcome"], "iteration_budget");
    assert_eq!(json["path"], serde_json::Value::Null);
    assert!(rrd.exists());
    let rec = read_mcap(&mcap).unwrap();
    assert_eq!(check_recording(&rec), OutcomeKind::IterationBudget);
}

#[test]
fn time_budget_is_a_typed_outcome() {
    let out = rrtrace(&[
        "plan",
        "--map",
        "maps/walled_goal.toml",
        "--max-iter",
        "100000000",
        "--time-limit",
        "0.2",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(3), "{}", show(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["outcome"], "time_budget");
}

#[test]
fn json_output_has_every_field() {
    let out = rrtrace(&["plan", "--map", "maps/tutorial.toml", "--seed", "0", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in
        ["planner", "seed", "rng", "solved", "outcome", "iterations", "nodes", "path", "path_length", "events", "files"]
    {
        assert!(j.get(key).is_some(), "missing {key} in {j}");
    }
    assert_eq!(j["events"]["sample"], j["iterations"]);
    assert_eq!(j["events"]["node_added"], j["nodes"]);
    let path = j["path"].as_array().unwrap();
    assert_eq!(path[0], serde_json::json!([0.5, 0.5]));
    assert_eq!(path[path.len() - 1], serde_json::json!([9.5, 9.5]));
}

#[test]
fn python_rng_reproduces_the_tutorial_run() {
    let out = rrtrace(&["plan", "--map", "maps/tutorial.toml", "--rng", "python", "--seed", "0", "--json"]);
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["iterations"], 175);
    assert_eq!(j["nodes"], 124);
    assert_eq!(j["path"].as_array().unwrap().len(), 34);
    assert_eq!(format!("{:.2}", j["path_length"].as_f64().unwrap()), "16.03");
}

#[test]
fn explore_keeps_growing_to_the_budget() {
    let out = rrtrace(&["plan", "--map", "maps/tutorial.toml", "--explore", "--max-iter", "2000", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["iterations"], 2000);
    assert_eq!(j["solved"], true);
}
