//! The MCAP sink: the canonical, deterministic log.
//!
//! One topic per event kind (`/planner/<kind>`, JSON with a JSON schema), `/scene`
//! (`foxglove.SceneUpdate`) for Foxglove's 3D panel and `/planner/stats` for its Plot
//! panel. Log time is derived from the iteration (1 ms each), never the wall clock. The
//! run's inputs are embedded as metadata `rrtrace` and attachments `map.toml` and
//! `run.json`. Library string, chunk size and compression are pinned, so the same inputs
//! give the same bytes.

use super::foxglove::{self, iteration_time_ns, shortcut_time_ns, SCENE_UPDATE_SCHEMA, SCENE_UPDATE_SCHEMA_NAME};
use super::scene::{Frame, SceneTracker};
use super::{EventSink, RecordingSink, SinkError};
use crate::event::{payload_schema, Event, EventKind, FORMAT_VERSION};
pub use crate::format::{MCAP_LIBRARY, MCAP_PROFILE, METADATA_NAME, SCENE_TOPIC, STATS_TOPIC};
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

/// Uncompressed chunk size target.
const CHUNK_SIZE: u64 = 256 * 1024;
/// zstd level (pinned).
const ZSTD_LEVEL: u32 = 3;

const STATS_SCHEMA: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"rrtrace.Stats","type":"object","properties":{"iteration":{"type":"integer"},"nodes":{"type":"integer"},"samples":{"type":"integer"},"rejections":{"type":"integer"},"skipped":{"type":"integer"},"path_length":{"type":["number","null"]}},"required":["iteration","nodes","samples","rejections","skipped"]}"#;

/// Streams events to an `.mcap` file.
pub struct McapSink {
    path: String,
    writer: Option<Writer<BufWriter<File>>>,
    channels: BTreeMap<EventKind, u16>,
    scene_channel: u16,
    stats_channel: u16,
    sequence: BTreeMap<u16, u32>,
    tracker: SceneTracker,
    error: Option<SinkError>,
    /// Reused serialisation buffer.
    buffer: Vec<u8>,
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
    /// Creates the file, writes the header records and the static world.
    pub fn create(path: impl AsRef<Path>, header: &RunHeader, map: &Map) -> Result<Self, SinkError> {
        let path_str = path.as_ref().display().to_string();
        let mcap_err = |e: mcap::McapError| SinkError::Mcap { path: path_str.clone(), message: error_text(&e) };
        let file = File::create(path.as_ref()).map_err(|error| SinkError::Io { path: path_str.clone(), error })?;
        let options = WriteOptions::new()
            .profile(MCAP_PROFILE)
            .library(MCAP_LIBRARY)
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(ZSTD_LEVEL)
            .compression_threads(0)
            .chunk_size(Some(CHUNK_SIZE));
        let mut w = options.create(BufWriter::new(file)).map_err(mcap_err)?;
        let mut channels = BTreeMap::new();
        let no_meta = BTreeMap::new();
        for &kind in EventKind::ALL {
            let schema = serde_json::to_vec(&payload_schema(kind)).unwrap_or_default();
            let sid = w.add_schema(&kind.schema_name(), "jsonschema", &schema).map_err(mcap_err)?;
            let cid = w.add_channel(sid, &kind.topic(), "json", &no_meta).map_err(mcap_err)?;
            channels.insert(kind, cid);
        }
        let sid = w.add_schema("rrtrace.Stats", "jsonschema", STATS_SCHEMA.as_bytes()).map_err(mcap_err)?;
        let stats_channel = w.add_channel(sid, STATS_TOPIC, "json", &no_meta).map_err(mcap_err)?;
        let sid =
            w.add_schema(SCENE_UPDATE_SCHEMA_NAME, "jsonschema", SCENE_UPDATE_SCHEMA.as_bytes()).map_err(mcap_err)?;
        let scene_channel = w.add_channel(sid, SCENE_TOPIC, "json", &no_meta).map_err(mcap_err)?;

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
        let mut sink = McapSink {
            path: path_str,
            writer: Some(w),
            channels,
            scene_channel,
            stats_channel,
            sequence: BTreeMap::new(),
            tracker: SceneTracker::with_view(crate::scenario::View::new(&map.robot)),
            error: None,
            buffer: Vec::new(),
        };
        let world = serde_json::to_vec(&foxglove::world_update(map)).unwrap_or_default();
        sink.write(scene_channel, 0, &world);
        Ok(sink)
    }

    fn write(&mut self, channel_id: u16, iteration: u64, data: &[u8]) {
        self.write_at(channel_id, iteration_time_ns(iteration), data);
    }

    fn write_at(&mut self, channel_id: u16, t: u64, data: &[u8]) {
        if self.error.is_some() {
            return;
        }
        let Some(w) = self.writer.as_mut() else {
            return;
        };
        let seq = self.sequence.entry(channel_id).or_insert(0);
        *seq += 1;
        let header = MessageHeader { channel_id, sequence: *seq, log_time: t, publish_time: t };
        if let Err(e) = w.write_to_known_channel(&header, data) {
            self.error = Some(SinkError::Mcap { path: self.path.clone(), message: error_text(&e) });
        }
    }

    fn write_frame(&mut self, frame: &Frame) {
        let mut buf = std::mem::take(&mut self.buffer);
        buf.clear();
        if serde_json::to_writer(&mut buf, &foxglove::frame_update(frame)).is_ok() {
            self.write(self.scene_channel, frame.iteration, &buf);
        }
        buf.clear();
        if serde_json::to_writer(&mut buf, &frame.stats).is_ok() {
            self.write(self.stats_channel, frame.iteration, &buf);
        }
        self.buffer = buf;
    }
}

impl<Q: State> EventSink<Q> for McapSink {
    /// A write failed (disk full, file gone): the run stops rather than plan into a dead file.
    fn stop_requested(&self) -> bool {
        self.error.is_some()
    }
    fn record(&mut self, event: &Event<Q>) {
        let t = match event.shortcut_step() {
            Some(step) => {
                if let Some(frame) = self.tracker.finish() {
                    self.write_frame(&frame);
                }
                if let Some(view) = self.tracker.shortcut(event) {
                    let mut buf = std::mem::take(&mut self.buffer);
                    buf.clear();
                    if serde_json::to_writer(&mut buf, &foxglove::shortcut_update(event.iteration(), &view)).is_ok() {
                        self.write_at(self.scene_channel, shortcut_time_ns(event.iteration(), step), &buf);
                    }
                    self.buffer = buf;
                }
                shortcut_time_ns(event.iteration(), step)
            }
            None => {
                if let Some(frame) = self.tracker.push(event) {
                    self.write_frame(&frame);
                }
                iteration_time_ns(event.iteration())
            }
        };
        let Some(&cid) = self.channels.get(&event.kind()) else {
            return;
        };
        let mut buf = std::mem::take(&mut self.buffer);
        buf.clear();
        match event.write_payload_json(&mut buf) {
            Ok(()) => self.write_at(cid, t, &buf),
            Err(e) => {
                if self.error.is_none() {
                    self.error =
                        Some(SinkError::Mcap { path: self.path.clone(), message: format!("cannot encode event: {e}") })
                }
            }
        }
    }
}

impl RecordingSink for McapSink {
    fn finish(mut self) -> Result<(), SinkError> {
        if let Some(frame) = self.tracker.finish() {
            self.write_frame(&frame);
        }
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let Some(mut w) = self.writer.take() else {
            return Ok(());
        };
        w.finish().map_err(|e| SinkError::Mcap { path: self.path.clone(), message: error_text(&e) })?;
        let mut inner = w.into_inner();
        std::io::Write::flush(&mut inner).map_err(|error| SinkError::Io { path: self.path.clone(), error })
    }
}
