//! Foxglove `foxglove.SceneUpdate` messages (JSON encoding) for the 3D panel.
//!
//! The types below mirror the schema's fields one for one (every field it requires is
//! always written). The JSON schema is vendored verbatim from the npm package
//! `@foxglove/schemas` 2.1.0 (`schemas/foxglove.SceneUpdate.json`, written with
//! `JSON.stringify(SceneUpdate)`); a test validates our messages against it and CI checks
//! the copy against the published package.

use super::scene::{Frame, Seg, ShortcutView};
use crate::event::ShortcutOutcome;
use crate::map::{Map, Obstacle};
use serde::Serialize;

/// Schema name Foxglove recognises.
pub const SCENE_UPDATE_SCHEMA_NAME: &str = "foxglove.SceneUpdate";
/// The vendored JSON schema.
pub const SCENE_UPDATE_SCHEMA: &str = include_str!("schemas/foxglove.SceneUpdate.json");

/// RGBA colours used in every view (Foxglove and Rerun alike).
pub use crate::format::palette;

/// Log time of a shortcut step: 1 µs per attempt after the planner's last iteration.
pub fn shortcut_time_ns(iteration: u64, step: u32) -> u64 {
    iteration_time_ns(iteration).saturating_add(step as u64 * 1_000)
}

/// Log time of an iteration: 1 iteration = 1 ms, so playback at 1x shows 1000 iterations/s.
pub fn iteration_time_ns(iteration: u64) -> u64 {
    iteration.saturating_mul(1_000_000)
}

/// `foxglove.SceneUpdate`.
#[derive(Debug, Serialize)]
pub struct SceneUpdate {
    /// Entities to delete (none: entities are replaced by id).
    pub deletions: Vec<()>,
    /// Entities to add or replace.
    pub entities: Vec<SceneEntity>,
}

/// `time` / `duration`.
#[derive(Debug, Serialize, Clone, Copy, Default)]
pub struct Time {
    sec: u64,
    nsec: u64,
}

/// `foxglove.SceneEntity`, all fields.
#[derive(Debug, Serialize)]
pub struct SceneEntity {
    timestamp: Time,
    frame_id: &'static str,
    id: String,
    lifetime: Time,
    frame_locked: bool,
    metadata: Vec<()>,
    arrows: Vec<()>,
    cubes: Vec<Cube>,
    spheres: Vec<Cube>,
    cylinders: Vec<Cylinder>,
    lines: Vec<Line>,
    triangles: Vec<()>,
    texts: Vec<()>,
    models: Vec<()>,
}

#[derive(Debug, Serialize, Clone, Copy)]
struct Vector3 {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(Debug, Serialize, Clone, Copy)]
struct Quaternion {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

#[derive(Debug, Serialize, Clone, Copy)]
struct Pose {
    position: Vector3,
    orientation: Quaternion,
}

#[derive(Debug, Serialize, Clone, Copy)]
struct Color {
    r: f64,
    g: f64,
    b: f64,
    a: f64,
}

/// `CubePrimitive` and `SpherePrimitive` share their fields.
#[derive(Debug, Serialize)]
struct Cube {
    pose: Pose,
    size: Vector3,
    color: Color,
}

#[derive(Debug, Serialize)]
struct Cylinder {
    pose: Pose,
    size: Vector3,
    bottom_scale: f64,
    top_scale: f64,
    color: Color,
}

/// `LinePrimitive`; `type` 0 strip, 1 loop, 2 list.
///
/// Most of a recording's scene is lines (the tree's chunks, each up to 128 points), so in
/// protobuf a line is written by hand ([`Line::encode_proto`]: the bytes the serde encoder
/// writes for [`LineFields`], tested), not field by field through serde.
#[derive(Debug)]
struct Line {
    /// `type`.
    kind: u8,
    pose: Pose,
    thickness: f64,
    scale_invariant: bool,
    points: Vec<Vector3>,
    color: Color,
    colors: Vec<()>,
    indices: Vec<()>,
}

/// [`Line`]'s fields as serde writes them (JSON, and the reference for the protobuf bytes).
#[derive(Serialize)]
struct LineFields<'a> {
    #[serde(rename = "type")]
    kind: u8,
    pose: &'a Pose,
    thickness: f64,
    scale_invariant: bool,
    points: &'a [Vector3],
    color: &'a Color,
    colors: &'a [()],
    indices: &'a [()],
}

impl Line {
    fn fields(&self) -> LineFields<'_> {
        LineFields {
            kind: self.kind,
            pose: &self.pose,
            thickness: self.thickness,
            scale_invariant: self.scale_invariant,
            points: &self.points,
            color: &self.color,
            colors: &self.colors,
            indices: &self.indices,
        }
    }

    /// Appends the `LinePrimitive` message's bytes (without its own tag and length): fields
    /// in order, zeros left out, nested messages always written, as `proto::encode` does.
    fn encode_proto(&self, out: &mut Vec<u8>) {
        use crate::proto::wire::{
            put_double_field as double, put_int_field, put_message_field as message, FIXED64, LEN,
        };
        let varint = |out: &mut Vec<u8>, field: u32, v: u64| put_int_field(out, field, v, false);
        /// A `Vector3` field (`field` < 16: a one-byte tag): at most 29 bytes, assembled
        /// without branches (a zero's field is written, then written over).
        fn vector3(out: &mut Vec<u8>, field: u32, v: &Vector3) {
            debug_assert!(field < 16);
            let mut buf = [0u8; 29];
            buf[0] = (field as u8) << 3 | LEN;
            let mut k = 2;
            for (tag, x) in [(1 << 3 | FIXED64, v.x), (2 << 3 | FIXED64, v.y), (3 << 3 | FIXED64, v.z)] {
                buf[k] = tag;
                buf[k + 1..k + 9].copy_from_slice(&x.to_le_bytes());
                k += if x.to_bits() != 0 { 9 } else { 0 };
            }
            buf[1] = (k - 2) as u8;
            out.extend_from_slice(&buf[..k]);
        }
        varint(out, 1, u64::from(self.kind));
        message(out, 2, |out| {
            vector3(out, 1, &self.pose.position);
            let q = &self.pose.orientation;
            message(out, 2, |out| {
                double(out, 1, q.x);
                double(out, 2, q.y);
                double(out, 3, q.z);
                double(out, 4, q.w);
            });
        });
        double(out, 3, self.thickness);
        varint(out, 4, u64::from(self.scale_invariant));
        out.reserve(self.points.len() * 29);
        for p in &self.points {
            vector3(out, 5, p);
        }
        let c = &self.color;
        message(out, 6, |out| {
            double(out, 1, c.r);
            double(out, 2, c.g);
            double(out, 3, c.b);
            double(out, 4, c.a);
        });
        // `colors` and `indices` are always empty: nothing on the wire.
        debug_assert!(self.colors.is_empty() && self.indices.is_empty());
    }
}

impl Serialize for Line {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if s.is_human_readable() {
            return self.fields().serialize(s);
        }
        // rrtrace's protobuf encoder writes bytes as one length-delimited value: on the wire,
        // the embedded message these bytes are.
        let mut body = Vec::new();
        self.encode_proto(&mut body);
        s.serialize_bytes(&body)
    }
}

fn color(c: [f64; 4]) -> Color {
    Color { r: c[0], g: c[1], b: c[2], a: c[3] }
}

fn pose(x: f64, y: f64, z: f64) -> Pose {
    Pose { position: Vector3 { x, y, z }, orientation: Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 } }
}

fn pt(p: [f64; 2], z: f64) -> Vector3 {
    Vector3 { x: p[0], y: p[1], z }
}

fn line(kind: u8, points: impl IntoIterator<Item = [f64; 2]>, thickness: f64, c: [f64; 4], z: f64) -> Line {
    Line {
        kind,
        pose: pose(0.0, 0.0, 0.0),
        thickness,
        scale_invariant: false,
        points: points.into_iter().map(|p| pt(p, z)).collect(),
        color: color(c),
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

fn segments(segs: &[Seg], thickness: f64, c: [f64; 4], z: f64) -> Line {
    line(2, segs.iter().flat_map(|s| [s[0], s[1]]), thickness, c, z)
}

fn disc(center: [f64; 2], radius: f64, c: [f64; 4], z: f64) -> Cylinder {
    Cylinder {
        pose: pose(center[0], center[1], z),
        size: Vector3 { x: 2.0 * radius, y: 2.0 * radius, z: 0.01 },
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: color(c),
    }
}

fn sphere(center: [f64; 2], diameter: f64, c: [f64; 4], z: f64) -> Cube {
    Cube {
        pose: pose(center[0], center[1], z),
        size: Vector3 { x: diameter, y: diameter, z: diameter },
        color: color(c),
    }
}

fn entity(iteration: u64, id: String) -> SceneEntity {
    let ns = iteration_time_ns(iteration);
    SceneEntity {
        timestamp: Time { sec: ns / 1_000_000_000, nsec: ns % 1_000_000_000 },
        frame_id: "world",
        id,
        lifetime: Time::default(),
        frame_locked: false,
        metadata: Vec::new(),
        arrows: Vec::new(),
        cubes: Vec::new(),
        spheres: Vec::new(),
        cylinders: Vec::new(),
        lines: Vec::new(),
        triangles: Vec::new(),
        texts: Vec::new(),
        models: Vec::new(),
    }
}

/// The scene update that draws the static world (bounds, obstacles, start, goal region).
pub fn world_update(map: &Map) -> SceneUpdate {
    let b = map.bounds;
    let mut obstacles = entity(0, "world/obstacles".into());
    obstacles.lines.push(line(
        1,
        [b.min, [b.max[0], b.min[1]], b.max, [b.min[0], b.max[1]]],
        0.03,
        palette::BOUNDS,
        0.0,
    ));
    for o in &map.obstacles {
        match o {
            Obstacle::Circle { center, radius } => {
                obstacles.cylinders.push(disc(*center, *radius, palette::OBSTACLE, 0.0))
            }
            Obstacle::Rect { min, max } => obstacles.cubes.push(Cube {
                pose: pose((min[0] + max[0]) / 2.0, (min[1] + max[1]) / 2.0, 0.0),
                size: Vector3 { x: max[0] - min[0], y: max[1] - min[1], z: 0.01 },
                color: color(palette::OBSTACLE),
            }),
            Obstacle::Polygon { points } => {
                obstacles.lines.push(line(1, points.iter().copied(), 0.05, palette::OBSTACLE, 0.0))
            }
            Obstacle::Segment { a, b } => obstacles.lines.push(line(0, [*a, *b], 0.05, palette::OBSTACLE, 0.0)),
        }
    }
    let view = crate::view::View::new(&map.robot);
    let (s, g) = (view.point(&map.start), view.point(&map.goal));
    let mut start = entity(0, "world/start".into());
    start.spheres.push(sphere(s, 0.2, palette::START, 0.05));
    let mut goal = entity(0, "world/goal".into());
    if !matches!(map.robot, crate::map::RobotSpec::Arm(_)) {
        goal.cylinders.push(disc(g, map.goal_tolerance, palette::GOAL, 0.005));
    }
    goal.spheres.push(sphere(g, 0.12, palette::GOAL, 0.05));
    if view.has_body() {
        let kind = if view.outline_closed() { 1 } else { 0 };
        start.lines.push(line(kind, view.outline(&map.start), 0.04, palette::START, 0.05));
        goal.lines.push(line(kind, view.outline(&map.goal), 0.04, palette::GOAL, 0.05));
    }
    SceneUpdate { deletions: Vec::new(), entities: vec![obstacles, start, goal] }
}

/// The scene update for one iteration's frame: changed chunks and the highlights.
pub fn frame_update(f: &Frame) -> SceneUpdate {
    let it = f.iteration;
    let mut entities = Vec::new();
    for c in &f.tree {
        // Edges only: a sphere per node would multiply the scene's size for little gain.
        let mut e = entity(it, format!("tree/chunk_{:05}", c.index));
        e.lines.push(segments(&c.segments, 0.02, palette::TREE, 0.01));
        if !c.goal_segments.is_empty() {
            e.lines.push(segments(&c.goal_segments, 0.02, palette::GOAL_TREE, 0.01));
        }
        entities.push(e);
    }
    if let Some(c) = &f.fresh {
        // The tree's newest edges, not yet in their chunk's entity.
        let mut e = entity(it, "tree/fresh".into());
        e.lines.push(segments(&c.segments, 0.02, palette::TREE, 0.01));
        if !c.goal_segments.is_empty() {
            e.lines.push(segments(&c.goal_segments, 0.02, palette::GOAL_TREE, 0.01));
        }
        entities.push(e);
    }
    for c in &f.rejected {
        let mut e = entity(it, format!("rejected/chunk_{:05}", c.index));
        e.lines.push(segments(&c.segments, 0.015, palette::REJECTED, 0.008));
        entities.push(e);
    }
    if let Some(c) = &f.rejected_fresh {
        let mut e = entity(it, "rejected/fresh".into());
        e.lines.push(segments(&c.segments, 0.015, palette::REJECTED, 0.008));
        entities.push(e);
    }
    // The current iteration's highlights replace the previous ones (same id).
    let mut current = entity(it, "current".into());
    if let Some((p, _)) = f.sample {
        current.spheres.push(sphere(p, 0.14, palette::SAMPLE, 0.04));
    }
    if let Some(p) = f.nearest {
        current.spheres.push(sphere(p, 0.14, palette::NEAREST, 0.04));
    }
    for p in &f.sampler_rejects {
        current.spheres.push(sphere(*p, 0.07, palette::SAMPLER_REJECT, 0.04));
    }
    if let Some(s) = f.steer {
        current.lines.push(segments(&[s], 0.03, palette::SAMPLE, 0.03));
    }
    for seg in &f.rewired_now {
        current.lines.push(segments(&[*seg], 0.04, palette::REWIRED, 0.036));
    }
    for (seg, contact) in &f.rejected_now {
        current.lines.push(segments(&[*seg], 0.04, palette::REJECTED_NOW, 0.035));
        if let Some(c) = contact {
            current.spheres.push(sphere(*c, 0.1, palette::REJECTED_NOW, 0.045));
        }
    }
    entities.push(current);
    for c in &f.roadmap {
        let mut e = entity(it, format!("roadmap/chunk_{:05}", c.index));
        e.lines.push(segments(&c.segments, 0.015, palette::TREE, 0.01));
        entities.push(e);
    }
    for (q, path) in &f.query_paths {
        let mut e = entity(it, format!("query/{q:03}"));
        e.lines.push(line(0, path.iter().copied(), 0.05, palette::QUERY, 0.06));
        entities.push(e);
    }
    for c in &f.expanded {
        let mut e = entity(it, format!("expanded/chunk_{:05}", c.index));
        for p in &c.points {
            e.cubes.push(Cube {
                pose: pose(p[0], p[1], 0.004),
                size: Vector3 { x: c.cell, y: c.cell, z: 0.005 },
                color: color(palette::EXPANDED),
            });
        }
        entities.push(e);
    }
    if let Some(ring) = &f.ellipse {
        let mut e = entity(it, "informed".into());
        e.lines.push(line(1, ring.iter().copied(), 0.025, palette::INFORMED, 0.02));
        entities.push(e);
    }
    if let Some(path) = &f.path {
        let mut e = entity(it, "path".into());
        e.lines.push(line(0, path.iter().copied(), 0.06, palette::PATH, 0.06));
        entities.push(e);
    }
    // The robot at this iteration's nearest node and steered state (one entity, replaced each
    // iteration), and its ghosts along the final path.
    if !f.robot_now.is_empty() {
        let mut e = entity(it, "robot/current".into());
        for (k, (outline, closed)) in f.robot_now.iter().enumerate() {
            let c = if k == 0 { palette::NEAREST } else { palette::SAMPLE };
            e.lines.push(line(u8::from(*closed), outline.iter().copied(), 0.03, c, 0.05));
        }
        entities.push(e);
    }
    if !f.ghosts.is_empty() {
        let mut e = entity(it, "robot/ghosts".into());
        for (outline, closed) in &f.ghosts {
            e.lines.push(line(u8::from(*closed), outline.iter().copied(), 0.025, palette::PATH, 0.055));
        }
        entities.push(e);
    }
    SceneUpdate { deletions: Vec::new(), entities }
}

fn timed_entity(t: u64, id: &str) -> SceneEntity {
    let mut e = entity(0, id.into());
    e.timestamp = Time { sec: t / 1_000_000_000, nsec: t % 1_000_000_000 };
    e
}

/// The scene update for one replanning cycle at log time `t`: the moving obstacles where it saw
/// them (outlines), the robot, the path it follows and the stale check's contact.
pub fn replan_update(
    t: u64,
    moving: &[(Obstacle, [f64; 2])],
    robot: [f64; 2],
    path: &[[f64; 2]],
    contact: Option<[f64; 2]>,
) -> SceneUpdate {
    let mut e = timed_entity(t, "replan");
    for (o, d) in moving {
        match o.translated(*d) {
            Obstacle::Circle { center, radius } => e.cylinders.push(disc(center, radius, palette::MOVING, 0.02)),
            Obstacle::Rect { min, max } => e.cubes.push(Cube {
                pose: pose((min[0] + max[0]) / 2.0, (min[1] + max[1]) / 2.0, 0.02),
                size: Vector3 { x: max[0] - min[0], y: max[1] - min[1], z: 0.01 },
                color: color(palette::MOVING),
            }),
            Obstacle::Polygon { points } => e.lines.push(line(1, points, 0.05, palette::MOVING, 0.02)),
            Obstacle::Segment { a, b } => e.lines.push(line(0, [a, b], 0.05, palette::MOVING, 0.02)),
        }
    }
    e.spheres.push(sphere(robot, 0.25, palette::ROBOT, 0.1));
    if path.len() >= 2 {
        e.lines.push(line(0, path.iter().copied(), 0.05, palette::ROBOT, 0.08));
    }
    if let Some(c) = contact {
        e.spheres.push(sphere(c, 0.15, palette::REJECTED_NOW, 0.09));
    }
    SceneUpdate { deletions: Vec::new(), entities: vec![e] }
}

/// The collisions so far (`[replanning, without replanning]`) at log time `t`.
pub fn collisions_update(t: u64, collisions: &[Vec<[f64; 2]>; 2]) -> SceneUpdate {
    let mut e = timed_entity(t, "replan/collisions");
    for (k, points) in collisions.iter().enumerate() {
        let mut c = palette::COLLISION;
        if k == 1 {
            c[3] = 0.45;
        }
        for p in points {
            e.spheres.push(sphere(*p, 0.35, c, 0.12));
        }
    }
    SceneUpdate { deletions: Vec::new(), entities: vec![e] }
}

/// The scene update for one shortcut step: the path so far and the attempted segment.
pub fn shortcut_update(iteration: u64, v: &ShortcutView) -> SceneUpdate {
    let mut e = entity(0, "shortcut".into());
    let ns = shortcut_time_ns(iteration, v.step);
    e.timestamp = Time { sec: ns / 1_000_000_000, nsec: ns % 1_000_000_000 };
    e.lines.push(line(0, v.path.iter().copied(), 0.05, palette::SHORTCUT, 0.07));
    if let Some((seg, outcome)) = v.attempt {
        let c = match outcome {
            ShortcutOutcome::Accepted => palette::PATH,
            ShortcutOutcome::Adjacent => palette::ADJACENT,
            ShortcutOutcome::Collision => palette::REJECTED_NOW,
        };
        e.lines.push(segments(&[seg], 0.035, c, 0.075));
    }
    SceneUpdate { deletions: Vec::new(), entities: vec![e] }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{ChaChaSource, PlannerRng};

    use crate::proto::test_values::edge_f64 as value;

    fn random_line(rng: &mut ChaChaSource) -> Line {
        let n = match rng.below(4) {
            0 => rng.below(3),
            _ => rng.below(200),
        } as usize;
        let v3 = |rng: &mut ChaChaSource| Vector3 { x: value(rng), y: value(rng), z: value(rng) };
        let mut l = line(rng.below(3) as u8, [], value(rng), [value(rng), value(rng), value(rng), value(rng)], 0.0);
        l.pose.position = v3(rng);
        l.pose.orientation = Quaternion { x: value(rng), y: value(rng), z: value(rng), w: value(rng) };
        l.scale_invariant = rng.below(2) == 0;
        l.points = (0..n).map(|_| v3(rng)).collect();
        l
    }

    #[test]
    fn hand_encoded_lines_are_the_serde_encoders_bytes() {
        #[derive(Serialize)]
        struct Reference<'a> {
            line: LineFields<'a>,
            lines: Vec<LineFields<'a>>,
        }
        #[derive(Serialize)]
        struct Fast<'a> {
            line: &'a Line,
            lines: &'a [Line],
        }
        let mut rng = ChaChaSource::new(7);
        for _ in 0..300 {
            let lines: Vec<Line> = (0..rng.below(4) + 1).map(|_| random_line(&mut rng)).collect();
            let reference = Reference { line: lines[0].fields(), lines: lines.iter().map(Line::fields).collect() };
            let (mut want, mut got) = (Vec::new(), Vec::new());
            crate::proto::encode(&reference, &mut want).unwrap();
            crate::proto::encode(&Fast { line: &lines[0], lines: &lines }, &mut got).unwrap();
            assert_eq!(got, want, "{lines:?}");
            // JSON is serde's, as before.
            assert_eq!(serde_json::to_string(&lines[0]).unwrap(), serde_json::to_string(&lines[0].fields()).unwrap());
        }
    }
}
