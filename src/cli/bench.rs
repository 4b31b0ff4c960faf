//! `rrtrace bench`: a planner over a seed range and a parameter grid.

use super::plan::{load_map, PlannerArgs};
use super::InputError;
use anyhow::Context;
use clap::{Args, ValueEnum};
use rrtrace::bench::{expand_grid, run_grid_recording, runs_csv, summarise, GridAxis, RunRow, Summary};
use rrtrace::render::{box_plot, write_picture, BoxSeries};
use rrtrace::run::RunSpec;
use std::io::{IsTerminal, Write};
use std::path::PathBuf;

/// Output formats of the summary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Aligned text table.
    Table,
    /// CSV, one line per configuration.
    Csv,
    /// One JSON object.
    Json,
}

/// Arguments of `rrtrace bench`.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  rrtrace bench --map maps/tutorial.toml --rng python --seeds 0..50 --set goal_bias=0,0.05,0.2,0.5\n  rrtrace bench --map maps/tutorial.toml --seeds 0..20 --runs-out runs.csv --plot iterations.svg\n  rrtrace bench --perf --map maps/tutorial.toml --perf-sizes 20000,200000,1000000"
)]
pub struct BenchArgs {
    /// Map file (TOML); not needed by `--perf-arm`, which makes its own.
    #[arg(long, required_unless_present = "perf_arm")]
    pub map: Option<PathBuf>,
    /// Seeds: `A..B` (B excluded), `A..=B`, or a comma list `1,5,9`.
    #[arg(long, default_value = "0..20")]
    pub seeds: String,
    /// Vary a parameter: `KEY=V1,V2,...`, where KEY is any planner flag of `plan` in
    /// snake_case (`step`, `goal_bias`, `sampler`, `edge_check`, `nn`, `gamma`, `prm_nodes`,
    /// ...; a switch such as `explore` takes `true,false`) and each value is what the flag
    /// takes; repeat for a grid (the cartesian product). Cells that are invalid, or that
    /// change nothing (gamma beside plain RRT), are skipped and listed.
    #[arg(long = "set", value_name = "KEY=VALUES")]
    pub sets: Vec<String>,
    #[command(flatten)]
    pub planner: PlannerArgs,
    /// Summary format.
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
    /// Write one CSV row per run here.
    #[arg(long)]
    pub runs_out: Option<PathBuf>,
    /// Draw a box plot of iterations per configuration (`.svg` or `.png`).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Record every run as MCAP in this directory (`<configuration>_seed<N>.mcap`, as `plan
    /// --mcap` would write it), for `rrtrace compare DIR` and the other readers. Times then
    /// include writing the recordings.
    #[arg(long, value_name = "DIR")]
    pub record: Option<PathBuf>,
    /// Worker threads (default: all cores). Results do not depend on it; times do.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Compare planners: each configuration runs once per planner listed (overrides `--planner`).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub planners: Vec<rrtrace::run::PlannerKind>,
    /// Plot the median best cost against iterations, one line per configuration (`.svg` or
    /// `.png`): the anytime curve of RRT* and Informed RRT* on the same seeds.
    #[arg(long)]
    pub cost_curve: Option<PathBuf>,
    /// Report, per configuration, the median iteration at which the best cost first reaches
    /// this value (runs that never reach it count as not reached).
    #[arg(long)]
    pub target_cost: Option<f64>,
    /// Print the scale table instead: RRT with `--explore` on `--map`, unrecorded, to MCAP
    /// and to `.rrd`, at each of `--perf-sizes` iterations (nodes/s, time ratio to the
    /// unrecorded run, bytes per event, peak memory), one child process per cell.
    #[arg(long)]
    pub perf: bool,
    /// Iteration counts for `--perf`.
    #[arg(long, value_delimiter = ',', default_value = "20000,200000,1000000")]
    pub perf_sizes: Vec<u64>,
    /// Sinks for `--perf`.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "none,mcap,mcap-json,rrd,both")]
    pub perf_sinks: Vec<super::perf::PerfSink>,
    /// Runs per cell for `--perf`, taken in turns (every sink once, then again): each cell
    /// reports its fastest run and the ratios compare fastest runs, so a busy machine's
    /// slow moments do not land on one sink.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub perf_repeat: u32,
    /// Print the arm table instead: OMPL's kinematic-chain benchmark (the horn) at each of
    /// `--perf-arm-links`, RRT and RRT-Connect, certified and discrete at OMPL's resolution,
    /// over `--seeds`, with OMPL's planners beside them when `benches/ompl/build.sh` has built
    /// its harness (or `--ompl` names it).
    #[arg(long)]
    pub perf_arm: bool,
    /// Chain lengths for `--perf-arm`.
    #[arg(long, value_delimiter = ',', default_value = "7,15,25")]
    pub perf_arm_links: Vec<usize>,
    /// Seconds each `--perf-arm` run may plan (a run without a path counts at the limit).
    #[arg(long, default_value_t = 60.0)]
    pub perf_arm_limit: f64,
    /// OMPL's chain harness for `--perf-arm` [default: target/ompl/chain_bench, when built].
    #[arg(long)]
    pub ompl: Option<PathBuf>,
}

impl BenchArgs {
    /// The map file (`--map`; clap requires it except with `--perf-arm`).
    fn map_path(&self) -> Result<&std::path::Path, InputError> {
        self.map.as_deref().ok_or_else(|| InputError("--map: give the map to bench on".into()))
    }
}

/// Parses `A..B`, `A..=B` or `a,b,c`.
pub fn parse_seeds(s: &str) -> Result<Vec<u64>, InputError> {
    let bad = || InputError(format!("--seeds: expected A..B, A..=B or a comma list, got {s:?}"));
    let num = |t: &str| t.trim().parse::<u64>().map_err(|_| bad());
    let seeds: Vec<u64> = if let Some((a, b)) = s.split_once("..=") {
        (num(a)?..=num(b)?).collect()
    } else if let Some((a, b)) = s.split_once("..") {
        (num(a)?..num(b)?).collect()
    } else {
        s.split(',').map(num).collect::<Result<_, _>>()?
    };
    if seeds.is_empty() {
        return Err(InputError(format!("--seeds: {s:?} is empty")));
    }
    Ok(seeds)
}

/// `KEY=V1,V2,...` as a grid axis; the key must name a flag of [`PlannerArgs`].
fn parse_set(s: &str) -> Result<GridAxis, InputError> {
    let (key, values) =
        s.split_once('=').ok_or_else(|| InputError(format!("--set: expected KEY=V1,V2,..., got {s:?}")))?;
    let key = key.trim().replace('-', "_");
    let keys = grid_keys();
    if !keys.contains(&key) {
        return Err(InputError(format!("--set: unknown parameter {key:?}; use one of {}", keys.join(", "))));
    }
    let values: Vec<String> = values.split(',').map(|v| v.trim().to_string()).collect();
    if values.iter().any(|v| v.is_empty()) {
        return Err(InputError(format!("--set {key}: an empty value in {s:?}")));
    }
    Ok(GridAxis { key, values })
}

/// The planner flags as clap defines them, with no defaults: parsing a cell's flags alone
/// yields exactly the values the cell sets.
fn planner_flags() -> clap::Command {
    PlannerArgs::augment_args_for_update(clap::Command::new("--set"))
        .no_binary_name(true)
        .mut_args(|a| a.default_value(None))
}

/// Every grid key: each planner flag's long name in snake_case.
fn grid_keys() -> Vec<String> {
    planner_flags().get_arguments().filter_map(|a| a.get_long()).map(|l| l.replace('-', "_")).collect()
}

/// The run of one grid cell: the bench's planner options with the cell's values applied as
/// their flags (the same parsing and checks as `plan`'s), or why the cell cannot run.
fn cell_spec(base: &PlannerArgs, cell: &[(String, String)], map: &rrtrace::map::Map) -> Result<RunSpec, String> {
    use clap::FromArgMatches;
    let flags = planner_flags();
    let mut argv: Vec<String> = Vec::new();
    let mut switches_off: Vec<String> = Vec::new();
    let has = |long: &str| flags.get_arguments().any(|a| a.get_long() == Some(long));
    for (key, value) in cell {
        let long = key.replace('_', "-");
        let takes_value = flags
            .get_arguments()
            .find(|a| a.get_long() == Some(long.as_str()))
            .is_some_and(|a| a.get_action().takes_values());
        // A switch and its negation (`propagate` and `no_propagate`) are one parameter: either
        // name, true or false, sets it, and the other is turned off.
        let twin = match long.strip_prefix("no-") {
            Some(positive) => positive.to_string(),
            None => format!("no-{long}"),
        };
        let twin = (!takes_value && has(&twin)).then(|| twin.replace('-', "_"));
        match (takes_value, value.as_str(), twin) {
            (true, _, _) => argv.extend([format!("--{long}"), value.clone()]),
            (false, "true", twin) => {
                argv.push(format!("--{long}"));
                switches_off.extend(twin);
            }
            (false, "false", Some(twin)) => {
                argv.push(format!("--{}", twin.replace('_', "-")));
                switches_off.push(key.clone());
            }
            (false, "false", None) => switches_off.push(key.clone()),
            (false, other, _) => return Err(format!("{key}: a switch takes true or false, got {other:?}")),
        }
    }
    let mut matches = flags.try_get_matches_from(&argv).map_err(|e| {
        let text = e.render().to_string();
        text.lines().next().unwrap_or("").trim_start_matches("error: ").to_string()
    })?;
    // A switch gets an implicit `false` from clap; unless the cell sets it, the base's stands.
    let ids: Vec<String> = matches.ids().map(|id| id.as_str().to_string()).collect();
    for id in ids {
        let on_command_line = matches.value_source(&id) == Some(clap::parser::ValueSource::CommandLine);
        if !on_command_line && !switches_off.contains(&id) {
            let _ = matches.try_remove_one::<bool>(&id);
        }
    }
    let mut args = base.clone();
    args.update_from_arg_matches_mut(&mut matches).map_err(|e| e.to_string())?;
    let spec = args.spec(map, 0).map_err(|e| e.0)?;
    let scenario = spec.scenario(map).map_err(|e| e.to_string())?;
    rrtrace::run::check_supported(&scenario, &spec).map_err(|e| e.to_string())?;
    Ok(spec)
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or_else(|| "-".to_string(), |v| format!("{v:.2}"))
}

fn fmt_med(v: f64) -> String {
    if v.fract() == 0.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.1}")
    }
}

/// Runs `bench`.
pub fn run(args: &BenchArgs) -> anyhow::Result<u8> {
    if args.perf_arm {
        let seeds = parse_seeds(&args.seeds)?;
        return super::perf_arm::run(
            &args.perf_arm_links,
            &seeds,
            args.perf_arm_limit,
            args.ompl.as_deref(),
            args.format == Format::Json,
        );
    }
    let map_path = args.map_path()?;
    if args.perf {
        load_map(map_path)?;
        return super::perf::run(
            map_path,
            &args.perf_sizes,
            &args.perf_sinks,
            args.perf_repeat,
            args.format == Format::Json,
        );
    }
    if let Some(p) = &args.plot {
        let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        if ext != "svg" && ext != "png" {
            return Err(InputError(format!("--plot {}: use a .svg or .png file", p.display())).into());
        }
    }
    let map = load_map(map_path)?;
    let seeds = parse_seeds(&args.seeds)?;
    let mut axes = args.sets.iter().map(|s| parse_set(s)).collect::<Result<Vec<_>, _>>()?;
    if !args.planners.is_empty() {
        // `--planners` is the grid's first axis: each planner's cells are built (and checked
        // against the map's robot) with it.
        axes.retain(|a| a.key != "planner");
        let values = args.planners.iter().map(|p| p.name().to_string()).collect();
        axes.insert(0, GridAxis { key: "planner".into(), values });
    }
    let base = args.planner.spec(&map, 0)?;
    let grid = expand_grid(&axes, |cell| cell_spec(&args.planner, cell, &map));
    for s in &grid.skipped {
        eprintln!("skipped {}: {}", s.cell, s.reason);
    }
    if grid.configs.is_empty() {
        return Err(
            InputError(format!("--set: every cell of the grid was skipped ({} cells)", grid.skipped.len())).into()
        );
    }
    let configs = grid.configs;
    if let Some(t) = args.target_cost {
        if !(t.is_finite() && t > 0.0) {
            return Err(InputError(format!("--target-cost: must be a finite number > 0, got {t}")).into());
        }
    }
    let threads = args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let total = (configs.len() * seeds.len()) as u64;
    let bar = std::io::stderr().is_terminal().then(|| indicatif::ProgressBar::new(total));
    let started = std::time::Instant::now();
    let record = args.record.as_ref().map(|dir| rrtrace::bench::RecordRuns {
        dir: dir.clone(),
        map_arg: map_path.display().to_string(),
        options: rrtrace::sink::McapOptions::default(),
    });
    let progress = || {
        if let Some(b) = &bar {
            b.inc(1);
        }
    };
    let rows = run_grid_recording(&map, &configs, &seeds, threads, &progress, record.as_ref())?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let interrupted = rrtrace::interrupt::requested();
    if interrupted {
        eprintln!("interrupted: {} of {total} runs completed; the summaries and files below cover those", rows.len());
    }
    let wall = started.elapsed().as_secs_f64();
    let summaries: Vec<Summary> = configs.iter().enumerate().map(|(i, c)| summarise(c, i, &rows)).collect();
    print_summary(args, &summaries, &map.name, seeds.len(), wall, threads)?;
    if let Some(target) = args.target_cost {
        println!("iterations to reach best cost <= {target}:");
        for (i, c) in configs.iter().enumerate() {
            let mine: Vec<&RunRow> = rows.iter().filter(|r| r.config == i).collect();
            let reached: Vec<f64> = mine.iter().filter_map(|r| r.reaches(target)).map(|x| x as f64).collect();
            println!(
                "  {:<32} reached in {}/{} runs, median iteration {}",
                c.name(),
                reached.len(),
                mine.len(),
                rrtrace::bench::median(&reached).map_or("-".into(), |m| format!("{m:.0}"))
            );
        }
    }
    if let Some(path) = &args.cost_curve {
        let budget = configs.iter().map(|c| c.spec.max_iter).max().unwrap_or(1);
        let checkpoints: Vec<u64> = (1..=60).map(|k| (budget * k / 60).max(1)).collect();
        let series: Vec<rrtrace::render::LineSeries> = configs
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let mine: Vec<&RunRow> = rows.iter().filter(|r| r.config == i).collect();
                let points = checkpoints
                    .iter()
                    .filter_map(|&it| {
                        // Median over all runs: unsolved-so-far runs count as infinitely costly,
                        // so a point appears once at least half the runs have a solution.
                        let costs: Vec<f64> = mine.iter().map(|r| r.cost_at(it).unwrap_or(f64::INFINITY)).collect();
                        rrtrace::bench::median(&costs).filter(|m| m.is_finite()).map(|m| (it as f64, m))
                    })
                    .collect();
                rrtrace::render::LineSeries { label: c.name(), points }
            })
            .collect();
        let title = format!("Median best cost vs iterations on {} ({} seeds)", map.name, seeds.len());
        write_picture(&rrtrace::render::line_plot(&title, "iteration", "best cost", &series, None), path)?;
    }
    if let Some(dir) = &args.record {
        let n = rows.iter().filter(|r| r.recording.is_some()).count();
        eprintln!("recorded {n} runs in {}", dir.display());
    }
    if let Some(path) = &args.runs_out {
        std::fs::write(path, runs_csv(&configs, &rows)).with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.plot {
        let series: Vec<BoxSeries> = configs
            .iter()
            .enumerate()
            .map(|(i, c)| BoxSeries {
                label: c.name(),
                values: rows.iter().filter(|r| r.config == i).map(|r| r.iterations as f64).collect(),
            })
            .collect();
        let planners = if args.planners.is_empty() {
            base.kind().name().to_string()
        } else {
            args.planners.iter().map(|p| p.name()).collect::<Vec<_>>().join(" vs ")
        };
        let title = format!("{planners} on {}: iterations over {} seeds ({})", map.name, seeds.len(), base.rng.name());
        write_picture(&box_plot(&title, "iterations", &series), path)?;
    }
    Ok(if interrupted { super::EXIT_INTERRUPTED } else { super::EXIT_OK })
}

fn print_summary(
    args: &BenchArgs,
    s: &[Summary],
    map: &str,
    seeds: usize,
    wall: f64,
    threads: usize,
) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match args.format {
        Format::Json => {
            let j = serde_json::json!({"map": map, "seeds": seeds, "threads": threads, "wall_s": wall, "configs": s});
            writeln!(out, "{}", serde_json::to_string(&j)?)?;
        }
        Format::Csv => {
            writeln!(out, "config,runs,success_rate,iterations_median,iterations_min,iterations_max,nodes_median,path_length_median,shortcut_length_median,collides_rate,seconds_median")?;
            for r in s {
                writeln!(
                    out,
                    "{},{},{},{},{},{},{},{},{},{},{}",
                    r.config,
                    r.runs,
                    r.success_rate,
                    r.iterations_median,
                    r.iterations_min,
                    r.iterations_max,
                    r.nodes_median,
                    r.path_length_median.map_or(String::new(), |v| v.to_string()),
                    r.shortcut_length_median.map_or(String::new(), |v| v.to_string()),
                    r.collides_rate,
                    r.seconds_median
                )?;
            }
        }
        Format::Table => {
            let w = s.iter().map(|r| r.config.len()).max().unwrap_or(7).max(7);
            writeln!(
                out,
                "{:<w$}  {:>5}  {:>7}  {:>8}  {:>9}  {:>6}  {:>6}  {:>7}  {:>8}  {:>9}  {:>9}  {:>8}  {:>9}  {:>9}",
                "config",
                "runs",
                "success",
                "collides",
                "iter med",
                "min",
                "max",
                "nodes",
                "raw len",
                "shortcut",
                "time ms",
                "first it",
                "first ms",
                "best cost"
            )?;
            for r in s {
                writeln!(
                    out,
                    "{:<w$}  {:>5}  {:>6.1}%  {:>7.1}%  {:>9}  {:>6}  {:>6}  {:>7}  {:>8}  {:>9}  {:>9.3}  {:>8}  {:>9}  {:>9}",
                    r.config,
                    r.runs,
                    r.success_rate * 100.0,
                    r.collides_rate * 100.0,
                    fmt_med(r.iterations_median),
                    r.iterations_min,
                    r.iterations_max,
                    fmt_med(r.nodes_median),
                    fmt_opt(r.path_length_median),
                    fmt_opt(r.shortcut_length_median),
                    r.seconds_median * 1e3,
                    r.first_iteration_median.map_or("-".into(), fmt_med),
                    r.first_seconds_median.map_or("-".into(), |v| format!("{:.3}", v * 1e3)),
                    fmt_opt(r.best_cost_median)
                )?;
            }
            writeln!(
                out,
                "{} runs on {map} in {wall:.2} s on {threads} threads",
                s.iter().map(|r| r.runs).sum::<usize>()
            )?;
        }
    }
    Ok(())
}
