//! Robots beyond a point: the disk, the SE(2) polygon and the seven-joint arm through the same
//! pipeline, the certified edge check, and the tunnelling demonstration.

use crate::common::{plan_into, root, rrtrace, show};
use crate::invariants::check_recording;
use rrtrace::analyze::edges::find_tunnels;
use rrtrace::event::OutcomeKind;
use rrtrace::map::Map;
use rrtrace::read::read_mcap;
use rrtrace::run::{execute_in, RunSpec};
use rrtrace::scenario::{EdgeCheck, Scenario};
use rrtrace::sink::RecordedSink;

fn map(name: &str) -> Map {
    Map::load(root().join(format!("maps/{name}.toml"))).unwrap()
}

/// (label, edge check, resolution) rows of the tunnelling table.
const CHECKS: &[(&str, EdgeCheck, Option<f64>)] = &[
    ("discrete, resolution 1.0", EdgeCheck::Discrete, Some(1.0)),
    ("discrete, resolution 0.5", EdgeCheck::Discrete, Some(0.5)),
    ("discrete, resolution 0.25", EdgeCheck::Discrete, Some(0.25)),
    ("discrete, resolution 0.1", EdgeCheck::Discrete, Some(0.1)),
    ("derived", EdgeCheck::Derived, None),
    ("certified", EdgeCheck::Certified, None),
];

/// Runs `spec` on `m` and re-checks every accepted edge with the certified checker.
fn run_and_recheck(m: &Map, spec: &RunSpec) -> (rrtrace::run::RunOutput, rrtrace::analyze::edges::EdgeReport) {
    let scenario = spec.scenario(m).unwrap();
    let mut sink = RecordedSink::default();
    let out = execute_in(&scenario, spec, &mut sink).unwrap();
    let report = find_tunnels(&scenario, sink.0);
    (out, report)
}

/// Whether some segment of `path` collides, by the certified checker of `m`.
fn path_collides(m: &Map, path: &[Vec<f64>]) -> bool {
    let certified = Scenario::certified(m).unwrap();
    rrtrace::with_problem!(&certified, |_s, checker| path.windows(2).any(|w| {
        let (a, b) = (rrtrace::space::State::from_coords(&w[0]), rrtrace::space::State::from_coords(&w[1]));
        !rrtrace::collision::MotionChecker::motion_free(&checker, &a.unwrap(), &b.unwrap())
    }))
}

/// The tutorial's thin-wall regression test: RRT with a step of 2 on `maps/thin_wall.toml`
/// (a disc of radius 0.1, a zero-thickness wall), 100 seeds per edge check; every accepted
/// edge re-checked with the certified checker. Coarse discrete checks tunnel; the derived
/// resolution and the certified check never do. The table is the reference's (re-bless with
/// `RRTRACE_BLESS=1`).
#[test]
fn thin_wall_tunnelling_over_100_seeds() {
    let m = map("thin_wall");
    let mut table = String::from(
        "| edge check | runs with a tunnel | tunnelling edges | accepted edges | solved paths through the wall |\n|---|---|---|---|---|\n",
    );
    let mut results = Vec::new();
    for &(label, check, resolution) in CHECKS {
        let (mut runs_with, mut tunnels, mut edges, mut bad_paths) = (0, 0, 0, 0);
        for seed in 0..100 {
            let mut spec = RunSpec::defaults(&m);
            spec.seed = seed;
            spec.set("step", "2").unwrap();
            spec.shortcut = 0;
            spec.edge_check = check;
            spec.edge_resolution = resolution;
            let (out, report) = run_and_recheck(&m, &spec);
            edges += report.edges_checked;
            tunnels += report.tunnels.len();
            runs_with += usize::from(!report.tunnels.is_empty());
            // A solved path with a tunnelling edge goes through the wall.
            if let Some(path) = out.result.path() {
                bad_paths += usize::from(path_collides(&m, path));
            }
        }
        table.push_str(&format!("| {label} | {runs_with} / 100 | {tunnels} | {edges} | {bad_paths} |\n"));
        results.push((label, runs_with, tunnels, bad_paths));
    }
    eprintln!("{table}");
    assert!(results[0].1 >= 50, "a coarse discrete check tunnels in most runs: {results:?}");
    for r in &results[4..] {
        assert_eq!((r.1, r.2, r.3), (0, 0, 0), "{}: no accepted edge passes through the wall", r.0);
    }
    crate::cases::check_reference_section("tunnelling-table", &table);
}

/// The derived check is sound where the old rule (the smallest obstacle feature as the step)
/// was not: a disc through a 0.28 slot in a 2-thick wall (`maps/slot.toml`) and a box turning
/// past zero-width fences (`maps/fences.toml`), plain RRT with shortcutting, 100 seeds per
/// check; every accepted edge (tree and shortcut) re-checked with the certified checker, and
/// every solved run's final path (shortcut included). A coarse discrete check tunnels and
/// calls colliding paths solved; derived and certified never do. The table is the
/// reference's (re-bless with `RRTRACE_BLESS=1`).
#[test]
fn derived_check_is_sound_on_a_slot_and_fences_over_100_seeds() {
    let mut table = String::from(
        "| map | edge check | runs solved | runs with a tunnel | tunnelling edges | accepted edges | solved runs whose final path collides |\n|---|---|---|---|---|---|---|\n",
    );
    let mut sound = Vec::new();
    for (name, coarse) in [("slot", 1.5), ("fences", 1.0)] {
        let m = map(name);
        let coarse_label = format!("discrete, resolution {coarse}");
        let checks = [
            (coarse_label.as_str(), EdgeCheck::Discrete, Some(coarse)),
            ("derived", EdgeCheck::Derived, None),
            ("certified", EdgeCheck::Certified, None),
        ];
        for (label, check, resolution) in checks {
            let (mut solved, mut runs_with, mut tunnels, mut edges, mut bad) = (0, 0, 0, 0, 0);
            let mut step = None;
            for seed in 0..100 {
                let mut spec = RunSpec::defaults(&m);
                spec.seed = seed;
                spec.edge_check = check;
                spec.edge_resolution = resolution;
                step = spec.scenario(&m).unwrap().derived_edge_step();
                let (out, report) = run_and_recheck(&m, &spec);
                edges += report.edges_checked;
                tunnels += report.tunnels.len();
                runs_with += usize::from(!report.tunnels.is_empty());
                let Some(raw) = out.result.path() else { continue };
                solved += 1;
                bad += usize::from(path_collides(&m, out.shortcut_path.as_deref().unwrap_or(raw)));
            }
            let label = step.map_or(label.to_string(), |s| format!("{label} (step {s:.3})"));
            table.push_str(&format!(
                "| {name} | {label} | {solved} / 100 | {runs_with} / 100 | {tunnels} | {edges} | {bad} / {solved} |\n"
            ));
            sound.push((name, label, check, solved, runs_with, bad));
        }
    }
    eprintln!("{table}");
    for (name, label, check, solved, runs_with, bad) in &sound {
        if *check == EdgeCheck::Discrete {
            assert!(*runs_with > 0, "{name}: a coarse discrete check tunnels: {sound:?}");
        } else {
            assert_eq!((*runs_with, *bad), (0, 0), "{name}, {label}: no accepted edge passes through an obstacle");
            assert!(*solved >= 30, "{name}, {label}: solves a fair share of seeds: {sound:?}");
        }
    }
    crate::cases::check_reference_section("derived-table", &table);
}

/// An SE(2) bar 1.6 long must turn to pass a doorway 1.0 tall: RRT-Connect and RRT* solve it,
/// every waypoint and edge is certified free, and the path turns the bar (some waypoint lies
/// within 0.5 rad of horizontal) although it starts and ends upright.
#[test]
fn se2_bar_turns_to_pass_the_doorway() {
    let dir = tempfile::tempdir().unwrap();
    for (planner, extra) in [("rrt-connect", vec![]), ("rrt-star", vec!["--max-iter", "1500"])] {
        let mut args = vec!["--planner", planner, "--seed", "0"];
        args.extend(extra);
        let (out, mcap, _) = plan_into(dir.path(), planner, "maps/se2_doorway.toml", &args);
        assert_eq!(out.status.code(), Some(0), "{planner}: {}", show(&out));
        let rec = read_mcap(&mcap).unwrap();
        assert_eq!(rec.header.space, "se2");
        let info = rec.header.space_info.as_ref().unwrap();
        assert_eq!((info.dimension, info.wraps.clone()), (3, vec![false, false, true]));
        assert_eq!(check_recording(&rec), OutcomeKind::Solved, "{planner}");
        let m = map("se2_doorway");
        let report = find_tunnels(&Scenario::certified(&m).unwrap(), rec.events.clone());
        assert!(report.tunnels.is_empty() && report.edges_checked > 10);
        let path = match rec.events.iter().rev().find_map(|e| match e {
            rrtrace::event::Event::Finished(f) => Some(f.path.clone()),
            _ => None,
        }) {
            Some(p) => p,
            None => panic!("{planner}: no finished event"),
        };
        let turned = path.iter().any(|q| q[2].abs() < 0.5 || (q[2].abs() - std::f64::consts::PI).abs() < 0.5);
        assert!(turned, "{planner}: the bar never lies down: {path:?}");
        let at_door: Vec<&Vec<f64>> = path.iter().filter(|q| (q[0] - 5.0).abs() < 0.3).collect();
        assert!(at_door.iter().all(|q| (q[2].abs() - std::f64::consts::FRAC_PI_2).abs() > 0.3), "{at_door:?}");
    }
}

/// The seven-joint arm among segment walls: RRT and RRT-Connect solve it; grid A* refuses
/// with the number of cells a grid would need.
#[test]
fn seven_joint_arm_is_solved_and_grid_astar_refuses() {
    let dir = tempfile::tempdir().unwrap();
    for (planner, seed) in [("rrt", "1"), ("rrt-connect", "0")] {
        let (out, mcap, _) = plan_into(dir.path(), planner, "maps/arm7.toml", &["--planner", planner, "--seed", seed]);
        assert_eq!(out.status.code(), Some(0), "{planner}: {}", show(&out));
        let rec = read_mcap(&mcap).unwrap();
        assert_eq!(rec.header.space_info.as_ref().unwrap().dimension, 7);
        assert_eq!(check_recording(&rec), OutcomeKind::Solved, "{planner}");
    }
    let out = rrtrace(&["plan", "--map", "maps/arm7.toml", "--planner", "astar", "--mcap", "/nonexistent/never.mcap"]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cells") && err.contains("e12") && err.contains("1e14"), "{err}");
}

/// Every command works on every robot's recording.
#[test]
fn every_command_runs_on_every_robot() {
    let dir = tempfile::tempdir().unwrap();
    let d = |f: &str| dir.path().join(f).display().to_string();
    for (name, map, planner) in [
        ("disk", "maps/thin_wall.toml", "rrt-star"),
        ("se2", "maps/se2_doorway.toml", "prm"),
        ("arm", "maps/arm7.toml", "rrt-connect"),
    ] {
        let (out, mcap, _) =
            plan_into(dir.path(), name, map, &["--planner", planner, "--max-iter", "600", "--prm-nodes", "300"]);
        assert!(matches!(out.status.code(), Some(0 | 3)), "{name}: {}", show(&out));
        let m = mcap.display().to_string();
        let (other, _, _) = plan_into(
            dir.path(),
            &format!("{name}_2"),
            map,
            &["--planner", planner, "--seed", "1", "--max-iter", "600", "--prm-nodes", "300"],
        );
        assert!(matches!(other.status.code(), Some(0 | 3)));
        let png = d(&format!("{name}.png"));
        let gif = d(&format!("{name}.gif"));
        let rrd = d(&format!("{name}_converted.rrd"));
        let m2 = d(&format!("{name}_2.mcap"));
        for args in [
            vec!["inspect", &m],
            vec!["verify", &m],
            vec!["render", &m, "--out", &png],
            vec!["animate", &m, "--out", &gif, "--every", "50"],
            vec!["convert", &m, "--rrd", &rrd],
            vec!["analyze", "edges", &m],
            vec!["analyze", "region", &m, "--rect", "4,4,6,6"],
        ] {
            let out = rrtrace(&args);
            assert_eq!(out.status.code(), Some(0), "{name}: {args:?}: {}", show(&out));
        }
        let out = rrtrace(&["diff", &m, &m2]);
        assert_eq!(out.status.code(), Some(1), "{name}: different seeds differ: {}", show(&out));
        let out = rrtrace(&[
            "bench",
            "--map",
            map,
            "--planner",
            planner,
            "--seeds",
            "0..3",
            "--max-iter",
            "300",
            "--prm-nodes",
            "200",
        ]);
        assert_eq!(out.status.code(), Some(0), "{name}: bench: {}", show(&out));
    }
    for robot in ["disk:0.2", "box:1.2x0.3"] {
        let out = rrtrace(&["sweep", "--robot", robot, "--widths", "1.5", "--seeds", "0..3", "--max-iter", "2000"]);
        assert_eq!(out.status.code(), Some(0), "sweep {robot}: {}", show(&out));
    }
}

/// The tutorial's "a bad weighting makes the tree extend from the wrong nodes": RRT on the
/// SE(2) doorway, 100 seeds per rotation weight (the same runs as `rrtrace bench --map
/// maps/se2_doorway.toml --seeds 0..100 --max-iter 3000 --set rotation_weight=...`). The
/// docs/reference.md's table is this one (re-bless with `RRTRACE_BLESS=1`).
#[test]
fn rotation_weight_decides_success_on_the_doorway() {
    let m = map("se2_doorway");
    let mut table = String::from(
        "| rotation weight | solved (of 100) | median iterations (solved runs) | median nodes (solved runs) |\n|---|---|---|---|\n",
    );
    let mut solved_by = Vec::new();
    for w in [0.05, 0.2, 0.8, 3.0, 10.0] {
        let (mut solved, mut iterations, mut nodes) = (0, Vec::new(), Vec::new());
        for seed in 0..100 {
            let mut spec = RunSpec::defaults(&m);
            spec.seed = seed;
            spec.max_iter = 3000;
            spec.shortcut = 0;
            spec.rotation_weight = Some(w);
            let out = rrtrace::run::execute(&m, &spec, &mut ()).unwrap();
            if out.result.path().is_some() {
                solved += 1;
                iterations.push(out.result.iterations as f64);
                nodes.push(out.result.nodes as f64);
            }
        }
        let med = |v: &[f64]| rrtrace::bench::median(v).map_or("-".to_string(), |m| format!("{m}"));
        let label = if w == 0.8 { "0.8 (default: the footprint's radius)".to_string() } else { format!("{w}") };
        table.push_str(&format!("| {label} | {solved} | {} | {} |\n", med(&iterations), med(&nodes)));
        solved_by.push(solved);
    }
    eprintln!("{table}");
    assert!(solved_by[2] > solved_by[0] && solved_by[2] > solved_by[4], "{solved_by:?}");
    crate::cases::check_reference_section("rotation-weight", &table);
}

/// The configuration-space picture of a two-link arm, an SE(2) slice and a disc renders; other
/// robots are refused with exit 2.
#[test]
fn cspace_view_of_two_dof_spaces() {
    let dir = tempfile::tempdir().unwrap();
    let (out, mcap, _) = plan_into(dir.path(), "arm2", "maps/arm2.toml", &["--seed", "0"]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let m = mcap.display().to_string();
    let svg = dir.path().join("c.svg").display().to_string();
    let out = rrtrace(&["render", &m, "--cspace", "--out", &svg]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("q1 (rad)") && text.matches("<rect").count() > 100, "C-obstacles drawn");
    let se2 = root().join("recordings/se2_doorway_rrt_connect.mcap").display().to_string();
    let out = rrtrace(&["render", &se2, "--cspace", "--heading", "0", "--out", &svg]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    // A disc: the plane with the obstacles grown by its radius, drawn exactly. On the thin
    // wall (a zero-thickness segment at x = 5 from y = 0 to 8.8, radius 0.2) the picture is
    // obstacle-coloured 0.15 beside the wall and free 0.25 beside it.
    let disk = root().join("recordings/thin_wall_disk.mcap").display().to_string();
    let png = dir.path().join("c.png");
    let out = rrtrace(&["render", &disk, "--cspace", "--out", png.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let pm = resvg::tiny_skia::Pixmap::decode_png(&std::fs::read(&png).unwrap()).unwrap();
    let map =
        rrtrace::map::Map::parse(&std::fs::read_to_string(root().join("maps/thin_wall.toml")).unwrap(), "t").unwrap();
    let r = match map.robot {
        rrtrace::map::RobotSpec::Disk { radius } => radius,
        _ => 0.2,
    };
    // The plot: 800 pixels square for the bounds, 48 pixels of margin.
    let px = |x: f64, y: f64| {
        let (b0, b1) = (map.bounds.min, map.bounds.max);
        let c = pm
            .pixel(
                (48.0 + (x - b0[0]) / (b1[0] - b0[0]) * 800.0) as u32,
                (48.0 + (b1[1] - y) / (b1[1] - b0[1]) * 800.0) as u32,
            )
            .unwrap();
        [c.red(), c.green(), c.blue()]
    };
    let wall = |c: [u8; 3]| {
        let o = rrtrace::sink::foxglove::palette::OBSTACLE;
        (0..3).all(|k| (i32::from(c[k]) - (o[k] * 255.0).round() as i32).abs() <= 3)
    };
    let (x0, y) = match map.obstacles.first() {
        Some(rrtrace::map::Obstacle::Segment { a, b }) => (a[0], (a[1] + b[1]) / 2.0),
        other => panic!("thin_wall's first obstacle is a segment: {other:?}"),
    };
    assert!(wall(px(x0 + 0.75 * r, y)) && wall(px(x0 - 0.75 * r, y)), "within the radius of the wall: a C-obstacle");
    assert!(!wall(px(x0 + 1.5 * r, y)) && !wall(px(x0 - 1.5 * r, y)), "beyond it: free");
    let arm7 = root().join("recordings/arm7_rrt.mcap").display().to_string();
    let out = rrtrace(&["render", &arm7, "--cspace", "--out", &svg]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("two coordinates"));
}
