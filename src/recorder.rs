//! The recorder as a library: a planner outside this crate emits rrtrace events for its own
//! state type and gets the same MCAP log and `.rrd` view as our planners.
//!
//! ```
//! use rrtrace::event::{Event, NodeAdded, RunStarted, Sample};
//! use rrtrace::map::Map;
//! use rrtrace::recorder::Recorder;
//! use rrtrace::recording::RunHeader;
//! use rrtrace::space::{Point2Space, StateSpace};
//!
//! let map = Map::parse(include_str!("../maps/tutorial.toml"), "tutorial.toml").unwrap();
//! let header = RunHeader::new("my_planner", &map, Point2Space::new(map.bounds).info(), 7);
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("run.mcap");
//! let mut rec = Recorder::builder(header, &map).mcap(&path).create().unwrap();
//! let (start, goal) = ([map.start[0], map.start[1]], [map.goal[0], map.goal[1]]);
//! rec.try_record(&Event::RunStarted(RunStarted {
//!     iteration: 0, planner: "my_planner".into(), space: "point2".into(), rng: "external".into(),
//!     seed: 7, params: serde_json::json!({}), start, goal,
//! })).unwrap();
//! rec.try_record(&Event::NodeAdded(NodeAdded { iteration: 0, node: 0, parent: None, state: start, cost: 0.0, tree: 0 }))
//!     .unwrap();
//! rec.try_record(&Event::Sample(Sample { iteration: 1, state: [1.0, 2.0], goal_biased: false, tree: 0 })).unwrap();
//! // An event that does not fit the run so far is refused, naming the field. The recorder then
//! // takes no more events; `finish` completes the files with those before it and reports it.
//! let bad = Event::NodeAdded(NodeAdded { iteration: 1, node: 1, parent: Some(5), state: [1.0, 2.0], cost: 1.0, tree: 0 });
//! assert_eq!(rec.try_record(&bad).unwrap_err().field(), Some("parent"));
//! let err = rec.finish().unwrap_err();
//! assert_eq!(err.to_string(), "event 4 (node_added): field `parent`: node 5 does not exist (1 nodes added so far)");
//! let read = rrtrace::read::read_mcap(&path).unwrap();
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
#[derive(Debug)]
pub struct RecorderBuilder<'m> {
    header: RunHeader,
    map: &'m Map,
    mcap: Option<PathBuf>,
    options: McapOptions,
    rrd: Option<PathBuf>,
    validate: bool,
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

    /// Write the Rerun `.rrd` view to `path` (needs the `rrd` feature).
    pub fn rrd(mut self, path: impl AsRef<Path>) -> Self {
        self.rrd = Some(path.as_ref().to_path_buf());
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
        #[cfg(feature = "rrd")]
        let rrd = match &self.rrd {
            Some(path) => Some(
                crate::sink::RrdSink::create(path, &self.header, self.map)?.with_scene_every(self.options.scene_every),
            ),
            None => None,
        };
        #[cfg(not(feature = "rrd"))]
        if let Some(path) = &self.rrd {
            return Err(RecordError::NoRrd(path.display().to_string()));
        }
        Ok(Recorder {
            validator: self.validate.then(|| Validator::new(&self.header)),
            header: self.header,
            mcap,
            #[cfg(feature = "rrd")]
            rrd,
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
#[derive(Debug)]
pub struct Recorder {
    header: RunHeader,
    mcap: Option<McapSink>,
    #[cfg(feature = "rrd")]
    rrd: Option<crate::sink::RrdSink>,
    validator: Option<Validator>,
    offered: u64,
    written: u64,
    error: Option<RecordError>,
}

impl Recorder {
    /// A recorder of the run `header` describes, on `map` (the world drawn and embedded).
    /// Make the header with [`RunHeader::new`].
    pub fn builder(header: RunHeader, map: &Map) -> RecorderBuilder<'_> {
        RecorderBuilder { header, map, mcap: None, options: McapOptions::default(), rrd: None, validate: true }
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
            Ok(()) => {
                self.mcap.record(event);
                #[cfg(feature = "rrd")]
                self.rrd.record(event);
                self.written += 1;
                Ok(())
            }
        }
    }

    fn check<Q: State>(&mut self, event: &Event<Q>) -> Result<(), RecordError> {
        let Some(validator) = &mut self.validator else {
            return Ok(());
        };
        let (number, kind) = (self.offered, event.kind().name());
        let recorded =
            event.to_recorded().map_err(|e| RecordError::Encoding { number, kind, message: e.to_string() })?;
        validator.check(&recorded).map_err(|violation| RecordError::Invalid { number, kind, violation })
    }

    /// Completes the files; the number of events written, or the first error (a refused
    /// event, or a write that failed). The files are complete and readable in both cases.
    pub fn finish(self) -> Result<u64, RecordError> {
        let mcap = self.mcap.map(RecordingSink::finish).transpose();
        #[cfg(feature = "rrd")]
        let rrd = self.rrd.map(RecordingSink::finish).transpose();
        #[cfg(not(feature = "rrd"))]
        let rrd: Result<Option<()>, SinkError> = Ok(None);
        if let Some(e) = self.error {
            return Err(e);
        }
        mcap?;
        rrd?;
        Ok(self.written)
    }
}

impl<Q: State> EventSink<Q> for Recorder {
    fn record(&mut self, event: &Event<Q>) {
        let _ = self.try_record(event);
    }

    fn stop_requested(&self) -> bool {
        #[cfg(feature = "rrd")]
        let rrd_stopped = EventSink::<Q>::stop_requested(&self.rrd);
        #[cfg(not(feature = "rrd"))]
        let rrd_stopped = false;
        self.error.is_some() || EventSink::<Q>::stop_requested(&self.mcap) || rrd_stopped
    }
}
