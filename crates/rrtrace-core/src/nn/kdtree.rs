//! An insert-only k-d tree over node coordinates that stays balanced whatever the insertion
//! order: points live in leaf buckets, a full bucket splits at its median, and a subtree that
//! grows lopsided is rebuilt from its points (a scapegoat k-d tree). Depth stays
//! `O(log n)`, so insert and query stay `O(log n)` amortised on RRT's insertion order, which
//! adds nodes next to the ones already there (the worst case of a tree that never rebalances).
//!
//! Exactness: the metric must be the weighted norm of [`AxisMetric`] up to rounding. The tree
//! searches with its own copy of the coordinates (cache-local, no call per point), keeps every
//! point within a relative slack of `1e-9` of the best (far wider than rounding), and lets the
//! caller's own distance decide among those, ties to the smallest id: answers are the linear
//! scan's to the bit, with about one call of the caller's distance per query.

use super::{linear, NearestNeighbors};
use crate::space::AxisMetric;
use std::cell::{Cell, RefCell};
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::f64::consts::PI;

/// Relative slack when pruning by a lower bound, so rounding never prunes a subtree that
/// holds an equally near node (ties must resolve to the smallest id, as the scan does).
const PRUNE_SLACK: f64 = 1e-9;
/// Points a leaf holds before it splits, in the plane (see [`KdTree::bucket`]) and in
/// other spaces.
const PLANE_BUCKET: usize = 128;
const BUCKET: usize = 32;
/// A child holding more than this fraction of its parent's points makes the parent a
/// scapegoat: its subtree is rebuilt balanced.
const ALPHA: f64 = 0.72;
/// Subtrees of fewer than this many buckets are never rebuilt (a few buckets are cheap to
/// search anyway).
const MIN_REBUILD_BUCKETS: usize = 4;

const NONE: u32 = u32::MAX;
/// The bit of [`Node::meta`] that marks a leaf.
const LEAF_BIT: u32 = 1 << 31;

/// A split or a leaf, in 16 bytes: the search is bound by the chain of node loads from
/// the root, so nodes are small and a split's two children sit side by side in one
/// [`Pair`] (one cache line brings both, the far side the search may backtrack into
/// included).
///
/// A split at `value` on axis `meta` keeps points with `coord <= value` in child `link`
/// and points with `coord >= value` in child `link + 1` (closed on both sides, so a
/// median split always halves, even through equal coordinates). A leaf (`meta` has
/// [`LEAF_BIT`]) holds `meta & !LEAF_BIT` points in leaf slot `link`.
#[derive(Debug, Clone, Copy)]
struct Node {
    value: f64,
    link: u32,
    meta: u32,
}

impl Node {
    fn leaf(slot: u32, count: u32) -> Node {
        Node { value: 0.0, link: slot, meta: LEAF_BIT | count }
    }
    #[inline]
    fn is_leaf(&self) -> bool {
        self.meta & LEAF_BIT != 0
    }
    /// Points in a leaf.
    #[inline]
    fn count(&self) -> u32 {
        self.meta & !LEAF_BIT
    }
    /// A split's children: points `<= value`, then points `>= value`.
    #[inline]
    fn children(&self) -> (u32, u32) {
        (self.link, self.link + 1)
    }
}

/// Two sibling nodes, aligned so that they never straddle a cache line. Node `n` is
/// `pairs[n / 2][n % 2]`; the root is node 0 (its sibling, node 1, is unused).
#[derive(Debug, Clone, Copy)]
#[repr(C, align(32))]
struct Pair([Node; 2]);

/// A balanced, insert-only k-d tree; ids are `0..len` in insertion order.
#[derive(Debug, Clone)]
pub struct KdTree {
    dim: usize,
    axes: Vec<AxisMetric>,
    any_wraps: bool,
    /// The weights of a metric of two non-wrapping axes (the plane), which has its own
    /// branch-free, unrolled scans.
    plane: Option<[f64; 2]>,
    /// Points a leaf holds before it splits. A query's cost on a large tree is mostly the
    /// chain of node loads from the root (each a cache miss once the nodes outgrow L2), and
    /// the plane's leaf scan is branch-free and cheap, so the plane has large leaves:
    /// RRT at 10^6 iterations ran 13 % faster with 128 than with 32 (2*10^4: within 3 %);
    /// SE(2) with 128 ran 5 % slower, so other spaces keep 32.
    bucket: usize,
    len: usize,
    /// Live points with a coordinate that is not finite. While there is one, or for a query
    /// that is not finite, a distance may be NaN, which the linear scan ranks by its own
    /// rules (a first node at NaN is its answer): the tree then answers by the scan itself.
    non_finite: usize,
    /// Live points with a coordinate that is not [`moderate`] (those of `non_finite`
    /// included): while there is one, the plane's search takes the general walk, whose
    /// bounds survive overflowing squares.
    immoderate: usize,
    /// Whether node 0, the root, exists (the tree holds a point).
    rooted: bool,
    pairs: Vec<Pair>,
    /// Per split node, the points under it (by node; leaves count their own in `meta`).
    sizes: Vec<u32>,
    /// Per leaf slot, the tight bounding box of its points: `dim` minima, then `dim` maxima.
    /// The search skips a leaf whose box is out of reach (its cell may reach far into empty
    /// space, such as an obstacle, where the box of its points does not).
    boxes: Vec<f64>,
    /// Leaf slots: [`cap`](Self::cap) ids and `cap * dim` coordinates each, a point's
    /// coordinates side by side, except in the plane, where a slot holds its `cap` first
    /// coordinates and then its `cap` second ones (so that its scan loads vectors).
    leaf_ids: Vec<u32>,
    leaf_coords: Vec<f64>,
    /// Per leaf slot, in the plane: whether every point written to it was [`moderate`], so
    /// its scan may use [`plane_tagged_two_smallest`] (a removal moves the leaf's last
    /// point into the gap, so leaves hold no removed points).
    plain: Vec<bool>,
    /// Freed pairs, by their first node.
    free_pairs: Vec<u32>,
    free_slots: Vec<u32>,
    /// Scratch for inserts and rebuilds (kept to avoid reallocating).
    path: Vec<u32>,
    /// [`depth_limit`](Self::depth_limit) and the `len / bucket` it was computed for (it
    /// changes only when that does, so a logarithm every `bucket` inserts, not every one).
    depth_limit_at: (usize, usize),
    scratch_ids: Vec<u32>,
    scratch_coords: Vec<f64>,
}

/// A lower bound on the squared metric distance between two points.
#[inline]
fn bound_sq(axes: &[AxisMetric], any_wraps: bool, a: &[f64], b: &[f64]) -> f64 {
    let mut s = 0.0;
    if let (false, [m0, m1], [a0, a1, ..], [b0, b1, ..]) = (any_wraps, axes, a, b) {
        // The plane, unrolled.
        let (g0, g1) = ((a0 - b0) * m0.weight, (a1 - b1) * m1.weight);
        return g0 * g0 + g1 * g1;
    }
    if !any_wraps {
        for ((m, x), y) in axes.iter().zip(a).zip(b) {
            let g = (x - y) * m.weight;
            s += g * g;
        }
        return s;
    }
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

/// The squared weighted distance from `q` to the plane box `b` (minima, then maxima),
/// without branches: which side of a box the query falls is a coin toss.
#[inline]
fn plane_box_sq(w: [f64; 2], q: [f64; 2], b: &[f64]) -> f64 {
    let Ok(&[lo0, lo1, hi0, hi1]) = <&[f64; 4]>::try_from(b) else {
        return 0.0;
    };
    let gap = |x: f64, lo: f64, hi: f64| {
        let (below, above) = (lo - x, x - hi);
        let g = if below > above { below } else { above };
        if g > 0.0 {
            g
        } else {
            0.0
        }
    };
    let (g0, g1) = (gap(q[0], lo0, hi0) * w[0], gap(q[1], lo1, hi1) * w[1]);
    g0 * g0 + g1 * g1
}

/// Coordinates (and queries) of at most this magnitude, with plane weights of at most
/// [`MODERATE_WEIGHT`], keep every squared plane distance finite (at most 8e300), which
/// the tagged scan needs.
const MODERATE: f64 = 1e100;
const MODERATE_WEIGHT: f64 = 1e50;

/// Whether every coordinate is finite.
#[inline]
fn finite(c: &[f64]) -> bool {
    c.iter().all(|v| v.is_finite())
}

/// Whether every coordinate is finite and at most [`MODERATE`] in magnitude.
#[inline]
fn moderate(c: &[f64]) -> bool {
    c.iter().all(|v| v.abs() <= MODERATE)
}

/// The low mantissa bits of a squared distance that [`plane_tagged_two_smallest`] replaces
/// with the point's place in its leaf (a leaf holds at most 256 points).
const TAG_BITS: u64 = 0xFF;
const _: () = assert!(PLANE_BUCKET < TAG_BITS as usize);

/// [`within_slack`] for tagged values: a tag moves a value by at most 255 units in the
/// last place (relative 2^-44, or 255 * 2^-1074 near zero), so doubling the slack keeps
/// every point the exact test keeps.
#[inline]
fn within_tagged_slack(x: f64, limit: f64) -> bool {
    x <= limit * (1.0 + 2.0 * PRUNE_SLACK) + 2.0 * f64::MIN_POSITIVE
}

/// The two smallest squared plane distances from `q` over a leaf's axis-major
/// coordinates, each value tagged with its point's place in the leaf (the low
/// [`TAG_BITS`] of its mantissa), so that the smallest names its point and no two are
/// equal. Every value must be finite: the leaf is plain and the query and weights
/// moderate. Two vector lanes of two, without branches (which point is nearer is a coin
/// toss); min and max only, which no NaN reaches here, so every platform's vector min
/// gives the same answer.
#[inline]
fn plane_tagged_two_smallest<const UNIT: bool>(w: [f64; 2], q: [f64; 2], xs: &[f64], ys: &[f64]) -> (f64, f64) {
    use wide::{f64x2, u64x2};
    let n = xs.len().min(ys.len());
    let (xs, ys) = (&xs[..n], &ys[..n]);
    let tag = |f: f64, j: usize| f64::from_bits((f.to_bits() & !TAG_BITS) | j as u64);
    let sq = |x: f64, y: f64| {
        let (g0, g1) = if UNIT { (q[0] - x, q[1] - y) } else { ((q[0] - x) * w[0], (q[1] - y) * w[1]) };
        g0 * g0 + g1 * g1
    };
    let inf = f64x2::splat(f64::INFINITY);
    let (mut lo0, mut lo1, mut hi0, mut hi1) = (inf, inf, inf, inf);
    let keep: u64x2 = u64x2::splat(!TAG_BITS);
    let (mut j0, mut j1) = (u64x2::new([0, 1]), u64x2::new([2, 3]));
    let step = u64x2::splat(4);
    let (qx, qy, wx, wy) = (f64x2::splat(q[0]), f64x2::splat(q[1]), f64x2::splat(w[0]), f64x2::splat(w[1]));
    let (gx, gy) = (xs.chunks_exact(4), ys.chunks_exact(4));
    let (rx, ry) = (gx.remainder(), gy.remainder());
    for (cx, cy) in gx.zip(gy) {
        let (mut a, mut b) = (qx - f64x2::new([cx[0], cx[1]]), qy - f64x2::new([cy[0], cy[1]]));
        let (mut c, mut d) = (qx - f64x2::new([cx[2], cx[3]]), qy - f64x2::new([cy[2], cy[3]]));
        if !UNIT {
            (a, b, c, d) = (a * wx, b * wy, c * wx, d * wy);
        }
        let f0 = f64x2::from_bits(((a * a + b * b).to_bits() & keep) | j0);
        let f1 = f64x2::from_bits(((c * c + d * d).to_bits() & keep) | j1);
        hi0 = lo0.fast_max(f0).fast_min(hi0);
        hi1 = lo1.fast_max(f1).fast_min(hi1);
        lo0 = f0.fast_min(lo0);
        lo1 = f1.fast_min(lo1);
        j0 += step;
        j1 += step;
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::INFINITY);
    let mut add = |f: f64| {
        let (l, h) = if f < lo { (f, lo) } else { (lo, f) };
        lo = l;
        hi = if h < hi { h } else { hi };
    };
    for (l, h) in [lo0, lo1].iter().zip([hi0, hi1]) {
        for (l, h) in l.to_array().into_iter().zip(h.to_array()) {
            add(l);
            add(h);
        }
    }
    let done = n - rx.len();
    for (k, (&x, &y)) in rx.iter().zip(ry).enumerate() {
        add(tag(sq(x, y), done + k));
    }
    (lo, hi)
}

/// The two smallest of `bound` over a leaf's points, and where the smallest is; without
/// branches, as which point is nearer is a coin toss. Inlined, so a constant `dim` unrolls
/// the loop.
#[inline(always)]
fn two_smallest(points: &LeafPoints<'_>, bound: impl Fn(&[f64]) -> f64) -> (f64, f64, usize) {
    let (mut first, mut second, mut at) = (f64::INFINITY, f64::INFINITY, 0);
    points.for_each(|j, c| {
        let f = bound(c);
        let (lower, upper) = if f < first { (f, first) } else { (first, f) };
        at = if f < first { j } else { at };
        first = lower;
        second = if upper < second { upper } else { second };
    });
    (first, second, at)
}

/// A leaf's points as a search hands them over.
#[derive(Debug, Clone, Copy)]
struct LeafPoints<'a> {
    /// Where the leaf's ids start in `leaf_ids` (point `j` is at `base + j`).
    base: usize,
    layout: Layout<'a>,
}

/// How a leaf's coordinates lie.
#[derive(Debug, Clone, Copy)]
enum Layout<'a> {
    /// `dim` coordinates a point, side by side.
    Interleaved { coords: &'a [f64], dim: usize },
    /// The plane: every first coordinate, then every second one; `plain` as
    /// [`KdTree::plain`].
    Plane { xs: &'a [f64], ys: &'a [f64], plain: bool },
}

impl LeafPoints<'_> {
    /// Calls `f` with each point's place in the leaf and its coordinates.
    #[inline(always)]
    fn for_each(&self, mut f: impl FnMut(usize, &[f64])) {
        match self.layout {
            Layout::Interleaved { coords, dim } => {
                for (j, c) in coords.chunks_exact(dim).enumerate() {
                    f(j, c);
                }
            }
            Layout::Plane { xs, ys, .. } => {
                for (j, (&x, &y)) in xs.iter().zip(ys).enumerate() {
                    f(j, &[x, y]);
                }
            }
        }
    }
}

/// Whether a squared distance `x` is within the rounding slack of the squared distance
/// `limit` (so a point there may still tie or beat it under the caller's own distance).
#[inline]
fn within_slack(x: f64, limit: f64) -> bool {
    x <= limit * (1.0 + PRUNE_SLACK) + f64::MIN_POSITIVE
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
        let plane = match axes.as_slice() {
            [a, b] if !a.wraps && !b.wraps => Some([a.weight, b.weight]),
            _ => None,
        };
        let bucket = if plane.is_some() { PLANE_BUCKET } else { BUCKET };
        KdTree {
            dim: axes.len(),
            any_wraps: axes.iter().any(|m| m.wraps),
            plane,
            bucket,
            axes,
            len: 0,
            non_finite: 0,
            immoderate: 0,
            rooted: false,
            pairs: Vec::new(),
            sizes: Vec::new(),
            boxes: Vec::new(),
            leaf_ids: Vec::new(),
            leaf_coords: Vec::new(),
            plain: Vec::new(),
            free_pairs: Vec::new(),
            free_slots: Vec::new(),
            path: Vec::new(),
            depth_limit_at: (usize::MAX, 0),
            scratch_ids: Vec::new(),
            scratch_coords: Vec::new(),
        }
    }

    /// Live points with a coordinate that is not finite (tests).
    #[cfg(test)]
    pub(crate) fn non_finite_points(&self) -> usize {
        self.non_finite
    }

    /// Whether a query must be answered by the linear scan's own rules (see
    /// [`non_finite`](Self::non_finite)).
    #[inline]
    fn needs_scan(&self, query: &[f64]) -> bool {
        self.non_finite > 0 || !finite(query)
    }

    /// Every live id, in increasing order (`O(n log n)`: for [`needs_scan`](Self::needs_scan)).
    fn live_ids(&self) -> Vec<u32> {
        let mut ids = Vec::with_capacity(self.len);
        if self.rooted {
            let mut stack = vec![0u32];
            while let Some(n) = stack.pop() {
                let node = self.node(n);
                if node.is_leaf() {
                    if node.link != NONE {
                        let points = self.leaf(&node);
                        points.for_each(|j, _| ids.push(self.leaf_ids[points.base + j]));
                    }
                } else {
                    let (l, r) = node.children();
                    stack.extend([l, r]);
                }
            }
        }
        ids.sort_unstable();
        ids
    }

    /// The depth of the deepest leaf (0 for a single leaf); `O(log n)` by construction.
    pub fn depth(&self) -> usize {
        if !self.rooted {
            return 0;
        }
        let mut deepest = 0;
        let mut stack = vec![(0u32, 0usize)];
        while let Some((n, d)) = stack.pop() {
            let node = self.node(n);
            if node.is_leaf() {
                deepest = deepest.max(d);
            } else {
                let (l, r) = node.children();
                stack.push((l, d + 1));
                stack.push((r, d + 1));
            }
        }
        deepest
    }

    /// Slots per leaf: a leaf splits when it holds one more than `bucket`.
    #[inline]
    fn cap(&self) -> usize {
        self.bucket + 1
    }

    #[inline]
    fn node(&self, n: u32) -> Node {
        self.pairs[(n / 2) as usize].0[(n % 2) as usize]
    }

    #[inline]
    fn node_mut(&mut self, n: u32) -> &mut Node {
        &mut self.pairs[(n / 2) as usize].0[(n % 2) as usize]
    }

    /// Points under node `n`.
    #[inline]
    fn size(&self, n: u32) -> u32 {
        let node = self.node(n);
        if node.is_leaf() {
            node.count()
        } else {
            self.sizes[n as usize]
        }
    }

    /// Two fresh sibling nodes (empty leaves without a slot); returns the first.
    fn new_pair(&mut self) -> u32 {
        let empty = Node::leaf(NONE, 0);
        if let Some(n) = self.free_pairs.pop() {
            self.pairs[(n / 2) as usize] = Pair([empty; 2]);
            n
        } else {
            self.pairs.push(Pair([empty; 2]));
            self.sizes.resize(self.pairs.len() * 2, 0);
            (self.pairs.len() as u32 - 1) * 2
        }
    }

    /// Makes leaf slot `s`'s box empty.
    fn reset_box(&mut self, s: u32) {
        let d = self.dim;
        let b = &mut self.boxes[s as usize * 2 * d..(s as usize + 1) * 2 * d];
        b[..d].fill(f64::INFINITY);
        b[d..].fill(f64::NEG_INFINITY);
    }

    /// Grows leaf slot `s`'s box to hold `p`.
    #[inline]
    fn grow_box(&mut self, s: u32, p: &[f64]) {
        let d = self.dim;
        let b = &mut self.boxes[s as usize * 2 * d..(s as usize + 1) * 2 * d];
        let (lo, hi) = b.split_at_mut(d);
        for i in 0..d {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }

    /// A lower bound on the squared metric distance from `q` to anything in leaf slot `s`'s
    /// box.
    #[inline]
    fn box_dist_sq(&self, s: u32, q: &[f64]) -> f64 {
        if let (Some(w), &[x, y, ..]) = (self.plane, q) {
            return plane_box_sq(w, [x, y], &self.boxes[s as usize * 4..s as usize * 4 + 4]);
        }
        let d = self.dim;
        let b = &self.boxes[s as usize * 2 * d..(s as usize + 1) * 2 * d];
        let (lo, hi) = b.split_at(d);
        let mut s = 0.0;
        for i in 0..d {
            let x = q[i];
            let mut g = if x < lo[i] {
                lo[i] - x
            } else if x > hi[i] {
                x - hi[i]
            } else {
                0.0
            };
            let m = self.axes[i];
            if m.wraps && g > 0.0 {
                // The other way round the circle.
                let other = if x < lo[i] { x - hi[i] + 2.0 * PI } else { lo[i] + 2.0 * PI - x };
                g = g.min(other.max(0.0));
            }
            let g = g * m.weight;
            s += g * g;
        }
        s
    }

    /// A free leaf slot (its points are to be written).
    fn new_slot(&mut self) -> u32 {
        let s = if let Some(s) = self.free_slots.pop() {
            s
        } else {
            let s = self.leaf_ids.len() / self.cap();
            self.leaf_ids.resize(self.leaf_ids.len() + self.cap(), NONE);
            self.leaf_coords.resize(self.leaf_coords.len() + self.cap() * self.dim, 0.0);
            self.boxes.resize((s + 1) * 2 * self.dim, 0.0);
            self.plain.push(true);
            s as u32
        };
        self.plain[s as usize] = true;
        s
    }

    /// Where coordinate `axis` of point `j` of leaf slot `slot` sits in `leaf_coords`.
    #[inline]
    fn coord_index(&self, slot: usize, j: usize, axis: usize) -> usize {
        let (cap, dim) = (self.cap(), self.dim);
        if self.plane.is_some() {
            slot * cap * dim + axis * cap + j
        } else {
            (slot * cap + j) * dim + axis
        }
    }

    /// Writes `c` as point `j` of leaf slot `slot`.
    #[inline]
    fn write_point(&mut self, slot: u32, j: usize, c: &[f64]) {
        let (slot, cap, dim) = (slot as usize, self.cap(), self.dim);
        if let (Some(_), &[x, y, ..]) = (self.plane, c) {
            let b = slot * cap * 2;
            self.leaf_coords[b + j] = x;
            self.leaf_coords[b + cap + j] = y;
            if !moderate(&[x, y]) {
                self.plain[slot] = false;
            }
        } else {
            self.leaf_coords[(slot * cap + j) * dim..(slot * cap + j + 1) * dim].copy_from_slice(&c[..dim]);
        }
    }

    /// A leaf's points.
    #[inline]
    fn leaf(&self, node: &Node) -> LeafPoints<'_> {
        let (slot, n) = (node.link as usize, node.count() as usize);
        let (cap, dim) = (self.cap(), self.dim);
        let block = &self.leaf_coords[slot * cap * dim..(slot + 1) * cap * dim];
        let layout = if self.plane.is_some() {
            Layout::Plane { xs: &block[..n], ys: &block[cap..cap + n], plain: self.plain[slot] }
        } else {
            Layout::Interleaved { coords: &block[..n * dim], dim }
        };
        LeafPoints { base: slot * cap, layout }
    }

    /// Lower bounds on the weighted axis gap from `q` to the left (`<= split`) and right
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
    /// (except `n` itself) and leaf slots.
    fn drain_subtree(&mut self, n: u32) {
        let (mut ids, mut coords) = (std::mem::take(&mut self.scratch_ids), std::mem::take(&mut self.scratch_coords));
        ids.clear();
        coords.clear();
        let mut stack = vec![n];
        while let Some(m) = stack.pop() {
            let node = self.node(m);
            if node.is_leaf() {
                if node.link != NONE {
                    let points = self.leaf(&node);
                    points.for_each(|j, c| {
                        ids.push(self.leaf_ids[points.base + j]);
                        coords.extend_from_slice(c);
                    });
                    self.free_slots.push(node.link);
                }
            } else {
                let (l, r) = node.children();
                stack.push(l);
                stack.push(r);
                self.free_pairs.push(l);
            }
        }
        (self.scratch_ids, self.scratch_coords) = (ids, coords);
    }

    /// Rebuilds the subtree at slot `n` balanced, from its points.
    fn rebuild(&mut self, n: u32) {
        self.drain_subtree(n);
        let ids = std::mem::take(&mut self.scratch_ids);
        let coords = std::mem::take(&mut self.scratch_coords);
        let mut order: Vec<u32> = (0..ids.len() as u32).collect();
        self.build(n, &mut order, &ids, &coords);
        self.scratch_ids = ids;
        self.scratch_coords = coords;
    }

    /// Builds a balanced subtree into node `n` over the points `order` indexes in
    /// (`ids`, `coords`): median splits on the axis of widest weighted spread, halves of
    /// equal size. Recursion depth is `log2(points / bucket)`.
    fn build(&mut self, n: u32, order: &mut [u32], ids: &[u32], coords: &[f64]) {
        let dim = self.dim;
        let at = |i: u32, axis: usize| coords[i as usize * dim + axis];
        if order.len() <= self.bucket {
            let leaf = self.new_slot();
            let base = leaf as usize * self.cap();
            for (k, &i) in order.iter().enumerate() {
                self.leaf_ids[base + k] = ids[i as usize];
                self.write_point(leaf, k, &coords[i as usize * dim..(i as usize + 1) * dim]);
            }
            *self.node_mut(n) = Node::leaf(leaf, order.len() as u32);
            self.reset_box(leaf);
            for &i in order.iter() {
                self.grow_box(leaf, &coords[i as usize * dim..(i as usize + 1) * dim]);
            }
            return;
        }
        // The axis of widest weighted spread (axis 0 if every point is the same).
        let mut axis = 0;
        let mut widest = f64::NEG_INFINITY;
        for a in 0..dim {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for &i in order.iter() {
                let c = at(i, a);
                lo = lo.min(c);
                hi = hi.max(c);
            }
            let spread = (hi - lo) * self.axes[a].weight;
            if spread > widest {
                widest = spread;
                axis = a;
            }
        }
        let mid = order.len() / 2;
        order.select_nth_unstable_by(mid, |&x, &y| at(x, axis).total_cmp(&at(y, axis)));
        // Everything before `mid` is <= the median, everything from it on is >= it.
        let value = at(order[mid], axis);
        let size = order.len() as u32;
        let (lo, hi) = order.split_at_mut(mid);
        let left = self.new_pair();
        *self.node_mut(n) = Node { value, link: left, meta: axis as u32 };
        self.sizes[n as usize] = size;
        self.build(left, lo, ids, coords);
        self.build(left + 1, hi, ids, coords);
    }

    /// Visits, near side first, every leaf whose cell may hold a point with squared lower
    /// bound within `reach()` (re-read as the search tightens it); `leaf` gets what
    /// [`leaf`](Self::leaf) returns.
    fn visit<R: Fn() -> f64, L: FnMut(LeafPoints<'_>)>(
        &self,
        n: u32,
        q: &[f64],
        offsets: &mut [f64],
        rd: f64,
        reach: &R,
        leaf: &mut L,
    ) {
        let node = self.node(n);
        if node.is_leaf() {
            // The box of the leaf's points is tighter than its cell (which may reach far into
            // empty space, such as an obstacle).
            if within_slack(self.box_dist_sq(node.link, q), reach()) {
                leaf(self.leaf(&node));
            }
            return;
        }
        let axis = node.meta as usize;
        let (gl, gr) = self.side_gaps(q[axis], axis, node.value);
        let (l, r) = node.children();
        let (near, far, far_gap) = if q[axis] < node.value { (l, r, gr) } else { (r, l, gl) };
        self.visit(near, q, offsets, rd, reach, leaf);
        let old = offsets[axis];
        let new = far_gap.max(old);
        // Never below `rd`, the bound of the cell that holds the far side: once squares
        // overflow, `inf - inf` would be NaN and prune a cell that may hold the answer.
        let rd_far = (rd - old * old + new * new).max(rd);
        if within_slack(rd_far, reach()) {
            offsets[axis] = new;
            self.visit(far, q, offsets, rd_far, reach, leaf);
            offsets[axis] = old;
        }
    }

    /// [`visit`](Self::visit) for the plane (weights `w`, query `q`): the same cells in the
    /// same order, with the two axis offsets in registers and no wrap-around.
    #[allow(clippy::too_many_arguments)]
    fn visit_plane<R: Fn() -> f64, L: FnMut(LeafPoints<'_>)>(
        &self,
        n: u32,
        w: [f64; 2],
        q: [f64; 2],
        mut offsets: [f64; 2],
        rd: f64,
        reach: &R,
        leaf: &mut L,
    ) {
        let node = self.node(n);
        if node.is_leaf() {
            let s = node.link as usize * 4;
            if within_slack(plane_box_sq(w, q, &self.boxes[s..s + 4]), reach()) {
                leaf(self.leaf(&node));
            }
            return;
        }
        let axis = node.meta as usize & 1;
        let (l, r) = node.children();
        let (near, far) = if q[axis] < node.value { (l, r) } else { (r, l) };
        self.visit_plane(near, w, q, offsets, rd, reach, leaf);
        // The gap to the far side (`side_gaps`: a NaN query's gap is 0).
        let far_gap = (q[axis] - node.value).abs().max(0.0) * w[axis];
        let old = offsets[axis];
        let new = far_gap.max(old);
        // (No overflow: `search` takes this way only for moderate values.)
        let rd_far = rd - old * old + new * new;
        if within_slack(rd_far, reach()) {
            offsets[axis] = new;
            self.visit_plane(far, w, q, offsets, rd_far, reach, leaf);
        }
    }

    /// Runs `visit` from the root.
    fn search<R: Fn() -> f64, L: FnMut(LeafPoints<'_>)>(&self, q: &[f64], reach: &R, leaf: &mut L) {
        if !self.rooted {
            return;
        }
        // The plane's own walk when no square can overflow (moderate points, query and
        // weights: every squared bound below 8e300).
        if let (Some(w), &[x, y, ..]) = (self.plane, q) {
            if self.immoderate == 0 && moderate(&[x, y]) && w[0].abs().max(w[1].abs()) <= MODERATE_WEIGHT {
                return self.visit_plane(0, w, [x, y], [0.0; 2], 0.0, reach, leaf);
            }
        }
        let mut small = [0.0f64; 64];
        let mut big = Vec::new();
        let offsets: &mut [f64] = if self.dim <= small.len() {
            &mut small[..self.dim]
        } else {
            big.resize(self.dim, 0.0);
            &mut big
        };
        self.visit(0, q, offsets, 0.0, reach, leaf);
    }

    /// Checks the tree's structure (tests): every live point in exactly one leaf, counts and
    /// boxes that hold their subtrees, no live pair or leaf slot on a free list.
    #[cfg(test)]
    pub(crate) fn check_structure(&self) {
        use std::collections::HashSet;
        if !self.rooted {
            return;
        }
        let (mut seen, mut pairs, mut slots) = (HashSet::new(), HashSet::new(), HashSet::new());
        // Points under node `n`, by the walk.
        fn walk(
            t: &KdTree,
            n: u32,
            seen: &mut HashSet<u32>,
            pairs: &mut HashSet<u32>,
            slots: &mut HashSet<u32>,
        ) -> usize {
            let node = t.node(n);
            if node.is_leaf() {
                assert!(slots.insert(node.link), "leaf slot {} used twice", node.link);
                assert!(node.count() as usize <= t.bucket, "leaf of {} points", node.count());
                let points = t.leaf(&node);
                let s = node.link as usize;
                let b = &t.boxes[s * 2 * t.dim..(s + 1) * 2 * t.dim];
                let mut all_moderate = true;
                points.for_each(|j, c| {
                    let id = t.leaf_ids[points.base + j];
                    all_moderate &= id != NONE && moderate(c);
                    if id != NONE {
                        assert!(seen.insert(id), "point {id} in two leaves");
                        // (A NaN coordinate is in no box: no bound accepts it.)
                        for i in (0..t.dim).filter(|&i| !c[i].is_nan()) {
                            assert!(b[i] <= c[i] && c[i] <= b[t.dim + i], "point {id} outside its leaf box");
                        }
                    }
                });
                if let Layout::Plane { plain: true, .. } = points.layout {
                    assert!(all_moderate, "leaf slot {s} marked plain holds a removed or immoderate point");
                }
                if let Some(j) = (0..node.count() as usize).find(|&j| t.leaf_ids[points.base + j] == NONE) {
                    panic!("leaf slot {s} holds a removed point at {j}");
                }
                return node.count() as usize;
            }
            let (l, r) = node.children();
            assert!(l % 2 == 0 && pairs.insert(l), "pair {l} reached twice (or misaligned)");
            let under = walk(t, l, seen, pairs, slots) + walk(t, r, seen, pairs, slots);
            assert_eq!(under, t.sizes[n as usize] as usize, "count of node {n}");
            under
        }
        let total = walk(self, 0, &mut seen, &mut pairs, &mut slots);
        assert!(total <= self.len);
        assert!(!pairs.contains(&0), "the root's pair is a child pair");
        for n in &self.free_pairs {
            assert!(!pairs.contains(n), "live pair {n} on the free list");
        }
        for s in &self.free_slots {
            assert!(!slots.contains(s), "live leaf slot {s} on the free list");
        }
    }

    /// Removes point `id` (at `coords`) from the subtree at `n`, down every branch whose
    /// closed cell holds `coords` (a point equal to a split value may sit on either side):
    /// its leaf's last point takes its place, so leaves hold only live points (and a plain
    /// leaf stays plain), and the counts on the way back up lose it. Recursion depth is the
    /// tree's depth. Returns whether it was found.
    fn remove_under(&mut self, n: u32, id: u32, coords: &[f64]) -> bool {
        let node = self.node(n);
        if node.is_leaf() {
            let (slot, k, base) = (node.link as usize, node.count() as usize, node.link as usize * self.cap());
            let Some(j) = (0..k).find(|&j| self.leaf_ids[base + j] == id) else {
                return false;
            };
            let last = k - 1;
            self.leaf_ids[base + j] = self.leaf_ids[base + last];
            self.leaf_ids[base + last] = NONE;
            for axis in 0..self.dim {
                let (to, from) = (self.coord_index(slot, j, axis), self.coord_index(slot, last, axis));
                self.leaf_coords[to] = self.leaf_coords[from];
            }
            self.node_mut(n).meta -= 1;
            return true;
        }
        let (Some(&c), (l, r)) = (coords.get(node.meta as usize), node.children()) else {
            return false;
        };
        // Both sides when a comparison is NaN's (a NaN point, or a NaN split value, which a
        // rebuild over NaN points may choose): either may hold the point.
        let side = c.partial_cmp(&node.value);
        let found = (side != Some(Ordering::Greater) && self.remove_under(l, id, coords))
            || (side != Some(Ordering::Less) && self.remove_under(r, id, coords));
        if found {
            self.sizes[n as usize] -= 1;
        }
        found
    }

    /// The deepest a leaf may sit before the path to it is searched for a scapegoat.
    fn depth_limit(&mut self) -> usize {
        let full = self.len / self.bucket;
        if self.depth_limit_at.0 != full {
            let leaves = full.max(1) as f64;
            self.depth_limit_at = (full, (leaves.ln() / (1.0 / ALPHA).ln()).ceil() as usize + 2);
        }
        self.depth_limit_at.1
    }
}

impl NearestNeighbors for KdTree {
    fn insert(&mut self, coords: &[f64]) {
        let id = self.len as u32;
        self.len += 1;
        if !moderate(coords) {
            self.immoderate += 1;
            self.non_finite += usize::from(!finite(coords));
        }
        let dim = self.dim;
        if !self.rooted {
            let root = self.new_pair();
            let slot = self.new_slot();
            *self.node_mut(root) = Node::leaf(slot, 0);
            self.reset_box(slot);
            self.rooted = true;
        }
        let mut path = std::mem::take(&mut self.path);
        path.clear();
        let mut cur = 0;
        loop {
            let node = self.node(cur);
            if node.is_leaf() {
                break;
            }
            path.push(cur);
            self.sizes[cur as usize] += 1;
            let (l, r) = node.children();
            cur = if coords[node.meta as usize] < node.value { l } else { r };
        }
        let leaf = self.node_mut(cur);
        let (slot, k) = (leaf.link, leaf.count() as usize);
        leaf.meta += 1;
        self.grow_box(slot, coords);
        let at = slot as usize * self.cap() + k;
        self.leaf_ids[at] = id;
        self.write_point(slot, k, &coords[..dim]);
        if path.len() > self.depth_limit() {
            // Too deep: the lowest ancestor with a lopsided split is rebuilt balanced (the
            // scapegoat; one exists on any path this deep).
            let min_rebuild = MIN_REBUILD_BUCKETS * self.bucket;
            let scapegoat = path.iter().rev().copied().find(|&n| {
                let (size, (l, r)) = (self.size(n), self.node(n).children());
                size as usize >= min_rebuild && self.size(l).max(self.size(r)) as f64 > ALPHA * size as f64
            });
            if let Some(n) = scapegoat {
                // The subtree holds the new point's leaf, which the rebuild re-buckets (and
                // whose node slot it may free): nothing is left to split.
                self.rebuild(n);
                self.path = path;
                return;
            }
        }
        if k + 1 > self.bucket {
            self.rebuild(cur);
        }
        self.path = path;
    }

    fn len(&self) -> usize {
        self.len
    }

    fn remove(&mut self, id: u32, coords: &[f64]) {
        if self.rooted && self.remove_under(0, id, coords) && !moderate(coords) {
            self.immoderate -= 1;
            self.non_finite -= usize::from(!finite(coords));
        }
    }

    fn nearest(&self, query: &[f64], dist: &dyn Fn(u32) -> f64) -> Option<(u32, f64)> {
        if self.needs_scan(query) {
            return linear::scan_nearest(self.live_ids().into_iter(), dist);
        }
        // By the tree's own (cache-local) squared distance, keeping every point within the
        // rounding slack of the best; then the caller's distance decides among those.
        let best_sq = Cell::new(f64::INFINITY);
        let mut ties = Ties::default();
        let (axes, wraps, plane) = (&self.axes, self.any_wraps, self.plane);
        let unit = plane == Some([1.0, 1.0]);
        // The plane's tagged scan needs finite, moderate values throughout (see `plain`).
        let tagged = match (plane, query) {
            (Some(w), &[x, y, ..]) if moderate(&[x, y]) && w.iter().all(|v| v.abs() <= MODERATE_WEIGHT) => {
                Some((w, [x, y]))
            }
            _ => None,
        };
        self.search(query, &|| best_sq.get(), &mut |points| {
            if let (Some((w, q)), Layout::Plane { xs, ys, plain: true }) = (tagged, points.layout) {
                // The leaf's two smallest, tagged with where the smallest is; when no other
                // point comes within the slack of the smallest, it is the leaf's one
                // candidate, measured exactly; otherwise the exact scan below decides.
                let (first, second) = if unit {
                    plane_tagged_two_smallest::<true>(w, q, xs, ys)
                } else {
                    plane_tagged_two_smallest::<false>(w, q, xs, ys)
                };
                if !within_tagged_slack(first, best_sq.get()) {
                    return;
                }
                if !within_tagged_slack(second, first) {
                    let at = (first.to_bits() & TAG_BITS) as usize;
                    let (Some(&x), Some(&y)) = (xs.get(at), ys.get(at)) else {
                        return;
                    };
                    let f = bound_sq(axes, false, &[q[0], q[1]], &[x, y]);
                    if within_slack(f, best_sq.get()) {
                        best_sq.set(f.min(best_sq.get()));
                        // The id is read now, not after the search: its load (often a cache
                        // miss) overlaps with the rest of the search instead of adding to it.
                        ties.push(self.leaf_ids[points.base + at], f);
                    }
                    return;
                }
            }
            // The leaf's two nearest first; each point again only when the two are within
            // rounding of each other (one candidate per leaf is the rule).
            let (first, second, at) = two_smallest(&points, |c| bound_sq(axes, wraps, query, c));
            if !within_slack(first, best_sq.get()) {
                return;
            }
            let best = first.min(best_sq.get());
            best_sq.set(best);
            if within_slack(second, best) {
                points.for_each(|j, c| {
                    let f = bound_sq(axes, wraps, query, c);
                    if within_slack(f, best) {
                        ties.push(self.leaf_ids[points.base + j], f);
                    }
                });
            } else {
                ties.push(self.leaf_ids[points.base + at], first);
            }
        });
        let limit = best_sq.get();
        let mut best: Option<(u32, f64)> = None;
        for (id, f) in ties.iter() {
            if !within_slack(f, limit) {
                continue;
            }
            let d = dist(id);
            if best.is_none_or(|(bid, bd)| d < bd || (d == bd && id < bid)) {
                best = Some((id, d));
            }
        }
        best
    }

    fn nearest_bounded(&self, query: &[f64], dist: &dyn Fn(u32) -> f64) -> Option<(u32, f64)> {
        if self.needs_scan(query) {
            return linear::scan_nearest(self.live_ids().into_iter(), dist);
        }
        // Prune by the bound against the best true distance so far; every point that survives
        // the bound is measured by the caller's distance.
        let best: Cell<Option<(u32, f64)>> = Cell::new(None);
        let best_sq = Cell::new(f64::INFINITY);
        let (axes, wraps) = (&self.axes, self.any_wraps);
        self.search(query, &|| best_sq.get(), &mut |points| {
            points.for_each(|j, c| {
                if !within_slack(bound_sq(axes, wraps, query, c), best_sq.get()) {
                    return;
                }
                let id = self.leaf_ids[points.base + j];
                let d = dist(id);
                if best.get().is_none_or(|(bid, bd)| d < bd || (d == bd && id < bid)) {
                    best.set(Some((id, d)));
                    best_sq.set(d * d);
                }
            });
        });
        best.get()
    }

    fn within(&self, query: &[f64], radius: f64, dist: &dyn Fn(u32) -> f64) -> Vec<u32> {
        if self.needs_scan(query) {
            return linear::scan_within(self.live_ids().into_iter(), radius, dist);
        }
        let mut out = Vec::new();
        let (axes, wraps) = (&self.axes, self.any_wraps);
        let r_sq = radius * radius;
        let leaf_ids = &self.leaf_ids;
        self.search(query, &|| r_sq, &mut |points| {
            points.for_each(|j, c| {
                if within_slack(bound_sq(axes, wraps, query, c), r_sq) {
                    let id = leaf_ids[points.base + j];
                    if dist(id) <= radius {
                        out.push(id);
                    }
                }
            });
        });
        out.sort_unstable();
        out
    }

    fn k_nearest(&self, query: &[f64], k: usize, dist: &dyn Fn(u32) -> f64) -> Vec<(f64, u32)> {
        if self.needs_scan(query) {
            return linear::scan_k_nearest(self.live_ids().into_iter(), k, dist);
        }
        if k == 0 {
            return Vec::new();
        }
        // The k smallest by the tree's distance, plus every point that came within the
        // rounding slack of the k-th (the fringe); the caller's distance orders them.
        let heap = RefCell::new(BinaryHeap::<Cand>::with_capacity(k + 1));
        let kth = || {
            let h = heap.borrow();
            if h.len() < k {
                f64::INFINITY
            } else {
                h.peek().map_or(f64::INFINITY, |c| c.d)
            }
        };
        let mut fringe: Vec<Cand> = Vec::new();
        let (axes, wraps) = (&self.axes, self.any_wraps);
        let leaf_ids = &self.leaf_ids;
        self.search(query, &kth, &mut |points| {
            points.for_each(|j, p| {
                let d = bound_sq(axes, wraps, query, p);
                if d.is_nan() || !within_slack(d, kth()) {
                    return;
                }
                let c = Cand { d, id: leaf_ids[points.base + j] };
                let mut h = heap.borrow_mut();
                let out = if h.len() < k {
                    h.push(c);
                    None
                } else if h.peek().is_some_and(|top| c < *top) {
                    let top = h.pop();
                    h.push(c);
                    top
                } else {
                    Some(c)
                };
                drop(h);
                if let Some(o) = out {
                    if within_slack(o.d, kth()) {
                        fringe.push(o);
                    }
                }
            });
        });
        let limit = kth();
        let mut all: Vec<(f64, u32)> = heap
            .into_inner()
            .into_iter()
            .chain(fringe)
            .filter(|c| within_slack(c.d, limit))
            .map(|c| (dist(c.id), c.id))
            .collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        all.truncate(k);
        all
    }
}

/// Points tied (within rounding) for nearest, by id, with the tree's squared distance: a
/// few on the stack, more on the heap.
#[derive(Default)]
struct Ties {
    n: usize,
    small: [(u32, f64); 8],
    more: Vec<(u32, f64)>,
}

impl Ties {
    /// Adds node `id` at the tree's squared distance `f`.
    fn push(&mut self, id: u32, f: f64) {
        if self.n < self.small.len() {
            self.small[self.n] = (id, f);
        } else {
            self.more.push((id, f));
        }
        self.n += 1;
    }
    fn iter(&self) -> impl Iterator<Item = (u32, f64)> + '_ {
        self.small[..self.n.min(self.small.len())].iter().chain(&self.more).copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{ChaChaSource, PlannerRng};

    /// What the plane's search relies on from the tagged scan, on random leaves with exact
    /// ties, zero and subnormal distances and moderate extremes: the smallest tagged value
    /// names a point of exactly smallest distance unless the runner-up is within the
    /// tagged slack, every point within the exact slack of the smallest makes the
    /// runner-up so, and the tagged smallest passes every limit the exact smallest passes.
    #[test]
    fn the_tagged_scan_names_the_smallest_and_flags_every_near_tie() {
        let mut rng = ChaChaSource::new(5);
        let pick = |rng: &mut ChaChaSource| -> f64 {
            match rng.below(6) {
                0 => 1e-160 * rng.below(3) as f64,
                1 => rng.below(4) as f64 * 0.5,
                2 => MODERATE * rng.uniform(-1.0, 1.0),
                _ => rng.uniform(-3.0, 3.0),
            }
        };
        for case in 0..20_000 {
            let n = rng.below(PLANE_BUCKET as u64 + 2) as usize;
            let w = if case % 2 == 0 { [1.0, 1.0] } else { [rng.uniform(0.0, 3.0), MODERATE_WEIGHT * rng.random()] };
            let q = [pick(&mut rng), pick(&mut rng)];
            let (xs, ys): (Vec<f64>, Vec<f64>) = (0..n).map(|_| (pick(&mut rng), pick(&mut rng))).unzip();
            let exact: Vec<f64> = xs
                .iter()
                .zip(&ys)
                .map(|(&x, &y)| {
                    let (a, b) = ((q[0] - x) * w[0], (q[1] - y) * w[1]);
                    a * a + b * b
                })
                .collect();
            let (first, second) = if w == [1.0, 1.0] {
                plane_tagged_two_smallest::<true>(w, q, &xs, &ys)
            } else {
                plane_tagged_two_smallest::<false>(w, q, &xs, &ys)
            };
            if n == 0 {
                assert_eq!((first, second), (f64::INFINITY, f64::INFINITY));
                continue;
            }
            assert!(exact.iter().all(|f| f.is_finite()), "case {case}: a moderate leaf gave an infinite distance");
            let min = exact.iter().copied().fold(f64::INFINITY, f64::min);
            let at = (first.to_bits() & TAG_BITS) as usize;
            assert!(at < n, "case {case}: tag {at} of {n} points");
            let tie = within_tagged_slack(second, first);
            assert!(tie || exact[at] == min, "case {case}: {at} is not the smallest and no tie is flagged");
            for (j, &f) in exact.iter().enumerate() {
                if j != at && within_slack(f, exact[at]) {
                    assert!(tie, "case {case}: point {j} within the slack of {at}, not flagged");
                }
            }
            for limit in [min, min * (1.0 - 1e-10), min * 0.5, 0.0, f64::INFINITY] {
                if within_slack(min, limit) {
                    assert!(within_tagged_slack(first, limit), "case {case}: limit {limit}");
                }
            }
        }
    }
}
