//! Embedding the recorder with `rrtrace-core` alone (no rerun, resvg or clap in the build):
//! the tutorial's RRT, written here with its own collision check (the tutorial's
//! `seg_hits_circle`, for maps of circles), records every step to MCAP through
//! [`rrtrace_core::recorder::Recorder`], then reads the file back with the core's reader.
//! The file opens in every rrtrace command (`rrtrace inspect`, `render`, `convert --rrd`).
//!
//! Run: `cargo run --release -p rrtrace-core --example embed -- [OUT.mcap]`.

use rrtrace_core::event::{EdgeRejected, Event, Finished, Nearest, NodeAdded, OutcomeKind, RunStarted, Sample, Steer};
use rrtrace_core::map::{segment_hits_circle, Map, Obstacle};
use rrtrace_core::read::read_mcap;
use rrtrace_core::recorder::Recorder;
use rrtrace_core::recording::RunHeader;
use rrtrace_core::rng::{ChaChaSource, PlannerRng};
use rrtrace_core::space::{Point2Space, StateSpace};
use std::path::Path;

type E = Event<[f64; 2]>;

/// The tutorial's `free(p, q)`: the segment misses every circle (other shapes are not this
/// example's business). The index of the first circle hit, if any.
fn first_hit(map: &Map, p: [f64; 2], q: [f64; 2]) -> Option<u32> {
    map.obstacles
        .iter()
        .position(|o| match o {
            Obstacle::Circle { center, radius } => segment_hits_circle(p, q, *center, *radius),
            _ => false,
        })
        .map(|i| i as u32)
}

/// The tutorial's RRT on `map` from `seed`, recorded to `out`; the iterations it took, if solved.
fn rrt(map: &Map, seed: u64, out: &Path) -> Result<Option<u64>, Box<dyn std::error::Error>> {
    let (step, goal_bias, max_iter) = (0.5, 0.05, 5000u64);
    let space = Point2Space::new(map.bounds);
    let mut header = RunHeader::new("embedded_rrt", map, space.info(), seed);
    header.rng = "chacha".into();
    header.params = serde_json::json!({ "step": step, "goal_bias": goal_bias, "max_iter": max_iter });
    let mut rec = Recorder::builder(header.clone(), map).mcap(out).create()?;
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
    rec.try_record(&E::NodeAdded(NodeAdded { iteration: 0, node: 0, parent: None, state: start, cost: 0.0, tree: 0 }))?;
    let (mut nodes, mut parent, mut cost) = (vec![start], vec![None::<usize>], vec![0.0]);
    let mut rng = ChaChaSource::new(seed);
    let b = map.bounds;
    for it in 1..=max_iter {
        let biased = rng.random() < goal_bias;
        let s = if biased { goal } else { [rng.uniform(b.min[0], b.max[0]), rng.uniform(b.min[1], b.max[1])] };
        rec.try_record(&E::Sample(Sample { iteration: it, state: s, goal_biased: biased, tree: 0 }))?;
        let (i, d) = (0..nodes.len())
            .map(|k| (k, space.distance(&nodes[k], &s)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, 0.0));
        rec.try_record(&E::Nearest(Nearest { iteration: it, node: i as u32, distance: d, tree: 0 }))?;
        if d == 0.0 {
            continue;
        }
        let t = (step / d).min(1.0);
        let new = [nodes[i][0] + t * (s[0] - nodes[i][0]), nodes[i][1] + t * (s[1] - nodes[i][1])];
        rec.try_record(&E::Steer(Steer { iteration: it, from: i as u32, state: new, truncated: t < 1.0, tree: 0 }))?;
        if let Some(obstacle) = first_hit(map, nodes[i], new) {
            let rejected = EdgeRejected {
                iteration: it,
                from: i as u32,
                to: new,
                obstacle: Some(obstacle),
                contact: None,
                tree: 0,
            };
            rec.try_record(&E::EdgeRejected(rejected))?;
            continue;
        }
        let c = cost[i] + space.distance(&nodes[i], &new);
        let id = nodes.len();
        nodes.push(new);
        parent.push(Some(i));
        cost.push(c);
        rec.try_record(&E::NodeAdded(NodeAdded {
            iteration: it,
            node: id as u32,
            parent: Some(i as u32),
            state: new,
            cost: c,
            tree: 0,
        }))?;
        if space.distance(&new, &goal) <= map.goal_tolerance && first_hit(map, new, goal).is_none() {
            let g = nodes.len();
            let gc = c + space.distance(&new, &goal);
            nodes.push(goal);
            parent.push(Some(id));
            rec.try_record(&E::NodeAdded(NodeAdded {
                iteration: it,
                node: g as u32,
                parent: Some(id as u32),
                state: goal,
                cost: gc,
                tree: 0,
            }))?;
            let mut path = vec![goal];
            let mut k = parent[g];
            while let Some(p) = k {
                path.push(nodes[p]);
                k = parent[p];
            }
            path.reverse();
            let finished = Finished {
                iteration: it,
                outcome: OutcomeKind::Solved,
                nodes: nodes.len() as u64,
                path,
                path_length: Some(gc),
            };
            rec.try_record(&E::Finished(finished))?;
            rec.finish()?;
            return Ok(Some(it));
        }
    }
    let finished = Finished {
        iteration: max_iter,
        outcome: OutcomeKind::IterationBudget,
        nodes: nodes.len() as u64,
        path: Vec::new(),
        path_length: None,
    };
    rec.try_record(&E::Finished(finished))?;
    rec.finish()?;
    Ok(None)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args().nth(1).unwrap_or_else(|| "embedded_rrt.mcap".into());
    let map = Map::parse(include_str!("../../../maps/tutorial.toml"), "tutorial.toml")?;
    let solved = rrt(&map, 0, Path::new(&out))?;
    let back = read_mcap(&out)?;
    println!("{out}: {} events, solved at iteration {solved:?}", back.events.len());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_planner_records_a_file_the_core_reads_back() {
        let map = Map::parse(include_str!("../../../maps/tutorial.toml"), "tutorial.toml").unwrap();
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("run.mcap");
        let solved = rrt(&map, 0, &out).unwrap().expect("the tutorial map is solved within 5000 iterations");
        let back = read_mcap(&out).unwrap();
        assert_eq!(back.header.planner, "embedded_rrt");
        let samples = back.events.iter().filter(|e| matches!(e, Event::Sample(_))).count() as u64;
        assert_eq!(samples, solved);
        assert!(matches!(back.events.last(), Some(Event::Finished(f)) if f.outcome == OutcomeKind::Solved));
    }
}
