//! `rrtrace replan` on `maps/crossing.toml` (two moving obstacles): the robot replanning
//! reaches the goal without a collision where the first path, followed blindly, collides;
//! every kept or new path is free of the obstacles where they are at that cycle (checked here
//! with our own world per cycle); LPA*'s grid costs equal A*'s from scratch every cycle; the
//! recording reads back, validates, verifies and has its `.rrd` rows on the `time` timeline;
//! the reference's tables are this run's.

use crate::common::{arg, rrtrace, show};
use rrtrace::collision::{EdgeMode, MotionChecker, ObstacleWorld, PointRobot, RobotChecker};
use rrtrace::event::{Event, ReplanAction};
use rrtrace::map::Map;
use rrtrace::space::Point2Space;
use serde_json::Value;

const MAP: &str = "maps/crossing.toml";

fn replan(dir: &std::path::Path, name: &str, extra: &[&str]) -> (Value, std::path::PathBuf, std::path::PathBuf) {
    let (mcap, rrd) = (dir.join(format!("{name}.mcap")), dir.join(format!("{name}.rrd")));
    let mut args = vec!["replan", "--map", MAP, "--json"];
    let (m, r) = (arg(&mcap), arg(&rrd));
    args.extend(["--mcap", m.as_str(), "--rrd", r.as_str()]);
    args.extend_from_slice(extra);
    let out = rrtrace(&args);
    assert_eq!(out.status.code(), Some(0), "{name}: {}", show(&out));
    (serde_json::from_slice(&out.stdout).unwrap(), mcap, rrd)
}

#[test]
fn replanning_avoids_the_collisions_of_the_first_path() {
    let dir = tempfile::tempdir().unwrap();
    for (name, extra) in [
        ("rrt", &["--planner", "rrt"][..]),
        ("rrt_cold", &["--planner", "rrt", "--no-warm-start"][..]),
        ("rrt_connect", &["--planner", "rrt-connect", "--seed", "3"][..]),
        ("lpa", &["--planner", "astar"][..]),
    ] {
        let (out, mcap, rrd) = replan(dir.path(), name, extra);
        assert_eq!(out["reached"], true, "{name}");
        assert_eq!(out["collisions"], 0, "{name}: {out}");
        assert!(out["baseline_collisions"].as_u64().unwrap() >= 1, "{name}: the first path must collide: {out}");
        let cycles = out["cycles"].as_array().unwrap();
        assert!(cycles.iter().any(|c| c["stale"] == true), "{name}: some cycle found its path stale");
        if name == "lpa" {
            for c in cycles {
                let costs = c["grid_costs"].as_array().unwrap();
                let (lpa, astar) =
                    (costs[0].as_f64().unwrap_or(f64::INFINITY), costs[1].as_f64().unwrap_or(f64::INFINITY));
                assert!(
                    (lpa - astar).abs() <= 1e-5 * (1.0 + astar),
                    "{name} cycle {}: LPA* {lpa}, A* {astar}",
                    c["cycle"]
                );
            }
        }
        // The recording: complete, valid, reproducible; every path free where the obstacles were.
        let rec = rrtrace::read::read_mcap(&mcap).unwrap();
        let map = Map::parse(&rec.header.map_source, "embedded").unwrap();
        let space = Point2Space::new(map.bounds);
        let mut seen = 0;
        for e in &rec.events {
            if let Event::ReplanCycle(c) = e {
                seen += 1;
                let world = ObstacleWorld::new(&map.obstacles_at(c.time));
                let checker =
                    RobotChecker { space: &space, body: PointRobot { world: &world }, mode: EdgeMode::Certified };
                let r = [c.robot[0], c.robot[1]];
                assert!(checker.state_free(&r), "{name} cycle {}: the robot is in collision", c.cycle);
                if c.action != ReplanAction::Wait {
                    assert_eq!(c.path.first().map(|q| [q[0], q[1]]), Some(r), "{name}: paths start at the robot");
                    for w in c.path.windows(2) {
                        let (a, b) = ([w[0][0], w[0][1]], [w[1][0], w[1][1]]);
                        assert!(checker.motion_free(&a, &b), "{name} cycle {}: {a:?} -> {b:?} is blocked now", c.cycle);
                    }
                }
            }
        }
        assert_eq!(seen, cycles.len(), "{name}");
        assert!(matches!(rec.events.last(), Some(Event::ReplanFinished(_))), "{name}");
        let v = rrtrace(&["verify", mcap.to_str().unwrap()]);
        assert_eq!(v.status.code(), Some(0), "{name} verify: {}", show(&v));
        let rows = rrtrace::read::rrd_content(&rrd).unwrap();
        assert!(
            rows.iter().any(|r| r.starts_with("/world/replan/moving") && r.contains("time=")),
            "{name}: the .rrd draws the moving obstacles on the time timeline"
        );
        assert!(rows.iter().any(|r| r.starts_with("/world/replan/collisions_without_replanning")), "{name}");
    }
}

/// A coarse discrete check finds paths through the predicted obstacles: the certified re-check
/// goes over each one, and the robot follows none that collides.
#[test]
fn a_coarse_check_s_colliding_cycle_paths_are_not_followed() {
    let dir = tempfile::tempdir().unwrap();
    let extra = ["--planner", "rrt", "--edge-check", "discrete", "--edge-resolution", "3", "--seed", "0"];
    let (out, mcap, _) = replan(dir.path(), "coarse", &extra);
    let cycles = out["cycles"].as_array().unwrap();
    let rejected: u64 = cycles.iter().map(|c| c["rejected_paths"].as_u64().unwrap()).sum();
    assert!(rejected >= 5, "a resolution of 3 crosses the cart's predicted copies: {out}");
    let rec = rrtrace::read::read_mcap(&mcap).unwrap();
    let map = Map::parse(&rec.header.map_source, "embedded").unwrap();
    let space = Point2Space::new(map.bounds);
    let mut recorded = 0;
    for e in &rec.events {
        let Event::ReplanCycle(c) = e else { continue };
        recorded += u64::from(c.rejected_paths);
        if c.action == ReplanAction::Wait {
            continue;
        }
        let world = ObstacleWorld::new(&map.obstacles_at(c.time));
        let checker = RobotChecker { space: &space, body: PointRobot { world: &world }, mode: EdgeMode::Certified };
        for w in c.path.windows(2) {
            let (a, b) = ([w[0][0], w[0][1]], [w[1][0], w[1][1]]);
            assert!(checker.motion_free(&a, &b), "cycle {}: {a:?} -> {b:?} collides and was followed", c.cycle);
        }
    }
    assert_eq!(recorded, rejected, "the recording counts what the command reports");
    assert_eq!(rrtrace(&["verify", mcap.to_str().unwrap()]).status.code(), Some(0));
}

#[test]
fn the_same_inputs_give_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let (_, a, _) = replan(dir.path(), "a", &["--planner", "rrt", "--seed", "5"]);
    let (_, b, _) = replan(dir.path(), "b", &["--planner", "rrt", "--seed", "5"]);
    assert_eq!(std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
}

#[test]
fn bad_motions_name_the_keyframe() {
    let dir = tempfile::tempdir().unwrap();
    let base = "bounds = { min = [0.0, 0.0], max = [10.0, 10.0] }\nstart = [1.0, 1.0]\ngoal = [9.0, 9.0]\n\
                [[obstacles]]\nshape = \"circle\"\ncenter = [5.0, 5.0]\nradius = 1.0\n";
    for (motion, field, says) in [
        ("motion = [[1.0, 0.0, 0.0], [2.0, 1.0, 0.0]]", "obstacles[0].motion[0]", "first keyframe"),
        ("motion = [[0.0, 0.0, 0.0], [2.0, 1.0, 0.0], [2.0, 2.0, 0.0]]", "obstacles[0].motion[2]", "increase"),
        ("motion = [[0.0, 0.0, 0.0]]", "obstacles[0].motion", "2 to"),
        ("motion = [[0.0, 0.0, 0.0], [1.0, 1.0, 0.0]]\nrepeat = \"bounce\"", "obstacles[0].repeat", "unknown repeat"),
        ("repeat = \"loop\"", "obstacles[0].repeat", "only an obstacle with a `motion`"),
    ] {
        let path = dir.path().join("m.toml");
        std::fs::write(&path, format!("{base}{motion}\n")).unwrap();
        let out = rrtrace(&["replan", "--map", path.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{motion}: {err}");
        assert!(err.contains(field) && err.contains(says), "{motion}: {err}");
    }
    // Replanning is for point and disk robots.
    let out = rrtrace(&["replan", "--map", "maps/se2_doorway.toml"]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("point and disk"), "{}", show(&out));
}

/// The reference's replanning tables: every cycle of the LPA* run, and a summary of the planners.
#[test]
fn readme_replanning_tables_are_this_run() {
    let dir = tempfile::tempdir().unwrap();
    let (lpa, _, _) = replan(dir.path(), "lpa", &["--planner", "astar"]);
    let mut table = String::from(
        "| cycle | time (s) | stale | blocked by | action | LPA* expansions | A* from scratch | path length |\n\
         | ---: | ---: | :---: | ---: | :--- | ---: | ---: | ---: |\n",
    );
    let rec = rrtrace::read::read_mcap(dir.path().join("lpa.mcap")).unwrap();
    for e in &rec.events {
        if let Event::ReplanCycle(c) = e {
            let length: f64 = c.path.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).sum();
            table.push_str(&format!(
                "| {} | {:.1} | {} | {} | {} | {} | {} | {length:.2} |\n",
                c.cycle,
                c.time,
                if c.stale { "yes" } else { "" },
                c.blocked_by.map_or(String::new(), |o| o.to_string()),
                c.action.name(),
                c.work,
                c.scratch_work.unwrap_or(0),
            ));
        }
    }
    crate::cases::check_reference_section("replan-cycles", &table);
    let mut summary = String::from(
        "| planner | reached at (s) | cycles | stale | new paths | planner work | A* from scratch | collisions | without replanning |\n\
         | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for (label, extra) in [
        ("rrt, warm start", &["--planner", "rrt"][..]),
        ("rrt, from scratch", &["--planner", "rrt", "--no-warm-start"][..]),
        ("rrt-connect, warm start", &["--planner", "rrt-connect"][..]),
        ("LPA* (astar), 0.25 grid", &["--planner", "astar"][..]),
        ("rrt, warm start, --horizon 0", &["--planner", "rrt", "--horizon", "0"][..]),
        ("LPA*, --horizon 0", &["--planner", "astar", "--horizon", "0"][..]),
    ] {
        let (out, _, _) = replan(dir.path(), "s", extra);
        let cycles = out["cycles"].as_array().unwrap();
        let work: u64 = cycles.iter().map(|c| c["work"].as_u64().unwrap()).sum();
        let scratch: u64 = cycles.iter().map(|c| c["scratch_work"].as_u64().unwrap_or(0)).sum();
        summary.push_str(&format!(
            "| {label} | {:.1} | {} | {} | {} | {work} | {} | {} | {} |\n",
            out["arrival"].as_f64().unwrap_or(f64::NAN),
            cycles.len(),
            cycles.iter().filter(|c| c["stale"] == true).count(),
            cycles.iter().filter(|c| c["cycle"] != 0 && c["action"] != "keep").count(),
            if scratch > 0 { scratch.to_string() } else { "-".into() },
            out["collisions"],
            out["baseline_collisions"],
        ));
    }
    let _ = lpa;
    crate::cases::check_reference_section("replan-summary", &summary);
}
