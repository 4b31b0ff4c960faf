//! Length fields inside MCAP records, checked before the `mcap` crate parses them.
//!
//! mcap 0.26 reads a string by reserving its declared length (a u32) before reading it, so a
//! record claiming a 4 GB topic name allocates 4 GB even when the record is 50 bytes long; and
//! an attachment record shorter than its fixed fields makes it slice out of range (a panic).
//! Both were found by fuzzing (`fuzz/`), as was a chunk nested in a chunk (its compression
//! name read the same way). Every string, map and the attachment's fixed tail must
//! fit inside the record; a record that breaks off in fixed fields is left to the parser,
//! which reports it without allocating.

/// Walks the length-prefixed fields of a record body.
struct Fields<'a> {
    body: &'a [u8],
    at: usize,
}

type Check = Result<(), String>;

impl Fields<'_> {
    fn left(&self) -> usize {
        self.body.len().saturating_sub(self.at)
    }

    /// Skips `n` fixed bytes; `false` when the body ends first (the parser reports that).
    fn skip(&mut self, n: usize) -> bool {
        if n > self.left() {
            return false;
        }
        self.at += n;
        true
    }

    fn u32(&mut self) -> Option<u32> {
        let b = self.body.get(self.at..self.at + 4)?;
        self.at += 4;
        Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    /// A u32-length-prefixed field that must end by `end`.
    fn sized(&mut self, what: &str, end: usize) -> Result<bool, String> {
        let Some(len) = self.u32() else { return Ok(false) };
        let room = end.saturating_sub(self.at);
        if len as usize > room {
            return Err(format!("{what} claims {len} bytes, {room} remain in the record"));
        }
        self.at += len as usize;
        Ok(true)
    }

    fn string(&mut self, what: &str) -> Result<bool, String> {
        self.sized(what, self.body.len())
    }

    /// A string-to-string map: its byte length, then strings that must stay inside it.
    fn string_map(&mut self, what: &str) -> Result<bool, String> {
        let start = self.at;
        let Some(len) = self.u32() else { return Ok(false) };
        let end = self.at.saturating_add(len as usize);
        if end > self.body.len() {
            return Err(format!("{what} claims {len} bytes, {} remain in the record", self.body.len() - start - 4));
        }
        while self.at < end {
            if !self.sized(what, end)? {
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// At least `n` more bytes must follow (fixed fields the parser slices without checking).
    fn at_least(&self, n: usize, what: &str) -> Result<bool, String> {
        if self.left() < n {
            return Err(format!("{what} has {} bytes, {n} needed", self.left()));
        }
        Ok(true)
    }
}

/// Checks the length fields of one record (`op` its opcode) against the record's size.
pub(crate) fn check_record(op: u8, body: &[u8]) -> Check {
    let mut f = Fields { body, at: 0 };
    // Each chain stops quietly where the record breaks off in fixed fields (the parser then
    // reports it) and fails on the first length that does not fit.
    let _complete = match op {
        // Header: profile, library.
        0x01 => f.string("header profile")? && f.string("header library")?,
        // Schema: id, name, encoding (data is checked by the parser).
        0x03 => f.skip(2) && f.string("schema name")? && f.string("schema encoding")?,
        // Channel: id, schema id, topic, message encoding, metadata.
        0x04 => {
            f.skip(4)
                && f.string("channel topic")?
                && f.string("channel message encoding")?
                && f.string_map("channel metadata")?
        }
        // Chunk (only ever met nested inside another chunk, which the reader refuses): three u64,
        // a u32 CRC, compression.
        0x06 => f.skip(28) && f.string("chunk compression")?,
        // Chunk index: four u64, message index offsets (a map), u64, compression.
        0x08 => {
            f.skip(32)
                && f.sized("chunk index offsets", body.len())?
                && f.skip(8)
                && f.string("chunk index compression")?
        }
        // Attachment: two u64, name, media type, then a u64 data length, data and a u32 CRC.
        0x09 => {
            f.skip(16)
                && f.string("attachment name")?
                && f.string("attachment media type")?
                && f.at_least(12, "attachment record after its name")?
        }
        // Attachment index: five u64, name, media type.
        0x0A => f.skip(40) && f.string("attachment index name")? && f.string("attachment index media type")?,
        // Metadata: name, map.
        0x0C => f.string("metadata name")? && f.string_map("metadata map")?,
        // Metadata index: two u64, name.
        0x0D => f.skip(16) && f.string("metadata index name")?,
        _ => true,
    };
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::check_record;

    #[test]
    fn lengths_beyond_the_record_are_refused() {
        // A channel whose topic claims 2 GB.
        let mut channel = vec![1, 0, 1, 0];
        channel.extend_from_slice(&(2u32 << 30).to_le_bytes());
        channel.extend_from_slice(b"/planner/sample");
        assert!(check_record(0x04, &channel).unwrap_err().contains("channel topic claims 2147483648 bytes"));
        // A metadata map whose inner string overruns the map.
        let mut meta = 7u32.to_le_bytes().to_vec();
        meta.extend_from_slice(b"rrtrace");
        meta.extend_from_slice(&8u32.to_le_bytes());
        meta.extend_from_slice(&100u32.to_le_bytes());
        meta.extend_from_slice(b"abcd");
        assert!(check_record(0x0C, &meta).unwrap_err().contains("metadata map"));
        // An attachment cut right after its strings.
        let mut att = vec![0u8; 16];
        att.extend_from_slice(&0u32.to_le_bytes());
        att.extend_from_slice(&0u32.to_le_bytes());
        att.extend_from_slice(&[0, 0]);
        assert!(check_record(0x09, &att).is_err());
        // Well-formed and merely short records pass (the parser reports the short ones).
        let mut ok = 4u32.to_le_bytes().to_vec();
        ok.extend_from_slice(b"ros1");
        ok.extend_from_slice(&0u32.to_le_bytes());
        assert!(check_record(0x01, &ok).is_ok());
        assert!(check_record(0x04, &[1, 0]).is_ok());
    }
}
