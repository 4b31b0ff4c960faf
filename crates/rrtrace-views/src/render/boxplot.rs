//! Box plots (median, quartiles, whiskers at 1.5 IQR, outliers), one box per series.

use super::svg::Svg;

/// One box: a label and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxSeries {
    /// Label under the box.
    pub label: String,
    /// Values.
    pub values: Vec<f64>,
}

/// Linear-interpolated quantile of sorted values (as numpy's default).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

/// Draws a box plot of `series` titled `title` with y-axis label `y_label`.
pub fn box_plot(title: &str, y_label: &str, series: &[BoxSeries]) -> Svg {
    let n = series.len().max(1);
    let (w, h) = ((140 + 110 * n) as u32, 460u32);
    let mut svg = Svg::new(w, h);
    let (left, right, top, bottom) = (80.0, w as f64 - 30.0, 50.0, h as f64 - 90.0);
    let all: Vec<f64> = series.iter().flat_map(|s| s.values.iter().copied()).filter(|v| v.is_finite()).collect();
    let (mut lo, mut hi) = all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        hi = lo + 1.0;
    }
    let pad = (hi - lo) * 0.05;
    let (lo, hi) = ((lo - pad).max(0.0), hi + pad);
    let y = |v: f64| bottom - (v - lo) / (hi - lo) * (bottom - top);
    svg.text([w as f64 / 2.0, 28.0], 16.0, "middle", "#222", title);
    // Axes and ticks.
    svg.line([left, top], [left, bottom], "#444", 1.2);
    svg.line([left, bottom], [right, bottom], "#444", 1.2);
    for k in 0..=5 {
        let v = lo + (hi - lo) * k as f64 / 5.0;
        svg.line([left - 4.0, y(v)], [right, y(v)], "#e6e6e6", 1.0);
        svg.text([left - 8.0, y(v) + 4.0], 11.0, "end", "#444", &format!("{v:.0}"));
    }
    svg.text([left - 8.0, top - 14.0], 12.0, "start", "#444", y_label);
    let slot = (right - left) / n as f64;
    for (i, s) in series.iter().enumerate() {
        let cx = left + slot * (i as f64 + 0.5);
        svg.text([cx, bottom + 20.0], 11.0, "middle", "#222", &s.label);
        let mut v: Vec<f64> = s.values.iter().copied().filter(|v| v.is_finite()).collect();
        if v.is_empty() {
            continue;
        }
        v.sort_by(f64::total_cmp);
        let (q1, q2, q3) = (quantile(&v, 0.25), quantile(&v, 0.5), quantile(&v, 0.75));
        let iqr = q3 - q1;
        let lo_w = v.iter().copied().find(|&x| x >= q1 - 1.5 * iqr).unwrap_or(q1);
        let hi_w = v.iter().rev().copied().find(|&x| x <= q3 + 1.5 * iqr).unwrap_or(q3);
        let bw = slot * 0.5;
        svg.line([cx, y(lo_w)], [cx, y(q1)], "#333", 1.2);
        svg.line([cx, y(q3)], [cx, y(hi_w)], "#333", 1.2);
        svg.line([cx - bw / 4.0, y(lo_w)], [cx + bw / 4.0, y(lo_w)], "#333", 1.2);
        svg.line([cx - bw / 4.0, y(hi_w)], [cx + bw / 4.0, y(hi_w)], "#333", 1.2);
        let (box_top, box_bottom) = (y(q3), y(q1).max(y(q3) + 1.0));
        svg.rect([cx - bw / 2.0, box_top], [cx + bw / 2.0, box_bottom], "rgba(64,140,242,0.35)", "#2b6cc4", 1.4);
        svg.line([cx - bw / 2.0, y(q2)], [cx + bw / 2.0, y(q2)], "#c0392b", 2.2);
        for &x in v.iter().filter(|&&x| x < lo_w || x > hi_w) {
            svg.circle([cx, y(x)], 2.6, "none", "#555", 1.0);
        }
        svg.text([cx, bottom + 36.0], 10.0, "middle", "#666", &format!("median {q2:.1}, n={}", v.len()));
    }
    svg
}
