//! `rrtrace analyze voronoi|region|edges`: measurements over recordings.

use super::{InputError, EXIT_OK};
use clap::{Args, Subcommand};
use rrtrace::analyze::edges::find_tunnels;
use rrtrace::analyze::region::{region_report, Rect};
use rrtrace::analyze::voronoi::{analyze_run, summarise, Selection};
use rrtrace::map::Map;
use rrtrace::read::McapEvents;
use rrtrace::scenario::{EdgeCheck, Scenario};
use std::path::PathBuf;

/// Arguments of `rrtrace analyze`.
#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    /// What to measure.
    #[command(subcommand)]
    pub what: AnalyzeCommand,
}

/// Analyses.
#[derive(Debug, Subcommand)]
pub enum AnalyzeCommand {
    /// Voronoi bias: the area share of the extended node's cell against a random node's,
    /// over one or many recordings (e.g. 20 seeds).
    Voronoi(VoronoiArgs),
    /// A region (narrow passage): samples, nearest selections, extensions and rejected edges
    /// inside it over time, and when the tree first entered it.
    Region(RegionArgs),
    /// Edge tunnelling: re-checks every accepted edge (tree, rewire, roadmap, shortcut) with
    /// the certified checker and lists each one that passes through an obstacle. Exit 1 when
    /// any does (a thin-wall regression check), 0 when none.
    Edges(EdgesArgs),
}

/// Arguments of `rrtrace analyze edges`.
#[derive(Debug, Args)]
#[command(
    after_help = "Example:\n  rrtrace plan --map maps/thin_wall.toml --edge-check discrete --edge-resolution 0.5 --step 2 --mcap t.mcap\n  rrtrace analyze edges t.mcap --json"
)]
pub struct EdgesArgs {
    /// Recording (`.mcap`).
    pub recording: PathBuf,
    /// One JSON object on stdout (`edges_checked`, `tunnels`).
    #[arg(long)]
    pub json: bool,
}

/// Runs `analyze edges`: exit 1 when an accepted edge passes through an obstacle.
pub fn run_edges(args: &EdgesArgs) -> anyhow::Result<u8> {
    let (mut reader, map) = open_with_map(&args.recording)?;
    let spec = rrtrace::run::RecordedChecks::of(reader.header())?;
    let scenario = Scenario::new(&map, EdgeCheck::Certified, None, spec.rotation_weight)?;
    let check_name = spec.edge_check.map_or("planner's own", |c| c.name());
    let report = find_tunnels(&scenario, reader.by_ref());
    if let Some(code) = super::inspect::partial_exit(reader) {
        return Ok(code);
    }
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "recording": args.recording.display().to_string(),
                "edge_check": spec.edge_check.map(|c| c.name()),
                "edge_resolution": spec.edge_resolution,
                "edges_checked": report.edges_checked,
                "tunnels": report.tunnels,
            })
        );
    } else {
        let how = match spec.edge_resolution {
            Some(r) => format!("{check_name} (resolution {r})"),
            None => check_name.to_string(),
        };
        println!(
            "{}: {} accepted edges re-checked with the certified checker (recorded with the {how} check): {} pass through an obstacle",
            args.recording.display(),
            report.edges_checked,
            report.tunnels.len()
        );
        if !report.tunnels.is_empty() {
            println!("  {:>9} {:>8} {:>7} {:>7} {:>8}  crossing", "iteration", "kind", "from", "to", "obstacle");
            for t in report.tunnels.iter().take(50) {
                let kind =
                    serde_json::to_value(t.kind).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default();
                let obstacle = t.obstacle.map_or("self".to_string(), |o| o.to_string());
                println!(
                    "  {:>9} {:>8} {:>7} {:>7} {:>8}  ({:.3}, {:.3})",
                    t.iteration, kind, t.from, t.to, obstacle, t.crossing[0], t.crossing[1]
                );
            }
            if report.tunnels.len() > 50 {
                println!("  ... and {} more (all of them with --json)", report.tunnels.len() - 50);
            }
        }
    }
    Ok(if report.tunnels.is_empty() { EXIT_OK } else { super::EXIT_FAILURE })
}

/// Arguments of `rrtrace analyze voronoi`.
#[derive(Debug, Args)]
#[command(after_help = "Example:\n  rrtrace analyze voronoi runs/seed*.mcap")]
pub struct VoronoiArgs {
    /// Recordings (`.mcap`); statistics are pooled over all of them.
    #[arg(required = true)]
    pub recordings: Vec<PathBuf>,
    /// Measure every K-th iteration only (the diagram is kept up to date as nodes arrive, so
    /// measuring every iteration is cheap).
    #[arg(long, default_value_t = 1)]
    pub every: u64,
    /// Also print one line per measured iteration.
    #[arg(long)]
    pub per_iteration: bool,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

fn open_with_map(path: &PathBuf) -> anyhow::Result<(McapEvents, Map)> {
    let reader = McapEvents::open_ahead(path)?;
    let map = Map::parse(&reader.header().map_source, &format!("{} (embedded map.toml)", path.display()))?;
    Ok((reader, map))
}

/// Runs `analyze voronoi`.
pub fn run_voronoi(args: &VoronoiArgs) -> anyhow::Result<u8> {
    if args.every == 0 {
        return Err(InputError("--every: must be at least 1".into()).into());
    }
    let mut all: Vec<Selection> = Vec::new();
    let mut per_run = Vec::new();
    for path in &args.recordings {
        let (mut reader, map) = open_with_map(path)?;
        let sel = analyze_run(super::output::ReadProgress::new(&mut reader, path), &map.bounds, args.every);
        reader.finish()?;
        let s = summarise(&sel);
        if args.per_iteration && !args.json {
            println!("{}:", path.display());
            println!("  {:>5} {:>5} {:>9} {:>9} {:>5} {:>8}", "iter", "nodes", "share", "1/n", "goal", "frontier");
            for x in &sel {
                println!(
                    "  {:>5} {:>5} {:>9.5} {:>9.5} {:>5} {:>8}",
                    x.iteration,
                    x.nodes,
                    x.share,
                    1.0 / x.nodes as f64,
                    if x.goal_biased { "yes" } else { "" },
                    if x.frontier { "yes" } else { "" }
                );
            }
        }
        per_run.push(serde_json::json!({"recording": path.display().to_string(), "summary": s}));
        all.extend(sel);
    }
    let s = summarise(&all);
    if args.json {
        println!("{}", serde_json::json!({"runs": per_run, "pooled": s}));
        return Ok(EXIT_OK);
    }
    println!(
        "Voronoi bias over {} recording(s), {} selections ({} from uniform samples)",
        args.recordings.len(),
        s.selections,
        s.uniform
    );
    println!("  mean area share of the extended node's cell   {:.5}", s.mean_share_uniform);
    println!("  claim's prediction (sum of squared shares)    {:.5}", s.mean_expected_if_proportional);
    println!("  mean share of a node picked at random (1/n)   {:.5}", s.mean_share_random_node);
    println!("  ratio extended / random                       {:.2}x", s.ratio_to_random);
    println!(
        "  extensions from frontier nodes                {:.1}% (frontier nodes are {:.1}% of the tree)",
        100.0 * s.frontier_selected,
        100.0 * s.frontier_nodes
    );
    println!("  extended cell larger than the median cell     {:.1}% (uniform choice: ~50%)", 100.0 * s.above_median);
    if let Some(g) = s.mean_share_goal_biased {
        println!("  goal-biased samples: mean share {g:.5} (the goal's nearest node, not area-driven)");
    }
    let verdict = if s.ratio_to_random > 1.5
        && (s.mean_share_uniform / s.mean_expected_if_proportional - 1.0).abs() < 0.25
    {
        "supports the claim: extended nodes have far larger cells than random ones, as much larger as area-proportional choice predicts"
    } else if s.ratio_to_random > 1.0 {
        "partly supports the claim: extended cells are larger than random, but not by what area-proportional choice predicts"
    } else {
        "does not support the claim"
    };
    println!("  verdict: {verdict}");
    Ok(EXIT_OK)
}

/// Arguments of `rrtrace analyze region`.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  rrtrace analyze region corridor.mcap --rect 4.6,3.5,5.4,6.5 --window 100\n  rrtrace analyze region out/slot --rect 4.86,4,5.14,6   (every recording bench --record wrote, pooled)"
)]
pub struct RegionArgs {
    /// Recordings (`.mcap`), or directories of them (`bench --record DIR`); with more than
    /// one, the counts are pooled and each run gets a line.
    #[arg(required = true)]
    pub recordings: Vec<PathBuf>,
    /// The region: `x0,y0,x1,y1`.
    #[arg(long)]
    pub rect: String,
    /// Iterations per row of the over-time table.
    #[arg(long, default_value_t = 100)]
    pub window: u64,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Parses `x0,y0,x1,y1`.
pub fn parse_rect(s: &str) -> Result<Rect, InputError> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| InputError(format!("--rect: expected four numbers x0,y0,x1,y1, got {s:?}")))?;
    if v.len() != 4 || v.iter().any(|x| !x.is_finite()) {
        return Err(InputError(format!("--rect: expected four finite numbers x0,y0,x1,y1, got {s:?}")));
    }
    if v[0] >= v[2] || v[1] >= v[3] {
        return Err(InputError(format!("--rect: need x0 < x1 and y0 < y1, got {s:?}")));
    }
    Ok(Rect { min: [v[0], v[1]], max: [v[2], v[3]] })
}

/// The over-time table's rows of `analyze region`.
fn print_windows(windows: &[rrtrace::analyze::region::RegionCounts]) {
    for w in windows {
        println!(
            "  {:>13} {:>8} {:>8} {:>10} {:>9}",
            format!("{}-{}", w.from, w.to),
            w.samples,
            w.nearest,
            w.extensions,
            w.rejected
        );
    }
}

/// `analyze region` over many runs: one line each, then the pooled counts.
fn print_pooled(
    args: &RegionArgs,
    files: &[PathBuf],
    reports: &[rrtrace::analyze::region::RegionReport],
) -> anyhow::Result<u8> {
    let pooled = rrtrace::analyze::region::pool(reports);
    if args.json {
        let runs: Vec<serde_json::Value> = files
            .iter()
            .zip(reports)
            .map(|(f, r)| serde_json::json!({"recording": f.display().to_string(), "report": r}))
            .collect();
        println!("{}", serde_json::to_string(&serde_json::json!({"runs": runs, "pooled": pooled}))?);
        return Ok(EXIT_OK);
    }
    let rect = pooled.rect.unwrap_or(Rect { min: [0.0; 2], max: [0.0; 2] });
    println!(
        "region [{}, {}] x [{}, {}] ({:.2}% of the bounds) over {} runs",
        rect.min[0],
        rect.max[0],
        rect.min[1],
        rect.max[1],
        100.0 * pooled.area_fraction,
        pooled.runs
    );
    println!(
        "  {:>8} {:>10} {:>9} {:>8} {:>10} {:>9}  recording",
        "entered", "iterations", "samples", "nearest", "extensions", "rejected"
    );
    for (f, r) in files.iter().zip(reports) {
        let t = &r.total;
        println!(
            "  {:>8} {:>10} {:>9} {:>8} {:>10} {:>9}  {}",
            r.first_entered.map_or("never".to_string(), |i| i.to_string()),
            t.to,
            t.samples,
            t.nearest,
            t.extensions,
            t.rejected,
            f.display()
        );
    }
    let t = &pooled.total;
    println!(
        "  pooled: samples inside {} of {} ({:.2}%; uniform sampling puts {:.2}% there); nearest {}, extensions {}, rejected {}",
        t.samples,
        pooled.samples_total,
        if pooled.samples_total == 0 { 0.0 } else { 100.0 * t.samples as f64 / pooled.samples_total as f64 },
        100.0 * pooled.area_fraction,
        t.nearest,
        t.extensions,
        t.rejected
    );
    println!(
        "  the tree entered it in {} of {} runs{}",
        pooled.entered,
        pooled.runs,
        match (pooled.first_entered_median, pooled.first_entered_min, pooled.first_entered_max) {
            (Some(m), Some(lo), Some(hi)) => format!(", first at iteration {m} (median; {lo} to {hi})"),
            _ => String::new(),
        }
    );
    println!(
        "  {:>13} {:>8} {:>8} {:>10} {:>9}  (summed over the runs still going)",
        "iterations", "samples", "nearest", "extensions", "rejected"
    );
    print_windows(&pooled.windows);
    Ok(EXIT_OK)
}

/// Runs `analyze region`.
pub fn run_region(args: &RegionArgs) -> anyhow::Result<u8> {
    let rect = parse_rect(&args.rect)?;
    if args.window == 0 {
        return Err(InputError("--window: must be at least 1".into()).into());
    }
    let files = super::compare::expand(&args.recordings)?;
    let mut reports = Vec::with_capacity(files.len());
    let mut hash: Option<(String, &PathBuf)> = None;
    for path in &files {
        let (mut reader, map) = open_with_map(path)?;
        let h = reader.header().map_hash.clone();
        match &hash {
            Some((first, name)) if *first != h => {
                return Err(InputError(format!(
                    "{}: recorded on another map than {}: pool runs of one map",
                    path.display(),
                    name.display()
                ))
                .into())
            }
            None => hash = Some((h, path)),
            _ => {}
        }
        let rep = region_report(super::output::ReadProgress::new(&mut reader, path), rect, &map.bounds, args.window);
        reader.finish()?;
        reports.push(rep);
    }
    if files.len() > 1 {
        return print_pooled(args, &files, &reports);
    }
    let rep = reports.remove(0);
    let recording = &files[0];
    if args.json {
        println!("{}", serde_json::to_string(&rep)?);
        return Ok(EXIT_OK);
    }
    let t = &rep.total;
    println!(
        "region [{}, {}] x [{}, {}] ({:.2}% of the bounds) in {}",
        rect.min[0],
        rect.max[0],
        rect.min[1],
        rect.max[1],
        100.0 * rep.area_fraction,
        recording.display()
    );
    println!(
        "  samples inside {} of {} ({:.2}%; uniform sampling puts {:.2}% there)",
        t.samples,
        rep.samples_total,
        if rep.samples_total == 0 { 0.0 } else { 100.0 * t.samples as f64 / rep.samples_total as f64 },
        100.0 * rep.area_fraction
    );
    println!(
        "  nearest selections of a node inside {}, extensions inside {}, rejected edges crossing it {}",
        t.nearest, t.extensions, t.rejected
    );
    println!(
        "  tree first entered it at {}",
        rep.first_entered.map_or("never".to_string(), |i| format!("iteration {i}"))
    );
    println!("  {:>13} {:>8} {:>8} {:>10} {:>9}", "iterations", "samples", "nearest", "extensions", "rejected");
    print_windows(&rep.windows);
    Ok(EXIT_OK)
}
