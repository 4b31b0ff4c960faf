//! Occupancy grids in map files (`[grid]`): the form ROS map_server and MovingAI maps are
//! imported to (see [`super::import`]).
//!
//! ```toml
//! [grid]
//! origin = [0.0, 0.0]      # lower-left corner of the bottom-left cell
//! resolution = 1.0         # cell size, world units
//! rows = [                 # top row first, as an image reads; '.' free, '@' blocked
//!   "..@@",
//!   "....",
//! ]
//! ```
//!
//! The blocked cells become rectangle obstacles (runs of cells merged into rectangles, so a
//! wall is one obstacle, not one per cell), appended after the map's `[[obstacles]]` and
//! checked exactly like them through the broad phase. Grid A* on an aligned grid uses the
//! cells themselves.

use super::{Bounds, MapError, Obstacle, Validator};
use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;

/// The most cells a grid may have (as many as grid A* accepts).
pub const MAX_GRID_CELLS: usize = 20_000_000;

/// The character of a free cell in `rows`.
pub const FREE: char = '.';
/// The character of a blocked cell in `rows`.
pub const BLOCKED: char = '@';

/// A grid of free and blocked square cells.
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyGrid {
    /// Lower-left corner of cell (0, 0), the bottom-left cell.
    pub origin: [f64; 2],
    /// Cell size, world units.
    pub resolution: f64,
    /// Columns (cells along x).
    pub cols: usize,
    /// Rows (cells along y).
    pub rows: usize,
    /// Blocked cells, row-major from the bottom row (index `row * cols + col`).
    pub blocked: Vec<bool>,
}

impl OccupancyGrid {
    /// A grid of `cols` x `rows` cells, all free.
    pub fn free(origin: [f64; 2], resolution: f64, cols: usize, rows: usize) -> Self {
        OccupancyGrid { origin, resolution, cols, rows, blocked: vec![false; cols * rows] }
    }

    /// Whether cell (`col`, `row`) is blocked (row 0 at the bottom).
    pub fn is_blocked(&self, col: usize, row: usize) -> bool {
        self.blocked[row * self.cols + col]
    }

    /// The rectangle the grid covers.
    pub fn bounds(&self) -> Bounds {
        Bounds {
            min: self.origin,
            max: [
                self.origin[0] + self.cols as f64 * self.resolution,
                self.origin[1] + self.rows as f64 * self.resolution,
            ],
        }
    }

    /// The centre of cell (`col`, `row`).
    pub fn centre(&self, col: usize, row: usize) -> [f64; 2] {
        [self.origin[0] + (col as f64 + 0.5) * self.resolution, self.origin[1] + (row as f64 + 0.5) * self.resolution]
    }

    /// Number of blocked cells.
    pub fn blocked_count(&self) -> usize {
        self.blocked.iter().filter(|b| **b).count()
    }

    /// The blocked cells as rectangles covering exactly them: each row's runs of blocked
    /// cells, a run merged with the identical run in the row below. Deterministic (bottom row
    /// first, left to right); rectangles touch along cell borders but never overlap.
    pub fn blocked_rects(&self) -> Vec<Obstacle> {
        // (first column, end column) of each run in the row below -> its rectangle's index.
        let mut below: BTreeMap<(usize, usize), usize> = BTreeMap::new();
        let mut cells: Vec<[usize; 4]> = Vec::new(); // col0, row0, col1, row1 (exclusive)
        for row in 0..self.rows {
            let mut here = BTreeMap::new();
            let mut col = 0;
            while col < self.cols {
                if !self.is_blocked(col, row) {
                    col += 1;
                    continue;
                }
                let first = col;
                while col < self.cols && self.is_blocked(col, row) {
                    col += 1;
                }
                let index = match below.get(&(first, col)) {
                    Some(&i) => {
                        cells[i][3] = row + 1;
                        i
                    }
                    None => {
                        cells.push([first, row, col, row + 1]);
                        cells.len() - 1
                    }
                };
                here.insert((first, col), index);
            }
            below = here;
        }
        let at = |c: usize, r: usize| {
            [self.origin[0] + c as f64 * self.resolution, self.origin[1] + r as f64 * self.resolution]
        };
        cells.into_iter().map(|[c0, r0, c1, r1]| Obstacle::Rect { min: at(c0, r0), max: at(c1, r1) }).collect()
    }

    /// The `rows` strings of the `[grid]` section: top row first.
    pub fn row_strings(&self) -> Vec<String> {
        (0..self.rows)
            .rev()
            .map(|r| (0..self.cols).map(|c| if self.is_blocked(c, r) { BLOCKED } else { FREE }).collect())
            .collect()
    }

    /// The `[grid]` section as TOML text.
    pub fn to_toml(&self) -> String {
        let mut s = format!(
            "[grid]\n# '{FREE}' free, '{BLOCKED}' blocked; the first row is the top (largest y)\norigin = [{:?}, {:?}]\nresolution = {:?}\nrows = [\n",
            self.origin[0], self.origin[1], self.resolution
        );
        for row in self.row_strings() {
            s.push_str("  \"");
            s.push_str(&row);
            s.push_str("\",\n");
        }
        s.push_str("]\n");
        s
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawGrid {
    origin: Spanned<[f64; 2]>,
    resolution: Spanned<f64>,
    rows: Spanned<Vec<Spanned<String>>>,
}

impl RawGrid {
    pub(super) fn validate(&self, v: &Validator<'_>) -> Result<OccupancyGrid, MapError> {
        let origin = v.point(&self.origin, "grid.origin")?;
        let resolution = v.positive(&self.resolution, "grid.resolution")?;
        let lines = self.rows.get_ref();
        let Some(first) = lines.first() else {
            return v.err(self.rows.span(), "grid.rows", "needs at least one row");
        };
        let cols = first.get_ref().chars().count();
        if cols == 0 {
            return v.err(first.span(), "grid.rows[0]", "a row needs at least one cell");
        }
        if cols.saturating_mul(lines.len()) > MAX_GRID_CELLS {
            return v.err(
                self.rows.span(),
                "grid.rows",
                format!("{} x {} cells; at most {MAX_GRID_CELLS}", cols, lines.len()),
            );
        }
        let extent = [origin[0] + cols as f64 * resolution, origin[1] + lines.len() as f64 * resolution];
        if !extent.iter().all(|c| c.is_finite() && c.abs() <= super::MAX_COORDINATE) {
            return v.err(self.resolution.span(), "grid.resolution", "the grid reaches beyond the largest coordinate");
        }
        let rows = lines.len();
        let mut grid = OccupancyGrid::free(origin, resolution, cols, rows);
        for (i, line) in lines.iter().enumerate() {
            let text = line.get_ref();
            if text.chars().count() != cols {
                return v.err(
                    line.span(),
                    format!("grid.rows[{i}]"),
                    format!("has {} cells, the first row {cols}", text.chars().count()),
                );
            }
            let row = rows - 1 - i; // the first line is the top row
            for (col, ch) in text.chars().enumerate() {
                match ch {
                    FREE => {}
                    BLOCKED => grid.blocked[row * cols + col] = true,
                    other => {
                        return v.err(
                            line.span(),
                            format!("grid.rows[{i}]"),
                            format!("cell {col} is {other:?}; a cell is '{FREE}' (free) or '{BLOCKED}' (blocked)"),
                        )
                    }
                }
            }
        }
        Ok(grid)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(rows: &[&str]) -> OccupancyGrid {
        let n = rows.len();
        let cols = rows[0].len();
        let mut g = OccupancyGrid::free([1.0, 2.0], 0.5, cols, n);
        for (i, line) in rows.iter().enumerate() {
            for (c, ch) in line.chars().enumerate() {
                g.blocked[(n - 1 - i) * cols + c] = ch == '@';
            }
        }
        g
    }

    #[test]
    fn rects_cover_exactly_the_blocked_cells() {
        let g = grid(&["@@..@", "@@.@@", "...@@", "@@@@@"]);
        let rects = g.blocked_rects();
        // bottom row one run; then [3,5) twice merges; [0,2) twice merges; [4,5) alone.
        assert_eq!(rects.len(), 4, "{rects:?}");
        for r in 0..g.rows {
            for c in 0..g.cols {
                let p = g.centre(c, r);
                let covered = rects.iter().filter(|o| o.contains_point(p)).count();
                assert_eq!(covered, usize::from(g.is_blocked(c, r)), "cell ({c}, {r})");
            }
        }
        assert_eq!(g.row_strings(), vec!["@@..@", "@@.@@", "...@@", "@@@@@"]);
    }

    #[test]
    fn toml_round_trip() {
        let g = grid(&["@.", ".@", ".."]);
        let text = format!(
            "bounds = {{ min = [1.0, 2.0], max = [2.0, 3.5] }}\nstart = [1.25, 2.25]\ngoal = [1.75, 2.25]\n{}",
            g.to_toml()
        );
        let map = super::super::Map::parse(&text, "g.toml").unwrap();
        assert_eq!(map.grid.as_ref(), Some(&g));
        assert_eq!(map.obstacles.len(), 2);
        assert_eq!(g.bounds(), Bounds { min: [1.0, 2.0], max: [2.0, 3.5] });
    }

    #[test]
    fn bad_rows_are_named() {
        let base = "bounds = { min = [0.0, 0.0], max = [3.0, 2.0] }\nstart = [0.5, 0.5]\ngoal = [2.5, 0.5]\n";
        let err = |grid: &str| super::super::Map::parse(&format!("{base}{grid}"), "g.toml").unwrap_err().to_string();
        let e = err("[grid]\norigin = [0.0, 0.0]\nresolution = 1.0\nrows = [\"...\", \"..\"]\n");
        assert!(e.contains("g.toml:7:") && e.contains("grid.rows[1]") && e.contains("has 2 cells"), "{e}");
        let e = err("[grid]\norigin = [0.0, 0.0]\nresolution = 1.0\nrows = [\"..x\", \"...\"]\n");
        assert!(e.contains("grid.rows[0]") && e.contains("cell 2 is 'x'"), "{e}");
        let e = err("[grid]\norigin = [0.0, 0.0]\nresolution = -1.0\nrows = [\"...\"]\n");
        assert!(e.contains("grid.resolution"), "{e}");
        let e = err("[grid]\norigin = [0.0, 0.0]\nresolution = 1.0\nrows = [\"...\", \"@..\"]\n");
        assert!(e.contains("field `start`") && e.contains("inside obstacle 0"), "{e}");
    }
}
