//! `rrtrace tradeoffs`: the tutorial's trade-offs table with measured numbers, every planner
//! on every map given, one command.

use super::bench::parse_seeds;
use super::plan::load_map;
use super::{InputError, EXIT_OK};
use clap::Args;
use rrtrace::bench::{run_grid, summarise, Config, Summary};
use rrtrace::run::{PlannerKind, RunSpec};
use std::path::PathBuf;

/// Arguments of `rrtrace tradeoffs`.
#[derive(Debug, Args)]
#[command(
    after_help = "Example:\n  rrtrace tradeoffs --maps maps/tutorial.toml,maps/corridor.toml --seeds 0..20 --budget 3000"
)]
pub struct TradeoffsArgs {
    /// Map files, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "maps/tutorial.toml,maps/corridor.toml")]
    pub maps: Vec<PathBuf>,
    /// Planners (default: all).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub planners: Vec<PlannerKind>,
    /// Seeds: `A..B`, `A..=B` or a comma list.
    #[arg(long, default_value = "0..20")]
    pub seeds: String,
    /// Iteration budget (RRT and RRT-Connect stop at their first path; RRT* variants use it all).
    #[arg(long, default_value_t = 3000)]
    pub budget: u64,
    /// Grid A* cell size.
    #[arg(long, default_value_t = 0.1)]
    pub resolution: f64,
    /// One JSON object instead of the Markdown table.
    #[arg(long)]
    pub json: bool,
    /// Worker threads (default: all cores). Results do not depend on it; times do.
    #[arg(long)]
    pub threads: Option<usize>,
}

fn f2(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.2}"))
}

/// Runs `tradeoffs`.
pub fn run(args: &TradeoffsArgs) -> anyhow::Result<u8> {
    let seeds = parse_seeds(&args.seeds)?;
    if args.budget == 0 {
        return Err(InputError("--budget: must be at least 1".into()).into());
    }
    let planners = if args.planners.is_empty() { PlannerKind::ALL.to_vec() } else { args.planners.clone() };
    let threads = args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let mut table: Vec<(String, Summary)> = Vec::new();
    for path in &args.maps {
        let map = load_map(path)?;
        let configs: Vec<Config> = planners
            .iter()
            .map(|&planner| {
                let mut spec = RunSpec::for_planner(&map, planner);
                spec.max_iter = if planner == PlannerKind::Astar { 10_000_000 } else { args.budget };
                if let rrtrace::run::PlannerSpec::Astar(grid) = &mut spec.planner {
                    grid.resolution = args.resolution;
                }
                Config { label: vec![], spec, with_planner: true }
            })
            .collect();
        for c in &configs {
            c.spec.validate().map_err(|e| InputError(format!("--{}: {}", e.name.replace('_', "-"), e.message)))?;
        }
        let rows = run_grid(&map, &configs, &seeds, threads, &|| {})?;
        for (i, c) in configs.iter().enumerate() {
            table.push((map.name.clone(), summarise(c, i, &rows)));
        }
    }
    if args.json {
        let rows: Vec<serde_json::Value> =
            table.iter().map(|(m, s)| serde_json::json!({"map": m, "summary": s})).collect();
        println!("{}", serde_json::json!({"seeds": seeds.len(), "budget": args.budget, "rows": rows}));
        return Ok(EXIT_OK);
    }
    println!(
        "| map | planner | success | time to first path (ms) | iterations to first path | length after shortcut | best cost at budget |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (m, s) in &table {
        println!(
            "| {m} | {} | {:.0}%{} | {} | {} | {} | {} |",
            s.config,
            100.0 * s.success_rate,
            // A run whose path collides is a failure; say how many, where there are any.
            if s.collides_rate > 0.0 { format!(" ({:.0}% collide)", 100.0 * s.collides_rate) } else { String::new() },
            s.first_seconds_median.map_or("-".into(), |v| format!("{:.2}", v * 1e3)),
            s.first_iteration_median.map_or("-".into(), |v| format!("{v:.0}")),
            f2(s.shortcut_length_median),
            f2(s.best_cost_median),
        )
    }
    println!();
    println!(
        "Medians over {} seeds (solved runs), budget {} iterations, shortcutting 200 tries. RRT and RRT-Connect stop at their first path, so their best cost is that path's length; RRT* variants run the whole budget; grid A* at resolution {} counts expansions as iterations and its best cost is the grid length (cell centre to cell centre).",
        seeds.len(),
        args.budget,
        args.resolution
    );
    Ok(EXIT_OK)
}
