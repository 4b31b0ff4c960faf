//! `rrtrace bench --perf`: the scale table. Each run is one `rrtrace plan --explore` in a
//! child process of this same binary (so peak memory is that run's alone): no sink, the
//! MCAP sink, the `.rrd` sink, at each size. Each cell is run `--perf-repeat` times, the
//! sinks taking turns, and reports its fastest run. Printed: nodes per second, the time
//! ratio to the unrecorded run, bytes per event and peak resident memory.

use super::InputError;
use anyhow::Context;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

/// Which sink a cell of the table records to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PerfSink {
    /// Unrecorded (events counted only).
    None,
    /// The MCAP log (protobuf messages, the default).
    Mcap,
    /// The MCAP log with JSON messages.
    #[serde(rename = "mcap-json")]
    McapJson,
    /// The Rerun `.rrd` view.
    Rrd,
    /// Both files at once (MCAP and `.rrd`), as `plan --mcap A --rrd B` writes them.
    Both,
}

impl PerfSink {
    /// The name in the table (as on the command line).
    fn name(self) -> &'static str {
        match self {
            PerfSink::None => "none",
            PerfSink::Mcap => "mcap",
            PerfSink::McapJson => "mcap-json",
            PerfSink::Rrd => "rrd",
            PerfSink::Both => "both",
        }
    }
}

/// One cell of the table: a sink at a size, its fastest of `runs`.
#[derive(Debug, serde::Serialize)]
struct Cell {
    iterations: u64,
    sink: PerfSink,
    nodes: u64,
    events: u64,
    /// Wall time of the fastest child process: planning, recording and finishing the file.
    wall_s: f64,
    /// Every run's wall time, in the order they ran.
    runs_s: Vec<f64>,
    /// The fastest run's own planner clock (recording included, file finishing not).
    planning_s: f64,
    nodes_per_s: f64,
    /// `wall_s` over the unrecorded cell's at the same size.
    ratio_to_unrecorded: Option<f64>,
    file_bytes: Option<u64>,
    bytes_per_event: Option<f64>,
    /// The largest peak resident memory of the runs.
    peak_rss_mb: Option<f64>,
}

/// One child run's measurements.
struct Run {
    wall_s: f64,
    planning_s: f64,
    nodes: u64,
    events: u64,
    file_bytes: Option<u64>,
    peak_rss_mb: Option<f64>,
}

/// Runs `plan --explore` for `n` iterations recording to `sink` in a child process.
fn run_once(exe: &Path, dir: &Path, map: &Path, n: u64, sink: PerfSink) -> anyhow::Result<Run> {
    let (mcap, rrd) = (dir.join(format!("perf_{n}.mcap")), dir.join(format!("perf_{n}.rrd")));
    let mut cmd = Command::new(exe);
    cmd.args(["plan", "--explore", "--json", "--seed", "0", "--max-iter", &n.to_string(), "--map"]).arg(map);
    if matches!(sink, PerfSink::Mcap | PerfSink::McapJson | PerfSink::Both) {
        cmd.arg("--mcap").arg(&mcap);
    }
    if sink == PerfSink::McapJson {
        cmd.args(["--mcap-encoding", "json"]);
    }
    if matches!(sink, PerfSink::Rrd | PerfSink::Both) {
        cmd.arg("--rrd").arg(&rrd);
    }
    let t0 = Instant::now();
    let out = cmd.output().with_context(|| format!("running {}", exe.display()))?;
    let wall_s = t0.elapsed().as_secs_f64();
    if !out.status.success() && out.status.code() != Some(3) {
        anyhow::bail!("plan --max-iter {n} ({sink:?}) failed: {}", String::from_utf8_lossy(&out.stderr).trim());
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).context("reading plan --json output")?;
    // Bytes of every file the run wrote.
    let file_bytes =
        [&mcap, &rrd].into_iter().filter_map(|f| std::fs::metadata(f).ok().map(|m| m.len())).reduce(|a, b| a + b);
    let _ = std::fs::remove_file(&mcap);
    let _ = std::fs::remove_file(&rrd);
    Ok(Run {
        wall_s,
        planning_s: v["planning_s"].as_f64().unwrap_or(f64::NAN),
        nodes: v["nodes"].as_u64().unwrap_or(0),
        events: v["events"].as_object().map_or(0, |m| m.values().filter_map(|x| x.as_u64()).sum()),
        file_bytes,
        peak_rss_mb: v["peak_rss_bytes"].as_u64().map(|b| b as f64 / 1e6),
    })
}

/// Runs the table for `map` at each size in `sizes` with each of `sinks`, `repeat` runs per
/// cell in turns; prints it (or JSON).
pub fn run(map: &Path, sizes: &[u64], sinks: &[PerfSink], repeat: u32, json: bool) -> anyhow::Result<u8> {
    if sizes.is_empty() || sizes.contains(&0) {
        return Err(InputError("--perf-sizes: give one or more iteration counts > 0".into()).into());
    }
    let exe = std::env::current_exe().context("finding this rrtrace binary")?;
    let dir = tempfile_dir()?;
    let mut cells: Vec<Cell> = Vec::new();
    if !json {
        println!(
            "{:>10} {:>9} {:>9} {:>9} {:>8} {:>10} {:>7} {:>9} {:>8} {:>8}",
            "iterations", "sink", "nodes", "events", "wall s", "nodes/s", "ratio", "MB", "B/event", "peak MB"
        );
    }
    for &n in sizes {
        // Per sink: its runs so far.
        let mut runs: Vec<Vec<Run>> = sinks.iter().map(|_| Vec::new()).collect();
        for _ in 0..repeat.max(1) {
            for (&sink, done) in sinks.iter().zip(runs.iter_mut()) {
                done.push(run_once(&exe, &dir, map, n, sink)?);
            }
        }
        let fastest = |r: &[Run]| r.iter().map(|x| x.wall_s).fold(f64::INFINITY, f64::min);
        let unrecorded = sinks.iter().position(|&s| s == PerfSink::None).map(|i| fastest(&runs[i]));
        for (&sink, done) in sinks.iter().zip(&runs) {
            let wall_s = fastest(done);
            let Some(best) = done.iter().find(|r| r.wall_s == wall_s) else {
                continue;
            };
            let cell = Cell {
                iterations: n,
                sink,
                nodes: best.nodes,
                events: best.events,
                wall_s,
                runs_s: done.iter().map(|r| r.wall_s).collect(),
                planning_s: best.planning_s,
                nodes_per_s: best.nodes as f64 / wall_s,
                ratio_to_unrecorded: unrecorded.map(|u| wall_s / u),
                file_bytes: best.file_bytes,
                bytes_per_event: best.file_bytes.map(|b| b as f64 / best.events.max(1) as f64),
                peak_rss_mb: done.iter().filter_map(|r| r.peak_rss_mb).reduce(f64::max),
            };
            if !json {
                let opt = |x: Option<f64>, p: usize| x.map_or("-".to_string(), |x| format!("{x:.p$}"));
                println!(
                    "{:>10} {:>9} {:>9} {:>9} {:>8.3} {:>10.0} {:>7} {:>9} {:>8} {:>8}",
                    cell.iterations,
                    cell.sink.name(),
                    cell.nodes,
                    cell.events,
                    cell.wall_s,
                    cell.nodes_per_s,
                    opt(cell.ratio_to_unrecorded, 2),
                    opt(cell.file_bytes.map(|b| b as f64 / 1e6), 1),
                    opt(cell.bytes_per_event, 1),
                    opt(cell.peak_rss_mb, 0),
                );
            }
            cells.push(cell);
        }
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&cells)?);
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(super::EXIT_OK)
}

fn tempfile_dir() -> anyhow::Result<std::path::PathBuf> {
    let dir = std::env::temp_dir().join(format!("rrtrace-perf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    Ok(dir)
}

/// This process's peak resident memory in bytes (Linux: `VmHWM` of `/proc/self/status`).
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}
