//! Lifelong Planning A* on a coarse grid, for `rrtrace replan --planner astar`.
//!
//! The search runs from the goal to the robot, so the robot may move between searches: that
//! is LPA* with the key modifier of D* Lite (Koenig and Likhachev, 2002), which keeps the
//! queue's keys valid as the robot's cell changes without reordering the queue. Between
//! cycles only the cells whose blocked state changed are handed in; LPA* repairs `g` where
//! those changes reach and no further. [`astar_expansions`] counts what A* from scratch
//! needs for the same query, the measure LPA*'s work is compared with.

use crate::planner::grid_astar::Grid;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

type Cell = (usize, usize);

/// LPA*'s costs are integers, so that keys compare exactly: with floating-point sums, two keys
/// equal in exact arithmetic can round apart, the queue then orders them wrongly, and the search
/// stops with a cost that is too low (found by replaying a run's grids against A*). A straight
/// move costs [`ORTHOGONAL`], a diagonal [`DIAGONAL`] (sqrt 2 to 7 digits); the octile heuristic
/// in the same units is exactly the cost of an unobstructed path, so it stays consistent.
pub const ORTHOGONAL: u64 = 10_000_000;
/// See [`ORTHOGONAL`].
pub const DIAGONAL: u64 = 14_142_136;
const INF: u64 = u64::MAX;

/// The octile distance in integer units.
fn h(a: Cell, b: Cell) -> u64 {
    let dx = a.0.abs_diff(b.0) as u64;
    let dy = a.1.abs_diff(b.1) as u64;
    (dx.max(dy) - dx.min(dy)) * ORTHOGONAL + dx.min(dy) * DIAGONAL
}

/// The moves from `u` (8-connected, no corner cutting) with their integer costs.
fn moves(grid: &Grid, u: Cell) -> impl Iterator<Item = (Cell, u64)> + '_ {
    grid.neighbours(u).map(move |(v, _)| (v, if v.0 != u.0 && v.1 != u.1 { DIAGONAL } else { ORTHOGONAL }))
}

/// An integer cost in world units.
fn world_cost(c: u64, resolution: f64) -> f64 {
    if c == INF {
        f64::INFINITY
    } else {
        c as f64 / ORTHOGONAL as f64 * resolution
    }
}

/// A queue key, compared lexicographically (then by cell index: deterministic ties): for LPA*
/// `(min(g, rhs) + h + km, min(g, rhs))`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Key(u64, u64);

struct Entry {
    key: Key,
    cell: usize,
}

impl PartialEq for Entry {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        o.key.cmp(&self.key).then(o.cell.cmp(&self.cell))
    }
}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// The incremental search: `g` and `rhs` per cell, the open queue (stale entries skipped
/// lazily: an entry counts only while its key is the cell's current one).
pub struct Lpa {
    /// The grid searched; [`Lpa::update_cells`] changes it.
    pub grid: Grid,
    goal: Cell,
    robot: Cell,
    last_robot: Cell,
    km: u64,
    g: Vec<u64>,
    rhs: Vec<u64>,
    queued: Vec<Option<Key>>,
    open: BinaryHeap<Entry>,
    /// Vertex expansions over the search's whole life.
    pub expansions: u64,
}

impl Lpa {
    /// A search towards `goal` on `grid`, the robot at `robot`; nothing is expanded yet.
    pub fn new(grid: Grid, robot: [f64; 2], goal: [f64; 2]) -> Self {
        let n = grid.cols * grid.rows;
        let (goal, robot) = (grid.cell_of(goal), grid.cell_of(robot));
        let mut s = Lpa {
            grid,
            goal,
            robot,
            last_robot: robot,
            km: 0,
            g: vec![INF; n],
            rhs: vec![INF; n],
            queued: vec![None; n],
            open: BinaryHeap::new(),
            expansions: 0,
        };
        let gi = s.index(goal);
        s.rhs[gi] = 0;
        s.push(goal);
        s
    }

    fn index(&self, (c, r): Cell) -> usize {
        r * self.grid.cols + c
    }

    fn cell(&self, i: usize) -> Cell {
        (i % self.grid.cols, i / self.grid.cols)
    }

    fn moves(&self, u: Cell) -> impl Iterator<Item = (Cell, u64)> + '_ {
        moves(&self.grid, u)
    }

    fn key(&self, u: Cell) -> Key {
        let i = self.index(u);
        let m = self.g[i].min(self.rhs[i]);
        if m == INF {
            return Key(INF, INF);
        }
        Key(m.saturating_add(h(self.robot, u)).saturating_add(self.km), m)
    }

    fn push(&mut self, u: Cell) {
        let key = self.key(u);
        let i = self.index(u);
        self.queued[i] = Some(key);
        self.open.push(Entry { key, cell: i });
    }

    /// Pops stale entries; the top live entry, if any.
    fn top(&mut self) -> Option<(Key, usize)> {
        while let Some(e) = self.open.peek() {
            if self.queued[e.cell] == Some(e.key) {
                return Some((e.key, e.cell));
            }
            self.open.pop();
        }
        None
    }

    fn blocked(&self, u: Cell) -> bool {
        self.grid.blocked[self.index(u)]
    }

    fn update_vertex(&mut self, u: Cell) {
        let i = self.index(u);
        if u != self.goal {
            self.rhs[i] = if self.blocked(u) {
                INF
            } else {
                self.moves(u).map(|(v, cost)| cost.saturating_add(self.g[self.index(v)])).min().unwrap_or(INF)
            };
        }
        self.queued[i] = None;
        if self.g[i] != self.rhs[i] {
            self.push(u);
        }
    }

    /// Moves the robot to the cell holding `p` (D* Lite's key modifier grows by the heuristic
    /// distance moved).
    pub fn move_robot(&mut self, p: [f64; 2]) {
        let cell = self.grid.cell_of(p);
        if cell != self.robot {
            self.km += h(self.last_robot, cell);
            self.last_robot = cell;
            self.robot = cell;
        }
    }

    /// Replaces the grid's blocked cells with `blocked` (same size), updating the search for
    /// every cell that changed and its neighbours (whose moves, diagonals included, may have
    /// changed). Returns how many cells changed.
    pub fn update_cells(&mut self, blocked: &[bool]) -> usize {
        let changed: Vec<usize> =
            (0..blocked.len().min(self.grid.blocked.len())).filter(|&i| self.grid.blocked[i] != blocked[i]).collect();
        for &i in &changed {
            self.grid.blocked[i] = blocked[i];
        }
        let mut touched: Vec<usize> = Vec::new();
        for &i in &changed {
            let (c, r) = self.cell(i);
            for dr in -1isize..=1 {
                for dc in -1isize..=1 {
                    let (nc, nr) = (c as isize + dc, r as isize + dr);
                    if nc >= 0 && nr >= 0 && (nc as usize) < self.grid.cols && (nr as usize) < self.grid.rows {
                        touched.push(nr as usize * self.grid.cols + nc as usize);
                    }
                }
            }
        }
        touched.sort_unstable();
        touched.dedup();
        for i in touched {
            let u = self.cell(i);
            self.update_vertex(u);
        }
        changed.len()
    }

    /// Brings `g` up to date for the robot's cell; returns the expansions it took.
    pub fn compute(&mut self) -> u64 {
        let before = self.expansions;
        let limit = 4 * (self.g.len() as u64) + 16;
        while let Some((k_old, i)) = self.top() {
            let r = self.index(self.robot);
            if !(k_old < self.key(self.robot) || self.rhs[r] != self.g[r]) {
                break;
            }
            if self.expansions - before > limit {
                break; // cannot happen for a consistent heuristic; a bound all the same
            }
            let u = self.cell(i);
            let k_new = self.key(u);
            if k_old < k_new {
                self.push(u);
                continue;
            }
            self.open.pop();
            self.queued[i] = None;
            self.expansions += 1;
            let preds: Vec<Cell> = self.grid.neighbours(u).map(|(v, _)| v).collect();
            if self.g[i] > self.rhs[i] {
                self.g[i] = self.rhs[i];
            } else {
                self.g[i] = INF;
                self.update_vertex(u);
            }
            for v in preds {
                self.update_vertex(v);
            }
        }
        self.expansions - before
    }

    /// The grid cost from the robot's cell to the goal's, world units (infinite: unreachable).
    pub fn cost(&self) -> f64 {
        world_cost(self.g[self.index(self.robot)], self.grid.resolution)
    }

    /// The cells from the robot's to the goal's, following the cheapest `cost + g` move (ties
    /// to the first in neighbour order); `None` when the goal is unreachable.
    pub fn path(&self) -> Option<Vec<Cell>> {
        if self.g[self.index(self.robot)] == INF || self.blocked(self.robot) {
            return None;
        }
        let mut out = vec![self.robot];
        let mut u = self.robot;
        while u != self.goal {
            if out.len() > self.g.len() {
                return None;
            }
            let next = self.moves(u).map(|(v, c)| (v, c.saturating_add(self.g[self.index(v)]))).min_by_key(|m| m.1)?;
            if next.1 == INF {
                return None;
            }
            u = next.0;
            out.push(u);
        }
        Some(out)
    }
}

/// Grid A* from scratch from `from` to `to` on `grid` (octile heuristic, no corner cutting,
/// the same integer costs): `(expansions, cost)`, the cost in world units, infinite when
/// unreachable.
pub fn astar_expansions(grid: &Grid, from: [f64; 2], to: [f64; 2]) -> (u64, f64) {
    let (s, t) = (grid.cell_of(from), grid.cell_of(to));
    let idx = |(c, r): Cell| r * grid.cols + c;
    if grid.blocked[idx(s)] || grid.blocked[idx(t)] {
        return (0, f64::INFINITY);
    }
    let mut g = vec![INF; grid.cols * grid.rows];
    let mut closed = vec![false; g.len()];
    let mut open = BinaryHeap::new();
    g[idx(s)] = 0;
    // Keys (f, INF - g): ties go to the larger g.
    open.push(Entry { key: Key(h(s, t), INF), cell: idx(s) });
    let mut expansions = 0;
    while let Some(Entry { cell, .. }) = open.pop() {
        if closed[cell] {
            continue;
        }
        closed[cell] = true;
        expansions += 1;
        let u = (cell % grid.cols, cell / grid.cols);
        if u == t {
            return (expansions, world_cost(g[cell], grid.resolution));
        }
        for (v, cost) in moves(grid, u) {
            let j = idx(v);
            let ng = g[cell] + cost;
            if ng < g[j] {
                g[j] = ng;
                open.push(Entry { key: Key(ng + h(v, t), INF - ng), cell: j });
            }
        }
    }
    (expansions, f64::INFINITY)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(cols: usize, rows: usize, blocked: &[(usize, usize)]) -> Grid {
        let mut b = vec![false; cols * rows];
        for &(c, r) in blocked {
            b[r * cols + c] = true;
        }
        Grid { origin: [0.0, 0.0], resolution: 1.0, cols, rows, blocked: b }
    }

    #[test]
    fn matches_astar_after_changes_and_moves() {
        let g = grid(12, 8, &[(5, 0), (5, 1), (5, 2), (5, 3), (5, 4)]);
        let (start, goal) = ([0.5, 0.5], [11.5, 0.5]);
        let mut lpa = Lpa::new(g.clone(), start, goal);
        let first = lpa.compute();
        let (scratch, cost) = astar_expansions(&lpa.grid, start, goal);
        assert!((lpa.cost() - cost).abs() < 1e-6 * cost, "{} vs {cost}", lpa.cost());
        assert!(first > 0 && scratch > 0);
        // Close the wall's gap partly, move the robot, and compare again; repeat.
        let mut blocked = g.blocked.clone();
        let mut robot = start;
        for (step, cells) in [vec![(5, 5)], vec![(5, 6), (6, 3)], vec![(5, 5)]].into_iter().enumerate() {
            for (c, r) in cells {
                let k = r * 12 + c;
                blocked[k] = !blocked[k];
            }
            robot = [robot[0] + 1.0, robot[1] + (step as f64)];
            lpa.move_robot(robot);
            lpa.update_cells(&blocked);
            lpa.compute();
            let (_, cost) = astar_expansions(&lpa.grid, robot, goal);
            assert!((lpa.cost() - cost).abs() < 1e-6 * cost, "step {step}: {} vs {cost}", lpa.cost());
            let path = lpa.path().expect("reachable");
            assert_eq!(path.first(), Some(&lpa.grid.cell_of(robot)));
            assert_eq!(path.last(), Some(&(11, 0)));
        }
        // Close the wall completely: unreachable.
        blocked[5 * 12 + 5] = true;
        blocked[6 * 12 + 5] = true;
        blocked[7 * 12 + 5] = true;
        lpa.update_cells(&blocked);
        lpa.compute();
        assert!(lpa.cost().is_infinite() && lpa.path().is_none());
    }

    #[test]
    fn nothing_changed_costs_nothing() {
        let g = grid(20, 20, &[(10, 5), (10, 6), (10, 7)]);
        let mut lpa = Lpa::new(g.clone(), [0.5, 0.5], [19.5, 19.5]);
        lpa.compute();
        let blocked = g.blocked.clone();
        assert_eq!(lpa.update_cells(&blocked), 0);
        assert_eq!(lpa.compute(), 0);
    }
}

#[cfg(test)]
mod random_tests {
    use super::*;

    #[test]
    fn random_changes_and_moves_match_astar() {
        for res in [1.0, 0.25, 0.1] {
            random_run(res);
        }
    }

    fn random_run(res: f64) {
        let mut seed = 12345u64;
        let mut rnd = move |n: usize| {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 33) as usize) % n
        };
        let (cols, rows) = (40, 24);
        let mut blocked = vec![false; cols * rows];
        let grid = Grid { origin: [0.0, 0.0], resolution: res, cols, rows, blocked: blocked.clone() };
        let goal = [39.5 * res, 23.5 * res];
        let mut robot = [0.5 * res, 0.5 * res];
        let mut lpa = Lpa::new(grid, robot, goal);
        for round in 0..2000 {
            for _ in 0..rnd(if round % 3 == 0 { 60 } else { 6 }) {
                let k = rnd(cols * rows);
                if k != cols * rows - 1 {
                    blocked[k] = !blocked[k];
                }
            }
            if rnd(2) == 0 {
                robot = [(rnd(cols) as f64 + 0.5) * res, (rnd(rows) as f64 + 0.5) * res];
            }
            lpa.move_robot(robot);
            lpa.update_cells(&blocked);
            lpa.compute();
            let (_, cost) = astar_expansions(&lpa.grid, robot, goal);
            let r = lpa.grid.cell_of(robot);
            let own = if blocked[r.1 * cols + r.0] { f64::INFINITY } else { lpa.cost() };
            assert!(
                (own - cost).abs() < 1e-6 * (1.0 + cost) || (own.is_infinite() && cost.is_infinite()),
                "res {res} round {round}: lpa {own} astar {cost}"
            );
            if cost.is_finite() {
                assert!(lpa.path().is_some(), "round {round}: no path though reachable");
            }
        }
    }
}
