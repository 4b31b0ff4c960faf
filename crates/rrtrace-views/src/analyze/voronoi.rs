//! Voronoi cells of tree nodes, clipped to the world bounds, and the statistics that test the
//! tutorial's claim about Voronoi bias.
//!
//! A node's cell is the set of points nearer to it than to any other node. For a uniform
//! sample, the nearest node is the one whose cell holds the sample, so "a node is extended with
//! probability proportional to its cell's area" holds by construction for uniform samples;
//! goal-biased samples break it. [`analyze_run`] measures both.

use crate::event::{Event, NodeId};
use crate::map::Bounds;
use crate::read::{replay, TreeState};
use serde::Serialize;

pub use crate::geometry::{cell, cells, signed_area, Polygon, VoronoiDiagram};

/// Whether a cell touches the bounds' border (its node is on the frontier of the tree: the
/// cell would be unbounded without the bounds).
pub fn touches_border(poly: &[[f64; 2]], bounds: &Bounds) -> bool {
    let eps = 1e-9 * (bounds.max[0] - bounds.min[0]).abs().max((bounds.max[1] - bounds.min[1]).abs()).max(1.0);
    poly.iter().any(|v| {
        (v[0] - bounds.min[0]).abs() < eps
            || (v[0] - bounds.max[0]).abs() < eps
            || (v[1] - bounds.min[1]).abs() < eps
            || (v[1] - bounds.max[1]).abs() < eps
    })
}

/// One extension: the nearest node's share of the area, against the tree at that moment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Selection {
    /// Iteration.
    pub iteration: u64,
    /// Nodes in the tree then.
    pub nodes: usize,
    /// The selected node's cell area / the bounds' area.
    pub share: f64,
    /// What the share's expectation would be if nodes were picked with probability equal to
    /// their area share: sum of squared shares.
    pub expected_if_proportional: f64,
    /// Whether the sample was goal-biased.
    pub goal_biased: bool,
    /// Whether the selected node's cell touches the border.
    pub frontier: bool,
    /// Fraction of the tree's nodes whose cells touch the border.
    pub frontier_fraction: f64,
    /// Whether the selected cell is larger than the median cell.
    pub above_median: bool,
}

/// The test of the tutorial's claim, over one run or many.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct VoronoiSummary {
    /// Selections (iterations with a nearest node) measured.
    pub selections: usize,
    /// Of which from uniform samples.
    pub uniform: usize,
    /// Mean area share of the selected node's cell, uniform samples.
    pub mean_share_uniform: f64,
    /// Mean of `expected_if_proportional` over the same iterations: the claim's prediction.
    pub mean_expected_if_proportional: f64,
    /// Mean share of a node picked uniformly at random (mean of 1/n).
    pub mean_share_random_node: f64,
    /// `mean_share_uniform / mean_share_random_node`: how many times larger the extended
    /// node's cell is than a random node's.
    pub ratio_to_random: f64,
    /// Fraction of (uniform) selections from frontier nodes.
    pub frontier_selected: f64,
    /// Mean fraction of nodes on the frontier (what uniform selection would give).
    pub frontier_nodes: f64,
    /// Fraction of (uniform) selections whose cell is above the median area (0.5 if uniform).
    pub above_median: f64,
    /// Mean area share of the selected cell for goal-biased samples.
    pub mean_share_goal_biased: Option<f64>,
}

/// A value in the median's sets: the value's bits (non-negative floats order as their bits)
/// and the site's key, which makes every entry distinct.
type MedianKey = (u64, usize);

/// The median of a multiset of non-negative numbers as sites come and go (`sorted[n / 2]`).
///
/// Only the values near the median are kept in order: a band of ranks around it, split at the
/// median into a lower and an upper ordered set. Values below the band and above it are only
/// counted. When the median leaves the band (or the band grows to several times its width) the
/// band is chosen again from all the values, in linear time: with a band of about n/8 values
/// that happens rarely, and the ordered sets stay small enough to live in cache (a set of 10^6
/// values, as the whole multiset was, costs a cache miss per level of every change).
#[derive(Debug, Default)]
struct Median {
    /// Values below the band, and above it.
    below: usize,
    above: usize,
    /// The band's least and greatest key (`None`: no band yet, every value is in the sets).
    band: Option<(MedianKey, MedianKey)>,
    low: std::collections::BTreeSet<MedianKey>,
    high: std::collections::BTreeSet<MedianKey>,
    /// How many times the band was chosen (for tests).
    rebuilds: usize,
}

/// Values from which the median keeps a band rather than every value in order.
const MEDIAN_BAND_FROM: usize = 4096;

impl Median {
    fn key(v: f64, k: usize) -> MedianKey {
        // Non-negative floats order as their bits (+0 for -0).
        ((v + 0.0).to_bits(), k)
    }
    fn len(&self) -> usize {
        self.below + self.low.len() + self.high.len() + self.above
    }
    fn insert(&mut self, v: f64, k: usize) {
        let x = Self::key(v, k);
        match self.band {
            Some((lo, _)) if x < lo => self.below += 1,
            Some((_, hi)) if x > hi => self.above += 1,
            _ => {
                // Every lower value stays below every upper one (an empty upper set: any value
                // may go low; `balance` moves the greatest up).
                match self.high.first() {
                    Some(m) if x >= *m => self.high.insert(x),
                    _ => self.low.insert(x),
                };
            }
        }
    }
    fn remove(&mut self, v: f64, k: usize) {
        let x = Self::key(v, k);
        match self.band {
            Some((lo, _)) if x < lo => self.below -= 1,
            Some((_, hi)) if x > hi => self.above -= 1,
            _ => {
                if !self.low.remove(&x) {
                    self.high.remove(&x);
                }
            }
        }
    }
    /// Puts the median at the upper set's least again; `all` fills a vector with every value's
    /// key, for when the band must be chosen again.
    fn balance(&mut self, all: &dyn Fn(&mut Vec<MedianKey>)) {
        let n = self.len();
        let half = n / 2;
        let band = self.low.len() + self.high.len();
        let wide = band > 8 * Self::half_width(n) + 64;
        if (self.band.is_none() && n >= MEDIAN_BAND_FROM) || (self.band.is_some() && wide) {
            return self.rebuild(all);
        }
        while self.below + self.low.len() > half {
            let Some(x) = self.low.pop_last() else { return self.rebuild(all) };
            self.high.insert(x);
        }
        while self.below + self.low.len() < half {
            let Some(x) = self.high.pop_first() else { return self.rebuild(all) };
            self.low.insert(x);
        }
        if self.high.is_empty() && n > 0 {
            self.rebuild(all);
        }
    }
    fn half_width(n: usize) -> usize {
        (n / 16).max(256)
    }
    /// Chooses the band again: the values ranked within a half-width of the median.
    fn rebuild(&mut self, all: &dyn Fn(&mut Vec<MedianKey>)) {
        self.rebuilds += 1;
        let mut keys = Vec::with_capacity(self.len());
        all(&mut keys);
        let n = keys.len();
        self.low.clear();
        self.high.clear();
        if n < MEDIAN_BAND_FROM {
            *self = Median { rebuilds: self.rebuilds, ..Median::default() };
            for &x in &keys {
                self.high.insert(x);
            }
            let half = n / 2;
            while self.low.len() < half {
                let Some(x) = self.high.pop_first() else { break };
                self.low.insert(x);
            }
            return;
        }
        let half = n / 2;
        let w = Self::half_width(n);
        let (a, b) = (half.saturating_sub(w), (half + w).min(n - 1));
        keys.select_nth_unstable(a);
        keys[a..].select_nth_unstable(b - a);
        let band = &mut keys[a..=b];
        band.sort_unstable();
        self.band = Some((band[0], band[band.len() - 1]));
        self.below = a;
        self.above = n - 1 - b;
        self.low.extend(band[..half - a].iter().copied());
        self.high.extend(band[half - a..].iter().copied());
    }
    fn median(&self) -> f64 {
        self.high.first().map_or(0.0, |x| f64::from_bits(x.0))
    }
}

/// One tree's Voronoi diagram and the figures a selection reads from it, kept up to date as
/// nodes come and go: each change touches only the cells it changes.
struct TreeCells {
    diagram: VoronoiDiagram,
    /// Area share of each site's cell, by node id.
    share: Vec<f64>,
    /// Whether each site's cell touches the border.
    border: Vec<bool>,
    sum_sq: f64,
    frontier: usize,
    median: Median,
    changed: Vec<usize>,
}

impl TreeCells {
    fn new(bounds: Bounds) -> Self {
        TreeCells {
            diagram: VoronoiDiagram::new(bounds),
            share: Vec::new(),
            border: Vec::new(),
            sum_sq: 0.0,
            frontier: 0,
            median: Median::default(),
            changed: Vec::new(),
        }
    }

    /// Adds node `key` at `p`.
    fn insert(&mut self, key: usize, p: [f64; 2], bounds: &Bounds, area: f64) {
        let mut changed = std::mem::take(&mut self.changed);
        self.diagram.insert(key, p, &mut changed);
        self.changed = changed;
        self.reaccount(bounds, area);
    }

    /// Takes node `key` out.
    fn remove(&mut self, key: usize, bounds: &Bounds, area: f64) {
        let mut changed = std::mem::take(&mut self.changed);
        self.diagram.remove(key, &mut changed);
        self.changed = changed;
        self.reaccount(bounds, area);
    }

    /// Whether `k`'s figures are in the totals (a NaN share marks one that is not).
    fn counted(&self, k: usize) -> bool {
        self.share.get(k).is_some_and(|s| !s.is_nan())
    }

    /// Re-counts every changed cell: the old figures out (if counted), the new ones in.
    fn reaccount(&mut self, bounds: &Bounds, area: f64) {
        let changed = std::mem::take(&mut self.changed);
        for &k in &changed {
            if self.counted(k) {
                let (s, b) = (self.share[k], self.border[k]);
                self.sum_sq -= s * s;
                self.frontier -= usize::from(b);
                self.median.remove(s, k);
                self.share[k] = f64::NAN;
            }
            if !self.diagram.contains(k) {
                continue;
            }
            if self.share.len() <= k {
                self.share.resize(k + 1, f64::NAN);
                self.border.resize(k + 1, false);
            }
            let c = self.diagram.cell(k);
            let (s, b) = (signed_area(c).abs() / area, touches_border(c, bounds));
            self.share[k] = s;
            self.border[k] = b;
            self.sum_sq += s * s;
            self.frontier += usize::from(b);
            self.median.insert(s, k);
        }
        let share = &self.share;
        self.median.balance(&|keys| {
            keys.extend(share.iter().enumerate().filter(|(_, s)| !s.is_nan()).map(|(k, &s)| Median::key(s, k)))
        });
        self.changed = changed;
    }
}

/// The selection `e` makes, if it is one to measure: (iteration, node, tree searched). The
/// node extended is the first nearest-node query of an iteration (RRT-Connect's later ones aim
/// at the other tree's new node, not at a sample); for planners we did not write, which report
/// no nearest query, the tree node at either end of the iteration's first motion check (OMPL
/// checks nearest -> new, or new -> nearest in RRTConnect's goal tree). Neither event changes
/// the tree: it stands as the search saw it. `last_sample` follows the samples; one selection
/// per iteration is measured, on iterations `full_every` divides.
fn selected(
    e: &Event<Vec<f64>>,
    tree: &TreeState,
    last_sample: &mut Option<(u64, bool)>,
    measured_iteration: &mut Option<u64>,
    full_every: u64,
) -> Option<(u64, NodeId, crate::event::TreeId)> {
    let extended = match e {
        Event::Sample(s) => {
            *last_sample = Some((s.iteration, s.goal_biased));
            None
        }
        Event::Nearest(n) => Some((n.iteration, n.node, n.tree)),
        Event::MotionChecked(m) if *measured_iteration != Some(m.iteration) => {
            let at = |q: &[f64]| tree.live().find(|(_, n)| q.get(..2) == n.state.get(..2)).map(|(k, n)| (k, n.tree));
            at(&m.from).or_else(|| at(&m.to)).map(|(k, t)| (m.iteration, k, t))
        }
        _ => None,
    };
    let (iteration, node, searched) = extended?;
    if *measured_iteration == Some(iteration) || !(full_every <= 1 || iteration % full_every == 0) {
        return None;
    }
    *measured_iteration = Some(iteration);
    Some((iteration, node, searched))
}

/// Measures every selection of a run: the first `nearest` of each iteration (or, without one,
/// the tree node its first `motion_checked` leaves from), against the cells
/// of the searched tree's live nodes as they stood before that iteration's node was added.
/// Only iterations that `full_every` divides are measured; `full_every = 1` measures them all.
///
/// Each tree's Voronoi diagram is kept up to date as nodes are added and pruned
/// ([`VoronoiDiagram`]): a node's arrival re-computes only its neighbours' cells, and the
/// figures a selection needs (the selected cell's share, the sum of squared shares, the
/// frontier count, the median share) are kept with them, so a run costs about its number of
/// nodes times a neighbourhood, not the cube of its size.
pub fn analyze_run(
    events: impl IntoIterator<Item = Event<Vec<f64>>>,
    bounds: &Bounds,
    full_every: u64,
) -> Vec<Selection> {
    analyze_run_with_progress(events, bounds, full_every, &mut |_| {})
}

/// As [`analyze_run`], calling `progress` with each event's iteration.
pub fn analyze_run_with_progress(
    events: impl IntoIterator<Item = Event<Vec<f64>>>,
    bounds: &Bounds,
    full_every: u64,
    progress: &mut dyn FnMut(u64),
) -> Vec<Selection> {
    let area = (bounds.max[0] - bounds.min[0]) * (bounds.max[1] - bounds.min[1]);
    let xy = |q: &[f64]| [q.first().copied().unwrap_or(0.0), q.get(1).copied().unwrap_or(0.0)];
    let mut out = Vec::new();
    let mut measured_iteration = None;
    // The iteration of the last sample, and whether it was the goal.
    let mut last_sample: Option<(u64, bool)> = None;
    let mut trees = [TreeCells::new(*bounds), TreeCells::new(*bounds)];
    let mut measure = |e: &Event<Vec<f64>>, tree: &TreeState| {
        progress(e.iteration());
        match e {
            Event::NodeAdded(a) => {
                let live = tree.node(a.node).is_some_and(|n| !n.pruned);
                if let (true, Some(t)) = (live, trees.get_mut(a.tree as usize)) {
                    t.insert(a.node as usize, xy(&a.state), bounds, area);
                }
                return;
            }
            // Pruning (Informed RRT*) and lazy RRT's removed subtrees: every node the tree
            // took out leaves its diagram.
            Event::NodesPruned(_)
            | Event::LazyEdge(crate::event::LazyEdge { status: crate::event::LazyStatus::Removed, .. }) => {
                for t in trees.iter_mut() {
                    let gone: Vec<usize> = (0..t.share.len())
                        .filter(|&k| t.counted(k))
                        .filter(|&k| t.diagram.contains(k) && tree.node(k as NodeId).is_none_or(|n| n.pruned))
                        .collect();
                    for k in gone {
                        t.remove(k, bounds, area);
                    }
                }
                return;
            }
            _ => {}
        }
        let Some((iteration, node, searched)) =
            selected(e, tree, &mut last_sample, &mut measured_iteration, full_every)
        else {
            return;
        };
        let Some(t) = trees.get(searched as usize) else { return };
        let i = node as usize;
        if !t.diagram.contains(i) || !t.counted(i) {
            return;
        }
        let n = t.diagram.len();
        out.push(Selection {
            iteration,
            nodes: n,
            share: t.share[i],
            expected_if_proportional: t.sum_sq,
            goal_biased: last_sample.is_some_and(|(it, goal)| goal && it == iteration),
            frontier: t.border[i],
            frontier_fraction: t.frontier as f64 / n as f64,
            above_median: t.share[i] > t.median.median(),
        });
    };
    replay(events, &mut [&mut measure]);
    out
}

/// The measurement as it was before the incremental diagram: every cell from scratch at each
/// measured iteration (cubic in the run's size). Kept to check the incremental one against.
pub fn analyze_run_from_scratch(
    events: impl IntoIterator<Item = Event<Vec<f64>>>,
    bounds: &Bounds,
    full_every: u64,
) -> Vec<Selection> {
    let area = (bounds.max[0] - bounds.min[0]) * (bounds.max[1] - bounds.min[1]);
    let xy = |q: &[f64]| [q.first().copied().unwrap_or(0.0), q.get(1).copied().unwrap_or(0.0)];
    let mut out = Vec::new();
    let mut measured_iteration = None;
    let mut last_sample: Option<(u64, bool)> = None;
    let mut measure = |e: &Event<Vec<f64>>, tree: &TreeState| {
        let Some((iteration, node, searched)) =
            selected(e, tree, &mut last_sample, &mut measured_iteration, full_every)
        else {
            return;
        };
        let ids: Vec<NodeId> = tree.live().filter(|(_, n)| n.tree == searched).map(|(k, _)| k).collect();
        let Some(i) = ids.iter().position(|&k| k == node) else { return };
        let sites: Vec<[f64; 2]> = ids.iter().filter_map(|&k| tree.node(k)).map(|n| xy(&n.state)).collect();
        let all = cells(&sites, bounds);
        let shares: Vec<f64> = all.iter().map(|c| signed_area(c).abs() / area).collect();
        let mut sorted = shares.clone();
        sorted.sort_by(f64::total_cmp);
        let median = sorted[sorted.len() / 2];
        let frontier = all.iter().filter(|c| touches_border(c, bounds)).count();
        out.push(Selection {
            iteration,
            nodes: sites.len(),
            share: shares[i],
            expected_if_proportional: shares.iter().map(|s| s * s).sum(),
            goal_biased: last_sample.is_some_and(|(it, goal)| goal && it == iteration),
            frontier: touches_border(&all[i], bounds),
            frontier_fraction: frontier as f64 / sites.len() as f64,
            above_median: shares[i] > median,
        });
    };
    replay(events, &mut [&mut measure]);
    out
}

/// Summarises selections (from one run or many).
pub fn summarise(sel: &[Selection]) -> VoronoiSummary {
    let uni: Vec<&Selection> = sel.iter().filter(|s| !s.goal_biased).collect();
    let goal: Vec<&Selection> = sel.iter().filter(|s| s.goal_biased).collect();
    let mean = |v: &[&Selection], f: &dyn Fn(&Selection) -> f64| {
        if v.is_empty() {
            0.0
        } else {
            v.iter().map(|s| f(s)).sum::<f64>() / v.len() as f64
        }
    };
    let share = mean(&uni, &|s| s.share);
    let random = mean(&uni, &|s| 1.0 / s.nodes as f64);
    VoronoiSummary {
        selections: sel.len(),
        uniform: uni.len(),
        mean_share_uniform: share,
        mean_expected_if_proportional: mean(&uni, &|s| s.expected_if_proportional),
        mean_share_random_node: random,
        ratio_to_random: if random > 0.0 { share / random } else { 0.0 },
        frontier_selected: mean(&uni, &|s| f64::from(u8::from(s.frontier))),
        frontier_nodes: mean(&uni, &|s| s.frontier_fraction),
        above_median: mean(&uni, &|s| f64::from(u8::from(s.above_median))),
        mean_share_goal_biased: if goal.is_empty() { None } else { Some(mean(&goal, &|s| s.share)) },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The incremental measurement gives what every cell from scratch gave, on recordings of
    /// one tree, two trees (RRT-Connect) and a pruned tree (Informed RRT*).
    /// Values come and go (most shrink a little, as cells do when sites arrive; new ones are
    /// ever larger, so the median drifts out of its band): the median is always the sorted
    /// values' `[n / 2]`, through many re-chosen bands.
    #[test]
    fn the_banded_median_is_the_sorted_values_middle() {
        let mut seed = 3u64;
        let mut next = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut m = Median::default();
        let mut values: Vec<f64> = Vec::new(); // NaN: not in the multiset
        for step in 0..60_000usize {
            let k =
                if values.is_empty() || next() < 0.4 { values.len() } else { (next() * values.len() as f64) as usize };
            if k == values.len() {
                values.push(f64::NAN);
            }
            if !values[k].is_nan() {
                m.remove(values[k], k);
            }
            values[k] = match step % 7 {
                0 => f64::NAN,                                                    // gone
                1 => 0.25,                                                        // ties
                _ if values[k].is_nan() => next() * (1.0 + step as f64 / 2000.0), // new, ever larger
                _ => values[k] * (0.9 + 0.1 * next()),                            // shrinks
            };
            if !values[k].is_nan() {
                m.insert(values[k], k);
            }
            let v = &values;
            m.balance(&|keys| {
                keys.extend(v.iter().enumerate().filter(|(_, s)| !s.is_nan()).map(|(k, &s)| Median::key(s, k)))
            });
            if step % 97 == 0 || step > 59_900 {
                let mut sorted: Vec<f64> = values.iter().copied().filter(|s| !s.is_nan()).collect();
                sorted.sort_by(f64::total_cmp);
                let want = sorted.get(sorted.len() / 2).copied().unwrap_or(0.0);
                assert_eq!(m.median(), want, "step {step}, {} values", sorted.len());
                assert_eq!(m.len(), sorted.len());
            }
        }
        assert!(m.band.is_some() && m.rebuilds > 3, "{} rebuilds", m.rebuilds);
    }

    #[test]
    fn incremental_selections_equal_those_from_scratch() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../recordings");
        for name in ["tutorial.mcap", "tutorial_rrt_connect.mcap", "tutorial_informed_rrt_star.mcap", "corridor.mcap"] {
            let rec = crate::read::read_mcap(dir.join(name)).unwrap();
            let map = crate::map::Map::parse(&rec.header.map_source, name).unwrap();
            let fast = analyze_run(rec.events.iter().cloned(), &map.bounds, 1);
            let slow = analyze_run_from_scratch(rec.events.iter().cloned(), &map.bounds, 1);
            assert_eq!(fast.len(), slow.len(), "{name}");
            assert!(!fast.is_empty(), "{name}");
            for (a, b) in fast.iter().zip(&slow) {
                let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * (1.0 + y.abs());
                assert_eq!(
                    (a.iteration, a.nodes, a.goal_biased, a.frontier),
                    (b.iteration, b.nodes, b.goal_biased, b.frontier),
                    "{name}"
                );
                assert!(
                    close(a.share, b.share) && close(a.expected_if_proportional, b.expected_if_proportional),
                    "{name} {a:?} {b:?}"
                );
                assert!(close(a.frontier_fraction, b.frontier_fraction), "{name}");
                assert_eq!(a.above_median, b.above_median, "{name} at {}", a.iteration);
            }
        }
    }

    #[test]
    fn a_regular_grid_has_equal_square_cells() {
        let bounds = Bounds { min: [0.0, 0.0], max: [4.0, 4.0] };
        let sites: Vec<[f64; 2]> = (0..16).map(|k| [0.5 + (k % 4) as f64, 0.5 + (k / 4) as f64]).collect();
        let all = cells(&sites, &bounds);
        for (i, c) in all.iter().enumerate() {
            assert!((signed_area(c).abs() - 1.0).abs() < 1e-12, "cell {i}: {c:?}");
        }
        let total: f64 = all.iter().map(|c| signed_area(c).abs()).sum();
        assert!((total - 16.0).abs() < 1e-9);
        // The 12 outer cells touch the border, the 4 inner ones do not.
        assert_eq!(all.iter().filter(|c| touches_border(c, &bounds)).count(), 12);
    }

    #[test]
    fn cells_partition_the_bounds_for_random_sites() {
        let bounds = Bounds { min: [-1.0, 2.0], max: [5.0, 6.0] };
        let mut x = 12345u64;
        let mut next = || {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        let sites: Vec<[f64; 2]> = (0..300).map(|_| [-1.0 + 6.0 * next(), 2.0 + 4.0 * next()]).collect();
        let total: f64 = cells(&sites, &bounds).iter().map(|c| signed_area(c).abs()).sum();
        assert!((total - 24.0).abs() < 1e-9, "{total}");
        // Two sites: the bisector halves the box.
        let two = [[1.0, 4.0], [3.0, 4.0]];
        assert!((signed_area(&cell(&two, 0, &bounds)) - 12.0).abs() < 1e-12);
    }
}
