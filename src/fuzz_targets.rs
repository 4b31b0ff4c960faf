//! The bodies of the `cargo fuzz` targets (`fuzz/fuzz_targets/`), here so that the committed
//! corpus also replays on stable in the ordinary test run (`tests/integration/fuzz_corpus.rs`).
//! Each takes arbitrary bytes and must never panic, abort or allocate without bound.

use crate::analyze::Snapshot;
use crate::map::Map;
use crate::read::McapEvents;
use crate::render::scene::{draw, Frame, Layers};
use crate::sink::SceneTracker;

/// Events read per input at most (keeps one fuzz execution short).
const MAX_EVENTS: usize = 20_000;

/// A map file: parse and validate; on success build the collision world. The same bytes go
/// through the importers too: a MovingAI map, a map_server YAML, a scenario file, and an
/// image (PGM and PNG) under default thresholds.
pub fn map_parse(data: &[u8]) {
    use crate::map::import;
    use std::path::Path;
    if let Ok(grid) = import::parse_movingai(data, Path::new("fuzz.map")) {
        let _ = grid.blocked_rects();
    }
    let yaml = import::RosMapYaml {
        image: "fuzz".into(),
        resolution: 0.05,
        origin: [0.0; 3],
        negate: false,
        occupied_thresh: 0.65,
        free_thresh: 0.196,
        mode: import::RosMode::Scale,
    };
    for name in ["fuzz.pgm", "fuzz.png"] {
        let _ = import::ros_image_grid(&yaml, data, Path::new(name));
    }
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = import::parse_ros_yaml(text, Path::new("fuzz.yaml"));
    let _ = import::parse_scen(text, Path::new("fuzz.scen"));
    if let Ok(map) = Map::parse(text, "fuzz.toml") {
        let world = crate::collision::ObstacleWorld::new(&map.obstacles);
        let _ = world.rect_free(map.bounds.min, map.bounds.max);
    }
}

/// An MCAP file: the header, then every event (validated), then the reader's verdict.
pub fn mcap_events(data: &[u8]) {
    let Ok(mut reader) = McapEvents::from_reader(Box::new(std::io::Cursor::new(data.to_vec())), "fuzz.mcap".into())
    else {
        return;
    };
    let _ = reader.by_ref().take(MAX_EVENTS).count();
    let _ = reader.finish().map_err(|e| e.to_string());
}

/// What pictures and `convert` start from: the events replayed into a [`Snapshot`] and the
/// scene tracker, then the snapshot drawn over the embedded map (as SVG text).
pub fn replay(data: &[u8]) {
    let Ok(mut reader) = McapEvents::from_reader(Box::new(std::io::Cursor::new(data.to_vec())), "fuzz.mcap".into())
    else {
        return;
    };
    let map = Map::parse(&reader.header().map_source, "embedded map.toml");
    let mut snap = Snapshot::default();
    let mut scene = SceneTracker::new();
    for e in reader.by_ref().take(MAX_EVENTS) {
        snap.apply(&e);
        if e.shortcut_step().is_some() {
            let _ = scene.finish();
            let _ = scene.shortcut(&e);
        } else {
            let _ = scene.push(&e);
        }
    }
    let _ = scene.finish();
    if let Ok(map) = map {
        let frame = Frame { width: 64, margin: 2, heatmap_cells: 8, view: None };
        let layers = Layers { voronoi: snap.node_count() < 2_000, ..Layers::default() };
        let _ = draw(&map, &snap, &layers, &frame, "fuzz").to_string();
    }
}

/// A JSON Lines event stream (what `rrtrace record` reads): the header, then every event
/// (strictly decoded and validated) until the first bad line.
pub fn jsonl_events(data: &[u8]) {
    let Ok(mut events) = crate::jsonl::JsonlEvents::new(std::io::Cursor::new(data), "fuzz.jsonl") else {
        return;
    };
    for e in events.by_ref().take(MAX_EVENTS) {
        if let Err(e) = e {
            let _ = e.to_string();
        }
    }
}
