//! `rrtrace plan`: run a planner on a map and write recordings.

use super::{InputError, EXIT_NO_SOLUTION, EXIT_OK};
use anyhow::Context;
use clap::{Args, ValueEnum};
use rrtrace::collision::{ObstacleWorld, PointRobot};
use rrtrace::event::EventKind;
use rrtrace::map::Map;
use rrtrace::nn::NnKind;
use rrtrace::planner::{plan_rrt, PlanResult, Problem, RrtParams};
use rrtrace::postprocess::{shortcut, shortcut_seed_for};
use rrtrace::recording::{fnv1a_hex, RunHeader, VERSION};
use rrtrace::rng::{ChaChaSource, PlannerRng, PythonRandom, RngKind};
use rrtrace::sink::{CountingSink, EventSink, McapSink, RecordingSink};
use rrtrace::space::{Point2Space, StateSpace};
use std::path::{Path, PathBuf};

/// Planners `plan` can run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PlannerKind {
    /// Single-tree RRT, as in the tutorial.
    Rrt,
}

impl PlannerKind {
    fn name(self) -> &'static str {
        match self {
            PlannerKind::Rrt => "rrt",
        }
    }
}

/// Arguments of `rrtrace plan`.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  rrtrace plan --map maps/tutorial.toml --seed 0 --mcap recordings/tutorial.mcap --rrd recordings/tutorial.rrd\n  rrtrace plan --map maps/corridor.toml --max-iter 20000 --explore --json"
)]
pub struct PlanArgs {
    /// Map file (TOML).
    #[arg(long)]
    pub map: PathBuf,
    /// Planner.
    #[arg(long, value_enum, default_value = "rrt")]
    pub planner: PlannerKind,
    /// Random seed (logged in every recording).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Random source: `chacha` (default) or `python` (CPython's random.Random stream).
    #[arg(long, value_enum, default_value = "chacha")]
    pub rng: RngKind,
    /// Maximum step from the nearest node towards the sample.
    #[arg(long, default_value_t = 0.5)]
    pub step: f64,
    /// Probability of sampling the goal.
    #[arg(long, default_value_t = 0.05)]
    pub goal_bias: f64,
    /// Goal tolerance (default: the map's `goal_tolerance`, else 0.5).
    #[arg(long)]
    pub goal_tol: Option<f64>,
    /// Iteration budget.
    #[arg(long, default_value_t = 5000)]
    pub max_iter: u64,
    /// Wall-clock budget in seconds (the stopping point then depends on the machine).
    #[arg(long)]
    pub time_limit: Option<f64>,
    /// Keep growing the tree until the budget even after the goal is reached.
    #[arg(long)]
    pub explore: bool,
    /// Nearest-neighbour index.
    #[arg(long, value_enum, default_value = "kd-tree")]
    pub nn: NnKind,
    /// Random shortcutting attempts on the found path (0 disables).
    #[arg(long, default_value_t = 200)]
    pub shortcut: u32,
    /// Seed of the shortcut attempts (default: 0 with `--rng python`, as the tutorial's
    /// `shortcut(path, seed=0)`; derived from `--seed` with `--rng chacha`).
    #[arg(long)]
    pub shortcut_seed: Option<u64>,
    /// Write the canonical MCAP log here.
    #[arg(long)]
    pub mcap: Option<PathBuf>,
    /// Write the Rerun .rrd view here.
    #[arg(long)]
    pub rrd: Option<PathBuf>,
    /// Print one JSON object on stdout instead of a summary.
    #[arg(long)]
    pub json: bool,
}

/// The command line as recorded: program name normalised and output paths reduced to file
/// names, so the same inputs give the same bytes wherever the files are written.
fn recorded_command_line() -> Vec<String> {
    let mut out = vec!["rrtrace".to_string()];
    let mut args = std::env::args().skip(1).peekable();
    while let Some(a) = args.next() {
        let is_out = a == "--mcap" || a == "--rrd";
        if let Some((flag, value)) = a
            .split_once('=')
            .filter(|(f, _)| *f == "--mcap" || *f == "--rrd")
        {
            out.push(format!("{flag}={}", file_name(value)));
            continue;
        }
        out.push(a);
        if is_out {
            if let Some(v) = args.next() {
                out.push(file_name(&v));
            }
        }
    }
    out
}

fn file_name(p: &str) -> String {
    Path::new(p)
        .file_name()
        .map_or_else(|| p.to_string(), |f| f.to_string_lossy().into_owned())
}

/// Runs `plan`; returns the exit code (0 solved, 3 no solution).
pub fn run(args: &PlanArgs) -> anyhow::Result<u8> {
    let map = Map::load(&args.map)?;
    let goal_tolerance = args.goal_tol.unwrap_or(map.goal_tolerance);
    if !(goal_tolerance.is_finite() && goal_tolerance > 0.0) {
        return Err(InputError(format!(
            "--goal-tol: must be a finite number > 0, got {goal_tolerance}"
        ))
        .into());
    }
    let params = RrtParams {
        step: args.step,
        goal_bias: args.goal_bias,
        max_iter: args.max_iter,
        time_limit: args.time_limit,
        explore: args.explore,
        nn: args.nn,
    };
    params
        .validate()
        .map_err(|e| InputError(format!("--{}: {}", e.name.replace('_', "-"), e.message)))?;
    let world = ObstacleWorld::new(&map.obstacles);
    let space = Point2Space::new(map.bounds);
    let robot = PointRobot { world: &world };
    let problem = Problem {
        space: &space,
        checker: &robot,
        start: map.start,
        goal: map.goal,
        goal_tolerance,
    };
    problem
        .validate()
        .map_err(|e| InputError(format!("{}: {e}", map.origin())))?;

    let shortcut_seed = args.shortcut_seed.unwrap_or(match args.rng {
        RngKind::Python => 0,
        RngKind::Chacha => shortcut_seed_for(args.seed),
    });
    let header = RunHeader {
        rrtrace_version: VERSION.to_string(),
        format_version: rrtrace::event::FORMAT_VERSION,
        planner: args.planner.name().to_string(),
        space: space.name().to_string(),
        rng: args.rng.name().to_string(),
        seed: args.seed,
        params: serde_json::json!({
            "step": params.step,
            "goal_bias": params.goal_bias,
            "goal_tol": goal_tolerance,
            "max_iter": params.max_iter,
            "time_limit": params.time_limit,
            "explore": params.explore,
            "nn": params.nn,
            "shortcut": args.shortcut,
            "shortcut_seed": shortcut_seed,
        }),
        map_name: map.name.clone(),
        map_hash: fnv1a_hex(map.source.as_bytes()),
        map_source: map.source.clone(),
        command_line: recorded_command_line(),
    };
    let mcap = match &args.mcap {
        Some(p) => Some(McapSink::create(p, &header, &map).context("cannot create the recording")?),
        None => None,
    };
    #[cfg(feature = "rrd")]
    let rrd = match &args.rrd {
        Some(p) => Some(
            rrtrace::sink::RrdSink::create(p, &header, &map)
                .context("cannot create the recording")?,
        ),
        None => None,
    };
    #[cfg(not(feature = "rrd"))]
    let rrd: Option<McapSink> = match &args.rrd {
        Some(_) => {
            return Err(InputError(
                "--rrd: this build has no .rrd support (built without the `rrd` feature)".into(),
            )
            .into())
        }
        None => None,
    };
    let mut counts = CountingSink::default();
    let started = std::time::Instant::now();
    let result = {
        let mut sink = ((mcap, rrd), &mut counts);
        let result = match args.rng {
            RngKind::Chacha => run_planner(
                &problem,
                &params,
                &mut ChaChaSource::new(args.seed),
                &mut sink,
            )?,
            RngKind::Python => run_planner(
                &problem,
                &params,
                &mut PythonRandom::new(args.seed),
                &mut sink,
            )?,
        };
        let shortcut_path = match result.path() {
            Some(path) if args.shortcut > 0 => {
                let (tries, it) = (args.shortcut, result.iterations);
                Some(match args.rng {
                    RngKind::Chacha => {
                        let mut rng = ChaChaSource::new(shortcut_seed);
                        shortcut(&space, &robot, path, tries, &mut rng, it, &mut sink)
                    }
                    RngKind::Python => {
                        let mut rng = PythonRandom::new(shortcut_seed);
                        shortcut(&space, &robot, path, tries, &mut rng, it, &mut sink)
                    }
                })
            }
            _ => None,
        };
        let ((mcap, rrd), _) = sink;
        if let Some(s) = mcap {
            s.finish().context("finishing the MCAP recording")?;
        }
        if let Some(s) = rrd {
            s.finish().context("finishing the .rrd recording")?;
        }
        (result, shortcut_path)
    };
    let (result, shortcut_path) = result;
    let elapsed = started.elapsed().as_secs_f64();
    report(
        args,
        &result,
        shortcut_path.as_deref(),
        &counts,
        &space,
        elapsed,
    )?;
    Ok(if result.path().is_some() {
        EXIT_OK
    } else {
        EXIT_NO_SOLUTION
    })
}

fn run_planner<R: PlannerRng, S: EventSink<[f64; 2]>>(
    problem: &Problem<'_, Point2Space, PointRobot<'_>>,
    params: &RrtParams,
    rng: &mut R,
    sink: &mut S,
) -> anyhow::Result<PlanResult<[f64; 2]>> {
    Ok(plan_rrt(problem, params, rng, sink)?)
}

fn report(
    args: &PlanArgs,
    result: &PlanResult<[f64; 2]>,
    shortcut_path: Option<&[[f64; 2]]>,
    counts: &CountingSink,
    space: &Point2Space,
    elapsed: f64,
) -> anyhow::Result<()> {
    let shortcut_length = shortcut_path.map(|p| space.path_length(p));
    let path = result.path();
    let length = path.map(|p| space.path_length(p));
    let files: Vec<String> = [&args.mcap, &args.rrd]
        .into_iter()
        .flatten()
        .map(|p| p.display().to_string())
        .collect();
    if args.json {
        let events: serde_json::Map<String, serde_json::Value> = EventKind::ALL
            .into_iter()
            .map(|k| {
                (
                    k.name().to_string(),
                    serde_json::json!(counts.0.get(&k).copied().unwrap_or(0)),
                )
            })
            .collect();
        let out = serde_json::json!({
            "planner": args.planner.name(),
            "map": args.map.display().to_string(),
            "seed": args.seed,
            "rng": args.rng.name(),
            "solved": path.is_some(),
            "outcome": result.outcome_kind().name(),
            "iterations": result.iterations,
            "nodes": result.nodes,
            "path": path,
            "path_length": length,
            "shortcut_path": shortcut_path,
            "shortcut_length": shortcut_length,
            "events": events,
            "files": files,
            "elapsed_s": elapsed,
        });
        println!("{}", serde_json::to_string(&out)?);
    } else {
        match (path, length) {
            (Some(p), Some(l)) => println!(
                "{}: solved in {} iterations, {} nodes; path of {} waypoints, length {:.2}",
                args.planner.name(),
                result.iterations,
                result.nodes,
                p.len(),
                l
            ),
            _ => println!(
                "{}: no solution within the budget ({}) after {} iterations, {} nodes",
                args.planner.name(),
                result.outcome_kind().name(),
                result.iterations,
                result.nodes
            ),
        }
        if let (Some(p), Some(l)) = (shortcut_path, shortcut_length) {
            println!(
                "  shortcut ({} tries): {} waypoints, length {:.2}",
                args.shortcut,
                p.len(),
                l
            );
        }
        let rejected = counts.0.get(&EventKind::EdgeRejected).copied().unwrap_or(0);
        println!(
            "  seed {} ({}), {} edges rejected, {:.3} s",
            args.seed,
            args.rng.name(),
            rejected,
            elapsed
        );
        for f in files {
            println!("  wrote {f}");
        }
    }
    Ok(())
}
