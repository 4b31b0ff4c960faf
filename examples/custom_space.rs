//! A state space written outside rrtrace, planned in by rrtrace's own RRT and recorded.
//!
//! A gantry robot moves its two axes with independent motors at the same top speed, so the
//! time to go from `a` to `b` is `max(|dx|, |dy|)`: the Chebyshev (L-infinity) metric, not the
//! Euclidean one. This file defines the state type (`Gantry`), its space (`GantrySpace`: sample,
//! distance, interpolate, info) and its collision checker (the map's obstacles, through
//! rrtrace's exact point checker); `rrtrace::planner::plan_rrt` runs on it unchanged, and the
//! [`rrtrace::recorder::Recorder`] records it. The metric is not a weighted Euclidean norm, so
//! the space declares no axis metrics and nearest-neighbour search falls back to the linear
//! scan (exact for any metric).
//!
//! Run: `cargo run --release --example custom_space -- [OUT_DIR]` (default `target/examples`).

use rrtrace::collision::{Collision, MotionChecker, ObstacleWorld, PointRobot};
use rrtrace::map::{Bounds, Map};
use rrtrace::planner::{plan_rrt, PlanResult, Problem, RrtParams};
use rrtrace::recorder::{Recorder, RecorderRrd};
use rrtrace::recording::RunHeader;
use rrtrace::rng::{ChaChaSource, PlannerRng};
use rrtrace::sink::EventSink;
use rrtrace::space::{AxisMetric, SpaceInfo, State, StateSpace};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The gantry's configuration: its two axis positions. Recorded as `[x, y]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Gantry([f64; 2]);

impl State for Gantry {
    fn coords(&self) -> &[f64] {
        &self.0
    }
    fn from_coords(c: &[f64]) -> Option<Self> {
        Some(Gantry(c.try_into().ok()?))
    }
}

/// The gantry's workspace (the map's bounds), with the Chebyshev metric.
#[derive(Debug, Clone)]
pub struct GantrySpace {
    bounds: Bounds,
}

impl StateSpace for GantrySpace {
    type State = Gantry;

    fn name(&self) -> &'static str {
        "gantry2"
    }
    fn dimension(&self) -> usize {
        2
    }
    fn sample_uniform<R: PlannerRng + ?Sized>(&self, rng: &mut R) -> Gantry {
        let b = self.bounds;
        Gantry([rng.uniform(b.min[0], b.max[0]), rng.uniform(b.min[1], b.max[1])])
    }
    /// Time at unit axis speed: the slower axis decides.
    fn distance(&self, a: &Gantry, b: &Gantry) -> f64 {
        (a.0[0] - b.0[0]).abs().max((a.0[1] - b.0[1]).abs())
    }
    fn interpolate(&self, a: &Gantry, b: &Gantry, t: f64) -> Gantry {
        Gantry([a.0[0] + t * (b.0[0] - a.0[0]), a.0[1] + t * (b.0[1] - a.0[1])])
    }
    /// Not a weighted Euclidean norm: the k-d tree cannot prune it, the linear scan is used.
    fn axis_metrics(&self) -> Option<Vec<AxisMetric>> {
        None
    }
    fn info(&self) -> SpaceInfo {
        SpaceInfo {
            name: self.name().into(),
            dimension: 2,
            coordinates: vec!["x".into(), "y".into()],
            wraps: vec![false, false],
        }
    }
    fn workspace_point(&self, s: &Gantry) -> [f64; 2] {
        s.0
    }
}

/// The gantry's tool is a point: rrtrace's exact segment checker does the work.
pub struct GantryChecker<'w>(PointRobot<'w>);

impl MotionChecker<Gantry> for GantryChecker<'_> {
    fn state_free(&self, q: &Gantry) -> bool {
        self.0.state_free(&q.0)
    }
    fn motion_free(&self, a: &Gantry, b: &Gantry) -> bool {
        self.0.motion_free(&a.0, &b.0)
    }
    fn first_collision(&self, a: &Gantry, b: &Gantry) -> Option<Collision> {
        self.0.first_collision(&a.0, &b.0)
    }
}

/// Plans with rrtrace's RRT in the gantry space on `map`, into `sink`.
fn plan_gantry<S: EventSink<Gantry>>(map: &Map, seed: u64, sink: &mut S) -> anyhow::Result<PlanResult<Gantry>> {
    let world = ObstacleWorld::new(&map.obstacles);
    let checker = GantryChecker(PointRobot { world: &world });
    let space = GantrySpace { bounds: map.bounds };
    let problem = Problem {
        space: &space,
        checker: &checker,
        start: Gantry::from_coords(&map.start).ok_or_else(|| anyhow::anyhow!("start is not 2D"))?,
        goal: Gantry::from_coords(&map.goal).ok_or_else(|| anyhow::anyhow!("goal is not 2D"))?,
        goal_tolerance: map.goal_tolerance,
    };
    Ok(plan_rrt(&problem, &RrtParams::default(), &mut ChaChaSource::new(seed), sink)?)
}

/// Plans and records to `mcap` and `rrd`.
fn run(map: &Map, seed: u64, mcap: &Path, rrd: &Path) -> anyhow::Result<(PlanResult<Gantry>, u64)> {
    let space = GantrySpace { bounds: map.bounds };
    let mut header = RunHeader::new("rrt", map, space.info(), seed);
    header.rng = "chacha".into();
    header.params = serde_json::to_value(RrtParams::default())?;
    let mut rec = Recorder::builder(header, map).mcap(mcap).rrd(rrd).create()?;
    let result = plan_gantry(map, seed, &mut rec)?;
    let events = rec.finish()?;
    Ok((result, events))
}

fn main() -> anyhow::Result<()> {
    let out = std::env::args().nth(1).map(PathBuf::from).unwrap_or_else(|| PathBuf::from("target/examples"));
    std::fs::create_dir_all(&out)?;
    let map = Map::parse(include_str!("../maps/tutorial.toml"), "maps/tutorial.toml")?;
    let (mcap, rrd) = (out.join("gantry.mcap"), out.join("gantry.rrd"));
    let (result, events) = run(&map, 0, &mcap, &rrd)?;
    let space = GantrySpace { bounds: map.bounds };
    println!(
        "RRT in the gantry space on {}: {} in {} iterations, path time {:.3} (Chebyshev), {events} events recorded to {} and {}",
        map.name,
        if result.path().is_some() { "solved" } else { "not solved" },
        result.iterations,
        result.path().map(|p| space.path_length(p)).unwrap_or(f64::NAN),
        mcap.display(),
        rrd.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use rrtrace::event::Event;
    use rrtrace::sink::RecordedSink;

    #[test]
    fn rrt_plans_in_the_custom_space_and_the_file_holds_exactly_its_events() {
        let dir = tempfile::tempdir().unwrap();
        let map = Map::parse(include_str!("../maps/tutorial.toml"), "maps/tutorial.toml").unwrap();
        let (mcap, rrd) = (dir.path().join("g.mcap"), dir.path().join("g.rrd"));
        let (result, events) = run(&map, 0, &mcap, &rrd).unwrap();
        let path = result.path().unwrap();
        let space = GantrySpace { bounds: map.bounds };
        // Every step is at most `step` long in the gantry's own metric (RRT steered by it).
        for w in path.windows(2) {
            assert!(space.distance(&w[0], &w[1]) <= 0.5 + 1e-12 || w[1].0[..] == map.goal[..]);
        }
        // The file holds what the planner emitted, event for event.
        let mut memory = RecordedSink::default();
        plan_gantry(&map, 0, &mut memory).unwrap();
        let read = rrtrace::read::read_mcap(&mcap).unwrap();
        assert_eq!(read.events.len() as u64, events);
        assert_eq!(read.events, memory.0);
        assert_eq!(read.header.space, "gantry2");
        let Some(Event::Finished(f)) = read.events.iter().rev().find(|e| matches!(e, Event::Finished(_))) else {
            panic!("no finished event")
        };
        assert_eq!(f.path.len(), path.len());
    }
}
