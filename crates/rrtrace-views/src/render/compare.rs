//! The picture of `rrtrace compare`: where the two groups' trees went (the density difference
//! over the map, with its colour scale and the region), then their closest approach to the goal
//! over iterations.

use super::colour::{diverging, scale_bar, Scale, SCALE_BAR_HEIGHT};
use super::svg::{css, Svg};
use super::{line_plot, LineSeries};
use crate::analyze::compare::Comparison;
use crate::format::palette;
use crate::map::Map;
use crate::view::View;

/// Draws `c` (made on `map`).
pub fn draw(map: &Map, c: &Comparison) -> Svg {
    let b = map.bounds;
    let (bw, bh) = (b.max[0] - b.min[0], b.max[1] - b.min[1]);
    let width = 760.0;
    let m = 24.0;
    let scale = ((width - 2.0 * m) / bw).min(560.0 / bh);
    let (map_w, map_h) = (bw * scale, bh * scale);
    let title_h = 52.0;
    let plot_h = 480.0;
    let height = title_h + map_h + 2.0 * m + SCALE_BAR_HEIGHT + 24.0 + plot_h;
    let mut svg = Svg::new(width as u32, height.round() as u32);
    let [g0, g1] = &c.groups;
    svg.text(
        [width / 2.0, 24.0],
        16.0,
        "middle",
        "#222",
        &format!("{} (n={}) against {} (n={}) on {}", g0.label, g0.runs, g1.label, g1.runs, c.map),
    );
    svg.text(
        [width / 2.0, 42.0],
        11.0,
        "middle",
        "#555",
        "where the trees went: nodes per iteration per cell, each group's mean over its runs",
    );
    let ox = (width - map_w) / 2.0;
    let oy = title_h + m;
    let px = |p: [f64; 2]| [ox + (p[0] - b.min[0]) * scale, oy + (b.max[1] - p[1]) * scale];
    // The difference, under the obstacles.
    let g = &c.grid;
    let max = c.density_difference_max.max(1e-12);
    for (i, d) in c.density_difference.iter().enumerate() {
        if *d == 0.0 {
            continue;
        }
        let r = g.rect(i);
        svg.rect(px([r.min[0], r.max[1]]), px([r.max[0], r.min[1]]), &css(diverging(d / max)), "none", 0.0);
    }
    svg.rect(px([b.min[0], b.max[1]]), px([b.max[0], b.min[1]]), "none", &css(palette::BOUNDS), 1.2);
    let mut fill = palette::OBSTACLE;
    fill[3] = 0.55;
    let fill = css(fill);
    for (k, o) in map.obstacles.iter().enumerate() {
        super::scene::draw_obstacle(&mut svg, o, &px, scale, &fill, 2.5);
        // Each obstacle named by its index, as the rejections table names it.
        let (lo, hi) = o.aabb();
        let centre = px([(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0]);
        svg.text([centre[0], centre[1] + 4.0], 11.0, "middle", "#222", &format!("#{k}"));
    }
    if let Some(r) = &c.region {
        svg.rect(px([r.rect.min[0], r.rect.max[1]]), px([r.rect.max[0], r.rect.min[1]]), "none", "#1a9850", 2.0);
        let at = px([r.rect.min[0], r.rect.max[1]]);
        svg.text([at[0], at[1] - 4.0], 10.0, "start", "#1a7840", "region");
    }
    let view = View::new(&map.robot);
    svg.circle(px(view.point(&map.start)), 5.0, &css(palette::START), "white", 1.0);
    svg.circle(px(view.point(&map.goal)), 5.0, &css(palette::GOAL), "white", 1.0);
    let bar_y = oy + map_h + m;
    let bar_w = (map_w * 0.8).clamp(240.0, 600.0);
    scale_bar(
        &mut svg,
        [(width - bar_w) / 2.0, bar_y],
        bar_w,
        Scale::Difference,
        c.density_difference_max,
        &format!("{} - {} (blue: more {}, red: more {})", g0.label, g1.label, g1.label, g0.label),
    );
    // The closest approach over iterations: each group's median (the quartiles are in the JSON).
    let mut series = Vec::new();
    for (k, grp) in c.groups.iter().enumerate() {
        let curve = &c.closest[k];
        if curve.is_empty() {
            continue;
        }
        let pts = |f: fn(&crate::analyze::compare::CurvePoint) -> f64| -> Vec<(f64, f64)> {
            curve.iter().map(|p| (p.iteration as f64, f(p))).collect()
        };
        series.push(LineSeries { label: format!("{} median (n={})", grp.label, grp.runs), points: pts(|p| p.median) });
    }
    let plot = line_plot(
        "Closest approach of the start tree to the goal (median over each group)",
        "iteration (a run that ended keeps its last value)",
        "distance",
        &series,
        None,
    );
    svg.embed(&plot, [0.0, bar_y + SCALE_BAR_HEIGHT + 24.0]);
    svg
}
