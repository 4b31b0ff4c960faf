//! The MCAP sink: the canonical, deterministic log.
//!
//! The planner's events on `/planner/events`, one message per log time (or, as an option, one
//! topic per event kind: [`McapLayout`]), `/scene` (`foxglove.SceneUpdate`) for Foxglove's 3D
//! panel and `/planner/stats` for its Plot panel, drawn every [`McapOptions::scene_every`]
//! iterations. Messages are protobuf with `FileDescriptorSet` schemas (the default) or JSON
//! with JSON schemas ([`MessageEncoding`]). Log time is derived from the iteration (1 ms each), never the wall clock. The
//! run's inputs are embedded as metadata `rrtrace` and attachments `map.toml` and
//! `run.json`. Library string, chunk size and compression are pinned, so the same inputs
//! give the same bytes.

use super::foxglove::{self, iteration_time_ns, shortcut_time_ns, SCENE_UPDATE_SCHEMA, SCENE_UPDATE_SCHEMA_NAME};
use super::scene::{Frame, SceneTracker};
use super::{EventSink, RecordingSink, SinkError};
use crate::event::{
    batch_descriptor, batch_schema, payload_descriptor, payload_schema, Event, EventKind, BATCH_SCHEMA_NAME,
    FORMAT_VERSION,
};
pub use crate::format::{McapLayout, MessageEncoding};
pub use crate::format::{
    EVENTS_TOPIC, MCAP_LIBRARY, MCAP_PROFILE, METADATA_NAME, SCENE_TOPIC, STATS_TOPIC, SUMMARY_METADATA_NAME,
};
use crate::map::Map;
use crate::recording::{RunHeader, VERSION};
use crate::space::State;
use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, WriteOptions, Writer};
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

/// Uncompressed chunk size target (per lane: see [`Lanes`]).
const CHUNK_SIZE: u64 = 256 * 1024;
/// zstd level (pinned). Level 1: the writer thread's compression is what bounds a recorded
/// run on two cores; level 3 saved 2-4% of the bytes for 10-25% more time.
const ZSTD_LEVEL: u32 = 1;

/// Foxglove's `foxglove.SceneUpdate` as a serialized `FileDescriptorSet` (with its
/// dependencies), vendored from PyPI's `foxglove-schemas-protobuf` 0.4.0 (see
/// `.ci/foxglove_descriptor.py`, which CI runs to check the copy).
const SCENE_UPDATE_DESCRIPTOR: &[u8] = include_bytes!("schemas/foxglove.SceneUpdate.fds");

const STATS_SCHEMA: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"rrtrace.Stats","type":"object","properties":{"iteration":{"type":"integer"},"nodes":{"type":"integer"},"samples":{"type":"integer"},"rejections":{"type":"integer"},"skipped":{"type":"integer"},"path_length":{"type":["number","null"]}},"required":["iteration","nodes","samples","rejections","skipped"]}"#;

/// How an MCAP file is written: the defaults are what `rrtrace plan --mcap` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct McapOptions {
    /// Message encoding (protobuf by default).
    pub encoding: MessageEncoding,
    /// Events batched per log time (the default) or one topic per kind.
    pub layout: McapLayout,
    /// Draw `/scene` and the stats every this many iterations (each frame holds what changed
    /// since the last; the last iteration, shortcut steps and replanning are always drawn).
    /// `None`: [`crate::format::default_scene_every`] of the run's parameters.
    pub scene_every: Option<u64>,
}

/// Streams events to an `.mcap` file.
///
/// The planner's thread encodes the event messages into a batch and works out the scene's
/// frames; a writer thread encodes the frames ([`SceneWriter`]) and owns the MCAP writer
/// (chunking, zstd compression, CRCs and indexes), so on a machine with two cores recording
/// overlaps planning. The writer gets the messages and frames in the order they were made and
/// is the only one to write, so the bytes are the same as writing inline. At most `BATCHES_IN_FLIGHT`
/// batches of `BATCH` bytes wait for it: memory stays bounded and a slow disk slows the
/// planner down instead of filling memory.
pub struct McapSink {
    path: String,
    writer: Option<WriterThread>,
    /// Per-kind layout: each kind's channel.
    channels: BTreeMap<EventKind, u16>,
    /// Batched layout: the events channel, the batch being built (a whole message once
    /// closed), its log time (its latest event's), what it groups by (see
    /// [`McapSink::batch_key`]) and whether it holds an event.
    events_channel: Option<u16>,
    pending: Vec<u8>,
    pending_time: u64,
    pending_key: BatchKey,
    pending_open: bool,
    /// Works out the scene's frames (encoded by the writer thread).
    tracker: SceneTracker,
    /// The map's obstacles (moving ones are drawn where each replanning cycle saw them).
    obstacles: Vec<crate::map::Obstacle>,
    /// Collisions drawn so far (replanning, without replanning).
    collisions: [Vec<[f64; 2]>; 2],
    /// Segments (and updates) in the batch's frames, a measure of their memory.
    scene_load: usize,
    /// Last sequence number per channel id.
    sequence: Vec<u32>,
    encoding: MessageEncoding,
    error: Option<SinkError>,
    /// Reused serialisation buffer.
    buffer: Vec<u8>,
    /// Messages encoded (and frames made) not yet handed to the writer thread.
    batch: Work,
    clock: LogClock,
    /// What the run amounts to, written as the `rrtrace.summary` record when it finishes.
    summary: crate::summary::SummaryFold,
}

/// Log times: an iteration at 1 ms each, shortcut steps 1 µs apart after the planner's last
/// iteration, replanning's `time` in real time from 1 ms after the latest message before it.
#[derive(Debug, Default)]
struct LogClock {
    /// The latest log time so far.
    last_time: u64,
    /// The log time of replanning's `time` 0, once it started.
    replan_base: Option<u64>,
}

impl LogClock {
    /// The log time of `event` (the next in the stream).
    fn time_of<Q>(&mut self, event: &Event<Q>) -> u64 {
        let t = if let Some(time) = event.replan_time() {
            let base = *self.replan_base.get_or_insert(self.last_time.saturating_add(1_000_000));
            base.saturating_add((time.max(0.0) * 1e9).min(1e18) as u64)
        } else if let Some(step) = event.shortcut_step() {
            shortcut_time_ns(event.iteration(), step)
        } else {
            iteration_time_ns(event.iteration())
        };
        self.last_time = self.last_time.max(t);
        t
    }
}

/// What the planner's thread hands the writer thread at a time: event messages (in the layout
/// [`next_queued`] reads) and, between them, the scene's frames and updates, each written
/// after the messages before its byte offset.
#[derive(Default)]
struct Work {
    messages: Vec<u8>,
    scene: Vec<(usize, SceneWork)>,
    /// The run's summary record, sent with the last batch of a finished run.
    summary: Option<BTreeMap<String, String>>,
}

impl Work {
    fn with_capacity(bytes: usize) -> Self {
        Work { messages: Vec::with_capacity(bytes), scene: Vec::new(), summary: None }
    }

    fn is_empty(&self) -> bool {
        self.messages.is_empty() && self.scene.is_empty() && self.summary.is_none()
    }
}

/// A piece of the scene for the writer thread to encode.
enum SceneWork {
    /// A frame, with its stats.
    Frame(Box<Frame>),
    /// Another `/scene` update (the world, a shortcut step, replanning) at a log time.
    Update(u64, foxglove::SceneUpdate),
}

/// The writer thread's half of the sink: encodes `/scene` and the stats.
struct SceneWriter {
    encoding: MessageEncoding,
    /// `/scene` and `/planner/stats` channel ids, and their last sequence numbers.
    channels: [u16; 2],
    sequence: [u32; 2],
    /// Reused serialisation buffer.
    buffer: Vec<u8>,
}

impl SceneWriter {
    fn write_frame(&mut self, frame: &Frame, lanes: &mut Lanes) -> Result<(), String> {
        let t = iteration_time_ns(frame.iteration);
        self.write(0, t, &foxglove::frame_update(frame), lanes)?;
        self.write(1, t, &frame.stats, lanes)
    }

    /// Encodes `message` in the file's encoding and queues it on channel `which` (0: the
    /// scene, 1: the stats) at log time `t`.
    fn write<T: serde::Serialize>(
        &mut self,
        which: usize,
        t: u64,
        message: &T,
        lanes: &mut Lanes,
    ) -> Result<(), String> {
        self.buffer.clear();
        match self.encoding {
            MessageEncoding::Json => serde_json::to_writer(&mut self.buffer, message).map_err(|e| e.to_string()),
            MessageEncoding::Protobuf => crate::proto::encode(message, &mut self.buffer).map_err(|e| e.to_string()),
        }
        .map_err(|e| format!("cannot encode a message: {e}"))?;
        self.sequence[which] += 1;
        let header = MessageHeader {
            channel_id: self.channels[which],
            sequence: self.sequence[which],
            log_time: t,
            publish_time: t,
        };
        lanes.push(&header, &self.buffer)
    }

    /// Writes a batch of work to the lanes, in order.
    fn write_work(&mut self, work: &Work, lanes: &mut Lanes) -> Result<(), String> {
        let mut done = 0;
        let mut scene = work.scene.iter().peekable();
        loop {
            let until = scene.peek().map_or(work.messages.len(), |(at, _)| *at);
            let mut rest = work.messages.get(done..until).unwrap_or_default();
            while let Some((header, data, tail)) = next_queued(rest) {
                lanes.push(&header, data)?;
                rest = tail;
            }
            done = until;
            match scene.next() {
                Some((_, SceneWork::Frame(frame))) => self.write_frame(frame, lanes)?,
                Some((_, SceneWork::Update(t, update))) => self.write(0, *t, update, lanes)?,
                None => return Ok(()),
            }
        }
    }
}

/// What groups events into one batch message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum BatchKey {
    /// The planner's iterations drawn by one scene frame (`iteration.div_ceil(scene_every)`).
    Frame(u64),
    /// A log time of its own (shortcut steps, replanning).
    Time(u64),
}

/// Bytes of encoded messages handed to the writer thread at a time.
pub const BATCH: usize = 256 * 1024;
/// Batches that may wait for the writer thread before the planner blocks.
pub const BATCHES_IN_FLIGHT: usize = 2;

/// Bytes before each message in a batch: channel id, sequence, log time, length.
const RECORD_HEAD: usize = 2 + 4 + 8 + 4;

/// The writer thread and the channels to it.
struct WriterThread {
    batches: std::sync::mpsc::SyncSender<Work>,
    /// Emptied batches coming back for reuse.
    spare: std::sync::mpsc::Receiver<Work>,
    /// Set once a write failed: the run should stop.
    failed: std::sync::Arc<std::sync::atomic::AtomicBool>,
    handle: std::thread::JoinHandle<Result<(), SinkError>>,
}

impl WriterThread {
    /// Starts the thread, which writes what it is sent through `scene` to `w`.
    fn spawn(w: Writer<BufWriter<File>>, mut scene: SceneWriter, path: String) -> Result<Self, SinkError> {
        let derived = scene.channels;
        let (batches, inbox) = std::sync::mpsc::sync_channel::<Work>(BATCHES_IN_FLIGHT);
        let (give_back, spare) = std::sync::mpsc::sync_channel::<Work>(BATCHES_IN_FLIGHT + 1);
        let failed = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let flag = failed.clone();
        let thread_path = path.clone();
        let handle = std::thread::Builder::new()
            .name("mcap-writer".into())
            .spawn(move || {
                let path = thread_path;
                let fail = |message: String| {
                    flag.store(true, std::sync::atomic::Ordering::Relaxed);
                    SinkError::Mcap { path: path.clone(), message }
                };
                let mut lanes = Lanes::new(w, derived);
                let mut error = None;
                let mut summary = None;
                for mut work in inbox {
                    if error.is_none() {
                        if let Err(e) = scene.write_work(&work, &mut lanes) {
                            error = Some(fail(e));
                        }
                    }
                    summary = work.summary.take().or(summary);
                    work.messages.clear();
                    work.scene.clear();
                    let _ = give_back.try_send(work);
                }
                if let Some(e) = error {
                    return Err(e);
                }
                let mut w = lanes.finish().map_err(&fail)?;
                if let Some(metadata) = summary {
                    w.write_metadata(&Metadata { name: SUMMARY_METADATA_NAME.to_string(), metadata })
                        .map_err(|e| fail(error_text(&e)))?;
                }
                w.finish().map_err(|e| fail(error_text(&e)))?;
                let mut inner = w.into_inner();
                std::io::Write::flush(&mut inner).map_err(|error| SinkError::Io { path: path.clone(), error })
            })
            .map_err(|error| SinkError::Io { path, error })?;
        Ok(WriterThread { batches, spare, failed, handle })
    }
}

/// Appends a message in the queued layout [`next_queued`] reads.
fn put_queued(out: &mut Vec<u8>, channel_id: u16, sequence: u32, log_time: u64, data: &[u8]) {
    out.extend_from_slice(&channel_id.to_le_bytes());
    out.extend_from_slice(&sequence.to_le_bytes());
    out.extend_from_slice(&log_time.to_le_bytes());
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
}

/// The first queued message of `batch` (the layout `McapSink::write_at` writes): its header,
/// its data and the bytes after it.
fn next_queued(batch: &[u8]) -> Option<(MessageHeader, &[u8], &[u8])> {
    let (head, rest) = batch.split_at_checked(RECORD_HEAD)?;
    let channel_id = u16::from_le_bytes([head[0], head[1]]);
    let sequence = u32::from_le_bytes([head[2], head[3], head[4], head[5]]);
    let mut t = [0u8; 8];
    t.copy_from_slice(&head[6..14]);
    let log_time = u64::from_le_bytes(t);
    let len = u32::from_le_bytes([head[14], head[15], head[16], head[17]]) as usize;
    let (data, rest) = rest.split_at(len.min(rest.len()));
    Some((MessageHeader { channel_id, sequence, log_time, publish_time: log_time }, data, rest))
}

/// Bytes a message record takes in a chunk besides its data: opcode, length, channel id,
/// sequence, log time and publish time.
const MESSAGE_RECORD_OVERHEAD: usize = 1 + 8 + 2 + 4 + 8 + 8;

/// The writer thread's two lanes: planner events, and the derived topics (`/scene`,
/// `/planner/stats`). Each lane collects up to [`CHUNK_SIZE`] bytes of message records and is
/// then written as chunks of its own, so a reader that wants only the events can skip the
/// derived chunks (three quarters of the bytes) by their message indexes, without inflating
/// them. The events lane is written whenever either lane fills, so both lanes on disk reach
/// the same iteration within a chunk's worth of the scene (what a killed run loses).
/// Within a topic messages stay in log-time order; chunks of the two lanes overlap in time,
/// which MCAP allows and its readers sort out (by the chunk indexes).
struct Lanes {
    w: Writer<BufWriter<File>>,
    derived: [u16; 2],
    /// Queued message records per lane (batch layout, see [`RECORD_HEAD`]) and their size
    /// in a chunk.
    queued: [(Vec<u8>, usize); 2],
}

impl Lanes {
    fn new(w: Writer<BufWriter<File>>, derived: [u16; 2]) -> Self {
        Lanes { w, derived, queued: [(Vec::new(), 0), (Vec::new(), 0)] }
    }

    /// Queues a message in its lane, writing out the lane if it fills a chunk.
    fn push(&mut self, header: &MessageHeader, data: &[u8]) -> Result<(), String> {
        let lane = usize::from(self.derived.contains(&header.channel_id));
        let (queue, size) = &mut self.queued[lane];
        put_queued(queue, header.channel_id, header.sequence, header.log_time, data);
        *size += MESSAGE_RECORD_OVERHEAD + data.len();
        if *size >= CHUNK_SIZE as usize {
            // The events go out with every derived chunk too, so a killed run loses no
            // more iterations of events than of scene.
            self.write_lane(0)?;
            if lane == 1 {
                self.write_lane(1)?;
            }
        }
        Ok(())
    }

    /// Writes a lane's queued messages as one chunk (closed here).
    fn write_lane(&mut self, lane: usize) -> Result<(), String> {
        let (queue, size) = &mut self.queued[lane];
        let mut rest = &queue[..];
        while let Some((header, data, tail)) = next_queued(rest) {
            self.w.write_to_known_channel(&header, data).map_err(|e| error_text(&e))?;
            rest = tail;
        }
        queue.clear();
        *size = 0;
        self.w.flush().map_err(|e| error_text(&e))
    }

    /// Writes what is left in both lanes (events first) and gives the writer back.
    fn finish(mut self) -> Result<Writer<BufWriter<File>>, String> {
        self.write_lane(0)?;
        self.write_lane(1)?;
        Ok(self.w)
    }
}

impl std::fmt::Debug for McapSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "McapSink {{ path: {:?} }}", self.path)
    }
}

/// An MCAP error with its cause (`I/O error from writing: No space left on device (os error 28)`):
/// the `mcap` crate's own text leaves the OS error out.
fn error_text(e: &mcap::McapError) -> String {
    match std::error::Error::source(e) {
        Some(cause) => format!("{e}: {cause}"),
        None => e.to_string(),
    }
}

impl McapSink {
    /// Creates the file, writes the header records and the static world, with protobuf messages.
    pub fn create(path: impl AsRef<Path>, header: &RunHeader, map: &Map) -> Result<Self, SinkError> {
        Self::create_encoded(path, header, map, MessageEncoding::default())
    }

    /// As [`McapSink::create`], with messages in `encoding`.
    pub fn create_encoded(
        path: impl AsRef<Path>,
        header: &RunHeader,
        map: &Map,
        encoding: MessageEncoding,
    ) -> Result<Self, SinkError> {
        Self::create_with(path, header, map, McapOptions { encoding, ..McapOptions::default() })
    }

    /// As [`McapSink::create`], written as `options` say.
    pub fn create_with(
        path: impl AsRef<Path>,
        header: &RunHeader,
        map: &Map,
        options: McapOptions,
    ) -> Result<Self, SinkError> {
        let (encoding, layout) = (options.encoding, options.layout);
        let scene_every =
            options.scene_every.unwrap_or_else(|| crate::format::default_scene_every(&header.params)).max(1);
        let path_str = path.as_ref().display().to_string();
        let mcap_err = |e: mcap::McapError| SinkError::Mcap { path: path_str.clone(), message: error_text(&e) };
        let file = File::create(path.as_ref()).map_err(|error| SinkError::Io { path: path_str.clone(), error })?;
        let options = WriteOptions::new()
            .profile(MCAP_PROFILE)
            .library(MCAP_LIBRARY)
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(ZSTD_LEVEL)
            .compression_threads(0)
            .chunk_size(None); // chunks are cut by the writer thread's lanes
        let mut w = options.create(BufWriter::new(file)).map_err(mcap_err)?;
        let mut channels = BTreeMap::new();
        let no_meta = BTreeMap::new();
        let (schema_encoding, message_encoding) = (encoding.schema_encoding(), encoding.name());
        let schema_error = |e: crate::proto::ProtoError| SinkError::Mcap {
            path: path_str.clone(),
            message: format!("cannot describe the messages: {e}"),
        };
        let mut events_channel = None;
        if layout == McapLayout::Batched {
            let schema = match encoding {
                MessageEncoding::Json => serde_json::to_vec(&batch_schema()).unwrap_or_default(),
                MessageEncoding::Protobuf => batch_descriptor().map_err(schema_error)?,
            };
            let sid = w.add_schema(BATCH_SCHEMA_NAME, schema_encoding, &schema).map_err(mcap_err)?;
            events_channel = Some(w.add_channel(sid, EVENTS_TOPIC, message_encoding, &no_meta).map_err(mcap_err)?);
        }
        let kinds = if layout == McapLayout::PerKind { EventKind::ALL } else { &[] };
        for &kind in kinds {
            let schema = match encoding {
                MessageEncoding::Json => serde_json::to_vec(&payload_schema(kind)).unwrap_or_default(),
                MessageEncoding::Protobuf => payload_descriptor(kind).map_err(schema_error)?,
            };
            let sid = w.add_schema(&kind.schema_name(), schema_encoding, &schema).map_err(mcap_err)?;
            let cid = w.add_channel(sid, &kind.topic(), message_encoding, &no_meta).map_err(mcap_err)?;
            channels.insert(kind, cid);
        }
        let stats_schema = match encoding {
            MessageEncoding::Json => STATS_SCHEMA.as_bytes().to_vec(),
            MessageEncoding::Protobuf => crate::proto::schema::trace::<super::scene::Stats>()
                .and_then(|shape| crate::proto::schema::file_descriptor_set("Stats", &shape))
                .map_err(schema_error)?,
        };
        let sid = w.add_schema("rrtrace.Stats", schema_encoding, &stats_schema).map_err(mcap_err)?;
        let stats_channel = w.add_channel(sid, STATS_TOPIC, message_encoding, &no_meta).map_err(mcap_err)?;
        let scene_schema = match encoding {
            MessageEncoding::Json => SCENE_UPDATE_SCHEMA.as_bytes(),
            MessageEncoding::Protobuf => SCENE_UPDATE_DESCRIPTOR,
        };
        let sid = w.add_schema(SCENE_UPDATE_SCHEMA_NAME, schema_encoding, scene_schema).map_err(mcap_err)?;
        let scene_channel = w.add_channel(sid, SCENE_TOPIC, message_encoding, &no_meta).map_err(mcap_err)?;

        let header_json = serde_json::to_string(header).unwrap_or_default();
        let mut meta = BTreeMap::new();
        meta.insert("rrtrace_version".to_string(), VERSION.to_string());
        meta.insert("format_version".to_string(), FORMAT_VERSION.to_string());
        meta.insert("planner".to_string(), header.planner.clone());
        meta.insert("space".to_string(), header.space.clone());
        meta.insert("rng".to_string(), header.rng.clone());
        meta.insert("seed".to_string(), header.seed.to_string());
        meta.insert("params".to_string(), serde_json::to_string(&header.params).unwrap_or_default());
        meta.insert("map_name".to_string(), header.map_name.clone());
        meta.insert("map_hash".to_string(), header.map_hash.clone());
        meta.insert("command_line".to_string(), serde_json::to_string(&header.command_line).unwrap_or_default());
        meta.insert("header".to_string(), header_json.clone());
        meta.insert("event_layout".to_string(), layout.name().to_string());
        meta.insert("scene_every".to_string(), scene_every.to_string());
        w.write_metadata(&Metadata { name: METADATA_NAME.to_string(), metadata: meta }).map_err(mcap_err)?;
        w.attach(&Attachment {
            log_time: 0,
            create_time: 0,
            name: "map.toml".into(),
            media_type: "application/toml".into(),
            data: Cow::Borrowed(header.map_source.as_bytes()),
        })
        .map_err(mcap_err)?;
        w.attach(&Attachment {
            log_time: 0,
            create_time: 0,
            name: "run.json".into(),
            media_type: "application/json".into(),
            data: Cow::Borrowed(header_json.as_bytes()),
        })
        .map_err(mcap_err)?;
        let scene =
            SceneWriter { encoding, channels: [scene_channel, stats_channel], sequence: [0, 0], buffer: Vec::new() };
        let writer = WriterThread::spawn(w, scene, path_str.clone())?;
        let mut sink = McapSink {
            path: path_str,
            writer: Some(writer),
            channels,
            events_channel,
            pending: Vec::new(),
            pending_time: 0,
            pending_key: BatchKey::Time(0),
            pending_open: false,
            tracker: SceneTracker::with_view(crate::view::View::new(&map.robot)).frame_every(scene_every),
            obstacles: map.obstacles.clone(),
            collisions: [Vec::new(), Vec::new()],
            scene_load: 0,
            sequence: Vec::new(),
            encoding,
            error: None,
            buffer: Vec::new(),
            batch: Work::with_capacity(BATCH + 4096),
            clock: LogClock::default(),
            summary: crate::summary::SummaryFold::new(),
        };
        sink.send(SceneWork::Update(0, foxglove::world_update(map)));
        Ok(sink)
    }

    fn fail_encoding(&mut self, e: String) {
        if self.error.is_none() {
            self.error =
                Some(SinkError::Mcap { path: self.path.clone(), message: format!("cannot encode a message: {e}") })
        }
    }

    /// Queues one message for the writer thread.
    fn write_at(&mut self, channel_id: u16, t: u64, data: &[u8]) {
        if self.error.is_some() || self.writer.is_none() {
            return;
        }
        let id = channel_id as usize;
        if self.sequence.len() <= id {
            self.sequence.resize(id + 1, 0);
        }
        self.sequence[id] += 1;
        if u32::try_from(data.len()).is_err() {
            self.fail_encoding(format!("a message of {} bytes", data.len()));
            return;
        }
        put_queued(&mut self.batch.messages, channel_id, self.sequence[id], t, data);
        if self.batch.messages.len() >= BATCH {
            self.send_batch();
        }
    }

    /// Hands the batch to the writer thread (blocking while it is [`BATCHES_IN_FLIGHT`] behind).
    fn send_batch(&mut self) {
        let Some(writer) = &self.writer else {
            return;
        };
        let next = writer.spare.try_recv().unwrap_or_else(|_| Work::with_capacity(BATCH + 4096));
        let full = std::mem::replace(&mut self.batch, next);
        self.scene_load = 0;
        if writer.batches.send(full).is_err() {
            // The thread is gone (it ended on an error): `finish` reports it.
            writer.failed.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    }

    /// What an event's batch is: the planner's iterations are grouped as the scene draws them
    /// (the `scene_every` iterations up to a frame: one message per frame), shortcut steps
    /// and replanning cycles by their own log time.
    fn batch_key<Q>(&self, event: &Event<Q>, t: u64) -> BatchKey {
        if event.shortcut_step().is_some() || event.replan_time().is_some() {
            BatchKey::Time(t)
        } else {
            BatchKey::Frame(self.tracker.frame_group(event.iteration()))
        }
    }

    /// Adds `event` (at log time `t`) to the batch, writing out the batch before it if that
    /// is another group of events.
    fn batch_event<Q: State>(&mut self, event: &Event<Q>, t: u64) {
        let key = self.batch_key(event, t);
        if self.pending_open && key != self.pending_key {
            self.flush_events();
        }
        let json = self.encoding == MessageEncoding::Json;
        self.pending_time = t;
        if !self.pending_open {
            self.pending.clear();
            self.pending_key = key;
            self.pending_open = true;
            if json {
                self.pending.extend_from_slice(b"{\"events\":[");
            }
        } else if json {
            self.pending.push(b',');
        }
        let encoded = if json {
            event.write_batched_json(&mut self.pending).map_err(|e| e.to_string())
        } else {
            event.write_batched_proto_fast(&mut self.pending).map_err(|e| e.to_string())
        };
        if let Err(e) = encoded {
            self.fail_encoding(e);
        }
    }

    /// Writes out the batch being built, if any.
    fn flush_events(&mut self) {
        let Some(channel) = self.events_channel.filter(|_| self.pending_open) else {
            return;
        };
        self.pending_open = false;
        if self.encoding == MessageEncoding::Json {
            self.pending.extend_from_slice(b"]}");
        }
        let data = std::mem::take(&mut self.pending);
        self.write_at(channel, self.pending_time, &data);
        self.pending = data;
    }

    /// Queues a frame or a scene update for the writer thread, after the messages queued
    /// before it. The batch goes out once its frames hold about as many segments as [`BATCH`]
    /// bytes of messages would, so memory stays bounded either way.
    fn send(&mut self, work: SceneWork) {
        if self.error.is_some() || self.writer.is_none() {
            return;
        }
        self.scene_load += match &work {
            SceneWork::Frame(f) => 1 + f.tree.iter().chain(&f.rejected).map(|c| c.segments.len()).sum::<usize>(),
            SceneWork::Update(..) => 1,
        };
        self.batch.scene.push((self.batch.messages.len(), work));
        if self.scene_load * 64 >= BATCH {
            self.send_batch();
        }
    }

    fn send_frame(&mut self, frame: Frame) {
        self.send(SceneWork::Frame(Box::new(frame)));
    }

    /// The `/scene` update of a replanning event at log time `t`.
    fn replan_update<Q: State>(&mut self, event: &Event<Q>, t: u64) -> Option<foxglove::SceneUpdate> {
        let xy = |q: &Q| {
            let c = q.coords();
            [c.first().copied().unwrap_or(0.0), c.get(1).copied().unwrap_or(0.0)]
        };
        match event {
            Event::ReplanCycle(c) => {
                let moving: Vec<(crate::map::Obstacle, [f64; 2])> = c
                    .obstacles
                    .iter()
                    .filter_map(|p| self.obstacles.get(p.obstacle as usize).map(|o| (o.clone(), p.offset)))
                    .collect();
                let path: Vec<[f64; 2]> = c.path.iter().map(xy).collect();
                Some(foxglove::replan_update(t, &moving, xy(&c.robot), &path, c.contact))
            }
            Event::RobotCollided(c) => {
                self.collisions[usize::from(c.baseline)].push(xy(&c.robot));
                Some(foxglove::collisions_update(t, &self.collisions))
            }
            _ => None,
        }
    }
}

impl<Q: State> EventSink<Q> for McapSink {
    /// A write failed (disk full, file gone): the run stops rather than plan into a dead file.
    fn stop_requested(&self) -> bool {
        self.error.is_some()
            || self.writer.as_ref().is_some_and(|w| w.failed.load(std::sync::atomic::Ordering::Relaxed))
    }
    fn record(&mut self, event: &Event<Q>) {
        self.summary.observe(event);
        let t = self.clock.time_of(event);
        if event.replan_time().is_some() {
            if let Some(frame) = self.tracker.finish() {
                self.send_frame(frame);
            }
            if let Some(update) = self.replan_update(event, t) {
                self.send(SceneWork::Update(t, update));
            }
        } else if event.shortcut_step().is_some() {
            if let Some(frame) = self.tracker.finish() {
                self.send_frame(frame);
            }
            if let Some(view) = self.tracker.shortcut(event) {
                self.send(SceneWork::Update(t, foxglove::shortcut_update(event.iteration(), &view)));
            }
        } else if let Some(frame) = self.tracker.push(event) {
            self.send_frame(frame);
        }
        if self.events_channel.is_some() {
            self.batch_event(event, t);
            return;
        }
        let Some(&cid) = self.channels.get(&event.kind()) else {
            return;
        };
        let mut buf = std::mem::take(&mut self.buffer);
        buf.clear();
        let encoded = match self.encoding {
            MessageEncoding::Json => event.write_payload_json(&mut buf).map_err(|e| e.to_string()),
            MessageEncoding::Protobuf => event.write_payload_proto(&mut buf).map_err(|e| e.to_string()),
        };
        match encoded {
            Ok(()) => self.write_at(cid, t, &buf),
            Err(e) => self.fail_encoding(e),
        }
        self.buffer = buf;
    }
}

impl RecordingSink for McapSink {
    fn finish(mut self) -> Result<(), SinkError> {
        if let Some(frame) = self.tracker.finish() {
            self.send_frame(frame);
        }
        self.flush_events();
        self.batch.summary = std::mem::take(&mut self.summary).finish().to_record();
        if !self.batch.is_empty() && self.error.is_none() {
            self.send_batch();
        }
        let joined = self.join();
        match self.error.take() {
            Some(e) => Err(e),
            None => joined,
        }
    }
}

impl McapSink {
    /// Closes the batch channel and waits for the writer thread to finish the file.
    fn join(&mut self) -> Result<(), SinkError> {
        let Some(writer) = self.writer.take() else {
            return Ok(());
        };
        drop(writer.batches);
        match writer.handle.join() {
            Ok(result) => result,
            Err(_) => Err(SinkError::Mcap { path: self.path.clone(), message: "the writer thread panicked".into() }),
        }
    }
}

impl Drop for McapSink {
    /// Dropped without [`RecordingSink::finish`] (the run failed): what was queued is still
    /// written and the file closed, so it stays readable.
    fn drop(&mut self) {
        self.flush_events();
        if !self.batch.is_empty() {
            self.send_batch();
        }
        let _ = self.join();
    }
}
