//! The `rrtrace.summary` record of a finished recording, read from the end of the file
//! without decoding its events: how `inspect` answers in milliseconds on a recording of a
//! million nodes.
//!
//! The record is trusted only when the file is whole: the MCAP footer and summary section
//! parse, the record sits inside the data section, and the data section's CRC (in its
//! `DataEnd` record) matches the bytes, which catches a truncated or damaged file. Anything
//! else gives `None`, and the caller folds the events instead (which reports what is wrong).

use crate::format::SUMMARY_METADATA_NAME;
use crate::summary::RunSummary;
use mcap::records::Record;
use mcap::sans_io::summary_reader::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

/// The summary section (schemas, channels, chunk indexes) is read with this record limit.
const SUMMARY_RECORD_LIMIT: usize = 64 << 20;

/// The largest `rrtrace.summary` record accepted: it holds counts and a few figures.
const SUMMARY_RECORD_MAX: u64 = 1 << 20;

/// A `DataEnd` record: opcode, length, CRC.
const DATA_END_LEN: u64 = 1 + 8 + 4;

/// The summary recorded in `path`'s `rrtrace.summary` record, if the file is whole and holds
/// one this build reads. Reads the footer, the summary section and the record, and the data
/// section once to check its CRC.
pub fn read_summary_record(path: impl AsRef<Path>) -> Option<RunSummary> {
    let mut file = std::fs::File::open(path.as_ref()).ok()?;
    let size = file.metadata().ok()?.len();
    let summary = summary_section(&mut file, size)?;
    let index = summary.metadata_indexes.iter().find(|m| m.name == SUMMARY_METADATA_NAME)?;
    // The summary section starts right after `DataEnd`, which ends the data section.
    let summary_start = summary_start(&mut file, size)?;
    let data_end = summary_start.checked_sub(DATA_END_LEN)?;
    if index.length > SUMMARY_RECORD_MAX || index.offset.checked_add(index.length)? > data_end {
        return None;
    }
    let crc = data_end_crc(&mut file, data_end)?;
    if crc == 0 || crc != crc_of(&mut file, data_end)? {
        return None;
    }
    file.seek(SeekFrom::Start(index.offset)).ok()?;
    let mut record = vec![0u8; usize::try_from(index.length).ok()?];
    file.read_exact(&mut record).ok()?;
    let (&opcode, rest) = record.split_first()?;
    let body = rest.get(8..)?;
    match mcap::parse_record(opcode, body).ok()? {
        Record::Metadata(m) if m.name == SUMMARY_METADATA_NAME => RunSummary::from_record(&m.metadata),
        _ => None,
    }
}

/// The file's MCAP summary section, read through the footer.
fn summary_section(file: &mut std::fs::File, size: u64) -> Option<mcap::Summary> {
    let options = SummaryReaderOptions::default().with_file_size(size).with_record_length_limit(SUMMARY_RECORD_LIMIT);
    let mut reader = SummaryReader::new_with_options(options);
    while let Some(event) = reader.next_event() {
        match event.ok()? {
            SummaryReadEvent::ReadRequest(need) => {
                let n = file.read(reader.insert(need)).ok()?;
                reader.notify_read(n);
            }
            SummaryReadEvent::SeekRequest(to) => {
                let at = file.seek(to).ok()?;
                reader.notify_seeked(at);
            }
        }
    }
    reader.finish()
}

/// Where the summary section starts, from the footer (the last 37 bytes: opcode, length,
/// summary start, summary offset start, CRC, magic).
fn summary_start(file: &mut std::fs::File, size: u64) -> Option<u64> {
    let mut footer = [0u8; 37];
    file.seek(SeekFrom::Start(size.checked_sub(footer.len() as u64)?)).ok()?;
    file.read_exact(&mut footer).ok()?;
    if footer[0] != 0x02 {
        return None;
    }
    let start = u64::from_le_bytes(footer[9..17].try_into().ok()?);
    (start > 0 && start < size).then_some(start)
}

/// The data section CRC that the `DataEnd` record at `at` holds.
fn data_end_crc(file: &mut std::fs::File, at: u64) -> Option<u32> {
    let mut record = [0u8; DATA_END_LEN as usize];
    file.seek(SeekFrom::Start(at)).ok()?;
    file.read_exact(&mut record).ok()?;
    if record[0] != 0x0F || u64::from_le_bytes(record[1..9].try_into().ok()?) != 4 {
        return None;
    }
    Some(u32::from_le_bytes(record[9..13].try_into().ok()?))
}

/// The CRC-32 of the file's first `len` bytes, read in blocks.
fn crc_of(file: &mut std::fs::File, len: u64) -> Option<u32> {
    file.seek(SeekFrom::Start(0)).ok()?;
    let mut hasher = crc32fast::Hasher::new();
    let mut block = vec![0u8; 1 << 20];
    let mut left = len;
    while left > 0 {
        let n = usize::try_from(left.min(block.len() as u64)).ok()?;
        let buf = block.get_mut(..n)?;
        file.read_exact(buf).ok()?;
        hasher.update(buf);
        left -= n as u64;
    }
    Some(hasher.finalize())
}
