//! Plane geometry shared by analyses and sinks: Voronoi cells clipped to the world bounds
//! (by half-plane clipping) and polygon areas.

use crate::map::Bounds;

/// A convex polygon, counter-clockwise.
pub type Polygon = Vec<[f64; 2]>;

/// Area of a simple polygon (positive when counter-clockwise).
pub fn signed_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    (0..n).map(|i| p[i][0] * p[(i + 1) % n][1] - p[(i + 1) % n][0] * p[i][1]).sum::<f64>() / 2.0
}

/// Clips a convex polygon to the half-plane `{x : (x - m) . d <= 0}`.
fn clip(poly: &[[f64; 2]], m: [f64; 2], d: [f64; 2]) -> Polygon {
    let mut out = Vec::with_capacity(poly.len() + 1);
    clip_into(poly, m, d, &mut out);
    out
}

/// As [`clip`], into `out` (cleared first).
fn clip_into(poly: &[[f64; 2]], m: [f64; 2], d: [f64; 2], out: &mut Polygon) {
    out.clear();
    let side = |p: [f64; 2]| (p[0] - m[0]) * d[0] + (p[1] - m[1]) * d[1];
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let (sa, sb) = (side(a), side(b));
        if sa <= 0.0 {
            out.push(a);
        }
        if (sa <= 0.0) != (sb <= 0.0) {
            let t = sa / (sa - sb);
            out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
        }
    }
}

/// The cell of `sites[i]` within `bounds`. Sites at the same position as `sites[i]` with a
/// smaller index take the cell (ties go to the older node, as the nearest-neighbour search does).
pub fn cell(sites: &[[f64; 2]], i: usize, bounds: &Bounds) -> Polygon {
    let (lo, hi) = (bounds.min, bounds.max);
    let mut poly: Polygon = vec![lo, [hi[0], lo[1]], hi, [lo[0], hi[1]]];
    let p = sites[i];
    let d2 = |q: [f64; 2]| (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2);
    let mut others: Vec<(f64, usize)> = (0..sites.len()).filter(|&j| j != i).map(|j| (d2(sites[j]), j)).collect();
    others.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (dist2, j) in others {
        // Once a site is farther than twice the cell's farthest vertex, no bisector can cut it.
        let reach = poly.iter().map(|&v| d2(v)).fold(0.0, f64::max);
        if dist2 > 4.0 * reach {
            break;
        }
        let q = sites[j];
        if dist2 == 0.0 {
            if j < i {
                return Vec::new();
            }
            continue;
        }
        let m = [(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0];
        poly = clip(&poly, m, [q[0] - p[0], q[1] - p[1]]);
        if poly.is_empty() {
            break;
        }
    }
    poly
}

/// Every site's cell within `bounds`.
pub fn cells(sites: &[[f64; 2]], bounds: &Bounds) -> Vec<Polygon> {
    (0..sites.len()).map(|i| cell(sites, i, bounds)).collect()
}

/// Clips `poly` to the half-plane `{x : (x - m) . d <= 0}` when the line cuts it; `None` when
/// the whole polygon already lies inside (nothing changes).
fn clip_if_cut(poly: &[[f64; 2]], m: [f64; 2], d: [f64; 2]) -> Option<Polygon> {
    let side = |p: &[f64; 2]| (p[0] - m[0]) * d[0] + (p[1] - m[1]) * d[1];
    if poly.iter().all(|p| side(p) <= 0.0) {
        return None;
    }
    Some(clip(poly, m, d))
}

/// Sites bucketed on a uniform grid over the bounds (about two sites per bucket, rebuilt as
/// the count doubles), for "every site within r of p".
#[derive(Debug, Clone)]
struct SiteGrid {
    bounds: Bounds,
    cols: usize,
    rows: usize,
    size: [f64; 2],
    /// Each bucket's sites with their positions (read with the key: no second lookup).
    buckets: Vec<Vec<(usize, [f64; 2])>>,
}

impl SiteGrid {
    fn new(bounds: Bounds, capacity: usize) -> Self {
        let (w, h) = (bounds.max[0] - bounds.min[0], bounds.max[1] - bounds.min[1]);
        let buckets = (capacity / 2).clamp(1, 1 << 22) as f64;
        let cols = ((buckets * w / h).sqrt().round() as usize).clamp(1, 4096);
        let rows = ((buckets / cols as f64).round() as usize).clamp(1, 4096);
        SiteGrid {
            bounds,
            cols,
            rows,
            size: [w / cols as f64, h / rows as f64],
            buckets: vec![Vec::new(); cols * rows],
        }
    }

    fn bucket(&self, p: [f64; 2]) -> (usize, usize) {
        let f = |v: f64, lo: f64, s: f64, n: usize| {
            let k = ((v - lo) / s).floor();
            if k.is_nan() || k < 0.0 {
                0
            } else {
                (k as usize).min(n - 1)
            }
        };
        (f(p[0], self.bounds.min[0], self.size[0], self.cols), f(p[1], self.bounds.min[1], self.size[1], self.rows))
    }

    fn insert(&mut self, key: usize, p: [f64; 2]) {
        let (c, r) = self.bucket(p);
        self.buckets[r * self.cols + c].push((key, p));
    }

    fn remove(&mut self, key: usize, p: [f64; 2]) {
        let (c, r) = self.bucket(p);
        let b = &mut self.buckets[r * self.cols + c];
        if let Some(k) = b.iter().position(|&(x, _)| x == key) {
            b.swap_remove(k);
        }
    }

    /// Every site (key and position) whose bucket meets the square of half-side `r` around `p`.
    fn near(&self, p: [f64; 2], r: f64, out: &mut Vec<(usize, [f64; 2])>) {
        out.clear();
        let (c0, r0) = self.bucket([p[0] - r, p[1] - r]);
        let (c1, r1) = self.bucket([p[0] + r, p[1] + r]);
        for row in r0..=r1 {
            for col in c0..=c1 {
                out.extend_from_slice(&self.buckets[row * self.cols + col]);
            }
        }
    }
}

/// A Voronoi diagram of sites clipped to the bounds, kept up to date as sites come and go:
/// inserting a site clips only its neighbours' cells (the sites within twice its cell's
/// reach), removing one recomputes only theirs. Cells equal [`cell`]'s (up to rounding) for
/// the same sites, ties included: of sites at one position the smallest key takes the cell.
///
/// Sites are keyed by small integers (node ids); memory is the sites and their cells.
#[derive(Debug, Clone)]
pub struct VoronoiDiagram {
    bounds: Bounds,
    sites: Vec<Option<[f64; 2]>>,
    cells: Vec<Polygon>,
    /// Each cell's squared reach: the largest squared distance of a vertex from its site. A
    /// new site farther than twice the reach cannot cut the cell, which is then left unread.
    reach2: Vec<f64>,
    grid: SiteGrid,
    count: usize,
    scratch: Vec<(usize, [f64; 2])>,
    /// Candidate sites of a cell being computed: squared distance, key, position.
    by_distance: Vec<(f64, usize, [f64; 2])>,
}

/// How many of a cell's nearest candidate sites are put in order before the rest.
const NEAREST_FIRST: usize = 10;

impl VoronoiDiagram {
    /// An empty diagram over `bounds`.
    pub fn new(bounds: Bounds) -> Self {
        VoronoiDiagram {
            bounds,
            sites: Vec::new(),
            cells: Vec::new(),
            reach2: Vec::new(),
            grid: SiteGrid::new(bounds, 0),
            count: 0,
            scratch: Vec::new(),
            by_distance: Vec::new(),
        }
    }

    /// Sites in the diagram.
    pub fn len(&self) -> usize {
        self.count
    }

    /// Whether it has no sites.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Whether `key` is a site.
    pub fn contains(&self, key: usize) -> bool {
        self.sites.get(key).is_some_and(|s| s.is_some())
    }

    /// The cell of site `key` (empty if it is not a site, or a younger twin of another).
    pub fn cell(&self, key: usize) -> &[[f64; 2]] {
        match self.sites.get(key) {
            Some(Some(_)) => &self.cells[key],
            _ => &[],
        }
    }

    fn rebuild_grid(&mut self) {
        self.grid = SiteGrid::new(self.bounds, self.count.max(1) * 2);
        for (k, s) in self.sites.iter().enumerate() {
            if let Some(p) = s {
                self.grid.insert(k, *p);
            }
        }
    }

    /// The cell of site `i` from scratch: the sites within a radius that doubles until no
    /// site beyond it can cut the cell.
    fn compute_cell(&mut self, i: usize) -> Polygon {
        let Some(Some(p)) = self.sites.get(i).copied() else { return Vec::new() };
        let (lo, hi) = (self.bounds.min, self.bounds.max);
        let diag2 = (hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2);
        let d2 = |q: [f64; 2]| (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2);
        let mut r = 2.0 * self.grid.size[0].max(self.grid.size[1]);
        let mut near = std::mem::take(&mut self.scratch);
        let mut others = std::mem::take(&mut self.by_distance);
        let mut spare = Polygon::new();
        let by_distance =
            |a: &(f64, usize, [f64; 2]), b: &(f64, usize, [f64; 2])| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
        let out = loop {
            self.grid.near(p, r, &mut near);
            others.clear();
            others.extend(near.iter().filter(|&&(j, _)| j != i).map(|&(j, q)| (d2(q), j, q)).filter(|e| e.0 <= r * r));
            // Nearest first (the keys are distinct: the key breaks ties, so the order is one).
            // A cell is usually settled by its nearest few sites: those are put in order first,
            // and the rest only if they are reached.
            let mut ordered = others.len().min(NEAREST_FIRST);
            if others.len() > NEAREST_FIRST {
                others.select_nth_unstable_by(NEAREST_FIRST, by_distance);
            }
            others[..ordered].sort_unstable_by(by_distance);
            let mut poly: Polygon = vec![lo, [hi[0], lo[1]], hi, [lo[0], hi[1]]];
            let mut settled = false;
            let mut k = 0;
            while k < others.len() {
                if k == ordered {
                    others[k..].sort_unstable_by(by_distance);
                    ordered = others.len();
                }
                let (dist2, j, q) = others[k];
                k += 1;
                let reach = poly.iter().map(|&v| d2(v)).fold(0.0, f64::max);
                if dist2 > 4.0 * reach {
                    settled = true;
                    break;
                }
                if dist2 == 0.0 {
                    if j < i {
                        poly.clear();
                        break;
                    }
                    continue;
                }
                let (m, d) = ([(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0], [q[0] - p[0], q[1] - p[1]]);
                // A bisector that passes every vertex on p's side leaves the polygon as it is
                // (clipping would copy it unchanged): most far candidates are such.
                if poly.iter().all(|v| (v[0] - m[0]) * d[0] + (v[1] - m[1]) * d[1] <= 0.0) {
                    continue;
                }
                clip_into(&poly, m, d, &mut spare);
                std::mem::swap(&mut poly, &mut spare);
                if poly.is_empty() {
                    break;
                }
            }
            let reach = poly.iter().map(|&v| d2(v)).fold(0.0, f64::max);
            if settled || poly.is_empty() || 4.0 * reach <= r * r || r * r >= 4.0 * diag2 {
                break poly;
            }
            r *= 2.0;
        };
        self.scratch = near;
        self.by_distance = others;
        out
    }

    /// Sets site `k`'s cell and its reach.
    fn set_cell(&mut self, k: usize, cell: Polygon) {
        let q = self.sites[k].unwrap_or([0.0, 0.0]);
        self.reach2[k] = cell.iter().map(|v| (v[0] - q[0]).powi(2) + (v[1] - q[1]).powi(2)).fold(0.0, f64::max);
        self.cells[k] = cell;
    }

    /// Adds site `key` at `p` (replacing it if present); `changed` receives every key whose
    /// cell changed, `key`'s own first.
    pub fn insert(&mut self, key: usize, p: [f64; 2], changed: &mut Vec<usize>) {
        changed.clear();
        if self.contains(key) {
            let mut gone = Vec::new();
            self.remove(key, &mut gone);
        }
        if self.sites.len() <= key {
            self.sites.resize(key + 1, None);
            self.cells.resize(key + 1, Vec::new());
            self.reach2.resize(key + 1, 0.0);
        }
        self.sites[key] = Some(p);
        self.count += 1;
        if self.count > 2 * self.grid.buckets.len().max(1) * 2 {
            self.rebuild_grid();
        } else {
            self.grid.insert(key, p);
        }
        let own = self.compute_cell(key);
        changed.push(key);
        let reach = own.iter().map(|v| (v[0] - p[0]).powi(2) + (v[1] - p[1]).powi(2)).fold(0.0, f64::max);
        self.set_cell(key, own);
        let radius = 2.0 * reach.sqrt();
        let mut near = std::mem::take(&mut self.scratch);
        self.grid.near(p, radius, &mut near);
        for &(j, q) in &near {
            if j == key {
                continue;
            }
            if q == p {
                // A younger twin loses its cell to the older site.
                if j > key && !self.cells[j].is_empty() {
                    self.set_cell(j, Vec::new());
                    changed.push(j);
                }
                continue;
            }
            // Beyond twice the cell's reach (with a margin for rounding), the bisector passes
            // every vertex on q's side: the cell stays as it is.
            let d2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
            if d2 > 4.0 * self.reach2[j] * (1.0 + 1e-6) {
                continue;
            }
            let m = [(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0];
            if let Some(cut) = clip_if_cut(&self.cells[j], m, [p[0] - q[0], p[1] - q[1]]) {
                self.set_cell(j, cut);
                changed.push(j);
            }
        }
        self.scratch = near;
    }

    /// Takes site `key` out; `changed` receives every key whose cell changed (`key` first).
    pub fn remove(&mut self, key: usize, changed: &mut Vec<usize>) {
        changed.clear();
        let Some(Some(p)) = self.sites.get(key).copied() else { return };
        let old = std::mem::take(&mut self.cells[key]);
        self.reach2[key] = 0.0;
        self.sites[key] = None;
        self.count -= 1;
        self.grid.remove(key, p);
        changed.push(key);
        let reach = old.iter().map(|v| (v[0] - p[0]).powi(2) + (v[1] - p[1]).powi(2)).fold(0.0, f64::max);
        if old.is_empty() {
            return; // a younger twin: its older site keeps the cell
        }
        let mut near = std::mem::take(&mut self.scratch);
        self.grid.near(p, 2.0 * reach.sqrt(), &mut near);
        let neighbours: Vec<usize> = near.iter().map(|&(j, _)| j).collect();
        self.scratch = near;
        for j in neighbours {
            let fresh = self.compute_cell(j);
            if fresh != self.cells[j] {
                self.set_cell(j, fresh);
                changed.push(j);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Sites inserted one by one, some removed, some twins: every cell's area equals the cell
    /// computed from scratch for the same sites, after every change.
    #[test]
    fn the_incremental_diagram_matches_cells_from_scratch() {
        let b = Bounds { min: [0.0, 0.0], max: [10.0, 4.0] };
        let mut seed = 7;
        let mut d = VoronoiDiagram::new(b);
        let mut live: Vec<Option<[f64; 2]>> = Vec::new();
        let mut changed = Vec::new();
        for k in 0..300usize {
            let p = if k % 37 == 5 {
                live.iter().flatten().next().copied().unwrap_or([1.0, 1.0]) // a twin of an older site
            } else {
                [10.0 * lcg(&mut seed), 4.0 * lcg(&mut seed)]
            };
            d.insert(k, p, &mut changed);
            live.push(Some(p));
            if k % 11 == 10 {
                let gone = (lcg(&mut seed) * k as f64) as usize;
                if live[gone].is_some() {
                    d.remove(gone, &mut changed);
                    live[gone] = None;
                }
            }
            if k % 29 == 0 || k == 299 {
                let keys: Vec<usize> = (0..live.len()).filter(|&j| live[j].is_some()).collect();
                let sites: Vec<[f64; 2]> = keys.iter().map(|&j| live[j].unwrap()).collect();
                let total: f64 = keys.iter().map(|&j| signed_area(d.cell(j)).abs()).sum();
                assert!((total - 40.0).abs() < 1e-9, "the cells tile the bounds: {total}");
                for (i, &j) in keys.iter().enumerate() {
                    let want = signed_area(&cell(&sites, i, &b)).abs();
                    let got = signed_area(d.cell(j)).abs();
                    assert!((want - got).abs() < 1e-9, "after {k}: site {j}: {got} against {want}");
                }
            }
        }
        assert_eq!(d.len(), live.iter().flatten().count());
    }
}
