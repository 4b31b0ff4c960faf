//! `rrtrace compare`: why some seeds fail. Two groups of recordings of one map side by side
//! (by default one set split into its failing and its succeeding runs).

use super::{InputError, EXIT_OK};
use anyhow::Context;
use clap::Args;
use rrtrace::analyze::compare::{closest_curve, DEFAULT_CELLS};
use rrtrace::analyze::compare::{
    compare, decades, fold_run, split_by_outcome, CellGrid, Comparison, RunFigures, Spread,
};
use rrtrace::map::Map;
use rrtrace::read::McapEvents;
use std::io::IsTerminal;
use std::path::PathBuf;

/// Arguments of `rrtrace compare`.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  rrtrace bench --map maps/slot.toml --seeds 0..40 --record out/slot\n  rrtrace compare out/slot --picture out/slot_compare.svg\n  rrtrace compare out/uniform --against out/bridge --labels uniform,bridge --rect 9,4.86,11,5.14"
)]
pub struct CompareArgs {
    /// Recordings (`.mcap`), or directories of them (every `.mcap` inside, by name). Without
    /// `--against`, split into the failing runs and the succeeding ones.
    #[arg(required = true)]
    pub recordings: Vec<PathBuf>,
    /// A second group to compare the first with (files or directories), instead of splitting
    /// the first by outcome.
    #[arg(long, num_args = 1.., value_name = "RECORDING")]
    pub against: Vec<PathBuf>,
    /// Names of the two groups (default `failing,succeeding`, or `first,second` with `--against`).
    #[arg(long, value_name = "A,B")]
    pub labels: Option<String>,
    /// The region whose first entry is reported, `x0,y0,x1,y1` (default: the 3 x 3 grid cells
    /// around where the first group's rejected edges concentrate).
    #[arg(long)]
    pub rect: Option<String>,
    /// Grid cells across the map for the densities (1 to 400).
    #[arg(long, default_value_t = DEFAULT_CELLS as u64, value_parser = clap::value_parser!(u64).range(1..=400))]
    pub cells: u64,
    /// Write the picture here (`.svg` or `.png`): the density difference with its colour scale,
    /// the region, and the closest approach to the goal over iterations.
    #[arg(long, value_name = "FILE")]
    pub picture: Option<PathBuf>,
    /// One JSON object on stdout (every figure, every run).
    #[arg(long)]
    pub json: bool,
}

/// The `.mcap` files `paths` name: files as given, directories' `.mcap` files sorted by name.
pub fn expand(paths: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut inside: Vec<PathBuf> = std::fs::read_dir(p)
                .with_context(|| format!("reading directory {}", p.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.extension().is_some_and(|x| x == "mcap"))
                .collect();
            inside.sort_by_key(|f| natural_key(f));
            if inside.is_empty() {
                return Err(InputError(format!("{}: no .mcap recordings in this directory", p.display())).into());
            }
            out.extend(inside);
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

/// A file name as text and numbers, so that `seed2` sorts before `seed10`.
fn natural_key(path: &std::path::Path) -> Vec<(String, u64)> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let mut out = Vec::new();
    let (mut text, mut digits) = (String::new(), String::new());
    for ch in name.chars() {
        if ch.is_ascii_digit() {
            digits.push(ch);
        } else {
            if !digits.is_empty() {
                out.push((std::mem::take(&mut text), digits.parse().unwrap_or(u64::MAX)));
                digits.clear();
            }
            text.push(ch);
        }
    }
    out.push((text, digits.parse().unwrap_or(0)));
    out
}

/// Reads and folds every file, checking they share one map (the first file's).
fn fold_all(
    files: &[PathBuf],
    map: &mut Option<(Map, String, PathBuf)>,
    cells: usize,
    rect: Option<rrtrace::analyze::region::Rect>,
    bar: Option<&indicatif::ProgressBar>,
) -> anyhow::Result<Vec<RunFigures>> {
    let mut runs = Vec::with_capacity(files.len());
    for f in files {
        let mut reader = McapEvents::open_ahead(f)?;
        let header = reader.header().clone();
        match map {
            None => {
                let m = Map::parse(&header.map_source, &format!("{} (embedded map.toml)", f.display()))?;
                *map = Some((m, header.map_hash.clone(), f.clone()));
            }
            Some((_, hash, first)) if *hash != header.map_hash => {
                return Err(InputError(format!(
                    "{}: recorded on another map than {} (map hash {} against {hash}): compare runs of one map",
                    f.display(),
                    first.display(),
                    header.map_hash
                ))
                .into());
            }
            Some(_) => {}
        }
        let Some((m, _, _)) = map.as_ref() else { unreachable!("set above") };
        let grid = CellGrid::new(m.bounds, cells);
        let name = f.display().to_string();
        let figures = fold_run(&name, header.seed, m, &grid, rect, reader.by_ref());
        reader.finish().with_context(|| format!("reading {}", f.display()))?;
        runs.push(figures);
        if let Some(b) = bar {
            b.inc(1);
        }
    }
    Ok(runs)
}

/// Runs `compare`.
pub fn run(args: &CompareArgs) -> anyhow::Result<u8> {
    let rect = args.rect.as_deref().map(super::analyze::parse_rect).transpose()?;
    if let Some(p) = &args.picture {
        let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        if ext != "svg" && ext != "png" {
            return Err(InputError(format!("--picture {}: use a .svg or .png file", p.display())).into());
        }
    }
    let first = expand(&args.recordings)?;
    let second = expand(&args.against)?;
    let split = second.is_empty();
    let labels: Vec<String> = match &args.labels {
        Some(l) => {
            let v: Vec<String> = l.split(',').map(|s| s.trim().to_string()).collect();
            if v.len() != 2 || v.iter().any(|s| s.is_empty()) {
                return Err(InputError(format!("--labels: expected two names A,B, got {l:?}")).into());
            }
            v
        }
        None if split => vec!["failing".into(), "succeeding".into()],
        None => vec!["first".into(), "second".into()],
    };
    let total = (first.len() + second.len()) as u64;
    let bar = (std::io::stderr().is_terminal() && total > 1).then(|| {
        let b = indicatif::ProgressBar::new(total);
        b.set_message("reading recordings");
        b
    });
    let cells = args.cells as usize;
    let mut map = None;
    let a = fold_all(&first, &mut map, cells, rect, bar.as_ref())?;
    let b = fold_all(&second, &mut map, cells, rect, bar.as_ref())?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let Some((map, _, _)) = map else { return Err(InputError("no recordings given".into()).into()) };
    let groups = if split { split_by_outcome(a) } else { [a, b] };
    let grid = CellGrid::new(map.bounds, cells);
    let c = compare(&map, grid, [&labels[0], &labels[1]], groups, rect);
    if let Some(path) = &args.picture {
        rrtrace::render::write_picture(&rrtrace::render::compare::draw(&map, &c), path)?;
    }
    if args.json {
        println!("{}", serde_json::to_string(&c)?);
    } else {
        print_text(&c, split);
        if let Some(p) = &args.picture {
            println!("wrote {}", p.display());
        }
    }
    Ok(EXIT_OK)
}

fn spread(s: &Option<Spread>, digits: usize) -> String {
    match s {
        Some(s) => format!("{:.d$} [{:.d$}, {:.d$}] n={}", s.median, s.q1, s.q3, s.n, d = digits),
        None => "-".into(),
    }
}

fn outcomes(g: &rrtrace::analyze::compare::GroupFigures) -> String {
    let v: Vec<String> = g.outcomes.iter().map(|(k, n)| format!("{k} {n}")).collect();
    if v.is_empty() {
        "no runs".into()
    } else {
        v.join(", ")
    }
}

fn print_text(c: &Comparison, split: bool) {
    let [g0, g1] = &c.groups;
    println!(
        "compare on {}: {} {} runs ({}) against {} {} runs ({})",
        c.map,
        g0.runs,
        g0.label,
        outcomes(g0),
        g1.runs,
        g1.label,
        outcomes(g1)
    );
    if split && (g0.runs == 0 || g1.runs == 0) {
        println!("  every run is {}: nothing to set them against", if g0.runs == 0 { "solved" } else { "unsolved" });
    }
    let w = 34;
    let col = |s: String| format!("{s:<w$}");
    println!("\n  {:<34} {} {}", "median [quartiles] n=runs", col(g0.label.clone()), g1.label);
    let row = |name: &str, a: &Option<Spread>, b: &Option<Spread>, d: usize| {
        println!("  {name:<34} {} {}", col(spread(a, d)), spread(b, d));
    };
    row("iterations", &g0.iterations, &g1.iterations, 0);
    row("nodes", &g0.nodes, &g1.nodes, 0);
    row("nodes per iteration", &g0.nodes_per_iteration, &g1.nodes_per_iteration, 3);
    row(
        "rejected edges per 1000 iterations",
        &g0.rejections_per_1000_iterations,
        &g1.rejections_per_1000_iterations,
        1,
    );
    row("deepest node (edges)", &g0.max_depth, &g1.max_depth, 0);
    row("mean node depth", &g0.mean_depth, &g1.mean_depth, 1);
    row("closest approach to the goal", &g0.final_closest, &g1.final_closest, 3);
    if let Some(r) = &c.region {
        println!(
            "\n  region [{:.2}, {:.2}] x [{:.2}, {:.2}] ({}): first entry of the tree",
            r.rect.min[0], r.rect.max[0], r.rect.min[1], r.rect.max[1], r.chosen
        );
        for g in [g0, g1] {
            let e = &g.entry;
            println!(
                "    {:<12} entered in {}/{} runs{}",
                g.label,
                e.entered,
                e.runs,
                e.iteration.as_ref().map_or(String::new(), |s| format!(", at iteration {}", spread(&Some(*s), 0)))
            );
        }
    }
    println!(
        "\n  rejected edges per obstacle (mean per 1000 iterations; share of the group's rejections; {} n={} / {} n={}):",
        g0.label, g0.runs, g1.label, g1.runs
    );
    for o in c.obstacles.iter().take(10) {
        let name = o.obstacle.map_or("-".to_string(), |i| format!("#{i}"));
        let cell = |k: usize| format!("{:8.1} ({:4.1}%)", o.groups[k].per_1000_iterations, 100.0 * o.groups[k].share);
        println!("    {name:>4} {:<44} {}   {}", o.description, cell(0), cell(1));
    }
    if c.obstacles.len() > 10 {
        println!("    ... {} more obstacles (--json lists them all)", c.obstacles.len() - 10);
    }
    println!("\n  closest approach to the goal (median distance over the group; runs still planning):");
    let max_it = c.runs.iter().flatten().map(|r| r.iterations).max().unwrap_or(0);
    let at = decades(max_it.max(1));
    let curves = [closest_curve(&c.runs[0], &at), closest_curve(&c.runs[1], &at)];
    println!("    {:>10} {:>22} {:>22}", "iteration", g0.label, g1.label);
    for it in &at {
        let cell = |k: usize| {
            curves[k]
                .iter()
                .find(|p| p.iteration == *it)
                .map_or("-".to_string(), |p| format!("{:.3} ({} running)", p.median, p.running))
        };
        println!("    {it:>10} {:>22} {:>22}", cell(0), cell(1));
    }
    let hot = |cells: &[rrtrace::analyze::compare::HotCell]| -> String {
        let v: Vec<String> = cells
            .iter()
            .map(|h| {
                format!(
                    "[{:.2}, {:.2}] x [{:.2}, {:.2}] ({:+.4})",
                    h.rect.min[0], h.rect.max[0], h.rect.min[1], h.rect.max[1], h.difference
                )
            })
            .collect();
        if v.is_empty() {
            "none".into()
        } else {
            v.join(", ")
        }
    };
    println!(
        "\n  where the trees went ({} - {}, nodes per iteration per cell on a {} x {} grid; the scale's end is {:.4}):",
        g0.label, g1.label, c.grid.cols, c.grid.rows, c.density_difference_max
    );
    println!("    more {}: {}", g0.label, hot(&c.first_group_excess));
    println!("    more {}: {}", g1.label, hot(&c.second_group_excess));
}
