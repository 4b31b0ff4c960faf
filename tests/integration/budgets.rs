//! Every planner honours `--time-limit` the same way: with budgets that would take minutes
//! (10^9 iterations, 5*10^6 PRM milestones, grid A* on a fine grid whose goal is walled off),
//! a 0.3 s limit stops the run within a second of it, the recording is complete, and its
//! outcome says the time budget ran out (exit 3, no solution within the budget).

use crate::common::{rrtrace, show};
use rrtrace::event::{Event, OutcomeKind};
use rrtrace::read::read_mcap;
use std::time::{Duration, Instant};

/// A car whose goal bay is boxed in by four walls: kinodynamic RRT can never reach it.
const WALLED_CAR: &str = r#"
name = "walled_car"
bounds = { min = [0.0, 0.0], max = [30.0, 20.0] }
start = [4.0, 3.0, 0.0, 0.0]
goal = [15.0, 10.0, 0.0, 0.0]
goal_tolerance = 0.6

[robot]
kind = "car"
length = 4.0
width = 1.8
wheelbase = 2.6
max_steer = 0.6
v_min = -1.0
v_max = 2.0
max_accel = 1.5
dt = 0.05

[[obstacles]]
shape = "rect"
min = [10.0, 6.0]
max = [20.0, 6.5]

[[obstacles]]
shape = "rect"
min = [10.0, 13.5]
max = [20.0, 14.0]

[[obstacles]]
shape = "rect"
min = [10.0, 6.5]
max = [10.5, 13.5]

[[obstacles]]
shape = "rect"
min = [19.5, 6.5]
max = [20.0, 13.5]
"#;

/// The limit every test gives, and how far past it a run may end (process start, the
/// planner's last iteration, shortcutting nothing, and completing the MCAP file).
const LIMIT: f64 = 0.3;
const SLACK: Duration = Duration::from_secs(1);

fn stops_at_the_time_limit(planner: &str, map: &str, extra: &[&str]) -> rrtrace::event::Finished<Vec<f64>> {
    let dir = tempfile::tempdir().unwrap();
    let map = if map == "walled_car" {
        let path = dir.path().join("walled_car.toml");
        std::fs::write(&path, WALLED_CAR).unwrap();
        path.display().to_string()
    } else {
        map.to_string()
    };
    let mcap = dir.path().join("run.mcap");
    let mcap_arg = mcap.display().to_string();
    let limit = LIMIT.to_string();
    let mut args = vec!["plan", "--map", &map, "--planner", planner, "--time-limit", &limit];
    args.extend_from_slice(&["--max-iter", "1000000000", "--mcap", &mcap_arg]);
    args.extend_from_slice(extra);
    let started = Instant::now();
    let out = rrtrace(&args);
    let took = started.elapsed();
    assert_eq!(out.status.code(), Some(3), "{planner}: {}", show(&out));
    assert!(
        took < Duration::from_secs_f64(LIMIT) + SLACK,
        "{planner} ran {took:?} with a {LIMIT} s limit\n{}",
        show(&out)
    );
    let recording = read_mcap(&mcap).unwrap();
    let Some(Event::Finished(f)) = recording.events.last() else {
        panic!("{planner}: the recording does not end with `finished`");
    };
    assert_eq!(f.outcome, OutcomeKind::TimeBudget, "{planner}: {}", show(&out));
    assert_eq!(recording.header.params["time_limit"].as_f64(), Some(LIMIT), "{planner}: the header's time_limit");
    f.clone()
}

#[test]
fn rrt_stops_at_the_time_limit() {
    stops_at_the_time_limit("rrt", "maps/walled_goal.toml", &[]);
}

#[test]
fn rrt_connect_stops_at_the_time_limit() {
    stops_at_the_time_limit("rrt-connect", "maps/walled_goal.toml", &[]);
}

#[test]
fn rrt_star_stops_at_the_time_limit() {
    stops_at_the_time_limit("rrt-star", "maps/walled_goal.toml", &[]);
}

#[test]
fn informed_rrt_star_stops_at_the_time_limit() {
    stops_at_the_time_limit("informed-rrt-star", "maps/walled_goal.toml", &[]);
}

#[test]
fn lazy_rrt_stops_at_the_time_limit() {
    stops_at_the_time_limit("lazy-rrt", "maps/walled_goal.toml", &[]);
}

#[test]
fn prm_stops_at_the_time_limit() {
    stops_at_the_time_limit("prm", "maps/walled_goal.toml", &["--prm-nodes", "5000000"]);
}

#[test]
fn lazy_prm_stops_at_the_time_limit() {
    stops_at_the_time_limit("lazy-prm", "maps/walled_goal.toml", &["--prm-nodes", "5000000"]);
}

#[test]
fn grid_astar_stops_at_the_time_limit_while_searching() {
    // 1000 x 1000 cells, rasterised in a fraction of the limit; searching every reachable
    // cell takes seconds.
    let f = stops_at_the_time_limit("astar", "maps/walled_goal.toml", &["--resolution", "0.01"]);
    assert!(f.iteration > 0, "the search had begun");
}

#[test]
fn grid_astar_stops_at_the_time_limit_while_rasterising() {
    // 4000 x 4000 cells: rasterising alone takes about a second.
    let f = stops_at_the_time_limit("astar", "maps/walled_goal.toml", &["--resolution", "0.0025"]);
    assert_eq!(f.iteration, 0, "stopped before the first expansion");
}

#[test]
fn kino_rrt_stops_at_the_time_limit() {
    stops_at_the_time_limit("kino-rrt", "walled_car", &[]);
}
