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
