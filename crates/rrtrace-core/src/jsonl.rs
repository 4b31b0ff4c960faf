//! JSON Lines events: the language-neutral stream that `rrtrace record` turns into recordings
//! and `rrtrace convert --events` writes from one (documented in `docs/format.md`).
//!
//! One JSON object a line. The first is the header, `{"kind": "header", ...}` with the fields
//! of [`RunHeader`] (the map's TOML text in `map_source`); every other line is one event,
//! `{"kind": "<event kind>", ...}` with exactly the fields of that kind's payload, as the MCAP
//! JSON encoding writes them. Blank lines are skipped. Reading is strict, because a stream
//! comes from programs we did not write: an unknown kind, an unknown or missing field, a wrong
//! type or an event that does not fit what came before (a node that does not exist, a state of
//! the wrong dimension; [`crate::read::validate::Validator`]) stops the stream with a [`JsonlError`]
//! naming the line and the field. Every event before it has been returned, so a caller can
//! finish its recording with them.

use crate::event::{Event, EventKind, FORMAT_VERSION};
use crate::map::Map;
use crate::read::validate::{Validator, MAX_NAME_LEN, MAX_STATE_DIM};
use crate::recording::{fnv1a_hex, RunHeader, VERSION};
use crate::space::SpaceInfo;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::io::{BufRead, Read, Write};

/// The longest line accepted (64 MiB: a path of about a million 2D waypoints).
pub const MAX_LINE_BYTES: usize = 64 << 20;

/// A line of a JSON Lines stream is not a valid header or event.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{source_name}:{line}: {}{message}", field.as_ref().map(|f| format!("field `{f}`: ")).unwrap_or_default())]
pub struct JsonlError {
    /// The stream's name (the file, or `<stdin>`).
    pub source_name: String,
    /// The line, from 1.
    pub line: u64,
    /// The field at fault (`state[1]`, `parent`), when one is.
    pub field: Option<String>,
    /// What is wrong.
    pub message: String,
}

/// Writes the header line.
pub fn write_header(out: &mut impl Write, header: &RunHeader) -> std::io::Result<()> {
    let body = serde_json::to_vec(header).map_err(std::io::Error::other)?;
    write_line(out, "header", &body)
}

/// Writes one event as a line.
pub fn write_event<Q: Serialize>(out: &mut impl Write, event: &Event<Q>) -> std::io::Result<()> {
    let body = event.payload_json().map_err(std::io::Error::other)?;
    write_line(out, event.kind().name(), &body)
}

/// `{"kind":"K",` + the object's fields: the kind first, so a line says what it is at a glance.
fn write_line(out: &mut impl Write, kind: &str, object: &[u8]) -> std::io::Result<()> {
    let fields = object.strip_prefix(b"{").unwrap_or(object);
    write!(out, "{{\"kind\":\"{kind}\"")?;
    if fields != b"}" {
        out.write_all(b",")?;
    }
    out.write_all(fields)?;
    out.write_all(b"\n")
}

/// The header line: every field of [`RunHeader`]; all but `planner`, `space` (or
/// `space_info`) and `map_source` may be left out.
#[derive(Debug, Deserialize)]
struct HeaderLine {
    #[allow(dead_code)]
    kind: String,
    #[serde(default)]
    rrtrace_version: Option<String>,
    #[serde(default)]
    format_version: Option<u32>,
    planner: String,
    #[serde(default)]
    space: Option<String>,
    #[serde(default)]
    space_info: Option<SpaceInfo>,
    #[serde(default)]
    rng: Option<String>,
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    params: Option<serde_json::Value>,
    #[serde(default)]
    map_name: Option<String>,
    #[serde(default)]
    map_hash: Option<String>,
    map_source: String,
    #[serde(default)]
    command_line: Vec<String>,
}

#[derive(Deserialize)]
struct KindOnly {
    kind: Option<String>,
}

/// Events read from a JSON Lines stream, validated one by one.
#[derive(Debug)]
pub struct JsonlEvents<R> {
    input: R,
    name: String,
    line: u64,
    buf: Vec<u8>,
    header: RunHeader,
    map: Map,
    validator: Validator,
    events: u64,
    last: Option<EventKind>,
    failed: bool,
}

impl<R: BufRead> JsonlEvents<R> {
    /// Reads and checks the header line (the map in it must parse). `name` names the stream
    /// in errors.
    pub fn new(mut input: R, name: &str) -> Result<Self, JsonlError> {
        let mut buf = Vec::new();
        let mut line = 0;
        let text = loop {
            match next_line(&mut input, &mut buf, &mut line, name)? {
                None => return Err(error(name, line.max(1), None, "the stream is empty: the header line is missing")),
                Some(t) if t.trim().is_empty() => continue,
                Some(t) => break t.to_string(),
            }
        };
        let at = |field: Option<&str>, message: String| error(name, line, field, message);
        let kind = kind_of(&text).map_err(|m| at(None, m))?;
        if kind.as_deref() != Some("header") {
            return Err(at(Some("kind"), "the first line must be the header, `{\"kind\": \"header\", ...}`".into()));
        }
        let h: HeaderLine =
            parse_strict(&text, Plain::<HeaderLine>(std::marker::PhantomData)).map_err(|(f, m)| at(f.as_deref(), m))?;
        let mut header = header_from_line(h).map_err(|(f, m)| at(Some(f), m))?;
        let map_name = format!("{name}:{line} (map_source)");
        let map = Map::parse(&header.map_source, &map_name).map_err(|e| at(Some("map_source"), e.to_string()))?;
        if header.map_name.is_empty() {
            header.map_name = map.name.clone();
        }
        let validator = Validator::new(&header);
        Ok(JsonlEvents {
            input,
            name: name.to_string(),
            line,
            buf,
            header,
            map,
            validator,
            events: 0,
            last: None,
            failed: false,
        })
    }

    /// The header, as a recording will carry it.
    pub fn header(&self) -> &RunHeader {
        &self.header
    }

    /// The map the header embeds.
    pub fn embedded_map(&self) -> &Map {
        &self.map
    }

    /// Events returned so far.
    pub fn events_read(&self) -> u64 {
        self.events
    }

    /// The line last read.
    pub fn line(&self) -> u64 {
        self.line
    }

    /// The kind of the last event returned (a complete run ends with `finished`, or with the
    /// shortcut events after it).
    pub fn last_kind(&self) -> Option<EventKind> {
        self.last
    }

    fn next_event(&mut self) -> Result<Option<Event<Vec<f64>>>, JsonlError> {
        let text = loop {
            match next_line(&mut self.input, &mut self.buf, &mut self.line, &self.name)? {
                None => return Ok(None),
                Some(t) if t.trim().is_empty() => continue,
                Some(t) => break t,
            }
        };
        let (name, line) = (&self.name, self.line);
        let at = |field: Option<&str>, message: String| error(name, line, field, message);
        let kind = kind_of(text).map_err(|m| at(None, m))?;
        let Some(kind_name) = kind else {
            return Err(at(Some("kind"), "missing: every line names its event kind".into()));
        };
        let Some(kind) = EventKind::ALL.iter().copied().find(|k| k.name() == kind_name) else {
            let known: Vec<&str> = EventKind::ALL.iter().map(|k| k.name()).collect();
            return Err(at(
                Some("kind"),
                format!("`{}` is not an event kind (known: {})", truncated(&kind_name), known.join(", ")),
            ));
        };
        let event = parse_strict(text, Payload(kind)).map_err(|(f, m)| at(f.as_deref(), m))?;
        self.validator.check(&event).map_err(|v| at(Some(&v.field), v.message))?;
        self.events += 1;
        self.last = Some(kind);
        Ok(Some(event))
    }
}

impl<R: BufRead> Iterator for JsonlEvents<R> {
    type Item = Result<Event<Vec<f64>>, JsonlError>;

    /// The next event; after an error, `None`.
    fn next(&mut self) -> Option<Self::Item> {
        if self.failed {
            return None;
        }
        let next = self.next_event().transpose();
        if matches!(next, Some(Err(_))) {
            self.failed = true;
        }
        next
    }
}

fn error(name: &str, line: u64, field: Option<&str>, message: impl Into<String>) -> JsonlError {
    JsonlError { source_name: name.to_string(), line, field: field.map(str::to_string), message: message.into() }
}

/// At most 64 characters of a string from the input, for messages.
fn truncated(s: &str) -> String {
    match s.char_indices().nth(64) {
        Some((i, _)) => format!("{}...", &s[..i]),
        None => s.to_string(),
    }
}

/// Reads the next line (without its end) into `buf`, at most [`MAX_LINE_BYTES`] long.
fn next_line<'b, R: BufRead>(
    input: &mut R,
    buf: &'b mut Vec<u8>,
    line: &mut u64,
    name: &str,
) -> Result<Option<&'b str>, JsonlError> {
    buf.clear();
    let n = input
        .by_ref()
        .take(MAX_LINE_BYTES as u64 + 1)
        .read_until(b'\n', buf)
        .map_err(|e| error(name, *line + 1, None, format!("cannot read: {e}")))?;
    if n == 0 {
        return Ok(None);
    }
    *line += 1;
    if buf.last() == Some(&b'\n') {
        buf.pop();
        if buf.last() == Some(&b'\r') {
            buf.pop();
        }
    } else if buf.len() > MAX_LINE_BYTES {
        return Err(error(name, *line, None, format!("longer than {} MiB", MAX_LINE_BYTES >> 20)));
    }
    std::str::from_utf8(buf).map(Some).map_err(|e| error(name, *line, None, format!("not UTF-8: {e}")))
}

/// How one line is decoded: a type's own `Deserialize`, or an event payload of a kind.
trait Decode {
    type Out;
    fn decode<'de, D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Out, D::Error>;
}

struct Plain<T>(std::marker::PhantomData<T>);

impl<T: DeserializeOwned> Decode for Plain<T> {
    type Out = T;
    fn decode<'de, D: serde::Deserializer<'de>>(self, d: D) -> Result<T, D::Error> {
        T::deserialize(d)
    }
}

struct Payload(EventKind);

impl Decode for Payload {
    type Out = Event<Vec<f64>>;
    fn decode<'de, D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Out, D::Error> {
        Event::deserialize_payload(self.0, d)
    }
}

/// serde_json's message, with the column instead of "line 1 column N" (it counts lines within
/// the one line it was given).
fn json_message(e: &serde_json::Error) -> String {
    let text = e.to_string();
    match text.rfind(" at line 1 column") {
        Some(cut) if e.line() == 1 => format!("{} (column {})", &text[..cut], e.column()),
        _ => text,
    }
}

/// The `kind` of a line: the first JSON value read as an object (what follows it is left to
/// the strict decoder).
fn kind_of(text: &str) -> Result<Option<String>, String> {
    match serde_json::Deserializer::from_str(text).into_iter::<KindOnly>().next() {
        Some(Ok(k)) => Ok(k.kind),
        Some(Err(e)) => Err(format!("not a JSON object: {}", json_message(&e))),
        None => Err("not a JSON object".into()),
    }
}

/// Decodes one line, tracking the path of the failing field, and refusing fields the type does
/// not have (other than `kind`).
fn parse_strict<T: Decode>(text: &str, how: T) -> Result<T::Out, (Option<String>, String)> {
    let mut unknown: Option<String> = None;
    let mut note_unknown = |path: serde_ignored::Path<'_>| {
        let path = path.to_string();
        if path != "kind" && unknown.is_none() {
            unknown = Some(path);
        }
    };
    let mut track = serde_path_to_error::Track::new();
    let mut json = serde_json::Deserializer::from_str(text);
    let decoded = {
        let ignoring = serde_ignored::Deserializer::new(&mut json, &mut note_unknown);
        how.decode(serde_path_to_error::Deserializer::new(ignoring, &mut track))
    };
    let value = match decoded {
        Ok(v) => v,
        Err(e) => {
            let path = track.path().to_string();
            let mut message = json_message(&e);
            if let Some(u) = &unknown {
                message.push_str(&format!("; the line also has an unknown field `{}`", truncated(u)));
            }
            let field = if path != "." {
                Some(path)
            } else {
                // A missing field fails at the object; serde names it in the message.
                message.strip_prefix("missing field `").and_then(|m| m.split('`').next()).map(str::to_string)
            };
            return Err((field, message));
        }
    };
    json.end().map_err(|e| (None, format!("text after the JSON object (column {})", e.column())))?;
    if let Some(path) = unknown {
        return Err((Some(truncated(&path)), "unknown field (not in this kind's schema, see docs/format.md)".into()));
    }
    Ok(value)
}

/// Checks a header line and fills in what it left out; an error names the field.
fn header_from_line(h: HeaderLine) -> Result<RunHeader, (&'static str, String)> {
    if let Some(v) = h.format_version {
        if v == 0 || v > FORMAT_VERSION {
            return Err(("format_version", format!("{v} is not a format this build writes (1 to {FORMAT_VERSION})")));
        }
    }
    for (field, name) in [("planner", Some(&h.planner)), ("space", h.space.as_ref()), ("rng", h.rng.as_ref())] {
        if let Some(name) = name {
            if name.is_empty() || name.len() > MAX_NAME_LEN {
                return Err((field, format!("must be 1 to {MAX_NAME_LEN} bytes long")));
            }
        }
    }
    if let Some(info) = &h.space_info {
        if !(1..=MAX_STATE_DIM).contains(&info.dimension) {
            return Err(("space_info.dimension", format!("{} (1 to {MAX_STATE_DIM} accepted)", info.dimension)));
        }
        if info.coordinates.len() != info.dimension || info.wraps.len() != info.dimension {
            return Err((
                "space_info",
                format!(
                    "dimension {} but {} coordinate names and {} wrap flags",
                    info.dimension,
                    info.coordinates.len(),
                    info.wraps.len()
                ),
            ));
        }
        if let Some(space) = &h.space {
            if *space != info.name {
                return Err((
                    "space",
                    format!("`{}` but space_info names `{}`", truncated(space), truncated(&info.name)),
                ));
            }
        }
    }
    let space = match (&h.space, &h.space_info) {
        (Some(s), _) => s.clone(),
        (None, Some(info)) => info.name.clone(),
        (None, None) => return Err(("space", "missing (give `space` or `space_info`)".into())),
    };
    let map_hash = fnv1a_hex(h.map_source.as_bytes());
    if let Some(given) = &h.map_hash {
        if *given != map_hash {
            return Err((
                "map_hash",
                format!("`{}` does not match map_source (its hash is {map_hash})", truncated(given)),
            ));
        }
    }
    let params = h.params.unwrap_or_else(|| serde_json::Value::Object(Default::default()));
    let map_name = h.map_name.unwrap_or_default();
    let _ = h.rrtrace_version; // the file is written by this version, whoever wrote the stream
    Ok(RunHeader {
        rrtrace_version: VERSION.to_string(),
        format_version: FORMAT_VERSION,
        planner: h.planner,
        space,
        space_info: h.space_info,
        rng: h.rng.unwrap_or_else(|| "external".into()),
        seed: h.seed,
        params,
        map_name,
        map_hash,
        map_source: h.map_source,
        command_line: h.command_line,
    })
}
