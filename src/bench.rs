//! Running one configuration over many seeds, and a parameter grid over configurations.
//!
//! Runs are independent and are collected by index, so results do not depend on how many
//! threads run them (only the measured times do).

use crate::map::Map;
use crate::planner::ParamError;
use crate::run::{execute_in, RunSpec};
use serde::Serialize;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A parameter that `--set` can vary.
pub const GRID_KEYS: [&str; 7] =
    ["step", "goal_bias", "goal_tol", "max_iter", "shortcut", "rotation_weight", "edge_resolution"];

/// One configuration of a grid: a base spec with some parameters set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Config {
    /// `key=value` pairs that differ from the base, in grid order (empty: the base itself).
    pub label: Vec<(String, f64)>,
    /// The spec (its seed is replaced per run).
    #[serde(skip)]
    pub spec: RunSpec,
    /// Whether the name shows the planner (when a bench compares planners).
    #[serde(skip)]
    pub with_planner: bool,
}

impl Config {
    /// `goal_bias=0.05 step=0.5`, or `default`; prefixed by the planner (`rrt-star
    /// goal_bias=0.05`) when `with_planner`.
    pub fn name(&self) -> String {
        let params = self.label.iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(" ");
        match (self.with_planner, params.is_empty()) {
            (true, true) => self.spec.planner.name().to_string(),
            (true, false) => format!("{} {params}", self.spec.planner.name()),
            (false, true) => "default".into(),
            (false, false) => params,
        }
    }
}

/// Sets one grid parameter on a spec.
pub fn set_param(spec: &mut RunSpec, key: &str, value: f64) -> Result<(), ParamError> {
    let whole = |v: f64| -> Result<u64, ParamError> {
        if v >= 0.0 && v.fract() == 0.0 && v <= u32::MAX as f64 {
            Ok(v as u64)
        } else {
            Err(ParamError::new(key, format!("must be a whole number, got {v}")))
        }
    };
    match key {
        "step" => spec.params.step = value,
        "goal_bias" => spec.params.goal_bias = value,
        "goal_tol" => spec.goal_tol = value,
        "max_iter" => spec.params.max_iter = whole(value)?,
        "shortcut" => spec.shortcut = whole(value)? as u32,
        "rotation_weight" => spec.rotation_weight = Some(value),
        "edge_resolution" => {
            spec.edge_resolution = Some(value);
            spec.edge_check = crate::scenario::EdgeCheck::Discrete;
        }
        other => {
            return Err(ParamError::new(other, format!("not a grid parameter; use one of {}", GRID_KEYS.join(", "))))
        }
    }
    spec.validate()
}

/// The cartesian product of `grid` (key, values) over `base`, first key varying slowest.
pub fn expand_grid(base: &RunSpec, grid: &[(String, Vec<f64>)]) -> Result<Vec<Config>, ParamError> {
    let mut configs = vec![Config { label: Vec::new(), spec: base.clone(), with_planner: false }];
    for (key, values) in grid {
        let mut next = Vec::new();
        for c in &configs {
            for &v in values {
                let mut spec = c.spec.clone();
                set_param(&mut spec, key, v)?;
                let mut label = c.label.clone();
                label.push((key.clone(), v));
                next.push(Config { label, spec, with_planner: false });
            }
        }
        configs = next;
    }
    Ok(configs)
}

/// One run's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunRow {
    /// Index of the configuration.
    pub config: usize,
    /// The seed.
    pub seed: u64,
    /// Whether a path was found.
    pub solved: bool,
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
    /// Solved runs / runs.
    pub success_rate: f64,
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
    // One scenario per configuration (its edge check and metric may differ), shared by its runs.
    let scenarios =
        configs.iter().map(|c| c.spec.scenario(map)).collect::<Result<Vec<_>, _>>().map_err(|e| match e {
            crate::scenario::ScenarioError::Param(p) => p,
            crate::scenario::ScenarioError::Map(m) => ParamError::new("map", m.to_string()),
        })?;
    let jobs: Vec<(usize, u64)> = (0..configs.len()).flat_map(|c| seeds.iter().map(move |&s| (c, s))).collect();
    let next = AtomicUsize::new(0);
    let mut slots: Vec<Option<Result<RunRow, ParamError>>> = vec![None; jobs.len()];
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
                        let row = execute_in(&scenarios[c], &spec, &mut ()).map(|out| RunRow {
                            config: c,
                            seed,
                            solved: out.result.path().is_some(),
                            iterations: out.result.iterations,
                            nodes: out.result.nodes,
                            path_length: out.path_length(),
                            shortcut_length: out.shortcut_length(),
                            seconds: out.planning_seconds,
                            first_iteration: out.result.first_solution_iteration,
                            first_seconds: out.result.first_solution_seconds,
                            best_cost: out.result.best_cost,
                            improvements: out.result.improvements.clone(),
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
            None => Some(Err(ParamError::new("bench", "a worker thread panicked"))),
        })
        .collect()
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

    #[test]
    fn grid_and_threads_do_not_change_results() {
        let map = Map::parse(include_str!("../maps/tutorial.toml"), "tutorial.toml").unwrap();
        let base = RunSpec::defaults(&map);
        let configs =
            expand_grid(&base, &[("goal_bias".into(), vec![0.0, 0.2]), ("step".into(), vec![0.5, 1.0])]).unwrap();
        assert_eq!(configs.len(), 4);
        assert_eq!(configs[1].name(), "goal_bias=0 step=1");
        let seeds: Vec<u64> = (0..6).collect();
        let strip = |rows: Vec<RunRow>| {
            rows.into_iter().map(|r| RunRow { seconds: 0.0, first_seconds: None, ..r }).collect::<Vec<_>>()
        };
        let one = strip(run_grid(&map, &configs, &seeds, 1, &|| {}).unwrap());
        let two = strip(run_grid(&map, &configs, &seeds, 3, &|| {}).unwrap());
        assert_eq!(one, two);
        assert_eq!(one.len(), 24);
        assert!(set_param(&mut base.clone(), "goal_bias", 2.0).is_err());
        assert!(set_param(&mut base.clone(), "max_iter", 1.5).is_err());
        assert!(set_param(&mut base.clone(), "colour", 1.0).is_err());
    }
}
