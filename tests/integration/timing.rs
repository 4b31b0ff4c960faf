//! Smoothing with time parameterisation (`--v-max`, `--a-max`): limits respected everywhere
//! (checked by finite differences of densely sampled positions, independently of the
//! evaluator), collision-free, and faster than stopping at every waypoint.

use crate::common::{plan_into, rrtrace, show};
use rrtrace::collision::{DiskRobot, EdgeMode, MotionChecker, ObstacleWorld, PointRobot, RobotChecker};
use rrtrace::event::{Event, TimedTrajectory};
use rrtrace::map::{Map, RobotSpec};
use rrtrace::space::Point2Space;

fn timed(mcap: &std::path::Path) -> (Map, TimedTrajectory<Vec<f64>>) {
    let rec = rrtrace::read::read_mcap(mcap).unwrap();
    let map = Map::parse(&rec.header.map_source, "embedded").unwrap();
    let t = rec
        .events
        .into_iter()
        .find_map(|e| match e {
            Event::TimedTrajectory(t) => Some(*t),
            _ => None,
        })
        .expect("a timed_trajectory event");
    (map, t)
}

#[test]
fn limits_hold_everywhere_and_the_trajectory_is_collision_free() {
    let tmp = tempfile::tempdir().unwrap();
    let cases: &[(&str, &str, &[&str])] = &[
        ("tutorial", "maps/tutorial.toml", &["--v-max", "1,0.5", "--a-max", "0.8,0.4"]),
        ("cluttered", "maps/cluttered.toml", &["--v-max", "2", "--a-max", "1", "--max-iter", "20000"]),
        ("thin_wall_disk", "maps/thin_wall.toml", &["--v-max", "1", "--a-max", "3", "--planner", "rrt-connect"]),
        (
            "corridor_astar",
            "maps/corridor.toml",
            &["--v-max", "1", "--a-max", "2", "--planner", "astar", "--shortcut", "0"],
        ),
    ];
    for (name, map, extra) in cases {
        let mut args = vec!["--seed", "2", "--trajectory-dt", "0.001"];
        args.extend_from_slice(extra);
        let (out, mcap, rrd) = plan_into(tmp.path(), name, map, &args);
        assert_eq!(out.status.code(), Some(0), "{name}: {}", show(&out));
        assert!(rrd.exists());
        let v = rrtrace(&["verify", mcap.to_str().unwrap()]);
        assert_eq!(v.status.code(), Some(0), "{name}: {}", show(&v));
        let (map, t) = timed(&mcap);
        let p = &t.positions;
        let dt = t.dt;
        let n = p.len();
        assert!(n > 100, "{name}: {n} samples");
        // Starts at the path's start and ends at its end, at rest.
        assert_eq!(p[0], t.waypoints[0], "{name}");
        let end = &t.waypoints[t.waypoints.len() - 1];
        assert!((p[n - 1][0] - end[0]).abs() < 1e-9 && (p[n - 1][1] - end[1]).abs() < 1e-9, "{name}");
        assert!(t.velocities[0].iter().chain(&t.velocities[n - 1]).all(|v| v.abs() < 1e-12), "{name}");
        // Velocity: each first difference is the mean velocity over its interval, so it is
        // within the limits if the velocity is; acceleration likewise from second differences
        // (equally spaced samples: the last interval may be shorter and is left out).
        let tol = 1e-6;
        for k in 0..n - 1 {
            let h = t.times[k + 1] - t.times[k];
            if h <= 0.0 {
                continue;
            }
            for (i, limit) in t.v_max.iter().enumerate() {
                let v = (p[k + 1][i] - p[k][i]) / h;
                assert!(v.abs() <= limit * (1.0 + tol) + tol, "{name}: |v_{i}| = {v} at t = {}", t.times[k]);
            }
        }
        for k in 1..n - 2 {
            for (i, limit) in t.a_max.iter().enumerate() {
                let a = (p[k + 1][i] - 2.0 * p[k][i] + p[k - 1][i]) / (dt * dt);
                assert!(a.abs() <= limit * (1.0 + 1e-3) + 1e-3, "{name}: |a_{i}| = {a} at t = {}", t.times[k]);
            }
        }
        // Collision-free: the chords of the dense samples, with the certified checker.
        let world = ObstacleWorld::new(&map.obstacles);
        let space = Point2Space::new(map.bounds);
        let free: Box<dyn Fn([f64; 2], [f64; 2]) -> bool> = match map.robot {
            RobotSpec::Disk { radius } => Box::new(move |a, b| {
                RobotChecker { space: &space, body: DiskRobot { world: &world, radius }, mode: EdgeMode::Certified }
                    .motion_free(&a, &b)
            }),
            _ => Box::new(move |a, b| {
                RobotChecker { space: &space, body: PointRobot { world: &world }, mode: EdgeMode::Certified }
                    .motion_free(&a, &b)
            }),
        };
        for w in p.windows(2) {
            assert!(free([w[0][0], w[0][1]], [w[1][0], w[1][1]]), "{name}: {:?} -> {:?} collides", w[0], w[1]);
        }
        // Blends make it faster than stopping at every waypoint.
        assert!(t.duration < t.stop_and_go_duration, "{name}: {} against {}", t.duration, t.stop_and_go_duration);
    }
}

#[test]
fn time_parameterisation_is_refused_for_other_robots_and_bad_limits() {
    let out = rrtrace(&["plan", "--map", "maps/se2_doorway.toml", "--v-max", "1", "--a-max", "1"]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("point and disk robots"), "{}", show(&out));
    for args in [["--v-max", "1", "--a-max", "0"], ["--v-max", "1,2,3", "--a-max", "1"]] {
        let mut all = vec!["plan", "--map", "maps/tutorial.toml"];
        all.extend_from_slice(&args);
        let out = rrtrace(&all);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", show(&out));
    }
    let out = rrtrace(&["plan", "--map", "maps/tutorial.toml", "--v-max", "1"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("--v-max: needs --a-max"), "{}", show(&out));
}
