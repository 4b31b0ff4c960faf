//! No run that collides is called solved: after a run whose edge check is not certified, the
//! certified checker goes over its paths; a colliding one makes the run `path_collides`
//! (exit 4), and every reader says so.

use crate::common::{plan_into, rrtrace, show};
use rrtrace::analyze::summarise;
use rrtrace::event::{CheckedPath, Event};
use rrtrace::read::read_mcap;

/// A coarse discrete check on the slot: the planner believes it solved the problem, the
/// certified re-check finds its paths through the wall; `plan`, `inspect`, `render` and
/// `bench` all report `path_collides`. The derived check's run on the same seed is solved,
/// with its paths re-checked clean and a smallest clearance above 0.
#[test]
fn a_run_whose_path_collides_is_not_called_solved() {
    let dir = tempfile::tempdir().unwrap();
    let coarse = ["--seed", "0", "--edge-check", "discrete", "--edge-resolution", "1.5"];
    let (out, mcap, _) = plan_into(dir.path(), "coarse", "maps/slot.toml", &coarse);
    assert_eq!(out.status.code(), Some(4), "{}", show(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("outcome path_collides") && stdout.contains("NOT SOLVED"), "{stdout}");
    let rec = read_mcap(&mcap).unwrap();
    let checks: Vec<_> = rec
        .events
        .iter()
        .filter_map(|e| match e {
            Event::PathChecked(p) => Some(p.clone()),
            _ => None,
        })
        .collect();
    assert_eq!(checks.iter().map(|c| c.path).collect::<Vec<_>>(), vec![CheckedPath::Planner, CheckedPath::Shortcut]);
    assert!(checks.iter().all(|c| !c.colliding.is_empty() && c.min_clearance == 0.0), "{checks:?}");
    // Every colliding segment names the wall it hits (obstacle 0 or 1) and where.
    for c in checks.iter().flat_map(|c| &c.colliding) {
        assert!(matches!(c.obstacle, Some(0 | 1)) && c.contact.is_some(), "{c:?}");
    }
    let summary = summarise(&rec);
    assert!(summary.run.path_checks.as_ref().is_some_and(|c| c.collides()), "{summary:?}");
    let inspect = rrtrace(&["inspect", mcap.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&inspect.stdout).contains("outcome    path_collides"), "{}", show(&inspect));
    let json = rrtrace(&["inspect", mcap.to_str().unwrap(), "--json"]);
    let j: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!((j["outcome"].as_str(), j["planner_outcome"].as_str()), (Some("path_collides"), Some("solved")), "{j}");
    let png = dir.path().join("coarse.svg");
    let render = rrtrace(&["render", mcap.to_str().unwrap(), "--out", png.to_str().unwrap()]);
    assert!(render.status.success(), "{}", show(&render));
    assert!(std::fs::read_to_string(&png).unwrap().contains("path collides (certified re-check)"));
    // The same seed with the derived check: solved, re-checked clean.
    let (out, mcap, _) =
        plan_into(dir.path(), "derived", "maps/slot.toml", &["--seed", "0", "--edge-check", "derived"]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let checks = summarise(&read_mcap(&mcap).unwrap()).run.path_checks.unwrap();
    assert_eq!((checks.paths, checks.colliding_paths), (2, 0));
    assert!(checks.min_clearance.is_some_and(|c| c > 0.0), "{checks:?}");
    // A certified run records no re-check (nothing to re-check) but reports its clearance.
    let (out, mcap, _) = plan_into(dir.path(), "certified", "maps/slot.toml", &["--seed", "0"]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("smallest clearance along the final path"));
    assert!(summarise(&read_mcap(&mcap).unwrap()).run.path_checks.is_none());
}

/// `bench` counts a colliding run as a failure, in a column of its own, and `--runs-out`
/// marks it.
#[test]
fn bench_counts_colliding_runs_as_failures() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("runs.csv");
    let out = rrtrace(&[
        "bench",
        "--map",
        "maps/slot.toml",
        "--seeds",
        "0..10",
        "--edge-check",
        "discrete",
        "--edge-resolution",
        "1.5",
        "--format",
        "json",
        "--runs-out",
        csv.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", show(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let config = &v["configs"][0];
    let (success, collides) = (config["success_rate"].as_f64().unwrap(), config["collides_rate"].as_f64().unwrap());
    assert!(collides >= 0.5 && success + collides <= 1.0, "{config}");
    let rows = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = rows.lines().next().unwrap().split(',').collect();
    let (solved, collide) = (
        header.iter().position(|h| *h == "solved").unwrap(),
        header.iter().position(|h| *h == "path_collides").unwrap(),
    );
    for line in rows.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        assert!(!(f[solved] == "true" && f[collide] == "true"), "a colliding run is not solved: {line}");
    }
    assert!(rows.lines().skip(1).any(|l| l.split(',').nth(collide) == Some("true")));
}

/// `rrtrace ... | head`: a command whose stdout is closed early stops quietly (exit 141, no
/// panic message), whether it prints lines or streams a file to `-`. The outputs are far
/// larger than a pipe's buffer, so the writes after the close do fail.
#[test]
fn no_command_panics_when_its_output_is_closed_early() {
    use std::io::{BufRead, BufReader};
    use std::process::{Command, Stdio};
    let dir = tempfile::tempdir().unwrap();
    let big = dir.path().join("big.mcap");
    let big = big.to_str().unwrap();
    let out = rrtrace(&["plan", "--map", "maps/tutorial.toml", "--explore", "--max-iter", "20000", "--mcap", big]);
    assert!(out.status.success(), "{}", show(&out));
    let commands: [&[&str]; 2] =
        [&["analyze", "region", big, "--rect", "0,0,10,10", "--window", "1"], &["convert", big, "--events", "-"]];
    for args in commands {
        let mut child = Command::new(env!("CARGO_BIN_EXE_rrtrace"))
            .args(args)
            .current_dir(crate::common::root())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Read one line, then close the pipe, as `head -1` does.
        let mut first = String::new();
        BufReader::new(child.stdout.take().unwrap()).read_line(&mut first).unwrap();
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert_eq!(out.status.code(), Some(141), "{args:?}: {stderr}");
    }
}

/// A flag that only another planner (or sampler) reads is not silently dropped: `plan` warns
/// once for it, naming who reads it, and runs; a flag the planner reads draws no warning.
#[test]
fn a_flag_only_another_planner_reads_warns_once() {
    let dir = tempfile::tempdir().unwrap();
    let extra = ["--seed", "0", "--gamma", "5", "--prm-nodes", "50", "--sampler-sigma", "0.2"];
    let (out, _, _) = plan_into(dir.path(), "warned", "maps/tutorial.toml", &extra);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    let warnings: Vec<&str> = stderr.lines().filter(|l| l.starts_with("warning:")).collect();
    assert_eq!(warnings.len(), 3, "{stderr}");
    assert!(warnings[0].contains("--gamma") && warnings[0].contains("rrt-star, informed-rrt-star"), "{stderr}");
    assert!(warnings[2].contains("--sampler bridge or gaussian"), "{stderr}");
    let (out, _, _) = plan_into(
        dir.path(),
        "read",
        "maps/tutorial.toml",
        &["--planner", "rrt-star", "--gamma", "5", "--max-iter", "50"],
    );
    assert!(!String::from_utf8_lossy(&out.stderr).contains("warning:"), "{}", show(&out));
}

/// `inspect --node N` reads as prose and a small table, not as Rust debug tuples.
#[test]
fn a_nodes_life_reads_as_prose_and_a_table() {
    let out = rrtrace(&["inspect", "recordings/tutorial_rrt_star.mcap", "--node", "40"]);
    assert!(out.status.success(), "{}", show(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.starts_with("Node 40 (start tree) was added at iteration 85 as a child of node 35"), "{text}");
    assert!(text.contains("lost 1 to rewiring") && text.contains("  iteration  what"), "{text}");
    assert!(text.lines().any(|l| l.contains("rewired") && l.contains("132")), "{text}");
    assert!(!text.contains("Some(") && !text.contains("[("), "debug tuples: {text}");
}

/// The `.rrd` names its recording (Rerun's viewer lists it by that name, not `<unknown>`).
#[test]
fn the_rrd_names_its_recording() {
    let dir = tempfile::tempdir().unwrap();
    let (out, _, rrd) = plan_into(dir.path(), "named", "maps/tutorial.toml", &["--seed", "4"]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let rows = rrtrace::read::rrd_content(&rrd).unwrap();
    let named = rows.iter().find(|r| r.starts_with("/__properties")).expect("a properties row");
    assert!(named.contains("rrt on tutorial, seed 4 (chacha)"), "{named}");
}
