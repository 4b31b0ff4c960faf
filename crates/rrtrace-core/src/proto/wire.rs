//! The Protocol Buffers wire format: the few primitives rrtrace's messages need (varints,
//! 64-bit fixed values, length-delimited bytes), written and read with bounds checks.

use super::ProtoError;

/// Wire type of varint-encoded scalars (integers, booleans, enums).
pub const VARINT: u8 = 0;
/// Wire type of `double` (and `fixed64`).
pub const FIXED64: u8 = 1;
/// Wire type of strings, bytes, nested messages and packed repeated scalars.
pub const LEN: u8 = 2;
/// Wire type of `float` (and `fixed32`).
pub const FIXED32: u8 = 5;

/// Appends `v` as a base-128 varint.
#[inline]
pub fn put_varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// Bytes `v` takes as a varint.
#[inline]
pub fn varint_len(v: u64) -> usize {
    (64 - (v | 1).leading_zeros() as usize).div_ceil(7)
}

/// Appends a field tag.
#[inline]
pub fn put_tag(out: &mut Vec<u8>, field: u32, wire: u8) {
    put_varint(out, (u64::from(field) << 3) | u64::from(wire));
}

/// Starts a length-delimited value (its tag already written): reserves the one byte of
/// length that most values need, and returns where the value's bytes start, for
/// [`close_len`].
#[inline]
pub fn open_len(out: &mut Vec<u8>) -> usize {
    out.push(0);
    out.len()
}

/// Ends the value opened by [`open_len`] at `start`: writes the length of the bytes since
/// into the reserved byte, moving them along only when the length needs a longer varint
/// (128 bytes or more), so small messages are written without a copy.
#[inline]
pub fn close_len(out: &mut Vec<u8>, start: usize) {
    let len = out.len() - start;
    if len < 0x80 {
        out[start - 1] = len as u8;
        return;
    }
    let n = varint_len(len as u64);
    out.resize(out.len() + n - 1, 0);
    out.copy_within(start..start + len, start + n - 1);
    let mut v = len as u64;
    for slot in &mut out[start - 1..start - 1 + n] {
        *slot = (v as u8 & 0x7f) | if v >= 0x80 { 0x80 } else { 0 };
        v >>= 7;
    }
}

/// An integer field as [`super::encode`] writes it: left out when 0, unless `present` (an
/// `Option` that is `Some`).
#[inline]
pub fn put_int_field(out: &mut Vec<u8>, field: u32, v: u64, present: bool) {
    if v != 0 || present {
        put_tag(out, field, VARINT);
        put_varint(out, v);
    }
}

/// A `double` field as [`super::encode`] writes it: left out when its bits are all zero
/// (so `-0.0` and NaN are written).
#[inline]
pub fn put_double_field(out: &mut Vec<u8>, field: u32, v: f64) {
    if v.to_bits() != 0 {
        put_tag(out, field, FIXED64);
        out.extend_from_slice(&v.to_le_bytes());
    }
}

/// A nested message field as [`super::encode`] writes it: always, even when empty; `body`
/// appends the message's fields.
#[inline]
pub fn put_message_field(out: &mut Vec<u8>, field: u32, body: impl FnOnce(&mut Vec<u8>)) {
    put_tag(out, field, LEN);
    let start = open_len(out);
    body(out);
    close_len(out, start);
}

/// One field value as found on the wire.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value<'a> {
    /// Wire type 0.
    Varint(u64),
    /// Wire type 1.
    Fixed64(u64),
    /// Wire type 2: the bytes (a string, a message, or packed scalars).
    Len(&'a [u8]),
    /// Wire type 5.
    Fixed32(u32),
}

/// Reads fields from one message's bytes.
#[derive(Debug, Clone)]
pub struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    /// A reader over one message.
    pub fn new(buf: &'a [u8]) -> Self {
        Reader { buf, pos: 0 }
    }

    /// Whether every byte was read.
    pub fn is_empty(&self) -> bool {
        self.pos >= self.buf.len()
    }

    /// The bytes not read yet.
    pub fn rest(&self) -> &'a [u8] {
        &self.buf[self.pos.min(self.buf.len())..]
    }

    /// Reads a varint (at most 10 bytes).
    #[inline]
    pub fn varint(&mut self) -> Result<u64, ProtoError> {
        // Most varints here (tags, small counts and ids) are one byte.
        if let Some(&b) = self.buf.get(self.pos).filter(|&&b| b < 0x80) {
            self.pos += 1;
            return Ok(u64::from(b));
        }
        let mut v = 0u64;
        for shift in (0..70).step_by(7) {
            let Some(&b) = self.buf.get(self.pos) else {
                return Err(ProtoError::wire(self.pos, "the message ends inside a varint"));
            };
            self.pos += 1;
            if shift == 63 && b > 1 {
                return Err(ProtoError::wire(self.pos - 1, "a varint overflows 64 bits"));
            }
            v |= u64::from(b & 0x7f) << shift;
            if b & 0x80 == 0 {
                return Ok(v);
            }
        }
        Err(ProtoError::wire(self.pos, "a varint longer than 10 bytes"))
    }

    /// Reads 8 little-endian bytes.
    pub fn fixed64(&mut self) -> Result<u64, ProtoError> {
        let bytes = self.take(8)?;
        let mut b = [0u8; 8];
        b.copy_from_slice(bytes);
        Ok(u64::from_le_bytes(b))
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], ProtoError> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.buf.len());
        let Some(end) = end else {
            return Err(ProtoError::wire(self.pos, "a value runs past the end of the message"));
        };
        let out = &self.buf[self.pos..end];
        self.pos = end;
        Ok(out)
    }

    /// The next field (number and value), or `None` at the end of the message.
    #[inline]
    pub fn field(&mut self) -> Result<Option<(u32, Value<'a>)>, ProtoError> {
        if self.is_empty() {
            return Ok(None);
        }
        let at = self.pos;
        let key = self.varint()?;
        let number = key >> 3;
        if number == 0 || number > u64::from(u32::MAX >> 3) {
            return Err(ProtoError::wire(at, "a field number out of range"));
        }
        let value = match (key & 7) as u8 {
            VARINT => Value::Varint(self.varint()?),
            FIXED64 => Value::Fixed64(self.fixed64()?),
            LEN => {
                let len = self.varint()?;
                let len = usize::try_from(len).map_err(|_| ProtoError::wire(self.pos, "a length out of range"))?;
                Value::Len(self.take(len)?)
            }
            FIXED32 => {
                let bytes = self.take(4)?;
                let mut b = [0u8; 4];
                b.copy_from_slice(bytes);
                Value::Fixed32(u32::from_le_bytes(b))
            }
            w => return Err(ProtoError::wire(at, &format!("wire type {w} (groups are not supported)"))),
        };
        Ok(Some((number as u32, value)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn varints_round_trip_and_close_len_backfills() {
        for v in [0u64, 1, 127, 128, 300, 16_383, 16_384, u32::MAX as u64, u64::MAX] {
            let mut out = Vec::new();
            put_varint(&mut out, v);
            assert_eq!(out.len(), varint_len(v), "{v}");
            assert_eq!(Reader::new(&out).varint().ok(), Some(v));
        }
        for len in [0usize, 5, 127, 128, 20_000] {
            let mut out = vec![9u8];
            put_tag(&mut out, 3, LEN);
            let start = open_len(&mut out);
            out.extend(std::iter::repeat_n(7u8, len));
            close_len(&mut out, start);
            let mut r = Reader::new(&out[1..]);
            assert_eq!(r.field().ok().flatten(), Some((3, Value::Len(&vec![7u8; len][..]))));
            assert!(r.is_empty());
        }
    }

    #[test]
    fn malformed_input_is_an_error_not_a_panic() {
        for bad in [&[0x08u8][..], &[0x0a, 0x05, 1, 2], &[0x09, 1, 2, 3], &[0x0b], &[0x00, 0x01], &[0xff; 12]] {
            let mut r = Reader::new(bad);
            assert!(r.field().is_err(), "{bad:?}");
        }
    }
}
