//! Colour maps and the scale bar every heatmap carries.

use super::svg::{css, Svg};

/// A count heatmap's colour at `t` in 0..1 (of the largest count): pale yellow (few) to deep
/// red (many), more opaque as it grows.
pub fn sequential(t: f64) -> [f64; 4] {
    let t = t.clamp(0.0, 1.0);
    [1.0, 0.85 - 0.75 * t, 0.2 - 0.2 * t, 0.15 + 0.6 * t]
}

/// A difference heatmap's colour at `t` in -1..1: blue (the second group's excess) through
/// clear (no difference) to red (the first group's).
pub fn diverging(t: f64) -> [f64; 4] {
    let t = t.clamp(-1.0, 1.0);
    let a = 0.08 + 0.8 * t.abs();
    if t >= 0.0 {
        [0.84, 0.19 + 0.2 * (1.0 - t), 0.15 + 0.2 * (1.0 - t), a]
    } else {
        [0.13 + 0.2 * (1.0 + t), 0.4 + 0.15 * (1.0 + t), 0.8, a]
    }
}

/// Colour steps a [`scale_bar`] is drawn with (one rectangle each).
pub const STEPS: usize = 48;

/// How a scale's colour follows its value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scale {
    /// Counts from 0 to `max`, each coloured [`sequential`] at `(count / max)^0.5` (as the
    /// heatmaps draw them): the bar is linear in the count.
    SqrtCounts,
    /// [`diverging`], linear from `-max` to `max`.
    Difference,
}

/// A horizontal colour bar at `at` (`width` x 12 pixels) with its title above, its ends and
/// middle labelled below: `max` is the value at the right end.
pub fn scale_bar(svg: &mut Svg, at: [f64; 2], width: f64, scale: Scale, max: f64, title: &str) {
    let (x0, y0) = (at[0], at[1] + 14.0);
    svg.text([x0, at[1] + 8.0], 11.0, "start", "#333", title);
    let step = width / STEPS as f64;
    for k in 0..STEPS {
        let u = (k as f64 + 0.5) / STEPS as f64;
        let c = match scale {
            Scale::SqrtCounts => sequential(u.sqrt()),
            Scale::Difference => diverging(2.0 * u - 1.0),
        };
        svg.rect([x0 + k as f64 * step, y0], [x0 + (k + 1) as f64 * step + 0.3, y0 + 12.0], &css(c), "none", 0.0);
    }
    svg.rect([x0, y0], [x0 + width, y0 + 12.0], "none", "#666", 0.6);
    let (lo, mid) = match scale {
        Scale::SqrtCounts => (0.0, max / 2.0),
        Scale::Difference => (-max, 0.0),
    };
    let label = |v: f64| {
        if v == 0.0 {
            "0".to_string()
        } else if v.abs() >= 100.0 || (v == v.round() && v.abs() >= 1.0) {
            format!("{v:.0}")
        } else if v.abs() >= 0.01 {
            format!("{v:.3}")
        } else {
            format!("{v:.2e}")
        }
    };
    let y = y0 + 25.0;
    svg.text([x0, y], 10.0, "start", "#444", &label(lo));
    svg.text([x0 + width / 2.0, y], 10.0, "middle", "#444", &label(mid));
    svg.text([x0 + width, y], 10.0, "end", "#444", &label(max));
}

/// The height [`scale_bar`] takes, pixels.
pub const SCALE_BAR_HEIGHT: f64 = 44.0;
