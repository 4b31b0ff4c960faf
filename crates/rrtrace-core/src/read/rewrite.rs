//! Re-encoding a recording record by record, optionally editing it on the way: how the crafted
//! files of the bad-input tests and the fuzz seeds are made from real recordings.
//!
//! Everything in the data section is copied (header, schemas, channels, messages, metadata,
//! attachments, with their ids), except the `rrtrace.summary` record; the MCAP summary
//! section is rebuilt by the writer.

use mcap::records::Record;
use mcap::{Attachment, McapError, WriteOptions};
use std::collections::BTreeMap;
use std::io::Cursor;

/// How the copy is written.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewriteOptions {
    /// zstd chunks (as rrtrace writes them); off: plain chunks a fuzzer can mutate.
    pub compress: bool,
    /// Chunk and section CRCs; off: CRC fields are 0 (readers skip the check), so a fuzzer's
    /// edits reach the message decoder instead of failing the CRC.
    pub crcs: bool,
    /// Keep only the first this many messages (of those `edit` keeps).
    pub max_messages: Option<usize>,
    /// Empty schema bodies and no attachments (rrtrace's reader needs neither; the map is also
    /// in the `rrtrace` metadata): small fuzz seeds.
    pub strip: bool,
}

impl Default for RewriteOptions {
    fn default() -> Self {
        RewriteOptions { compress: true, crcs: true, max_messages: None, strip: false }
    }
}

/// One item offered to the edit callback.
#[derive(Debug)]
pub enum Item<'a> {
    /// A message: its topic, sequence number and payload (editable).
    Message {
        /// The channel's topic.
        topic: &'a str,
        /// The message's sequence number.
        sequence: u32,
        /// The payload.
        data: &'a mut Vec<u8>,
    },
    /// A metadata record: its name and key-value pairs (editable).
    Metadata {
        /// The record's name (`rrtrace` for the run header).
        name: &'a str,
        /// Its entries.
        entries: &'a mut BTreeMap<String, String>,
    },
}

/// Copies the MCAP file in `input`, passing each message and metadata record through `edit`
/// (return `false` to drop it), and returns the new file's bytes.
pub fn rewrite_mcap(
    input: &[u8],
    options: RewriteOptions,
    mut edit: impl FnMut(Item<'_>) -> bool,
) -> Result<Vec<u8>, McapError> {
    let mut writer = None;
    let mut topics = BTreeMap::new();
    let mut messages = 0usize;
    for record in mcap::read::ChunkFlattener::new(input)? {
        match record? {
            Record::Header(h) => {
                let w = WriteOptions::new()
                    .profile(h.profile)
                    .library(h.library)
                    .compression(options.compress.then_some(mcap::Compression::Zstd))
                    .compression_threads(0)
                    .calculate_chunk_crcs(options.crcs)
                    .calculate_data_section_crc(options.crcs)
                    .calculate_summary_section_crc(options.crcs)
                    .calculate_attachment_crcs(options.crcs)
                    .create(Cursor::new(Vec::new()))?;
                writer = Some(w);
            }
            Record::DataEnd(_) => break,
            record => {
                let Some(w) = writer.as_mut() else { return Err(McapError::BadMagic) };
                match record {
                    Record::Schema { header, data } => {
                        let data: &[u8] = if options.strip { b"" } else { &data };
                        w.add_schema_with_id(header.id, &header.name, &header.encoding, data)?;
                    }
                    Record::Channel(c) => {
                        w.add_channel_with_id(c.id, c.schema_id, &c.topic, &c.message_encoding, &c.metadata)?;
                        topics.insert(c.id, c.topic.clone());
                    }
                    Record::Message { header, data } => {
                        if options.max_messages.is_some_and(|m| messages >= m) {
                            continue;
                        }
                        let mut data = data.into_owned();
                        let topic = topics.get(&header.channel_id).map_or("", String::as_str);
                        if edit(Item::Message { topic, sequence: header.sequence, data: &mut data }) {
                            messages += 1;
                            w.write_to_known_channel(&header, &data)?;
                        }
                    }
                    // The summary record describes the original events, which the edit may
                    // change: it is left out, and readers fold the copy's events.
                    Record::Metadata(m) if m.name == crate::format::SUMMARY_METADATA_NAME => {}
                    // Not a match guard: the edit needs the record mutably.
                    #[allow(clippy::collapsible_match)]
                    Record::Metadata(mut m) => {
                        if edit(Item::Metadata { name: &m.name, entries: &mut m.metadata }) {
                            w.write_metadata(&m)?;
                        }
                    }
                    Record::Attachment { .. } if options.strip => {}
                    Record::Attachment { header, data, .. } => w.attach(&Attachment {
                        log_time: header.log_time,
                        create_time: header.create_time,
                        name: header.name,
                        media_type: header.media_type,
                        data,
                    })?,
                    _ => {}
                }
            }
        }
    }
    let Some(mut w) = writer else { return Err(McapError::BadMagic) };
    w.finish()?;
    Ok(w.into_inner().into_inner())
}
