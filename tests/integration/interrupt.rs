//! Interrupted runs: SIGINT / SIGTERM finish both files (outcome `interrupted`, exit 130), a
//! second signal exits at once, `kill -9` leaves a `.partial` file whose complete chunks are
//! recovered, and an output that vanishes mid-run is exit 1 naming the path.

use crate::common::{root, show};
use rrtrace::event::{Event, OutcomeKind};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Starts a long recorded run (RRT exploring to 10^6 iterations) writing into `dir`.
fn long_run(dir: &Path, extra: &[&str]) -> (Child, PathBuf, PathBuf) {
    let (mcap, rrd) = (dir.join("a.mcap"), dir.join("a.rrd"));
    let child = Command::new(env!("CARGO_BIN_EXE_rrtrace"))
        .args(["plan", "--map", "maps/tutorial.toml", "--explore", "--max-iter", "1000000"])
        .args(["--mcap", mcap.to_str().unwrap(), "--rrd", rrd.to_str().unwrap()])
        .args(extra)
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    (child, mcap, rrd)
}

fn partial(p: &Path) -> PathBuf {
    PathBuf::from(format!("{}.partial", p.display()))
}

/// Waits until the run has written past its header (the `.partial` file holds a chunk or more).
fn wait_until_growing(p: &Path) {
    let t = Instant::now();
    while std::fs::metadata(partial(p)).map_or(0, |m| m.len()) < 300_000 {
        assert!(t.elapsed() < Duration::from_secs(60), "the run never started writing {}", partial(p).display());
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill").args([sig, &child.id().to_string()]).status().unwrap().success();
    assert!(ok, "kill {sig} failed");
}

fn finished(mcap: &Path) -> rrtrace::event::Finished<Vec<f64>> {
    let rec = rrtrace::read::read_mcap(mcap).unwrap();
    match rec.events.iter().rev().find(|e| matches!(e, Event::Finished(_))) {
        Some(Event::Finished(f)) => f.clone(),
        _ => panic!("no finished event"),
    }
}

fn check_interrupted(sig: &str) {
    let dir = tempfile::tempdir().unwrap();
    let (child, mcap, rrd) = long_run(dir.path(), &[]);
    wait_until_growing(&mcap);
    signal(&child, sig);
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{sig}: {}", show(&out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("interrupted at iteration"), "{}", show(&out));
    // Both files complete under their own names, nothing left as .partial.
    assert!(mcap.exists() && rrd.exists() && !partial(&mcap).exists() && !partial(&rrd).exists());
    let f = finished(&mcap);
    assert_eq!(f.outcome, OutcomeKind::Interrupted);
    assert!(f.iteration > 100 && f.iteration < 1_000_000, "stopped at {}", f.iteration);
    // The .rrd decodes to its end (its footer is there: `rerun rrd verify` in .ci/run).
    assert!(!rrtrace::read::rrd_content(&rrd).unwrap().is_empty());
    // inspect names the outcome, verify reproduces the run up to where it stopped.
    let out = crate::common::rrtrace(&["inspect", mcap.to_str().unwrap()]);
    assert!(
        out.status.success() && String::from_utf8_lossy(&out.stdout).contains("outcome    interrupted"),
        "{}",
        show(&out)
    );
    let out = crate::common::rrtrace(&["verify", mcap.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
}

#[test]
fn sigint_finishes_both_files_and_exits_130() {
    check_interrupted("-INT");
}

#[test]
fn sigterm_finishes_both_files_and_exits_130() {
    check_interrupted("-TERM");
}

#[test]
fn a_second_signal_exits_at_once() {
    // Standard signals do not queue: two sent back to back may arrive as one, and a second
    // that lands after the files are finished changes nothing. So send the second a moment
    // after the first, and require that at least one of a few tries exits before finishing.
    let mut exited_at_once = 0;
    for _ in 0..5 {
        let dir = tempfile::tempdir().unwrap();
        let (child, mcap, _) = long_run(dir.path(), &[]);
        wait_until_growing(&mcap);
        signal(&child, "-INT");
        std::thread::sleep(Duration::from_millis(5));
        signal(&child, "-INT");
        let out = child.wait_with_output().unwrap();
        assert_eq!(out.status.code(), Some(130), "{}", show(&out));
        if String::from_utf8_lossy(&out.stderr).contains("second interrupt: exiting at once") {
            assert!(!mcap.exists() && partial(&mcap).exists(), "exited before finishing: the file stays .partial");
            exited_at_once += 1;
            break;
        }
        // Otherwise the first signal's orderly finish won the race: both files are complete.
        assert!(mcap.exists() && !partial(&mcap).exists());
    }
    assert!(exited_at_once > 0, "the second signal never cut the finishing short in 5 tries");
}

#[test]
fn kill_9_leaves_a_partial_file_whose_complete_chunks_are_recovered() {
    let dir = tempfile::tempdir().unwrap();
    let (mut child, mcap, _) = long_run(dir.path(), &[]);
    wait_until_growing(&mcap);
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert!(!mcap.exists(), "a killed run must not leave a file that looks complete");
    let cut = partial(&mcap);
    let (rec, err) = rrtrace::read::read_mcap_partial(&cut).unwrap();
    let err = err.expect("a killed run's file is truncated").to_string();
    assert!(err.contains("truncated MCAP"), "{err}");
    assert!(rec.events.len() > 1000, "recovered {} events", rec.events.len());
    assert!(!rec.events.iter().any(|e| matches!(e, Event::Finished(_))));
    let out = crate::common::rrtrace(&["inspect", cut.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(text.contains("run cut short") && text.contains("events recovered"), "{text}");
}

#[test]
fn an_output_that_vanishes_mid_run_is_exit_1_naming_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    std::fs::create_dir(&out_dir).unwrap();
    let mcap = out_dir.join("a.mcap");
    let child = Command::new(env!("CARGO_BIN_EXE_rrtrace"))
        .args(["plan", "--map", "maps/tutorial.toml", "--explore", "--max-iter", "300000"])
        .args(["--mcap", mcap.to_str().unwrap()])
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_until_growing(&mcap);
    std::fs::remove_dir_all(&out_dir).unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", show(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(&mcap.display().to_string()) && err.contains("No such file or directory"), "{err}");
}

#[test]
fn bench_keeps_the_completed_runs_when_interrupted() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("runs.csv");
    let child = Command::new(env!("CARGO_BIN_EXE_rrtrace"))
        .args(["bench", "--map", "maps/tutorial.toml", "--planner", "rrt-star", "--max-iter", "3000"])
        .args(["--seeds", "0..100000", "--threads", "1", "--runs-out", csv.to_str().unwrap()])
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    signal(&child, "-INT");
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{}", show(&out));
    let rows = std::fs::read_to_string(&csv).unwrap();
    let n = rows.lines().count() - 1;
    assert!((1..100_000).contains(&n), "{n} rows");
    assert!(String::from_utf8_lossy(&out.stderr).contains(&format!("interrupted: {n} of 100000 runs completed")));
}
