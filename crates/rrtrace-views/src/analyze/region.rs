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

/// Region reports of many runs pooled: counts summed (window by window), and how many runs
/// entered the region and when.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct PooledRegion {
    /// The region.
    pub rect: Option<Rect>,
    /// Runs pooled.
    pub runs: usize,
    /// Totals over every run.
    pub total: RegionCounts,
    /// Totals per window, summed over the runs that reached it.
    pub windows: Vec<RegionCounts>,
    /// Runs whose tree entered the region.
    pub entered: usize,
    /// The median iteration of first entry over those runs.
    pub first_entered_median: Option<f64>,
    /// The earliest first entry.
    pub first_entered_min: Option<u64>,
    /// The latest first entry.
    pub first_entered_max: Option<u64>,
    /// Fraction of the bounds' area the region covers.
    pub area_fraction: f64,
    /// Samples in all, over every run.
    pub samples_total: u64,
}

/// Pools `reports` (one per run, same region and window).
pub fn pool(reports: &[RegionReport]) -> PooledRegion {
    let add = |a: &mut RegionCounts, b: &RegionCounts| {
        a.samples += b.samples;
        a.nearest += b.nearest;
        a.extensions += b.extensions;
        a.rejected += b.rejected;
        a.to = a.to.max(b.to);
    };
    let mut out = PooledRegion {
        rect: reports.first().and_then(|r| r.rect),
        runs: reports.len(),
        area_fraction: reports.first().map_or(0.0, |r| r.area_fraction),
        ..PooledRegion::default()
    };
    out.total.from = 1;
    for r in reports {
        add(&mut out.total, &r.total);
        out.samples_total += r.samples_total;
        for (k, w) in r.windows.iter().enumerate() {
            if out.windows.len() <= k {
                out.windows.push(RegionCounts { from: w.from, to: w.to, ..Default::default() });
            }
            add(&mut out.windows[k], w);
        }
    }
    let firsts: Vec<u64> = reports.iter().filter_map(|r| r.first_entered).collect();
    out.entered = firsts.len();
    out.first_entered_min = firsts.iter().copied().min();
    out.first_entered_max = firsts.iter().copied().max();
    let mut v: Vec<f64> = firsts.iter().map(|&i| i as f64).collect();
    v.sort_by(f64::total_cmp);
    out.first_entered_median = match v.len() {
        0 => None,
        n if n % 2 == 1 => Some(v[n / 2]),
        n => Some((v[n / 2 - 1] + v[n / 2]) / 2.0),
    };
    out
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
    fn pooled_reports_sum_counts_and_count_entries() {
        let w = |from, to, samples| RegionCounts { from, to, samples, nearest: 1, extensions: 0, rejected: 2 };
        let a = RegionReport {
            rect: None,
            total: w(1, 20, 5),
            windows: vec![w(1, 10, 2), w(11, 20, 3)],
            first_entered: Some(12),
            area_fraction: 0.1,
            samples_total: 20,
        };
        let b = RegionReport { total: w(1, 10, 4), windows: vec![w(1, 10, 4)], first_entered: None, ..a.clone() };
        let c = RegionReport { first_entered: Some(4), ..b.clone() };
        let p = pool(&[a, b, c]);
        assert_eq!((p.runs, p.entered, p.first_entered_median, p.first_entered_min), (3, 2, Some(8.0), Some(4)));
        assert_eq!((p.total.samples, p.total.rejected, p.samples_total), (13, 6, 60));
        assert_eq!(p.windows.iter().map(|w| w.samples).collect::<Vec<_>>(), vec![10, 3]);
    }

    #[test]
    fn heatmap_bins_points() {
        let b = Bounds { min: [0.0, 0.0], max: [2.0, 2.0] };
        let h = Heatmap::from_points([[0.1, 0.1], [1.9, 0.1], [1.9, 1.9], [2.0, 2.0], [5.0, 5.0]], &b, 2, 2);
        assert_eq!(h.counts, vec![1, 1, 0, 2]);
    }
}
