//! An insert-only k-d tree over node coordinates that stays balanced whatever the insertion
//! order: points live in leaf buckets, a full bucket splits at its median, and a subtree that
//! grows lopsided is rebuilt from its points (a scapegoat k-d tree). Depth stays
//! `O(log n)`, so insert and query stay `O(log n)` amortised on RRT's insertion order, which
//! adds nodes next to the ones already there (the worst case of a tree that never rebalances).
//!
//! Exactness: the tree only prunes with lower bounds on the metric (see [`AxisMetric`]); every
//! candidate that survives is measured with the caller's own distance, and ties go to the
//! smallest id, so answers are the linear scan's to the bit.

use super::NearestNeighbors;
use crate::space::AxisMetric;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::f64::consts::PI;

/// Relative slack when pruning by a lower bound, so rounding never prunes a subtree that
/// holds an equally near node (ties must resolve to the smallest id, as the scan does).
const PRUNE_SLACK: f64 = 1e-9;
/// Points a leaf holds before it splits.
const BUCKET: usize = 16;
/// A child holding more than this fraction of its parent's points makes the parent a
/// scapegoat: its subtree is rebuilt balanced.
const ALPHA: f64 = 0.72;
/// Subtrees smaller than this are never rebuilt (a few buckets are cheap to search anyway).
const MIN_REBUILD: usize = 4 * BUCKET;

const NONE: u32 = u32::MAX;

#[derive(Debug, Clone)]
enum Node {
    /// Points with `coord[axis] < value` on the left, the rest on the right.
    Split { axis: u32, value: f64, left: u32, right: u32, count: u32 },
    /// A bucket of points.
    Leaf { bucket: u32 },
}

#[derive(Debug, Clone, Default)]
struct Bucket {
    ids: Vec<u32>,
    /// `ids.len() * dim` coordinates, point by point.
    coords: Vec<f64>,
}

/// A balanced, insert-only k-d tree; ids are `0..len` in insertion order.
#[derive(Debug, Clone)]
pub struct KdTree {
    dim: usize,
    axes: Vec<AxisMetric>,
    len: usize,
    root: u32,
    nodes: Vec<Node>,
    buckets: Vec<Bucket>,
    free_nodes: Vec<u32>,
    free_buckets: Vec<u32>,
    /// Scratch for inserts and rebuilds (kept to avoid reallocating).
    path: Vec<u32>,
    scratch_ids: Vec<u32>,
    scratch_coords: Vec<f64>,
}

/// A lower bound on the squared metric distance between two points.
#[inline]
fn bound_sq(axes: &[AxisMetric], a: &[f64], b: &[f64]) -> f64 {
    let mut s = 0.0;
    for ((m, x), y) in axes.iter().zip(a).zip(b) {
        let mut g = (x - y).abs();
        if m.wraps && g > PI {
            g = 2.0 * PI - g;
        }
        let g = g * m.weight;
        s += g * g;
    }
    s
}

/// Whether something at squared lower bound `bound_sq` may be within `radius`.
#[inline]
fn may_reach(bound_sq: f64, radius: f64) -> bool {
    let r = radius * (1.0 + PRUNE_SLACK) + f64::MIN_POSITIVE;
    bound_sq <= r * r
}

/// A candidate in the k-nearest search, ordered by (distance, id).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Cand {
    d: f64,
    id: u32,
}
impl Eq for Cand {}
impl Ord for Cand {
    fn cmp(&self, o: &Self) -> Ordering {
        self.d.total_cmp(&o.d).then(self.id.cmp(&o.id))
    }
}
impl PartialOrd for Cand {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl KdTree {
    /// An empty tree for `dim`-dimensional coordinates under the Euclidean metric.
    pub fn new(dim: usize) -> Self {
        Self::with_axes(vec![AxisMetric { weight: 1.0, wraps: false }; dim])
    }

    /// An empty tree for a metric bounded below by `axes` (weights, and angles that wrap in
    /// (-pi, pi]): pruning uses the shorter way round for wrapping coordinates.
    pub fn with_axes(mut axes: Vec<AxisMetric>) -> Self {
        if axes.is_empty() {
            axes.push(AxisMetric { weight: 1.0, wraps: false });
        }
        KdTree {
            dim: axes.len(),
            axes,
            len: 0,
            root: NONE,
            nodes: Vec::new(),
            buckets: Vec::new(),
            free_nodes: Vec::new(),
            free_buckets: Vec::new(),
            path: Vec::new(),
            scratch_ids: Vec::new(),
            scratch_coords: Vec::new(),
        }
    }

    /// The depth of the deepest leaf (0 for a single bucket); `O(log n)` by construction.
    pub fn depth(&self) -> usize {
        if self.root == NONE {
            return 0;
        }
        let mut deepest = 0;
        let mut stack = vec![(self.root, 0usize)];
        while let Some((n, d)) = stack.pop() {
            match self.nodes[n as usize] {
                Node::Split { left, right, .. } => {
                    stack.push((left, d + 1));
                    stack.push((right, d + 1));
                }
                Node::Leaf { .. } => deepest = deepest.max(d),
            }
        }
        deepest
    }

    fn count(&self, n: u32) -> usize {
        match self.nodes[n as usize] {
            Node::Split { count, .. } => count as usize,
            Node::Leaf { bucket } => self.buckets[bucket as usize].ids.len(),
        }
    }

    fn new_node(&mut self, node: Node) -> u32 {
        if let Some(n) = self.free_nodes.pop() {
            self.nodes[n as usize] = node;
            n
        } else {
            self.nodes.push(node);
            (self.nodes.len() - 1) as u32
        }
    }

    fn new_bucket(&mut self) -> u32 {
        if let Some(b) = self.free_buckets.pop() {
            b
        } else {
            self.buckets.push(Bucket::default());
            (self.buckets.len() - 1) as u32
        }
    }

    /// Lower bounds on the weighted axis gap from `q` to the left (`< split`) and right
    /// (`>= split`) half-spaces on `axis`.
    #[inline]
    fn side_gaps(&self, q: f64, axis: usize, split: f64) -> (f64, f64) {
        let diff = q - split;
        let (mut left, mut right) = (diff.max(0.0), (-diff).max(0.0));
        let m = self.axes[axis];
        if m.wraps {
            // The other way round: from q down through -pi (= pi) to the right side, or from
            // q up through pi to the left side.
            left = left.min((PI - q).max(0.0));
            right = right.min((q + PI).max(0.0));
        }
        (left * m.weight, right * m.weight)
    }

    /// Moves every point under `n` into the scratch arrays and frees the subtree's nodes
    /// (except `n` itself) and buckets.
    fn drain_subtree(&mut self, n: u32) {
        self.scratch_ids.clear();
        self.scratch_coords.clear();
        let mut stack = vec![n];
        while let Some(m) = stack.pop() {
            match self.nodes[m as usize] {
                Node::Split { left, right, .. } => {
                    stack.push(left);
                    stack.push(right);
                }
                Node::Leaf { bucket } => {
                    let b = &mut self.buckets[bucket as usize];
                    self.scratch_ids.append(&mut b.ids);
                    self.scratch_coords.append(&mut b.coords);
                    self.free_buckets.push(bucket);
                }
            }
            if m != n {
                self.free_nodes.push(m);
            }
        }
    }

    /// Rebuilds the subtree at slot `n` balanced, from its own points.
    fn rebuild(&mut self, n: u32) {
        self.drain_subtree(n);
        let ids = std::mem::take(&mut self.scratch_ids);
        let coords = std::mem::take(&mut self.scratch_coords);
        let mut order: Vec<u32> = (0..ids.len() as u32).collect();
        self.build(n, &mut order, &ids, &coords);
        self.scratch_ids = ids;
        self.scratch_coords = coords;
    }

    /// Builds a balanced subtree into slot `slot` over the points `order` indexes in
    /// (`ids`, `coords`). Recursion depth is `log2(points / BUCKET)`.
    fn build(&mut self, slot: u32, order: &mut [u32], ids: &[u32], coords: &[f64]) {
        let dim = self.dim;
        let at = |i: u32, axis: usize| coords[i as usize * dim + axis];
        // The axis of widest weighted spread.
        let mut best: Option<(usize, f64)> = None;
        if order.len() > BUCKET {
            for axis in 0..dim {
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for &i in order.iter() {
                    let c = at(i, axis);
                    lo = lo.min(c);
                    hi = hi.max(c);
                }
                let spread = (hi - lo) * self.axes[axis].weight;
                if spread > 0.0 && best.is_none_or(|(_, s)| spread > s) {
                    best = Some((axis, spread));
                }
            }
        }
        let Some((axis, _)) = best else {
            // Few enough points, or all identical: one bucket.
            let bucket = self.new_bucket();
            let b = &mut self.buckets[bucket as usize];
            for &i in order.iter() {
                b.ids.push(ids[i as usize]);
                b.coords.extend_from_slice(&coords[i as usize * dim..(i as usize + 1) * dim]);
            }
            self.nodes[slot as usize] = Node::Leaf { bucket };
            return;
        };
        let mid = order.len() / 2;
        order.select_nth_unstable_by(mid, |&a, &b| at(a, axis).total_cmp(&at(b, axis)));
        let mut value = at(order[mid], axis);
        // Left: strictly below `value`. If the median is also the minimum, split just above it.
        let mut split_at = partition(order, |i| at(i, axis) < value);
        if split_at == 0 {
            value = order.iter().map(|&i| at(i, axis)).filter(|&c| c > value).fold(f64::INFINITY, f64::min);
            split_at = partition(order, |i| at(i, axis) < value);
        }
        let count = order.len() as u32;
        let (lo, hi) = order.split_at_mut(split_at);
        let left = self.new_node(Node::Leaf { bucket: NONE });
        let right = self.new_node(Node::Leaf { bucket: NONE });
        self.nodes[slot as usize] = Node::Split { axis: axis as u32, value, left, right, count };
        self.build(left, lo, ids, coords);
        self.build(right, hi, ids, coords);
    }

    fn nearest_in(
        &self,
        n: u32,
        q: &[f64],
        offsets: &mut [f64],
        rd: f64,
        best: &mut Option<(u32, f64)>,
        dist: &dyn Fn(u32) -> f64,
    ) {
        match self.nodes[n as usize] {
            Node::Leaf { bucket } => {
                let b = &self.buckets[bucket as usize];
                for (j, &id) in b.ids.iter().enumerate() {
                    if let Some((_, bd)) = *best {
                        let lb = bound_sq(&self.axes, q, &b.coords[j * self.dim..(j + 1) * self.dim]);
                        if !may_reach(lb, bd) {
                            continue;
                        }
                    }
                    let d = dist(id);
                    let better = match *best {
                        None => true,
                        Some((bid, bd)) => d < bd || (d == bd && id < bid),
                    };
                    if better {
                        *best = Some((id, d));
                    }
                }
            }
            Node::Split { axis, value, left, right, .. } => {
                let axis = axis as usize;
                let (gl, gr) = self.side_gaps(q[axis], axis, value);
                let (near, far, far_gap) = if q[axis] < value { (left, right, gr) } else { (right, left, gl) };
                self.nearest_in(near, q, offsets, rd, best, dist);
                let old = offsets[axis];
                let new = far_gap.max(old);
                let rd_far = rd - old * old + new * new;
                if best.is_none_or(|(_, bd)| may_reach(rd_far, bd)) {
                    offsets[axis] = new;
                    self.nearest_in(far, q, offsets, rd_far, best, dist);
                    offsets[axis] = old;
                }
            }
        }
    }

    /// Visits every leaf whose cell may hold a point with squared lower bound within
    /// `radius()` (re-read after each leaf, as the k-nearest search tightens it).
    fn visit_within(
        &self,
        n: u32,
        q: &[f64],
        offsets: &mut [f64],
        rd: f64,
        radius: &mut dyn FnMut() -> f64,
        leaf: &mut dyn FnMut(&Bucket, &mut dyn FnMut() -> f64),
    ) {
        match self.nodes[n as usize] {
            Node::Leaf { bucket } => leaf(&self.buckets[bucket as usize], radius),
            Node::Split { axis, value, left, right, .. } => {
                let axis = axis as usize;
                let (gl, gr) = self.side_gaps(q[axis], axis, value);
                let (near, far, far_gap) = if q[axis] < value { (left, right, gr) } else { (right, left, gl) };
                self.visit_within(near, q, offsets, rd, radius, leaf);
                let old = offsets[axis];
                let new = far_gap.max(old);
                let rd_far = rd - old * old + new * new;
                if may_reach(rd_far, radius()) {
                    offsets[axis] = new;
                    self.visit_within(far, q, offsets, rd_far, radius, leaf);
                    offsets[axis] = old;
                }
            }
        }
    }
}

/// Moves the elements satisfying `pred` to the front; returns how many there are.
fn partition(v: &mut [u32], pred: impl Fn(u32) -> bool) -> usize {
    let mut k = 0;
    for i in 0..v.len() {
        if pred(v[i]) {
            v.swap(i, k);
            k += 1;
        }
    }
    k
}

impl NearestNeighbors for KdTree {
    fn insert(&mut self, coords: &[f64]) {
        let id = self.len as u32;
        self.len += 1;
        let dim = self.dim;
        if self.root == NONE {
            let bucket = self.new_bucket();
            self.root = self.new_node(Node::Leaf { bucket });
        }
        let mut path = std::mem::take(&mut self.path);
        path.clear();
        let mut cur = self.root;
        let leaf_bucket = loop {
            path.push(cur);
            match &mut self.nodes[cur as usize] {
                Node::Split { axis, value, left, right, count } => {
                    *count += 1;
                    cur = if coords[*axis as usize] < *value { *left } else { *right };
                }
                Node::Leaf { bucket } => break *bucket,
            }
        };
        let b = &mut self.buckets[leaf_bucket as usize];
        b.ids.push(id);
        b.coords.extend_from_slice(&coords[..dim]);
        // A full bucket splits; one that cannot (all its points identical) retries only as it
        // doubles, so duplicates cost amortised O(1).
        let n_in = b.ids.len();
        let full = n_in == BUCKET + 1 || (n_in > BUCKET && n_in.is_power_of_two());
        // The highest lopsided node on the path is rebuilt; else a full leaf splits.
        let scapegoat = path.iter().copied().find(|&n| match self.nodes[n as usize] {
            Node::Split { left, right, count, .. } => {
                count as usize >= MIN_REBUILD && self.count(left).max(self.count(right)) as f64 > ALPHA * count as f64
            }
            Node::Leaf { .. } => false,
        });
        if let Some(n) = scapegoat {
            self.rebuild(n);
        } else if full {
            self.rebuild(cur);
        }
        self.path = path;
    }

    fn len(&self) -> usize {
        self.len
    }

    fn nearest(&self, query: &[f64], dist: &dyn Fn(u32) -> f64) -> Option<(u32, f64)> {
        if self.root == NONE {
            return None;
        }
        let mut offsets = vec![0.0; self.dim];
        let mut best = None;
        self.nearest_in(self.root, query, &mut offsets, 0.0, &mut best, dist);
        best
    }

    fn within(&self, query: &[f64], radius: f64, dist: &dyn Fn(u32) -> f64) -> Vec<u32> {
        let mut out = Vec::new();
        if self.root == NONE {
            return out;
        }
        let mut offsets = vec![0.0; self.dim];
        let dim = self.dim;
        self.visit_within(self.root, query, &mut offsets, 0.0, &mut || radius, &mut |b, _| {
            for (j, &id) in b.ids.iter().enumerate() {
                let lb = bound_sq(&self.axes, query, &b.coords[j * dim..(j + 1) * dim]);
                if may_reach(lb, radius) && dist(id) <= radius {
                    out.push(id);
                }
            }
        });
        out.sort_unstable();
        out
    }

    fn k_nearest(&self, query: &[f64], k: usize, dist: &dyn Fn(u32) -> f64) -> Vec<(f64, u32)> {
        if self.root == NONE || k == 0 {
            return Vec::new();
        }
        let mut offsets = vec![0.0; self.dim];
        let dim = self.dim;
        let heap = std::cell::RefCell::new(BinaryHeap::<Cand>::with_capacity(k + 1));
        // The k-th best distance so far (infinite until k are found).
        let kth = || {
            let h = heap.borrow();
            if h.len() < k {
                f64::INFINITY
            } else {
                h.peek().map_or(f64::INFINITY, |c| c.d)
            }
        };
        let mut radius = kth;
        self.visit_within(self.root, query, &mut offsets, 0.0, &mut radius, &mut |b, radius| {
            for (j, &id) in b.ids.iter().enumerate() {
                let r = radius();
                if r.is_finite() && !may_reach(bound_sq(&self.axes, query, &b.coords[j * dim..(j + 1) * dim]), r) {
                    continue;
                }
                let c = Cand { d: dist(id), id };
                let mut h = heap.borrow_mut();
                if h.len() < k {
                    h.push(c);
                } else if h.peek().is_some_and(|top| c < *top) {
                    h.pop();
                    h.push(c);
                }
            }
        });
        let mut out: Vec<(f64, u32)> = heap.into_inner().into_iter().map(|c| (c.d, c.id)).collect();
        out.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        out
    }
}
