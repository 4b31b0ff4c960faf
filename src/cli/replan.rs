//! `rrtrace replan`: follow a path among moving obstacles, replanning on a cycle.

use super::plan::{load_map_with, scenario, EndpointArgs, PlannerArgs, RecordingArgs, Recordings};
use super::{InputError, EXIT_NO_SOLUTION, EXIT_OK};
use clap::Args;
use rrtrace::run::{PlannerKind, ReplanParams};
use std::path::PathBuf;

/// The coarse grid LPA* plans on when `--resolution` is not given, map units.
pub const DEFAULT_LPA_RESOLUTION: f64 = 0.25;

/// Arguments of `rrtrace replan`.
#[derive(Debug, Args)]
pub struct ReplanArgs {
    /// Map file with moving obstacles (`motion` in `[[obstacles]]`).
    #[arg(long)]
    pub map: PathBuf,
    #[command(flatten)]
    pub endpoints: EndpointArgs,
    /// Random seed (cycle k's planner is seeded with seed + k).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The planner: the RRT family replans with a warm start; `astar` replans with LPA* on a
    /// coarse grid (`--resolution`, default 0.25).
    #[command(flatten)]
    pub planner: PlannerArgs,
    /// The robot's speed along its path, map units per second.
    #[arg(long, default_value_t = ReplanParams::DEFAULT.speed)]
    pub speed: f64,
    /// Seconds between replanning cycles.
    #[arg(long, default_value_t = ReplanParams::DEFAULT.cycle)]
    pub cycle: f64,
    /// Seconds the obstacles' velocities are extrapolated for the stale check and new plans.
    #[arg(long, default_value_t = ReplanParams::DEFAULT.horizon)]
    pub horizon: f64,
    /// Simulated seconds before giving up.
    #[arg(long, default_value_t = ReplanParams::DEFAULT.max_time)]
    pub max_time: f64,
    /// Replan from the robot to the goal every time (no repair of the blocked stretch only).
    #[arg(long, overrides_with = "warm_start")]
    pub no_warm_start: bool,
    /// Repair only the blocked stretch (the default; as recorded command lines write it).
    #[arg(long, hide = true)]
    pub warm_start: bool,
    #[command(flatten)]
    pub recording: RecordingArgs,
    /// Print one JSON object (every cycle, the collisions) instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Runs `replan`; exit 0 when the robot reached the goal, 3 when it did not in `--max-time`.
pub fn run(args: &ReplanArgs) -> anyhow::Result<u8> {
    let map = load_map_with(&args.map, &args.endpoints.endpoints())?;
    let mut planner = args.planner.clone();
    if planner.planner == PlannerKind::Astar && planner.resolution.is_none() {
        planner.resolution = Some(DEFAULT_LPA_RESOLUTION);
    }
    let mut spec = planner.spec(&map, args.seed)?;
    spec.replan = Some(ReplanParams {
        speed: args.speed,
        cycle: args.cycle,
        horizon: args.horizon,
        max_time: args.max_time,
        warm_start: !args.no_warm_start,
    });
    spec.validate().map_err(|e| InputError(format!("--{}: {}", e.name.replace('_', "-"), e.message)))?;
    if !map.is_dynamic() {
        eprintln!("note: {} has no moving obstacles; the robot follows its first plan", args.map.display());
    }
    let sc = scenario(&map, &spec)?;
    let mut command_line = spec.command_line(&args.map.display().to_string());
    command_line.extend(args.endpoints.words());
    let header = spec.header(&sc, command_line);
    drop(sc);
    let files = args.recording.create(&header, &map, 0)?;
    let mut sinks = files.sinks;
    let out = rrtrace::replan::execute(&map, &spec, &mut sinks);
    Recordings::finish(sinks, &files.files)?;
    let out = out.map_err(|e| InputError(format!("--{}: {}", e.name.replace('_', "-"), e.message)))?;
    if args.json {
        println!("{}", serde_json::to_string(&out)?);
    } else {
        print_table(&out, spec.kind() == PlannerKind::Astar);
        for f in args.recording.files() {
            println!("  wrote {f}");
        }
    }
    Ok(if out.reached { EXIT_OK } else { EXIT_NO_SOLUTION })
}

/// The per-cycle table and the summary.
fn print_table(out: &rrtrace::replan::ReplanOutput, lpa: bool) {
    let work = if lpa { "LPA* expansions | A* from scratch" } else { "planner iterations" };
    println!("| cycle | time (s) | stale | action | {work} | ms | path length |");
    println!("|---:|---:|:---:|:---|---:|{}---:|---:|", if lpa { "---:|" } else { "" });
    for c in &out.cycles {
        let scratch = c.scratch_work.map_or(String::new(), |s| format!(" {s} |"));
        println!(
            "| {} | {:.2} | {} | {} | {} |{scratch} {:.2} | {:.2} |",
            c.cycle,
            c.time,
            if c.stale { "yes" } else { "" },
            c.action,
            c.work,
            c.seconds * 1e3,
            c.path_length
        );
    }
    let changed = out.cycles.iter().filter(|c| c.action != "keep").count();
    let stale = out.cycles.iter().filter(|c| c.stale).count();
    let ms: Vec<f64> = out.cycles.iter().filter(|c| c.action != "keep").map(|c| c.seconds * 1e3).collect();
    let mean = if ms.is_empty() { 0.0 } else { ms.iter().sum::<f64>() / ms.len() as f64 };
    println!(
        "{} cycles, {stale} stale, {changed} with a new path (mean {mean:.2} ms each, max {:.2} ms)",
        out.cycles.len(),
        ms.iter().copied().fold(0.0, f64::max)
    );
    let rejected: u32 = out.cycles.iter().map(|c| c.rejected_paths).sum();
    if rejected > 0 {
        let cycles = out.cycles.iter().filter(|c| c.rejected_paths > 0).count();
        println!(
            "{rejected} path(s) found in {cycles} cycle(s) collided under the certified re-check and were not followed"
        );
    }
    if lpa {
        let (w, s): (u64, u64) = out
            .cycles
            .iter()
            .map(|c| (c.work, c.scratch_work.unwrap_or(0)))
            .fold((0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        println!(
            "LPA* expanded {w} vertices in all, A* from scratch every cycle {s} ({:.2}x as many)",
            s as f64 / w.max(1) as f64
        );
    }
    match out.arrival {
        Some(t) => println!("reached the goal at {t:.2} s after {:.2} units", out.travelled),
        None => println!("did not reach the goal ({:.2} units travelled)", out.travelled),
    }
    println!(
        "collisions: {} replanning; {} following the first path without replanning{}",
        out.collisions,
        out.baseline_collisions,
        out.baseline_first_collision.map_or(String::new(), |t| format!(" (the first at {t:.2} s)"))
    );
}
