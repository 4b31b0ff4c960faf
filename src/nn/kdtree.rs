//! An incremental (insert-only) k-d tree over node coordinates.

use super::NearestNeighbors;
use crate::space::AxisMetric;
use std::f64::consts::PI;

/// Relative slack when pruning by an axis difference, so rounding never prunes a subtree
/// that holds an equally near node (ties must resolve to the smallest id, as the scan does).
const PRUNE_SLACK: f64 = 1e-9;

#[derive(Debug, Clone)]
struct KdNode {
    left: u32,
    right: u32,
    axis: u8,
}

const NONE: u32 = u32::MAX;

/// Nodes are stored in insertion order; each splits space on one axis, cycling through axes.
#[derive(Debug, Clone)]
pub struct KdTree {
    dim: usize,
    axes: Vec<AxisMetric>,
    coords: Vec<f64>,
    nodes: Vec<KdNode>,
}

impl KdTree {
    /// An empty tree for `dim`-dimensional coordinates under the Euclidean metric.
    pub fn new(dim: usize) -> Self {
        Self::with_axes(vec![AxisMetric { weight: 1.0, wraps: false }; dim])
    }

    /// An empty tree for a metric bounded below per coordinate by `axes` (weights, and angles
    /// that wrap in (-pi, pi]): pruning uses the shorter way round for wrapping coordinates.
    pub fn with_axes(axes: Vec<AxisMetric>) -> Self {
        KdTree { dim: axes.len().max(1), axes, coords: Vec::new(), nodes: Vec::new() }
    }

    /// Lower bounds on the metric distance from `query` to anything left of the split
    /// (coordinate `< split`) and right of it (`>= split`) on `axis`.
    fn side_gaps(&self, query: &[f64], axis: usize, split: f64) -> (f64, f64) {
        let q = query[axis];
        let diff = q - split;
        let (mut left, mut right) = (diff.max(0.0), (-diff).max(0.0));
        let m = self.axes.get(axis).copied().unwrap_or(AxisMetric { weight: 1.0, wraps: false });
        if m.wraps {
            // The other way round: from q down through -pi (= pi) to the right side, or from
            // q up through pi to the left side.
            left = left.min((PI - q).max(0.0));
            right = right.min((q + PI).max(0.0));
        }
        (left * m.weight, right * m.weight)
    }

    fn at(&self, id: u32, axis: usize) -> f64 {
        self.coords[id as usize * self.dim + axis]
    }

    /// Whether a subtree at axis distance `gap` may hold a node within `radius`.
    fn may_reach(gap: f64, radius: f64) -> bool {
        gap <= radius * (1.0 + PRUNE_SLACK) + f64::MIN_POSITIVE
    }

    /// Nearest search with an explicit stack (no recursion: a degenerate insertion order,
    /// such as nodes along a corridor, makes the tree deep). Entries are (node, lower bound
    /// on the distance of anything in its subtree).
    fn search(&self, query: &[f64], dist: &dyn Fn(u32) -> f64) -> Option<(u32, f64)> {
        let mut best: Option<(u32, f64)> = None;
        let mut stack: Vec<(u32, f64)> = vec![(0, 0.0)];
        while let Some((id, bound)) = stack.pop() {
            if id == NONE || best.is_some_and(|(_, bd)| !Self::may_reach(bound, bd)) {
                continue;
            }
            let d = dist(id);
            let better = match best {
                None => true,
                Some((bid, bd)) => d < bd || (d == bd && id < bid),
            };
            if better {
                best = Some((id, d));
            }
            let node = &self.nodes[id as usize];
            let axis = node.axis as usize;
            let split = self.at(id, axis);
            let (left_gap, right_gap) = self.side_gaps(query, axis, split);
            let (near, far, far_gap) = if query[axis] < split {
                (node.left, node.right, right_gap)
            } else {
                (node.right, node.left, left_gap)
            };
            // Far side first onto the stack, so the near side is searched first.
            stack.push((far, far_gap.max(bound)));
            stack.push((near, bound));
        }
        best
    }

    fn collect(&self, query: &[f64], radius: f64, dist: &dyn Fn(u32) -> f64, out: &mut Vec<u32>) {
        let mut stack = vec![0u32];
        while let Some(id) = stack.pop() {
            if id == NONE {
                continue;
            }
            if dist(id) <= radius {
                out.push(id);
            }
            let node = &self.nodes[id as usize];
            let (left_gap, right_gap) = self.side_gaps(query, node.axis as usize, self.at(id, node.axis as usize));
            if Self::may_reach(left_gap, radius) {
                stack.push(node.left);
            }
            if Self::may_reach(right_gap, radius) {
                stack.push(node.right);
            }
        }
    }
}

impl NearestNeighbors for KdTree {
    fn insert(&mut self, coords: &[f64]) {
        let id = self.nodes.len() as u32;
        self.coords.extend_from_slice(&coords[..self.dim]);
        let mut depth = 0usize;
        if id > 0 {
            let mut cur = 0u32;
            loop {
                let axis = self.nodes[cur as usize].axis as usize;
                let go_left = coords[axis] < self.at(cur, axis);
                depth += 1;
                let next = if go_left { self.nodes[cur as usize].left } else { self.nodes[cur as usize].right };
                if next == NONE {
                    if go_left {
                        self.nodes[cur as usize].left = id;
                    } else {
                        self.nodes[cur as usize].right = id;
                    }
                    break;
                }
                cur = next;
            }
        }
        self.nodes.push(KdNode { left: NONE, right: NONE, axis: (depth % self.dim) as u8 });
    }

    fn len(&self) -> usize {
        self.nodes.len()
    }

    fn nearest(&self, query: &[f64], dist: &dyn Fn(u32) -> f64) -> Option<(u32, f64)> {
        if self.nodes.is_empty() {
            return None;
        }
        self.search(query, dist)
    }

    fn within(&self, query: &[f64], radius: f64, dist: &dyn Fn(u32) -> f64) -> Vec<u32> {
        let mut out = Vec::new();
        if !self.nodes.is_empty() {
            self.collect(query, radius, dist, &mut out);
        }
        out.sort_unstable();
        out
    }
}
