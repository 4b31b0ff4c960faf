//! Writes a `serde::Serialize` struct as a protobuf message, by the rule in the module docs.

use super::wire::{close_len, open_len, put_tag, put_varint, FIXED64, LEN, VARINT};
use super::{ProtoError, JSON_TEXT};
use serde::ser::{self, Impossible, Serialize};

/// Appends `value` (a struct) to `out` as a protobuf message.
pub fn encode<T: Serialize + ?Sized>(value: &T, out: &mut Vec<u8>) -> Result<(), ProtoError> {
    value.serialize(TopSer { out })
}

fn unsupported(what: &str) -> ProtoError {
    ProtoError::Shape(format!("{what} has no protobuf encoding in rrtrace's mapping"))
}

/// A message's fields: numbered in declaration order.
struct MessageSer<'a> {
    out: &'a mut Vec<u8>,
    field: u32,
    /// Where the message's bytes start, for a nested message (its length goes before them).
    start: Option<usize>,
}

impl ser::SerializeStruct for MessageSer<'_> {
    type Ok = ();
    type Error = ProtoError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, _key: &'static str, value: &T) -> Result<(), ProtoError> {
        self.field += 1;
        value.serialize(FieldSer { out: self.out, field: self.field, present: false })
    }
    fn skip_field(&mut self, _key: &'static str) -> Result<(), ProtoError> {
        self.field += 1;
        Ok(())
    }
    fn end(self) -> Result<(), ProtoError> {
        if let Some(start) = self.start {
            close_len(self.out, start);
        }
        Ok(())
    }
}

/// The top-level value: must be a struct.
struct TopSer<'a> {
    out: &'a mut Vec<u8>,
}

macro_rules! reject {
    ($($name:ident($($arg:ty),*);)*) => {
        $(fn $name(self, $(_: $arg),*) -> Result<(), ProtoError> { Err(unsupported(stringify!($name))) })*
    };
}

/// The `Serializer` methods every encoder here shares: a binary format, and errors for the
/// shapes rrtrace's mapping has no encoding of.
macro_rules! no_compounds {
    () => {
        /// A binary format: types that write themselves differently for one (such as a
        /// hand-encoded message, as bytes) may.
        fn is_human_readable(&self) -> bool {
            false
        }
        type SerializeTupleStruct = Impossible<(), ProtoError>;
        type SerializeTupleVariant = Impossible<(), ProtoError>;
        type SerializeMap = Impossible<(), ProtoError>;
        type SerializeStructVariant = Impossible<(), ProtoError>;
        fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Self::SerializeTupleStruct, ProtoError> {
            Err(unsupported("a tuple struct"))
        }
        fn serialize_tuple_variant(
            self,
            _: &'static str,
            _: u32,
            _: &'static str,
            _: usize,
        ) -> Result<Self::SerializeTupleVariant, ProtoError> {
            Err(unsupported("a tuple variant"))
        }
        fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, ProtoError> {
            Err(unsupported("a map"))
        }
        fn serialize_struct_variant(
            self,
            _: &'static str,
            _: u32,
            _: &'static str,
            _: usize,
        ) -> Result<Self::SerializeStructVariant, ProtoError> {
            Err(unsupported("a struct variant"))
        }
        fn serialize_newtype_variant<T: Serialize + ?Sized>(
            self,
            _: &'static str,
            _: u32,
            _: &'static str,
            _: &T,
        ) -> Result<(), ProtoError> {
            Err(unsupported("a newtype variant"))
        }
        fn serialize_char(self, _: char) -> Result<(), ProtoError> {
            Err(unsupported("a char"))
        }
    };
}

/// `Serializer` methods for the scalars that are varints on the wire (and `f32`, widened),
/// given the type's `varint(self, u64)` and `serialize_f64`.
macro_rules! varints {
    () => {
        fn serialize_bool(self, v: bool) -> Result<(), ProtoError> {
            self.varint(u64::from(v))
        }
        fn serialize_i8(self, v: i8) -> Result<(), ProtoError> {
            self.varint(i64::from(v) as u64)
        }
        fn serialize_i16(self, v: i16) -> Result<(), ProtoError> {
            self.varint(i64::from(v) as u64)
        }
        fn serialize_i32(self, v: i32) -> Result<(), ProtoError> {
            self.varint(i64::from(v) as u64)
        }
        fn serialize_i64(self, v: i64) -> Result<(), ProtoError> {
            self.varint(v as u64)
        }
        fn serialize_u8(self, v: u8) -> Result<(), ProtoError> {
            self.varint(u64::from(v))
        }
        fn serialize_u16(self, v: u16) -> Result<(), ProtoError> {
            self.varint(u64::from(v))
        }
        fn serialize_u32(self, v: u32) -> Result<(), ProtoError> {
            self.varint(u64::from(v))
        }
        fn serialize_u64(self, v: u64) -> Result<(), ProtoError> {
            self.varint(v)
        }
        fn serialize_f32(self, v: f32) -> Result<(), ProtoError> {
            self.serialize_f64(f64::from(v))
        }
    };
}

impl<'a> ser::Serializer for TopSer<'a> {
    type Ok = ();
    type Error = ProtoError;
    type SerializeSeq = Impossible<(), ProtoError>;
    type SerializeTuple = Impossible<(), ProtoError>;
    type SerializeStruct = MessageSer<'a>;
    no_compounds!();
    reject! {
        serialize_bool(bool); serialize_i8(i8); serialize_i16(i16); serialize_i32(i32); serialize_i64(i64);
        serialize_u8(u8); serialize_u16(u16); serialize_u32(u32); serialize_u64(u64);
        serialize_f32(f32); serialize_f64(f64); serialize_str(&str); serialize_bytes(&[u8]);
        serialize_none(); serialize_unit(); serialize_unit_struct(&'static str);
        serialize_unit_variant(&'static str, u32, &'static str);
    }
    fn serialize_some<T: Serialize + ?Sized>(self, _: &T) -> Result<(), ProtoError> {
        Err(unsupported("a top-level option"))
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(self, _: &'static str, v: &T) -> Result<(), ProtoError> {
        v.serialize(self)
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Self::SerializeSeq, ProtoError> {
        Err(unsupported("a top-level sequence"))
    }
    fn serialize_tuple(self, _: usize) -> Result<Self::SerializeTuple, ProtoError> {
        Err(unsupported("a top-level tuple"))
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<MessageSer<'a>, ProtoError> {
        Ok(MessageSer { out: self.out, field: 0, start: None })
    }
}

/// One field's value. `present`: the field is an `Option` that is `Some`, so it is written even
/// when it holds the default.
struct FieldSer<'a> {
    out: &'a mut Vec<u8>,
    field: u32,
    present: bool,
}

impl FieldSer<'_> {
    fn varint(self, v: u64) -> Result<(), ProtoError> {
        if v != 0 || self.present {
            put_tag(self.out, self.field, VARINT);
            put_varint(self.out, v);
        }
        Ok(())
    }
    fn bytes(self, v: &[u8]) -> Result<(), ProtoError> {
        if !v.is_empty() || self.present {
            put_tag(self.out, self.field, LEN);
            put_varint(self.out, v.len() as u64);
            self.out.extend_from_slice(v);
        }
        Ok(())
    }
}

impl<'a> ser::Serializer for FieldSer<'a> {
    type Ok = ();
    type Error = ProtoError;
    type SerializeSeq = SeqSer<'a>;
    type SerializeTuple = SeqSer<'a>;
    type SerializeStruct = MessageSer<'a>;
    no_compounds!();
    varints!();
    fn serialize_f64(self, v: f64) -> Result<(), ProtoError> {
        if v.to_bits() != 0 || self.present {
            put_tag(self.out, self.field, FIXED64);
            self.out.extend_from_slice(&v.to_le_bytes());
        }
        Ok(())
    }
    fn serialize_str(self, v: &str) -> Result<(), ProtoError> {
        self.bytes(v.as_bytes())
    }
    fn serialize_bytes(self, v: &[u8]) -> Result<(), ProtoError> {
        self.bytes(v)
    }
    fn serialize_none(self) -> Result<(), ProtoError> {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> Result<(), ProtoError> {
        v.serialize(FieldSer { present: true, ..self })
    }
    fn serialize_unit(self) -> Result<(), ProtoError> {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), ProtoError> {
        Ok(())
    }
    fn serialize_unit_variant(self, _: &'static str, index: u32, _: &'static str) -> Result<(), ProtoError> {
        self.varint(u64::from(index))
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(self, name: &'static str, v: &T) -> Result<(), ProtoError> {
        if name == JSON_TEXT {
            let text = serde_json::to_vec(v).map_err(|e| ProtoError::Shape(e.to_string()))?;
            return FieldSer { present: true, ..self }.bytes(&text);
        }
        v.serialize(self)
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<SeqSer<'a>, ProtoError> {
        Ok(SeqSer::new(self.out, self.field, self.present))
    }
    fn serialize_tuple(self, _: usize) -> Result<SeqSer<'a>, ProtoError> {
        Ok(SeqSer::new(self.out, self.field, self.present))
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<MessageSer<'a>, ProtoError> {
        put_tag(self.out, self.field, LEN);
        let start = open_len(self.out);
        Ok(MessageSer { out: self.out, field: 0, start: Some(start) })
    }
}

/// A repeated field. Scalars are packed into one length-delimited value; structs and
/// sequences are one length-delimited value each. An optional sequence is wrapped in an
/// `rrtrace.Values` message (so that it has presence).
struct SeqSer<'a> {
    out: &'a mut Vec<u8>,
    field: u32,
    /// Start of the packed scalars' bytes, once the first scalar is written.
    packed: Option<usize>,
    /// Start of the wrapping `Values` message's bytes.
    wrap: Option<usize>,
}

impl<'a> SeqSer<'a> {
    fn new(out: &'a mut Vec<u8>, field: u32, wrapped: bool) -> Self {
        if wrapped {
            put_tag(out, field, LEN);
            let wrap = Some(open_len(out));
            SeqSer { out, field: 1, packed: None, wrap }
        } else {
            SeqSer { out, field, packed: None, wrap: None }
        }
    }
    fn finish(self) -> Result<(), ProtoError> {
        if let Some(start) = self.packed {
            close_len(self.out, start);
        }
        if let Some(start) = self.wrap {
            close_len(self.out, start);
        }
        Ok(())
    }
}

impl ser::SerializeSeq for SeqSer<'_> {
    type Ok = ();
    type Error = ProtoError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), ProtoError> {
        v.serialize(ElemSer { out: self.out, field: self.field, packed: &mut self.packed })
    }
    fn end(self) -> Result<(), ProtoError> {
        self.finish()
    }
}

impl ser::SerializeTuple for SeqSer<'_> {
    type Ok = ();
    type Error = ProtoError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), ProtoError> {
        ser::SerializeSeq::serialize_element(self, v)
    }
    fn end(self) -> Result<(), ProtoError> {
        self.finish()
    }
}

/// One element of a repeated field.
struct ElemSer<'a> {
    out: &'a mut Vec<u8>,
    field: u32,
    packed: &'a mut Option<usize>,
}

impl<'a> ElemSer<'a> {
    fn scalar(self) -> Result<&'a mut Vec<u8>, ProtoError> {
        if self.packed.is_none() {
            put_tag(self.out, self.field, LEN);
            *self.packed = Some(open_len(self.out));
        }
        Ok(self.out)
    }
    fn varint(self, v: u64) -> Result<(), ProtoError> {
        put_varint(self.scalar()?, v);
        Ok(())
    }
    fn message_start(&mut self) -> Result<usize, ProtoError> {
        if self.packed.is_some() {
            return Err(unsupported("a sequence mixing scalars and messages"));
        }
        put_tag(self.out, self.field, LEN);
        Ok(open_len(self.out))
    }
}

impl<'a> ser::Serializer for ElemSer<'a> {
    type Ok = ();
    type Error = ProtoError;
    type SerializeSeq = SeqSer<'a>;
    type SerializeTuple = SeqSer<'a>;
    type SerializeStruct = MessageSer<'a>;
    no_compounds!();
    reject! {
        serialize_none(); serialize_unit(); serialize_unit_struct(&'static str);
    }
    varints!();
    fn serialize_f64(self, v: f64) -> Result<(), ProtoError> {
        self.scalar()?.extend_from_slice(&v.to_le_bytes());
        Ok(())
    }
    fn serialize_str(self, v: &str) -> Result<(), ProtoError> {
        self.serialize_bytes(v.as_bytes())
    }
    /// One length-delimited element: repeated `bytes`, or an embedded message that a type
    /// encoded itself (the same on the wire).
    fn serialize_bytes(mut self, v: &[u8]) -> Result<(), ProtoError> {
        let start = self.message_start()?;
        self.out.extend_from_slice(v);
        close_len(self.out, start);
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, _: &T) -> Result<(), ProtoError> {
        Err(unsupported("a sequence of options"))
    }
    fn serialize_unit_variant(self, _: &'static str, index: u32, _: &'static str) -> Result<(), ProtoError> {
        self.varint(u64::from(index))
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(self, _: &'static str, v: &T) -> Result<(), ProtoError> {
        v.serialize(self)
    }
    fn serialize_seq(mut self, _: Option<usize>) -> Result<SeqSer<'a>, ProtoError> {
        // An element that is itself a sequence (a state in a path): one `Values` message.
        let start = self.message_start()?;
        Ok(SeqSer { out: self.out, field: 1, packed: None, wrap: Some(start) })
    }
    fn serialize_tuple(self, len: usize) -> Result<SeqSer<'a>, ProtoError> {
        self.serialize_seq(Some(len))
    }
    fn serialize_struct(mut self, _: &'static str, _: usize) -> Result<MessageSer<'a>, ProtoError> {
        let start = self.message_start()?;
        Ok(MessageSer { out: self.out, field: 0, start: Some(start) })
    }
}
