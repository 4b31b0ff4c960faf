//! A planner written outside rrtrace, recorded by rrtrace: a small EST (expansive space tree).
//!
//! EST grows a tree by picking a node with probability inversely proportional to how crowded
//! its neighbourhood is, drawing a random state near it, and keeping the motion if it is free.
//! This file owns the algorithm; rrtrace supplies the world (a map file, its obstacles and an
//! exact collision checker) and records every step through [`rrtrace::recorder::Recorder`]:
//! the same MCAP log and `.rrd` view as rrtrace's own planners, so `inspect`, `render`,
//! `animate`, `analyze` and `diff` work on it.
//!
//! Run: `cargo run --release --example custom_planner -- [OUT_DIR]` (default `target/examples`),
//! then for example `rrtrace render OUT_DIR/est.mcap --out est.png`.

use rrtrace::collision::{MotionChecker, ObstacleWorld, PointRobot};
use rrtrace::event::{
    EdgeRejected, Event, Finished, GoalReached, Nearest, NodeAdded, OutcomeKind, RunStarted, Sample, Steer,
};
use rrtrace::map::Map;
use rrtrace::recorder::{Recorder, RecorderRrd};
use rrtrace::recording::RunHeader;
use rrtrace::rng::{ChaChaSource, PlannerRng};
use rrtrace::space::{Point2Space, StateSpace};
use std::path::{Path, PathBuf};

/// EST's parameters.
#[derive(Debug, Clone, serde::Serialize)]
struct EstParams {
    /// Radius of the disc new states are drawn in around the chosen node.
    radius: f64,
    /// Radius within which neighbours count against a node's weight.
    crowding_radius: f64,
    /// Iteration budget.
    max_iter: u64,
}

/// What a run produced.
#[derive(Debug)]
struct EstRun {
    solved: bool,
    iterations: u64,
    nodes: usize,
    events: u64,
}

/// Events of this planner: its states are `[x, y]`.
type E = Event<[f64; 2]>;

/// Runs EST on `map` from `seed`, recording to `mcap` and `rrd`.
fn run(map: &Map, seed: u64, mcap: &Path, rrd: &Path) -> anyhow::Result<EstRun> {
    let params = EstParams { radius: 1.0, crowding_radius: 1.0, max_iter: 5000 };
    let world = ObstacleWorld::new(&map.obstacles);
    let checker = PointRobot { world: &world };
    let space = Point2Space::new(map.bounds);
    let mut header = RunHeader::new("est", map, space.info(), seed);
    header.rng = "chacha".into();
    header.params = serde_json::to_value(&params)?;
    let mut rec = Recorder::builder(header.clone(), map).mcap(mcap).rrd(rrd).create()?;

    let mut rng = ChaChaSource::new(seed);
    let (start, goal) = ([map.start[0], map.start[1]], [map.goal[0], map.goal[1]]);
    rec.try_record(&E::RunStarted(Box::new(RunStarted {
        iteration: 0,
        planner: header.planner.clone(),
        space: header.space.clone(),
        rng: header.rng.clone(),
        seed,
        params: header.params.clone(),
        start,
        goal,
    })))?;
    let mut nodes: Vec<[f64; 2]> = vec![start];
    let mut parent: Vec<Option<u32>> = vec![None];
    let mut cost: Vec<f64> = vec![0.0];
    let mut crowding: Vec<u32> = vec![0]; // neighbours within crowding_radius
    rec.try_record(&E::NodeAdded(NodeAdded { iteration: 0, node: 0, parent: None, state: start, cost: 0.0, tree: 0 }))?;

    let mut goal_node = None;
    let mut iteration = 0;
    while iteration < params.max_iter && goal_node.is_none() {
        iteration += 1;
        // Pick a node with weight 1 / (1 + its neighbours): sparse regions expand first.
        let weights: Vec<f64> = crowding.iter().map(|&c| 1.0 / (1.0 + c as f64)).collect();
        let mut pick = rng.random() * weights.iter().sum::<f64>();
        let mut chosen = weights.len() - 1;
        for (k, w) in weights.iter().enumerate() {
            if pick < *w {
                chosen = k;
                break;
            }
            pick -= w;
        }
        let from = nodes[chosen];
        // A random state in the disc around it (clamped to the bounds).
        let (r, a) = (params.radius * rng.random().sqrt(), rng.uniform(0.0, std::f64::consts::TAU));
        let b = map.bounds;
        let q = [(from[0] + r * a.cos()).clamp(b.min[0], b.max[0]), (from[1] + r * a.sin()).clamp(b.min[1], b.max[1])];
        let node = chosen as u32;
        rec.try_record(&E::Sample(Sample { iteration, state: q, goal_biased: false, tree: 0 }))?;
        let d = space.distance(&from, &q);
        rec.try_record(&E::Nearest(Nearest { iteration, node, distance: d, tree: 0 }))?;
        rec.try_record(&E::Steer(Steer { iteration, from: node, state: q, truncated: false, tree: 0 }))?;
        if let Some(hit) = checker.first_collision(&from, &q) {
            rec.try_record(&E::EdgeRejected(EdgeRejected {
                iteration,
                from: node,
                to: q,
                obstacle: hit.obstacle,
                contact: hit.contact,
                tree: 0,
            }))?;
            continue;
        }
        let id = nodes.len() as u32;
        let c = cost[chosen] + d;
        let mut near = 0;
        for (k, p) in nodes.iter().enumerate() {
            if space.distance(p, &q) <= params.crowding_radius {
                crowding[k] += 1;
                near += 1;
            }
        }
        nodes.push(q);
        parent.push(Some(node));
        cost.push(c);
        crowding.push(near);
        rec.try_record(&E::NodeAdded(NodeAdded {
            iteration,
            node: id,
            parent: Some(node),
            state: q,
            cost: c,
            tree: 0,
        }))?;
        // The goal joins when it is within tolerance and visible.
        if space.distance(&q, &goal) <= map.goal_tolerance && checker.motion_free(&q, &goal) {
            let g = nodes.len() as u32;
            let gc = c + space.distance(&q, &goal);
            nodes.push(goal);
            parent.push(Some(id));
            cost.push(gc);
            crowding.push(0);
            rec.try_record(&E::NodeAdded(NodeAdded {
                iteration,
                node: g,
                parent: Some(id),
                state: goal,
                cost: gc,
                tree: 0,
            }))?;
            rec.try_record(&E::GoalReached(GoalReached { iteration, node: g, cost: gc }))?;
            goal_node = Some(g);
        }
    }
    let path: Vec<[f64; 2]> = match goal_node {
        Some(g) => {
            let mut path = vec![nodes[g as usize]];
            let mut at = parent[g as usize];
            while let Some(p) = at {
                path.push(nodes[p as usize]);
                at = parent[p as usize];
            }
            path.reverse();
            path
        }
        None => Vec::new(),
    };
    rec.try_record(&E::Finished(Finished {
        iteration,
        outcome: if goal_node.is_some() { OutcomeKind::Solved } else { OutcomeKind::IterationBudget },
        nodes: nodes.len() as u64,
        path_length: goal_node.map(|g| cost[g as usize]),
        path,
    }))?;
    let events = rec.finish()?;
    Ok(EstRun { solved: goal_node.is_some(), iterations: iteration, nodes: nodes.len(), events })
}

fn main() -> anyhow::Result<()> {
    let out = std::env::args().nth(1).map(PathBuf::from).unwrap_or_else(|| PathBuf::from("target/examples"));
    std::fs::create_dir_all(&out)?;
    let map = Map::parse(include_str!("../maps/tutorial.toml"), "maps/tutorial.toml")?;
    let (mcap, rrd) = (out.join("est.mcap"), out.join("est.rrd"));
    let r = run(&map, 1, &mcap, &rrd)?;
    println!(
        "EST on {}: {} in {} iterations, {} nodes, {} events recorded to {} and {}",
        map.name,
        if r.solved { "solved" } else { "not solved" },
        r.iterations,
        r.nodes,
        r.events,
        mcap.display(),
        rrd.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn est_is_recorded_to_both_files_and_reads_back() {
        let dir = tempfile::tempdir().unwrap();
        let map = Map::parse(include_str!("../maps/tutorial.toml"), "maps/tutorial.toml").unwrap();
        let (mcap, rrd) = (dir.path().join("est.mcap"), dir.path().join("est.rrd"));
        let r = run(&map, 1, &mcap, &rrd).unwrap();
        assert!(r.solved, "{r:?}");
        let read = rrtrace::read::read_mcap(&mcap).unwrap();
        assert_eq!(read.header.planner, "est");
        assert_eq!(read.events.len() as u64, r.events);
        let nodes = read.events.iter().filter(|e| matches!(e, Event::NodeAdded(_))).count();
        assert_eq!(nodes, r.nodes);
        match read.events.last() {
            Some(Event::Finished(f)) => {
                assert_eq!(f.outcome, OutcomeKind::Solved);
                assert_eq!(f.path.first().map(|q| q.as_slice()), Some(&map.start[..]));
            }
            other => panic!("last event {other:?}"),
        }
        // The same run again gives the same bytes: the recording is deterministic.
        let again = dir.path().join("again.mcap");
        run(&map, 1, &again, &dir.path().join("again.rrd")).unwrap();
        assert_eq!(std::fs::read(&mcap).unwrap(), std::fs::read(&again).unwrap());
        assert!(std::fs::metadata(&rrd).unwrap().len() > 1000);
    }
}
