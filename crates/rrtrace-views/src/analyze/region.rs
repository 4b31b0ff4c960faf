//! Narrow passages: what fell inside a rectangle over a run, and counts on a grid (heatmaps).

use crate::event::Event;
use crate::map::Bounds;
use crate::read::{replay, TreeState};
use serde::Serialize;

/// An axis-aligned rectangle `[x0, x1] x [y0, y1]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Rect {
    /// Lower-left corner.
    pub min: [f64; 2],
    /// Upper-right corner.
    pub max: [f64; 2],
}

impl Rect {
    /// Whether `p` lies inside or on the border.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        p[0] >= self.min[0] && p[0] <= self.max[0] && p[1] >= self.min[1] && p[1] <= self.max[1]
    }

    /// Whether the segment `a`-`b` meets the rectangle (Liang-Barsky clipping).
    pub fn meets_segment(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let d = [b[0] - a[0], b[1] - a[1]];
        for k in 0..2 {
            if d[k] == 0.0 {
                if a[k] < self.min[k] || a[k] > self.max[k] {
                    return false;
                }
                continue;
            }
            let (mut lo, mut hi) = ((self.min[k] - a[k]) / d[k], (self.max[k] - a[k]) / d[k]);
            if lo > hi {
                std::mem::swap(&mut lo, &mut hi);
            }
            t0 = t0.max(lo);
            t1 = t1.min(hi);
            if t0 > t1 {
                return false;
            }
        }
        true
    }
}

fn xy(q: &[f64]) -> [f64; 2] {
    [q.first().copied().unwrap_or(0.0), q.get(1).copied().unwrap_or(0.0)]
}

/// Counts in the region over one window of iterations.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RegionCounts {
    /// First iteration of the window.
    pub from: u64,
    /// Last iteration of the window.
    pub to: u64,
    /// Samples drawn inside.
    pub samples: u64,
    /// Nearest-node selections of a node inside.
    pub nearest: u64,
    /// Nodes added inside (successful extensions).
    pub extensions: u64,
    /// Rejected edges that cross the region.
    pub rejected: u64,
}

/// The region report of a run.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RegionReport {
    /// The region.
    pub rect: Option<Rect>,
    /// Totals over the run.
    pub total: RegionCounts,
    /// Totals per window of `window` iterations.
    pub windows: Vec<RegionCounts>,
    /// Iteration at which the tree first had a node inside.
    pub first_entered: Option<u64>,
    /// Fraction of the bounds' area the region covers (what a uniform sampler puts inside).
    pub area_fraction: f64,
    /// Samples in all.
    pub samples_total: u64,
}

/// Counts what fell inside `rect` over a run, in windows of `window` iterations.
pub fn region_report(
    events: impl IntoIterator<Item = Event<Vec<f64>>>,
    rect: Rect,
    bounds: &Bounds,
    window: u64,
) -> RegionReport {
    let window = window.max(1);
    let mut rep = RegionReport { rect: Some(rect), ..RegionReport::default() };
    let bw = (bounds.max[0] - bounds.min[0]) * (bounds.max[1] - bounds.min[1]);
    let (ix0, ix1) = (rect.min[0].max(bounds.min[0]), rect.max[0].min(bounds.max[0]));
    let (iy0, iy1) = (rect.min[1].max(bounds.min[1]), rect.max[1].min(bounds.max[1]));
    rep.area_fraction = ((ix1 - ix0).max(0.0) * (iy1 - iy0).max(0.0)) / bw;
    let mut last_it = 0;
    let node_at = |tree: &TreeState, id| tree.node(id).map(|n| xy(&n.state));
    let mut count = |e: &Event<Vec<f64>>, tree: &TreeState| {
        let it = e.iteration();
        last_it = last_it.max(it);
        let w = (it.saturating_sub(1) / window) as usize;
        if it > 0 && rep.windows.len() <= w {
            while rep.windows.len() <= w {
                let k = rep.windows.len() as u64;
                rep.windows.push(RegionCounts { from: k * window + 1, to: (k + 1) * window, ..Default::default() });
            }
        }
        let mut bump = |f: fn(&mut RegionCounts)| {
            f(&mut rep.total);
            if it > 0 {
                if let Some(c) = rep.windows.get_mut(w) {
                    f(c);
                }
            }
        };
        match e {
            Event::Sample(s) if rect.contains(xy(&s.state)) => bump(|c| c.samples += 1),
            Event::Nearest(n) if node_at(tree, n.node).is_some_and(|p| rect.contains(p)) => bump(|c| c.nearest += 1),
            Event::EdgeRejected(r) => {
                let from = node_at(tree, r.from).unwrap_or([f64::NAN; 2]);
                let hit = r.contact.unwrap_or(xy(&r.to));
                if rect.meets_segment(from, hit) {
                    bump(|c| c.rejected += 1);
                }
            }
            Event::NodeAdded(a) if rect.contains(xy(&a.state)) => {
                if a.iteration > 0 {
                    bump(|c| c.extensions += 1);
                }
                rep.first_entered.get_or_insert(a.iteration);
            }
            _ => {}
        }
        if let Event::Sample(_) = e {
            rep.samples_total += 1;
        }
    };
    replay(events, &mut [&mut count]);
    if let Some(last) = rep.windows.last_mut() {
        last.to = last.to.min(last_it);
    }
    rep.total.from = 1;
    rep.total.to = rep.windows.last().map_or(0, |w| w.to);
    rep
}

/// Which events a heatmap counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum HeatmapKind {
    /// Every sample drawn.
    Samples,
    /// Where rejected edges first touched an obstacle (their end, when no contact is recorded).
    Rejections,
    /// Nodes of the tree.
    Nodes,
}

/// Counts on a `cols` x `rows` grid over the bounds, row 0 at the bottom.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Heatmap {
    /// Columns.
    pub cols: usize,
    /// Rows.
    pub rows: usize,
    /// Counts, row-major.
    pub counts: Vec<u32>,
}

impl Heatmap {
    /// Counts `points` into a grid over `bounds`.
    pub fn from_points(points: impl IntoIterator<Item = [f64; 2]>, bounds: &Bounds, cols: usize, rows: usize) -> Self {
        let (cols, rows) = (cols.max(1), rows.max(1));
        let mut counts = vec![0u32; cols * rows];
        let (w, h) = (bounds.max[0] - bounds.min[0], bounds.max[1] - bounds.min[1]);
        for p in points {
            let fx = (p[0] - bounds.min[0]) / w;
            let fy = (p[1] - bounds.min[1]) / h;
            if !(0.0..=1.0).contains(&fx) || !(0.0..=1.0).contains(&fy) {
                continue;
            }
            let c = ((fx * cols as f64) as usize).min(cols - 1);
            let r = ((fy * rows as f64) as usize).min(rows - 1);
            counts[r * cols + c] += 1;
        }
        Heatmap { cols, rows, counts }
    }

    /// The largest count.
    pub fn max(&self) -> u32 {
        self.counts.iter().copied().max().unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_meets_rect() {
        let r = Rect { min: [1.0, 1.0], max: [2.0, 2.0] };
        assert!(r.meets_segment([0.0, 1.5], [3.0, 1.5]));
        assert!(r.meets_segment([1.5, 1.5], [1.6, 1.6]));
        assert!(!r.meets_segment([0.0, 0.0], [0.0, 3.0]));
        assert!(!r.meets_segment([0.0, 2.5], [2.5, 3.5]));
        assert!(r.meets_segment([0.0, 0.0], [3.0, 3.0]));
    }

    #[test]
    fn heatmap_bins_points() {
        let b = Bounds { min: [0.0, 0.0], max: [2.0, 2.0] };
        let h = Heatmap::from_points([[0.1, 0.1], [1.9, 0.1], [1.9, 1.9], [2.0, 2.0], [5.0, 5.0]], &b, 2, 2);
        assert_eq!(h.counts, vec![1, 1, 0, 2]);
    }
}
