//! The world and the tree at one iteration, as a picture: what `render` and `animate` draw.

use super::colour;
use super::svg::{css, Svg};
use crate::analyze::region::{Heatmap, HeatmapKind};
use crate::analyze::voronoi;
use crate::analyze::Snapshot;
use crate::format::palette;
use crate::map::{Map, Obstacle};

/// Layers that can be switched on and off.
#[derive(Debug, Clone, PartialEq)]
pub struct Layers {
    /// Obstacles, bounds, start and goal.
    pub world: bool,
    /// Tree edges and nodes.
    pub tree: bool,
    /// Rejected edges so far (faint) and this iteration's (bright).
    pub rejected: bool,
    /// Every sample so far, as small dots.
    pub samples: bool,
    /// This iteration's sample, nearest node and steer, highlighted.
    pub current: bool,
    /// The path once found.
    pub path: bool,
    /// The shortcut path, after the run.
    pub shortcut: bool,
    /// The Voronoi diagram of the tree's nodes, cells shaded by area.
    pub voronoi: bool,
    /// A heatmap underlay.
    pub heatmap: Option<HeatmapKind>,
    /// The legend and the caption.
    pub legend: bool,
}

impl Default for Layers {
    fn default() -> Self {
        Layers {
            world: true,
            tree: true,
            rejected: true,
            samples: false,
            current: true,
            path: true,
            shortcut: true,
            voronoi: false,
            heatmap: None,
            legend: true,
        }
    }
}

/// At most this many cycles' obstacle outlines are drawn (evenly spaced, the last included).
const MAX_DRAWN_CYCLES: usize = 48;

/// `rrtrace replan` over the first plan: the moving obstacles where the cycles saw them (faint
/// to solid in time), each new path (thin), the robot's way (through the cycles' positions),
/// the stale checks' contacts, and the collisions (rings: the robot that never replans).
fn draw_replanning(
    svg: &mut Svg,
    snap: &Snapshot,
    map: &Map,
    px: &dyn Fn([f64; 2]) -> [f64; 2],
    lw: &dyn Fn(f64) -> f64,
) {
    let cycles = &snap.replan_cycles;
    let n = cycles.len();
    let every = n.div_ceil(MAX_DRAWN_CYCLES).max(1);
    for (k, c) in cycles.iter().enumerate() {
        if k % every != 0 && k + 1 != n {
            continue;
        }
        let mut colour = palette::MOVING;
        colour[3] = 0.12 + 0.75 * (k + 1) as f64 / n as f64;
        for pose in &c.obstacles {
            let Some(o) = map.obstacles.get(pose.obstacle as usize) else { continue };
            match o.translated(pose.offset) {
                Obstacle::Circle { center, radius } => {
                    let r = px([center[0] + radius, center[1]])[0] - px(center)[0];
                    svg.circle(px(center), r, "none", &css(colour), lw(1.2));
                }
                Obstacle::Rect { min, max } => {
                    svg.rect(px([min[0], max[1]]), px([max[0], min[1]]), "none", &css(colour), lw(1.2))
                }
                Obstacle::Polygon { points } => {
                    let pts: Vec<[f64; 2]> = points.iter().map(|&p| px(p)).collect();
                    svg.poly(&pts, true, "none", &css(colour), lw(1.2));
                }
                Obstacle::Segment { a, b } => svg.line(px(a), px(b), &css(colour), lw(1.2)),
            }
        }
    }
    let mut faint = palette::ROBOT;
    faint[3] = 0.3;
    for c in cycles.iter().filter(|c| c.cycle > 0 && c.action != crate::event::ReplanAction::Keep) {
        if c.path.len() >= 2 {
            let pts: Vec<[f64; 2]> = c.path.iter().map(|q| px([q[0], q.get(1).copied().unwrap_or(0.0)])).collect();
            svg.poly(&pts, false, "none", &css(faint), lw(1.0));
        }
    }
    let mut way: Vec<[f64; 2]> =
        cycles.iter().map(|c| px([c.robot[0], c.robot.get(1).copied().unwrap_or(0.0)])).collect();
    if let (Some(end), Some(last)) = (&snap.replan_end, cycles.last()) {
        // The robot ends where its last path ends when it reached the goal.
        if end.reached {
            way.extend(last.path.last().map(|q| px([q[0], q.get(1).copied().unwrap_or(0.0)])));
        }
    }
    svg.poly(&way, false, "none", &css(palette::ROBOT), lw(2.6));
    for c in cycles {
        if let Some(p) = c.contact {
            svg.circle(px(p), lw(3.0), "none", &css(palette::REJECTED_NOW), lw(1.2));
        }
    }
    for (p, baseline) in &snap.collisions {
        if *baseline {
            svg.circle(px(*p), lw(6.0), "none", &css(palette::COLLISION), lw(2.0));
        } else {
            svg.circle(px(*p), lw(5.0), &css(palette::COLLISION), "none", 0.0);
        }
    }
}

/// Picture size and layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Width of the world area in pixels (the height follows the bounds' aspect ratio).
    pub width: u32,
    /// Margin around the world, pixels.
    pub margin: u32,
    /// Heatmap cells across the width.
    pub heatmap_cells: usize,
    /// The part of the world drawn (`None`: the map's bounds): a zoom for a bug report.
    pub view: Option<crate::map::Bounds>,
}

impl Default for Frame {
    fn default() -> Self {
        Frame { width: 800, margin: 24, heatmap_cells: 40, view: None }
    }
}

/// The tallest world area drawn, pixels.
const MAX_HEIGHT: f64 = 8192.0;

/// Start-tree and goal-tree colours (bidirectional planners draw the second tree in orange).
const TREE_COLORS: [[f64; 4]; 2] = [palette::TREE, palette::GOAL_TREE];

/// Trees with more nodes than this are drawn as batched paths without node dots.
const LARGE_TREE: usize = 20_000;

/// Draws `snap` over `map`, with `caption` (one or more lines) above the legend.
pub fn draw(map: &Map, snap: &Snapshot, layers: &Layers, frame: &Frame, caption: &str) -> Svg {
    let b = frame.view.unwrap_or(map.bounds);
    let (bw, bh) = (b.max[0] - b.min[0], b.max[1] - b.min[1]);
    // Lines keep the width they have in the whole map's picture when zoomed in.
    let map_scale = (frame.width as f64 / (map.bounds.max[0] - map.bounds.min[0]))
        .min(MAX_HEIGHT / (map.bounds.max[1] - map.bounds.min[1]));
    // The height follows the bounds' aspect ratio, but never past MAX_HEIGHT pixels (a map's
    // bounds come from the file: a 1 x 10^6 map must not make a gigapixel picture).
    let scale = (frame.width as f64 / bw).min(MAX_HEIGHT / bh);
    let m = frame.margin as f64;
    let caption_lines = caption.lines().count().max(1) as f64;
    let heat = layers.heatmap.map(|kind| heatmap(snap, kind, &map.bounds, frame.heatmap_cells));
    let scale_h = if heat.is_some() { colour::SCALE_BAR_HEIGHT } else { 0.0 };
    let legend_h = if layers.legend { 68.0 + 16.0 * caption_lines + scale_h } else { 0.0 };
    let (w, h) = ((bw * scale).max(1.0) + 2.0 * m, bh * scale + 2.0 * m + legend_h);
    let mut svg = Svg::new(w.round() as u32, h.round() as u32);
    let k = scale.min(map_scale) / 40.0; // line widths grow with the picture
    let pen = Pen { b, m, scale, k };
    let px = |p: [f64; 2]| pen.px(p);
    let lw = |x: f64| pen.lw(x);

    draw_ground(&mut svg, map, snap, layers, heat.as_ref(), pen);
    draw_tree(&mut svg, snap, layers, pen);
    // An arm's path and shortcut are the end effector's true curve (its waypoints' chords cross
    // walls the arm never crosses); every other robot's local paths are straight.
    let drawn_path = |drawn: &[[f64; 2]], states: &[Vec<f64>]| -> Vec<[f64; 2]> {
        if matches!(map.robot, crate::map::RobotSpec::Arm(_)) && states.len() >= 2 {
            let mut pts = vec![snap.view.point(&states[0])];
            for w in states.windows(2) {
                pts.extend(snap.view.curve(&w[0], &w[1], 24).into_iter().skip(1));
            }
            pts
        } else {
            drawn.to_vec()
        }
    };
    if layers.path && snap.path.len() >= 2 {
        let pts: Vec<[f64; 2]> = drawn_path(&snap.path, &snap.path_states).into_iter().map(px).collect();
        svg.poly(&pts, false, "none", &css(palette::PATH), lw(3.6));
    }
    if layers.shortcut && snap.shortcut.len() >= 2 {
        let pts: Vec<[f64; 2]> = drawn_path(&snap.shortcut, &snap.shortcut_states).into_iter().map(px).collect();
        svg.poly(&pts, false, "none", &css(palette::SHORTCUT), lw(2.6));
    }
    if layers.shortcut && snap.timed_path.len() >= 2 {
        let pts: Vec<[f64; 2]> = snap.timed_path.iter().map(|&p| px(p)).collect();
        svg.poly(&pts, false, "none", &css(palette::TIMED), lw(1.8));
    }
    if layers.path && !snap.replan_cycles.is_empty() {
        draw_replanning(&mut svg, snap, map, &px, &lw);
    }
    if layers.current {
        let cur = &snap.current;
        if let (Some(n), Some(s)) = (cur.nearest.and_then(|n| snap.node(n)), cur.sample) {
            svg.line(px(n.at), px(s), &css([0.6, 0.2, 0.9, 0.6]), lw(1.0));
        }
        if let Some((a, to, contact)) = cur.rejected {
            if cur.rejected_curve.is_empty() {
                svg.line(px(a), px(to), &css(palette::REJECTED_NOW), lw(2.2));
            } else {
                let pts: Vec<[f64; 2]> = std::iter::once(a).chain(cur.rejected_curve.iter().copied()).map(px).collect();
                svg.poly(&pts, false, "none", &css(palette::REJECTED_NOW), lw(2.2));
            }
            if let Some(c) = contact {
                svg.circle(px(c), lw(3.5), "none", &css(palette::REJECTED_NOW), lw(1.4));
            }
        }
        if let (Some((r, near)), Some(s)) = (&cur.near, cur.steer) {
            svg.circle(px(s), r * scale, "none", &css(palette::NEAREST), lw(1.0));
            for n in near.iter().filter_map(|&k| snap.node(k)) {
                svg.circle(px(n.at), lw(3.0), "none", &css([0.6, 0.2, 0.9, 0.7]), lw(1.0));
            }
        }
        for n in cur.rewired.iter().filter_map(|&k| snap.node(k)) {
            if let Some(p) = n.parent.and_then(|p| snap.node(p)) {
                svg.line(px(p.at), px(n.at), &css(palette::REWIRED), lw(2.4));
            }
        }
        if let Some(n) = cur.nearest.and_then(|n| snap.node(n)) {
            svg.circle(px(n.at), lw(4.0), "none", &css(palette::NEAREST), lw(1.8));
        }
        if let Some(s) = cur.steer {
            svg.circle(px(s), lw(3.0), &css(palette::PATH), "#114411", lw(0.6));
        }
        // The sampler's rejected tries of this iteration, then the sample they led to.
        for p in &cur.sampler_rejects {
            let (q, d) = (px(*p), lw(2.2));
            svg.line([q[0] - d, q[1] - d], [q[0] + d, q[1] + d], &css(palette::SAMPLER_REJECT), lw(1.0));
            svg.line([q[0] - d, q[1] + d], [q[0] + d, q[1] - d], &css(palette::SAMPLER_REJECT), lw(1.0));
        }
        if let Some(s) = cur.sample {
            svg.circle(px(s), lw(3.2), &css(palette::SAMPLE), "#6b4d00", lw(0.8));
        }
    }
    // Edges that tunnel through an obstacle (found by re-checking with the certified checker).
    for (seg, crossing) in &snap.tunnels {
        svg.line(px(seg[0]), px(seg[1]), &css(palette::TUNNEL), lw(3.2));
        svg.circle(px(*crossing), lw(5.0), "none", &css(palette::TUNNEL), lw(2.0));
    }
    // Path segments the certified check rejects (a run whose own check was not certified).
    if layers.path {
        for (seg, contact) in &snap.path_collisions {
            svg.line(px(seg[0]), px(seg[1]), &css(palette::PATH_COLLIDES), lw(3.6));
            if let Some(c) = contact {
                svg.circle(px(*c), lw(5.5), "none", &css(palette::PATH_COLLIDES), lw(2.2));
            }
        }
    }
    // The robot itself (disk, footprint, arm): ghosts along the path, the robot at this
    // iteration's nearest node and new state, and at start and goal.
    let view = &snap.view;
    let outline = |svg: &mut Svg, pts: &[[f64; 2]], fill: &str, stroke: &str, width: f64| {
        if pts.len() >= 2 {
            let p: Vec<[f64; 2]> = pts.iter().map(|&q| px(q)).collect();
            svg.poly(&p, view.outline_closed(), if view.outline_closed() { fill } else { "none" }, stroke, width);
            if !view.outline_closed() {
                for q in &p {
                    svg.circle(*q, lw(1.8), stroke, "none", 0.0);
                }
            }
        }
    };
    if view.has_body() {
        // The footprint where a colliding path segment or a tunnelling edge first touches.
        let mut hit = palette::TUNNEL;
        hit[3] = 0.25;
        for q in &snap.collision_poses {
            outline(&mut svg, &view.outline(q), &css(hit), &css(palette::TUNNEL), lw(1.8));
        }
        if layers.path {
            for g in snap.ghosts(24) {
                outline(&mut svg, &g, "rgba(40,140,60,0.12)", "rgba(20,120,50,0.85)", lw(1.3));
            }
        }
        if layers.current {
            if let Some(n) = snap.current.nearest {
                outline(&mut svg, &snap.outline_at(n), "rgba(120,40,200,0.12)", &css(palette::NEAREST), lw(1.4));
            }
            if let Some(q) = snap.current.added.and_then(|n| snap.node_state(n)) {
                outline(&mut svg, &view.outline(q), "rgba(40,160,60,0.15)", &css(palette::PATH), lw(1.4));
            } else if let Some(q) = &snap.steer_state {
                outline(&mut svg, &view.outline(q), "none", &css(palette::REJECTED_NOW), lw(1.4));
            }
        }
    }
    if layers.world {
        if view.has_body() {
            outline(&mut svg, &view.outline(&map.start), "rgba(40,90,220,0.25)", &css(palette::START), lw(2.0));
            outline(&mut svg, &view.outline(&map.goal), "rgba(230,120,20,0.25)", &css(palette::GOAL), lw(2.0));
        }
        let (start, goal) = (view.point(&map.start), view.point(&map.goal));
        svg.circle(px(start), lw(5.0), &css(palette::START), "white", lw(1.0));
        if !matches!(map.robot, crate::map::RobotSpec::Arm(_)) {
            // The goal tolerance is a distance in the space's metric: a disc in the plane only
            // for a point or disk robot (and SE(2) positions at zero turn).
            svg.circle(px(goal), (map.goal_tolerance * scale).max(lw(5.0)), &css(palette::GOAL), "none", 0.0);
        }
        svg.circle(px(goal), lw(2.5), &css([0.8, 0.35, 0.0, 1.0]), "none", 0.0);
    }
    if frame.view.is_some() {
        // A zoom: what lies outside the view is covered, then the view is framed.
        let (x1, y1) = (m + bw * scale, m + bh * scale);
        for (lo, hi) in [([0.0, 0.0], [w, m]), ([0.0, y1], [w, h]), ([0.0, 0.0], [m, y1]), ([x1, 0.0], [w, y1])] {
            svg.rect(lo, hi, "white", "none", 0.0);
        }
        svg.rect([m, m], [x1, y1], "none", "#555", 1.0);
    }
    if layers.legend {
        legend(&mut svg, layers, snap, [m, h - legend_h + 8.0], w - 2.0 * m, caption);
        if let (Some(hm), Some(kind)) = (&heat, layers.heatmap) {
            let what = match kind {
                HeatmapKind::Samples => "samples",
                HeatmapKind::Rejections => "rejected edges (where they touched)",
                HeatmapKind::Nodes => "tree nodes",
            };
            let title = format!("{what} per cell ({} x {} cells)", hm.cols, hm.rows);
            let width = (w - 2.0 * m).clamp(120.0, 360.0);
            colour::scale_bar(
                &mut svg,
                [m, h - scale_h - 4.0],
                width,
                colour::Scale::SqrtCounts,
                hm.max() as f64,
                &title,
            );
        }
    }
    svg
}

/// The heatmap layer's counts: `cells` across the bounds, square-ish cells.
fn heatmap(snap: &Snapshot, kind: HeatmapKind, b: &crate::map::Bounds, cells: usize) -> Heatmap {
    let (bw, bh) = (b.max[0] - b.min[0], b.max[1] - b.min[1]);
    let points: Vec<[f64; 2]> = match kind {
        HeatmapKind::Samples => snap.samples.iter().map(|s| s.0).collect(),
        HeatmapKind::Rejections => snap.rejected.iter().map(|r| r.2.unwrap_or(r.1)).collect(),
        HeatmapKind::Nodes => snap.live_positions(),
    };
    let cols = cells.max(1);
    let rows = ((cols as f64) * bh / bw).round().clamp(1.0, 4096.0) as usize;
    Heatmap::from_points(points, b, cols, rows)
}

fn legend(svg: &mut Svg, layers: &Layers, snap: &Snapshot, at: [f64; 2], width: f64, caption: &str) {
    let snap_has_goal_tree = snap.nodes().any(|n| n.tree == 1);
    let snap_has_rewires = !snap.current.rewired.is_empty();
    let mut items: Vec<(&str, String, &str)> = Vec::new(); // (label, colour, glyph)
    if layers.world {
        items.push(("obstacle", css(palette::OBSTACLE), "box"));
        items.push(("start", css(palette::START), "dot"));
        items.push(("goal region", css(palette::GOAL), "dot"));
    }
    if layers.tree {
        items.push(("tree", css(palette::TREE), "line"));
        if snap_has_goal_tree {
            items.push(("goal tree", css(palette::GOAL_TREE), "line"));
        }
    }
    if layers.path && snap.query_paths.len() > 1 {
        items.push(("other queries", css(palette::QUERY), "line"));
    }
    if layers.tree && snap.grid_resolution.is_some() {
        items.push(("expanded cell", css(palette::EXPANDED), "box"));
    }
    if layers.path && snap.ellipse.is_some() {
        items.push(("informed set", css(palette::INFORMED), "ring"));
    }
    if layers.current && snap.current.near.is_some() {
        items.push(("near set", css(palette::NEAREST), "ring"));
    }
    if layers.current && snap_has_rewires {
        items.push(("rewired", css(palette::REWIRED), "line"));
    }
    if !snap.tunnels.is_empty() {
        items.push(("tunnels through an obstacle", css(palette::TUNNEL), "line"));
    }
    if layers.path && !snap.path_collisions.is_empty() {
        items.push(("path collides (certified re-check)", css(palette::PATH_COLLIDES), "line"));
    }
    if (layers.current && !snap.current.sampler_rejects.is_empty())
        || (layers.samples && !snap.sampler_rejects.is_empty())
    {
        items.push(("rejected sampler try", css(palette::SAMPLER_REJECT), "dot"));
    }
    if layers.rejected {
        items.push(("rejected edge", css(palette::REJECTED_NOW), "line"));
    }
    if layers.current {
        items.push(("sample", css(palette::SAMPLE), "dot"));
        items.push(("nearest", css(palette::NEAREST), "ring"));
        items.push(("steer", css(palette::PATH), "dot"));
    }
    if layers.path {
        items.push(("path", css(palette::PATH), "line"));
    }
    if layers.shortcut {
        items.push(("shortcut", css(palette::SHORTCUT), "line"));
        if !snap.timed_path.is_empty() {
            items.push(("smoothed, timed", css(palette::TIMED), "line"));
        }
    }
    if layers.path && !snap.replan_cycles.is_empty() {
        items.push(("moving obstacle (faint: earlier)", css(palette::MOVING), "box"));
        items.push(("robot's way, replanning", css(palette::ROBOT), "line"));
        items.push(("stale path's contact", css(palette::REJECTED_NOW), "ring"));
        if snap.collisions.iter().any(|c| !c.1) {
            items.push(("collision", css(palette::COLLISION), "dot"));
        }
        if snap.collisions.iter().any(|c| c.1) {
            items.push(("collision without replanning", css(palette::COLLISION), "ring"));
        }
    }
    if layers.voronoi {
        items.push(("Voronoi cell (darker = larger)", css([0.55, 0.35, 0.85, 0.45]), "box"));
    }
    if let Some(k) = layers.heatmap {
        let label = match k {
            HeatmapKind::Samples => "sample density",
            HeatmapKind::Rejections => "rejection density",
            HeatmapKind::Nodes => "node density",
        };
        items.push((label, css([1.0, 0.3, 0.05, 0.7]), "box"));
    }
    let mut y = at[1] + 12.0;
    for line in caption.lines() {
        // Shrink a long line to the picture's width (about 0.58 em per character).
        let size = (width / (0.58 * line.chars().count().max(1) as f64)).clamp(8.0, 13.0);
        svg.text([at[0], y], size, "start", "#222", line);
        y += 16.0;
    }
    let (mut x, mut y) = (at[0], y + 8.0);
    for (label, colour, glyph) in items {
        let item_w = 30.0 + 6.8 * label.len() as f64;
        if x + item_w > at[0] + width {
            x = at[0];
            y += 18.0;
        }
        match glyph {
            "box" => svg.rect([x, y - 9.0], [x + 14.0, y + 3.0], &colour, "none", 0.0),
            "line" => svg.line([x, y - 3.0], [x + 16.0, y - 3.0], &colour, 3.0),
            "ring" => svg.circle([x + 7.0, y - 3.0], 5.0, "none", &colour, 2.0),
            _ => svg.circle([x + 7.0, y - 3.0], 5.0, &colour, "none", 0.0),
        }
        svg.text([x + 21.0, y + 1.0], 12.0, "start", "#333", label);
        x += item_w;
    }
}

/// World to picture: the bounds, the margin and the scale, and line widths that grow with it.
#[derive(Debug, Clone, Copy)]
struct Pen {
    b: crate::map::Bounds,
    m: f64,
    scale: f64,
    k: f64,
}

impl Pen {
    /// The pixel of world point `p` (y up in the world, down in the picture).
    fn px(&self, p: [f64; 2]) -> [f64; 2] {
        [self.m + (p[0] - self.b.min[0]) * self.scale, self.m + (self.b.max[1] - p[1]) * self.scale]
    }
    /// A line width of `x` at the picture's scale, never thinner than 0.6 px.
    fn lw(&self, x: f64) -> f64 {
        (x * self.k).max(0.6)
    }
}

/// Fills obstacle `o` (world coordinates through `px`, `scale` pixels a unit; a segment as a
/// line `segment_width` wide).
pub(crate) fn draw_obstacle(
    svg: &mut Svg,
    o: &Obstacle,
    px: &dyn Fn([f64; 2]) -> [f64; 2],
    scale: f64,
    fill: &str,
    segment_width: f64,
) {
    match o {
        Obstacle::Circle { center, radius } => svg.circle(px(*center), radius * scale, fill, "none", 0.0),
        Obstacle::Rect { min, max } => svg.rect(px([min[0], max[1]]), px([max[0], min[1]]), fill, "none", 0.0),
        Obstacle::Polygon { points } => {
            let pts: Vec<[f64; 2]> = points.iter().map(|&p| px(p)).collect();
            svg.poly(&pts, true, fill, "none", 0.0);
        }
        Obstacle::Segment { a, b } => svg.line(px(*a), px(*b), fill, segment_width),
    }
}

/// Under the tree: Voronoi cells, the world, the heatmap, the informed ellipse, samples and
/// rejected edges.
fn draw_ground(svg: &mut Svg, map: &Map, snap: &Snapshot, layers: &Layers, heat: Option<&Heatmap>, pen: Pen) {
    let (b, scale) = (map.bounds, pen.scale);
    let (bw, bh) = (b.max[0] - b.min[0], b.max[1] - b.min[1]);
    let px = |p: [f64; 2]| pen.px(p);
    let lw = |x: f64| pen.lw(x);
    if layers.voronoi && snap.node_count() > 0 {
        let sites = snap.live_positions();
        let area = bw * bh;
        let cells = voronoi::cells(&sites, &b);
        let max_share = cells.iter().map(|c| voronoi::signed_area(c).abs() / area).fold(0.0, f64::max).max(1e-12);
        for c in &cells {
            if c.len() < 3 {
                continue;
            }
            let t = (voronoi::signed_area(c).abs() / area / max_share).sqrt();
            let pts: Vec<[f64; 2]> = c.iter().map(|&p| px(p)).collect();
            svg.poly(&pts, true, &css([0.55, 0.35, 0.85, 0.05 + 0.45 * t]), &css([0.45, 0.3, 0.7, 0.55]), lw(0.6));
        }
    }
    if layers.world {
        svg.rect(px([b.min[0], b.max[1]]), px([b.max[0], b.min[1]]), "none", &css(palette::BOUNDS), lw(1.2));
        let fill = css(palette::OBSTACLE);
        for o in &map.obstacles {
            draw_obstacle(svg, o, &px, scale, &fill, lw(2.5));
        }
    }
    // Over the obstacles: rejections sit on their borders, and samples inside them count too.
    if let Some(hm) = heat {
        let (cols, rows) = (hm.cols, hm.rows);
        let max = hm.max().max(1) as f64;
        let (cw, ch) = (bw / cols as f64, bh / rows as f64);
        for r in 0..rows {
            for c in 0..cols {
                let n = hm.counts[r * cols + c];
                if n == 0 {
                    continue;
                }
                let lo = [b.min[0] + c as f64 * cw, b.min[1] + (r + 1) as f64 * ch];
                let hi = [b.min[0] + (c + 1) as f64 * cw, b.min[1] + r as f64 * ch];
                // Yellow (few) to deep red (many): the legend's colour scale.
                svg.rect(px(lo), px(hi), &css(colour::sequential((n as f64 / max).sqrt())), "none", 0.0);
            }
        }
    }
    if let (Some(e), true) = (&snap.ellipse, layers.path) {
        let pts: Vec<[f64; 2]> = (0..96)
            .map(|k| {
                let a = k as f64 / 96.0 * std::f64::consts::TAU;
                let (x, y) = (e.axes[0] * a.cos(), e.axes[1] * a.sin());
                let (s, c) = e.angle.sin_cos();
                px([e.centre[0] + c * x - s * y, e.centre[1] + s * x + c * y])
            })
            .collect();
        svg.poly(&pts, true, &css([0.1, 0.8, 0.3, 0.07]), &css(palette::INFORMED), lw(1.6));
    }
    if layers.samples {
        for p in &snap.sampler_rejects {
            svg.circle(px(*p), lw(1.0), &css(palette::SAMPLER_REJECT), "none", 0.0);
        }
        for (s, goal) in &snap.samples {
            let c = if *goal { css(palette::GOAL) } else { css([0.85, 0.6, 0.0, 0.55]) };
            svg.circle(px(*s), lw(1.3), &c, "none", 0.0);
        }
    }
    if layers.rejected {
        let c = css(palette::REJECTED);
        if snap.rejected.len() > LARGE_TREE {
            svg.segments(
                snap.rejected.iter().map(|(a, to, contact)| (px(*a), px(contact.unwrap_or(*to)))),
                palette::REJECTED,
                lw(1.0),
            );
        } else {
            for (k, (a, to, contact)) in snap.rejected.iter().enumerate() {
                match snap.rejected_curves.get(k).filter(|c| !c.is_empty()) {
                    Some(curve) => {
                        let pts: Vec<[f64; 2]> = std::iter::once(*a).chain(curve.iter().copied()).map(px).collect();
                        svg.poly(&pts, false, "none", &c, lw(1.0));
                    }
                    None => svg.line(px(*a), px(contact.unwrap_or(*to)), &c, lw(1.0)),
                }
            }
        }
    }
}

/// The tree: grid A*'s expanded cells, the roadmap, other queries' paths, and the tree's edges
/// and nodes (batched when large).
fn draw_tree(svg: &mut Svg, snap: &Snapshot, layers: &Layers, pen: Pen) {
    let px = |p: [f64; 2]| pen.px(p);
    let lw = |x: f64| pen.lw(x);
    if let (true, Some(res)) = (layers.tree, snap.grid_resolution) {
        let h = res / 2.0;
        for c in &snap.expanded {
            svg.rect(px([c[0] - h, c[1] + h]), px([c[0] + h, c[1] - h]), &css(palette::EXPANDED), "none", 0.0);
        }
    }
    if layers.tree {
        let col = css([0.25, 0.55, 0.95, 0.55]);
        for (a, b) in snap.roadmap() {
            if let (Some(a), Some(b)) = (snap.node(a), snap.node(b)) {
                svg.line(px(a.at), px(b.at), &col, lw(1.0));
            }
        }
    }
    if layers.path {
        for p in snap.query_paths.iter().skip(1).filter(|p| p.len() >= 2) {
            let pts: Vec<[f64; 2]> = p.iter().map(|&q| px(q)).collect();
            svg.poly(&pts, false, "none", &css(palette::QUERY), lw(2.8));
        }
    }
    if layers.tree && snap.node_count() > LARGE_TREE {
        // A large tree: edges batched into a few paths per tree, no node dots (at this density
        // they would only cover the edges).
        for tree in 0..2u8 {
            let edges = snap
                .nodes()
                .filter(|n| !n.pruned && n.tree.min(1) == tree)
                .filter_map(|n| n.parent.and_then(|p| snap.node(p)).map(|p| (px(p.at), px(n.at))));
            svg.segments(edges, TREE_COLORS[usize::from(tree)], lw(1.0));
        }
    } else if layers.tree {
        for (id, n) in snap.nodes().enumerate().filter(|(_, n)| !n.pruned) {
            let col = css(TREE_COLORS[usize::from(n.tree.min(1))]);
            if let Some(p) = n.parent.and_then(|p| snap.node(p)) {
                match snap.curves.get(id).filter(|c| !c.is_empty()) {
                    // A simulated edge: its trajectory, not the chord.
                    Some(curve) => {
                        let pts: Vec<[f64; 2]> = std::iter::once(p.at).chain(curve.iter().copied()).map(px).collect();
                        svg.poly(&pts, false, "none", &col, lw(1.4));
                    }
                    None => svg.line(px(p.at), px(n.at), &col, lw(1.4)),
                }
            }
        }
        if let crate::map::RobotSpec::Car(car) = &snap.view.robot {
            // Heading arrows: a car's node is a pose (and a speed), not a point.
            let len = car.length * 0.3;
            for (id, n) in snap.nodes().enumerate().filter(|(_, n)| !n.pruned) {
                if let Some(q) = snap.node_state(id as crate::event::NodeId).filter(|q| q.len() >= 3) {
                    let (s, c) = crate::angle::sin_cos(q[2]);
                    svg.line(px(n.at), px([n.at[0] + len * c, n.at[1] + len * s]), &css([0.1, 0.3, 0.7, 0.8]), lw(1.0));
                }
            }
        }
        for n in snap.nodes().filter(|n| !n.pruned) {
            svg.circle(px(n.at), lw(1.9), &css(TREE_COLORS[usize::from(n.tree.min(1))]), "none", 0.0);
        }
    }
}
