//! MCAP back into events.

use super::ReadError;
use crate::event::{Event, EventKind, FORMAT_VERSION};
use crate::recording::RunHeader;
use crate::sink::mcap_names::METADATA_NAME;
use mcap::records::Record;
use std::collections::BTreeMap;
use std::path::Path;

/// A decoded recording: the run's inputs and its planner events in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// The run's inputs.
    pub header: RunHeader,
    /// Planner events (scene and stats topics are derived data and are not returned).
    pub events: Vec<Event<Vec<f64>>>,
}

/// Reads an rrtrace `.mcap` file, checking chunk CRCs.
pub fn read_mcap(path: impl AsRef<Path>) -> Result<Recording, ReadError> {
    let path_str = path.as_ref().display().to_string();
    let bytes = std::fs::read(path.as_ref()).map_err(|error| ReadError::Io { path: path_str.clone(), error })?;
    let mut topics: BTreeMap<u16, String> = BTreeMap::new();
    let mut header: Option<RunHeader> = None;
    let mut events = Vec::new();
    let reader = mcap::read::ChunkFlattener::new(&bytes).map_err(|e| ReadError::Corrupt {
        path: path_str.clone(),
        records: 0,
        message: e.to_string(),
    })?;
    for (records, rec) in (0u64..).zip(reader) {
        let rec = rec.map_err(|e| ReadError::Corrupt { path: path_str.clone(), records, message: e.to_string() })?;
        match rec {
            Record::Channel(c) => {
                topics.insert(c.id, c.topic.clone());
            }
            Record::Metadata(m) if m.name == METADATA_NAME => {
                let found: u32 = m.metadata.get("format_version").and_then(|v| v.parse().ok()).unwrap_or(0);
                if found != FORMAT_VERSION {
                    return Err(ReadError::Version {
                        path: path_str,
                        found,
                        writer: m.metadata.get("rrtrace_version").cloned().unwrap_or_default(),
                        supported: FORMAT_VERSION,
                    });
                }
                let h = m.metadata.get("header").map(|h| serde_json::from_str::<RunHeader>(h));
                match h {
                    Some(Ok(h)) => header = Some(h),
                    Some(Err(e)) => {
                        return Err(ReadError::Decode {
                            path: path_str,
                            topic: "metadata rrtrace".into(),
                            sequence: 0,
                            message: e.to_string(),
                        })
                    }
                    None => return Err(ReadError::NotRrtrace { path: path_str }),
                }
            }
            Record::Message { header: mh, data } => {
                let Some(topic) = topics.get(&mh.channel_id) else {
                    continue;
                };
                let Some(kind) = EventKind::from_topic(topic) else {
                    continue;
                };
                let ev = Event::from_payload_json(kind, &data).map_err(|e| ReadError::Decode {
                    path: path_str.clone(),
                    topic: topic.clone(),
                    sequence: mh.sequence,
                    message: e.to_string(),
                })?;
                events.push(ev);
            }
            _ => {}
        }
    }
    let header = header.ok_or(ReadError::NotRrtrace { path: path_str })?;
    Ok(Recording { header, events })
}
