//! Readers: recordings back into events, so analysis, diffing and conversion work on any file.

mod mcap;
mod record_check;
pub mod replay;
pub mod rewrite;
mod summary_record;
pub mod validate;

pub use self::mcap::{read_mcap, read_mcap_partial, ChunkCounts, McapEvents, Recording};
pub use self::replay::{replay, Observer, TreeState};
pub use self::summary_record::read_summary_record;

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
    /// The MCAP structure is broken (truncated, bad CRC, bad record). The events before it
    /// were read and are valid.
    #[error(
        "{path}: {what} MCAP: problem within the first {offset} bytes (after {records} records, {events} events recovered): {message}",
        what = if *truncated { "truncated" } else { "corrupt" }
    )]
    Corrupt {
        /// The file.
        path: String,
        /// Records read successfully before the problem.
        records: u64,
        /// Bytes of the file read when the problem was found.
        offset: u64,
        /// Planner events decoded before the problem.
        events: u64,
        /// Whether the file simply ends early (a killed run), rather than holding bad bytes.
        truncated: bool,
        /// What the MCAP reader said.
        message: String,
    },
    /// A Rerun `.rrd` file could not be decoded.
    #[error("{path}: corrupt or truncated .rrd after {records} messages: {message}")]
    RrdCorrupt {
        /// The file.
        path: String,
        /// Messages read successfully before the problem.
        records: u64,
        /// What the decoder said.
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
        "{path}: this recording uses event format version {found} (written by rrtrace {writer}), {age} this rrtrace, which reads version {supported}; {advice}",
        age = if found > supported { "newer than" } else { "older than" },
        advice = if found > supported { "upgrade rrtrace to read it" } else { "read it with the rrtrace version that wrote it" }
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
    /// A message decoded but breaks a rule of the format (see [`validate`]): an id that does
    /// not exist, a count that does not match, a coordinate that is not finite.
    #[error("{path}: message {sequence} on {topic} (log time {log_time} ns): field `{field}`: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// The topic.
        topic: String,
        /// The message's sequence number.
        sequence: u32,
        /// The message's log time, nanoseconds.
        log_time: u64,
        /// The offending field.
        field: String,
        /// What is wrong with it.
        message: String,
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
        /// What the decoder said.
        message: String,
    },
}
