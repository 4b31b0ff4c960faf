//! The linear scan: the tutorial's `min(range(len(nodes)), key=...)`.

use super::NearestNeighbors;

/// Scans every node; keeps the first minimum.
#[derive(Debug, Default, Clone)]
pub struct LinearScan {
    len: usize,
    removed: Vec<bool>,
}

impl LinearScan {
    fn live(&self) -> impl Iterator<Item = u32> + '_ {
        (0..self.len as u32).filter(|&id| !self.removed.get(id as usize).copied().unwrap_or(false))
    }
}

impl NearestNeighbors for LinearScan {
    fn insert(&mut self, _coords: &[f64]) {
        self.len += 1;
    }
    fn remove(&mut self, id: u32, _coords: &[f64]) {
        if self.removed.len() < self.len {
            self.removed.resize(self.len, false);
        }
        if let Some(r) = self.removed.get_mut(id as usize) {
            *r = true;
        }
    }
    fn len(&self) -> usize {
        self.len
    }
    fn nearest(&self, _query: &[f64], dist: &dyn Fn(u32) -> f64) -> Option<(u32, f64)> {
        scan_nearest(self.live(), dist)
    }
    fn nearest_bounded(&self, query: &[f64], dist: &dyn Fn(u32) -> f64) -> Option<(u32, f64)> {
        self.nearest(query, dist)
    }
    fn within(&self, _query: &[f64], radius: f64, dist: &dyn Fn(u32) -> f64) -> Vec<u32> {
        scan_within(self.live(), radius, dist)
    }
    fn k_nearest(&self, _query: &[f64], k: usize, dist: &dyn Fn(u32) -> f64) -> Vec<(f64, u32)> {
        scan_k_nearest(self.live(), k, dist)
    }
}

/// The scan's nearest over `ids` (increasing): the first minimum, so a first node at
/// distance NaN stays the answer (no distance is less than NaN) and later NaNs never win.
pub(super) fn scan_nearest(ids: impl Iterator<Item = u32>, dist: &dyn Fn(u32) -> f64) -> Option<(u32, f64)> {
    let mut best: Option<(u32, f64)> = None;
    for id in ids {
        let d = dist(id);
        if best.is_none_or(|(_, bd)| d < bd) {
            best = Some((id, d));
        }
    }
    best
}

/// The scan's ball query over `ids` (increasing), in id order.
pub(super) fn scan_within(ids: impl Iterator<Item = u32>, radius: f64, dist: &dyn Fn(u32) -> f64) -> Vec<u32> {
    ids.filter(|&id| dist(id) <= radius).collect()
}

/// The scan's `k` smallest `(dist, id)` over `ids`, ordered by `f64::total_cmp` and then id.
pub(super) fn scan_k_nearest(ids: impl Iterator<Item = u32>, k: usize, dist: &dyn Fn(u32) -> f64) -> Vec<(f64, u32)> {
    let mut all: Vec<(f64, u32)> = ids.map(|id| (dist(id), id)).collect();
    let order = |a: &(f64, u32), b: &(f64, u32)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
    if k < all.len() {
        all.select_nth_unstable_by(k, order);
        all.truncate(k);
    }
    all.sort_by(order);
    all
}
