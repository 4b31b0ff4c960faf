//! `rrtrace record`: JSON Lines events from any program (a planner we did not write) into
//! validated recordings.

use super::output::PartialFile;
use super::plan::McapFormatArgs;
use super::{InputError, EXIT_OK};
use anyhow::Context;
use clap::Args;
use rrtrace::jsonl::JsonlEvents;
use rrtrace::recorder::Recorder;
use rrtrace::sink::EventSink;
use std::io::BufRead;
use std::path::PathBuf;

/// Arguments of `record`.
#[derive(Debug, Args)]
#[command(after_help = "The stream: one JSON object a line, the header first ({\"kind\":\"header\", \"planner\", \
\"space\" or \"space_info\", \"seed\", \"params\", \"map_source\": the map's TOML text}), then one event a line \
({\"kind\":\"sample\", \"iteration\":1, \"state\":[x, y], \"goal_biased\":false}); see docs/format.md. \
A bad line exits 2 naming its number and field; the recordings keep every event before it.")]
pub struct RecordArgs {
    /// The JSON Lines stream (`-` for standard input).
    #[arg(long, value_name = "FILE|-")]
    pub events: PathBuf,
    /// Write the MCAP log here.
    #[arg(long, required_unless_present = "rrd")]
    pub mcap: Option<PathBuf>,
    /// Write the Rerun view here.
    #[arg(long)]
    pub rrd: Option<PathBuf>,
    #[command(flatten)]
    pub format: McapFormatArgs,
}

/// Runs `record`.
pub fn run(args: &RecordArgs) -> anyhow::Result<u8> {
    if args.events.as_os_str() == "-" {
        record(std::io::stdin().lock(), "<stdin>", args)
    } else {
        let name = args.events.display().to_string();
        let file = std::fs::File::open(&args.events).with_context(|| format!("{name}: cannot open"))?;
        record(std::io::BufReader::with_capacity(1 << 20, file), &name, args)
    }
}

fn record(input: impl BufRead, name: &str, args: &RecordArgs) -> anyhow::Result<u8> {
    let mut events = JsonlEvents::new(input, name).map_err(|e| InputError(e.to_string()))?;
    let mcap = args.mcap.as_deref().map(PartialFile::new).transpose()?;
    let rrd = args.rrd.as_deref().map(PartialFile::new).transpose()?;
    let mut builder = Recorder::builder(events.header().clone(), events.embedded_map())
        .mcap_options(args.format.mcap_options())
        .validate(false); // `events` has checked every event already
    if let Some(f) = &mcap {
        builder = builder.mcap(&f.partial);
    }
    if let Some(f) = &rrd {
        #[cfg(feature = "rrd")]
        {
            use rrtrace::recorder::RecorderRrd;
            builder = builder.rrd(&f.partial);
        }
        #[cfg(not(feature = "rrd"))]
        return Err(rrtrace::recorder::RecordError::NoRrd(f.partial.display().to_string()).into());
    }
    let mut recorder = builder.create().context("cannot create the recordings")?;
    let mut bad_line = None;
    for event in events.by_ref() {
        match event {
            Ok(e) => {
                recorder.record(&e);
                if EventSink::<Vec<f64>>::stop_requested(&recorder) {
                    break; // a write failed: `finish` says which
                }
            }
            Err(e) => bad_line = Some(e),
        }
    }
    let written = recorder.finish().context("finishing the recordings")?;
    for f in mcap.iter().chain(rrd.iter()) {
        f.commit()?;
        println!("wrote {} ({written} events)", f.target.display());
    }
    if let Some(e) = bad_line {
        return Err(InputError(format!("{e} (the recordings keep the {written} events before it)")).into());
    }
    // Complete: it ends with `finished` or with what comes after it (shortcutting, the timed
    // trajectory, the certified re-check of the paths, the end of replanning).
    use rrtrace::event::EventKind as K;
    let complete = matches!(
        events.last_kind(),
        Some(
            K::Finished
                | K::ShortcutAttempt
                | K::ShortcutFinished
                | K::TimedTrajectory
                | K::PathChecked
                | K::ReplanFinished
        )
    );
    if !complete {
        return Err(InputError(format!(
            "{name}:{}: the stream ended without a `finished` event (the recordings keep its {written} events)",
            events.line()
        ))
        .into());
    }
    Ok(EXIT_OK)
}
