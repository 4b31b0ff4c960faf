//! rrtrace-rrd: the Rerun `.rrd` view of a run. [`sink::RrdSink`] draws the static world, the
//! tree growing on an `iteration` timeline, rejected edges, rewires, the path and the cost
//! plots with a default blueprint; [`read::rrd_content`] decodes a file back into sorted rows
//! (what the golden tests compare); [`RecorderRrd`] adds the view to a
//! [`Recorder`](rrtrace_core::recorder::Recorder). The only crate of rrtrace that builds the
//! rerun SDK.

// The core's modules under their own names, so this crate's paths read as the core's.
pub use rrtrace_core::{event, format, geometry, map, recording, space, view};

/// The sinks: the core's, and the `.rrd` view.
pub mod sink {
    pub use rrtrace_core::sink::*;
    mod rrd;
    mod rrd_blocks;
    mod rrd_columns;
    pub use self::rrd::{RrdSink, PATH_TIME_TIMELINE};
}

/// The readers: the core's, and the `.rrd` decoder.
pub mod read {
    pub use rrtrace_core::read::*;
    mod rrd;
    pub use self::rrd::rrd_content;
}

use rrtrace_core::recorder::RecorderBuilder;
use std::path::Path;

/// The `.rrd` view for a [`Recorder`](rrtrace_core::recorder::Recorder).
pub trait RecorderRrd: Sized {
    /// Also write the Rerun `.rrd` view to `path` (drawn every scene interval of the MCAP
    /// options, as the log's `/scene`).
    fn rrd(self, path: impl AsRef<Path>) -> Self;
}

impl RecorderRrd for RecorderBuilder<'_> {
    fn rrd(self, path: impl AsRef<Path>) -> Self {
        let path = path.as_ref().to_path_buf();
        self.extra_sink(Box::new(move |header, map, options| {
            let sink = sink::RrdSink::create(&path, header, map)?.with_scene_every(options.scene_every);
            Ok(Box::new(sink))
        }))
    }
}
