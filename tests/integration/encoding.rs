//! The two MCAP message encodings: protobuf (the default) and JSON hold the same recording,
//! and `convert --mcap` turns one into the other byte for byte as `plan` would write it.

use crate::common::{rrtrace, show};
use rrtrace::read::read_mcap;

#[test]
fn protobuf_and_json_recordings_hold_the_same_events_and_convert_into_each_other() {
    let dir = tempfile::tempdir().unwrap();
    for (map, planner) in [
        ("maps/tutorial.toml", "rrt"),
        ("maps/tutorial.toml", "rrt-star"),
        ("maps/corridor.toml", "rrt-connect"),
        ("maps/tutorial.toml", "prm"),
        ("maps/tutorial.toml", "astar"),
        ("maps/se2_doorway.toml", "rrt"),
        ("maps/arm2.toml", "rrt"),
    ] {
        let file = |enc: &str| dir.path().join(format!("{planner}-{}.{enc}.mcap", map.len()));
        for enc in ["protobuf", "json"] {
            let path = file(enc);
            let out = rrtrace(&[
                "plan",
                "--map",
                map,
                "--planner",
                planner,
                "--seed",
                "4",
                "--max-iter",
                "600",
                "--prm-nodes",
                "150",
                "--shortcut",
                "20",
                "--mcap-encoding",
                enc,
                "--mcap",
                path.to_str().unwrap(),
            ]);
            assert!(matches!(out.status.code(), Some(0 | 3)), "{}", show(&out));
        }
        let (proto, json) = (read_mcap(file("protobuf")).unwrap(), read_mcap(file("json")).unwrap());
        assert!(proto.events.len() > 50, "{map} {planner}: {} events", proto.events.len());
        assert_eq!(proto.header, json.header, "{map} {planner}");
        assert!(proto.events == json.events, "{map} {planner}: the encodings hold different events");
        let (pb, js) = (std::fs::read(file("protobuf")).unwrap(), std::fs::read(file("json")).unwrap());
        assert!(pb.len() < js.len(), "{map} {planner}: protobuf {} bytes, JSON {}", pb.len(), js.len());
        // Each converts into the other exactly as `plan` wrote it.
        for (from, to, want) in [("json", "protobuf", &pb), ("protobuf", "json", &js)] {
            let copy = dir.path().join(format!("copy.{to}.mcap"));
            let out = rrtrace(&[
                "convert",
                file(from).to_str().unwrap(),
                "--mcap",
                copy.to_str().unwrap(),
                "--mcap-encoding",
                to,
            ]);
            assert!(out.status.success(), "{}", show(&out));
            assert!(
                std::fs::read(&copy).unwrap() == **want,
                "{map} {planner}: convert {from} -> {to} differs from plan"
            );
        }
    }
}

#[test]
fn the_mcap_encoding_flag_names_the_choices() {
    let out = rrtrace(&["plan", "--map", "maps/tutorial.toml", "--mcap-encoding", "cbor"]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    let text = String::from_utf8_lossy(&out.stderr);
    assert!(text.contains("protobuf or json"), "{text}");
}

/// rrtrace writes the derived topics (`/scene`, the stats: most of the bytes) to chunks of
/// their own, and its reader skips those by their message indexes. The events it returns are
/// every event in the file, as an independent reader (the `mcap` crate's) finds them; a file
/// whose chunks mix all topics (another writer's, here a re-chunked copy, compressed or not)
/// reads the same (a re-chunked chunk is skipped only where it still holds derived topics alone).
#[test]
fn derived_chunks_are_skipped_and_every_event_is_still_read() {
    use rrtrace::event::{Event, EventKind};
    use rrtrace::read::rewrite::{rewrite_mcap, RewriteOptions};
    use rrtrace::read::McapEvents;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("explore.mcap");
    let out = rrtrace(&[
        "plan",
        "--map",
        "maps/tutorial.toml",
        "--explore",
        "--max-iter",
        "6000",
        "--mcap",
        path.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", show(&out));
    let bytes = std::fs::read(&path).unwrap();

    // Every event message, by the mcap crate's own reader, in file order.
    let mut independent = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == rrtrace::format::EVENTS_TOPIC {
            let mut r = rrtrace::proto::wire::Reader::new(&m.data);
            while let Some((n, value)) = r.field().unwrap() {
                let (1, rrtrace::proto::wire::Value::Len(element)) = (n, value) else { panic!("field {n}") };
                independent.push(Event::from_batched_proto(element).unwrap());
            }
        } else if let Some(kind) = EventKind::from_topic(&m.channel.topic) {
            independent.push(Event::from_payload_proto(kind, &m.data).unwrap());
        }
    }
    let read = |file: &std::path::Path| {
        let mut r = McapEvents::open(file).unwrap();
        let events: Vec<_> = r.by_ref().collect();
        let chunks = r.chunks();
        r.finish().unwrap();
        (events, chunks)
    };
    let (events, chunks) = read(&path);
    assert_eq!(events.len(), independent.len());
    assert!(events == independent, "the reader's events differ from the mcap crate's");
    assert!(chunks.skipped > 2 && chunks.inflated > 2, "{chunks:?}");

    for compress in [true, false] {
        let options = RewriteOptions { compress, ..RewriteOptions::default() };
        let mixed = rewrite_mcap(&bytes, options, |_| true).unwrap();
        let copy = dir.path().join(format!("mixed-{compress}.mcap"));
        std::fs::write(&copy, mixed).unwrap();
        let (again, chunks) = read(&copy);
        assert!(again == events, "compress {compress}: events differ ({chunks:?})");
        assert!(chunks.inflated > 0, "compress {compress}: {chunks:?}");
    }
}

/// Topic name -> message count of an MCAP file (by the mcap crate's own reader).
fn topic_counts(path: &std::path::Path) -> std::collections::BTreeMap<String, usize> {
    let bytes = std::fs::read(path).unwrap();
    let mut counts = std::collections::BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        *counts.entry(m.unwrap().channel.topic.clone()).or_insert(0) += 1;
    }
    counts
}

/// The batched layout (the default) and the per-kind one hold the same events, in both
/// encodings, for planners with shortcutting, a goal tree and rewiring; the batched file has
/// one event message per scene frame (here: per iteration), the per-kind one per event.
#[test]
fn batched_and_per_kind_layouts_hold_the_same_events() {
    let dir = tempfile::tempdir().unwrap();
    for planner in ["rrt", "rrt-connect", "rrt-star"] {
        for enc in ["protobuf", "json"] {
            let mut read = Vec::new();
            for layout in ["batched", "per-kind"] {
                let path = dir.path().join(format!("{planner}-{enc}-{layout}.mcap"));
                let out = rrtrace(&[
                    "plan",
                    "--map",
                    "maps/tutorial.toml",
                    "--planner",
                    planner,
                    "--seed",
                    "2",
                    "--max-iter",
                    "800",
                    "--mcap-encoding",
                    enc,
                    "--mcap-layout",
                    layout,
                    "--mcap",
                    path.to_str().unwrap(),
                ]);
                assert!(matches!(out.status.code(), Some(0 | 3)), "{}", show(&out));
                let counts = topic_counts(&path);
                let events = read_mcap(&path).unwrap().events;
                if layout == "batched" {
                    let last = events.iter().map(|e| e.iteration()).max().unwrap();
                    let shortcut = events.iter().filter(|e| e.shortcut_step().is_some()).count();
                    // One message per iteration (0 too) and one per shortcut step.
                    assert_eq!(counts["/planner/events"] as u64, last + 1 + shortcut as u64, "{counts:?}");
                    assert!(!counts
                        .keys()
                        .any(|t| t.starts_with("/planner/") && t != "/planner/events" && t != "/planner/stats"));
                } else {
                    assert!(!counts.contains_key("/planner/events"));
                    assert_eq!(
                        counts
                            .iter()
                            .filter(|(t, _)| t.as_str() != "/planner/stats" && t.starts_with("/planner/"))
                            .map(|(_, n)| n)
                            .sum::<usize>(),
                        events.len()
                    );
                }
                read.push(events);
            }
            assert!(read[0] == read[1], "{planner} {enc}: the layouts hold different events");
        }
    }
}

/// `--scene-every K` draws a frame every K iterations (and the last); the events are the
/// same, batched per frame. By default a 3*10^4-iteration run is drawn every 3 iterations.
#[test]
fn the_scene_is_drawn_every_k_iterations() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, iters: &str, extra: &[&str]| {
        let path = dir.path().join(name);
        let mut args = vec!["plan", "--map", "maps/tutorial.toml", "--explore", "--max-iter", iters];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--mcap", path.to_str().unwrap()]);
        let out = rrtrace(&args);
        assert!(matches!(out.status.code(), Some(0 | 3)), "{}", show(&out));
        path
    };
    let every = run("every.mcap", "3000", &["--scene-every", "1"]);
    let tenth = run("tenth.mcap", "3000", &["--scene-every", "10"]);
    let (a, b) = (topic_counts(&every), topic_counts(&tenth));
    // Iteration 0, then 3000 iterations; the shortcut steps are drawn either way.
    assert_eq!(a["/planner/stats"], 3001);
    assert_eq!(b["/planner/stats"], 301);
    assert_eq!(a["/scene"] - a["/planner/stats"], b["/scene"] - b["/planner/stats"]);
    assert_eq!(b["/planner/events"], 301 + (a["/planner/events"] - 3001));
    assert!(read_mcap(&every).unwrap().events == read_mcap(&tenth).unwrap().events);
    let long = run("long.mcap", "30000", &[]);
    assert_eq!(topic_counts(&long)["/planner/stats"], 1 + 10_000);
    // The metadata says how the file was drawn.
    let bytes = std::fs::read(&long).unwrap();
    let meta = mcap::read::LinearReader::new(&bytes)
        .unwrap()
        .find_map(|r| match r.unwrap() {
            mcap::records::Record::Metadata(m) if m.name == "rrtrace" => Some(m.metadata),
            _ => None,
        })
        .unwrap();
    assert_eq!((meta["scene_every"].as_str(), meta["event_layout"].as_str()), ("3", "batched"));
}

/// The `.rrd` view follows the same interval: with `--scene-every 10` the `iteration`
/// timeline holds only multiples of 10 (and the last iteration).
#[test]
fn the_rrd_view_is_drawn_every_k_iterations_too() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tenth.rrd");
    let out = rrtrace(&[
        "plan",
        "--map",
        "maps/tutorial.toml",
        "--explore",
        "--max-iter",
        "2000",
        "--scene-every",
        "10",
        "--rrd",
        path.to_str().unwrap(),
    ]);
    assert!(matches!(out.status.code(), Some(0 | 3)), "{}", show(&out));
    let rows = rrtrace::read::rrd_content(&path).unwrap();
    let mut iterations = std::collections::BTreeSet::new();
    for row in &rows {
        for word in row.split_whitespace() {
            if let Some(v) = word.strip_prefix("iteration=") {
                iterations.insert(v.parse::<i64>().unwrap());
            }
        }
    }
    assert!(iterations.len() > 100, "{} iterations drawn", iterations.len());
    assert!(iterations.iter().all(|i| i % 10 == 0 || *i == 2000), "{iterations:?}");
}
