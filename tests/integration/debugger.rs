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
    // run_started's copy of the inputs is listed above, not as the divergence: the first
    // differing planner step is the first sample.
    assert!(text.contains("first divergence at event #2"), "{text}");
    assert!(text.contains("! A: #2 it=1 sample") && text.contains("! B: #2 it=1 sample"), "{text}");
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
fn a_truncated_recording_is_reported_clearly_and_read_in_part() {
    let dir = tempfile::tempdir().unwrap();
    // A long recording (many chunks), cut as a killed run would leave it.
    let (out, full, _) = crate::common::plan_into(dir.path(), "walled", "maps/walled_goal.toml", &[]);
    assert_eq!(out.status.code(), Some(3), "{}", show(&out));
    let bytes = std::fs::read(&full).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 3 / 5]).unwrap();
    let whole = read_mcap(&full).unwrap();
    let (part, err) = rrtrace::read::read_mcap_partial(&cut).unwrap();
    let err = err.expect("a cut file reports a problem").to_string();
    assert!(err.contains("cut.mcap") && err.contains("truncated MCAP") && err.contains("events recovered"), "{err}");
    // What was recovered is a true prefix of the run, and a large part of it.
    assert!(part.events.len() > whole.events.len() / 3, "{} of {}", part.events.len(), whole.events.len());
    assert_eq!(part.events[..], whole.events[..part.events.len()]);
    assert!(read_mcap(&cut).is_err());
    // inspect prints the partial summary and exits 2; verify refuses with exit 2.
    let out = rrtrace(&["inspect", cut.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    let (text, err) = (stdout(&out), String::from_utf8_lossy(&out.stderr).to_string());
    assert!(text.contains("none recorded (run cut short)") && text.contains("node_added"), "{text}");
    assert!(
        err.contains("truncated MCAP") && err.contains(&format!("{} events recovered", part.events.len())),
        "{err}"
    );
    let out = rrtrace(&["verify", cut.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    // Killed while the writer was inside a chunk: the chunk's length is still the mcap
    // writer's placeholder (all ones), followed by some of its bytes. Truncated, not corrupt.
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let at = summary.chunk_indexes[summary.chunk_indexes.len() / 2].chunk_start_offset as usize;
    let reads_as_killed = |killed: &[u8]| {
        std::fs::write(&cut, killed).unwrap();
        let (part, err) = rrtrace::read::read_mcap_partial(&cut).unwrap();
        let err = err.expect("a killed file reports a problem").to_string();
        assert!(err.contains("truncated MCAP") && err.contains("never completed"), "{err}");
        assert_eq!(part.events[..], whole.events[..part.events.len()]);
        assert!(part.events.len() > 1000, "{}", part.events.len());
    };
    let mut killed = bytes[..at + 1].to_vec();
    killed.extend_from_slice(&u64::MAX.to_le_bytes());
    killed.extend_from_slice(&bytes[at + 9..at + 5000]);
    reads_as_killed(&killed);
    // Killed while the writer was filling in the finished chunk's header (more than one
    // write): the length is real, the sizes and CRC still placeholders. Truncated too.
    let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
    let mut killed = bytes[..at + 9 + len].to_vec();
    killed[at + 25..at + 37].fill(0xff);
    reads_as_killed(&killed);
    // Cut inside the header: not even the inputs can be read.
    std::fs::write(&cut, &bytes[..200]).unwrap();
    let out = rrtrace(&["inspect", cut.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("truncated MCAP"), "{}", show(&out));
    // Not an MCAP file at all.
    let not_mcap = dir.path().join("map.mcap");
    std::fs::copy(root().join("maps/tutorial.toml"), &not_mcap).unwrap();
    let out = rrtrace(&["inspect", not_mcap.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
}

#[test]
fn a_flipped_byte_is_caught_by_the_crcs() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = std::fs::read(root().join("recordings/tutorial.mcap")).unwrap();
    let bad = dir.path().join("bad.mcap");
    // Anywhere in the data section (after the header records, before the summary): a chunk CRC,
    // a zstd frame check or the data-section CRC must notice.
    for at in [bytes.len() / 4, bytes.len() / 2, bytes.len() * 3 / 4] {
        let mut b = bytes.clone();
        b[at] ^= 0x5a;
        std::fs::write(&bad, &b).unwrap();
        let (_, err) = rrtrace::read::read_mcap_partial(&bad).unwrap();
        let err = err.unwrap_or_else(|| panic!("flipping byte {at} went unnoticed")).to_string();
        assert!(err.contains("bad.mcap") && err.contains("MCAP"), "{err}");
    }
}

#[test]
fn a_recording_from_another_format_version_says_so() {
    let dir = tempfile::tempdir().unwrap();
    for (version, says) in [(rrtrace::event::FORMAT_VERSION + 1, "newer than"), (0, "older than")] {
        let path = dir.path().join(format!("v{version}.mcap"));
        let mut w = mcap::Writer::new(std::io::BufWriter::new(std::fs::File::create(&path).unwrap())).unwrap();
        let meta = [("format_version".to_string(), version.to_string()), ("rrtrace_version".into(), "9.9.9".into())];
        w.write_metadata(&mcap::records::Metadata { name: "rrtrace".into(), metadata: meta.into_iter().collect() })
            .unwrap();
        w.finish().unwrap();
        drop(w);
        let out = rrtrace(&["inspect", path.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{}", show(&out));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says) && err.contains("9.9.9") && err.contains(&format!("version {version}")), "{err}");
    }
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

#[test]
fn a_recording_written_before_the_planner_family_still_reads_and_verifies() {
    // Written by the first version (format 1: before the planner family added event kinds and
    // the optional `tree` field, and before format 2 described the space in the header): it
    // must decode to the same events, and to the same header but for what format 2 added.
    let old = root().join("tests/golden/tutorial_session1.mcap");
    let (a, b) = (read_mcap(&old).unwrap(), read_mcap(root().join("recordings/tutorial.mcap")).unwrap());
    // The same events but for `run_started`'s parameters: from format 5 they are the whole
    // run spec, before it the planner's own list (which `verify` compares against).
    let without_params = |events: &[Event<Vec<f64>>]| -> Vec<Event<Vec<f64>>> {
        let mut events = events.to_vec();
        if let Some(Event::RunStarted(r)) = events.first_mut() {
            r.params = serde_json::Value::Null;
        }
        events
    };
    assert_eq!(without_params(&a.events), without_params(&b.events));
    assert_eq!(a.header.params["step"], b.header.params["step"]);
    assert_eq!((a.header.format_version, b.header.format_version), (1, rrtrace::event::FORMAT_VERSION));
    assert!(a.header.space_info.is_none() && b.header.space_info.as_ref().is_some_and(|i| i.dimension == 2));
    let strip = |h: &rrtrace::recording::RunHeader| rrtrace::recording::RunHeader {
        format_version: 0,
        space_info: None,
        // Format 5 records the whole run spec, and the command line made from it.
        params: serde_json::Value::Null,
        command_line: Vec::new(),
        ..h.clone()
    };
    assert_eq!(strip(&a.header), strip(&b.header));
    let out = rrtrace(&["verify", old.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
}

#[test]
fn a_corrupt_record_length_is_reported_not_allocated() {
    let mut bytes = std::fs::read(root().join("recordings/tutorial.mcap")).unwrap();
    // Walk the top-level records (opcode, u64 length, body) to the first chunk (opcode 0x06)
    // and claim it is a terabyte long.
    let mut at = 8;
    while bytes[at] != 0x06 {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        at += 9 + len;
    }
    bytes[at + 1..at + 9].copy_from_slice(&(1u64 << 40).to_le_bytes());
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("huge.mcap");
    std::fs::write(&bad, &bytes).unwrap();
    // The first chunk comes before the run header, so not even the header can be read.
    let err = match rrtrace::read::read_mcap_partial(&bad) {
        Err(e) => e.to_string(),
        Ok((_, Some(e))) => e.to_string(),
        Ok((_, None)) => panic!("a terabyte-long chunk went unnoticed"),
    };
    assert!(err.contains("huge.mcap") && err.contains("exceeds limit"), "{err}");
    let out = rrtrace(&["inspect", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
}

#[test]
fn bench_perf_measures_every_sink_at_every_size() {
    let out = rrtrace(&[
        "bench",
        "--perf",
        "--map",
        "maps/tutorial.toml",
        "--perf-sizes",
        "2000,4000",
        "--perf-sinks",
        "none,mcap,mcap-json",
        "--perf-repeat",
        "2",
        "--format",
        "json",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let cells: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let cells = cells.as_array().unwrap();
    assert_eq!(cells.len(), 6, "{cells:?}");
    for triple in cells.chunks(3) {
        let (none, mcap, json) = (&triple[0], &triple[1], &triple[2]);
        assert_eq!(
            (none["sink"].as_str(), mcap["sink"].as_str(), json["sink"].as_str()),
            (Some("none"), Some("mcap"), Some("mcap-json"))
        );
        assert_eq!(mcap["events"], json["events"]);
        // Two runs per cell; the cell is the fastest.
        for cell in triple {
            let runs: Vec<f64> = cell["runs_s"].as_array().unwrap().iter().map(|r| r.as_f64().unwrap()).collect();
            assert_eq!(runs.len(), 2, "{cell}");
            assert_eq!(cell["wall_s"].as_f64(), runs.iter().copied().reduce(f64::min), "{cell}");
        }
        assert!(mcap["file_bytes"].as_u64() < json["file_bytes"].as_u64(), "protobuf is the smaller encoding");
        // The same run either way: the sink does not change what the planner does.
        assert_eq!(none["nodes"], mcap["nodes"]);
        assert_eq!(none["events"], mcap["events"]);
        assert!(none["events"].as_u64().unwrap() > none["nodes"].as_u64().unwrap());
        assert_eq!(none["ratio_to_unrecorded"].as_f64(), Some(1.0));
        assert!(none["file_bytes"].is_null());
        let bytes = mcap["file_bytes"].as_u64().unwrap();
        let per_event = mcap["bytes_per_event"].as_f64().unwrap();
        assert!((per_event - bytes as f64 / mcap["events"].as_f64().unwrap()).abs() < 1e-9);
        assert!(mcap["ratio_to_unrecorded"].as_f64().unwrap() > 0.0);
        if cfg!(target_os = "linux") {
            assert!(mcap["peak_rss_mb"].as_f64().unwrap() > 0.0);
        }
    }
    assert!(cells[3]["nodes"].as_u64() > cells[0]["nodes"].as_u64(), "more iterations, more nodes");
    // The plain table has a header and one line per cell.
    let out =
        rrtrace(&["bench", "--perf", "--map", "maps/tutorial.toml", "--perf-sizes", "1000", "--perf-sinks", "none"]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.lines().next().unwrap().contains("nodes/s") && text.lines().count() == 2, "{text}");
    let bad = rrtrace(&["bench", "--perf", "--map", "maps/tutorial.toml", "--perf-sizes", "0"]);
    assert_eq!(bad.status.code(), Some(2), "{}", show(&bad));
    let bad = rrtrace(&["bench", "--perf", "--map", "maps/tutorial.toml", "--perf-repeat", "0"]);
    assert_eq!(bad.status.code(), Some(2), "{}", show(&bad));
}

#[test]
fn inspect_reads_the_summary_record_and_it_says_what_folding_the_events_says() {
    use rrtrace::read::{read_summary_record, McapEvents};
    let mut files: Vec<_> = std::fs::read_dir(root().join("recordings"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
        .collect();
    files.sort();
    assert!(files.len() >= 10, "{files:?}");
    for path in &files {
        let recorded = read_summary_record(path)
            .unwrap_or_else(|| panic!("{}: a finished recording ends with its summary record", path.display()));
        let mut reader = McapEvents::open(path).unwrap();
        let header = reader.header().clone();
        let folded = rrtrace::analyze::summarise_stream(&header, reader.by_ref()).run;
        reader.finish().unwrap();
        assert_eq!(recorded, folded, "{}", path.display());
        assert!(recorded.counts.values().sum::<u64>() > 0, "{recorded:?}");
        // The command prints the same from the record as from the events, text and JSON.
        let p = path.to_str().unwrap();
        for json in [false, true] {
            let args = |scan: bool| {
                let mut a = vec!["inspect", p];
                a.extend(json.then_some("--json"));
                a.extend(scan.then_some("--scan"));
                a
            };
            let (fast, slow) = (rrtrace(&args(false)), rrtrace(&args(true)));
            assert_eq!(fast.status.code(), Some(0), "{}", show(&fast));
            assert_eq!(stdout(&fast), stdout(&slow), "{p} --json {json}");
        }
    }
    // A damaged data section: the record is not trusted, and inspect reports the damage.
    let dir = tempfile::tempdir().unwrap();
    let bytes = std::fs::read(root().join("recordings/tutorial.mcap")).unwrap();
    let bad = dir.path().join("bad.mcap");
    let mut b = bytes.clone();
    b[bytes.len() / 2] ^= 0x5a;
    std::fs::write(&bad, &b).unwrap();
    assert!(read_summary_record(&bad).is_none());
    let out = rrtrace(&["inspect", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    // A copy edited record by record leaves the record out (its events may differ).
    let copy = rrtrace::read::rewrite::rewrite_mcap(&bytes, Default::default(), |_| true).unwrap();
    let copied = dir.path().join("copy.mcap");
    std::fs::write(&copied, copy).unwrap();
    assert!(read_summary_record(&copied).is_none());
    assert_eq!(
        stdout(&rrtrace(&["inspect", copied.to_str().unwrap()])),
        stdout(&rrtrace(&["inspect", root().join("recordings/tutorial.mcap").to_str().unwrap()]))
            .replace(root().join("recordings/tutorial.mcap").to_str().unwrap(), copied.to_str().unwrap())
    );
}

#[test]
fn reading_ahead_gives_the_same_events_and_stops_at_the_same_problem() {
    use rrtrace::read::McapEvents;
    let dir = tempfile::tempdir().unwrap();
    let (out, full, _) = crate::common::plan_into(dir.path(), "walled", "maps/walled_goal.toml", &[]);
    assert_eq!(out.status.code(), Some(3), "{}", show(&out));
    let bytes = std::fs::read(&full).unwrap();
    let damaged = dir.path().join("damaged.mcap");
    let read_all = |reader: McapEvents| {
        let mut reader = reader;
        let events: Vec<_> = reader.by_ref().collect();
        let read = reader.events_read();
        (events, read, reader.finish().err().map(|e| e.to_string()))
    };
    let mut flipped = bytes.clone();
    flipped[bytes.len() / 2] ^= 0x5a;
    for (what, file) in [("whole", bytes.clone()), ("cut", bytes[..bytes.len() * 3 / 5].to_vec()), ("flipped", flipped)]
    {
        std::fs::write(&damaged, &file).unwrap();
        let here = read_all(McapEvents::open(&damaged).unwrap());
        let ahead = read_all(McapEvents::open_ahead(&damaged).unwrap());
        assert!(here.0.len() > 1000, "{what}: {}", here.0.len());
        assert_eq!(here.0, ahead.0, "{what}");
        assert_eq!((here.1, &here.2), (ahead.1, &ahead.2), "{what}");
        assert_eq!(here.2.is_some(), what != "whole", "{what}: {:?}", here.2);
    }
    // A reader left early has met no problem, and a dropped one stops its thread.
    let mut early = McapEvents::open_ahead(&full).unwrap();
    assert_eq!(early.by_ref().take(10).count(), 10);
    assert_eq!(early.events_read(), 10);
    assert!(early.error().is_none());
    early.finish().unwrap();
}
