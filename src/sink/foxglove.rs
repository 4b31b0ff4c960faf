//! Foxglove `foxglove.SceneUpdate` messages (JSON encoding) for the 3D panel.
//!
//! The JSON schema is vendored verbatim from the npm package `@foxglove/schemas` 2.1.0
//! (`schemas/foxglove.SceneUpdate.json`, written with `JSON.stringify(SceneUpdate)`); a
//! test validates our messages against it and CI checks it equals the published copy.

use super::scene::{Frame, Seg};
use crate::map::{Map, Obstacle};
use serde_json::{json, Value};

/// Schema name Foxglove recognises.
pub const SCENE_UPDATE_SCHEMA_NAME: &str = "foxglove.SceneUpdate";
/// The vendored JSON schema.
pub const SCENE_UPDATE_SCHEMA: &str = include_str!("schemas/foxglove.SceneUpdate.json");

/// RGBA colours used in every view (Foxglove and Rerun alike).
pub mod palette {
    /// Obstacles.
    pub const OBSTACLE: [f64; 4] = [0.35, 0.38, 0.45, 1.0];
    /// World bounds.
    pub const BOUNDS: [f64; 4] = [0.6, 0.6, 0.6, 1.0];
    /// Tree edges and nodes.
    pub const TREE: [f64; 4] = [0.25, 0.55, 0.95, 1.0];
    /// Rejected edges, accumulated.
    pub const REJECTED: [f64; 4] = [0.9, 0.3, 0.3, 0.35];
    /// The rejected edge of the current iteration.
    pub const REJECTED_NOW: [f64; 4] = [1.0, 0.1, 0.1, 1.0];
    /// The current sample.
    pub const SAMPLE: [f64; 4] = [1.0, 0.75, 0.0, 1.0];
    /// The nearest node.
    pub const NEAREST: [f64; 4] = [0.6, 0.2, 0.9, 1.0];
    /// The path.
    pub const PATH: [f64; 4] = [0.1, 0.8, 0.3, 1.0];
    /// Start.
    pub const START: [f64; 4] = [0.1, 0.7, 0.2, 1.0];
    /// Goal region.
    pub const GOAL: [f64; 4] = [0.95, 0.5, 0.1, 0.5];
}

/// Log time of an iteration: 1 iteration = 1 ms, so playback at 1x shows 1000 iterations/s.
pub fn iteration_time_ns(iteration: u64) -> u64 {
    iteration.saturating_mul(1_000_000)
}

fn stamp(iteration: u64) -> Value {
    let ns = iteration_time_ns(iteration);
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

fn color(c: [f64; 4]) -> Value {
    json!({"r": c[0], "g": c[1], "b": c[2], "a": c[3]})
}

fn pose(x: f64, y: f64, z: f64) -> Value {
    json!({"position": {"x": x, "y": y, "z": z}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}})
}

fn pt(p: [f64; 2], z: f64) -> Value {
    json!({"x": p[0], "y": p[1], "z": z})
}

/// A line primitive: `kind` 0 strip, 1 loop, 2 list.
fn line(
    kind: u8,
    points: impl IntoIterator<Item = [f64; 2]>,
    thickness: f64,
    c: [f64; 4],
    z: f64,
) -> Value {
    json!({
        "type": kind,
        "pose": pose(0.0, 0.0, 0.0),
        "thickness": thickness,
        "scale_invariant": false,
        "points": points.into_iter().map(|p| pt(p, z)).collect::<Vec<_>>(),
        "color": color(c),
        "colors": [],
        "indices": [],
    })
}

fn segments(segs: &[Seg], thickness: f64, c: [f64; 4], z: f64) -> Value {
    line(2, segs.iter().flat_map(|s| [s[0], s[1]]), thickness, c, z)
}

fn disc(center: [f64; 2], radius: f64, c: [f64; 4], z: f64) -> Value {
    json!({
        "pose": pose(center[0], center[1], z),
        "size": {"x": 2.0 * radius, "y": 2.0 * radius, "z": 0.01},
        "bottom_scale": 1.0,
        "top_scale": 1.0,
        "color": color(c),
    })
}

fn sphere(center: [f64; 2], diameter: f64, c: [f64; 4], z: f64) -> Value {
    json!({"pose": pose(center[0], center[1], z), "size": {"x": diameter, "y": diameter, "z": diameter}, "color": color(c)})
}

/// An entity with every field the schema requires; `parts` fills the primitive arrays.
fn entity(iteration: u64, id: &str, parts: &[(&str, Vec<Value>)]) -> Value {
    let mut e = json!({
        "timestamp": stamp(iteration),
        "frame_id": "world",
        "id": id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": false,
        "metadata": [],
        "arrows": [], "cubes": [], "spheres": [], "cylinders": [],
        "lines": [], "triangles": [], "texts": [], "models": [],
    });
    for (k, v) in parts {
        e[*k] = Value::Array(v.clone());
    }
    e
}

/// The scene update that draws the static world (bounds, obstacles, start, goal region).
pub fn world_update(map: &Map) -> Value {
    let b = map.bounds;
    let bounds = line(
        1,
        [b.min, [b.max[0], b.min[1]], b.max, [b.min[0], b.max[1]]],
        0.03,
        palette::BOUNDS,
        0.0,
    );
    let (mut lines, mut cylinders, mut cubes) = (vec![bounds], Vec::new(), Vec::new());
    for o in &map.obstacles {
        match o {
            Obstacle::Circle { center, radius } => {
                cylinders.push(disc(*center, *radius, palette::OBSTACLE, 0.0))
            }
            Obstacle::Rect { min, max } => cubes.push(json!({
                "pose": pose((min[0] + max[0]) / 2.0, (min[1] + max[1]) / 2.0, 0.0),
                "size": {"x": max[0] - min[0], "y": max[1] - min[1], "z": 0.01},
                "color": color(palette::OBSTACLE),
            })),
            Obstacle::Polygon { points } => lines.push(line(
                1,
                points.iter().copied(),
                0.05,
                palette::OBSTACLE,
                0.0,
            )),
            Obstacle::Segment { a, b } => {
                lines.push(line(0, [*a, *b], 0.05, palette::OBSTACLE, 0.0))
            }
        }
    }
    let goal = disc(map.goal, map.goal_tolerance, palette::GOAL, 0.005);
    let start = sphere(map.start, 0.2, palette::START, 0.05);
    json!({
        "deletions": [],
        "entities": [
            entity(0, "world/obstacles", &[("lines", lines), ("cylinders", cylinders), ("cubes", cubes)]),
            entity(0, "world/start", &[("spheres", vec![start])]),
            entity(0, "world/goal", &[("cylinders", vec![goal]), ("spheres", vec![sphere(map.goal, 0.12, palette::GOAL, 0.05)])]),
        ]
    })
}

/// The scene update for one iteration's frame: changed chunks and the highlights.
pub fn frame_update(f: &Frame) -> Value {
    let it = f.iteration;
    let mut entities = Vec::new();
    if let Some(c) = &f.tree {
        // Edges only: a sphere per node would multiply the scene's size for little gain.
        entities.push(entity(
            it,
            &format!("tree/chunk_{:05}", c.index),
            &[(
                "lines",
                vec![segments(&c.segments, 0.02, palette::TREE, 0.01)],
            )],
        ));
    }
    if let Some(c) = &f.rejected {
        entities.push(entity(
            it,
            &format!("rejected/chunk_{:05}", c.index),
            &[(
                "lines",
                vec![segments(&c.segments, 0.015, palette::REJECTED, 0.008)],
            )],
        ));
    }
    // The current iteration's highlights replace the previous ones (same id).
    let mut spheres = Vec::new();
    let mut lines = Vec::new();
    if let Some((p, _)) = f.sample {
        spheres.push(sphere(p, 0.14, palette::SAMPLE, 0.04));
    }
    if let Some(p) = f.nearest {
        spheres.push(sphere(p, 0.14, palette::NEAREST, 0.04));
    }
    if let Some(s) = f.steer {
        lines.push(segments(&[s], 0.03, palette::SAMPLE, 0.03));
    }
    for (seg, contact) in &f.rejected_now {
        lines.push(segments(&[*seg], 0.04, palette::REJECTED_NOW, 0.035));
        if let Some(c) = contact {
            spheres.push(sphere(*c, 0.1, palette::REJECTED_NOW, 0.045));
        }
    }
    entities.push(entity(
        it,
        "current",
        &[("spheres", spheres), ("lines", lines)],
    ));
    if let Some(path) = &f.path {
        entities.push(entity(
            it,
            "path",
            &[(
                "lines",
                vec![line(0, path.iter().copied(), 0.06, palette::PATH, 0.06)],
            )],
        ));
    }
    json!({"deletions": [], "entities": entities})
}
