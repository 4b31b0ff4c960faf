//! `rrtrace record` (JSON Lines events into recordings) and `convert --events` (the reverse):
//! the round trip, and what a bad stream gets.

use crate::common::{arg, golden_mcaps, root, rrtrace, show};
use rrtrace::event::Event;
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

#[test]
fn every_golden_recording_round_trips_through_json_lines_to_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let mut checked = 0;
    for path in golden_mcaps() {
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        let (jsonl, mcap) = (dir.path().join(format!("{name}.jsonl")), dir.path().join(format!("{name}.mcap")));
        let out = rrtrace(&["convert", &arg(&path), "--events", &arg(&jsonl)]);
        assert!(out.status.success(), "{name}: {}", show(&out));
        let out = rrtrace(&["record", "--events", &arg(&jsonl), "--mcap", &arg(&mcap)]);
        assert!(out.status.success(), "{name}: {}", show(&out));
        let (a, b) = (rrtrace::read::read_mcap(&path).unwrap(), rrtrace::read::read_mcap(&mcap).unwrap());
        assert_eq!(a.events, b.events, "{name}: events");
        assert_eq!(a.header, b.header, "{name}: header");
        // Same header and events give the same file, byte for byte.
        assert!(std::fs::read(&path).unwrap() == std::fs::read(&mcap).unwrap(), "{name}: bytes differ");
        checked += 1;
    }
    assert!(checked >= 10, "{checked} golden recordings");
}

/// The first `lines` lines of the tutorial golden's stream, then `tail`.
fn stream_with(dir: &Path, lines: usize, tail: &str) -> String {
    let jsonl = dir.join("all.jsonl");
    let out = rrtrace(&["convert", &arg(&root().join("recordings/tutorial.mcap")), "--events", &arg(&jsonl)]);
    assert!(out.status.success(), "{}", show(&out));
    let text = std::fs::read_to_string(jsonl).unwrap();
    let mut kept: String = text.lines().take(lines).flat_map(|l| [l, "\n"]).collect();
    kept.push_str(tail);
    kept
}

fn record_stdin(input: &str, args: &[&str]) -> std::process::Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_rrtrace"))
        .args(["record", "--events", "-"])
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(input.as_bytes()).unwrap();
    child.wait_with_output().unwrap()
}

#[test]
fn a_bad_line_exits_2_naming_line_and_field_and_the_files_keep_every_event_before_it() {
    let dir = tempfile::tempdir().unwrap();
    let (mcap, rrd) = (dir.path().join("bad.mcap"), dir.path().join("bad.rrd"));
    let cases = [
        (r#"{"kind":"sample","iteration":9,"state":[1.0,"x"],"goal_biased":false}"#, "field `state[1]`: invalid type"),
        (r#"{"kind":"sample","iteration":9,"state":[1.0,2.0]}"#, "field `goal_biased`: missing field"),
        (
            r#"{"kind":"sample","iteration":9,"state":[1.0,2.0],"goal_biased":false,"why":1}"#,
            "field `why`: unknown field",
        ),
        (r#"{"kind":"sampel","iteration":9}"#, "field `kind`: `sampel` is not an event kind"),
        (r#"{"kind":"node_added","iteration":9,"node":40,"parent":3,"state":[1.0,2.0],"cost":1.0}"#, "field `node`"),
        (r#"{"kind":"sample","iteration":9,"state":[1.0,2.0,3.0],"goal_biased":false}"#, "field `state`: has 3"),
        (r#"{"kind":"sample","#, "not a JSON object"),
    ];
    for (line, expected) in cases {
        let input = stream_with(dir.path(), 31, &format!("{line}\n"));
        let out = record_stdin(&input, &["--mcap", &arg(&mcap), "--rrd", &arg(&rrd)]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{line}: {}", show(&out));
        assert!(err.contains("<stdin>:32: "), "{line}: names the line: {err}");
        assert!(err.contains(expected), "{line}: expected {expected:?} in {err}");
        // The 30 events before the bad line are in a complete file (the header is line 1).
        let read = rrtrace::read::read_mcap(&mcap).unwrap();
        assert_eq!(read.events.len(), 30, "{line}");
        assert!(std::fs::metadata(&rrd).unwrap().len() > 0);
        assert!(!dir.path().join("bad.mcap.partial").exists());
    }
}

#[test]
fn a_stream_that_ends_without_finished_is_recorded_and_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = dir.path().join("cut.mcap");
    let out = record_stdin(&stream_with(dir.path(), 101, ""), &["--mcap", &arg(&mcap)]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("<stdin>:101: the stream ended without a `finished` event"));
    let read = rrtrace::read::read_mcap(&mcap).unwrap();
    assert_eq!(read.events.len(), 100);
    // The views work on what was recorded.
    let png = dir.path().join("cut.png");
    let out = rrtrace(&["render", &arg(&mcap), "--out", &arg(&png)]);
    assert!(out.status.success(), "{}", show(&out));
}

#[test]
fn a_bad_header_exits_2_naming_the_field_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = dir.path().join("h.mcap");
    let map = std::fs::read_to_string(root().join("maps/tutorial.toml")).unwrap();
    let header = |fields: serde_json::Value| {
        let mut h = serde_json::json!({"kind": "header", "planner": "mine", "space": "point2", "map_source": map});
        for (k, v) in fields.as_object().unwrap() {
            h[k] = v.clone();
        }
        format!("{h}\n")
    };
    let cases = [
        ("{\"kind\":\"sample\"}\n".to_string(), "<stdin>:1: field `kind`: the first line must be the header"),
        (header(serde_json::json!({"space": null})), "field `space`: missing"),
        (header(serde_json::json!({"map_source": "name = 1"})), "field `map_source`"),
        (header(serde_json::json!({"map_hash": "0000"})), "field `map_hash`: `0000` does not match"),
        (header(serde_json::json!({"format_version": 9})), "field `format_version`: 9"),
        (header(serde_json::json!({"seed": -1})), "field `seed`: invalid value"),
        (String::new(), "the stream is empty"),
    ];
    for (input, expected) in cases {
        let out = record_stdin(&input, &["--mcap", &arg(&mcap)]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{input}: {}", show(&out));
        assert!(err.contains(expected), "expected {expected:?} in {err}");
        assert!(!mcap.exists() && !dir.path().join("h.mcap.partial").exists());
    }
}

#[test]
fn a_minimal_outside_stream_is_recorded_with_defaults_filled_in() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = dir.path().join("m.mcap");
    let map = std::fs::read_to_string(root().join("maps/tutorial.toml")).unwrap();
    let header = serde_json::json!({"kind": "header", "planner": "mine", "space": "point2", "map_source": map});
    let lines = [
        header.to_string(),
        r#"{"kind":"run_started","iteration":0,"planner":"mine","space":"point2","rng":"external","seed":0,"params":{},"start":[0.5,0.5],"goal":[9.5,9.5]}"#.into(),
        r#"{"kind":"node_added","iteration":0,"node":0,"parent":null,"state":[0.5,0.5],"cost":0.0}"#.into(),
        r#"{"kind":"sample","iteration":1,"state":[1.0,1.0],"goal_biased":false}"#.into(),
        r#"{"kind":"node_added","iteration":1,"node":1,"parent":0,"state":[1.0,1.0],"cost":0.7071}"#.into(),
        String::new(),
        r#"{"kind":"finished","iteration":1,"outcome":"iteration_budget","nodes":2,"path":[],"path_length":null}"#.into(),
    ];
    let out = record_stdin(&(lines.join("\r\n") + "\n"), &["--mcap", &arg(&mcap)]);
    assert!(out.status.success(), "{}", show(&out));
    let read = rrtrace::read::read_mcap(&mcap).unwrap();
    assert_eq!(read.header.rng, "external");
    assert_eq!(read.header.map_name, "tutorial");
    assert_eq!(read.header.map_hash, rrtrace::recording::fnv1a_hex(map.as_bytes()));
    assert_eq!(read.events.len(), 5);
    assert!(matches!(&read.events[3], Event::NodeAdded(n) if n.parent == Some(0) && n.state == vec![1.0, 1.0]));
}
