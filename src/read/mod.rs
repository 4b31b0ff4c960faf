//! Readers: recordings back into events, so analysis, diffing and conversion work on any file.

mod mcap;
#[cfg(feature = "rrd")]
mod rrd;

pub use self::mcap::{read_mcap, Recording};
#[cfg(feature = "rrd")]
pub use self::rrd::rrd_content;

/// A recording could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("{path}: cannot read: {error}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        error: std::io::Error,
    },
    /// The MCAP structure is broken (truncated, bad CRC, bad record).
    #[error("{path}: corrupt or truncated MCAP after {records} records: {message}")]
    Corrupt {
        /// The file.
        path: String,
        /// Records read successfully before the problem.
        records: u64,
        /// What the MCAP reader said.
        message: String,
    },
    /// Not written by rrtrace (no `rrtrace` metadata record).
    #[error("{path}: not an rrtrace recording (no `rrtrace` metadata record)")]
    NotRrtrace {
        /// The file.
        path: String,
    },
    /// Written with an event format this build does not read.
    #[error(
        "{path}: recording has event format version {found} (rrtrace {writer}); this rrtrace reads version {supported}"
    )]
    Version {
        /// The file.
        path: String,
        /// Its format version.
        found: u32,
        /// The version of rrtrace that wrote it.
        writer: String,
        /// What this build reads.
        supported: u32,
    },
    /// A message did not decode as its topic's event.
    #[error("{path}: message {sequence} on {topic} does not decode: {message}")]
    Decode {
        /// The file.
        path: String,
        /// The topic.
        topic: String,
        /// The message's sequence number.
        sequence: u32,
        /// What serde said.
        message: String,
    },
}
