//! Grid A*, the classical baseline: the map rasterised at `resolution` (a cell is blocked if
//! any obstacle touches it), 8-connected without corner cutting, octile heuristic. The path
//! runs start → cell centres → goal; its length is in world units. The planner's
//! `best_cost` is the grid length A* minimised (centre to centre).

use super::executor::{execute, Answer, Budget, Cx, NoRandomness, RunHeader, Step, StepPlanner};
use super::{ParamError, PlanResult};
use crate::collision::ObstacleWorld;
use crate::emit;
use crate::event::{CellExpanded, Event, GridBuilt, OutcomeKind};
use crate::map::Bounds;
use crate::rng::PlannerRng;
use crate::sink::EventSink;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Grid A* parameters.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GridParams {
    /// Cell size, world units.
    pub resolution: f64,
    /// Expansion budget.
    pub max_expansions: u64,
    /// The robot's radius: a cell is blocked if an obstacle comes within it (0: a point robot).
    #[serde(default)]
    pub robot_radius: f64,
    /// Wall-clock budget, seconds, checked before each expansion.
    #[serde(default)]
    pub time_limit: Option<f64>,
}

impl GridParams {
    /// Checks the parameters, naming the one at fault.
    pub fn validate(&self, bounds: &Bounds) -> Result<(), ParamError> {
        if !(self.resolution.is_finite() && self.resolution > 0.0) {
            return Err(ParamError::new("resolution", format!("must be a finite number > 0, got {}", self.resolution)));
        }
        let cells = ((bounds.max[0] - bounds.min[0]) / self.resolution).ceil()
            * ((bounds.max[1] - bounds.min[1]) / self.resolution).ceil();
        if cells > 2.0e7 {
            return Err(ParamError::new(
                "resolution",
                format!("{} gives {cells:.0} cells; at most 20 million", self.resolution),
            ));
        }
        super::validate_budget(0.0, self.max_expansions, self.time_limit)
    }
}

/// The rasterised map.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Lower-left corner of cell (0, 0).
    pub origin: [f64; 2],
    /// Cell size.
    pub resolution: f64,
    /// Columns.
    pub cols: usize,
    /// Rows.
    pub rows: usize,
    /// Blocked cells, row-major.
    pub blocked: Vec<bool>,
}

impl Grid {
    /// Rasterises `world` over `bounds`.
    pub fn new(world: &ObstacleWorld, bounds: &Bounds, resolution: f64) -> Self {
        Self::inflated(world, bounds, resolution, 0.0)
    }

    /// Rasterises `world` for a disc of `radius`: a cell is blocked if any obstacle comes within
    /// `radius` of it (touching counts), so a disc centred anywhere in a free cell is free.
    pub fn inflated(world: &ObstacleWorld, bounds: &Bounds, resolution: f64, radius: f64) -> Self {
        Self::inflated_while(world, bounds, resolution, radius, &mut || true).unwrap_or_else(|| Grid {
            origin: bounds.min,
            resolution,
            cols: 0,
            rows: 0,
            blocked: Vec::new(),
        })
    }

    /// [`Grid::inflated`], asking `go_on` before each row: `None` once it says stop (a fine
    /// grid takes seconds to rasterise, and the run's time budget covers it).
    fn inflated_while(
        world: &ObstacleWorld,
        bounds: &Bounds,
        resolution: f64,
        radius: f64,
        go_on: &mut dyn FnMut() -> bool,
    ) -> Option<Self> {
        let cols = (((bounds.max[0] - bounds.min[0]) / resolution).ceil() as usize).max(1);
        let rows = (((bounds.max[1] - bounds.min[1]) / resolution).ceil() as usize).max(1);
        let mut blocked = vec![false; cols * rows];
        for r in 0..rows {
            if !go_on() {
                return None;
            }
            for c in 0..cols {
                let min = [bounds.min[0] + c as f64 * resolution, bounds.min[1] + r as f64 * resolution];
                let max = [min[0] + resolution, min[1] + resolution];
                blocked[r * cols + c] =
                    !world.rect_free(min, max) || (radius > 0.0 && !world.rect_clear_by(min, max, radius));
            }
        }
        Some(Grid { origin: bounds.min, resolution, cols, rows, blocked })
    }

    /// The grid A* plans on: `occupancy`'s own cells when it is aligned with this grid (same
    /// origin, cell size and extent), inflated for a disc of `radius`; otherwise `world`
    /// rasterised. (Rasterising an occupancy map would block the free cells next to blocked
    /// ones, since touching counts.)
    pub fn for_map(
        world: &ObstacleWorld,
        bounds: &Bounds,
        resolution: f64,
        radius: f64,
        occupancy: Option<&crate::map::OccupancyGrid>,
    ) -> Self {
        Self::for_map_while(world, bounds, resolution, radius, occupancy, &mut || true).unwrap_or_else(|| Grid {
            origin: bounds.min,
            resolution,
            cols: 0,
            rows: 0,
            blocked: Vec::new(),
        })
    }

    /// [`Grid::for_map`], asking `go_on` before each row it rasterises: `None` once it says stop.
    fn for_map_while(
        world: &ObstacleWorld,
        bounds: &Bounds,
        resolution: f64,
        radius: f64,
        occupancy: Option<&crate::map::OccupancyGrid>,
        go_on: &mut dyn FnMut() -> bool,
    ) -> Option<Self> {
        let mut grid = Grid { origin: bounds.min, resolution, cols: 0, rows: 0, blocked: Vec::new() };
        grid.cols = (((bounds.max[0] - bounds.min[0]) / resolution).ceil() as usize).max(1);
        grid.rows = (((bounds.max[1] - bounds.min[1]) / resolution).ceil() as usize).max(1);
        match occupancy {
            Some(o)
                if o.resolution == resolution
                    && o.origin == bounds.min
                    && (o.cols, o.rows) == (grid.cols, grid.rows) =>
            {
                grid.blocked = o.blocked.clone();
                if radius > 0.0 {
                    for r in 0..grid.rows {
                        if !go_on() {
                            return None;
                        }
                        for c in 0..grid.cols {
                            let min = [grid.origin[0] + c as f64 * resolution, grid.origin[1] + r as f64 * resolution];
                            let max = [min[0] + resolution, min[1] + resolution];
                            let k = r * grid.cols + c;
                            grid.blocked[k] = grid.blocked[k] || !world.rect_clear_by(min, max, radius);
                        }
                    }
                }
                Some(grid)
            }
            _ => Self::inflated_while(world, bounds, resolution, radius, go_on),
        }
    }

    /// The cell holding `p` (clamped to the grid).
    pub fn cell_of(&self, p: [f64; 2]) -> (usize, usize) {
        let c = ((p[0] - self.origin[0]) / self.resolution).floor().max(0.0) as usize;
        let r = ((p[1] - self.origin[1]) / self.resolution).floor().max(0.0) as usize;
        (c.min(self.cols - 1), r.min(self.rows - 1))
    }

    /// A cell's centre.
    pub fn centre(&self, (c, r): (usize, usize)) -> [f64; 2] {
        [self.origin[0] + (c as f64 + 0.5) * self.resolution, self.origin[1] + (r as f64 + 0.5) * self.resolution]
    }

    /// Whether the cell is inside the grid and free.
    pub fn free(&self, c: isize, r: isize) -> bool {
        c >= 0
            && r >= 0
            && (c as usize) < self.cols
            && (r as usize) < self.rows
            && !self.blocked[r as usize * self.cols + c as usize]
    }

    /// The 8-connected moves from a cell without corner cutting: (neighbour, step cost).
    pub fn neighbours(&self, (c, r): (usize, usize)) -> impl Iterator<Item = ((usize, usize), f64)> + '_ {
        let (c, r) = (c as isize, r as isize);
        let diag = std::f64::consts::SQRT_2 * self.resolution;
        [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)].into_iter().filter_map(
            move |(dc, dr): (isize, isize)| {
                let (nc, nr) = (c + dc, r + dr);
                if !self.free(nc, nr) {
                    return None;
                }
                if dc != 0 && dr != 0 && !(self.free(c + dc, r) && self.free(c, r + dr)) {
                    return None; // no corner cutting
                }
                let cost = if dc != 0 && dr != 0 { diag } else { self.resolution };
                Some(((nc as usize, nr as usize), cost))
            },
        )
    }

    /// The octile distance between two cells, world units.
    pub fn octile(&self, a: (usize, usize), b: (usize, usize)) -> f64 {
        let dx = a.0.abs_diff(b.0) as f64;
        let dy = a.1.abs_diff(b.1) as f64;
        (dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy)) * self.resolution
    }
}

#[derive(PartialEq)]
struct Open {
    f: f64,
    g: f64,
    seq: u64,
    cell: usize,
}

impl Eq for Open {}

impl Ord for Open {
    // A min-heap on (f, then larger g, then insertion order): deterministic on ties.
    fn cmp(&self, o: &Self) -> Ordering {
        o.f.total_cmp(&self.f).then(self.g.total_cmp(&o.g)).then(o.seq.cmp(&self.seq))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// Runs grid A* from `start` to `goal` over `world` within `bounds` (on `occupancy`'s cells
/// where they align, see [`Grid::for_map`]).
#[allow(clippy::too_many_arguments)]
pub fn plan<S: EventSink<[f64; 2]>>(
    world: &ObstacleWorld,
    occupancy: Option<&crate::map::OccupancyGrid>,
    bounds: &Bounds,
    start: [f64; 2],
    goal: [f64; 2],
    params: &GridParams,
    seed: u64,
    sink: &mut S,
) -> Result<PlanResult<[f64; 2]>, ParamError> {
    params.validate(bounds)?;
    let header = RunHeader {
        planner: "astar",
        space: "point2",
        params: || {
            let mut recorded = serde_json::json!({"resolution": params.resolution, "max_iter": params.max_expansions});
            if let (Some(t), Some(o)) = (params.time_limit, recorded.as_object_mut()) {
                o.insert("time_limit".into(), t.into());
            }
            recorded
        },
        start: &start,
        goal: &goal,
    };
    let budget = Budget { max_iter: params.max_expansions, time_limit: params.time_limit, stop_at_first: true };
    let search = Search { world, occupancy, bounds, start, goal, params, grid: None, found: false };
    Ok(execute(search, header, budget, &mut NoRandomness(seed), sink))
}

/// Grid A*'s state between expansions.
struct Search<'p> {
    world: &'p ObstacleWorld,
    occupancy: Option<&'p crate::map::OccupancyGrid>,
    bounds: &'p Bounds,
    start: [f64; 2],
    goal: [f64; 2],
    params: &'p GridParams,
    /// The grid and the search on it, once rasterised.
    grid: Option<GridSearch>,
    found: bool,
}

/// A* on the rasterised grid: g-values, back pointers, the closed set and the open heap.
struct GridSearch {
    grid: Grid,
    goal: (usize, usize),
    g: Vec<f64>,
    came: Vec<u32>,
    closed: Vec<bool>,
    open: BinaryHeap<Open>,
    seq: u64,
}

impl GridSearch {
    fn idx(&self, c: (usize, usize)) -> usize {
        c.1 * self.grid.cols + c.0
    }
}

impl StepPlanner<[f64; 2]> for Search<'_> {
    fn begin<R: PlannerRng + ?Sized, S: EventSink<[f64; 2]>>(&mut self, cx: &mut Cx<'_, R, S>) -> Step {
        let params = self.params;
        // The time budget covers rasterising: a fine grid takes seconds before the first expansion.
        let mut stopped: Option<OutcomeKind> = None;
        let mut go_on = || {
            stopped = cx.budget_stop();
            stopped.is_none()
        };
        let Some(grid) = Grid::for_map_while(
            self.world,
            self.bounds,
            params.resolution,
            params.robot_radius,
            self.occupancy,
            &mut go_on,
        ) else {
            return Step::Stopped(stopped.unwrap_or(OutcomeKind::TimeBudget));
        };
        let (s, t) = (grid.cell_of(self.start), grid.cell_of(self.goal));
        emit!(
            cx.sink,
            Event::GridBuilt(GridBuilt {
                iteration: 0,
                resolution: params.resolution,
                cols: grid.cols as u32,
                rows: grid.rows as u32,
                blocked: grid.blocked.iter().filter(|b| **b).count() as u64,
                start_cell: [s.0 as u32, s.1 as u32],
                goal_cell: [t.0 as u32, t.1 as u32],
            })
        );
        let cells = grid.cols * grid.rows;
        let ends_free = grid.free(s.0 as isize, s.1 as isize) && grid.free(t.0 as isize, t.1 as isize);
        let mut search = GridSearch {
            grid,
            goal: t,
            g: vec![f64::INFINITY; cells],
            came: vec![u32::MAX; cells],
            closed: vec![false; cells],
            open: BinaryHeap::new(),
            seq: 0,
        };
        if ends_free {
            let k = search.idx(s);
            search.g[k] = 0.0;
            search.open.push(Open { f: search.grid.octile(s, t), g: 0.0, seq: 0, cell: k });
        }
        self.grid = Some(search);
        Step::Continue
    }

    fn step<R: PlannerRng + ?Sized, S: EventSink<[f64; 2]>>(&mut self, cx: &mut Cx<'_, R, S>) -> Step {
        let Some(gs) = &mut self.grid else { return Step::NothingLeft };
        let (cell, gu) = loop {
            let Some(Open { g: gu, cell, .. }) = gs.open.pop() else { return Step::NothingLeft };
            if !(gs.closed[cell] || gu > gs.g[cell]) {
                break (cell, gu);
            }
        };
        gs.closed[cell] = true;
        let (grid, t) = (&gs.grid, gs.goal);
        let u = (cell % grid.cols, cell / grid.cols);
        let found = u == t;
        if !found {
            for (v, w) in grid.neighbours(u) {
                let k = v.1 * grid.cols + v.0;
                let gv = gu + w;
                if !gs.closed[k] && gv < gs.g[k] {
                    gs.g[k] = gv;
                    gs.came[k] = cell as u32;
                    gs.seq += 1;
                    gs.open.push(Open { f: gv + grid.octile(v, t), g: gv, seq: gs.seq, cell: k });
                }
            }
        }
        emit!(
            cx.sink,
            Event::CellExpanded(CellExpanded {
                iteration: cx.iteration(),
                cell: [u.0 as u32, u.1 as u32],
                at: grid.centre(u),
                g: gu,
                f: gu + grid.octile(u, t),
                open: gs.open.len() as u32,
            })
        );
        if !found {
            return Step::Continue;
        }
        self.found = true;
        // The grid length (cell to cell), what A* minimised.
        cx.solved(gu);
        Step::Done
    }

    fn finish<R: PlannerRng + ?Sized, S: EventSink<[f64; 2]>>(self, cx: &mut Cx<'_, R, S>) -> Answer<[f64; 2]> {
        // Grid A*'s nodes are its expansions.
        let nodes = cx.iteration();
        let Some(gs) = self.grid.filter(|_| self.found) else {
            return Answer { path: None, nodes, queries: Vec::new() };
        };
        let grid = &gs.grid;
        let mut cells = vec![gs.idx(gs.goal)];
        while let Some(&k) = cells.last() {
            if gs.came[k] == u32::MAX {
                break;
            }
            cells.push(gs.came[k] as usize);
        }
        cells.reverse();
        // Start, the cell centres, goal: the end pieces lie inside free cells.
        let mut path = vec![self.start];
        path.extend(cells.iter().map(|&k| grid.centre((k % grid.cols, k / grid.cols))));
        path.push(self.goal);
        path.dedup();
        let length = crate::space::polyline_length(&path);
        Answer { path: Some((path, length)), nodes, queries: Vec::new() }
    }
}
