//! Running one configuration over many seeds, and a parameter grid over configurations.
//!
//! Runs are independent and are collected by index, so results do not depend on how many
//! threads run them (only the measured times do).

use crate::map::Map;
use crate::planner::ParamError;
use crate::run::{execute_in, RunSpec};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Where `bench --record DIR` writes every run's MCAP recording: one file per (configuration,
/// seed), [`RecordRuns::file`], each written as `NAME.partial` and renamed once complete. The
/// recordings are the ones `plan` writes for the same spec (same bytes, for the same command
/// line), so each can be verified, rendered, inspected or compared.
#[derive(Debug, Clone)]
pub struct RecordRuns {
    /// The directory (created if missing).
    pub dir: PathBuf,
    /// The map as the command line named it (it goes into each recording's command line).
    pub map_arg: String,
    /// How the MCAP logs are written.
    pub options: crate::sink::McapOptions,
}

impl RecordRuns {
    /// The recording of `config` with `seed`: `<configuration>_seed<N>.mcap`, the
    /// configuration's name with `=` as `-` and spaces as `_` (`rrt_seed3.mcap`,
    /// `sampler-bridge_edge_check-derived_seed3.mcap`).
    pub fn file(&self, config: &Config, seed: u64) -> PathBuf {
        self.dir.join(format!("{}_seed{seed}.mcap", file_slug(&config.name())))
    }
}

/// A configuration's name as part of a file name.
fn file_slug(name: &str) -> String {
    name.chars()
        .map(|c| match c {
            '=' => '-',
            ' ' => '_',
            c if c.is_ascii_alphanumeric() || c == '.' || c == '-' || c == '_' => c,
            _ => '_',
        })
        .collect()
}

/// A grid could not run: a configuration is invalid, or a recording could not be written.
#[derive(Debug, thiserror::Error)]
pub enum GridError {
    /// A configuration's parameters are invalid (exit 2).
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A recording could not be written (`bench --record`).
    #[error("{path}: {message}")]
    Record {
        /// The file.
        path: String,
        /// What failed.
        message: String,
    },
}

/// Runs `spec` in `scenario` recording into `path` (through `path.partial`).
fn record_run(
    scenario: &crate::scenario::Scenario<'_>,
    spec: &RunSpec,
    record: &RecordRuns,
    path: &Path,
) -> Result<crate::run::RunOutput, GridError> {
    use crate::sink::RecordingSink;
    let shown = path.display().to_string();
    let failed = |message: String| GridError::Record { path: shown.clone(), message };
    let mut partial = path.as_os_str().to_owned();
    partial.push(".partial");
    let partial = PathBuf::from(partial);
    let header = spec.header(scenario, spec.command_line(&record.map_arg));
    let mut sink = crate::sink::McapSink::create_with(&partial, &header, scenario.map, record.options)
        .map_err(|e| failed(e.to_string()))?;
    let out = execute_in(scenario, spec, &mut sink)?;
    sink.finish().map_err(|e| failed(e.to_string()))?;
    std::fs::rename(&partial, path).map_err(|e| failed(format!("cannot rename {}: {e}", partial.display())))?;
    Ok(out)
}

/// One configuration of a grid: a base spec with some parameters set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Config {
    /// `key=value` of each grid axis that varies (more than one value), in grid order; empty
    /// when nothing varies.
    pub label: Vec<(String, String)>,
    /// The spec (its seed is replaced per run).
    #[serde(skip)]
    pub spec: RunSpec,
    /// Whether the name shows the planner (when a bench compares planners).
    #[serde(skip)]
    pub with_planner: bool,
}

impl Config {
    /// `goal_bias=0.05 step=0.5`; the planner's name when nothing varies; prefixed by the
    /// planner (`rrt-star goal_bias=0.05`) when `with_planner`. A `planner` axis shows as the
    /// planner's name alone (`rrt-star goal_bias=0.05`).
    pub fn name(&self) -> String {
        let params = self
            .label
            .iter()
            .map(|(k, v)| if k == "planner" { v.clone() } else { format!("{k}={v}") })
            .collect::<Vec<_>>()
            .join(" ");
        match (self.with_planner, params.is_empty()) {
            (_, true) => self.spec.kind().name().to_string(),
            (true, false) => format!("{} {params}", self.spec.kind().name()),
            (false, false) => params,
        }
    }

    /// The value this configuration gives grid axis `key` (as written on the command line).
    pub fn value(&self, key: &str) -> Option<&str> {
        self.label.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }
}

/// One axis of a parameter grid: a parameter's name (a `plan` flag's kebab-case as
/// snake_case: `goal_bias`, `edge_check`, `sampler`) and the values it takes, as written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GridAxis {
    /// The parameter.
    pub key: String,
    /// Its values, in order.
    pub values: Vec<String>,
}

/// A grid cell that is not run, and why: its parameters are invalid together (a resolution
/// beside the certified check), or they have no effect (the same run as an earlier cell).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SkippedCell {
    /// Every axis's value in this cell, `key=value`.
    pub cell: String,
    /// Why it is skipped.
    pub reason: String,
}

/// A parameter grid, expanded: the configurations to run and the cells left out.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// The configurations, in grid order (first axis varying slowest).
    pub configs: Vec<Config>,
    /// The cells not run.
    pub skipped: Vec<SkippedCell>,
}

/// The cells of the cartesian product of `axes`, first axis varying slowest: each the
/// `(key, value)` pairs it sets (one empty cell for no axes).
pub fn cells(axes: &[GridAxis]) -> Vec<Vec<(String, String)>> {
    let mut cells: Vec<Vec<(String, String)>> = vec![Vec::new()];
    for axis in axes {
        cells = cells
            .iter()
            .flat_map(|cell| {
                axis.values.iter().map(move |v| {
                    let mut next = cell.clone();
                    next.push((axis.key.clone(), v.clone()));
                    next
                })
            })
            .collect();
    }
    cells
}

impl GridAxis {
    /// `KEY=V1,V2,...`, the key a run-spec parameter (its flag's kebab-case is accepted too).
    pub fn parse(s: &str) -> Result<GridAxis, String> {
        let (key, values) = s.split_once('=').ok_or_else(|| format!("expected KEY=V1,V2,..., got {s:?}"))?;
        let key = key.trim().replace('-', "_");
        let known = crate::spec::known_keys();
        if !known.contains(&key.as_str()) {
            return Err(format!("unknown parameter {key:?}; use one of {}", known.join(", ")));
        }
        let values: Vec<String> = values.split(',').map(|v| v.trim().to_string()).collect();
        if values.iter().any(|v| v.is_empty()) {
            return Err(format!("{key}: an empty value in {s:?}"));
        }
        Ok(GridAxis { key, values })
    }
}

/// The cartesian product of `axes` (first axis varying slowest). `build` turns one cell's
/// `(key, value)` pairs into its run, or says why the cell cannot run; a cell whose run
/// records the same planner, random source and parameters as an earlier cell's is skipped as
/// having no effect. Labels name the axes with more than one value.
pub fn expand_grid(axes: &[GridAxis], mut build: impl FnMut(&[(String, String)]) -> Result<RunSpec, String>) -> Grid {
    let cells = cells(axes);
    let varies = |key: &str| axes.iter().any(|a| a.key == key && a.values.len() > 1);
    let mut grid = Grid { configs: Vec::new(), skipped: Vec::new() };
    let mut seen: Vec<(RunSpec, String)> = Vec::new();
    for cell in cells {
        let text = cell.iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(" ");
        let spec = match build(&cell) {
            Ok(spec) => spec,
            Err(reason) => {
                grid.skipped.push(SkippedCell { cell: text, reason });
                continue;
            }
        };
        let same = |(other, _): &&(RunSpec, String)| other.to_json() == spec.to_json();
        if let Some((_, earlier)) = seen.iter().find(same) {
            let reason = format!("no effect: the same run as {earlier}");
            grid.skipped.push(SkippedCell { cell: text, reason });
            continue;
        }
        seen.push((spec.clone(), text));
        let label = cell.into_iter().filter(|(k, _)| varies(k)).collect();
        grid.configs.push(Config { label, spec, with_planner: false });
    }
    grid
}

/// One run's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunRow {
    /// Index of the configuration.
    pub config: usize,
    /// The seed.
    pub seed: u64,
    /// Whether the problem was solved: a path was found and the certified checker finds
    /// none of the run's paths colliding.
    pub solved: bool,
    /// A path was found, but the certified checker finds it colliding (the run's own check
    /// was not certified): counted as a failure.
    pub path_collides: bool,
    /// The final path's smallest clearance (solved runs and colliding ones: 0).
    pub min_clearance: Option<f64>,
    /// Iterations used (the budget when unsolved).
    pub iterations: u64,
    /// Nodes in the tree.
    pub nodes: u64,
    /// Raw path length.
    pub path_length: Option<f64>,
    /// Shortcut path length.
    pub shortcut_length: Option<f64>,
    /// Planning wall-clock time, seconds (machine-dependent).
    pub seconds: f64,
    /// Iteration of the first path.
    pub first_iteration: Option<u64>,
    /// Seconds to the first path (machine-dependent).
    pub first_seconds: Option<f64>,
    /// The planner's final solution cost (RRT*: best cost at the budget).
    pub best_cost: Option<f64>,
    /// Every improvement of the solution: (iteration, cost).
    #[serde(skip)]
    pub improvements: Vec<(u64, f64)>,
    /// The run's recording (`bench --record`).
    #[serde(skip)]
    pub recording: Option<PathBuf>,
}

impl RunRow {
    /// The best cost reached by iteration `it` (`None` before the first solution).
    pub fn cost_at(&self, it: u64) -> Option<f64> {
        self.improvements.iter().take_while(|(i, _)| *i <= it).last().map(|x| x.1)
    }

    /// The first iteration at which the best cost is at most `target`.
    pub fn reaches(&self, target: f64) -> Option<u64> {
        self.improvements.iter().find(|(_, c)| *c <= target).map(|x| x.0)
    }
}

/// Summary of one configuration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Configuration name (`goal_bias=0.05`).
    pub config: String,
    /// Runs.
    pub runs: usize,
    /// Solved runs / runs (a run whose path collides is not solved).
    pub success_rate: f64,
    /// Runs whose path the certified checker finds colliding / runs.
    pub collides_rate: f64,
    /// Median iterations over all runs (unsolved runs count at the budget).
    pub iterations_median: f64,
    /// Fewest iterations.
    pub iterations_min: u64,
    /// Most iterations.
    pub iterations_max: u64,
    /// Median nodes.
    pub nodes_median: f64,
    /// Median raw path length over solved runs.
    pub path_length_median: Option<f64>,
    /// Median shortcut length over solved runs.
    pub shortcut_length_median: Option<f64>,
    /// Median planning time, seconds.
    pub seconds_median: f64,
    /// Median iterations to the first path, over solved runs.
    pub first_iteration_median: Option<f64>,
    /// Median seconds to the first path, over solved runs.
    pub first_seconds_median: Option<f64>,
    /// Median final solution cost over solved runs (RRT*: best cost at the budget).
    pub best_cost_median: Option<f64>,
}

/// The median as Python's `statistics.median` (mean of the two middle values when even).
pub fn median(values: &[f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 })
}

/// Summarises the rows of configuration `index`.
pub fn summarise(config: &Config, index: usize, rows: &[RunRow]) -> Summary {
    let rows: Vec<&RunRow> = rows.iter().filter(|r| r.config == index).collect();
    let its: Vec<f64> = rows.iter().map(|r| r.iterations as f64).collect();
    let solved: Vec<&&RunRow> = rows.iter().filter(|r| r.solved).collect();
    let lengths: Vec<f64> = solved.iter().filter_map(|r| r.path_length).collect();
    let shortcut: Vec<f64> = solved.iter().filter_map(|r| r.shortcut_length).collect();
    Summary {
        config: config.name(),
        runs: rows.len(),
        success_rate: if rows.is_empty() { 0.0 } else { solved.len() as f64 / rows.len() as f64 },
        collides_rate: if rows.is_empty() {
            0.0
        } else {
            rows.iter().filter(|r| r.path_collides).count() as f64 / rows.len() as f64
        },
        iterations_median: median(&its).unwrap_or(0.0),
        iterations_min: rows.iter().map(|r| r.iterations).min().unwrap_or(0),
        iterations_max: rows.iter().map(|r| r.iterations).max().unwrap_or(0),
        nodes_median: median(&rows.iter().map(|r| r.nodes as f64).collect::<Vec<_>>()).unwrap_or(0.0),
        path_length_median: median(&lengths),
        shortcut_length_median: median(&shortcut),
        seconds_median: median(&rows.iter().map(|r| r.seconds).collect::<Vec<_>>()).unwrap_or(0.0),
        first_iteration_median: median(
            &solved.iter().filter_map(|r| r.first_iteration.map(|i| i as f64)).collect::<Vec<_>>(),
        ),
        first_seconds_median: median(&solved.iter().filter_map(|r| r.first_seconds).collect::<Vec<_>>()),
        best_cost_median: median(&solved.iter().filter_map(|r| r.best_cost).collect::<Vec<_>>()),
    }
}

/// Runs every configuration over every seed on `threads` threads; rows come back ordered by
/// (configuration, seed) whatever the thread count. `progress` is called after each run.
/// After an [interrupt](crate::interrupt) no new run starts, and the runs in progress are left
/// out: the rows are the completed runs.
pub fn run_grid(
    map: &Map,
    configs: &[Config],
    seeds: &[u64],
    threads: usize,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<RunRow>, ParamError> {
    run_grid_recording(map, configs, seeds, threads, progress, None).map_err(|e| match e {
        GridError::Param(p) => p,
        GridError::Record { path, message } => ParamError::new("record", format!("{path}: {message}")),
    })
}

/// As [`run_grid`], each run also recorded as `record` says (when given). The times measured
/// then include writing the recordings.
pub fn run_grid_recording(
    map: &Map,
    configs: &[Config],
    seeds: &[u64],
    threads: usize,
    progress: &(dyn Fn() + Sync),
    record: Option<&RecordRuns>,
) -> Result<Vec<RunRow>, GridError> {
    if let Some(r) = record {
        std::fs::create_dir_all(&r.dir).map_err(|e| GridError::Record {
            path: r.dir.display().to_string(),
            message: format!("cannot create the directory: {e}"),
        })?;
    }
    // One scenario per configuration (its edge check and metric may differ), shared by its runs.
    let scenarios =
        configs.iter().map(|c| c.spec.scenario(map)).collect::<Result<Vec<_>, _>>().map_err(|e| match e {
            crate::scenario::ScenarioError::Param(p) => p,
            crate::scenario::ScenarioError::Map(m) => ParamError::new("map", m.to_string()),
        })?;
    let jobs: Vec<(usize, u64)> = (0..configs.len()).flat_map(|c| seeds.iter().map(move |&s| (c, s))).collect();
    let next = AtomicUsize::new(0);
    let mut slots: Vec<Option<Result<RunRow, GridError>>> = (0..jobs.len()).map(|_| None).collect();
    std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads.max(1))
            .map(|_| {
                scope.spawn(|| {
                    let mut done = Vec::new();
                    loop {
                        if crate::interrupt::requested() {
                            break; // interrupted: no new runs; the completed ones are kept
                        }
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        let Some(&(c, seed)) = jobs.get(k) else { break };
                        let mut spec = configs[c].spec.clone();
                        spec.seed = seed;
                        let file = record.map(|r| r.file(&configs[c], seed));
                        let out = match (record, &file) {
                            (Some(r), Some(f)) => record_run(&scenarios[c], &spec, r, f),
                            _ => execute_in(&scenarios[c], &spec, &mut ()).map_err(GridError::from),
                        };
                        let row = out.map(|out| RunRow {
                            config: c,
                            seed,
                            solved: out.solved(),
                            path_collides: out.path_collides(),
                            min_clearance: out.min_clearance,
                            iterations: out.result.iterations,
                            nodes: out.result.nodes,
                            path_length: out.path_length(),
                            shortcut_length: out.shortcut_length(),
                            seconds: out.planning_seconds,
                            first_iteration: out.result.first_solution_iteration,
                            first_seconds: out.result.first_solution_seconds,
                            best_cost: out.result.best_cost,
                            improvements: out.result.improvements.clone(),
                            recording: file.clone(),
                        });
                        if crate::interrupt::requested() {
                            break; // this run was cut short: left out of the results
                        }
                        done.push((k, row));
                        progress();
                    }
                    done
                })
            })
            .collect();
        for w in workers {
            if let Ok(done) = w.join() {
                for (k, row) in done {
                    slots[k] = Some(row);
                }
            }
        }
    });
    // After an interrupt the runs not completed are missing, and only those.
    let interrupted = crate::interrupt::requested();
    slots
        .into_iter()
        .filter_map(|s| match s {
            Some(row) => Some(row),
            None if interrupted => None,
            None => Some(Err(GridError::Param(ParamError::new("bench", "a worker thread panicked")))),
        })
        .collect()
}

/// One column of `bench --runs-out`: its name and how a run's row fills it. The header and
/// every row come from [`RUN_COLUMNS`], so they cannot disagree.
pub type RunColumn = (&'static str, fn(&RunRow) -> String);

fn opt<T: ToString>(v: Option<T>) -> String {
    v.map_or_else(String::new, |v| v.to_string())
}

/// The per-run columns after `config`, `seed` and the grid's axes.
pub const RUN_COLUMNS: &[RunColumn] = &[
    ("solved", |r| r.solved.to_string()),
    ("path_collides", |r| r.path_collides.to_string()),
    ("iterations", |r| r.iterations.to_string()),
    ("nodes", |r| r.nodes.to_string()),
    ("path_length", |r| opt(r.path_length)),
    ("shortcut_length", |r| opt(r.shortcut_length)),
    ("seconds", |r| r.seconds.to_string()),
    ("first_iteration", |r| opt(r.first_iteration)),
    ("first_seconds", |r| opt(r.first_seconds)),
    ("best_cost", |r| opt(r.best_cost)),
    ("min_clearance", |r| opt(r.min_clearance)),
];

/// A CSV field: quoted when it holds a comma, a quote or a line break.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The `bench --runs-out` CSV: `config,planner,seed`, then one column per parameter of the
/// run spec that any configuration has (in the spec's key order: the grid's axes among them,
/// each under its key; empty where a configuration's planner or sampler has no such
/// parameter), then [`RUN_COLUMNS`]; one line per run. Header and rows come from the same
/// serialised specs, so they cannot disagree.
pub fn runs_csv(configs: &[Config], rows: &[RunRow]) -> String {
    let specs: Vec<serde_json::Value> = configs.iter().map(|c| c.spec.to_json()).collect();
    let keys: Vec<&str> = crate::spec::KEYS
        .iter()
        .copied()
        .filter(|k| *k != "planner" && *k != "seed" && specs.iter().any(|s| s.get(*k).is_some()))
        .collect();
    let mut header = vec!["config", "planner", "seed"];
    header.extend(&keys);
    header.extend(RUN_COLUMNS.iter().map(|(name, _)| *name));
    let mut out = header.join(",");
    out.push('\n');
    for r in rows {
        let c = &configs[r.config];
        // The run's own seed (and so the shortcut seed derived from it), not the configuration's.
        let spec = RunSpec { seed: r.seed, ..c.spec.clone() }.to_json();
        let mut line = vec![csv_field(&c.name()), c.spec.kind().name().to_string(), r.seed.to_string()];
        line.extend(keys.iter().map(|k| csv_field(&spec_cell(spec.get(*k)))));
        line.extend(RUN_COLUMNS.iter().map(|(_, cell)| cell(r)));
        out.push_str(&line.join(","));
        out.push('\n');
    }
    out
}

/// A spec value as a CSV cell: a name as it is, a number or bool as JSON writes it, a list
/// joined by `;`, an object as JSON, nothing for `null` or a parameter the run does not have.
fn spec_cell(v: Option<&serde_json::Value>) -> String {
    use serde_json::Value as V;
    match v {
        None | Some(V::Null) => String::new(),
        Some(V::String(s)) => s.clone(),
        Some(V::Array(items)) => items.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(";"),
        Some(other) => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_is_pythons() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), Some(2.5));
        assert_eq!(median(&[]), None);
    }

    /// A cell builder through [`RunSpec::set`] on the tutorial's run.
    fn numeric_cells(map: &Map) -> impl FnMut(&[(String, String)]) -> Result<RunSpec, String> + '_ {
        |cell| {
            let mut spec = RunSpec::defaults(map);
            for (k, v) in cell {
                spec.set(k, v).map_err(|e| e.to_string())?;
            }
            spec.validate().map_err(|e| e.to_string())?;
            Ok(spec)
        }
    }

    fn axis(key: &str, values: &[&str]) -> GridAxis {
        GridAxis { key: key.into(), values: values.iter().map(|v| v.to_string()).collect() }
    }

    #[test]
    fn grid_and_threads_do_not_change_results() {
        let map = Map::parse(include_str!("../../../maps/tutorial.toml"), "tutorial.toml").unwrap();
        let grid = expand_grid(&[axis("goal_bias", &["0", "0.2"]), axis("step", &["0.5", "1"])], numeric_cells(&map));
        let configs = grid.configs;
        assert_eq!(configs.len(), 4);
        assert!(grid.skipped.is_empty());
        assert_eq!(configs[1].name(), "goal_bias=0 step=1");
        let seeds: Vec<u64> = (0..6).collect();
        let strip = |rows: Vec<RunRow>| {
            rows.into_iter().map(|r| RunRow { seconds: 0.0, first_seconds: None, ..r }).collect::<Vec<_>>()
        };
        let one = strip(run_grid(&map, &configs, &seeds, 1, &|| {}).unwrap());
        let two = strip(run_grid(&map, &configs, &seeds, 3, &|| {}).unwrap());
        assert_eq!(one, two);
        assert_eq!(one.len(), 24);
    }

    #[test]
    fn invalid_and_ineffective_cells_are_skipped_and_listed() {
        let map = Map::parse(include_str!("../../../maps/tutorial.toml"), "tutorial.toml").unwrap();
        // goal_bias 2 is invalid; gamma does nothing for plain RRT; step does not vary.
        let axes = [axis("goal_bias", &["0.05", "2"]), axis("gamma", &["4", "6"]), axis("step", &["0.5"])];
        let grid = expand_grid(&axes, numeric_cells(&map));
        assert_eq!(grid.configs.len(), 1);
        // Only the axes that vary are named.
        assert_eq!(grid.configs[0].name(), "goal_bias=0.05 gamma=4");
        let skipped: Vec<(&str, &str)> = grid.skipped.iter().map(|s| (s.cell.as_str(), s.reason.as_str())).collect();
        assert_eq!(skipped.len(), 3);
        assert_eq!(skipped[0].0, "goal_bias=0.05 gamma=6 step=0.5");
        assert!(skipped[0].1.contains("no effect: the same run as goal_bias=0.05 gamma=4 step=0.5"), "{skipped:?}");
        assert!(skipped[1].1.contains("goal_bias"), "{skipped:?}");
    }

    #[test]
    fn the_runs_csv_header_and_rows_have_the_same_columns() {
        let map = Map::parse(include_str!("../../../maps/tutorial.toml"), "tutorial.toml").unwrap();
        let axes = [axis("goal_bias", &["0", "0.2"]), axis("step", &["0.5"])];
        let grid = expand_grid(&axes, numeric_cells(&map));
        let rows = run_grid(&map, &grid.configs, &[0, 1], 2, &|| {}).unwrap();
        let csv = runs_csv(&grid.configs, &rows);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 5);
        let width = lines[0].split(',').count();
        // Every parameter of the spec but the planner and seed, which have their own columns.
        let parameters = grid.configs[0].spec.to_json().as_object().unwrap().len() - 2;
        assert_eq!(width, 3 + parameters + RUN_COLUMNS.len());
        assert!(lines.iter().all(|l| l.split(',').count() == width), "{csv}");
        let header: Vec<&str> = lines[0].split(',').collect();
        let row: Vec<&str> = lines[1].split(',').collect();
        let cell = |key: &str| row[header.iter().position(|h| *h == key).unwrap()];
        assert_eq!(row[..3], ["goal_bias=0", "rrt", "0"], "{csv}");
        assert_eq!(
            (cell("goal_bias"), cell("step"), cell("sampler"), cell("max_iter")),
            ("0.0", "0.5", "uniform", "5000")
        );
        assert_eq!(cell("time_limit"), "", "an unset option is an empty cell");
        let row2: Vec<&str> = lines[2].split(',').collect();
        let at = header.iter().position(|h| *h == "shortcut_seed").unwrap();
        assert_eq!(row2[2], "1");
        assert_eq!(row2[at], crate::postprocess::shortcut_seed_for(1).to_string(), "the run's own shortcut seed");
    }
}
