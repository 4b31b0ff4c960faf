//! Reads a protobuf message back into a `serde::Deserialize` struct, by the rule in the module
//! docs. Unknown fields are skipped and missing ones take their defaults, so a reader accepts
//! messages from newer writers (new fields) and older ones (fields not yet written). Nothing
//! is sized by a value read from the bytes: every length is checked against the bytes held.

use super::wire::{Reader, Value};
use super::{ProtoError, JSON_TEXT};
use serde::de::{self, DeserializeSeed, IntoDeserializer, Visitor};
use serde::forward_to_deserialize_any;

/// The most fields a message may have (the longest rrtrace message has 14).
const MAX_FIELDS: usize = 32;

/// Decodes one message (`data`) as a `T` (a struct).
pub fn decode<'de, T: de::Deserialize<'de>>(data: &'de [u8]) -> Result<T, ProtoError> {
    T::deserialize(MessageDe { buf: data })
}

fn wrong(what: &str, found: &Value) -> ProtoError {
    let wire = match found {
        Value::Varint(_) => "a varint",
        Value::Fixed64(_) => "a 64-bit value",
        Value::Len(_) => "a length-delimited value",
        Value::Fixed32(_) => "a 32-bit value",
    };
    ProtoError::Shape(format!("expected {what}, found {wire}"))
}

fn in_field(name: &str, e: ProtoError) -> ProtoError {
    ProtoError::Shape(format!("field `{name}`: {e}"))
}

/// A whole message.
struct MessageDe<'de> {
    buf: &'de [u8],
}

impl<'de> de::Deserializer<'de> for MessageDe<'de> {
    type Error = ProtoError;
    fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, ProtoError> {
        Err(ProtoError::Shape("only structs decode from a protobuf message".into()))
    }
    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, ProtoError> {
        if fields.len() > MAX_FIELDS {
            return Err(ProtoError::Shape(format!("a message of {} fields (at most {MAX_FIELDS})", fields.len())));
        }
        let mut last: [Option<Value<'de>>; MAX_FIELDS] = [None; MAX_FIELDS];
        let mut r = Reader::new(self.buf);
        while let Some((n, v)) = r.field()? {
            if let Some(slot) = last.get_mut(n as usize - 1).filter(|_| (n as usize) <= fields.len()) {
                *slot = Some(v);
            }
        }
        visitor.visit_map(StructAccess { buf: self.buf, fields, last, next: 0 })
    }
    fn deserialize_newtype_struct<V: Visitor<'de>>(self, _: &'static str, v: V) -> Result<V::Value, ProtoError> {
        v.visit_newtype_struct(self)
    }
    forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf option unit
        unit_struct seq tuple tuple_struct map enum identifier ignored_any
    }
}

/// The fields of one message, in declaration order.
struct StructAccess<'de> {
    buf: &'de [u8],
    fields: &'static [&'static str],
    last: [Option<Value<'de>>; MAX_FIELDS],
    next: usize,
}

impl<'de> de::MapAccess<'de> for StructAccess<'de> {
    type Error = ProtoError;
    fn next_key_seed<K: DeserializeSeed<'de>>(&mut self, seed: K) -> Result<Option<K::Value>, ProtoError> {
        // By index, not name: serde's derived field visitors take both, and an index needs no
        // string comparison.
        if self.next < self.fields.len() {
            seed.deserialize((self.next as u64).into_deserializer()).map(Some)
        } else {
            Ok(None)
        }
    }
    fn next_value_seed<S: DeserializeSeed<'de>>(&mut self, seed: S) -> Result<S::Value, ProtoError> {
        let i = self.next;
        self.next += 1;
        let field = FieldDe { msg: self.buf, number: i as u32 + 1, value: self.last[i], wrapped: false };
        seed.deserialize(field).map_err(|e| in_field(self.fields[i], e))
    }
}

/// One field of a message: its last occurrence (`value`) and, for repeated fields, the
/// message to find every occurrence in. `wrapped`: inside `Some`, where a sequence is an
/// `rrtrace.Values` message.
struct FieldDe<'de> {
    msg: &'de [u8],
    number: u32,
    value: Option<Value<'de>>,
    wrapped: bool,
}

fn varint_of(v: Option<Value>) -> Result<u64, ProtoError> {
    match v {
        None => Ok(0),
        Some(Value::Varint(x)) => Ok(x),
        Some(other) => Err(wrong("a varint", &other)),
    }
}

fn double_of(v: Option<Value>) -> Result<f64, ProtoError> {
    match v {
        None => Ok(0.0),
        Some(Value::Fixed64(b)) => Ok(f64::from_bits(b)),
        Some(Value::Fixed32(b)) => Ok(f64::from(f32::from_bits(b))),
        Some(other) => Err(wrong("a double", &other)),
    }
}

fn int<T: TryFrom<u64>>(v: u64, what: &str) -> Result<T, ProtoError> {
    T::try_from(v).map_err(|_| ProtoError::Shape(format!("{v} does not fit {what}")))
}

fn signed<T: TryFrom<i64>>(v: u64, what: &str) -> Result<T, ProtoError> {
    T::try_from(v as i64).map_err(|_| ProtoError::Shape(format!("{} does not fit {what}", v as i64)))
}

/// Deserializer methods for the scalars, given a way to get the next varint or double.
macro_rules! scalars {
    ($varint:ident, $double:ident) => {
        fn deserialize_bool<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
            v.visit_bool(self.$varint()? != 0)
        }
        fn deserialize_u8<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
            v.visit_u8(int(self.$varint()?, "u8")?)
        }
        fn deserialize_u16<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
            v.visit_u16(int(self.$varint()?, "u16")?)
        }
        fn deserialize_u32<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
            v.visit_u32(int(self.$varint()?, "u32")?)
        }
        fn deserialize_u64<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
            v.visit_u64(self.$varint()?)
        }
        fn deserialize_i8<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
            v.visit_i8(signed(self.$varint()?, "i8")?)
        }
        fn deserialize_i16<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
            v.visit_i16(signed(self.$varint()?, "i16")?)
        }
        fn deserialize_i32<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
            v.visit_i32(signed(self.$varint()?, "i32")?)
        }
        fn deserialize_i64<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
            v.visit_i64(self.$varint()? as i64)
        }
        fn deserialize_f32<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
            v.visit_f32(self.$double()? as f32)
        }
        fn deserialize_f64<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
            v.visit_f64(self.$double()?)
        }
        fn deserialize_enum<V: Visitor<'de>>(
            self,
            _: &'static str,
            variants: &'static [&'static str],
            v: V,
        ) -> Result<V::Value, ProtoError> {
            let index = self.$varint()?;
            if index >= variants.len() as u64 {
                return Err(ProtoError::Shape(format!("enum value {index} (there are {})", variants.len())));
            }
            v.visit_enum((index as u32).into_deserializer())
        }
    };
}

impl<'de> FieldDe<'de> {
    fn varint(&self) -> Result<u64, ProtoError> {
        varint_of(self.value)
    }
    fn double(&self) -> Result<f64, ProtoError> {
        double_of(self.value)
    }
    fn bytes(&self) -> Result<&'de [u8], ProtoError> {
        match self.value {
            None => Ok(&[]),
            Some(Value::Len(b)) => Ok(b),
            Some(other) => Err(wrong("a length-delimited value", &other)),
        }
    }
}

fn utf8(b: &[u8]) -> Result<&str, ProtoError> {
    std::str::from_utf8(b).map_err(|e| ProtoError::Shape(format!("a string that is not UTF-8: {e}")))
}

impl<'de> de::Deserializer<'de> for FieldDe<'de> {
    type Error = ProtoError;
    scalars!(varint, double);
    fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, ProtoError> {
        Err(ProtoError::Shape("a field of a type the protobuf mapping does not describe".into()))
    }
    fn deserialize_str<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        v.visit_borrowed_str(utf8(self.bytes()?)?)
    }
    fn deserialize_string<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        self.deserialize_str(v)
    }
    fn deserialize_bytes<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        v.visit_borrowed_bytes(self.bytes()?)
    }
    fn deserialize_byte_buf<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        self.deserialize_bytes(v)
    }
    fn deserialize_option<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        if self.value.is_none() {
            v.visit_none()
        } else {
            v.visit_some(FieldDe { wrapped: true, ..self })
        }
    }
    fn deserialize_unit<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        v.visit_unit()
    }
    fn deserialize_unit_struct<V: Visitor<'de>>(self, _: &'static str, v: V) -> Result<V::Value, ProtoError> {
        v.visit_unit()
    }
    fn deserialize_newtype_struct<V: Visitor<'de>>(self, name: &'static str, v: V) -> Result<V::Value, ProtoError> {
        if name == JSON_TEXT {
            let text = self.bytes()?;
            let mut json = serde_json::Deserializer::from_slice(if text.is_empty() { b"null" } else { text });
            let value = v.visit_newtype_struct(&mut json).map_err(|e| ProtoError::Shape(format!("JSON text: {e}")))?;
            json.end().map_err(|e| ProtoError::Shape(format!("JSON text: {e}")))?;
            return Ok(value);
        }
        v.visit_newtype_struct(self)
    }
    fn deserialize_seq<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        if self.wrapped {
            v.visit_seq(SeqDe::new(self.bytes()?, 1))
        } else {
            v.visit_seq(SeqDe::new(self.msg, self.number))
        }
    }
    fn deserialize_tuple<V: Visitor<'de>>(self, _: usize, v: V) -> Result<V::Value, ProtoError> {
        self.deserialize_seq(v)
    }
    fn deserialize_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        fields: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, ProtoError> {
        de::Deserializer::deserialize_struct(MessageDe { buf: self.bytes()? }, name, fields, v)
    }
    fn deserialize_ignored_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        v.visit_unit()
    }
    forward_to_deserialize_any! { i128 u128 char tuple_struct map identifier }
}

/// Every occurrence of a repeated field, in order; packed scalars are read one at a time.
struct SeqDe<'de> {
    reader: Reader<'de>,
    number: u32,
    /// Packed scalars not read yet.
    packed: &'de [u8],
}

impl<'de> SeqDe<'de> {
    fn new(msg: &'de [u8], number: u32) -> Self {
        SeqDe { reader: Reader::new(msg), number, packed: &[] }
    }
}

impl<'de> de::SeqAccess<'de> for SeqDe<'de> {
    type Error = ProtoError;
    fn next_element_seed<T: DeserializeSeed<'de>>(&mut self, seed: T) -> Result<Option<T::Value>, ProtoError> {
        if !self.packed.is_empty() {
            return seed.deserialize(ElemDe { seq: self, value: None }).map(Some);
        }
        loop {
            match self.reader.field()? {
                None => return Ok(None),
                // An empty packed run holds no element (rrtrace never writes empty elements).
                Some((n, Value::Len(b))) if n == self.number && b.is_empty() => continue,
                Some((n, v)) if n == self.number => {
                    return seed.deserialize(ElemDe { seq: self, value: Some(v) }).map(Some)
                }
                Some(_) => continue,
            }
        }
    }
}

/// One element: from a new occurrence (`value`) or, when `None`, the packed run in progress.
struct ElemDe<'a, 'de> {
    seq: &'a mut SeqDe<'de>,
    value: Option<Value<'de>>,
}

impl<'de> ElemDe<'_, 'de> {
    /// Scalars: an occurrence that is length-delimited starts a packed run.
    fn start_packed(&mut self) -> Option<Value<'de>> {
        match self.value.take() {
            Some(Value::Len(b)) => {
                self.seq.packed = b;
                None
            }
            other => other,
        }
    }
    fn varint(mut self) -> Result<u64, ProtoError> {
        match self.start_packed() {
            Some(v) => varint_of(Some(v)),
            None => {
                let mut r = Reader::new(self.seq.packed);
                let x = r.varint()?;
                self.seq.packed = r.rest();
                Ok(x)
            }
        }
    }
    fn double(mut self) -> Result<f64, ProtoError> {
        match self.start_packed() {
            Some(v) => double_of(Some(v)),
            None => {
                let mut r = Reader::new(self.seq.packed);
                let x = r.fixed64()?;
                self.seq.packed = r.rest();
                Ok(f64::from_bits(x))
            }
        }
    }
    fn bytes(&self) -> Result<&'de [u8], ProtoError> {
        match self.value {
            Some(Value::Len(b)) => Ok(b),
            Some(other) => Err(wrong("a length-delimited value", &other)),
            None => Err(ProtoError::Shape("a message inside packed scalars".into())),
        }
    }
}

impl<'de> de::Deserializer<'de> for ElemDe<'_, 'de> {
    type Error = ProtoError;
    scalars!(varint, double);
    fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, ProtoError> {
        Err(ProtoError::Shape("an element of a type the protobuf mapping does not describe".into()))
    }
    fn deserialize_str<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        v.visit_borrowed_str(utf8(self.bytes()?)?)
    }
    fn deserialize_string<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        self.deserialize_str(v)
    }
    fn deserialize_newtype_struct<V: Visitor<'de>>(self, _: &'static str, v: V) -> Result<V::Value, ProtoError> {
        v.visit_newtype_struct(self)
    }
    fn deserialize_seq<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        // A sequence element is an `rrtrace.Values` message.
        v.visit_seq(SeqDe::new(self.bytes()?, 1))
    }
    fn deserialize_tuple<V: Visitor<'de>>(self, _: usize, v: V) -> Result<V::Value, ProtoError> {
        self.deserialize_seq(v)
    }
    fn deserialize_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        fields: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, ProtoError> {
        de::Deserializer::deserialize_struct(MessageDe { buf: self.bytes()? }, name, fields, v)
    }
    forward_to_deserialize_any! {
        i128 u128 char bytes byte_buf option unit unit_struct tuple_struct map identifier ignored_any
    }
}
