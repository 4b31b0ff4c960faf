//! A recording as one self-contained web page (`rrtrace html`): the world, the tree at any
//! iteration with a scrubber and a play button, layer toggles, the current iteration's events
//! and a click-to-inspect node panel, drawn on a canvas by a script in the page. Nothing is
//! fetched: the page holds the run's header and world as JSON and its events packed in
//! columns ([`columns`]: the hot kinds as numbers, the rest as JSON lines), gzip'd and in
//! base64, which the browser inflates with its built-in `DecompressionStream`.
//!
//! The events are streamed from the reader through the packer and the compressor into the
//! file, so writing a page holds no more than one block of events in memory (and 16 bytes a
//! node of a point robot's tree). Every text from
//! the recording reaches the page through `textContent`, never as markup: a hostile recording
//! cannot inject script.

pub mod columns;

use crate::event::Event;
use crate::map::Map;
use crate::recording::RunHeader;
use crate::scenario::View;
use serde::Serialize;
use std::io::Write;

/// The page's markup and style, with `{{SCRIPT}}`, `{{META}}` and `{{EVENTS}}` where the
/// script, the run's description and its events go.
const TEMPLATE: &str = include_str!("page.html");
/// The page's script (plain ES2020, no libraries).
const SCRIPT: &str = include_str!("page.js");

/// What was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PageStats {
    /// Events in the page.
    pub events: u64,
    /// Of those, the ones packed as numbers (the rest are JSON lines).
    pub events_packed: u64,
    /// The packed event stream, before compression.
    pub events_bytes: u64,
    /// The whole page.
    pub page_bytes: u64,
}

/// Why a page could not be written.
#[derive(Debug, thiserror::Error)]
pub enum HtmlError {
    /// Writing failed.
    #[error("cannot write the page: {0}")]
    Io(#[from] std::io::Error),
    /// An event could not be turned into JSON.
    #[error("cannot encode event {number}: {message}")]
    Encode {
        /// Its position in the recording, from 1.
        number: u64,
        /// What went wrong.
        message: String,
    },
}

/// The world as the page draws it: bounds, obstacles, start and goal as workspace points, and
/// the robot's outline at start and goal (empty for a point).
#[derive(Serialize)]
struct World<'a> {
    bounds: [[f64; 2]; 2],
    obstacles: &'a [crate::map::Obstacle],
    start: [f64; 2],
    goal: [f64; 2],
    goal_tolerance: f64,
    start_outline: Vec<[f64; 2]>,
    goal_outline: Vec<[f64; 2]>,
    outline_closed: bool,
}

/// How the event stream is packed ([`columns`]).
#[derive(Serialize)]
struct Columns {
    /// The stream's layout, for a script that reads it.
    format: &'static str,
    /// Numbers per state.
    dim: usize,
    /// Each packed state is followed by its workspace point.
    projected: bool,
    /// Kind names by kind byte.
    kinds: Vec<&'static str>,
}

#[derive(Serialize)]
struct Meta<'a> {
    header: &'a RunHeader,
    world: World<'a>,
    columns: Columns,
    source: &'a str,
    /// The iteration the page opens at (`None`: the last).
    initial_iteration: Option<u64>,
    /// The part of the world the page opens on, `[lower-left, upper-right]` (`None`: all).
    initial_view: Option<[[f64; 2]; 2]>,
}

/// Counts what passes through it.
struct Counting<W> {
    inner: W,
    bytes: u64,
}

impl<W: Write> Write for Counting<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.bytes += n as u64;
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// JSON safe inside a `<script>` element: no `<` at all (JSON has it only inside strings, where
/// `\u003c` means the same), so neither `</script>` nor `<!--` can occur.
fn script_safe_json(value: &impl Serialize) -> serde_json::Result<String> {
    Ok(serde_json::to_string(value)?.replace('<', "\\u003c"))
}

/// Appends `"_xy":...`, the workspace points of an event's states, for robots whose states are
/// not already `[x, y]` (the page draws in the workspace; the event list shows the states).
fn append_points(e: &Event<Vec<f64>>, view: &View, out: &mut Vec<u8>) {
    let p = |q: &[f64]| view.point(q);
    let points: Option<serde_json::Value> = match e {
        Event::RunStarted(r) => Some(serde_json::json!([p(&r.start), p(&r.goal)])),
        Event::Sample(s) => Some(serde_json::json!(p(&s.state))),
        Event::Steer(s) => Some(serde_json::json!(p(&s.state))),
        Event::EdgeRejected(r) => Some(serde_json::json!(p(&r.to))),
        Event::NodeAdded(n) => Some(serde_json::json!(p(&n.state))),
        Event::ConnectAttempt(c) => Some(serde_json::json!(p(&c.target))),
        Event::StateChecked(c) => Some(serde_json::json!(p(&c.state))),
        Event::MotionChecked(m) => Some(serde_json::json!([p(&m.from), p(&m.to)])),
        Event::Finished(f) => Some(serde_json::json!(f.path.iter().map(|q| p(q)).collect::<Vec<_>>())),
        Event::ShortcutFinished(f) => Some(serde_json::json!(f.path.iter().map(|q| p(q)).collect::<Vec<_>>())),
        Event::QueryResult(r) => Some(serde_json::json!(r.path.iter().map(|q| p(q)).collect::<Vec<_>>())),
        _ => None,
    };
    if let Some(points) = points {
        out.extend_from_slice(b",\"_xy\":");
        // Non-finite coordinates (a hostile arm configuration) become null, which the page skips.
        out.extend_from_slice(serde_json::to_string(&points).unwrap_or_else(|_| "null".into()).as_bytes());
    }
}

/// Appends an event as a JSON line's object (its kind, its payload and, for robots whose
/// states are not `[x, y]`, its workspace points), without the newline.
fn json_line(e: &Event<Vec<f64>>, view: &View, projected: bool, line: &mut Vec<u8>) -> serde_json::Result<()> {
    line.extend_from_slice(b"{\"kind\":\"");
    line.extend_from_slice(e.kind().name().as_bytes());
    line.extend_from_slice(b"\",");
    let start = line.len();
    e.write_payload_json(line)?;
    // The payload is an object: drop its braces and close ours after the points.
    line.remove(start);
    line.pop();
    if projected {
        append_points(e, view, line);
    }
    line.push(b'}');
    Ok(())
}

/// Writes the page for a recording: its header, its map (the one it embeds) and its events, in
/// file order. `source` names the recording in the page's title; the page opens at
/// `initial_iteration` (`None`: the last), zoomed on `initial_view` (`[lower-left,
/// upper-right]`; `None`: the whole map).
pub fn write_page<W: Write>(
    out: W,
    header: &RunHeader,
    map: &Map,
    events: impl IntoIterator<Item = Event<Vec<f64>>>,
    source: &str,
    initial_iteration: Option<u64>,
    initial_view: Option<[[f64; 2]; 2]>,
) -> Result<PageStats, HtmlError> {
    let view = View::new(&map.robot);
    let projected = view.has_body() || map.start.len() != 2;
    let world = World {
        bounds: [map.bounds.min, map.bounds.max],
        obstacles: &map.obstacles,
        start: view.point(&map.start),
        goal: view.point(&map.goal),
        goal_tolerance: map.goal_tolerance,
        start_outline: view.outline(&map.start),
        goal_outline: view.outline(&map.goal),
        outline_closed: view.outline_closed(),
    };
    let columns = Columns {
        format: "rrtrace-page-columns-1",
        dim: map.start.len(),
        projected,
        kinds: crate::event::EventKind::ALL.iter().map(|k| k.name()).collect(),
    };
    let meta = script_safe_json(&Meta { header, world, columns, source, initial_iteration, initial_view })
        .map_err(|e| HtmlError::Encode { number: 0, message: e.to_string() })?;
    let mut out = Counting { inner: out, bytes: 0 };
    let (before_script, rest) = TEMPLATE.split_once("{{SCRIPT}}").unwrap_or((TEMPLATE, ""));
    let (before_meta, rest) = rest.split_once("{{META}}").unwrap_or((rest, ""));
    let (before_events, after_events) = rest.split_once("{{EVENTS}}").unwrap_or((rest, ""));
    out.write_all(before_script.as_bytes())?;
    out.write_all(SCRIPT.as_bytes())?;
    out.write_all(before_meta.as_bytes())?;
    out.write_all(meta.as_bytes())?;
    out.write_all(before_events.as_bytes())?;

    let mut stats = PageStats::default();
    {
        let b64 = base64::write::EncoderWriter::new(&mut out, &base64::engine::general_purpose::STANDARD);
        let gz = flate2::write::GzEncoder::new(b64, flate2::Compression::new(6));
        let mut gz = Counting { inner: gz, bytes: 0 };
        let mut packer = columns::ColumnWriter::new(map.start.len(), projected);
        let point = |q: &[f64]| view.point(q);
        for e in events {
            stats.events += 1;
            let number = stats.events;
            let mut packed = true;
            let full = packer
                .push(&e, point, |line| {
                    packed = false;
                    json_line(&e, &view, projected, line)
                })
                .map_err(|err| HtmlError::Encode { number, message: err.to_string() })?;
            stats.events_packed += u64::from(packed);
            if full {
                packer.write_block(&mut gz)?;
            }
        }
        packer.write_block(&mut gz)?;
        stats.events_bytes = gz.bytes;
        let mut b64 = gz.inner.finish()?;
        b64.flush()?;
        b64.finish()?;
    }
    out.write_all(after_events.as_bytes())?;
    out.flush()?;
    stats.page_bytes = out.bytes;
    Ok(stats)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn script_safe_json_cannot_close_the_script_element() {
        let s = script_safe_json(&"a</script><!-- b").unwrap();
        assert!(!s.contains('<'), "{s}");
        // Still the same string to a JSON parser.
        assert_eq!(serde_json::from_str::<String>(&s).unwrap(), "a</script><!-- b");
    }

    #[test]
    fn the_template_has_each_placeholder_once() {
        for p in ["{{SCRIPT}}", "{{META}}", "{{EVENTS}}"] {
            assert_eq!(TEMPLATE.matches(p).count(), 1, "{p}");
        }
        // Self-contained: nothing is loaded from anywhere.
        for needle in ["http://", "https://", "src=", "@import", "url("] {
            assert!(!TEMPLATE.contains(needle) && !SCRIPT.contains(needle), "{needle}");
        }
    }
}
