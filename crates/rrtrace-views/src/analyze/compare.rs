//! Why some seeds fail: two groups of recordings of one map, side by side.
//!
//! Each recording is folded once ([`fold_run`], an observer of [`replay`]) into what a
//! comparison needs: its outcome, size and depth, its rejections per obstacle, its closest
//! approach to the goal over iterations, where its nodes and rejections fell on a grid over the
//! map, and the first iteration its tree reached each grid cell. [`compare`] then puts two
//! groups side by side (by default the failing and the succeeding runs of one set):
//!
//! - densities are per iteration (a cell's nodes divided by the run's iterations, then the
//!   mean over the group's runs), so a long failing run and a short succeeding one compare;
//! - every figure carries its group's number of runs;
//! - the region whose first entry is reported is the user's, or else the 3 x 3 cells around
//!   the cell where the first group's rejected edges (per iteration) most exceed the second's.
//!
//! Memory is bounded by the grid and by the runs' sizes: per run, three grids of cells and the
//! closest-approach improvements (at most one per node).

use crate::analyze::region::Rect;
use crate::event::Event;
use crate::map::{Bounds, Map, Obstacle};
use crate::read::{replay, TreeState};
use crate::view::View;
use serde::Serialize;
use std::collections::BTreeMap;

/// Grid cells across the map's width by default.
pub const DEFAULT_CELLS: usize = 40;

/// The grid the densities are counted on: `cols` x `rows` cells over the map's bounds, row 0
/// at the bottom.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CellGrid {
    /// The map's bounds.
    pub bounds: Bounds,
    /// Columns.
    pub cols: usize,
    /// Rows.
    pub rows: usize,
}

impl CellGrid {
    /// `cols` cells across (1 to 400), square-ish cells down.
    pub fn new(bounds: Bounds, cols: usize) -> Self {
        let cols = cols.clamp(1, 400);
        let (w, h) = (bounds.max[0] - bounds.min[0], bounds.max[1] - bounds.min[1]);
        let rows = ((cols as f64) * h / w).round().clamp(1.0, 400.0) as usize;
        CellGrid { bounds, cols, rows }
    }

    /// Cells in all.
    pub fn len(&self) -> usize {
        self.cols * self.rows
    }

    /// Whether the grid has no cells (never: at least one).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The cell holding `p`, if `p` is inside the bounds.
    pub fn cell_of(&self, p: [f64; 2]) -> Option<usize> {
        let b = &self.bounds;
        let fx = (p[0] - b.min[0]) / (b.max[0] - b.min[0]);
        let fy = (p[1] - b.min[1]) / (b.max[1] - b.min[1]);
        if !(0.0..=1.0).contains(&fx) || !(0.0..=1.0).contains(&fy) {
            return None;
        }
        let c = ((fx * self.cols as f64) as usize).min(self.cols - 1);
        let r = ((fy * self.rows as f64) as usize).min(self.rows - 1);
        Some(r * self.cols + c)
    }

    /// Cell `i`'s rectangle.
    pub fn rect(&self, i: usize) -> Rect {
        self.block(i, 0)
    }

    /// The rectangle of the cells within `grow` cells of cell `i` (clipped to the grid).
    pub fn block(&self, i: usize, grow: usize) -> Rect {
        let (c, r) = (i % self.cols, i / self.cols);
        let (c0, c1) = (c.saturating_sub(grow), (c + grow).min(self.cols - 1));
        let (r0, r1) = (r.saturating_sub(grow), (r + grow).min(self.rows - 1));
        let b = &self.bounds;
        let (cw, ch) = ((b.max[0] - b.min[0]) / self.cols as f64, (b.max[1] - b.min[1]) / self.rows as f64);
        Rect {
            min: [b.min[0] + c0 as f64 * cw, b.min[1] + r0 as f64 * ch],
            max: [b.min[0] + (c1 + 1) as f64 * cw, b.min[1] + (r1 + 1) as f64 * ch],
        }
    }

    /// The cells within `grow` cells of cell `i`.
    fn block_cells(&self, i: usize, grow: usize) -> Vec<usize> {
        let (c, r) = (i % self.cols, i / self.cols);
        let mut out = Vec::new();
        for rr in r.saturating_sub(grow)..=(r + grow).min(self.rows - 1) {
            for cc in c.saturating_sub(grow)..=(c + grow).min(self.cols - 1) {
                out.push(rr * self.cols + cc);
            }
        }
        out
    }
}

/// An iteration's cell was never reached.
const NEVER: u32 = u32::MAX;

/// What one recording showed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunFigures {
    /// The recording (as given).
    pub name: String,
    /// Its seed.
    pub seed: u64,
    /// `solved`, `path_collides`, `iteration_budget`, `time_budget`, `interrupted`, or
    /// `unfinished` (no `finished` event).
    pub outcome: String,
    /// Solved, and no path the certified re-check rejects.
    pub solved: bool,
    /// Its last iteration.
    pub iterations: u64,
    /// Nodes added (both trees; pruned ones included).
    pub nodes: u64,
    /// The deepest node's depth at the end (edges from its root).
    pub max_depth: u64,
    /// The mean depth of the nodes at the end.
    pub mean_depth: f64,
    /// Rejected edges.
    pub rejections: u64,
    /// Rejected edges per obstacle hit (map index; `None`: not known, or the bounds).
    pub rejections_by_obstacle: BTreeMap<Option<u32>, u64>,
    /// The start tree's closest approach to the goal: each improvement as (iteration,
    /// distance), distances between drawn points (the position; an arm's end effector).
    pub closest: Vec<(u64, f64)>,
    /// The first iteration the tree had a node in the region the user gave.
    pub first_in_rect: Option<u64>,
    #[serde(skip)]
    node_cells: Vec<u32>,
    #[serde(skip)]
    rejection_cells: Vec<u32>,
    #[serde(skip)]
    first_entry_cells: Vec<u32>,
}

impl RunFigures {
    /// The closest approach by iteration `it`.
    pub fn closest_at(&self, it: u64) -> Option<f64> {
        self.closest.iter().take_while(|c| c.0 <= it).last().map(|c| c.1)
    }
}

/// Folds one recording's events into its figures, in one pass. `rect` is the user's region
/// (if any); `name` and `seed` label the run.
pub fn fold_run(
    name: &str,
    seed: u64,
    map: &Map,
    grid: &CellGrid,
    rect: Option<Rect>,
    events: impl IntoIterator<Item = Event<Vec<f64>>>,
) -> RunFigures {
    let view = View::new(&map.robot);
    let goal = view.point(&map.goal);
    let mut f = RunFigures {
        name: name.to_string(),
        seed,
        outcome: String::new(),
        solved: false,
        iterations: 0,
        nodes: 0,
        max_depth: 0,
        mean_depth: 0.0,
        rejections: 0,
        rejections_by_obstacle: BTreeMap::new(),
        closest: Vec::new(),
        first_in_rect: None,
        node_cells: vec![0; grid.len()],
        rejection_cells: vec![0; grid.len()],
        first_entry_cells: vec![NEVER; grid.len()],
    };
    let mut collides = false;
    let mut best = f64::INFINITY;
    let mut observe = |e: &Event<Vec<f64>>, _: &TreeState| {
        let it = e.iteration();
        f.iterations = f.iterations.max(it);
        match e {
            Event::NodeAdded(a) => {
                let p = view.point(&a.state);
                if let Some(c) = grid.cell_of(p) {
                    f.node_cells[c] = f.node_cells[c].saturating_add(1);
                    let at = u32::try_from(it).unwrap_or(NEVER - 1);
                    f.first_entry_cells[c] = f.first_entry_cells[c].min(at);
                }
                if rect.is_some_and(|r| r.contains(p)) {
                    f.first_in_rect.get_or_insert(it);
                }
                let d = (p[0] - goal[0]).hypot(p[1] - goal[1]);
                if a.tree == 0 && d < best {
                    best = d;
                    f.closest.push((it, d));
                }
            }
            Event::EdgeRejected(r) => {
                f.rejections += 1;
                *f.rejections_by_obstacle.entry(r.obstacle).or_insert(0) += 1;
                let at = r.contact.unwrap_or_else(|| view.point(&r.to));
                if let Some(c) = grid.cell_of(at) {
                    f.rejection_cells[c] = f.rejection_cells[c].saturating_add(1);
                }
            }
            Event::PathChecked(c) if !c.colliding.is_empty() => collides = true,
            _ => {}
        }
    };
    let tree = replay(events, &mut [&mut observe]);
    f.nodes = tree.len() as u64;
    let depths = depths(&tree);
    f.max_depth = depths.iter().copied().max().unwrap_or(0);
    f.mean_depth = if depths.is_empty() { 0.0 } else { depths.iter().sum::<u64>() as f64 / depths.len() as f64 };
    let (outcome, solved) = match tree.ending() {
        _ if collides => ("path_collides".to_string(), false),
        Some(end) => (end.outcome.name().to_string(), end.outcome == crate::event::OutcomeKind::Solved),
        None => ("unfinished".to_string(), false),
    };
    f.outcome = outcome;
    f.solved = solved;
    f
}

/// Every node's depth, each parent chain walked once (memoised; a chain longer than the tree,
/// which only a corrupt stream has, stops there).
fn depths(tree: &TreeState) -> Vec<u64> {
    let n = tree.len();
    let mut depth: Vec<Option<u64>> = vec![None; n];
    let mut chain = Vec::new();
    for start in 0..n {
        let mut cur = Some(start);
        chain.clear();
        let mut base = 0;
        while let Some(k) = cur {
            if let Some(d) = depth[k] {
                base = d + 1;
                break;
            }
            if chain.len() > n {
                break;
            }
            chain.push(k);
            cur = tree.node(k as u32).and_then(|node| node.parent).map(|p| p as usize).filter(|&p| p < n);
            if cur.is_none() {
                base = 0;
            }
        }
        // `chain` runs from `start` up; its last node sits at depth `base`.
        for (i, &k) in chain.iter().rev().enumerate() {
            depth[k] = Some(base + i as u64);
        }
    }
    depth.into_iter().map(|d| d.unwrap_or(0)).collect()
}

/// Median and quartiles of a figure over a group's runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// Runs the figure covers.
    pub n: usize,
    /// Median.
    pub median: f64,
    /// Lower quartile.
    pub q1: f64,
    /// Upper quartile.
    pub q3: f64,
}

/// The `q`-quantile of sorted `v` (linear between order statistics).
fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let x = q * (v.len() - 1) as f64;
    let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
    v[lo] + (v[hi] - v[lo]) * (x - lo as f64)
}

impl Spread {
    /// The spread of `values` (`None` when empty).
    pub fn of(mut values: Vec<f64>) -> Option<Spread> {
        values.retain(|v| v.is_finite());
        if values.is_empty() {
            return None;
        }
        values.sort_by(f64::total_cmp);
        Some(Spread {
            n: values.len(),
            median: quantile(&values, 0.5),
            q1: quantile(&values, 0.25),
            q3: quantile(&values, 0.75),
        })
    }
}

/// One point of a group's closest-approach curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CurvePoint {
    /// The iteration.
    pub iteration: u64,
    /// The median distance over the group's runs (a run that ended keeps its last value).
    pub median: f64,
    /// Lower quartile.
    pub q1: f64,
    /// Upper quartile.
    pub q3: f64,
    /// Runs still planning at this iteration.
    pub running: usize,
}

/// One obstacle's rejections in one group.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ObstacleRejections {
    /// Mean rejected edges per run.
    pub per_run: f64,
    /// Mean rejected edges per 1,000 iterations (each run's rate, then the mean).
    pub per_1000_iterations: f64,
    /// Its share of the group's rejected edges.
    pub share: f64,
}

/// One obstacle, compared.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObstacleRow {
    /// Map index (`None`: not known, or the bounds).
    pub obstacle: Option<u32>,
    /// What it is (`rect [9, 11] x [0, 4.86]`).
    pub description: String,
    /// Each group's figures, in group order.
    pub groups: [ObstacleRejections; 2],
}

/// First entry into the region, in one group.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Entry {
    /// Runs in the group.
    pub runs: usize,
    /// Runs whose tree entered the region.
    pub entered: usize,
    /// The iteration of first entry over those runs.
    pub iteration: Option<Spread>,
}

/// One group's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupFigures {
    /// The group's name (`failing`, `succeeding`, or the user's).
    pub label: String,
    /// Runs in it.
    pub runs: usize,
    /// Runs by outcome.
    pub outcomes: BTreeMap<String, usize>,
    /// Iterations.
    pub iterations: Option<Spread>,
    /// Nodes.
    pub nodes: Option<Spread>,
    /// Nodes per iteration (how often an extension succeeded).
    pub nodes_per_iteration: Option<Spread>,
    /// Rejected edges per 1,000 iterations.
    pub rejections_per_1000_iterations: Option<Spread>,
    /// The deepest node's depth.
    pub max_depth: Option<Spread>,
    /// The mean node depth.
    pub mean_depth: Option<Spread>,
    /// The closest approach to the goal at the end.
    pub final_closest: Option<Spread>,
    /// First entry into the region.
    pub entry: Entry,
    /// Nodes per iteration in each grid cell, the mean over the group's runs (row-major, row 0
    /// at the bottom).
    pub density: Vec<f64>,
    /// Rejected edges (where they touched) per iteration in each cell, the mean over the
    /// group's runs.
    pub rejection_density: Vec<f64>,
}

/// Where the region came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Region {
    /// The rectangle.
    pub rect: Rect,
    /// How it was chosen: `given`, or where the rejected edges point to.
    pub chosen: String,
}

/// A cell where one group's density most exceeds the other's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HotCell {
    /// The cell's rectangle.
    pub rect: Rect,
    /// The first group's density less the second's (nodes per iteration).
    pub difference: f64,
}

/// Two groups of runs side by side.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// The map's name.
    pub map: String,
    /// The grid the densities are counted on.
    pub grid: CellGrid,
    /// The two groups.
    pub groups: [GroupFigures; 2],
    /// The region first entry is measured for (`None` when there is none to choose).
    pub region: Option<Region>,
    /// Rejections per obstacle, the obstacles the groups hit most first.
    pub obstacles: Vec<ObstacleRow>,
    /// Iterations the closest-approach curves are given at.
    pub closest: [Vec<CurvePoint>; 2],
    /// The first group's density less the second's, per cell.
    pub density_difference: Vec<f64>,
    /// The largest absolute difference (the colour scale's end).
    pub density_difference_max: f64,
    /// Cells where the first group's trees went most beyond the second's.
    pub first_group_excess: Vec<HotCell>,
    /// Cells where the second group's trees went most beyond the first's.
    pub second_group_excess: Vec<HotCell>,
    /// Every run's figures, by group.
    pub runs: [Vec<RunFigures>; 2],
}

/// A short description of an obstacle.
pub fn describe(o: &Obstacle) -> String {
    let n = |x: f64| {
        let s = format!("{x:.2}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    };
    match o {
        Obstacle::Circle { center, radius } => {
            format!("circle at ({}, {}) r {}", n(center[0]), n(center[1]), n(*radius))
        }
        Obstacle::Rect { min, max } => {
            format!("rect [{}, {}] x [{}, {}]", n(min[0]), n(max[0]), n(min[1]), n(max[1]))
        }
        Obstacle::Polygon { points } => {
            let (lo, hi) = o.aabb();
            format!(
                "polygon of {} vertices in [{}, {}] x [{}, {}]",
                points.len(),
                n(lo[0]),
                n(hi[0]),
                n(lo[1]),
                n(hi[1])
            )
        }
        Obstacle::Segment { a, b } => format!("segment ({}, {}) - ({}, {})", n(a[0]), n(a[1]), n(b[0]), n(b[1])),
    }
}

/// Iterations for a closest-approach curve up to `last`: `points` evenly spaced, from 0.
pub fn checkpoints(last: u64, points: u64) -> Vec<u64> {
    let points = points.max(1);
    let mut v: Vec<u64> = (0..=points).map(|k| last * k / points).collect();
    v.dedup();
    v
}

/// Iterations 1, 2, 5, 10, 20, 50, ... up to `last`, and `last` (for a table).
pub fn decades(last: u64) -> Vec<u64> {
    let mut v = Vec::new();
    let mut p = 1u64;
    'outer: loop {
        for m in [1, 2, 5] {
            let it = p.saturating_mul(m);
            if it >= last {
                break 'outer;
            }
            v.push(it);
        }
        p = p.saturating_mul(10);
    }
    v.push(last);
    v
}

/// A group's closest-approach curve at `at`.
pub fn closest_curve(runs: &[RunFigures], at: &[u64]) -> Vec<CurvePoint> {
    at.iter()
        .filter_map(|&it| {
            let s = Spread::of(runs.iter().filter_map(|r| r.closest_at(it)).collect())?;
            Some(CurvePoint {
                iteration: it,
                median: s.median,
                q1: s.q1,
                q3: s.q3,
                running: runs.iter().filter(|r| r.iterations >= it).count(),
            })
        })
        .collect()
}

fn mean_cells(runs: &[RunFigures], cells: usize, per_run: impl Fn(&RunFigures, usize) -> f64) -> Vec<f64> {
    let mut out = vec![0.0; cells];
    if runs.is_empty() {
        return out;
    }
    for r in runs {
        for (c, o) in out.iter_mut().enumerate() {
            *o += per_run(r, c);
        }
    }
    for o in &mut out {
        *o /= runs.len() as f64;
    }
    out
}

fn group(label: &str, runs: &[RunFigures], grid: &CellGrid, region_cells: Option<&[usize]>) -> GroupFigures {
    let mut outcomes = BTreeMap::new();
    for r in runs {
        *outcomes.entry(r.outcome.clone()).or_insert(0) += 1;
    }
    let per = |f: fn(&RunFigures) -> f64| Spread::of(runs.iter().map(f).collect());
    let first_entry = |r: &RunFigures| -> Option<u64> {
        match region_cells {
            Some(cells) => cells
                .iter()
                .filter_map(|&c| r.first_entry_cells.get(c).copied())
                .filter(|&i| i != NEVER)
                .min()
                .map(u64::from),
            None => r.first_in_rect,
        }
    };
    let entries: Vec<f64> = runs.iter().filter_map(first_entry).map(|i| i as f64).collect();
    GroupFigures {
        label: label.to_string(),
        runs: runs.len(),
        outcomes,
        iterations: per(|r| r.iterations as f64),
        nodes: per(|r| r.nodes as f64),
        nodes_per_iteration: per(|r| r.nodes as f64 / r.iterations.max(1) as f64),
        rejections_per_1000_iterations: per(|r| 1000.0 * r.rejections as f64 / r.iterations.max(1) as f64),
        max_depth: per(|r| r.max_depth as f64),
        mean_depth: per(|r| r.mean_depth),
        final_closest: per(|r| r.closest.last().map_or(f64::NAN, |c| c.1)),
        entry: Entry { runs: runs.len(), entered: entries.len(), iteration: Spread::of(entries) },
        density: mean_cells(runs, grid.len(), |r, c| r.node_cells[c] as f64 / r.iterations.max(1) as f64),
        rejection_density: mean_cells(runs, grid.len(), |r, c| {
            r.rejection_cells[c] as f64 / r.iterations.max(1) as f64
        }),
    }
}

/// Splits `runs` by outcome: the failing runs first, then the succeeding ones.
pub fn split_by_outcome(runs: Vec<RunFigures>) -> [Vec<RunFigures>; 2] {
    let (ok, failing): (Vec<_>, Vec<_>) = runs.into_iter().partition(|r| r.solved);
    [failing, ok]
}

/// Compares two groups of runs of `map` (labels in `labels`), counted on `grid`; `rect` is
/// the user's region, else the 3 x 3 cells around where the first group's rejected edges per
/// iteration most exceed the second's (with a group empty, where the other's concentrate).
pub fn compare(
    map: &Map,
    grid: CellGrid,
    labels: [&str; 2],
    runs: [Vec<RunFigures>; 2],
    rect: Option<Rect>,
) -> Comparison {
    // The region: the user's, or the 3 x 3 cells around the cell where the first group's
    // rejected edges (per iteration) most exceed the second's; with one group empty, where the
    // other's concentrate.
    let rejection_means =
        |rs: &[RunFigures]| mean_cells(rs, grid.len(), |r, c| r.rejection_cells[c] as f64 / r.iterations.max(1) as f64);
    let mut region = rect.map(|rect| (Region { rect, chosen: "given".into() }, None));
    if region.is_none() {
        let (m0, m1) = (rejection_means(&runs[0]), rejection_means(&runs[1]));
        let (score, chosen): (Vec<f64>, String) = match (runs[0].is_empty(), runs[1].is_empty()) {
            (false, false) => (
                m0.iter().zip(&m1).map(|(a, b)| a - b).collect(),
                format!("where the {} runs' rejected edges most exceed the {} runs'", labels[0], labels[1]),
            ),
            (false, true) => (m0, format!("where the {} runs' rejected edges concentrate", labels[0])),
            _ => (m1, format!("where the {} runs' rejected edges concentrate", labels[1])),
        };
        let top = score.iter().enumerate().filter(|(_, v)| **v > 0.0).max_by(|a, b| a.1.total_cmp(b.1));
        if let Some((cell, _)) = top {
            region = Some((Region { rect: grid.block(cell, 1), chosen }, Some(grid.block_cells(cell, 1))));
        }
    }
    let region_cells = region.as_ref().and_then(|r| r.1.clone());
    let has_region = region.is_some();
    let groups = [0, 1].map(|g| {
        let mut figures = group(labels[g], &runs[g], &grid, region_cells.as_deref());
        if !has_region {
            figures.entry = Entry { runs: runs[g].len(), entered: 0, iteration: None };
        }
        figures
    });
    // Rejections per obstacle.
    let mut keys: Vec<Option<u32>> =
        runs.iter().flatten().flat_map(|r| r.rejections_by_obstacle.keys().copied()).collect();
    keys.sort();
    keys.dedup();
    let mut obstacles: Vec<ObstacleRow> = keys
        .into_iter()
        .map(|k| {
            let per_group = [0, 1].map(|g| {
                let rs = &runs[g];
                let n = rs.len().max(1) as f64;
                let hits: Vec<f64> =
                    rs.iter().map(|r| r.rejections_by_obstacle.get(&k).copied().unwrap_or(0) as f64).collect();
                let all: f64 = rs.iter().map(|r| r.rejections as f64).sum();
                ObstacleRejections {
                    per_run: hits.iter().sum::<f64>() / n,
                    per_1000_iterations: rs
                        .iter()
                        .zip(&hits)
                        .map(|(r, h)| 1000.0 * h / r.iterations.max(1) as f64)
                        .sum::<f64>()
                        / n,
                    share: if all > 0.0 { hits.iter().sum::<f64>() / all } else { 0.0 },
                }
            });
            let description = match k.and_then(|i| map.obstacles.get(i as usize)) {
                Some(o) => describe(o),
                None => "unknown obstacle, or the bounds".into(),
            };
            ObstacleRow { obstacle: k, description, groups: per_group }
        })
        .collect();
    obstacles.sort_by(|a, b| {
        let key = |r: &ObstacleRow| r.groups[0].per_1000_iterations + r.groups[1].per_1000_iterations;
        key(b).total_cmp(&key(a)).then(a.obstacle.cmp(&b.obstacle))
    });
    let last = runs.iter().flatten().map(|r| r.iterations).max().unwrap_or(0);
    let at = checkpoints(last, 60);
    let closest = [closest_curve(&runs[0], &at), closest_curve(&runs[1], &at)];
    let density_difference: Vec<f64> = groups[0].density.iter().zip(&groups[1].density).map(|(a, b)| a - b).collect();
    let density_difference_max = density_difference.iter().fold(0.0f64, |m, d| m.max(d.abs()));
    let hot = |sign: f64| {
        let mut cells: Vec<(usize, f64)> =
            density_difference.iter().copied().enumerate().filter(|(_, d)| d * sign > 0.0).collect();
        cells.sort_by(|a, b| (b.1 * sign).total_cmp(&(a.1 * sign)).then(a.0.cmp(&b.0)));
        cells.into_iter().take(3).map(|(c, d)| HotCell { rect: grid.rect(c), difference: d }).collect()
    };
    Comparison {
        map: map.name.clone(),
        grid,
        first_group_excess: hot(1.0),
        second_group_excess: hot(-1.0),
        groups,
        region: region.map(|r| r.0),
        obstacles,
        closest,
        density_difference,
        density_difference_max,
        runs,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::event::{EdgeRejected, Finished, NodeAdded, OutcomeKind};

    fn map() -> Map {
        Map::parse(
            r#"
name = "box"
bounds = { min = [0.0, 0.0], max = [10.0, 10.0] }
start = [1.0, 1.0]
goal = [9.0, 9.0]
[[obstacles]]
shape = "rect"
min = [4.0, 0.0]
max = [6.0, 8.0]
"#,
            "box.toml",
        )
        .unwrap()
    }

    fn node(it: u64, id: u32, parent: Option<u32>, at: [f64; 2]) -> Event<Vec<f64>> {
        Event::NodeAdded(NodeAdded { iteration: it, node: id, parent, state: at.to_vec(), cost: 0.0, tree: 0 })
    }

    fn finished(it: u64, outcome: OutcomeKind) -> Event<Vec<f64>> {
        Event::Finished(Finished { iteration: it, outcome, nodes: 0, path: Vec::new(), path_length: None })
    }

    fn rejected(it: u64, at: [f64; 2]) -> Event<Vec<f64>> {
        Event::EdgeRejected(EdgeRejected {
            iteration: it,
            from: 0,
            to: at.to_vec(),
            obstacle: Some(0),
            contact: Some(at),
            tree: 0,
        })
    }

    /// A failing run that stalls at the wall and a succeeding one that goes over it: the
    /// figures say so, per iteration and with the runs counted.
    #[test]
    fn a_stalled_run_and_a_solved_one_differ_where_they_went() {
        let m = map();
        let grid = CellGrid::new(m.bounds, 10);
        let mut stalled =
            vec![node(0, 0, None, [1.0, 1.0]), node(1, 1, Some(0), [2.0, 1.0]), node(2, 2, Some(1), [3.0, 1.0])];
        for it in 3..=100 {
            stalled.push(rejected(it, [4.0, 1.5]));
        }
        stalled.push(finished(100, OutcomeKind::IterationBudget));
        let solved = vec![
            node(0, 0, None, [1.0, 1.0]),
            node(1, 1, Some(0), [2.0, 5.0]),
            node(2, 2, Some(1), [3.0, 9.0]),
            node(3, 3, Some(2), [7.0, 9.0]),
            node(4, 4, Some(3), [9.0, 9.0]),
            finished(4, OutcomeKind::Solved),
        ];
        let a = fold_run("a", 0, &m, &grid, None, stalled);
        let b = fold_run("b", 1, &m, &grid, None, solved);
        assert_eq!(
            (a.outcome.as_str(), a.solved, a.iterations, a.nodes, a.max_depth),
            ("iteration_budget", false, 100, 3, 2)
        );
        assert_eq!((b.outcome.as_str(), b.solved, b.max_depth), ("solved", true, 4));
        assert_eq!(a.rejections_by_obstacle.get(&Some(0)), Some(&98));
        assert_eq!(b.closest.last(), Some(&(4, 0.0)));
        let [failing, ok] = split_by_outcome(vec![b, a]);
        let c = compare(&m, grid, ["failing", "succeeding"], [failing, ok], None);
        assert_eq!((c.groups[0].runs, c.groups[1].runs), (1, 1));
        // The region is chosen around the failing run's rejections at (4, 1.5): cells x 3..5, y 0..2.
        let r = c.region.as_ref().unwrap();
        assert_eq!((r.rect.min, r.rect.max), ([3.0, 0.0], [6.0, 3.0]));
        assert_eq!(c.groups[0].entry.entered, 1, "the failing run reached the wall at iteration 2");
        assert_eq!(c.groups[0].entry.iteration.unwrap().median, 2.0);
        assert_eq!(c.groups[1].entry.entered, 0, "the solved run went round it");
        // Per iteration: the failing run's node at (3, 1) is 1/100 of an iteration's worth.
        let cell = grid.cell_of([3.0, 1.0]).unwrap();
        assert!((c.density_difference[cell] - 0.01).abs() < 1e-12);
        let top = grid.cell_of([9.0, 9.0]).unwrap();
        assert!((c.density_difference[top] + 0.25).abs() < 1e-12, "{}", c.density_difference[top]);
        assert_eq!(c.second_group_excess[0].difference, -0.25);
        assert_eq!(c.obstacles[0].obstacle, Some(0));
        assert!((c.obstacles[0].groups[0].per_1000_iterations - 980.0).abs() < 1e-9);
        // Closest approach: the failing run keeps its best (the node at (3, 1)) to the end.
        let end = c.closest[0].last().unwrap();
        assert_eq!(end.iteration, 100);
        assert!((end.median - (6.0f64.hypot(8.0))).abs() < 1e-12);
        assert_eq!(end.running, 1);
        assert_eq!(c.closest[1].last().unwrap().running, 0, "the solved run ended at 4");
    }

    #[test]
    fn depths_follow_parents_once() {
        let mut t = TreeState::new();
        for e in [
            node(0, 0, None, [0.0, 0.0]),
            node(1, 1, Some(0), [1.0, 0.0]),
            node(2, 2, Some(1), [2.0, 0.0]),
            node(3, 3, Some(0), [0.0, 1.0]),
        ] {
            t.apply(&e);
        }
        assert_eq!(depths(&t), vec![0, 1, 2, 1]);
    }

    #[test]
    fn decades_and_checkpoints() {
        assert_eq!(decades(250), vec![1, 2, 5, 10, 20, 50, 100, 200, 250]);
        assert_eq!(decades(1), vec![1]);
        assert_eq!(checkpoints(10, 5), vec![0, 2, 4, 6, 8, 10]);
        assert_eq!(Spread::of(vec![1.0, 2.0, 3.0, 4.0]).unwrap().median, 2.5);
    }
}
