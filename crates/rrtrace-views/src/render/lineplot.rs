//! Line plots: one polyline with markers per series, axes with ticks, a legend.

use super::svg::{css, Svg};

/// One line: a label, a colour and its points.
#[derive(Debug, Clone, PartialEq)]
pub struct LineSeries {
    /// Legend label.
    pub label: String,
    /// Points, in drawing order.
    pub points: Vec<(f64, f64)>,
}

const COLOURS: [[f64; 4]; 6] = [
    [0.17, 0.42, 0.77, 1.0],
    [0.91, 0.45, 0.09, 1.0],
    [0.2, 0.63, 0.27, 1.0],
    [0.75, 0.22, 0.17, 1.0],
    [0.52, 0.33, 0.72, 1.0],
    [0.45, 0.45, 0.45, 1.0],
];

fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(1e-12);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0].iter().map(|m| m * mag).find(|s| span / s <= 6.0).unwrap_or(mag * 10.0);
    let mut v = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while v <= hi + step * 1e-9 {
        out.push(v);
        v += step;
    }
    out
}

/// A tick label: at most two decimals, trailing zeros dropped (`0.6`, `14.25`, `500`).
fn label(v: f64) -> String {
    if v.abs() >= 100.0 {
        return format!("{v:.0}");
    }
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// Draws `series` on shared axes. `y_range` fixes the y axis (e.g. 0..1 for rates).
pub fn line_plot(title: &str, x_label: &str, y_label: &str, series: &[LineSeries], y_range: Option<(f64, f64)>) -> Svg {
    let (w, h) = (760u32, 480u32);
    let mut svg = Svg::new(w, h);
    let (left, right, top, bottom) = (72.0, w as f64 - 24.0, 64.0, h as f64 - 88.0);
    let pts: Vec<(f64, f64)> =
        series.iter().flat_map(|s| s.points.iter().copied()).filter(|p| p.0.is_finite() && p.1.is_finite()).collect();
    let fold = |f: fn(&(f64, f64)) -> f64| {
        pts.iter().map(f).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)))
    };
    let (mut x0, mut x1) = fold(|p| p.0);
    let (mut y0, mut y1) = y_range.unwrap_or_else(|| fold(|p| p.1));
    if !x0.is_finite() {
        (x0, x1) = (0.0, 1.0);
    }
    if !y0.is_finite() {
        (y0, y1) = (0.0, 1.0);
    }
    if x1 - x0 < 1e-12 {
        x1 = x0 + 1.0;
    }
    if y1 - y0 < 1e-12 {
        y1 = y0 + 1.0;
    }
    if y_range.is_none() {
        let pad = (y1 - y0) * 0.06;
        (y0, y1) = (y0 - pad, y1 + pad);
    }
    let x = |v: f64| left + (v - x0) / (x1 - x0) * (right - left);
    let y = |v: f64| bottom - (v - y0) / (y1 - y0) * (bottom - top);
    svg.text([w as f64 / 2.0, 28.0], 16.0, "middle", "#222", title);
    for t in ticks(y0, y1) {
        svg.line([left, y(t)], [right, y(t)], "#e6e6e6", 1.0);
        svg.text([left - 8.0, y(t) + 4.0], 11.0, "end", "#444", &label(t));
    }
    for t in ticks(x0, x1) {
        svg.line([x(t), bottom], [x(t), bottom + 4.0], "#444", 1.0);
        svg.text([x(t), bottom + 18.0], 11.0, "middle", "#444", &label(t));
    }
    svg.line([left, top], [left, bottom], "#444", 1.2);
    svg.line([left, bottom], [right, bottom], "#444", 1.2);
    svg.text([(left + right) / 2.0, bottom + 38.0], 12.0, "middle", "#333", x_label);
    svg.text([left - 8.0, top - 16.0], 12.0, "start", "#333", y_label);
    for (i, s) in series.iter().enumerate() {
        let c = css(COLOURS[i % COLOURS.len()]);
        let p: Vec<[f64; 2]> = s.points.iter().filter(|p| p.1.is_finite()).map(|p| [x(p.0), y(p.1)]).collect();
        if p.len() >= 2 {
            svg.poly(&p, false, "none", &c, 2.2);
        }
        // Markers for measured points; a dense series is a curve.
        if p.len() <= 60 {
            for q in &p {
                svg.circle(*q, 3.2, &c, "white", 1.0);
            }
        }
        let lx = left + 10.0 + 170.0 * i as f64;
        svg.line([lx, h as f64 - 22.0], [lx + 22.0, h as f64 - 22.0], &c, 3.0);
        svg.text([lx + 28.0, h as f64 - 18.0], 12.0, "start", "#333", &s.label);
    }
    svg
}

#[cfg(test)]
mod tests {
    #[test]
    fn tick_labels_are_short() {
        assert_eq!(super::label(0.6000000000000001), "0.6");
        assert_eq!(super::label(14.25), "14.25");
        assert_eq!(super::label(2.0), "2");
        assert_eq!(super::label(500.0), "500");
        assert_eq!(super::ticks(0.0, 1.0), vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]);
    }
}
