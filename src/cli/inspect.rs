//! `rrtrace inspect`, `rrtrace diff`, `rrtrace verify`: questions answered from recordings.

use super::plan::load_map_text;
use super::{EXIT_FAILURE, EXIT_OK};
use clap::Args;
use rrtrace::analyze::{diff, event_line, iteration_events, node_life, summarise, Diff};
use rrtrace::event::Event;
use rrtrace::read::{read_mcap, Recording};
use rrtrace::run::{execute, RunSpec};
use rrtrace::sink::VecSink;
use std::path::PathBuf;

/// Arguments of `rrtrace inspect`.
#[derive(Debug, Args)]
pub struct InspectArgs {
    /// Recording (`.mcap`).
    pub recording: PathBuf,
    /// Print every event of this iteration, in order.
    #[arg(long)]
    pub iter: Option<u64>,
    /// Print this node's life: when and from which node it was added, children, nearest
    /// selections, rejected edges, whether it is on the final path.
    #[arg(long)]
    pub node: Option<u32>,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `inspect`.
pub fn inspect(args: &InspectArgs) -> anyhow::Result<u8> {
    let rec = read_mcap(&args.recording)?;
    if let Some(n) = args.iter {
        let events = iteration_events(&rec, n);
        if args.json {
            let list: Vec<serde_json::Value> = events
                .iter()
                .map(|e| {
                    let payload: Option<serde_json::Value> =
                        e.payload_json().ok().and_then(|v| serde_json::from_slice(&v).ok());
                    serde_json::json!({"kind": e.kind().name(), "event": payload})
                })
                .collect();
            println!("{}", serde_json::json!({"iteration": n, "events": list}));
        } else {
            println!("iteration {n}: {} events", events.len());
            for (i, e) in events.iter().enumerate() {
                println!("  {}", event_line(i, e));
            }
        }
        return Ok(EXIT_OK);
    }
    if let Some(id) = args.node {
        let Some(life) = node_life(&rec, id) else {
            return Err(
                super::InputError(format!("{}: no node {id} in this recording", args.recording.display())).into()
            );
        };
        if args.json {
            println!("{}", serde_json::to_string(&life)?);
        } else {
            let parent = life.parent.map_or("none (root)".to_string(), |p| p.to_string());
            println!(
                "node {id}: added at iteration {} from parent {parent}, state {:?}, cost {:.4}",
                life.added_at, life.state, life.cost
            );
            println!("  on the final path: {}", if life.on_path { "yes" } else { "no" });
            println!("  children ({}): {:?}", life.children.len(), life.children);
            println!("  nearest node in {} iterations: {:?}", life.nearest_in.len(), life.nearest_in);
            println!("  rejected edges from it ({}): {:?}", life.rejected.len(), life.rejected);
        }
        return Ok(EXIT_OK);
    }
    let s = summarise(&rec);
    if args.json {
        println!("{}", serde_json::to_string(&s)?);
        return Ok(EXIT_OK);
    }
    let h = &s.header;
    println!("recording {}", args.recording.display());
    println!("  map        {} (hash {})", h.map_name, h.map_hash);
    println!("  planner    {} on {}, rng {} seed {}", h.planner, h.space, h.rng, h.seed);
    println!("  params     {}", h.params);
    println!(
        "  written by rrtrace {} (format {}), command: {}",
        h.rrtrace_version,
        h.format_version,
        h.command_line.join(" ")
    );
    println!("  outcome    {}", s.outcome.map_or("none recorded (run cut short)", |o| o.name()));
    println!(
        "  iterations {}, nodes {}, first solution at {}",
        s.iterations,
        s.nodes,
        s.first_solution_iteration.map_or("-".into(), |i| i.to_string())
    );
    println!("  rejection rate {:.1}% of steps", s.rejection_rate * 100.0);
    if let Some(l) = s.path_length {
        println!(
            "  path length {l:.4}, after shortcutting {}",
            s.shortcut_length.map_or("-".into(), |l| format!("{l:.4}"))
        );
    }
    println!("  events:");
    for (k, n) in &s.counts {
        println!("    {k:<18} {n}");
    }
    Ok(EXIT_OK)
}

/// Arguments of `rrtrace diff`.
#[derive(Debug, Args)]
pub struct DiffArgs {
    /// First recording.
    pub a: PathBuf,
    /// Second recording.
    pub b: PathBuf,
    /// Events of context around the first divergence.
    #[arg(long, default_value_t = 3)]
    pub context: usize,
}

fn print_diff(d: &Diff, a: &Recording, b: &Recording, context: usize, names: (&str, &str)) {
    for (field, x, y) in &d.inputs {
        println!("input {field}: {x} | {y}");
    }
    match d.first_divergence {
        None => println!("events: identical ({} events)", d.lengths.0),
        Some(i) => {
            println!("events: first divergence at event #{i} ({} vs {} events)", d.lengths.0, d.lengths.1);
            for k in i.saturating_sub(context)..(i + context + 1) {
                let (x, y) = (a.events.get(k), b.events.get(k));
                if x.is_none() && y.is_none() {
                    break;
                }
                let mark = if x == y { " " } else { "!" };
                println!("{mark} {}: {}", names.0, x.map_or("<end>".into(), |e| event_line(k, e)));
                if x != y {
                    println!("{mark} {}: {}", names.1, y.map_or("<end>".into(), |e| event_line(k, e)));
                }
            }
        }
    }
}

/// Runs `diff`: exit 0 identical, 1 different.
pub fn run_diff(args: &DiffArgs) -> anyhow::Result<u8> {
    let (a, b) = (read_mcap(&args.a)?, read_mcap(&args.b)?);
    let d = diff(&a, &b);
    print_diff(&d, &a, &b, args.context, ("A", "B"));
    Ok(if d.is_identical() { EXIT_OK } else { EXIT_FAILURE })
}

/// Arguments of `rrtrace verify`.
#[derive(Debug, Args)]
pub struct VerifyArgs {
    /// Recording to re-run from its embedded inputs (map, parameters, seed, rng).
    pub recording: PathBuf,
}

/// Runs `verify`: exit 0 when the embedded inputs reproduce the recorded events, 1 otherwise.
pub fn run_verify(args: &VerifyArgs) -> anyhow::Result<u8> {
    let rec = read_mcap(&args.recording)?;
    let (map, world) =
        load_map_text(&rec.header.map_source, &format!("{} (embedded map.toml)", args.recording.display()))?;
    let mut spec = RunSpec::from_header(&rec.header)?;
    let timed = spec.params.time_limit.is_some();
    if timed {
        // A wall-clock budget stops at a machine-dependent iteration: replay to the recorded one.
        spec.params.time_limit = None;
        if let Some(rrtrace::event::Event::Finished(f)) =
            rec.events.iter().find(|e| matches!(e, rrtrace::event::Event::Finished(_)))
        {
            spec.params.max_iter = f.iteration.max(1);
        }
    }
    let mut sink = VecSink::default();
    execute(&map, &world, &spec, &mut sink)?;
    let mut events: Vec<Event<Vec<f64>>> = sink.0.iter().map(|e| e.to_recorded()).collect();
    if timed {
        // The replay ran without the clock: its recorded budget parameters and the outcome
        // (time budget) are the two things it cannot reproduce; take them from the recording.
        for e in &mut events {
            match e {
                Event::RunStarted(r) => {
                    if let Some(Event::RunStarted(orig)) = rec.events.first() {
                        r.params = orig.params.clone();
                    }
                }
                Event::Finished(f) => {
                    if let Some(Event::Finished(orig)) = rec.events.iter().find(|e| matches!(e, Event::Finished(_))) {
                        f.outcome = orig.outcome;
                    }
                }
                _ => {}
            }
        }
        println!("(wall-clock budget: replayed to the recorded last iteration without the clock)");
    }
    let replay = Recording { header: rec.header.clone(), events };
    let d = diff(&rec, &replay);
    if d.first_divergence.is_none() {
        println!(
            "verified: {} events reproduced from the embedded inputs (rrtrace {}, {} seed {})",
            rec.events.len(),
            rec.header.rrtrace_version,
            rec.header.rng,
            rec.header.seed
        );
        return Ok(EXIT_OK);
    }
    println!("NOT reproduced: re-running the embedded inputs gives different events");
    print_diff(&d, &rec, &replay, 3, ("recorded", "replayed"));
    Ok(EXIT_FAILURE)
}

/// Arguments of `rrtrace convert`.
#[derive(Debug, Args)]
pub struct ConvertArgs {
    /// Recording (`.mcap`).
    pub recording: PathBuf,
    /// Write the Rerun view here (equal in content to what `plan --rrd` writes).
    #[arg(long)]
    pub rrd: PathBuf,
}

/// Runs `convert`: the .rrd view of any MCAP recording, from its events and embedded map.
#[cfg(feature = "rrd")]
pub fn run_convert(args: &ConvertArgs) -> anyhow::Result<u8> {
    use anyhow::Context;
    use rrtrace::sink::{EventSink, RecordingSink, RrdSink};
    let rec = read_mcap(&args.recording)?;
    let map =
        rrtrace::map::Map::parse(&rec.header.map_source, &format!("{} (embedded map.toml)", args.recording.display()))?;
    let mut sink = RrdSink::create(&args.rrd, &rec.header, &map).context("cannot create the recording")?;
    for e in &rec.events {
        sink.record(e);
    }
    sink.finish().context("finishing the .rrd recording")?;
    println!("wrote {} ({} events)", args.rrd.display(), rec.events.len());
    Ok(EXIT_OK)
}

/// Without the `rrd` feature there is no .rrd writer.
#[cfg(not(feature = "rrd"))]
pub fn run_convert(_args: &ConvertArgs) -> anyhow::Result<u8> {
    Err(super::InputError("convert: this build has no .rrd support (built without the `rrd` feature)".into()).into())
}
