//! The configuration-space picture of a 2-DoF problem, the classic teaching figure: the
//! C-obstacles rasterised (every cell whose centre configuration collides), and the tree and
//! path drawn in configuration coordinates. For a two-link arm the axes are the joint angles;
//! for an SE(2) body, a slice at a fixed heading (the axes are x and y: where the reference
//! point can be with that heading).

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
#[error("the configuration-space view needs two coordinates (a two-link arm, or an SE(2) slice at a fixed heading); this {robot} robot has {dimension}")]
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
    let blocked: Vec<bool> = crate::with_problem!(scenario, |_space, checker| raster(&checker, &axes, n));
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
