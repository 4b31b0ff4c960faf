//! The self-describing schema: traces a `serde::Deserialize` type into its protobuf shape and
//! writes the `google.protobuf.FileDescriptorSet` that MCAP's `protobuf` message encoding
//! stores as a channel's schema (so Foxglove and the `mcap` tools decode without our code).

use super::wire::{close_len, open_len, put_tag, put_varint, LEN, VARINT};
use super::{ProtoError, JSON_TEXT};
use serde::de::{self, DeserializeSeed, IntoDeserializer, Visitor};
use serde::forward_to_deserialize_any;

/// Package of rrtrace's own messages.
pub const PACKAGE: &str = "rrtrace";
/// The message a state (or an optional coordinate list) is wrapped in: `repeated double values = 1`.
pub const VALUES: &str = "Values";

/// A type's protobuf shape, as traced from its `Deserialize` implementation.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// `bool`.
    Bool,
    /// `uint32` (`u8`, `u16`, `u32`).
    Uint32,
    /// `uint64`.
    Uint64,
    /// `int32` (`i8`, `i16`, `i32`).
    Int32,
    /// `int64`.
    Int64,
    /// `double` (`f32`, `f64`).
    Double,
    /// `string`.
    Str,
    /// `bytes`.
    Bytes,
    /// A `string` holding JSON (fields marked with [`json_text`](super::json_text)).
    Json,
    /// An enum of unit variants; values numbered from 0.
    Enum {
        /// Rust name.
        name: &'static str,
        /// Serde names of the variants, in order.
        values: &'static [&'static str],
    },
    /// A struct; fields numbered from 1.
    Message {
        /// Rust name.
        name: &'static str,
        /// Field names and shapes, in declaration order.
        fields: Vec<(&'static str, Shape)>,
    },
    /// `Option<T>`.
    Optional(Box<Shape>),
    /// A sequence or fixed-size array.
    Repeated(Box<Shape>),
}

fn untraceable(what: &str) -> ProtoError {
    ProtoError::Shape(format!("{what} has no protobuf shape in rrtrace's mapping"))
}

/// Traces `T` (a struct) into its shape.
pub fn trace<'de, T: de::Deserialize<'de>>() -> Result<Shape, ProtoError> {
    let mut out = None;
    T::deserialize(Tracer { out: &mut out })?;
    out.ok_or_else(|| untraceable("the type"))
}

/// A deserializer that records what it is asked for and hands back a default value.
struct Tracer<'s> {
    out: &'s mut Option<Shape>,
}

impl<'de> de::Deserializer<'de> for Tracer<'_> {
    type Error = ProtoError;
    fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, ProtoError> {
        Err(untraceable("a self-describing value"))
    }
    fn deserialize_bool<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        *self.out = Some(Shape::Bool);
        v.visit_bool(false)
    }
    fn deserialize_u8<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        *self.out = Some(Shape::Uint32);
        v.visit_u8(0)
    }
    fn deserialize_u16<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        *self.out = Some(Shape::Uint32);
        v.visit_u16(0)
    }
    fn deserialize_u32<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        *self.out = Some(Shape::Uint32);
        v.visit_u32(0)
    }
    fn deserialize_u64<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        *self.out = Some(Shape::Uint64);
        v.visit_u64(0)
    }
    fn deserialize_i8<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        *self.out = Some(Shape::Int32);
        v.visit_i8(0)
    }
    fn deserialize_i16<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        *self.out = Some(Shape::Int32);
        v.visit_i16(0)
    }
    fn deserialize_i32<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        *self.out = Some(Shape::Int32);
        v.visit_i32(0)
    }
    fn deserialize_i64<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        *self.out = Some(Shape::Int64);
        v.visit_i64(0)
    }
    fn deserialize_f32<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        *self.out = Some(Shape::Double);
        v.visit_f32(0.0)
    }
    fn deserialize_f64<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        *self.out = Some(Shape::Double);
        v.visit_f64(0.0)
    }
    fn deserialize_str<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        *self.out = Some(Shape::Str);
        v.visit_borrowed_str("")
    }
    fn deserialize_string<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        self.deserialize_str(v)
    }
    fn deserialize_bytes<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        *self.out = Some(Shape::Bytes);
        v.visit_borrowed_bytes(&[])
    }
    fn deserialize_byte_buf<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        self.deserialize_bytes(v)
    }
    fn deserialize_option<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        let mut inner = None;
        let value = v.visit_some(Tracer { out: &mut inner })?;
        *self.out = Some(Shape::Optional(Box::new(inner.ok_or_else(|| untraceable("an option"))?)));
        Ok(value)
    }
    fn deserialize_newtype_struct<V: Visitor<'de>>(self, name: &'static str, v: V) -> Result<V::Value, ProtoError> {
        if name == JSON_TEXT {
            *self.out = Some(Shape::Json);
            return v.visit_newtype_struct(serde_json::Value::Null).map_err(|e| ProtoError::Shape(e.to_string()));
        }
        v.visit_newtype_struct(self)
    }
    fn deserialize_seq<V: Visitor<'de>>(self, v: V) -> Result<V::Value, ProtoError> {
        self.deserialize_tuple(1, v)
    }
    fn deserialize_tuple<V: Visitor<'de>>(self, len: usize, v: V) -> Result<V::Value, ProtoError> {
        let mut inner = None;
        let value = v.visit_seq(TraceSeq { out: &mut inner, left: len })?;
        *self.out = Some(Shape::Repeated(Box::new(inner.ok_or_else(|| untraceable("an empty sequence"))?)));
        Ok(value)
    }
    fn deserialize_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        fields: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, ProtoError> {
        let mut traced = Vec::new();
        let value = v.visit_map(TraceStruct { fields, traced: &mut traced })?;
        if traced.len() != fields.len() {
            return Err(untraceable(name));
        }
        *self.out = Some(Shape::Message { name, fields: traced });
        Ok(value)
    }
    fn deserialize_enum<V: Visitor<'de>>(
        self,
        name: &'static str,
        variants: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, ProtoError> {
        let first = variants.first().ok_or_else(|| untraceable(name))?;
        *self.out = Some(Shape::Enum { name, values: variants });
        v.visit_enum(TraceEnum(first))
    }
    forward_to_deserialize_any! { i128 u128 char unit unit_struct tuple_struct map identifier ignored_any }
}

struct TraceSeq<'s> {
    out: &'s mut Option<Shape>,
    left: usize,
}

impl<'de> de::SeqAccess<'de> for TraceSeq<'_> {
    type Error = ProtoError;
    fn next_element_seed<T: DeserializeSeed<'de>>(&mut self, seed: T) -> Result<Option<T::Value>, ProtoError> {
        if self.left == 0 {
            return Ok(None);
        }
        self.left -= 1;
        seed.deserialize(Tracer { out: self.out }).map(Some)
    }
}

struct TraceStruct<'s> {
    fields: &'static [&'static str],
    traced: &'s mut Vec<(&'static str, Shape)>,
}

impl<'de> de::MapAccess<'de> for TraceStruct<'_> {
    type Error = ProtoError;
    fn next_key_seed<K: DeserializeSeed<'de>>(&mut self, seed: K) -> Result<Option<K::Value>, ProtoError> {
        match self.fields.get(self.traced.len()) {
            Some(&name) => seed.deserialize(name.into_deserializer()).map(Some),
            None => Ok(None),
        }
    }
    fn next_value_seed<S: DeserializeSeed<'de>>(&mut self, seed: S) -> Result<S::Value, ProtoError> {
        let name = self.fields[self.traced.len()];
        let mut shape = None;
        let value = seed.deserialize(Tracer { out: &mut shape })?;
        self.traced.push((name, shape.ok_or_else(|| untraceable(name))?));
        Ok(value)
    }
}

struct TraceEnum(&'static str);

impl<'de> de::EnumAccess<'de> for TraceEnum {
    type Error = ProtoError;
    type Variant = Self;
    fn variant_seed<S: DeserializeSeed<'de>>(self, seed: S) -> Result<(S::Value, Self), ProtoError> {
        let value = seed.deserialize(self.0.into_deserializer())?;
        Ok((value, self))
    }
}

impl<'de> de::VariantAccess<'de> for TraceEnum {
    type Error = ProtoError;
    fn unit_variant(self) -> Result<(), ProtoError> {
        Ok(())
    }
    fn newtype_variant_seed<S: DeserializeSeed<'de>>(self, _: S) -> Result<S::Value, ProtoError> {
        Err(untraceable("an enum with data"))
    }
    fn tuple_variant<V: Visitor<'de>>(self, _: usize, _: V) -> Result<V::Value, ProtoError> {
        Err(untraceable("an enum with data"))
    }
    fn struct_variant<V: Visitor<'de>>(self, _: &'static [&'static str], _: V) -> Result<V::Value, ProtoError> {
        Err(untraceable("an enum with data"))
    }
}

// --- google.protobuf descriptor messages (descriptor.proto field numbers) ---

const LABEL_OPTIONAL: u64 = 1;
const LABEL_REPEATED: u64 = 3;
const TYPE_DOUBLE: u64 = 1;
const TYPE_INT64: u64 = 3;
const TYPE_UINT64: u64 = 4;
const TYPE_INT32: u64 = 5;
const TYPE_BOOL: u64 = 8;
const TYPE_STRING: u64 = 9;
const TYPE_MESSAGE: u64 = 11;
const TYPE_BYTES: u64 = 12;
const TYPE_UINT32: u64 = 13;
const TYPE_ENUM: u64 = 14;

fn put_str(out: &mut Vec<u8>, field: u32, s: &str) {
    put_tag(out, field, LEN);
    put_varint(out, s.len() as u64);
    out.extend_from_slice(s.as_bytes());
}

fn put_uint(out: &mut Vec<u8>, field: u32, v: u64) {
    put_tag(out, field, VARINT);
    put_varint(out, v);
}

/// Writes a length-delimited sub-message with `body`.
fn put_message(
    out: &mut Vec<u8>,
    field: u32,
    body: impl FnOnce(&mut Vec<u8>) -> Result<(), ProtoError>,
) -> Result<(), ProtoError> {
    put_tag(out, field, LEN);
    let start = open_len(out);
    body(out)?;
    close_len(out, start);
    Ok(())
}

/// Scalar (and enum) field types; `None` for shapes that are not scalars.
fn scalar_type(shape: &Shape) -> Option<u64> {
    Some(match shape {
        Shape::Bool => TYPE_BOOL,
        Shape::Uint32 => TYPE_UINT32,
        Shape::Uint64 => TYPE_UINT64,
        Shape::Int32 => TYPE_INT32,
        Shape::Int64 => TYPE_INT64,
        Shape::Double => TYPE_DOUBLE,
        Shape::Str | Shape::Json => TYPE_STRING,
        Shape::Bytes => TYPE_BYTES,
        Shape::Enum { .. } => TYPE_ENUM,
        _ => return None,
    })
}

/// What one field becomes: label, type, type name (messages and enums), proto3 `optional`.
struct FieldType {
    label: u64,
    kind: u64,
    type_name: Option<String>,
    optional: bool,
}

/// Whether a shape uses the `Values` message anywhere.
fn uses_values(shape: &Shape) -> bool {
    match shape {
        Shape::Optional(inner) | Shape::Repeated(inner) => matches!(**inner, Shape::Repeated(_)) || uses_values(inner),
        Shape::Message { fields, .. } => fields.iter().any(|(_, s)| uses_values(s)),
        _ => false,
    }
}

fn field_type(scope: &str, shape: &Shape) -> Result<FieldType, ProtoError> {
    let named = |s: &Shape| match s {
        Shape::Enum { name, .. } | Shape::Message { name, .. } => Some(format!("{scope}.{name}")),
        _ => None,
    };
    let values = || Some(format!(".{PACKAGE}.{VALUES}"));
    Ok(match shape {
        Shape::Message { .. } => {
            FieldType { label: LABEL_OPTIONAL, kind: TYPE_MESSAGE, type_name: named(shape), optional: false }
        }
        Shape::Optional(inner) => match &**inner {
            Shape::Repeated(e) if **e == Shape::Double => {
                FieldType { label: LABEL_OPTIONAL, kind: TYPE_MESSAGE, type_name: values(), optional: false }
            }
            Shape::Message { .. } => {
                FieldType { label: LABEL_OPTIONAL, kind: TYPE_MESSAGE, type_name: named(inner), optional: false }
            }
            s => match scalar_type(s) {
                Some(kind) => FieldType { label: LABEL_OPTIONAL, kind, type_name: named(s), optional: true },
                None => return Err(untraceable("an option of this type")),
            },
        },
        Shape::Repeated(inner) => match &**inner {
            Shape::Repeated(e) if **e == Shape::Double => {
                FieldType { label: LABEL_REPEATED, kind: TYPE_MESSAGE, type_name: values(), optional: false }
            }
            Shape::Message { .. } => {
                FieldType { label: LABEL_REPEATED, kind: TYPE_MESSAGE, type_name: named(inner), optional: false }
            }
            s => match scalar_type(s) {
                Some(kind) => FieldType { label: LABEL_REPEATED, kind, type_name: named(s), optional: false },
                None => return Err(untraceable("a sequence of this type")),
            },
        },
        s => match scalar_type(s) {
            Some(kind) => FieldType { label: LABEL_OPTIONAL, kind, type_name: named(s), optional: false },
            None => return Err(untraceable("this type")),
        },
    })
}

/// Enums and structs a message's fields name, to declare nested in it.
fn nested_types<'a>(shape: &'a Shape, out: &mut Vec<&'a Shape>) {
    match shape {
        Shape::Enum { .. } | Shape::Message { .. } if !out.contains(&shape) => out.push(shape),
        Shape::Optional(inner) | Shape::Repeated(inner) => nested_types(inner, out),
        _ => {}
    }
}

/// A `DescriptorProto` for `shape` (a message) named `name`, in scope `scope` (e.g. `.rrtrace`).
fn write_message(out: &mut Vec<u8>, scope: &str, name: &str, shape: &Shape) -> Result<(), ProtoError> {
    let Shape::Message { fields, .. } = shape else {
        return Err(untraceable("a top-level non-struct"));
    };
    let full = format!("{scope}.{name}");
    put_str(out, 1, name);
    let mut oneofs = Vec::new();
    for (k, (field, s)) in fields.iter().enumerate() {
        let t = field_type(&full, s)?;
        put_message(out, 2, |o| {
            put_str(o, 1, field);
            put_uint(o, 3, k as u64 + 1);
            put_uint(o, 4, t.label);
            put_uint(o, 5, t.kind);
            if let Some(n) = &t.type_name {
                put_str(o, 6, n);
            }
            if t.optional {
                put_uint(o, 9, oneofs.len() as u64);
                put_uint(o, 17, 1);
            }
            Ok(())
        })?;
        if t.optional {
            oneofs.push(format!("_{field}"));
        }
    }
    let mut nested = Vec::new();
    for (_, s) in fields {
        nested_types(s, &mut nested);
    }
    for n in &nested {
        match n {
            Shape::Message { name: inner, .. } => put_message(out, 3, |o| write_message(o, &full, inner, n))?,
            Shape::Enum { name: inner, values } => put_message(out, 4, |o| {
                put_str(o, 1, inner);
                for (k, v) in values.iter().enumerate() {
                    put_message(o, 2, |e| {
                        put_str(e, 1, v);
                        put_uint(e, 2, k as u64);
                        Ok(())
                    })?;
                }
                Ok(())
            })?,
            _ => {}
        }
    }
    for o in &oneofs {
        put_message(out, 8, |d| {
            put_str(d, 1, o);
            Ok(())
        })?;
    }
    Ok(())
}

/// A `FileDescriptorProto` of one message in package `rrtrace`.
fn write_file(out: &mut Vec<u8>, name: &str, shape: &Shape) -> Result<(), ProtoError> {
    put_message(out, 1, |f| {
        put_str(f, 1, &format!("{PACKAGE}/{name}.proto"));
        put_str(f, 2, PACKAGE);
        if uses_values(shape) {
            put_str(f, 3, &format!("{PACKAGE}/{VALUES}.proto"));
        }
        put_message(f, 4, |m| write_message(m, &format!(".{PACKAGE}"), name, shape))?;
        put_str(f, 12, "proto3");
        Ok(())
    })
}

/// The serialized `FileDescriptorSet` describing message `rrtrace.<name>` of shape `shape`:
/// its file, preceded by `rrtrace/Values.proto` when it uses states.
pub fn file_descriptor_set(name: &str, shape: &Shape) -> Result<Vec<u8>, ProtoError> {
    let mut out = Vec::new();
    if uses_values(shape) {
        let values =
            Shape::Message { name: VALUES, fields: vec![("values", Shape::Repeated(Box::new(Shape::Double)))] };
        write_file(&mut out, VALUES, &values)?;
    }
    write_file(&mut out, name, shape)?;
    Ok(out)
}

/// The serialized `FileDescriptorSet` of a batch message `rrtrace.<batch>`:
/// `repeated <batch>.<element> <list> = 1`, where the nested `<element>` is a `oneof` of
/// `members` (field name, message name, shape), numbered from 1 in order, named `event`. Each member's
/// message is declared at the package's top level, named as in its own descriptor set.
pub fn batch_descriptor_set(
    batch: &str,
    element: &str,
    list: &str,
    members: &[(&str, String, Shape)],
) -> Result<Vec<u8>, ProtoError> {
    let mut out = Vec::new();
    let values = members.iter().any(|(_, _, s)| uses_values(s));
    if values {
        let shape = Shape::Message { name: VALUES, fields: vec![("values", Shape::Repeated(Box::new(Shape::Double)))] };
        write_file(&mut out, VALUES, &shape)?;
    }
    let scope = format!(".{PACKAGE}");
    put_message(&mut out, 1, |f| {
        put_str(f, 1, &format!("{PACKAGE}/{batch}.proto"));
        put_str(f, 2, PACKAGE);
        if values {
            put_str(f, 3, &format!("{PACKAGE}/{VALUES}.proto"));
        }
        for (_, name, shape) in members {
            put_message(f, 4, |m| write_message(m, &scope, name, shape))?;
        }
        put_message(f, 4, |m| {
            put_str(m, 1, batch);
            put_message(m, 2, |o| {
                put_str(o, 1, list);
                put_uint(o, 3, 1);
                put_uint(o, 4, LABEL_REPEATED);
                put_uint(o, 5, TYPE_MESSAGE);
                put_str(o, 6, &format!("{scope}.{batch}.{element}"));
                Ok(())
            })?;
            put_message(m, 3, |e| {
                put_str(e, 1, element);
                for (k, (field, name, _)) in members.iter().enumerate() {
                    put_message(e, 2, |o| {
                        put_str(o, 1, field);
                        put_uint(o, 3, k as u64 + 1);
                        put_uint(o, 4, LABEL_OPTIONAL);
                        put_uint(o, 5, TYPE_MESSAGE);
                        put_str(o, 6, &format!("{scope}.{name}"));
                        put_uint(o, 9, 0);
                        Ok(())
                    })?;
                }
                put_message(e, 8, |d| {
                    put_str(d, 1, "event");
                    Ok(())
                })
            })
        })?;
        put_str(f, 12, "proto3");
        Ok(())
    })?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Deserialize)]
    #[allow(dead_code)]
    struct Probe {
        a: u64,
        b: Option<[f64; 2]>,
        c: Vec<Vec<f64>>,
        d: Option<u32>,
        e: crate::event::OutcomeKind,
    }

    #[test]
    fn shapes_follow_the_rule() {
        let shape = trace::<Probe>().expect("traceable");
        let Shape::Message { name, fields } = &shape else { panic!("{shape:?}") };
        assert_eq!(*name, "Probe");
        let names: Vec<_> = fields.iter().map(|f| f.0).collect();
        assert_eq!(names, ["a", "b", "c", "d", "e"]);
        assert_eq!(fields[0].1, Shape::Uint64);
        assert_eq!(fields[1].1, Shape::Optional(Box::new(Shape::Repeated(Box::new(Shape::Double)))));
        assert_eq!(fields[2].1, Shape::Repeated(Box::new(Shape::Repeated(Box::new(Shape::Double)))));
        assert!(matches!(&fields[4].1, Shape::Enum { values, .. } if values[0] == "solved"));
        let fds = file_descriptor_set("Probe", &shape).expect("describable");
        // Two files: Values first, then the message's own.
        let mut r = super::super::wire::Reader::new(&fds);
        let mut files = 0;
        while let Some((n, _)) = r.field().expect("well-formed") {
            assert_eq!(n, 1);
            files += 1;
        }
        assert_eq!(files, 2);
    }
}
