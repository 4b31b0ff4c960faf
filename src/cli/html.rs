//! `rrtrace html`: a recording as one self-contained web page.

use super::output::PartialFile;
use super::EXIT_OK;
use anyhow::Context;
use clap::Args;
use rrtrace::map::Map;
use rrtrace::read::McapEvents;
use std::io::BufWriter;
use std::path::PathBuf;

/// Arguments of `rrtrace html`.
#[derive(Debug, Args)]
#[command(after_help = "Example:\n  rrtrace html recordings/tutorial.mcap --out tutorial.html --iter 100")]
pub struct HtmlArgs {
    /// Recording (`.mcap`).
    pub recording: PathBuf,
    /// The page to write (one file: open it in any browser, no network needed).
    #[arg(long)]
    pub out: PathBuf,
    /// The iteration the page opens at (default: the last).
    #[arg(long)]
    pub iter: Option<u64>,
    /// The part of the world the page opens on, `x0,y0,x1,y1` (default: the whole map; the
    /// mouse wheel zooms, a drag pans, a double click shows all of it again).
    #[arg(long, value_name = "X0,Y0,X1,Y1")]
    pub view: Option<String>,
}

/// Runs `html`.
pub fn run(args: &HtmlArgs) -> anyhow::Result<u8> {
    let view = args
        .view
        .as_deref()
        .map(|v| super::analyze::parse_rect(v).map_err(|e| super::InputError(e.0.replace("--rect", "--view"))))
        .transpose()?;
    let mut reader = McapEvents::open_ahead(&args.recording)?;
    let header = reader.header().clone();
    let map = Map::parse(&header.map_source, &format!("{} (embedded map.toml)", args.recording.display()))?;
    let out = PartialFile::new(&args.out)?;
    let file = std::fs::File::create(&out.partial)
        .with_context(|| format!("cannot create the page: {}", out.partial.display()))?;
    let name =
        args.recording.file_name().map_or_else(|| args.recording.display().to_string(), |n| n.to_string_lossy().into());
    let stats = rrtrace::html::write_page(
        BufWriter::new(file),
        &header,
        &map,
        reader.by_ref(),
        &name,
        args.iter,
        view.map(|r| [r.min, r.max]),
    )
    .with_context(|| out.partial.display().to_string())?;
    out.commit()?;
    println!(
        "wrote {} ({} bytes: {} events, {} of them packed as numbers; {} bytes before compression)",
        args.out.display(),
        stats.page_bytes,
        stats.events,
        stats.events_packed,
        stats.events_bytes
    );
    Ok(super::inspect::partial_exit(reader).unwrap_or(EXIT_OK))
}
