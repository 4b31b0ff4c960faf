//! The typed run spec: one value recorded in the header and `run_started`, and a run repeated
//! from a spec file, a recording, or the command line a recording carries.

use crate::common::{rrtrace, show};
use rrtrace::event::Event;
use rrtrace::read::read_mcap;

/// Every planner, on a map it plans for, with a budget that keeps the test quick.
const RUNS: &[(&str, &str)] = &[
    ("rrt", "maps/tutorial.toml"),
    ("lazy-rrt", "maps/tutorial.toml"),
    ("rrt-connect", "maps/tutorial.toml"),
    ("rrt-star", "maps/tutorial.toml"),
    ("informed-rrt-star", "maps/tutorial.toml"),
    ("astar", "maps/tutorial.toml"),
    ("prm", "maps/tutorial.toml"),
    ("lazy-prm", "maps/tutorial.toml"),
    ("kino-rrt", "maps/car_parking.toml"),
];

#[test]
fn every_planners_recording_repeats_byte_for_byte_from_its_spec_and_from_its_command_line() {
    let dir = tempfile::tempdir().unwrap();
    for &(planner, map) in RUNS {
        let file = |name: &str| dir.path().join(format!("{planner}_{name}.mcap")).display().to_string();
        let (a, b, c) = (file("a"), file("b"), file("c"));
        let out =
            rrtrace(&["plan", "--map", map, "--planner", planner, "--max-iter", "400", "--seed", "3", "--mcap", &a]);
        assert!(matches!(out.status.code(), Some(0 | 3)), "{planner}: {}", show(&out));
        let rec = read_mcap(&a).unwrap();
        // One value: the header's parameters are run_started's.
        let Some(Event::RunStarted(started)) = rec.events.first() else { panic!("{planner}: no run_started") };
        assert_eq!(started.params, rec.header.params, "{planner}");
        assert_eq!(rec.header.params["planner"], planner);
        assert_eq!(rec.header.params["max_iter"], 400);
        // Repeated from the recording: the same bytes.
        let out = rrtrace(&["plan", "--spec", &a, "--mcap", &b]);
        assert!(matches!(out.status.code(), Some(0 | 3)), "{planner}: {}", show(&out));
        assert!(
            std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
            "{planner}: --spec RECORDING changed the bytes"
        );
        // Repeated from the command line it records: the same bytes.
        let mut args: Vec<String> = rec.header.command_line[1..].to_vec();
        args.extend(["--mcap".to_string(), c.clone()]);
        let out = rrtrace(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(matches!(out.status.code(), Some(0 | 3)), "{planner}: {}", show(&out));
        assert!(
            std::fs::read(&a).unwrap() == std::fs::read(&c).unwrap(),
            "{planner}: the recorded command line changed the bytes"
        );
    }
}

#[test]
fn a_spec_file_names_what_it_changes_and_the_rest_takes_plans_defaults() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("star.toml");
    std::fs::write(&spec, "planner = \"rrt-star\"\ngamma = 4.0\nmax_iter = 300\nsampler = \"gaussian\"\n").unwrap();
    let (a, b) = (dir.path().join("a.mcap"), dir.path().join("b.mcap"));
    let out = rrtrace(&[
        "plan",
        "--map",
        "maps/tutorial.toml",
        "--spec",
        spec.to_str().unwrap(),
        "--mcap",
        a.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let flags = [
        "plan",
        "--map",
        "maps/tutorial.toml",
        "--planner",
        "rrt-star",
        "--gamma",
        "4",
        "--max-iter",
        "300",
        "--sampler",
        "gaussian",
        "--mcap",
        b.to_str().unwrap(),
    ];
    let out = rrtrace(&flags);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    assert!(std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(), "the spec file and the flags are one run");
    // A key the planner does not have, a key that is no parameter, planner flags beside it.
    for (text, says) in [
        ("planner = \"rrt\"\ngamma = 4.0\n", "parameter `gamma`: has no effect"),
        ("colour = \"red\"\n", "parameter `colour`: is not a parameter"),
        ("step = \"long\"\n", "parameter `step`"),
    ] {
        std::fs::write(&spec, text).unwrap();
        let out = rrtrace(&["plan", "--map", "maps/tutorial.toml", "--spec", spec.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{}", show(&out));
        assert!(String::from_utf8_lossy(&out.stderr).contains(says), "{says}: {}", show(&out));
    }
    let out = rrtrace(&["plan", "--map", "maps/tutorial.toml", "--spec", spec.to_str().unwrap(), "--step", "2"]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--spec: takes no planner flags"), "{}", show(&out));
}

#[test]
fn the_step_the_derived_check_chose_is_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.mcap");
    let out = rrtrace(&[
        "plan",
        "--map",
        "maps/corridor.toml",
        "--edge-check",
        "derived",
        "--max-iter",
        "300",
        "--mcap",
        a.to_str().unwrap(),
    ]);
    assert!(matches!(out.status.code(), Some(0 | 3)), "{}", show(&out));
    let rec = read_mcap(&a).unwrap();
    let step = rec.header.params["derived_edge_step"].as_f64().expect("derived_edge_step recorded");
    assert!(step > 0.0 && step.is_finite());
    assert_eq!(rec.header.params["edge_check"], "derived");
    let out = rrtrace(&["verify", a.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
}

/// `radius_cap`, added in three places (the spec, the flag, the planner), reaches the planner,
/// the recording, a spec file and a grid axis with nothing else touched.
#[test]
fn a_parameter_added_in_three_places_reaches_the_planner_the_recording_and_the_grid() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.mcap");
    let out = rrtrace(&[
        "plan",
        "--map",
        "maps/tutorial.toml",
        "--planner",
        "rrt-star",
        "--max-iter",
        "400",
        "--radius-cap",
        "0.5",
        "--mcap",
        a.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let rec = read_mcap(&a).unwrap();
    assert_eq!(rec.header.params["radius_cap"], 0.5);
    let radii: Vec<f64> =
        rec.events.iter().filter_map(|e| if let Event::NearSet(n) = e { Some(n.radius) } else { None }).collect();
    assert!(!radii.is_empty() && radii.iter().all(|&r| r <= 0.25 + 1e-12), "capped at 0.5 steps of 0.5: {radii:?}");
    let out = rrtrace(&["verify", a.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let csv = dir.path().join("runs.csv");
    let out = rrtrace(&[
        "bench",
        "--map",
        "maps/tutorial.toml",
        "--planners",
        "rrt-star",
        "--seeds",
        "0..1",
        "--max-iter",
        "200",
        "--set",
        "radius_cap=1,2",
        "--runs-out",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
    let at = lines[0].iter().position(|h| *h == "radius_cap").expect("a radius_cap column");
    assert_eq!([lines[1][at], lines[2][at]], ["1.0", "2.0"], "{text}");
}
