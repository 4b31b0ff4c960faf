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

pub use crate::geometry::{cell, cells, signed_area, Polygon};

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

/// Measures every selection of a run: the first `nearest` of each iteration (or, without one,
/// the tree node its first `motion_checked` leaves from), against the cells
/// of the searched tree's live nodes as they stood before that iteration's node was added.
/// Only iterations that `full_every` divides are measured (each needs every cell, for the
/// frontier and the median); `full_every = 1` measures them all.
pub fn analyze_run(
    events: impl IntoIterator<Item = Event<Vec<f64>>>,
    bounds: &Bounds,
    full_every: u64,
) -> Vec<Selection> {
    let area = (bounds.max[0] - bounds.min[0]) * (bounds.max[1] - bounds.min[1]);
    let xy = |q: &[f64]| [q.first().copied().unwrap_or(0.0), q.get(1).copied().unwrap_or(0.0)];
    let mut out = Vec::new();
    let mut measured_iteration = None;
    // The iteration of the last sample, and whether it was the goal.
    let mut last_sample: Option<(u64, bool)> = None;
    let mut measure = |e: &Event<Vec<f64>>, tree: &TreeState| {
        // The node extended: the first nearest-node query of an iteration (RRT-Connect's later
        // ones aim at the other tree's new node, not at a sample); for planners we did not
        // write, which report no nearest query, the tree node at either end of the
        // iteration's first motion check (OMPL checks nearest -> new, or new -> nearest in
        // RRTConnect's goal tree). Neither event changes the tree: it stands as the search saw it.
        let extended = match e {
            Event::Sample(s) => {
                last_sample = Some((s.iteration, s.goal_biased));
                None
            }
            Event::Nearest(n) => Some((n.iteration, n.node, n.tree)),
            Event::MotionChecked(m) if measured_iteration != Some(m.iteration) => {
                let at =
                    |q: &[f64]| tree.live().find(|(_, n)| q.get(..2) == n.state.get(..2)).map(|(k, n)| (k, n.tree));
                at(&m.from).or_else(|| at(&m.to)).map(|(k, t)| (m.iteration, k, t))
            }
            _ => None,
        };
        let Some((iteration, node, searched)) = extended else { return };
        if measured_iteration == Some(iteration) || !(full_every <= 1 || iteration % full_every == 0) {
            return;
        }
        measured_iteration = Some(iteration);
        // The cells of the searched tree's live nodes.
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
