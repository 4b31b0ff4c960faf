//! The configuration-space picture of a 2-DoF problem, the classic teaching figure: the
//! C-obstacles rasterised (every cell whose centre configuration collides), and the tree and
//! path drawn in configuration coordinates. For a two-link arm the axes are the joint angles;
//! for an SE(2) body, a slice at a fixed heading (the axes are x and y: where the reference
//! point can be with that heading); for a disc, the plane with the obstacles grown by its
//! radius, drawn exactly ([`grown`]).

use super::svg::{css, Svg};
use crate::analyze::Snapshot;
use crate::collision::MotionChecker;
use crate::format::palette;
use crate::map::RobotSpec;
use crate::scenario::Scenario;
use crate::space::State;
use std::f64::consts::PI;

/// Cells across each axis of the raster.
pub const CSPACE_CELLS: usize = 160;

/// Why a configuration-space picture cannot be drawn.
#[derive(Debug, thiserror::Error)]
#[error("the configuration-space view needs two coordinates (a two-link arm, a disc or point in the plane, or an SE(2) slice at a fixed heading); this {robot} robot has {dimension}")]
pub struct NotTwoDof {
    /// The robot kind.
    pub robot: &'static str,
    /// Its number of coordinates.
    pub dimension: usize,
}

/// The two axes of the picture: names and ranges, and how a point of the plane becomes a
/// configuration.
struct Axes {
    names: [String; 2],
    lo: [f64; 2],
    hi: [f64; 2],
    wraps: [bool; 2],
    heading: Option<f64>,
}

impl Axes {
    fn of(scenario: &Scenario<'_>, heading: f64) -> Result<Axes, NotTwoDof> {
        let map = scenario.map;
        let b = map.bounds;
        match &map.robot {
            RobotSpec::Arm(arm) if arm.links.len() == 2 => {
                let range = |i: usize| arm.limit(i).unwrap_or([-PI, PI]);
                let (r0, r1) = (range(0), range(1));
                Ok(Axes {
                    names: ["q1 (rad)".into(), "q2 (rad)".into()],
                    lo: [r0[0], r1[0]],
                    hi: [r0[1], r1[1]],
                    wraps: [arm.limit(0).is_none(), arm.limit(1).is_none()],
                    heading: None,
                })
            }
            RobotSpec::Polygon { .. } => Ok(Axes {
                names: ["x".into(), format!("y (slice at heading {heading:.3} rad)")],
                lo: b.min,
                hi: b.max,
                wraps: [false, false],
                heading: Some(heading),
            }),
            RobotSpec::Point | RobotSpec::Disk { .. } => Ok(Axes {
                names: ["x".into(), "y (where the centre can be: the obstacles grown by the radius)".into()],
                lo: b.min,
                hi: b.max,
                wraps: [false, false],
                heading: None,
            }),
            other => Err(NotTwoDof { robot: other.kind(), dimension: other.dimension() }),
        }
    }

    fn config(&self, p: [f64; 2]) -> Vec<f64> {
        match self.heading {
            Some(h) => vec![p[0], p[1], h],
            None => p.to_vec(),
        }
    }

    fn project(&self, q: &[f64]) -> [f64; 2] {
        [q.first().copied().unwrap_or(0.0), q.get(1).copied().unwrap_or(0.0)]
    }
}

/// Draws the configuration space of `scenario` with `snap`'s tree and path (`heading`: the
/// SE(2) slice's heading). `width` is the plot's size in pixels.
pub fn draw_cspace(
    scenario: &Scenario<'_>,
    snap: &Snapshot,
    width: u32,
    heading: f64,
    caption: &str,
) -> Result<Svg, NotTwoDof> {
    let axes = Axes::of(scenario, heading)?;
    let n = CSPACE_CELLS;
    // A disc's (or a point's) C-obstacles are drawn exactly, not rasterised.
    let radius = match &scenario.map.robot {
        RobotSpec::Point => Some(0.0),
        RobotSpec::Disk { radius } => Some(*radius),
        _ => None,
    };
    let blocked: Vec<bool> = match radius {
        Some(_) => vec![false; n * n],
        None => crate::with_problem!(scenario, |_space, checker| raster(&checker, &axes, n)),
    };
    let (m, size) = (48.0, width.max(64) as f64);
    let caption_lines = caption.lines().count().max(1) as f64;
    let mut svg = Svg::new((size + 2.0 * m) as u32, (size + 2.0 * m + 20.0 + 16.0 * caption_lines) as u32);
    let (dx, dy) = (axes.hi[0] - axes.lo[0], axes.hi[1] - axes.lo[1]);
    let px = |p: [f64; 2]| [m + (p[0] - axes.lo[0]) / dx * size, m + (axes.hi[1] - p[1]) / dy * size];
    svg.rect([m, m], [m + size, m + size], "white", &css(palette::BOUNDS), 1.0);
    // C-obstacles, one rectangle per run of blocked cells in a row.
    let cell = size / n as f64;
    for r in 0..n {
        let mut c = 0;
        while c < n {
            if !blocked[r * n + c] {
                c += 1;
                continue;
            }
            let start = c;
            while c < n && blocked[r * n + c] {
                c += 1;
            }
            let y = m + size - (r + 1) as f64 * cell;
            svg.rect(
                [m + start as f64 * cell, y],
                [m + c as f64 * cell, y + cell],
                &css(palette::OBSTACLE),
                "none",
                0.0,
            );
        }
    }
    if let Some(r) = radius {
        let fill = css(palette::OBSTACLE);
        for piece in grown(&scenario.map.obstacles, r) {
            let pts: Vec<[f64; 2]> = piece.iter().map(|&p| px(p)).collect();
            svg.poly(&pts, true, &fill, "none", 0.0);
        }
        // The obstacles themselves, outlined inside their grown shapes.
        for o in &scenario.map.obstacles {
            let pts: Vec<[f64; 2]> = outline(o).iter().map(|&p| px(p)).collect();
            svg.poly(&pts, !matches!(o, crate::map::Obstacle::Segment { .. }), "none", "white", 1.0);
        }
    }
    // A wrapping coordinate: an edge more than half the range long goes the other way round;
    // it is left out rather than drawn across the picture.
    let seam = |a: [f64; 2], b: [f64; 2]| {
        (0..2).any(|k| axes.wraps[k] && (a[k] - b[k]).abs() > (axes.hi[k] - axes.lo[k]) / 2.0)
    };
    for (_, node) in snap.tree.live() {
        let Some(p) = node.parent else { continue };
        let (q, Some(pq)) = (&node.state, snap.node_state(p)) else { continue };
        let (a, b) = (axes.project(pq), axes.project(q));
        if !seam(a, b) {
            svg.line(px(a), px(b), &css(palette::TREE), 1.0);
        }
    }
    let path: Vec<[f64; 2]> = snap.path_states.iter().map(|q| axes.project(q)).collect();
    for w in path.windows(2) {
        if !seam(w[0], w[1]) {
            svg.line(px(w[0]), px(w[1]), &css(palette::PATH), 3.0);
        }
    }
    let (start, goal) = (axes.project(&scenario.map.start), axes.project(&scenario.map.goal));
    svg.circle(px(start), 5.0, &css(palette::START), "white", 1.0);
    svg.circle(px(goal), 5.0, &css(palette::GOAL), "white", 1.0);
    let fmt = |v: f64| format!("{v:.2}");
    svg.text([m, m + size + 14.0], 11.0, "start", "#333", &fmt(axes.lo[0]));
    svg.text([m + size, m + size + 14.0], 11.0, "end", "#333", &fmt(axes.hi[0]));
    svg.text([m + size / 2.0, m + size + 14.0], 12.0, "middle", "#333", &axes.names[0]);
    svg.text([m - 4.0, m + size], 11.0, "end", "#333", &fmt(axes.lo[1]));
    svg.text([m - 4.0, m + 10.0], 11.0, "end", "#333", &fmt(axes.hi[1]));
    svg.text([m, m - 8.0], 12.0, "start", "#333", &axes.names[1]);
    for (i, line) in caption.lines().enumerate() {
        svg.text([m, m + size + 34.0 + 16.0 * i as f64], 12.0, "start", "#222", line);
    }
    Ok(svg)
}

/// A disc of radius `r` about `c` as a polygon of `n` vertices.
fn disc(c: [f64; 2], r: f64, n: usize) -> Vec<[f64; 2]> {
    (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            [c[0] + r * a.cos(), c[1] + r * a.sin()]
        })
        .collect()
}

/// An obstacle's outline (a circle as a 64-gon; a segment as its two ends).
fn outline(o: &crate::map::Obstacle) -> Vec<[f64; 2]> {
    use crate::map::Obstacle;
    match o {
        Obstacle::Circle { center, radius } => disc(*center, *radius, 64),
        Obstacle::Rect { min, max } => vec![*min, [max[0], min[1]], *max, [min[0], max[1]]],
        Obstacle::Polygon { points } => points.clone(),
        Obstacle::Segment { a, b } => vec![*a, *b],
    }
}

/// The obstacles grown by a disc of radius `r` (their Minkowski sums with it: the C-obstacles
/// of a disc robot), as polygons whose union is the grown set: a circle grows to a circle, a
/// rectangle to a rounded one, a polygon or segment to itself, a disc at each vertex and a
/// band along each edge.
pub fn grown(obstacles: &[crate::map::Obstacle], r: f64) -> Vec<Vec<[f64; 2]>> {
    use crate::map::Obstacle;
    let mut out = Vec::new();
    let band = |a: [f64; 2], b: [f64; 2]| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l = dx.hypot(dy).max(1e-300);
        let (nx, ny) = (-dy / l * r, dx / l * r);
        vec![[a[0] + nx, a[1] + ny], [b[0] + nx, b[1] + ny], [b[0] - nx, b[1] - ny], [a[0] - nx, a[1] - ny]]
    };
    for o in obstacles {
        match o {
            Obstacle::Circle { center, radius } => out.push(disc(*center, radius + r, 96)),
            Obstacle::Rect { min, max } => {
                // Corners' quarter arcs, counter-clockwise from the lower right.
                let mut p = Vec::new();
                for (c, from) in [
                    ([max[0], min[1]], -0.5),
                    ([max[0], max[1]], 0.0),
                    ([min[0], max[1]], 0.5),
                    ([min[0], min[1]], 1.0),
                ] {
                    for k in 0..=16 {
                        let a = std::f64::consts::PI * (from + 0.5 * k as f64 / 16.0);
                        p.push([c[0] + r * a.cos(), c[1] + r * a.sin()]);
                    }
                }
                out.push(p);
            }
            Obstacle::Polygon { points } => {
                out.push(points.clone());
                for (i, &a) in points.iter().enumerate() {
                    let b = points[(i + 1) % points.len()];
                    if r > 0.0 {
                        out.push(disc(a, r, 32));
                        out.push(band(a, b));
                    }
                }
            }
            Obstacle::Segment { a, b } => {
                if r > 0.0 {
                    out.push(disc(*a, r, 32));
                    out.push(disc(*b, r, 32));
                    out.push(band(*a, *b));
                } else {
                    out.push(vec![*a, *b]);
                }
            }
        }
    }
    out
}

/// Which raster cells' centre configurations collide, row-major from the low corner.
fn raster<Q: State, Mc: MotionChecker<Q>>(checker: &Mc, axes: &Axes, n: usize) -> Vec<bool> {
    let mut out = Vec::with_capacity(n * n);
    for r in 0..n {
        for c in 0..n {
            let p = [
                axes.lo[0] + (c as f64 + 0.5) / n as f64 * (axes.hi[0] - axes.lo[0]),
                axes.lo[1] + (r as f64 + 0.5) / n as f64 * (axes.hi[1] - axes.lo[1]),
            ];
            out.push(Q::from_coords(&axes.config(p)).is_some_and(|q| !checker.state_free(&q)));
        }
    }
    out
}
