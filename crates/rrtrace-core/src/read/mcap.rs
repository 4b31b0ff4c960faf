//! MCAP back into events, streaming.
//!
//! [`McapEvents`] reads a file in fixed-size blocks through mcap's sans-io `LinearReader`,
//! validating every chunk's CRC before any of its messages are returned, and yields planner
//! events one at a time: memory stays bounded by one chunk as stored and the same chunk
//! inflated (256 KiB for rrtrace's files), plus one block, however long the recording. A truncated or corrupt file ends the stream; the events read until then stay
//! valid and the error says what went wrong and where ([`McapEvents::finish`]).

use super::validate::Validator;
use super::ReadError;
use crate::event::{Event, EventKind, FORMAT_VERSION, MIN_FORMAT_VERSION};
use crate::format::{EVENTS_TOPIC, METADATA_NAME};
use crate::recording::RunHeader;
use mcap::records::{MessageHeader, Record};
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

/// Why [`ChunkGuard`] stopped the read.
#[derive(Debug)]
enum GuardStop {
    /// A chunk whose header still holds the writer's placeholders (all ones): the mcap
    /// writer streams a chunk after a placeholder header and fills the header in when the
    /// chunk is complete, in more than one write, so a run killed in between leaves a real
    /// length and a placeholder size. The file ends there, as if truncated.
    Unfinished,
    /// A chunk that claims too much decompressed data.
    Refused(String),
}

impl ChunkGuard {
    const MAGIC: u64 = 8;

    fn feed(&mut self, bytes: &[u8]) -> Result<(), GuardStop> {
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
                if uncompressed == u64::MAX {
                    return Err(GuardStop::Unfinished);
                }
                if uncompressed > SMALL_CHUNK.max(len.saturating_mul(MAX_CHUNK_RATIO)) {
                    return Err(GuardStop::Refused(format!(
                        "the chunk at byte {} claims {uncompressed} bytes decompressed from {len} (more than {MAX_CHUNK_RATIO} times its size)",
                        self.record_start
                    )));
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
    file: Box<dyn Read + Send>,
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
    /// A chunk met in the stream, held until the message indexes after it tell its channels.
    held: Option<HeldChunk>,
    /// The records of the chunk being read, inflated, and the position of the next one.
    inflated: Vec<u8>,
    inflated_at: usize,
    /// The data of the last message returned (reused).
    message: Vec<u8>,
    /// What the MCAP reader returned after a held chunk, to be handled once the chunk's
    /// records have been.
    after: Option<After>,
    /// The MCAP reader has reached the end of the file.
    reader_done: bool,
    chunks: ChunkCounts,
    /// The batch message being read, if any (its data is `message`).
    batch: Option<Batch>,
    /// Reading ahead on a thread of its own ([`McapEvents::ahead`]): this reader is then a
    /// shell that hands out what the thread decoded, until it takes the thread's reader back.
    ahead: Option<Box<Ahead>>,
    /// Set by a reader working for [`Ahead`]: where it has read to, for the shell's
    /// [`McapEvents::offset`].
    shared_offset: Option<std::sync::Arc<std::sync::atomic::AtomicU64>>,
}

/// Events decoded per hand-over from the read-ahead thread.
const AHEAD_BATCH: usize = 4096;
/// Hand-overs that may wait for the consumer: memory stays bounded (about 5 MB of events).
const AHEAD_IN_FLIGHT: usize = 4;

/// The consumer's side of a reader working on another thread.
struct Ahead {
    batches: std::sync::mpsc::Receiver<Vec<Event<Vec<f64>>>>,
    current: std::vec::IntoIter<Event<Vec<f64>>>,
    worker: std::thread::JoinHandle<McapEvents>,
    /// Events handed out so far.
    events: u64,
    offset: std::sync::Arc<std::sync::atomic::AtomicU64>,
}

/// A batch message being read out one event at a time.
#[derive(Debug)]
struct Batch {
    topic: String,
    sequence: u32,
    log_time: u64,
    /// Events of the batch returned so far.
    index: usize,
    /// Protobuf: where the next element starts in the message. JSON: the decoded events left.
    rest: BatchRest,
}

#[derive(Debug)]
enum BatchRest {
    Protobuf(usize),
    Json(std::collections::VecDeque<Event<Vec<f64>>>),
}

/// How many chunks a reader inflated and how many it skipped as holding only derived topics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ChunkCounts {
    /// Chunks inflated and read.
    pub inflated: u64,
    /// Chunks skipped unread (their message indexes named only `/scene` and the stats).
    pub skipped: u64,
}

/// A chunk record (its body, as in the file) and the channels its message indexes name.
#[derive(Debug)]
struct HeldChunk {
    body: Vec<u8>,
    /// Channel ids of the message index records read after it.
    channels: Vec<u16>,
}

/// Something the MCAP reader returned while a chunk was held.
#[derive(Debug)]
enum After {
    /// A top-level record: opcode and body.
    Record(u8, Vec<u8>),
    /// A problem reading on: reported after the held chunk's events.
    Error(ReadError),
}

/// A message record's fixed fields: channel id, sequence, log time, publish time.
const MESSAGE_HEADER: usize = 2 + 4 + 8 + 8;

/// A record checked and parsed, its data (for a message) still in the buffer it was read from.
enum Parsed<'a> {
    /// A message on a derived topic.
    Skip,
    Record(Record<'static>),
    Message(MessageHeader, &'a [u8]),
}

impl Parsed<'_> {
    /// The step to return (a message's data copied into `message`), `None` if skipped.
    fn into_step(self, message: &mut Vec<u8>) -> Option<Step> {
        match self {
            Parsed::Skip => None,
            Parsed::Record(r) => Some(Step::Record(r)),
            Parsed::Message(header, data) => {
                message.clear();
                message.extend_from_slice(data);
                Some(Step::Message(header))
            }
        }
    }
}

/// Why a record was refused.
enum Refusal {
    /// rrtrace's own length checks.
    Check(String),
    /// The `mcap` crate's parser.
    Parse(McapError),
}

impl std::fmt::Debug for McapEvents {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapEvents").field("path", &self.path).field("offset", &self.offset).finish_non_exhaustive()
    }
}

/// What a channel's messages hold.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Role {
    /// One event of this kind each (format 3, and the per-kind layout).
    Kind(EventKind),
    /// A batch of events (`/planner/events`).
    Batch,
    /// Derived data (`/scene`, the stats) or a topic rrtrace does not know: skipped.
    Derived,
}

/// What the reader knows of a channel, worked out once from its record.
#[derive(Debug, Clone)]
struct ChannelInfo {
    topic: String,
    role: Role,
    /// Its message encoding, or the name of one rrtrace does not read.
    encoding: Result<Encoding, String>,
}

/// A message encoding rrtrace reads.
#[derive(Debug, Clone, Copy)]
enum Encoding {
    Protobuf,
    Json,
}

impl ChannelInfo {
    fn of(c: &mcap::records::Channel) -> Self {
        ChannelInfo {
            topic: c.topic.to_string(),
            role: if c.topic == EVENTS_TOPIC {
                Role::Batch
            } else {
                EventKind::from_topic(&c.topic).map_or(Role::Derived, Role::Kind)
            },
            encoding: match c.message_encoding.as_str() {
                "protobuf" => Ok(Encoding::Protobuf),
                "json" => Ok(Encoding::Json),
                other => Err(other.to_string()),
            },
        }
    }
}

/// One step of the low-level loop.
enum Step {
    Record(Record<'static>),
    /// A message on an event channel; its data is in `McapEvents::message`.
    Message(MessageHeader),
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
    pub fn from_reader(file: Box<dyn Read + Send>, name: String) -> Result<Self, ReadError> {
        let options = LinearReaderOptions::default()
            .with_prevalidate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_record_length_limit(RECORD_LIMIT)
            // Chunks are inflated here, only those holding events (see `HeldChunk`).
            .with_emit_chunks(true);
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
            held: None,
            message: Vec::new(),
            inflated: Vec::new(),
            inflated_at: 0,
            after: None,
            reader_done: false,
            chunks: ChunkCounts::default(),
            batch: None,
            ahead: None,
            shared_offset: None,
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
                Step::Record(Record::Message { .. }) | Step::Message(_) => {
                    // Messages before the header: not something rrtrace writes.
                    return Err(ReadError::NotRrtrace { path: me.path });
                }
                Step::Record(_) => {}
            }
        }
    }

    /// As [`McapEvents::open`], decoding ahead on a thread of its own ([`McapEvents::ahead`]).
    pub fn open_ahead(path: impl AsRef<Path>) -> Result<Self, ReadError> {
        Self::open(path)?.ahead()
    }

    /// Moves the reading (file, inflating, decoding, checking) to a thread of its own, which
    /// hands the events over in batches, at most a few batches ahead: the caller's own work
    /// on each event overlaps the decoding. The events, their order, and where and how a
    /// damaged file stops them are the same as reading on the caller's thread.
    pub fn ahead(mut self) -> Result<Self, ReadError> {
        if self.ahead.is_some() || self.done {
            return Ok(self);
        }
        let offset = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(self.offset));
        let mut shell = McapEvents {
            path: self.path.clone(),
            file: Box::new(std::io::empty()),
            reader: LinearReader::new(),
            guard: ChunkGuard::default(),
            offset: self.offset,
            records: self.records,
            topics: BTreeMap::new(),
            header: self.header.clone(),
            events: self.events,
            validator: Validator::new(&self.header),
            error: None,
            done: false,
            held: None,
            inflated: Vec::new(),
            inflated_at: 0,
            message: Vec::new(),
            after: None,
            reader_done: true,
            chunks: ChunkCounts::default(),
            batch: None,
            ahead: None,
            shared_offset: None,
        };
        self.shared_offset = Some(offset.clone());
        let (tx, batches) = std::sync::mpsc::sync_channel::<Vec<Event<Vec<f64>>>>(AHEAD_IN_FLIGHT);
        let path = self.path.clone();
        let worker = std::thread::Builder::new()
            .name("mcap-reader".into())
            .spawn(move || {
                let mut reader = self;
                loop {
                    let batch: Vec<_> = reader.by_ref().take(AHEAD_BATCH).collect();
                    if let Some(at) = &reader.shared_offset {
                        at.store(reader.offset, std::sync::atomic::Ordering::Relaxed);
                    }
                    if batch.is_empty() || tx.send(batch).is_err() {
                        break;
                    }
                }
                reader
            })
            .map_err(|error| ReadError::Io { path, error })?;
        shell.ahead =
            Some(Box::new(Ahead { batches, current: Vec::new().into_iter(), worker, events: shell.events, offset }));
        Ok(shell)
    }

    /// The next event from the read-ahead thread; at the end, takes the thread's reader back
    /// (with how reading ended).
    fn next_ahead(&mut self) -> Option<Event<Vec<f64>>> {
        let ahead = self.ahead.as_mut()?;
        loop {
            if let Some(e) = ahead.current.next() {
                ahead.events += 1;
                return Some(e);
            }
            match ahead.batches.recv() {
                Ok(batch) => ahead.current = batch.into_iter(),
                Err(_) => break,
            }
        }
        let ahead = self.ahead.take()?;
        match ahead.worker.join() {
            Ok(mut reader) => {
                reader.shared_offset = None;
                *self = reader;
            }
            Err(_) => {
                self.error = Some(ReadError::Io {
                    path: self.path.clone(),
                    error: std::io::Error::other("the read-ahead thread panicked"),
                });
            }
        }
        self.done = true;
        None
    }

    /// How the event messages seen so far are encoded (the channels come before the header,
    /// so this is known on opening): `None` if there are none, or they differ.
    pub fn encoding(&self) -> Option<crate::format::MessageEncoding> {
        let mut found = None;
        for c in self.topics.values().filter(|c| c.role != Role::Derived) {
            let e = match c.encoding {
                Ok(Encoding::Protobuf) => crate::format::MessageEncoding::Protobuf,
                Ok(Encoding::Json) => crate::format::MessageEncoding::Json,
                Err(_) => return None,
            };
            if found.is_some_and(|f| f != e) {
                return None;
            }
            found = Some(e);
        }
        found
    }

    /// The run's inputs.
    pub fn header(&self) -> &RunHeader {
        &self.header
    }

    /// Bytes of the file consumed so far.
    pub fn offset(&self) -> u64 {
        match &self.ahead {
            Some(a) => a.offset.load(std::sync::atomic::Ordering::Relaxed),
            None => self.offset,
        }
    }

    /// Events returned so far.
    pub fn events_read(&self) -> u64 {
        match &self.ahead {
            Some(a) => a.events,
            None => self.events,
        }
    }

    /// Chunks inflated and skipped so far.
    pub fn chunks(&self) -> ChunkCounts {
        self.chunks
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
        // The mcap writer starts a chunk with a placeholder length of all ones and fills it in
        // when the chunk is complete: a run killed while writing one leaves that placeholder.
        let unfinished_chunk = matches!(e, McapError::RecordTooLarge { opcode: 0x06, len: u64::MAX });
        let truncated = unfinished_chunk || matches!(e, McapError::UnexpectedEof | McapError::UnexpectedEoc);
        if truncated && self.offset == 0 {
            return self.refuse(0, "the file is empty: not an MCAP recording".into());
        }
        if unfinished_chunk {
            return self.unfinished_chunk();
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

    /// A file that ends in a chunk the writer never completed: truncated.
    fn unfinished_chunk(&self) -> ReadError {
        ReadError::Corrupt {
            path: self.path.clone(),
            records: self.records,
            offset: self.offset,
            events: self.events,
            truncated: true,
            message: "the last chunk was never completed (its header still holds the writer's placeholders)".into(),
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

    /// The next record: from the chunk being read, then what followed a held chunk, then
    /// from the MCAP reader (feeding it file blocks as it asks).
    ///
    /// The reader hands over chunks whole. A chunk is held until the message index records
    /// after it name its channels; one that holds only derived topics (`/scene`, the stats,
    /// which rrtrace writes to chunks of their own) is skipped without inflating it. A chunk
    /// with no message indexes, or cut short before them, is always read.
    fn step(&mut self) -> Result<Step, ReadError> {
        loop {
            if let Some(step) = self.next_inflated()? {
                return Ok(step);
            }
            match self.after.take() {
                Some(After::Error(e)) => return Err(e),
                Some(After::Record(opcode, body)) => {
                    let parsed = Self::check_and_parse(&self.topics, opcode, &body);
                    self.records += 1;
                    match parsed {
                        Ok(p) => match p.into_step(&mut self.message) {
                            Some(step) => return Ok(step),
                            None => continue,
                        },
                        Err(refusal) => return Err(self.refused(refusal)),
                    }
                }
                None => {}
            }
            if self.reader_done {
                return Ok(Step::End);
            }
            let event = match self.reader.next_event() {
                None => {
                    self.reader_done = true;
                    self.release_held(false)?;
                    continue;
                }
                Some(Err(e)) => {
                    let error = self.corrupt(&e);
                    if self.held.is_some() {
                        self.release_held(true)?;
                        self.after = Some(After::Error(error));
                        continue;
                    }
                    return Err(error);
                }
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
                    match self.guard.feed(&buf[..got]) {
                        Ok(()) => {}
                        Err(GuardStop::Refused(message)) => return Err(self.refuse(got as u64, message)),
                        Err(GuardStop::Unfinished) => return Err(self.unfinished_chunk()),
                    }
                    self.reader.notify_read(got);
                    self.offset += got as u64;
                }
                LinearReadEvent::Record { data, opcode: 0x06 } => {
                    if let Err(message) = super::record_check::check_record(0x06, data) {
                        return Err(self.refuse(0, message));
                    }
                    let body = data.to_vec();
                    self.records += 1;
                    self.release_held(false)?;
                    self.held = Some(HeldChunk { body, channels: Vec::new() });
                }
                LinearReadEvent::Record { data, opcode: 0x07 } => {
                    // A message index (read for its channel id only: rrtrace reads in file order).
                    self.records += 1;
                    if let (Some(held), [a, b, ..]) = (&mut self.held, data) {
                        held.channels.push(u16::from_le_bytes([*a, *b]));
                    }
                }
                LinearReadEvent::Record { data, opcode } => {
                    if self.held.is_some() {
                        let body = data.to_vec();
                        self.release_held(false)?;
                        self.after = Some(After::Record(opcode, body));
                        continue;
                    }
                    let parsed =
                        Self::check_and_parse(&self.topics, opcode, data).map(|p| p.into_step(&mut self.message));
                    self.records += 1;
                    match parsed {
                        Ok(Some(step)) => return Ok(step),
                        Ok(None) => {}
                        Err(refusal) => return Err(self.refused(refusal)),
                    }
                }
            }
        }
    }

    /// Checks and parses one record. A message is parsed here (its header is fixed-size) and
    /// its data left in place; one on a derived topic (the scene, stats) is skipped.
    fn check_and_parse<'a>(
        topics: &BTreeMap<u16, ChannelInfo>,
        opcode: u8,
        data: &'a [u8],
    ) -> Result<Parsed<'a>, Refusal> {
        if opcode == 0x05 && data.len() >= MESSAGE_HEADER {
            let channel_id = u16::from_le_bytes([data[0], data[1]]);
            if topics.get(&channel_id).is_some_and(|c| c.role == Role::Derived) {
                return Ok(Parsed::Skip);
            }
            let u64_at = |i: usize| {
                let mut b = [0u8; 8];
                b.copy_from_slice(&data[i..i + 8]);
                u64::from_le_bytes(b)
            };
            let header = MessageHeader {
                channel_id,
                sequence: u32::from_le_bytes([data[2], data[3], data[4], data[5]]),
                log_time: u64_at(6),
                publish_time: u64_at(14),
            };
            return Ok(Parsed::Message(header, &data[MESSAGE_HEADER..]));
        }
        super::record_check::check_record(opcode, data).map_err(Refusal::Check)?;
        mcap::parse_record(opcode, data).map(|r| Parsed::Record(r.into_owned())).map_err(Refusal::Parse)
    }

    fn refused(&self, refusal: Refusal) -> ReadError {
        match refusal {
            Refusal::Check(message) => self.refuse(0, message),
            Refusal::Parse(e) => self.corrupt(&e),
        }
    }

    /// The next record of the inflated chunk, if one is left.
    fn next_inflated(&mut self) -> Result<Option<Step>, ReadError> {
        while self.inflated_at < self.inflated.len() {
            let at = self.inflated_at;
            let rest = &self.inflated[at..];
            let (opcode, len) = match rest {
                [op, l @ ..] if l.len() >= 8 => {
                    let mut n = [0u8; 8];
                    n.copy_from_slice(&l[..8]);
                    (*op, u64::from_le_bytes(n))
                }
                _ => {
                    return Err(
                        self.refuse(0, format!("a chunk's records break off at byte {at} of {}", self.inflated.len()))
                    )
                }
            };
            let end =
                usize::try_from(len).ok().and_then(|n| (at + 9).checked_add(n)).filter(|&e| e <= self.inflated.len());
            let Some(end) = end else {
                return Err(self.refuse(
                    0,
                    format!("a record in a chunk claims {len} bytes, {} remain in it", self.inflated.len() - at - 9),
                ));
            };
            self.inflated_at = end;
            if opcode == 0x06 {
                return Err(self.refuse(0, "a chunk record inside a chunk".into()));
            }
            let parsed = Self::check_and_parse(&self.topics, opcode, &self.inflated[at + 9..end])
                .map(|p| p.into_step(&mut self.message));
            self.records += 1;
            match parsed {
                Ok(Some(step)) => return Ok(Some(step)),
                Ok(None) => {}
                Err(refusal) => return Err(self.refused(refusal)),
            }
        }
        Ok(None)
    }

    /// Ends holding the held chunk: skipped if its message indexes name only derived topics
    /// (and `force` is off), else inflated (CRC checked) for [`Self::next_inflated`].
    fn release_held(&mut self, force: bool) -> Result<(), ReadError> {
        let Some(held) = self.held.take() else {
            return Ok(());
        };
        let derived_only = !held.channels.is_empty()
            && held.channels.iter().all(|c| self.topics.get(c).is_some_and(|info| info.role == Role::Derived));
        if derived_only && !force {
            self.chunks.skipped += 1;
            return Ok(());
        }
        self.chunks.inflated += 1;
        let (header, data) = match mcap::parse_record(0x06, &held.body) {
            Ok(Record::Chunk { header, data }) => (header, data),
            Ok(_) => return Err(self.refuse(0, "a chunk that does not parse as one".into())),
            Err(e) => return Err(self.corrupt(&e)),
        };
        let mut out = std::mem::take(&mut self.inflated);
        out.clear();
        // The size was checked against the compressed size by `ChunkGuard` before the chunk
        // was read.
        let size = usize::try_from(header.uncompressed_size).unwrap_or(usize::MAX);
        let inflated = match header.compression.as_str() {
            "" => {
                out.extend_from_slice(&data);
                Ok(())
            }
            "zstd" => {
                out.reserve(size);
                zstd::bulk::Decompressor::new()
                    .and_then(|mut d| d.decompress_to_buffer(&data[..], &mut out))
                    .map(|_| ())
                    .map_err(|e| format!("a chunk does not inflate: {e}"))
            }
            other => Err(format!("chunk compression `{other}` (rrtrace reads zstd and uncompressed chunks)")),
        };
        if let Err(message) = inflated {
            return Err(self.refuse(0, message));
        }
        if out.len() as u64 != header.uncompressed_size {
            return Err(self.refuse(
                0,
                format!("a chunk inflates to {} bytes, its header says {}", out.len(), header.uncompressed_size),
            ));
        }
        if header.uncompressed_crc != 0 {
            let crc = crc32fast::hash(&out);
            if crc != header.uncompressed_crc {
                return Err(self.refuse(
                    0,
                    format!("a chunk's CRC is {crc:#010x}, its header says {:#010x}", header.uncompressed_crc),
                ));
            }
        }
        self.inflated = out;
        self.inflated_at = 0;
        Ok(())
    }

    /// The next event of the batch being read, checked; `None` once it is used up.
    fn next_batched(&mut self) -> Result<Option<Event<Vec<f64>>>, ReadError> {
        let Some(batch) = &mut self.batch else {
            return Ok(None);
        };
        let decoded = match &mut batch.rest {
            BatchRest::Json(events) => events.pop_front().map(Ok),
            BatchRest::Protobuf(at) => {
                let mut r = crate::proto::wire::Reader::new(self.message.get(*at..).unwrap_or_default());
                let mut found = None;
                loop {
                    match r.field() {
                        Ok(Some((1, crate::proto::wire::Value::Len(element)))) => {
                            found = Some(Event::from_batched_proto(element).map_err(|e| e.to_string()));
                            break;
                        }
                        // Other fields: unknown to this version, skipped as protobuf does.
                        Ok(Some(_)) => {}
                        Ok(None) => break,
                        Err(e) => {
                            found = Some(Err(e.to_string()));
                            break;
                        }
                    }
                }
                *at = self.message.len() - r.rest().len();
                found
            }
        };
        let Some(decoded) = decoded else {
            self.batch = None;
            return Ok(None);
        };
        let index = batch.index;
        batch.index += 1;
        let ev = decoded.map_err(|message| ReadError::Decode {
            path: self.path.clone(),
            topic: batch.topic.clone(),
            sequence: batch.sequence,
            message: format!("event {index} of the batch: {message}"),
        })?;
        self.validator.check(&ev).map_err(|v| ReadError::Invalid {
            path: self.path.clone(),
            topic: batch.topic.clone(),
            sequence: batch.sequence,
            log_time: batch.log_time,
            field: format!("events[{index}].{}.{}", ev.kind().name(), v.field),
            message: v.message,
        })?;
        self.events += 1;
        Ok(Some(ev))
    }

    fn next_event(&mut self) -> Result<Option<Event<Vec<f64>>>, ReadError> {
        loop {
            if let Some(ev) = self.next_batched()? {
                return Ok(Some(ev));
            }
            match self.step()? {
                Step::End => return Ok(None),
                Step::Record(Record::Channel(c)) => {
                    self.topics.insert(c.id, ChannelInfo::of(&c));
                }
                Step::Message(mh) => {
                    let data = &self.message;
                    let Some(ChannelInfo { topic, role, encoding }) = self.topics.get(&mh.channel_id) else {
                        continue;
                    };
                    let decode_error = |message: String| ReadError::Decode {
                        path: self.path.clone(),
                        topic: topic.clone(),
                        sequence: mh.sequence,
                        message,
                    };
                    let kind = match *role {
                        Role::Kind(kind) => Some(kind),
                        Role::Derived => continue,
                        Role::Batch => None,
                    };
                    let encoding = match encoding {
                        Ok(encoding) => *encoding,
                        Err(other) => {
                            return Err(decode_error(format!(
                                "message encoding `{other}` (rrtrace reads protobuf and json)"
                            )))
                        }
                    };
                    let Some(kind) = kind else {
                        let rest = match encoding {
                            Encoding::Protobuf => Ok(BatchRest::Protobuf(0)),
                            Encoding::Json => Event::from_batch_json(data).map(|v| BatchRest::Json(v.into())),
                        };
                        let rest = rest.map_err(decode_error)?;
                        self.batch = Some(Batch {
                            topic: topic.clone(),
                            sequence: mh.sequence,
                            log_time: mh.log_time,
                            index: 0,
                            rest,
                        });
                        continue;
                    };
                    let decoded = match encoding {
                        Encoding::Protobuf => Event::from_payload_proto(kind, data).map_err(|e| e.to_string()),
                        Encoding::Json => Event::from_payload_json(kind, data).map_err(|e| e.to_string()),
                    };
                    let ev = decoded.map_err(decode_error)?;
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
        if self.ahead.is_some() {
            return self.next_ahead();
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
