//! `.rrd` files back into comparable content, with Rerun's own decoder.
//!
//! Rerun row ids and chunk ids are time-based and differ between runs, and chunk boundaries
//! are an encoding detail, so two recordings are compared by their *rows*: entity path,
//! time point and component values, one line each, sorted.

use super::ReadError;
use re_log_encoding::DecoderApp;
use rerun::external::arrow::array::Array as _;
use rerun::external::re_log_types::{LogMsg, StoreKind};
use rerun::log::Chunk;
use std::io::BufReader;
use std::path::Path;

/// Every row of the recording store (not the blueprint) as a line of text, sorted:
/// `entity | timeline=value ... | component=values`.
pub fn rrd_content(path: impl AsRef<Path>) -> Result<Vec<String>, ReadError> {
    let path_str = path.as_ref().display().to_string();
    let file = std::fs::File::open(path.as_ref()).map_err(|error| ReadError::Io { path: path_str.clone(), error })?;
    let mut lines = Vec::new();
    for (records, msg) in (0u64..).zip(DecoderApp::decode_lazy(BufReader::new(file))) {
        let msg = msg.map_err(|e| ReadError::RrdCorrupt { path: path_str.clone(), records, message: e.to_string() })?;
        let LogMsg::ArrowMsg(store_id, arrow) = msg else {
            continue;
        };
        if store_id.kind() != StoreKind::Recording {
            continue;
        }
        let chunk = Chunk::from_arrow_msg(&arrow).map_err(|e| ReadError::RrdCorrupt {
            path: path_str.clone(),
            records,
            message: e.to_string(),
        })?;
        chunk_rows(&chunk, &mut lines);
    }
    lines.sort();
    Ok(lines)
}

fn chunk_rows(chunk: &Chunk, out: &mut Vec<String>) {
    let entity = chunk.entity_path().to_string();
    let mut timelines: Vec<_> = chunk.timelines().iter().map(|(name, col)| (name.to_string(), col)).collect();
    timelines.sort_by(|a, b| a.0.cmp(&b.0));
    let mut components: Vec<_> = chunk.components().values().collect();
    components.sort_by_key(|c| c.descriptor.to_string());
    for row in 0..chunk.num_rows() {
        let mut line = entity.clone();
        line.push_str(" |");
        if timelines.is_empty() {
            line.push_str(" static");
        }
        for (name, col) in &timelines {
            line.push_str(&format!(" {name}={}", col.times_raw()[row]));
        }
        line.push_str(" |");
        for c in &components {
            if c.list_array.is_valid(row) {
                line.push_str(&format!(" {}={:?}", c.descriptor, c.list_array.value(row)));
            }
        }
        out.push(line);
    }
}
