//! Hand-written protobuf payloads for the kinds a run emits most (sample, nearest, steer,
//! node added, rejected edge): byte for byte what the derived encoder ([`crate::proto::encode`])
//! writes, without serde's dispatch, which was the largest part of the planner thread's
//! recording cost. Only for states whose serde form is their coordinates
//! ([`State::SERIALIZES_AS_COORDS`]); the tests compare both encoders.
//!
//! Reading back, [`read_payload`] decodes the same kinds when their bytes are in the form the
//! encoders write (fields in order, each once, values in range), and leaves anything else to
//! the derived decoder ([`crate::proto::decode`]), so the two always agree: a reader of a
//! million-node recording spends most of its time here.

use crate::event::{EdgeRejected, Event, EventKind, Nearest, NodeAdded, Sample, Steer, TreeId};
use crate::proto::wire::{
    put_double_field as double, put_int_field as int, put_message_field, put_tag, put_varint, Reader, Value, LEN,
};
use crate::space::State;

/// Packed `double`s: nothing for none.
#[inline]
fn doubles(out: &mut Vec<u8>, field: u32, v: &[f64]) {
    if v.is_empty() {
        return;
    }
    put_tag(out, field, LEN);
    put_varint(out, 8 * v.len() as u64);
    for x in v {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

/// The `tree` field: skipped for the start tree (`skip_serializing_if`).
#[inline]
fn tree(out: &mut Vec<u8>, field: u32, t: TreeId) {
    int(out, field, u64::from(t), false);
}

/// Appends `event`'s payload message to `out` if its kind is one of the hot ones and its
/// states serialize as their coordinates; whether it did.
pub(crate) fn write_payload<Q: State>(event: &Event<Q>, out: &mut Vec<u8>) -> bool {
    if !Q::SERIALIZES_AS_COORDS {
        return false;
    }
    match event {
        Event::Sample(Sample { iteration, state, goal_biased, tree: t }) => {
            int(out, 1, *iteration, false);
            doubles(out, 2, state.coords());
            int(out, 3, u64::from(*goal_biased), false);
            tree(out, 4, *t);
        }
        Event::Nearest(Nearest { iteration, node, distance, tree: t }) => {
            int(out, 1, *iteration, false);
            int(out, 2, u64::from(*node), false);
            double(out, 3, *distance);
            tree(out, 4, *t);
        }
        Event::Steer(Steer { iteration, from, state, truncated, tree: t }) => {
            int(out, 1, *iteration, false);
            int(out, 2, u64::from(*from), false);
            doubles(out, 3, state.coords());
            int(out, 4, u64::from(*truncated), false);
            tree(out, 5, *t);
        }
        Event::NodeAdded(NodeAdded { iteration, node, parent, state, cost, tree: t }) => {
            int(out, 1, *iteration, false);
            int(out, 2, u64::from(*node), false);
            if let Some(p) = parent {
                int(out, 3, u64::from(*p), true);
            }
            doubles(out, 4, state.coords());
            double(out, 5, *cost);
            tree(out, 6, *t);
        }
        Event::EdgeRejected(EdgeRejected { iteration, from, to, obstacle, contact, tree: t }) => {
            int(out, 1, *iteration, false);
            int(out, 2, u64::from(*from), false);
            doubles(out, 3, to.coords());
            if let Some(o) = obstacle {
                int(out, 4, u64::from(*o), true);
            }
            if let Some(c) = contact {
                // An optional sequence is wrapped in an `rrtrace.Values` message.
                put_message_field(out, 5, |out| doubles(out, 1, c));
            }
            tree(out, 6, *t);
        }
        _ => return false,
    }
    true
}

/// The fields of a hot payload as the encoders write them: each field number at most once,
/// in increasing order; `None` on anything else (the derived decoder then decides).
struct Fields<'a> {
    reader: Reader<'a>,
    last: u32,
}

impl<'a> Fields<'a> {
    fn new(data: &'a [u8]) -> Self {
        Fields { reader: Reader::new(data), last: 0 }
    }

    /// The next field, `Some(None)` at the end, `None` if not in the encoders' form.
    #[inline]
    fn next(&mut self) -> Option<Option<(u32, Value<'a>)>> {
        match self.reader.field() {
            Ok(None) => Some(None),
            Ok(Some((n, v))) if n > self.last => {
                self.last = n;
                Some(Some((n, v)))
            }
            _ => None,
        }
    }
}

#[inline]
fn as_u32(v: Value<'_>) -> Option<u32> {
    match v {
        Value::Varint(x) => u32::try_from(x).ok(),
        _ => None,
    }
}

#[inline]
fn as_u64(v: Value<'_>) -> Option<u64> {
    match v {
        Value::Varint(x) => Some(x),
        _ => None,
    }
}

#[inline]
fn as_bool(v: Value<'_>) -> Option<bool> {
    match v {
        Value::Varint(0) => Some(false),
        Value::Varint(1) => Some(true),
        _ => None,
    }
}

#[inline]
fn as_tree(v: Value<'_>) -> Option<TreeId> {
    match v {
        Value::Varint(x) => TreeId::try_from(x).ok(),
        _ => None,
    }
}

#[inline]
fn as_f64(v: Value<'_>) -> Option<f64> {
    match v {
        Value::Fixed64(x) => Some(f64::from_bits(x)),
        _ => None,
    }
}

/// Packed doubles.
#[inline]
fn as_doubles(v: Value<'_>) -> Option<Vec<f64>> {
    let Value::Len(bytes) = v else { return None };
    if bytes.len() % 8 != 0 {
        return None;
    }
    Some(bytes.chunks_exact(8).map(|b| f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]])).collect())
}

/// A point wrapped in an `rrtrace.Values` message (field 1, two packed doubles).
fn as_point(v: Value<'_>) -> Option<[f64; 2]> {
    let Value::Len(inner) = v else { return None };
    let mut f = Fields::new(inner);
    let Some((1, value)) = f.next()? else { return None };
    let point = as_doubles(value)?;
    let (None, [x, y]) = (f.next()?, point.as_slice()) else { return None };
    Some([*x, *y])
}

/// Decodes a payload of a hot kind written in the encoders' form; `None` for other kinds and
/// other forms (left to the derived decoder, which gives the same event or the error).
pub(crate) fn read_payload(kind: EventKind, data: &[u8]) -> Option<Event<Vec<f64>>> {
    let mut f = Fields::new(data);
    Some(match kind {
        EventKind::Sample => {
            let mut e = Sample { iteration: 0, state: Vec::new(), goal_biased: false, tree: 0 };
            while let Some((n, v)) = f.next()? {
                match n {
                    1 => e.iteration = as_u64(v)?,
                    2 => e.state = as_doubles(v)?,
                    3 => e.goal_biased = as_bool(v)?,
                    4 => e.tree = as_tree(v)?,
                    _ => return None,
                }
            }
            Event::Sample(e)
        }
        EventKind::Nearest => {
            let mut e = Nearest { iteration: 0, node: 0, distance: 0.0, tree: 0 };
            while let Some((n, v)) = f.next()? {
                match n {
                    1 => e.iteration = as_u64(v)?,
                    2 => e.node = as_u32(v)?,
                    3 => e.distance = as_f64(v)?,
                    4 => e.tree = as_tree(v)?,
                    _ => return None,
                }
            }
            Event::Nearest(e)
        }
        EventKind::Steer => {
            let mut e = Steer { iteration: 0, from: 0, state: Vec::new(), truncated: false, tree: 0 };
            while let Some((n, v)) = f.next()? {
                match n {
                    1 => e.iteration = as_u64(v)?,
                    2 => e.from = as_u32(v)?,
                    3 => e.state = as_doubles(v)?,
                    4 => e.truncated = as_bool(v)?,
                    5 => e.tree = as_tree(v)?,
                    _ => return None,
                }
            }
            Event::Steer(e)
        }
        EventKind::NodeAdded => {
            let mut e = NodeAdded { iteration: 0, node: 0, parent: None, state: Vec::new(), cost: 0.0, tree: 0 };
            while let Some((n, v)) = f.next()? {
                match n {
                    1 => e.iteration = as_u64(v)?,
                    2 => e.node = as_u32(v)?,
                    3 => e.parent = Some(as_u32(v)?),
                    4 => e.state = as_doubles(v)?,
                    5 => e.cost = as_f64(v)?,
                    6 => e.tree = as_tree(v)?,
                    _ => return None,
                }
            }
            Event::NodeAdded(e)
        }
        EventKind::EdgeRejected => {
            let mut e = EdgeRejected { iteration: 0, from: 0, to: Vec::new(), obstacle: None, contact: None, tree: 0 };
            while let Some((n, v)) = f.next()? {
                match n {
                    1 => e.iteration = as_u64(v)?,
                    2 => e.from = as_u32(v)?,
                    3 => e.to = as_doubles(v)?,
                    4 => e.obstacle = Some(as_u32(v)?),
                    5 => e.contact = Some(as_point(v)?),
                    6 => e.tree = as_tree(v)?,
                    _ => return None,
                }
            }
            Event::EdgeRejected(e)
        }
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{ChaChaSource, PlannerRng};

    use crate::proto::test_values::edge_f64 as value;

    /// An integer from a mix of zero, one-byte, large and all-ones values.
    fn int_value(rng: &mut ChaChaSource) -> u64 {
        match rng.below(4) {
            0 => 0,
            1 => 1 + rng.below(127),
            2 => u64::MAX,
            _ => (rng.random() * 2f64.powi(53)) as u64,
        }
    }

    fn events<Q: State>(rng: &mut ChaChaSource, state: impl Fn(&mut ChaChaSource) -> Q) -> Vec<Event<Q>> {
        let mut out = Vec::new();
        for _ in 0..2000 {
            let (it, node, t) = (int_value(rng), int_value(rng) as u32, rng.below(3) as TreeId);
            let opt = |rng: &mut ChaChaSource| (rng.below(2) == 0).then(|| int_value(rng) as u32);
            let flag = |rng: &mut ChaChaSource| rng.below(2) == 0;
            out.push(Event::Sample(Sample { iteration: it, state: state(rng), goal_biased: flag(rng), tree: t }));
            out.push(Event::Nearest(Nearest { iteration: it, node, distance: value(rng), tree: t }));
            out.push(Event::Steer(Steer {
                iteration: it,
                from: node,
                state: state(rng),
                truncated: flag(rng),
                tree: t,
            }));
            out.push(Event::NodeAdded(NodeAdded {
                iteration: it,
                node,
                parent: opt(rng),
                state: state(rng),
                cost: value(rng),
                tree: t,
            }));
            out.push(Event::EdgeRejected(EdgeRejected {
                iteration: it,
                from: node,
                to: state(rng),
                obstacle: opt(rng),
                contact: flag(rng).then(|| [value(rng), value(rng)]),
                tree: t,
            }));
        }
        out
    }

    fn same_bytes<Q: State>(events: &[Event<Q>]) {
        for e in events {
            let (mut hot, mut derived) = (Vec::new(), Vec::new());
            assert!(write_payload(e, &mut hot), "{e:?} is a hot kind");
            e.write_payload_proto(&mut derived).unwrap();
            assert_eq!(hot, derived, "{e:?}");
        }
    }

    #[test]
    fn hot_payloads_are_the_derived_encoders_bytes() {
        let mut rng = ChaChaSource::new(11);
        same_bytes(&events(&mut rng, |r| [value(r), value(r)]));
        same_bytes(&events(&mut rng, |r| [value(r), value(r), value(r)]));
        same_bytes(&events(&mut rng, |r| (0..r.below(20)).map(|_| value(r)).collect::<Vec<f64>>()));
    }

    /// The derived (serde) decoder alone, which `Event::from_payload_proto` tries second.
    fn derived(kind: EventKind, data: &[u8]) -> Result<Event<Vec<f64>>, crate::proto::ProtoError> {
        use crate::proto::decode;
        Ok(match kind {
            EventKind::Sample => Event::Sample(decode(data)?),
            EventKind::Nearest => Event::Nearest(decode(data)?),
            EventKind::Steer => Event::Steer(decode(data)?),
            EventKind::NodeAdded => Event::NodeAdded(decode(data)?),
            EventKind::EdgeRejected => Event::EdgeRejected(decode(data)?),
            other => panic!("{other:?} is not hot"),
        })
    }

    /// The hand-written decoder gives what the derived one gives: on every payload the
    /// encoders write, and on those bytes damaged (where it gives an event at all).
    #[test]
    fn hot_reads_are_the_derived_decoders_events() {
        let mut rng = ChaChaSource::new(12);
        let mut checked = 0;
        for states in 0..3 {
            let evs: Vec<Event<Vec<f64>>> = match states {
                0 => events(&mut rng, |r| vec![value(r), value(r)]),
                1 => events(&mut rng, |r| vec![value(r), value(r), value(r)]),
                _ => events(&mut rng, |r| (0..r.below(20)).map(|_| value(r)).collect::<Vec<f64>>()),
            };
            for e in &evs {
                let mut bytes = Vec::new();
                e.write_payload_proto(&mut bytes).unwrap();
                let hot = read_payload(e.kind(), &bytes).unwrap_or_else(|| panic!("{e:?} reads hot"));
                // NaN != NaN: compare the bytes written back.
                let (mut again, mut slow) = (Vec::new(), Vec::new());
                hot.write_payload_proto(&mut again).unwrap();
                derived(e.kind(), &bytes).unwrap().write_payload_proto(&mut slow).unwrap();
                assert_eq!(again, bytes, "{e:?}");
                assert_eq!(slow, bytes, "{e:?}");
                assert_eq!(hot.kind(), e.kind());
                // Damaged: a byte changed, or the payload cut short.
                for _ in 0..4 {
                    let mut bad = bytes.clone();
                    if bad.is_empty() {
                        break;
                    }
                    let at = rng.below(bad.len() as u64) as usize;
                    if rng.below(2) == 0 {
                        bad[at] = rng.below(256) as u8;
                    } else {
                        bad.truncate(at);
                    }
                    if let Some(hot) = read_payload(e.kind(), &bad) {
                        let derived = derived(e.kind(), &bad)
                            .unwrap_or_else(|err| panic!("{bad:?}: hot read an event, derived says {err}"));
                        let (mut a, mut b) = (Vec::new(), Vec::new());
                        hot.write_payload_proto(&mut a).unwrap();
                        derived.write_payload_proto(&mut b).unwrap();
                        assert_eq!(a, b, "{bad:?}");
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked > 1000, "{checked} damaged payloads still read");
    }

    #[test]
    fn other_kinds_and_other_states_take_the_derived_encoder() {
        let skipped = Event::<[f64; 2]>::SampleSkipped(crate::event::SampleSkipped { iteration: 1, node: 0, tree: 0 });
        assert!(!write_payload(&skipped, &mut Vec::new()));
    }
}
