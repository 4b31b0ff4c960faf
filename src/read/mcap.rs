//! MCAP back into events, streaming.
//!
//! [`McapEvents`] reads a file in fixed-size blocks through mcap's sans-io `LinearReader`,
//! validating every chunk's CRC before any of its messages are returned, and yields planner
//! events one at a time: memory stays bounded by one chunk (256 KiB) plus one block, however long
//! the recording. A truncated or corrupt file ends the stream; the events read until then stay
//! valid and the error says what went wrong and where ([`McapEvents::finish`]).

use super::validate::Validator;
use super::ReadError;
use crate::event::{Event, EventKind, FORMAT_VERSION, MIN_FORMAT_VERSION};
use crate::format::METADATA_NAME;
use crate::recording::RunHeader;
use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::McapError;
use std::collections::BTreeMap;
use std::io::Read;
use std::path::Path;

/// A decoded recording: the run's inputs and its planner events in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// The run's inputs.
    pub header: RunHeader,
    /// Planner events (scene and stats topics are derived data and are not returned).
    pub events: Vec<Event<Vec<f64>>>,
}

/// Bytes read from the file per request.
const BLOCK: usize = 64 * 1024;

/// The largest record (or chunk, compressed or not) accepted. rrtrace writes 256 KiB chunks and
/// small metadata; a corrupt length field beyond this is reported instead of allocated.
const RECORD_LIMIT: usize = 64 << 20;

/// A chunk may decompress to at most this many times its size in the file (or to
/// [`SMALL_CHUNK`], whichever is larger): a zstd bomb of a few kilobytes must not become
/// gigabytes of events. rrtrace's own chunks compress 3 to 10 times.
pub const MAX_CHUNK_RATIO: u64 = 50;

/// Chunks up to this size decompressed are accepted whatever their ratio.
pub const SMALL_CHUNK: u64 = 1 << 20;

/// Watches the top-level record framing of the bytes as they are read and rejects a chunk
/// whose header claims more decompressed bytes than [`MAX_CHUNK_RATIO`] allows, before the MCAP
/// reader allocates or inflates anything. Needs no buffer beyond one chunk header.
#[derive(Debug)]
struct ChunkGuard {
    /// Bytes of the stream seen.
    pos: u64,
    /// Where the current record started and where the next one starts.
    record_start: u64,
    next_record: u64,
    /// The current record's first bytes: opcode, length, and (chunks) the header fields up to
    /// the uncompressed size.
    head: [u8; 33],
    head_len: usize,
}

impl Default for ChunkGuard {
    fn default() -> Self {
        ChunkGuard { pos: 0, record_start: 0, next_record: 0, head: [0; 33], head_len: 0 }
    }
}

impl ChunkGuard {
    const MAGIC: u64 = 8;

    fn feed(&mut self, bytes: &[u8]) -> Result<(), String> {
        let mut i = 0;
        while i < bytes.len() {
            if self.pos < Self::MAGIC {
                let n = ((Self::MAGIC - self.pos) as usize).min(bytes.len() - i);
                i += n;
                self.pos += n as u64;
                if self.pos == Self::MAGIC {
                    self.record_start = Self::MAGIC;
                    self.next_record = u64::MAX; // unknown until the length is read
                    self.head_len = 0;
                }
                continue;
            }
            if self.pos == self.next_record {
                self.record_start = self.pos;
                self.next_record = u64::MAX;
                self.head_len = 0;
            }
            let collecting = self.head_len < 9 || (self.head[0] == 0x06 && self.head_len < self.head.len());
            if !collecting {
                // Skip to the next record (or to the end of these bytes).
                let n = (self.next_record.saturating_sub(self.pos)).min((bytes.len() - i) as u64) as usize;
                i += n;
                self.pos += n as u64;
                continue;
            }
            self.head[self.head_len] = bytes[i];
            self.head_len += 1;
            i += 1;
            self.pos += 1;
            if self.head_len == 9 {
                let len = u64::from_le_bytes(self.head[1..9].try_into().unwrap_or([0; 8]));
                self.next_record = self.record_start.saturating_add(9).saturating_add(len);
            }
            if self.head[0] == 0x06 && self.head_len == self.head.len() {
                let len = self.next_record - self.record_start - 9;
                let uncompressed = u64::from_le_bytes(self.head[25..33].try_into().unwrap_or([0; 8]));
                if uncompressed > SMALL_CHUNK.max(len.saturating_mul(MAX_CHUNK_RATIO)) {
                    return Err(format!(
                        "the chunk at byte {} claims {uncompressed} bytes decompressed from {len} (more than {MAX_CHUNK_RATIO} times its size)",
                        self.record_start
                    ));
                }
            }
        }
        Ok(())
    }
}

/// A streaming reader of an rrtrace `.mcap` file: the header on opening, then planner events
/// as an iterator. Iteration stops at the end of the file or at the first problem; call
/// [`McapEvents::finish`] to learn which.
pub struct McapEvents {
    path: String,
    file: Box<dyn Read>,
    reader: LinearReader,
    guard: ChunkGuard,
    /// Bytes handed to the MCAP reader so far.
    offset: u64,
    /// Records read so far (top-level and inside chunks).
    records: u64,
    /// Each channel seen so far.
    topics: BTreeMap<u16, ChannelInfo>,
    header: RunHeader,
    /// Events decoded so far.
    events: u64,
    /// Every event is checked against what the file held before it (untrusted input).
    validator: Validator,
    /// What stopped iteration early, if anything.
    error: Option<ReadError>,
    done: bool,
}

impl std::fmt::Debug for McapEvents {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapEvents").field("path", &self.path).field("offset", &self.offset).finish_non_exhaustive()
    }
}

/// What the reader knows of a channel, worked out once from its record.
#[derive(Debug, Clone)]
struct ChannelInfo {
    topic: String,
    /// The event kind its messages are (`None`: a derived topic such as `/scene`, skipped).
    kind: Option<EventKind>,
    /// Its message encoding.
    encoding: String,
}

impl ChannelInfo {
    fn of(c: &mcap::records::Channel) -> Self {
        ChannelInfo {
            topic: c.topic.to_string(),
            kind: EventKind::from_topic(&c.topic),
            encoding: c.message_encoding.to_string(),
        }
    }
}

/// One step of the low-level loop.
enum Step {
    Record(Record<'static>),
    End,
}

impl McapEvents {
    /// Opens `path` and reads up to the run header (the `rrtrace` metadata record, written
    /// before any event). Fails if the file cannot be read, is not an rrtrace recording, was
    /// written in another event format version, or breaks off before its header.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, ReadError> {
        let path_str = path.as_ref().display().to_string();
        let file =
            std::fs::File::open(path.as_ref()).map_err(|error| ReadError::Io { path: path_str.clone(), error })?;
        Self::from_reader(Box::new(std::io::BufReader::new(file)), path_str)
    }

    /// As [`McapEvents::open`], from any byte source; `name` is used in messages.
    pub fn from_reader(file: Box<dyn Read>, name: String) -> Result<Self, ReadError> {
        let options = LinearReaderOptions::default()
            .with_prevalidate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_record_length_limit(RECORD_LIMIT);
        let mut me = McapEvents {
            path: name,
            file,
            reader: LinearReader::new_with_options(options),
            guard: ChunkGuard::default(),
            offset: 0,
            records: 0,
            topics: BTreeMap::new(),
            header: RunHeader::default(),
            events: 0,
            validator: Validator::new(&RunHeader::default()),
            error: None,
            done: false,
        };
        loop {
            match me.step()? {
                Step::End => return Err(ReadError::NotRrtrace { path: me.path }),
                Step::Record(Record::Metadata(m)) if m.name == METADATA_NAME => {
                    let found: u32 = m.metadata.get("format_version").and_then(|v| v.parse().ok()).unwrap_or(0);
                    let writer = m.metadata.get("rrtrace_version").cloned().unwrap_or_default();
                    if !(MIN_FORMAT_VERSION..=FORMAT_VERSION).contains(&found) {
                        return Err(ReadError::Version { path: me.path, found, writer, supported: FORMAT_VERSION });
                    }
                    let Some(text) = m.metadata.get("header") else {
                        return Err(ReadError::NotRrtrace { path: me.path });
                    };
                    me.header = serde_json::from_str::<RunHeader>(text).map_err(|e| ReadError::Decode {
                        path: me.path.clone(),
                        topic: "metadata rrtrace".into(),
                        sequence: 0,
                        message: e.to_string(),
                    })?;
                    me.validator = Validator::new(&me.header);
                    return Ok(me);
                }
                Step::Record(Record::Channel(c)) => {
                    me.topics.insert(c.id, ChannelInfo::of(&c));
                }
                Step::Record(Record::Message { .. }) => {
                    // Messages before the header: not something rrtrace writes.
                    return Err(ReadError::NotRrtrace { path: me.path });
                }
                Step::Record(_) => {}
            }
        }
    }

    /// The run's inputs.
    pub fn header(&self) -> &RunHeader {
        &self.header
    }

    /// Bytes of the file consumed so far.
    pub fn offset(&self) -> u64 {
        self.offset
    }

    /// Events returned so far.
    pub fn events_read(&self) -> u64 {
        self.events
    }

    /// Ends reading: `Ok` if the whole file was read cleanly, else the problem that stopped
    /// iteration (the events returned before it are valid: a partial recording).
    pub fn finish(self) -> Result<(), ReadError> {
        match self.error {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// The problem that stopped iteration, if any (without consuming the reader).
    pub fn error(&self) -> Option<&ReadError> {
        self.error.as_ref()
    }

    fn corrupt(&self, e: &McapError) -> ReadError {
        let truncated = matches!(e, McapError::UnexpectedEof | McapError::UnexpectedEoc);
        if truncated && self.offset == 0 {
            return self.refuse(0, "the file is empty: not an MCAP recording".into());
        }
        ReadError::Corrupt {
            path: self.path.clone(),
            records: self.records,
            offset: self.offset,
            events: self.events,
            truncated,
            message: e.to_string(),
        }
    }

    /// A corrupt file refused by rrtrace's own checks, `ahead` bytes past the offset so far.
    fn refuse(&self, ahead: u64, message: String) -> ReadError {
        ReadError::Corrupt {
            path: self.path.clone(),
            records: self.records,
            offset: self.offset + ahead,
            events: self.events,
            truncated: false,
            message,
        }
    }

    /// Advances the MCAP reader to its next record (feeding it file blocks as it asks).
    fn step(&mut self) -> Result<Step, ReadError> {
        loop {
            let event = match self.reader.next_event() {
                None => return Ok(Step::End),
                Some(Err(e)) => return Err(self.corrupt(&e)),
                Some(Ok(ev)) => ev,
            };
            match event {
                LinearReadEvent::ReadRequest(n) => {
                    // At most a block at a time: the reader asks again for the rest.
                    let want = n.clamp(1, BLOCK);
                    let buf = self.reader.insert(want);
                    let got = loop {
                        match self.file.read(buf) {
                            Ok(k) => break k,
                            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                            Err(error) => return Err(ReadError::Io { path: self.path.clone(), error }),
                        }
                    };
                    if let Err(message) = self.guard.feed(&buf[..got]) {
                        return Err(self.refuse(got as u64, message));
                    }
                    self.reader.notify_read(got);
                    self.offset += got as u64;
                }
                LinearReadEvent::Record { data, opcode } => {
                    // The reader inflates top-level chunks itself; a chunk record among a chunk's
                    // records is nested, which no writer produces.
                    if opcode == 0x06 {
                        return Err(self.refuse(0, "a chunk record inside a chunk".into()));
                    }
                    // A message on a derived topic (the scene, stats): counted, not parsed.
                    if opcode == 0x05 && data.len() >= 2 {
                        let channel = u16::from_le_bytes([data[0], data[1]]);
                        if self.topics.get(&channel).is_some_and(|c| c.kind.is_none()) {
                            self.records += 1;
                            continue;
                        }
                    }
                    if let Err(message) = super::record_check::check_record(opcode, data) {
                        return Err(self.refuse(0, message));
                    }
                    let rec = mcap::parse_record(opcode, data).map(|r| r.into_owned());
                    let rec = match rec {
                        Ok(r) => r,
                        Err(e) => return Err(self.corrupt(&e)),
                    };
                    self.records += 1;
                    return Ok(Step::Record(rec));
                }
            }
        }
    }

    fn next_event(&mut self) -> Result<Option<Event<Vec<f64>>>, ReadError> {
        loop {
            match self.step()? {
                Step::End => return Ok(None),
                Step::Record(Record::Channel(c)) => {
                    self.topics.insert(c.id, ChannelInfo::of(&c));
                }
                Step::Record(Record::Message { header: mh, data }) => {
                    let Some(ChannelInfo { topic, kind: Some(kind), encoding }) = self.topics.get(&mh.channel_id)
                    else {
                        continue;
                    };
                    let kind = *kind;
                    let decoded = match encoding.as_str() {
                        "protobuf" => Event::from_payload_proto(kind, &data).map_err(|e| e.to_string()),
                        "json" => Event::from_payload_json(kind, &data).map_err(|e| e.to_string()),
                        other => Err(format!("message encoding `{other}` (rrtrace reads protobuf and json)")),
                    };
                    let ev = decoded.map_err(|message| ReadError::Decode {
                        path: self.path.clone(),
                        topic: topic.clone(),
                        sequence: mh.sequence,
                        message,
                    })?;
                    self.validator.check(&ev).map_err(|v| ReadError::Invalid {
                        path: self.path.clone(),
                        topic: topic.clone(),
                        sequence: mh.sequence,
                        log_time: mh.log_time,
                        field: v.field,
                        message: v.message,
                    })?;
                    self.events += 1;
                    return Ok(Some(ev));
                }
                Step::Record(_) => {}
            }
        }
    }
}

impl Iterator for McapEvents {
    type Item = Event<Vec<f64>>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        match self.next_event() {
            Ok(Some(e)) => Some(e),
            Ok(None) => {
                self.done = true;
                None
            }
            Err(e) => {
                self.done = true;
                self.error = Some(e);
                None
            }
        }
    }
}

/// Reads a whole rrtrace `.mcap` file into memory (checking chunk CRCs). For large files
/// prefer [`McapEvents`], which streams.
pub fn read_mcap(path: impl AsRef<Path>) -> Result<Recording, ReadError> {
    let mut reader = McapEvents::open(path)?;
    let events: Vec<_> = reader.by_ref().collect();
    let header = reader.header().clone();
    reader.finish()?;
    Ok(Recording { header, events })
}

/// Reads as much of a recording as is intact: the recording (possibly partial) and the
/// problem that cut it short, if any. Fails only if not even the header can be read.
pub fn read_mcap_partial(path: impl AsRef<Path>) -> Result<(Recording, Option<ReadError>), ReadError> {
    let mut reader = McapEvents::open(path)?;
    let events: Vec<_> = reader.by_ref().collect();
    let header = reader.header().clone();
    Ok((Recording { header, events }, reader.finish().err()))
}
