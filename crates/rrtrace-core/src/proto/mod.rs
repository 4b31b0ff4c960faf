//! Protocol Buffers encoding of rrtrace's messages, derived from the Rust types themselves.
//!
//! Every MCAP message rrtrace writes (event payloads, stats, Foxglove scene updates) is a
//! struct with `serde` derives. This module maps those structs to protobuf messages by one
//! rule, so that no `.proto` file has to be kept in step with the code:
//!
//! - a struct is a message whose fields are numbered 1, 2, 3, ... in declaration order
//!   (a field skipped when serialising still takes its number);
//! - `bool`, unsigned integers, `f64` and strings are `bool`, `uint32`/`uint64`, `double`
//!   and `string`, omitted when zero (proto3's implicit presence);
//! - `Option<scalar>` is a proto3 `optional` field (present when `Some`, even if zero);
//! - sequences of scalars are packed `repeated` fields; sequences of structs are repeated
//!   message fields; a sequence of states (`Vec<Vec<f64>>`) and an optional state are
//!   `rrtrace.Values` messages (`repeated double values = 1`);
//! - unit-variant enums are protobuf enums whose values are the serde names, in order;
//! - a field marked with [`json_text`] (the planner's free-form parameters) is a `string`
//!   holding its JSON.
//!
//! [`encode`] writes a value by that rule, [`decode`] reads one back (unknown fields are
//! ignored, missing fields take their defaults), and [`schema::file_descriptor_set`] traces
//! a type into the self-describing schema MCAP's `protobuf` encoding asks for (a serialized
//! `google.protobuf.FileDescriptorSet`), which Foxglove and the `mcap` tools decode with. The
//! Foxglove scene structs follow Foxglove's own numbering by the same rule (their fields are
//! declared in the schema's order), and the scene's descriptor set is Foxglove's, vendored.

mod de;
pub mod schema;
mod ser;
pub mod wire;

pub use de::decode;
pub use ser::encode;

/// An encoding or decoding failure.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProtoError {
    /// The bytes are not a well-formed protobuf message.
    #[error("malformed protobuf at byte {offset}: {message}")]
    Wire {
        /// Byte offset in the (innermost) message.
        offset: usize,
        /// What is wrong.
        message: String,
    },
    /// The bytes are well-formed but do not fit the expected message.
    #[error("{0}")]
    Shape(String),
}

impl ProtoError {
    fn wire(offset: usize, message: &str) -> Self {
        ProtoError::Wire { offset, message: message.to_string() }
    }
}

impl serde::ser::Error for ProtoError {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        ProtoError::Shape(msg.to_string())
    }
}

impl serde::de::Error for ProtoError {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        ProtoError::Shape(msg.to_string())
    }
}

/// Serde name of the newtype that marks a field as JSON text (see [`json_text`]).
pub const JSON_TEXT: &str = "rrtrace.JsonText";

/// `#[serde(with = "crate::proto::json_text")]` for a `serde_json::Value` field: JSON
/// encoders see the value itself; the protobuf encoding carries it as a string of JSON.
pub mod json_text {
    use serde::{Deserialize, Deserializer, Serializer};

    /// Serialises `value` wrapped in the [`JSON_TEXT`](super::JSON_TEXT) newtype.
    pub fn serialize<S: Serializer>(value: &serde_json::Value, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_newtype_struct(super::JSON_TEXT, value)
    }

    /// Deserialises what [`serialize`] wrote.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<serde_json::Value, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = serde_json::Value;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a JSON value")
            }
            fn visit_newtype_struct<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
                serde_json::Value::deserialize(d)
            }
        }
        d.deserialize_newtype_struct(super::JSON_TEXT, V)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::event::*;

    fn round_trip(e: &Event<Vec<f64>>) -> Event<Vec<f64>> {
        let mut buf = Vec::new();
        e.write_payload_proto(&mut buf).expect("encodes");
        Event::from_payload_proto(e.kind(), &buf).expect("decodes")
    }

    #[test]
    fn events_round_trip_with_presence_signs_and_paths() {
        let events = vec![
            Event::RunStarted(Box::new(RunStarted {
                iteration: 0,
                planner: "rrt".into(),
                space: "point2".into(),
                rng: "chacha".into(),
                seed: u64::MAX,
                params: serde_json::json!({"step": 0.5, "nested": {"k": [1, 2]}}),
                start: vec![0.0, -0.0],
                goal: vec![9.5, 1e-300],
            })),
            Event::EdgeRejected(EdgeRejected {
                iteration: 7,
                from: 0,
                to: vec![1.0, 2.0],
                obstacle: Some(0),
                contact: Some([0.0, 0.0]),
                tree: 1,
            }),
            Event::EdgeRejected(EdgeRejected {
                iteration: 7,
                from: 3,
                to: vec![],
                obstacle: None,
                contact: None,
                tree: 0,
            }),
            Event::NodeAdded(NodeAdded {
                iteration: 0,
                node: 0,
                parent: None,
                state: vec![1.0, 1.0],
                cost: 0.0,
                tree: 0,
            }),
            Event::NodeAdded(NodeAdded {
                iteration: 1,
                node: 1,
                parent: Some(0),
                state: vec![f64::MIN_POSITIVE],
                cost: -0.0,
                tree: 0,
            }),
            Event::Finished(Finished {
                iteration: 9,
                outcome: OutcomeKind::Interrupted,
                nodes: 3,
                path: vec![vec![0.0, 0.0], vec![1.5, -2.5], vec![0.0, 0.0, 0.0]],
                path_length: Some(0.0),
            }),
            Event::Finished(Finished {
                iteration: 9,
                outcome: OutcomeKind::Solved,
                nodes: 3,
                path: vec![],
                path_length: None,
            }),
            Event::CostsPropagated(CostsPropagated {
                iteration: 4,
                root: 2,
                nodes: vec![0, 300, 70_000],
                costs: vec![0.0, 1.5, -3.0],
            }),
            Event::GridBuilt(GridBuilt {
                iteration: 0,
                resolution: 0.1,
                cols: 100,
                rows: 0,
                blocked: 1 << 40,
                start_cell: [0, 5],
                goal_cell: [99, 0],
            }),
        ];
        for e in &events {
            let back = round_trip(e);
            assert_eq!(&back, e);
            // Bit for bit, signs of zero included.
            assert_eq!(back.payload_json().ok(), e.payload_json().ok());
            if let (Event::NodeAdded(a), Event::NodeAdded(b)) = (&back, e) {
                assert_eq!(a.cost.to_bits(), b.cost.to_bits());
            }
        }
    }

    #[test]
    fn every_kind_has_a_descriptor() {
        for &kind in EventKind::ALL {
            let fds = payload_descriptor(kind).unwrap_or_else(|e| panic!("{kind:?}: {e}"));
            assert!(!fds.is_empty());
        }
    }

    #[test]
    fn unknown_fields_are_skipped_and_missing_ones_default() {
        let e = Event::<Vec<f64>>::GoalReached(GoalReached { iteration: 5, node: 2, cost: 1.25 });
        let mut buf = Vec::new();
        e.write_payload_proto(&mut buf).expect("encodes");
        // A newer writer's field 9 (a string) and field 10 (a double).
        wire::put_tag(&mut buf, 9, wire::LEN);
        wire::put_varint(&mut buf, 3);
        buf.extend_from_slice(b"new");
        wire::put_tag(&mut buf, 10, wire::FIXED64);
        buf.extend_from_slice(&2.0f64.to_le_bytes());
        assert_eq!(Event::from_payload_proto(EventKind::GoalReached, &buf).ok(), Some(e));
        let empty = Event::from_payload_proto(EventKind::GoalReached, &[]).expect("all defaults");
        assert_eq!(empty, Event::GoalReached(GoalReached { iteration: 0, node: 0, cost: 0.0 }));
    }

    #[test]
    fn bad_messages_name_the_field() {
        // `node` (field 2) as a double instead of a varint.
        let mut buf = Vec::new();
        wire::put_tag(&mut buf, 2, wire::FIXED64);
        buf.extend_from_slice(&1.0f64.to_le_bytes());
        let err = Event::from_payload_proto(EventKind::GoalReached, &buf).expect_err("wrong wire type");
        assert!(err.to_string().contains("field `node`"), "{err}");
        // `outcome` out of the enum's range.
        let mut buf = Vec::new();
        wire::put_tag(&mut buf, 2, wire::VARINT);
        wire::put_varint(&mut buf, 99);
        let err = Event::from_payload_proto(EventKind::Finished, &buf).expect_err("bad enum");
        assert!(err.to_string().contains("outcome"), "{err}");
        // A `u32` field holding more than 32 bits.
        let mut buf = Vec::new();
        wire::put_tag(&mut buf, 2, wire::VARINT);
        wire::put_varint(&mut buf, 1 << 33);
        assert!(Event::from_payload_proto(EventKind::GoalReached, &buf).is_err());
        // A packed state cut mid-double, and every truncation of a real message.
        let e = Event::<Vec<f64>>::NodeAdded(NodeAdded {
            iteration: 3,
            node: 2,
            parent: Some(1),
            state: vec![1.0, 2.0],
            cost: 1.0,
            tree: 0,
        });
        let mut full = Vec::new();
        e.write_payload_proto(&mut full).expect("encodes");
        for cut in 0..full.len() {
            // Either an error or a message of defaults: never a panic.
            let _ = Event::from_payload_proto(EventKind::NodeAdded, &full[..cut]);
        }
        let mut bad_state = Vec::new();
        wire::put_tag(&mut bad_state, 4, wire::LEN);
        wire::put_varint(&mut bad_state, 12);
        bad_state.extend_from_slice(&[0u8; 12]);
        let err = Event::from_payload_proto(EventKind::NodeAdded, &bad_state).expect_err("12 bytes of doubles");
        assert!(err.to_string().contains("state"), "{err}");
    }
}

/// Values for the encoders' tests.
#[cfg(test)]
pub(crate) mod test_values {
    use crate::rng::{ChaChaSource, PlannerRng};

    /// An `f64` from a mix of ordinary values and the encoding's edge cases: zeros of both
    /// signs (only `+0.0` is left off the wire), NaN, both infinities, a subnormal.
    pub fn edge_f64(rng: &mut ChaChaSource) -> f64 {
        match rng.below(9) {
            0 => 0.0,
            1 => -0.0,
            2 => f64::NAN,
            3 => f64::INFINITY,
            4 => f64::NEG_INFINITY,
            5 => f64::MIN_POSITIVE / 4.0,
            _ => rng.uniform(-1e6, 1e6),
        }
    }
}
