//! `inspect`, `diff`, `verify` against the golden recordings, a tampered recording and a
//! truncated one.

use crate::common::{plan_into, root, rrtrace, show};
use rrtrace::event::Event;
use rrtrace::map::Map;
use rrtrace::read::read_mcap;
use rrtrace::sink::{EventSink, McapSink, RecordingSink};

fn stdout(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn inspect_reports_inputs_outcome_and_counts() {
    let out = rrtrace(&["inspect", "recordings/tutorial.mcap", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["header"]["map_name"], "tutorial");
    assert_eq!(j["header"]["seed"], 0);
    assert_eq!(j["outcome"], "solved");
    assert_eq!(j["counts"]["sample"], j["iterations"]);
    assert_eq!(j["counts"]["node_added"], j["nodes"]);
    assert_eq!(j["first_solution_iteration"], j["iterations"]);
    let rate = j["rejection_rate"].as_f64().unwrap();
    assert!(rate > 0.0 && rate < 1.0);
    let text = stdout(&rrtrace(&["inspect", "recordings/tutorial.mcap"]));
    assert!(text.contains("rng chacha seed 0") && text.contains("outcome    solved"), "{text}");
}

#[test]
fn inspect_one_iteration_and_one_node() {
    let out = rrtrace(&["inspect", "recordings/tutorial.mcap", "--iter", "42", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let kinds: Vec<&str> = j["events"].as_array().unwrap().iter().map(|e| e["kind"].as_str().unwrap()).collect();
    assert_eq!(&kinds[..3], ["sample", "nearest", "steer"], "an iteration starts sample, nearest, steer");
    assert!(j["events"].as_array().unwrap().iter().all(|e| e["event"]["iteration"] == 42));
    let out = rrtrace(&["inspect", "recordings/tutorial.mcap", "--node", "7", "--json"]);
    let life: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(life["node"], 7);
    // Cross-check against the decoded events.
    let rec = read_mcap(root().join("recordings/tutorial.mcap")).unwrap();
    let added = rec.events.iter().find_map(|e| match e {
        Event::NodeAdded(n) if n.node == 7 => Some(n.clone()),
        _ => None,
    });
    let added = added.unwrap();
    assert_eq!(life["added_at"], added.iteration);
    assert_eq!(life["parent"], serde_json::json!(added.parent));
    let children = rec.events.iter().filter(|e| matches!(e, Event::NodeAdded(n) if n.parent == Some(7))).count();
    assert_eq!(life["children"].as_array().unwrap().len(), children);
    let out = rrtrace(&["inspect", "recordings/tutorial.mcap", "--node", "99999"]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
}

#[test]
fn verify_reproduces_golden_recordings() {
    for name in ["tutorial", "corridor"] {
        let out = rrtrace(&["verify", &format!("recordings/{name}.mcap")]);
        assert_eq!(out.status.code(), Some(0), "{name}: {}", show(&out));
        assert!(stdout(&out).starts_with("verified"), "{}", show(&out));
    }
}

#[test]
fn diff_shows_inputs_and_first_divergence() {
    let dir = tempfile::tempdir().unwrap();
    let (out, seed1, _) = plan_into(dir.path(), "seed1", "maps/tutorial.toml", &["--seed", "1"]);
    assert!(out.status.success(), "{}", show(&out));
    let out = rrtrace(&["diff", "recordings/tutorial.mcap", seed1.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", show(&out));
    let text = stdout(&out);
    assert!(text.contains("input seed: 0 | 1"), "{text}");
    assert!(text.contains("first divergence at event #0"), "{text}");
    let out = rrtrace(&["diff", "recordings/tutorial.mcap", "recordings/tutorial.mcap"]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
}

#[test]
fn verify_rejects_a_tampered_recording() {
    let dir = tempfile::tempdir().unwrap();
    let rec = read_mcap(root().join("recordings/tutorial.mcap")).unwrap();
    let map = Map::parse(&rec.header.map_source, "embedded").unwrap();
    let tampered = dir.path().join("tampered.mcap");
    let mut sink = McapSink::create(&tampered, &rec.header, &map).unwrap();
    let mut changed = false;
    for e in &rec.events {
        let mut e = e.clone();
        if let Event::NodeAdded(n) = &mut e {
            if n.node == 20 {
                n.state[0] += 1e-9; // a node nudged by a nanometre
                changed = true;
            }
        }
        sink.record(&e);
    }
    sink.finish().unwrap();
    assert!(changed);
    let out = rrtrace(&["verify", tampered.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", show(&out));
    let text = stdout(&out);
    assert!(text.contains("NOT reproduced") && text.contains("node_added") && text.contains("\"node\":20"), "{text}");
}

#[test]
fn a_truncated_recording_is_reported_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = std::fs::read(root().join("recordings/tutorial.mcap")).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    for cmd in ["inspect", "verify"] {
        let out = rrtrace(&[cmd, cut.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{}", show(&out));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("cut.mcap") && err.contains("corrupt or truncated"), "{err}");
    }
    let not_mcap = dir.path().join("map.mcap");
    std::fs::copy(root().join("maps/tutorial.toml"), &not_mcap).unwrap();
    let out = rrtrace(&["inspect", not_mcap.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
}

#[test]
fn convert_gives_the_same_rrd_content_as_plan() {
    let dir = tempfile::tempdir().unwrap();
    let out_rrd = dir.path().join("converted.rrd");
    let out = rrtrace(&["convert", "recordings/tutorial.mcap", "--rrd", out_rrd.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let want = rrtrace::read::rrd_content(root().join("recordings/tutorial.rrd")).unwrap();
    let got = rrtrace::read::rrd_content(&out_rrd).unwrap();
    assert!(!want.is_empty());
    assert_eq!(want.len(), got.len());
    if let Some(i) = (0..want.len()).find(|&i| want[i] != got[i]) {
        panic!("converted .rrd differs at row {i}:\n  plan:    {}\n  convert: {}", want[i], got[i]);
    }
}
