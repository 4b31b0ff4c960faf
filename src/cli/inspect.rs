//! `rrtrace inspect`, `rrtrace diff`, `rrtrace verify`: questions answered from recordings.

use super::plan::{load_map_text, McapFormatArgs};
use super::{EXIT_FAILURE, EXIT_OK};
use clap::Args;
use rrtrace::analyze::{
    diff_streams, event_line, iteration_events, node_life, same_event, summarise_stream, Diff, RecordingSummary,
};
use rrtrace::event::{Event, OutcomeKind};
use rrtrace::read::{McapEvents, ReadError};
use rrtrace::run::{execute, RunSpec};
use rrtrace::sink::EventSink;
use std::path::PathBuf;

/// Reports a reader's early stop (truncated or corrupt file): the error on stderr, and the
/// exit code (2) the command should end with. Returns `None` when the file was read whole.
pub(super) fn partial_exit(reader: McapEvents) -> Option<u8> {
    let err = reader.finish().err()?;
    if let ReadError::Corrupt { events, .. } = &err {
        eprintln!("error: {err}");
        eprintln!("note: the output above is the partial recording: {events} events recovered before the problem");
    } else if let ReadError::Invalid { .. } | ReadError::Decode { .. } = &err {
        eprintln!("error: {err}");
        eprintln!("note: the output above is the recording up to that message (every event before it is valid)");
    } else {
        eprintln!("error: {err}");
    }
    Some(super::EXIT_BAD_INPUT)
}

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
    /// Fold every event for the summary instead of reading the file's summary record (a
    /// finished recording's last record, trusted when the data section's CRC matches).
    #[arg(long)]
    pub scan: bool,
}

/// Runs `inspect`.
pub fn inspect(args: &InspectArgs) -> anyhow::Result<u8> {
    let opened = McapEvents::open(&args.recording)?;
    // A whole file's summary record answers without decoding the events; `--scan`, a file
    // without one (older, or cut short) or one that fails its CRC folds the events.
    let recorded = match (args.scan, args.iter, args.node) {
        (false, None, None) => rrtrace::read::read_summary_record(&args.recording),
        _ => None,
    };
    let mut reader = if recorded.is_some() { opened } else { opened.ahead()? };
    if let Some(n) = args.iter {
        let events = iteration_events(reader.by_ref(), n);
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
        return Ok(partial_exit(reader).unwrap_or(EXIT_OK));
    }
    if let Some(id) = args.node {
        let life = node_life(reader.by_ref(), id);
        if let Some(code) = partial_exit(reader) {
            return Ok(code);
        }
        let Some(life) = life else {
            return Err(
                super::InputError(format!("{}: no node {id} in this recording", args.recording.display())).into()
            );
        };
        if args.json {
            println!("{}", serde_json::to_string(&life)?);
        } else {
            print!("{}", node_life_text(&life));
        }
        return Ok(EXIT_OK);
    }
    let header = reader.header().clone();
    let from_record = recorded.is_some();
    let s = match recorded {
        Some(run) => RecordingSummary { header, run },
        None => summarise_stream(&header, reader.by_ref()),
    };
    let finish = |reader: McapEvents| if from_record { EXIT_OK } else { partial_exit(reader).unwrap_or(EXIT_OK) };
    if args.json {
        let mut v = serde_json::to_value(&s)?;
        if let (Some(err), Some(obj)) = (reader.error(), v.as_object_mut()) {
            obj.insert("partial".into(), serde_json::json!({ "error": err.to_string() }));
        }
        println!("{v}");
        return Ok(finish(reader));
    }
    let (h, s) = (&s.header, &s.run);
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
    match &s.path_checks {
        Some(c) if c.collides() => println!(
            "  outcome    path_collides: the planner reported {}, but the certified check finds {} of {} checked paths colliding",
            s.outcome.map_or("nothing", |o| o.name()),
            c.colliding_paths,
            c.paths
        ),
        _ => println!("  outcome    {}", s.outcome.map_or("none recorded (run cut short)", |o| o.name())),
    }
    if let Some(c) = &s.path_checks {
        println!(
            "  certified re-check: {} paths, {} colliding segments, smallest clearance {}",
            c.paths,
            c.colliding_segments,
            c.min_clearance.map_or("-".into(), |m| format!("{m:.4}"))
        );
        for (path, query, hit) in &c.first {
            let (segment, obstacle, contact) = (hit.segment, hit.obstacle, hit.contact);
            let which = match path {
                rrtrace::event::CheckedPath::Query => format!("query {query}'s path"),
                rrtrace::event::CheckedPath::Shortcut => "shortcut path".to_string(),
                _ => "planner's path".to_string(),
            };
            let hit = obstacle.map_or("itself".to_string(), |o| format!("obstacle {o}"));
            let at = contact.map_or(String::new(), |p| format!(" at ({:.3}, {:.3})", p[0], p[1]));
            println!("    {which}, segment {segment}: hits {hit}{at}");
        }
    }
    println!(
        "  iterations {}, nodes {}, first solution at {}",
        s.iterations,
        s.nodes,
        s.first_solution_iteration.map_or("-".into(), |i| i.to_string())
    );
    println!("  rejection rate {:.1}% of {}", s.rejection_rate * 100.0, s.rejection_of);
    if let Some(c) = s.sampler.as_ref().filter(|c| c.samples > 0) {
        println!("  {}", c.summary());
    }
    if let Some((f, stale)) = &s.replan {
        let end = f.arrival.map_or("did not reach the goal".to_string(), |t| format!("reached the goal at {t:.2} s"));
        println!(
            "  replanning {} cycles, {stale} stale, {} new paths; {end}; collisions {} (without replanning {})",
            f.cycles, f.replans, f.collisions, f.baseline_collisions
        );
    }
    if let Some([deferred, valid, removed]) = s.lazy {
        println!("  lazy edges {deferred} deferred, {} checked late: {valid} free, {removed} removed", valid + removed);
    }
    if let Some((d, stop)) = s.timed {
        println!("  timed trajectory {d:.4} s (stopping at every waypoint: {stop:.4} s)");
    }
    if let Some(r) = s.regret {
        println!(
            "  metric regret mean {:.3}, max {:.3}, another node would have done better in {:.0}% of {} iterations",
            r.mean,
            r.max,
            r.positive_share * 100.0,
            r.iterations
        );
    }
    if let (Some(l), true) = (s.path_length, h.planner == "kino-rrt") {
        println!("  path duration {l:.4} s (a simulated trajectory; not shortcut)");
    } else if let Some(l) = s.path_length {
        println!(
            "  path length {l:.4}, after shortcutting {}",
            s.shortcut_length.map_or("-".into(), |l| format!("{l:.4}"))
        );
    }
    println!("  events (kinds this planner did not emit are left out):");
    for (k, n) in s.counts.iter().filter(|(_, n)| **n > 0) {
        println!("    {k:<18} {n}");
    }
    Ok(finish(reader))
}

/// At most this many items of a list, and rows of the table, in `inspect --node`'s text
/// (`--json` has them all).
const NODE_TEXT_LIMIT: usize = 12;

/// `items` joined by ", ", the first [`NODE_TEXT_LIMIT`] of them and a count of the rest.
fn some_of(items: impl ExactSizeIterator<Item = String>) -> String {
    let n = items.len();
    let mut shown: Vec<String> = items.take(NODE_TEXT_LIMIT).collect();
    if n > NODE_TEXT_LIMIT {
        shown.push(format!("and {} more", n - NODE_TEXT_LIMIT));
    }
    shown.join(", ")
}

/// `inspect --node N` as prose, then its parent and cost over time as a small table.
pub fn node_life_text(life: &rrtrace::analyze::NodeLife) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let coords: Vec<String> = life.state.iter().map(|x| format!("{x:.4}")).collect();
    let tree = if life.tree == 0 { "start tree" } else { "goal tree" };
    let from = life.parent.map_or("as a root".to_string(), |p| format!("as a child of node {p}"));
    let _ = writeln!(
        out,
        "Node {} ({tree}) was added at iteration {} {from}, at ({}), with cost {:.4}.",
        life.node,
        life.added_at,
        coords.join(", "),
        life.cost
    );
    let _ = writeln!(out, "It is {}on the final path.", if life.on_path { "" } else { "not " });
    let times = |n: usize| if n == 1 { "once".to_string() } else { format!("{n} times") };
    if life.nearest_in.is_empty() {
        let _ = writeln!(out, "It was never the nearest node to a sample.");
    } else {
        let its = some_of(life.nearest_in.iter().map(|i| i.to_string()));
        let label = if life.nearest_in.len() == 1 { "iteration" } else { "iterations" };
        let _ = writeln!(out, "It was the nearest node {} ({label} {its}).", times(life.nearest_in.len()));
    }
    if !life.rejected.is_empty() {
        let what = some_of(life.rejected.iter().map(|(i, o)| {
            format!("iteration {i}: {}", o.map_or("the robot itself".to_string(), |o| format!("obstacle {o}")))
        }));
        let n = life.rejected.len();
        let edges = if n == 1 { "1 edge from it was".to_string() } else { format!("{n} edges from it were") };
        let _ = writeln!(out, "{edges} rejected ({what}).");
    }
    let kids = some_of(life.children.iter().map(|(c, i)| format!("node {c} at iteration {i}")));
    let children = |n: usize| if n == 1 { "1 child".to_string() } else { format!("{n} children") };
    match (life.children.len(), life.lost_children.len()) {
        (0, _) => {
            let _ = writeln!(out, "It has no children.");
        }
        (n, 0) => {
            let _ = writeln!(out, "It gained {} ({kids}).", children(n));
        }
        (n, lost) => {
            let gone = some_of(life.lost_children.iter().map(|(c, i)| format!("node {c} at iteration {i}")));
            let _ = writeln!(out, "It gained {} ({kids}) and lost {lost} to rewiring ({gone}).", children(n));
        }
    }
    let _ = writeln!(out, "\n  {:>9}  {:<14}  {:>6}  {:>10}", "iteration", "what", "parent", "cost");
    let parent = |p: Option<u32>| p.map_or("-".to_string(), |p| p.to_string());
    let _ = writeln!(out, "  {:>9}  {:<14}  {:>6}  {:>10.4}", life.added_at, "added", parent(life.parent), life.cost);
    let mut before = life.parent;
    for (k, (it, p, cost)) in life.changes.iter().enumerate() {
        if k == NODE_TEXT_LIMIT {
            let _ = writeln!(out, "  ... and {} more changes (--json lists them all)", life.changes.len() - k);
            break;
        }
        let what = if *p != before { "rewired" } else { "cost updated" };
        let _ = writeln!(out, "  {it:>9}  {what:<14}  {:>6}  {cost:>10.4}", parent(*p));
        before = *p;
    }
    out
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

fn print_diff(d: &Diff, names: (&str, &str), inputs_reported: bool) {
    for (field, x, y) in &d.inputs {
        println!("input {field}: {x} | {y}");
    }
    match d.first_divergence {
        None => println!("events: identical ({} events)", d.lengths.0),
        Some(i) => {
            println!("events: first divergence at event #{i} ({} vs {} events)", d.lengths.0, d.lengths.1);
            for (k, x, y) in &d.context {
                let same = same_event(x, y, inputs_reported);
                let mark = if same { " " } else { "!" };
                println!("{mark} {}: {}", names.0, x.as_ref().map_or("<end>".into(), |e| event_line(*k, e)));
                if !same {
                    println!("{mark} {}: {}", names.1, y.as_ref().map_or("<end>".into(), |e| event_line(*k, e)));
                }
            }
        }
    }
}

/// Runs `diff`: exit 0 identical, 1 different (2 if a file is unreadable or cut short).
pub fn run_diff(args: &DiffArgs) -> anyhow::Result<u8> {
    let (mut a, mut b) = (McapEvents::open_ahead(&args.a)?, McapEvents::open_ahead(&args.b)?);
    let (ha, hb) = (a.header().clone(), b.header().clone());
    let d = diff_streams(&ha, &hb, a.by_ref(), b.by_ref(), args.context, true);
    print_diff(&d, ("A", "B"), true);
    let (ea, eb) = (partial_exit(a), partial_exit(b));
    if let Some(code) = ea.or(eb) {
        return Ok(code);
    }
    Ok(if d.is_identical() { EXIT_OK } else { EXIT_FAILURE })
}

/// Arguments of `rrtrace verify`.
#[derive(Debug, Args)]
pub struct VerifyArgs {
    /// Recording to re-run from its embedded inputs (map, parameters, seed, rng).
    pub recording: PathBuf,
}

/// Forwards a replay's events (as recorded) into a bounded channel.
struct ChannelSink {
    tx: std::sync::mpsc::SyncSender<Event<Vec<f64>>>,
    /// The recording's events are protobuf: each replayed event goes through the same
    /// encoding (else JSON's).
    protobuf: bool,
    buffer: Vec<u8>,
    closed: bool,
    /// Stop once this iteration's events are out (replaying an interrupted run); the
    /// shortcutting after `finished` is replayed whole, as it ran.
    stop_after: Option<u64>,
    last_iteration: u64,
    finished: bool,
}

impl<Q: rrtrace::space::State> EventSink<Q> for ChannelSink {
    fn record(&mut self, event: &Event<Q>) {
        // An event that cannot be encoded is left out: the comparison then shows it missing.
        self.last_iteration = event.iteration();
        self.finished |= matches!(event, Event::Finished(_));
        let recorded =
            if self.protobuf { event.to_recorded_proto(&mut self.buffer).ok() } else { event.to_recorded().ok() };
        if let Some(e) = recorded {
            self.closed |= self.tx.send(e).is_err();
        }
    }
    /// A closed receiver means the comparison has stopped reading: the replay stops too, so
    /// a recording's (untrusted) budget cannot keep it running.
    fn stop_requested(&self) -> bool {
        self.closed || (!self.finished && self.stop_after.is_some_and(|it| self.last_iteration >= it))
    }
}

/// Runs `verify`: exit 0 when the embedded inputs reproduce the recorded events, 1 otherwise.
/// Streams both the recording and the replay: memory stays bounded for any length.
pub fn run_verify(args: &VerifyArgs) -> anyhow::Result<u8> {
    let reader = McapEvents::open(&args.recording)?;
    let protobuf = reader.encoding() == Some(rrtrace::format::MessageEncoding::Protobuf);
    let reader = reader.ahead()?;
    let header = reader.header().clone();
    let map = load_map_text(&header.map_source, &format!("{} (embedded map.toml)", args.recording.display()))?;
    let mut spec = RunSpec::from_header(&header)?;
    let timed = spec.time_limit.is_some();
    // Before format 5, `run_started` carried the planner's own parameter list, not the spec:
    // the replay is compared against the parameters the recording carries.
    let legacy = header.format_version < 5;
    // First pass: how the recorded run ended. A wall-clock budget stops at a machine-dependent
    // iteration, and an interrupted run where the signal came: both are replayed to the
    // recorded last iteration (a time budget without the clock), and the outcome is taken
    // from the recording.
    let mut recorded_params = None;
    let mut recorded_end = None;
    // A whole file's summary record says how it ended (one planner run: its `finished` is
    // its last planner event), and the parameters are in its first event: no first pass.
    let summary = rrtrace::read::read_summary_record(&args.recording).filter(|_| spec.replan.is_none());
    if let Some(s) = &summary {
        recorded_end = s.outcome.map(|o| (s.iterations, o));
        if timed || legacy {
            if let Some(Event::RunStarted(r)) = McapEvents::open(&args.recording)?.next() {
                recorded_params = Some(r.params);
            }
        }
    } else {
        let mut first = McapEvents::open_ahead(&args.recording)?;
        for e in first.by_ref() {
            match e {
                Event::RunStarted(r) if timed || legacy => recorded_params = Some(r.params),
                Event::Finished(f) => recorded_end = Some((f.iteration, f.outcome)),
                _ => {}
            }
        }
        if let Some(code) = partial_exit(first) {
            return Ok(code);
        }
    }
    let interrupted_at = match recorded_end {
        Some((it, OutcomeKind::Interrupted)) => Some(it),
        _ => None,
    };
    if timed {
        spec.time_limit = None;
        if let Some((it, _)) = recorded_end {
            spec.max_iter = it.max(1);
        }
        println!("(wall-clock budget: replayed to the recorded last iteration without the clock)");
    }
    if let Some(it) = interrupted_at {
        println!("(interrupted run: replayed to the recorded last iteration, {it}, then stopped the same way)");
    }
    let recorded_outcome = recorded_end.map(|(_, o)| o);
    let fix = move |mut e: Event<Vec<f64>>| {
        match &mut e {
            Event::RunStarted(r) if timed || legacy => {
                if let Some(p) = &recorded_params {
                    r.params = p.clone();
                }
            }
            Event::Finished(f) if timed => f.outcome = recorded_outcome.unwrap_or(OutcomeKind::TimeBudget),
            _ => {}
        }
        e
    };
    let (tx, rx) = std::sync::mpsc::sync_channel::<Event<Vec<f64>>>(4096);
    let mut reader = reader;
    let (d, replayed) = std::thread::scope(|scope| {
        let replay = scope.spawn(|| {
            let mut sink = ChannelSink {
                tx,
                protobuf,
                buffer: Vec::new(),
                closed: false,
                stop_after: interrupted_at,
                last_iteration: 0,
                finished: false,
            };
            if spec.replan.is_some() {
                rrtrace::replan::execute(&map, &spec, &mut sink).map(|_| ()).map_err(anyhow::Error::from)
            } else {
                execute(&map, &spec, &mut sink).map(|_| ()).map_err(anyhow::Error::from)
            }
        });
        let d = diff_streams(&header, &header, reader.by_ref(), rx.iter().map(fix), 3, false);
        drop(rx);
        (d, replay.join())
    });
    match replayed {
        Ok(r) => r?,
        Err(_) => anyhow::bail!("the replay panicked"),
    }
    if let Some(code) = partial_exit(reader) {
        return Ok(code);
    }
    if d.first_divergence.is_none() {
        println!(
            "verified: {} events reproduced from the embedded inputs (rrtrace {}, {} seed {})",
            d.lengths.0, header.rrtrace_version, header.rng, header.seed
        );
        return Ok(EXIT_OK);
    }
    println!("NOT reproduced: re-running the embedded inputs gives different events");
    print_diff(&d, ("recorded", "replayed"), false);
    Ok(EXIT_FAILURE)
}

/// Arguments of `rrtrace convert`.
#[derive(Debug, Args)]
pub struct ConvertArgs {
    /// Recording (`.mcap`).
    pub recording: PathBuf,
    /// Write the Rerun view here (equal in content to what `plan --rrd` writes).
    #[arg(long, required_unless_present_any = ["mcap", "events"])]
    pub rrd: Option<PathBuf>,
    /// Write the MCAP log again here, from the same events (equal to what `plan --mcap` writes
    /// with `--mcap-encoding`): e.g. a JSON copy of a protobuf recording, or the reverse.
    #[arg(long)]
    pub mcap: Option<PathBuf>,
    /// How the `--mcap` copy is written.
    #[command(flatten)]
    pub format: McapFormatArgs,
    /// Write the header and events as JSON Lines here (`-`: standard output), the stream
    /// `rrtrace record` reads (docs/format.md).
    #[arg(long, value_name = "FILE|-")]
    pub events: Option<PathBuf>,
    /// Also log the Voronoi diagram of the tree every K iterations (`--rrd`).
    #[arg(long, value_name = "K")]
    pub voronoi_every: Option<u64>,
}

/// Runs `convert`: the .rrd view (and/or an MCAP copy) of any MCAP recording, from its events
/// and embedded map.
pub fn run_convert(args: &ConvertArgs) -> anyhow::Result<u8> {
    use anyhow::Context;
    use rrtrace::sink::{EventSink, McapSink, RecordingSink};
    #[cfg(not(feature = "rrd"))]
    if args.rrd.is_some() {
        return Err(super::InputError(
            "convert --rrd: this build has no .rrd support (built without the `rrd` feature)".into(),
        )
        .into());
    }
    let mut reader = McapEvents::open_ahead(&args.recording)?;
    let header = reader.header().clone();
    let map =
        rrtrace::map::Map::parse(&header.map_source, &format!("{} (embedded map.toml)", args.recording.display()))?;
    let mut mcap = match &args.mcap {
        Some(path) => Some(
            McapSink::create_with(path, &header, &map, args.format.mcap_options())
                .context("cannot create the MCAP copy")?,
        ),
        None => None,
    };
    #[cfg(feature = "rrd")]
    let mut rrd = match &args.rrd {
        Some(path) => Some(
            rrtrace::sink::RrdSink::create(path, &header, &map)
                .context("cannot create the recording")?
                .with_scene_every(args.format.scene_every)
                .with_voronoi_every(args.voronoi_every.unwrap_or(0)),
        ),
        None => None,
    };
    let mut jsonl: Option<Box<dyn std::io::Write>> = match &args.events {
        Some(p) if p.as_os_str() == "-" => Some(Box::new(std::io::BufWriter::new(std::io::stdout().lock()))),
        Some(p) => Some(Box::new(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("{}: cannot create", p.display()))?,
        ))),
        None => None,
    };
    let jsonl_to_stdout = args.events.as_ref().is_some_and(|p| p.as_os_str() == "-");
    let events_path = args.events.as_ref().map(|p| p.display().to_string()).unwrap_or_default();
    if let Some(out) = &mut jsonl {
        rrtrace::jsonl::write_header(out, &header).with_context(|| format!("{events_path}: cannot write"))?;
    }
    for e in reader.by_ref() {
        mcap.record(&e);
        #[cfg(feature = "rrd")]
        rrd.record(&e);
        if let Some(out) = &mut jsonl {
            rrtrace::jsonl::write_event(out, &e).with_context(|| format!("{events_path}: cannot write"))?;
        }
    }
    if let Some(mut out) = jsonl {
        out.flush().with_context(|| format!("{events_path}: cannot write"))?;
    }
    if let Some(sink) = mcap {
        sink.finish().context("finishing the MCAP copy")?;
    }
    #[cfg(feature = "rrd")]
    if let Some(sink) = rrd {
        sink.finish().context("finishing the .rrd recording")?;
    }
    for path in [&args.rrd, &args.mcap, &args.events].into_iter().flatten().filter(|p| p.as_os_str() != "-") {
        let line = format!("wrote {} ({} events)", path.display(), reader.events_read());
        if jsonl_to_stdout {
            eprintln!("{line}"); // standard output is the stream
        } else {
            println!("{line}");
        }
    }
    Ok(partial_exit(reader).unwrap_or(EXIT_OK))
}
