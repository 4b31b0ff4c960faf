//! `rrtrace scen`: every problem of a MovingAI scenario file, with each planner; success, path
//! length and its ratio to the scenario's optimal length.

use super::plan::PlannerArgs;
use super::{InputError, EXIT_OK};
use anyhow::Context;
use clap::Args;
use rrtrace::map::import::{movingai_to_world, parse_scen, scen_map_path, ScenProblem};
use rrtrace::map::Map;
use rrtrace::run::{execute, PlannerKind};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `rrtrace scen`.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  rrtrace scen maps/real/maze.map.scen\n  rrtrace scen maps/real/maze.map.scen --planners astar,rrt-connect --max-iter 20000 --json\n\n\
    Cells are the map's 1 x 1 squares; MovingAI cell (x, y) (row 0 at the top) is planned at its centre,\n\
    world (x + 0.5, height - y - 0.5). Grid A* follows MovingAI's rules (8-connected, diagonal sqrt 2,\n\
    no corner cutting), so its length equals the scenario's optimal one; `equal` says whether it does."
)]
pub struct ScenArgs {
    /// The scenario file (`.scen`, version 1); its maps are found beside it.
    pub scen: PathBuf,
    /// Planners to run on every problem (`--planner` is ignored).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "astar,rrt")]
    pub planners: Vec<PlannerKind>,
    /// Only the first N problems.
    #[arg(long)]
    pub limit: Option<usize>,
    /// Random seed of the sampling planners (the same for every problem).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub planner: PlannerArgs,
    /// One JSON object a problem on stdout (JSON Lines) instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// What one planner did on one problem.
#[derive(Debug, Clone, serde::Serialize)]
struct Attempt {
    solved: bool,
    outcome: &'static str,
    /// The planner's own path (before shortcutting).
    length: Option<f64>,
    /// `length / optimal`.
    ratio: Option<f64>,
    /// Whether `length` equals the optimal length (to 1e-7 relative: the file prints 8 decimals).
    equal: Option<bool>,
    shortcut_length: Option<f64>,
    iterations: u64,
    seconds: f64,
}

/// Runs `scen`.
pub fn run(args: &ScenArgs) -> anyhow::Result<u8> {
    let text = std::fs::read_to_string(&args.scen)
        .map_err(|error| rrtrace::map::MapError::Io { path: args.scen.display().to_string(), error })?;
    let mut problems = parse_scen(&text, &args.scen)?;
    if let Some(n) = args.limit {
        problems.truncate(n);
    }
    if problems.is_empty() {
        return Err(InputError(format!("{}: no problems", args.scen.display())).into());
    }
    // One map per file the scenarios name, parsed with the first problem's endpoints; each
    // problem then sets its own (checked against the cells here, with the scenario's line).
    let mut maps: BTreeMap<String, Map> = BTreeMap::new();
    let mut rows = Vec::new();
    let mut totals: BTreeMap<&'static str, (usize, usize, f64, usize)> = BTreeMap::new();
    if !args.json {
        println!("{}: {} problems", args.scen.display(), problems.len());
    }
    for (index, p) in problems.iter().enumerate() {
        let map = match maps.get_mut(&p.map) {
            Some(m) => m,
            None => {
                let path = scen_map_path(&args.scen, &p.map);
                let m = load(&path, p, &args.scen)?;
                maps.entry(p.map.clone()).or_insert(m)
            }
        };
        set_endpoints(map, p, &args.scen)?;
        let mut results = BTreeMap::new();
        for &planner in &args.planners {
            let spec = PlannerArgs { planner, ..args.planner.clone() }.spec(map, args.seed)?;
            let started = Instant::now();
            let out = execute(map, &spec, &mut ())
                .with_context(|| format!("problem {index} ({}:{})", args.scen.display(), p.line))?;
            let seconds = started.elapsed().as_secs_f64();
            let length = out.path_length();
            let ratio = length.filter(|_| p.optimal > 0.0).map(|l| l / p.optimal);
            let equal = (planner == PlannerKind::Astar)
                .then(|| length.is_some_and(|l| (l - p.optimal).abs() <= 1e-7 * p.optimal.max(1.0)));
            let t = totals.entry(planner.name()).or_default();
            t.0 += usize::from(length.is_some());
            t.1 += 1;
            t.2 += ratio.unwrap_or(0.0);
            t.3 += usize::from(equal == Some(true));
            results.insert(
                planner.name(),
                Attempt {
                    solved: length.is_some(),
                    outcome: out.result.outcome_kind().name(),
                    length,
                    ratio,
                    equal,
                    shortcut_length: out.shortcut_length(),
                    iterations: out.result.iterations,
                    seconds,
                },
            );
        }
        let row = serde_json::json!({
            "problem": index,
            "line": p.line,
            "bucket": p.bucket,
            "map": p.map,
            "start_cell": p.start,
            "goal_cell": p.goal,
            "start": map.start,
            "goal": map.goal,
            "optimal": p.optimal,
            "results": results,
        });
        if args.json {
            println!("{}", serde_json::to_string(&row)?);
        } else {
            rows.push((p.clone(), results));
        }
    }
    if !args.json {
        print_table(&rows, &args.planners);
        println!();
        for (name, (solved, n, ratio_sum, equal)) in &totals {
            let mean = if *solved > 0 { ratio_sum / *solved as f64 } else { f64::NAN };
            let eq = if *name == PlannerKind::Astar.name() {
                format!(", equal to optimal {equal}/{n}")
            } else {
                String::new()
            };
            println!("{name}: solved {solved}/{n}, mean length / optimal {mean:.4}{eq}");
        }
    }
    Ok(EXIT_OK)
}

fn load(path: &Path, p: &ScenProblem, scen: &Path) -> anyhow::Result<Map> {
    let grid = rrtrace::map::import::read_movingai(path)
        .with_context(|| format!("{}:{}: the scenario's map `{}`", scen.display(), p.line, p.map))?;
    if [grid.grid.cols, grid.grid.rows] != p.size {
        return Err(InputError(format!(
            "{}:{}: the scenario says {} is {} x {}, the file is {} x {}",
            scen.display(),
            p.line,
            p.map,
            p.size[0],
            p.size[1],
            grid.grid.cols,
            grid.grid.rows
        ))
        .into());
    }
    // Any free cell will do for parsing; each problem's own are set and checked after.
    let text = grid.to_map_text(&first_free(&grid.grid), &first_free(&grid.grid));
    Ok(Map::parse(&text, &path.display().to_string())?)
}

/// The centre of the first free cell (a map with none has no problems to run either).
fn first_free(grid: &rrtrace::map::OccupancyGrid) -> Vec<f64> {
    let k = grid.blocked.iter().position(|b| !b).unwrap_or(0);
    grid.centre(k % grid.cols, k / grid.cols).to_vec()
}

/// Puts problem `p`'s start and goal in `map`, refusing cells that are not passable.
fn set_endpoints(map: &mut Map, p: &ScenProblem, scen: &Path) -> anyhow::Result<()> {
    let Some(grid) = map.grid.as_ref() else {
        return Err(InputError(format!("{}: not a grid map", p.map)).into());
    };
    let rows = grid.rows;
    for (what, [x, y]) in [("start", p.start), ("goal", p.goal)] {
        let (x, y) = (x as usize, y as usize);
        if x >= grid.cols || y >= rows || grid.is_blocked(x, rows - 1 - y) {
            return Err(InputError(format!(
                "{}:{}: the {what} cell ({x}, {y}) is {} on {}",
                scen.display(),
                p.line,
                if x >= grid.cols || y >= rows { "outside the map" } else { "not passable" },
                p.map
            ))
            .into());
        }
    }
    map.start = movingai_to_world(p.start[0], p.start[1], rows).to_vec();
    map.goal = movingai_to_world(p.goal[0], p.goal[1], rows).to_vec();
    Ok(())
}

fn print_table(rows: &[(ScenProblem, BTreeMap<&'static str, Attempt>)], planners: &[PlannerKind]) {
    let mut head = format!("{:>4} {:>6} {:>9} {:>9} {:>10}", "#", "bucket", "start", "goal", "optimal");
    for p in planners {
        head.push_str(&format!(" | {:>16} {:>10} {:>6}", format!("{} length", p.name()), "ratio", "equal"));
    }
    println!("{head}");
    for (i, (p, results)) in rows.iter().enumerate() {
        let cell = |c: [u32; 2]| format!("{},{}", c[0], c[1]);
        let mut line = format!("{i:>4} {:>6} {:>9} {:>9} {:>10.4}", p.bucket, cell(p.start), cell(p.goal), p.optimal);
        for planner in planners {
            let a = &results[planner.name()];
            let num = |x: Option<f64>, w: usize| x.map_or(format!("{:>w$}", "-"), |v| format!("{v:>w$.4}"));
            let eq = match a.equal {
                Some(true) => "yes",
                Some(false) => "NO",
                None => "",
            };
            line.push_str(&format!(" | {} {} {eq:>6}", num(a.length, 16), num(a.ratio, 10)));
        }
        println!("{line}");
    }
}
