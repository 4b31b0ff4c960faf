//! An incremental (insert-only) k-d tree over node coordinates.

use super::NearestNeighbors;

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
    coords: Vec<f64>,
    nodes: Vec<KdNode>,
}

impl KdTree {
    /// An empty tree for `dim`-dimensional coordinates.
    pub fn new(dim: usize) -> Self {
        KdTree { dim, coords: Vec::new(), nodes: Vec::new() }
    }

    fn at(&self, id: u32, axis: usize) -> f64 {
        self.coords[id as usize * self.dim + axis]
    }

    fn search(&self, id: u32, query: &[f64], dist: &dyn Fn(u32) -> f64, best: &mut Option<(u32, f64)>) {
        if id == NONE {
            return;
        }
        let node = &self.nodes[id as usize];
        let d = dist(id);
        let better = match *best {
            None => true,
            Some((bid, bd)) => d < bd || (d == bd && id < bid),
        };
        if better {
            *best = Some((id, d));
        }
        let axis = node.axis as usize;
        let diff = query[axis] - self.at(id, axis);
        let (near, far) = if diff < 0.0 { (node.left, node.right) } else { (node.right, node.left) };
        self.search(near, query, dist, best);
        if let Some((_, bd)) = *best {
            if diff.abs() > bd * (1.0 + PRUNE_SLACK) + f64::MIN_POSITIVE {
                return;
            }
        }
        self.search(far, query, dist, best);
    }

    fn collect(&self, id: u32, query: &[f64], radius: f64, dist: &dyn Fn(u32) -> f64, out: &mut Vec<u32>) {
        if id == NONE {
            return;
        }
        let node = &self.nodes[id as usize];
        if dist(id) <= radius {
            out.push(id);
        }
        let axis = node.axis as usize;
        let diff = query[axis] - self.at(id, axis);
        let reach = radius * (1.0 + PRUNE_SLACK) + f64::MIN_POSITIVE;
        if diff < reach {
            self.collect(node.left, query, radius, dist, out);
        }
        if -diff < reach {
            self.collect(node.right, query, radius, dist, out);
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
        let mut best = None;
        if !self.nodes.is_empty() {
            self.search(0, query, dist, &mut best);
        }
        best
    }

    fn within(&self, query: &[f64], radius: f64, dist: &dyn Fn(u32) -> f64) -> Vec<u32> {
        let mut out = Vec::new();
        if !self.nodes.is_empty() {
            self.collect(0, query, radius, dist, &mut out);
        }
        out.sort_unstable();
        out
    }
}
