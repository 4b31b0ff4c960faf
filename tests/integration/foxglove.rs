//! The Foxglove topics validate against Foxglove's published JSON schemas (vendored from
//! `@foxglove/schemas`; CI checks the copy against the npm package).

use crate::common::{plan_into, show};
use mcap::records::Record;

#[test]
fn scene_and_stats_messages_follow_their_schemas() {
    let dir = tempfile::tempdir().unwrap();
    let (out, mcap, _) =
        plan_into(dir.path(), "fg", "maps/cluttered.toml", &["--seed", "1", "--mcap-encoding", "json"]);
    assert!(out.status.success(), "{}", show(&out));
    let (scene, stats, events) = validate_file(&mcap, 7);
    assert!(scene > 10 && stats > 100 && events > 1000, "{scene} {stats} {events}");
}

/// Every robot's recording (the goldens: disk, SE(2) bar, seven-joint arm, whose scenes draw
/// the robot's outline) validates too, every scene update of it.
#[test]
fn every_robots_scene_follows_the_schemas() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["thin_wall_disk", "thin_wall_tunnels", "se2_doorway_rrt_connect", "arm7_rrt", "arm7_rrt_connect"] {
        // The goldens are protobuf: their JSON copy, by `convert`, carries the same messages.
        let golden = format!("recordings/{name}.mcap");
        let path = dir.path().join(format!("{name}.json.mcap"));
        let out =
            crate::common::rrtrace(&["convert", &golden, "--mcap", path.to_str().unwrap(), "--mcap-encoding", "json"]);
        assert!(out.status.success(), "{}", crate::common::show(&out));
        let (scene, stats, events) = validate_file(&path, 1);
        assert!(scene > 2 && stats > 2 && events > 20, "{name}: {scene} {stats} {events}");
    }
}

/// `rrtrace replan`'s scene (moving obstacles, robot, path, collisions on the `time` timeline,
/// logged after the run) follows the schema too.
#[test]
fn the_replanning_scene_follows_the_schemas() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = dir.path().join("replan.mcap");
    let out = crate::common::rrtrace(&[
        "replan",
        "--map",
        "maps/crossing.toml",
        "--mcap",
        mcap.to_str().unwrap(),
        "--mcap-encoding",
        "json",
    ]);
    assert!(out.status.success(), "{}", show(&out));
    let (scene, _, events) = validate_file(&mcap, 1);
    assert!(scene > 40 && events > 40, "{scene} {events}");
}

/// Validates every message of `path` against the schema its channel names (every `every`-th
/// scene update); returns how many scene, stats and event messages were checked.
fn validate_file(path: &std::path::Path, every: u32) -> (u64, u64, u64) {
    let bytes = std::fs::read(path).unwrap();
    let mut schemas = std::collections::HashMap::new();
    let mut channels = std::collections::HashMap::new();
    let mut validators = std::collections::HashMap::new();
    let (mut checked_scene, mut checked_stats, mut event_msgs) = (0, 0, 0);
    for rec in mcap::read::ChunkFlattener::new(&bytes).unwrap() {
        match rec.unwrap() {
            Record::Schema { header, data } => {
                assert_eq!(header.encoding, "jsonschema");
                schemas.insert(header.id, (header.name.clone(), data.into_owned()));
            }
            Record::Channel(c) => {
                assert_eq!(c.message_encoding, "json");
                channels.insert(c.id, (c.topic.clone(), c.schema_id));
            }
            Record::Message { header, data } => {
                let (topic, sid) = channels[&header.channel_id].clone();
                let (name, schema) = &schemas[&sid];
                let v = validators.entry(sid).or_insert_with(|| {
                    let s: serde_json::Value = serde_json::from_slice(schema).unwrap();
                    jsonschema::validator_for(&s).unwrap_or_else(|e| panic!("schema {name} compiles: {e}"))
                });
                let msg: serde_json::Value = serde_json::from_slice(&data).unwrap();
                // Every message (every 7th scene update, to keep the test quick) is valid.
                if topic == "/scene" {
                    assert_eq!(name, "foxglove.SceneUpdate");
                    if header.sequence % every == 1 % every {
                        if let Err(e) = v.validate(&msg) {
                            panic!("/scene message {} invalid: {e}", header.sequence);
                        }
                        checked_scene += 1;
                    }
                } else {
                    if let Err(e) = v.validate(&msg) {
                        panic!("{topic} message {} invalid against {name}: {e}", header.sequence);
                    }
                    if topic == "/planner/stats" {
                        checked_stats += 1;
                    }
                }
                // A batch holds events; a message of the per-kind layout is one.
                let events: Vec<(String, &serde_json::Value)> = match topic.strip_prefix("/planner/") {
                    Some("events") => msg["events"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|e| {
                            let (kind, payload) = e.as_object().unwrap().iter().next().unwrap();
                            (kind.clone(), payload)
                        })
                        .collect(),
                    Some("stats") | None => Vec::new(),
                    Some(kind) => vec![(kind.to_string(), &msg)],
                };
                event_msgs += events.len() as u64;
                // Log time is the iteration in milliseconds, never the wall clock (a batch is
                // logged at its last event's). Shortcut attempts follow at 1 µs steps after the
                // last iteration. Replanning's events follow, 1 ms after the last message, at
                // their simulated time.
                if let Some((kind, ev)) = events.last() {
                    let it = ev["iteration"].as_u64().unwrap();
                    if let Some(time) = ev
                        .get("time")
                        .and_then(|t| t.as_f64())
                        .filter(|_| kind.contains("replan") || kind == "robot_collided")
                    {
                        assert!(header.log_time >= it * 1_000_000 + 1_000_000 + (time * 1e9) as u64 - 1, "{kind}");
                    } else {
                        let step = match kind.as_str() {
                            "shortcut_attempt" => ev["attempt"].as_u64().unwrap(),
                            "shortcut_finished" => ev["tries"].as_u64().unwrap() + 1,
                            "timed_trajectory" | "path_checked" => ev["step"].as_u64().unwrap(),
                            _ => 0,
                        };
                        assert_eq!(header.log_time, it * 1_000_000 + step * 1_000, "{kind}");
                    }
                }
            }
            _ => {}
        }
    }
    (checked_scene, checked_stats, event_msgs)
}

#[test]
fn vendored_scene_update_schema_is_foxgloves() {
    let s: serde_json::Value = serde_json::from_str(rrtrace::sink::foxglove::SCENE_UPDATE_SCHEMA).unwrap();
    assert_eq!(s["title"], "foxglove.SceneUpdate");
    let entity = &s["properties"]["entities"]["items"];
    let required: Vec<&str> = entity["required"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert!(required.contains(&"frame_id") && required.contains(&"lines") && required.contains(&"lifetime"));
}
