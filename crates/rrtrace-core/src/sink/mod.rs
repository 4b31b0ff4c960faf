//! Event sinks: where planner events go.
//!
//! Planners call [`EventSink::record`] only after [`EventSink::enabled`] says yes (see
//! [`emit!`](crate::emit)), so the no-op sink `()` compiles the instrumentation away.
//! File sinks ([`McapSink`], `RrdSink`) stream to disk as events arrive; an I/O error is
//! latched and returned by [`RecordingSink::finish`] so the planner never deals with I/O.

pub mod foxglove;
pub mod mcap;
pub mod scene;

pub use self::mcap::{McapOptions, McapSink, MCAP_LIBRARY, MCAP_PROFILE};

/// Topic and record names of rrtrace MCAP files (shared with the reader).
pub mod mcap_names {
    pub use super::mcap::{EVENTS_TOPIC, METADATA_NAME, SCENE_TOPIC, STATS_TOPIC};
}
pub use scene::{SceneTracker, TREE_CHUNK};

use crate::event::{Event, EventKind};

/// Builds an event only if the sink wants events: `emit!(sink, Event::Sample(...))`.
/// With the no-op sink `()` the whole statement compiles away.
#[macro_export]
macro_rules! emit {
    ($sink:expr, $event:expr) => {
        if $crate::sink::recording_on(&$sink) {
            $sink.record(&$event);
        }
    };
}

/// Whether to build events for `sink`. Always false when built with the `uninstrumented`
/// feature (used only to measure that instrumentation through `()` costs nothing).
#[inline(always)]
pub fn recording_on<Q, S: EventSink<Q> + ?Sized>(sink: &S) -> bool {
    !cfg!(feature = "uninstrumented") && sink.enabled()
}
use std::collections::BTreeMap;

/// Receives planner events.
pub trait EventSink<Q> {
    /// Whether events should be built at all. The planner skips building them when false.
    #[inline(always)]
    fn enabled(&self) -> bool {
        true
    }
    /// Takes one event.
    fn record(&mut self, event: &Event<Q>);
    /// Whether the run should stop: nobody is listening any more, or the sink cannot write.
    /// Planners check it once per iteration and end the run as `interrupted`.
    #[inline(always)]
    fn stop_requested(&self) -> bool {
        false
    }
}

/// The no-op sink: an unrecorded run.
impl<Q> EventSink<Q> for () {
    #[inline(always)]
    fn enabled(&self) -> bool {
        false
    }
    #[inline(always)]
    fn record(&mut self, _event: &Event<Q>) {}
}

impl<Q, S: EventSink<Q> + ?Sized> EventSink<Q> for &mut S {
    #[inline(always)]
    fn enabled(&self) -> bool {
        (**self).enabled()
    }
    #[inline(always)]
    fn record(&mut self, event: &Event<Q>) {
        (**self).record(event)
    }
    #[inline(always)]
    fn stop_requested(&self) -> bool {
        (**self).stop_requested()
    }
}

/// Fan-out: both sinks get every event.
impl<Q, A: EventSink<Q>, B: EventSink<Q>> EventSink<Q> for (A, B) {
    #[inline(always)]
    fn enabled(&self) -> bool {
        self.0.enabled() || self.1.enabled()
    }
    fn record(&mut self, event: &Event<Q>) {
        if self.0.enabled() {
            self.0.record(event);
        }
        if self.1.enabled() {
            self.1.record(event);
        }
    }
    #[inline(always)]
    fn stop_requested(&self) -> bool {
        self.0.stop_requested() || self.1.stop_requested()
    }
}

/// Optional sink: `None` is disabled.
impl<Q, S: EventSink<Q>> EventSink<Q> for Option<S> {
    #[inline(always)]
    fn enabled(&self) -> bool {
        self.as_ref().is_some_and(|s| s.enabled())
    }
    fn record(&mut self, event: &Event<Q>) {
        if let Some(s) = self {
            s.record(event);
        }
    }
    #[inline(always)]
    fn stop_requested(&self) -> bool {
        self.as_ref().is_some_and(|s| s.stop_requested())
    }
}

/// A sink that records `run_started` with the given parameters instead of the planner's own
/// (a run records the parameters of its whole spec, the same value its header carries; `None`
/// passes every event through).
#[derive(Debug)]
pub struct WithParams<S> {
    /// Where the events go.
    pub inner: S,
    /// The parameters `run_started` carries.
    pub params: Option<serde_json::Value>,
}

impl<Q: Clone, S: EventSink<Q>> EventSink<Q> for WithParams<S> {
    #[inline(always)]
    fn enabled(&self) -> bool {
        self.inner.enabled()
    }
    fn record(&mut self, event: &Event<Q>) {
        match (event, &self.params) {
            (Event::RunStarted(r), Some(params)) => {
                let mut r = r.clone();
                r.params = params.clone();
                self.inner.record(&Event::RunStarted(r));
            }
            _ => self.inner.record(event),
        }
    }
    #[inline(always)]
    fn stop_requested(&self) -> bool {
        self.inner.stop_requested()
    }
}

/// Collects events in memory (tests, small runs).
#[derive(Debug, Clone, Default)]
pub struct VecSink<Q>(pub Vec<Event<Q>>);

impl<Q: Clone> EventSink<Q> for VecSink<Q> {
    fn record(&mut self, event: &Event<Q>) {
        self.0.push(event.clone());
    }
}

/// Collects events of any space in recorded form (states as numbers), as a reader would
/// return them from a file (tests, analyses of in-memory runs).
#[derive(Debug, Clone, Default)]
pub struct RecordedSink(pub Vec<Event<Vec<f64>>>);

impl<Q: crate::space::State> EventSink<Q> for RecordedSink {
    fn record(&mut self, event: &Event<Q>) {
        if let Ok(e) = event.to_recorded() {
            self.0.push(e);
        }
    }
}

/// Counts events per kind (an array indexed by kind: an unrecorded run counts every event).
#[derive(Debug, Clone)]
pub struct CountingSink([u64; EventKind::ALL.len()]);

impl Default for CountingSink {
    fn default() -> Self {
        CountingSink([0; EventKind::ALL.len()])
    }
}

impl CountingSink {
    /// How many events of `kind` were recorded.
    pub fn get(&self, kind: EventKind) -> u64 {
        self.0[kind as usize]
    }

    /// Every kind with its count, in [`EventKind::ALL`]'s order (zeros included).
    pub fn counts(&self) -> impl Iterator<Item = (EventKind, u64)> + '_ {
        EventKind::ALL.iter().map(|&k| (k, self.get(k)))
    }

    /// The counts of the kinds that occurred.
    pub fn to_map(&self) -> BTreeMap<EventKind, u64> {
        self.counts().filter(|&(_, n)| n > 0).collect()
    }
}

impl<Q> EventSink<Q> for CountingSink {
    fn record(&mut self, event: &Event<Q>) {
        self.0[event.kind() as usize] += 1;
    }
}

/// A sink that writes a file and must be finished.
pub trait RecordingSink {
    /// Flushes and closes the file; returns the first error met while recording, if any.
    fn finish(self) -> Result<(), SinkError>;
}

/// A recording could not be written.
#[derive(Debug, thiserror::Error)]
pub enum SinkError {
    /// File creation or writing failed.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        error: std::io::Error,
    },
    /// The MCAP writer failed.
    #[error("{path}: MCAP write failed: {message}")]
    Mcap {
        /// The file.
        path: String,
        /// What the writer said.
        message: String,
    },
    /// The Rerun SDK failed.
    #[error("{path}: .rrd write failed: {message}")]
    Rrd {
        /// The file.
        path: String,
        /// What the SDK said.
        message: String,
    },
}
