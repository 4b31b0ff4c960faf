//! The recorder as a library: a planner outside this crate emits rrtrace events for its own
//! state type and gets the same MCAP log as our planners (and, with `rrtrace-rrd`'s
//! `RecorderRrd`, the same `.rrd` view: any [`ExtraSink`] can be added).
//!
//! ```
//! use rrtrace_core::event::{Event, NodeAdded, RunStarted, Sample};
//! use rrtrace_core::map::Map;
//! use rrtrace_core::recorder::Recorder;
//! use rrtrace_core::recording::RunHeader;
//! use rrtrace_core::space::{Point2Space, StateSpace};
//!
//! let map = Map::parse(include_str!("../../../maps/tutorial.toml"), "tutorial.toml").unwrap();
//! let header = RunHeader::new("my_planner", &map, Point2Space::new(map.bounds).info(), 7);
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("run.mcap");
//! let mut rec = Recorder::builder(header, &map).mcap(&path).create().unwrap();
//! let (start, goal) = ([map.start[0], map.start[1]], [map.goal[0], map.goal[1]]);
//! rec.try_record(&Event::RunStarted(Box::new(RunStarted {
//!     iteration: 0, planner: "my_planner".into(), space: "point2".into(), rng: "external".into(),
//!     seed: 7, params: serde_json::json!({}), start, goal,
//! }))).unwrap();
//! rec.try_record(&Event::NodeAdded(NodeAdded { iteration: 0, node: 0, parent: None, state: start, cost: 0.0, tree: 0 }))
//!     .unwrap();
//! rec.try_record(&Event::Sample(Sample { iteration: 1, state: [1.0, 2.0], goal_biased: false, tree: 0 })).unwrap();
//! // An event that does not fit the run so far is refused, naming the field. The recorder then
//! // takes no more events; `finish` completes the files with those before it and reports it.
//! let bad = Event::NodeAdded(NodeAdded { iteration: 1, node: 1, parent: Some(5), state: [1.0, 2.0], cost: 1.0, tree: 0 });
//! assert_eq!(rec.try_record(&bad).unwrap_err().field(), Some("parent"));
//! let err = rec.finish().unwrap_err();
//! assert_eq!(err.to_string(), "event 4 (node_added): field `parent`: node 5 does not exist (1 nodes added so far)");
//! let read = rrtrace_core::read::read_mcap(&path).unwrap();
//! assert_eq!(read.header.planner, "my_planner");
//! assert_eq!(read.events.len(), 3);
//! ```

use crate::event::Event;
use crate::format::MessageEncoding;
use crate::map::Map;
use crate::read::validate::{Validator, Violation};
use crate::recording::RunHeader;
use crate::sink::{EventSink, McapOptions, McapSink, RecordingSink, SinkError};
use crate::space::State;
use std::path::{Path, PathBuf};

/// An event was refused or a file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The event does not fit the run recorded so far (see [`crate::read::validate::Validator`]); it was
    /// not written.
    #[error("event {number} ({kind}): field `{}`: {}", .violation.field, .violation.message)]
    Invalid {
        /// Its position among the events offered, from 1.
        number: u64,
        /// Its kind.
        kind: &'static str,
        /// The rule it breaks.
        violation: Violation,
    },
    /// The event cannot be encoded (a state that does not serialize as numbers).
    #[error("event {number} ({kind}): cannot be encoded: {message}")]
    Encoding {
        /// Its position among the events offered, from 1.
        number: u64,
        /// Its kind.
        kind: &'static str,
        /// What the encoder said.
        message: String,
    },
    /// A file could not be written.
    #[error(transparent)]
    Sink(#[from] SinkError),
    /// A `.rrd` file was asked for, but this build has no `.rrd` support.
    #[error("{0}: this build has no .rrd support (built without the `rrd` feature)")]
    NoRrd(String),
}

/// A second file a [`Recorder`] writes besides the MCAP log, for any state type: events
/// arrive in recorded form (states as numbers). Every sink of recorded events that finishes
/// is one; `rrtrace-rrd` adds the `.rrd` view this way.
pub trait ExtraSink {
    /// Writes one event.
    fn record_recorded(&mut self, event: &Event<Vec<f64>>);
    /// Whether a write failed (the recorder then takes no more events).
    fn failed(&self) -> bool;
    /// Completes the file.
    fn finish_boxed(self: Box<Self>) -> Result<(), SinkError>;
}

impl<T: EventSink<Vec<f64>> + RecordingSink> ExtraSink for T {
    fn record_recorded(&mut self, event: &Event<Vec<f64>>) {
        self.record(event);
    }
    fn failed(&self) -> bool {
        self.stop_requested()
    }
    fn finish_boxed(self: Box<Self>) -> Result<(), SinkError> {
        (*self).finish()
    }
}

/// How an [`ExtraSink`] is made when the recorder is created: from the header, the map and
/// the MCAP options (whose scene interval the view shares).
pub type ExtraSinkMaker = Box<dyn FnOnce(&RunHeader, &Map, &McapOptions) -> Result<Box<dyn ExtraSink>, SinkError>>;

impl RecordError {
    /// The same refusal (the recorder keeps the original for [`Recorder::finish`]).
    fn refusal_copy(&self) -> RecordError {
        match self {
            RecordError::Invalid { number, kind, violation } => {
                RecordError::Invalid { number: *number, kind, violation: violation.clone() }
            }
            RecordError::Encoding { number, kind, message } => {
                RecordError::Encoding { number: *number, kind, message: message.clone() }
            }
            other => RecordError::Encoding { number: 0, kind: "", message: other.to_string() },
        }
    }

    /// The field at fault, for a refused event.
    pub fn field(&self) -> Option<&str> {
        match self {
            RecordError::Invalid { violation, .. } => Some(&violation.field),
            _ => None,
        }
    }
}

/// Where a [`Recorder`] writes, before it is created.
pub struct RecorderBuilder<'m> {
    header: RunHeader,
    map: &'m Map,
    mcap: Option<PathBuf>,
    options: McapOptions,
    extra: Vec<ExtraSinkMaker>,
    validate: bool,
}

impl std::fmt::Debug for RecorderBuilder<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RecorderBuilder")
            .field("header", &self.header)
            .field("mcap", &self.mcap)
            .field("options", &self.options)
            .field("extra_sinks", &self.extra.len())
            .field("validate", &self.validate)
            .finish_non_exhaustive()
    }
}

impl RecorderBuilder<'_> {
    /// Write the MCAP log (the canonical, deterministic file) to `path`.
    pub fn mcap(mut self, path: impl AsRef<Path>) -> Self {
        self.mcap = Some(path.as_ref().to_path_buf());
        self
    }

    /// The MCAP message encoding (protobuf by default).
    pub fn mcap_encoding(mut self, encoding: MessageEncoding) -> Self {
        self.options.encoding = encoding;
        self
    }

    /// How the MCAP log is written (encoding, event layout, scene interval).
    pub fn mcap_options(mut self, options: McapOptions) -> Self {
        self.options = options;
        self
    }

    /// Also write a second file, made by `make` when the recorder is created (the `.rrd`
    /// view: `rrtrace_rrd::RecorderRrd::rrd`).
    pub fn extra_sink(mut self, make: ExtraSinkMaker) -> Self {
        self.extra.push(make);
        self
    }

    /// Whether each event is checked against the run so far before it is written (on by
    /// default; it costs a conversion of the event to numbers). Off, the caller promises
    /// valid events (as `rrtrace record` does, having checked them itself); readers still
    /// check every file they open.
    pub fn validate(mut self, on: bool) -> Self {
        self.validate = on;
        self
    }

    /// Creates the files and writes their headers and the static world.
    pub fn create(self) -> Result<Recorder, RecordError> {
        let mcap = match &self.mcap {
            Some(path) => Some(McapSink::create_with(path, &self.header, self.map, self.options)?),
            None => None,
        };
        let mut extra = Vec::new();
        for make in self.extra {
            extra.push(make(&self.header, self.map, &self.options)?);
        }
        Ok(Recorder {
            validator: self.validate.then(|| Validator::new(&self.header)),
            header: self.header,
            mcap,
            extra,
            offered: 0,
            written: 0,
            error: None,
        })
    }
}

/// Records a run into MCAP and/or `.rrd`: the run header first (given at creation), then
/// events in order. It is an [`EventSink`] for any state type, so it can also be handed to
/// this crate's planners. After a refused event or a failed write it takes no more events
/// ([`EventSink::stop_requested`] turns true) and [`finish`](Recorder::finish) reports the
/// first error; the files are completed either way, with every event written before it.
pub struct Recorder {
    header: RunHeader,
    mcap: Option<McapSink>,
    extra: Vec<Box<dyn ExtraSink>>,
    validator: Option<Validator>,
    offered: u64,
    written: u64,
    error: Option<RecordError>,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("header", &self.header)
            .field("mcap", &self.mcap)
            .field("extra_sinks", &self.extra.len())
            .field("offered", &self.offered)
            .field("written", &self.written)
            .field("error", &self.error)
            .finish_non_exhaustive()
    }
}

impl Recorder {
    /// A recorder of the run `header` describes, on `map` (the world drawn and embedded).
    /// Make the header with [`RunHeader::new`].
    pub fn builder(header: RunHeader, map: &Map) -> RecorderBuilder<'_> {
        RecorderBuilder { header, map, mcap: None, options: McapOptions::default(), extra: Vec::new(), validate: true }
    }

    /// The header the files carry.
    pub fn header(&self) -> &RunHeader {
        &self.header
    }

    /// Events written so far.
    pub fn events_written(&self) -> u64 {
        self.written
    }

    /// Checks `event` against the run so far and writes it; a refused event is not written,
    /// and nor is any after it.
    pub fn try_record<Q: State>(&mut self, event: &Event<Q>) -> Result<(), RecordError> {
        if let Some(e) = &self.error {
            return Err(e.refusal_copy());
        }
        self.offered += 1;
        match self.check(event) {
            Err(e) => {
                let copy = e.refusal_copy();
                self.error = Some(e);
                Err(copy)
            }
            Ok(recorded) => {
                self.mcap.record(event);
                if let Some(recorded) = recorded {
                    for sink in &mut self.extra {
                        sink.record_recorded(&recorded);
                    }
                }
                self.written += 1;
                Ok(())
            }
        }
    }

    /// Checks `event` (when validating); its recorded form when it was made or an extra sink
    /// needs it.
    fn check<Q: State>(&mut self, event: &Event<Q>) -> Result<Option<Event<Vec<f64>>>, RecordError> {
        if self.validator.is_none() && self.extra.is_empty() {
            return Ok(None);
        }
        let (number, kind) = (self.offered, event.kind().name());
        let recorded =
            event.to_recorded().map_err(|e| RecordError::Encoding { number, kind, message: e.to_string() })?;
        if let Some(validator) = &mut self.validator {
            validator.check(&recorded).map_err(|violation| RecordError::Invalid { number, kind, violation })?;
        }
        Ok(Some(recorded))
    }

    /// Completes the files; the number of events written, or the first error (a refused
    /// event, or a write that failed). The files are complete and readable in both cases.
    pub fn finish(self) -> Result<u64, RecordError> {
        let mcap = self.mcap.map(RecordingSink::finish).transpose();
        let extra: Result<Vec<()>, SinkError> = self.extra.into_iter().map(ExtraSink::finish_boxed).collect();
        if let Some(e) = self.error {
            return Err(e);
        }
        mcap?;
        extra?;
        Ok(self.written)
    }
}

impl<Q: State> EventSink<Q> for Recorder {
    fn record(&mut self, event: &Event<Q>) {
        let _ = self.try_record(event);
    }

    fn stop_requested(&self) -> bool {
        self.error.is_some() || EventSink::<Q>::stop_requested(&self.mcap) || self.extra.iter().any(|s| s.failed())
    }
}
