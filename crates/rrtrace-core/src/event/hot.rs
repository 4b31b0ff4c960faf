//! Hand-written protobuf payloads for the kinds a run emits most (sample, nearest, steer,
//! node added, rejected edge): byte for byte what the derived encoder ([`crate::proto::encode`])
//! writes, without serde's dispatch, which was the largest part of the planner thread's
//! recording cost. Only for states whose serde form is their coordinates
//! ([`State::SERIALIZES_AS_COORDS`]); the tests compare both encoders.

use crate::event::{EdgeRejected, Event, Nearest, NodeAdded, Sample, Steer, TreeId};
use crate::proto::wire::{
    put_double_field as double, put_int_field as int, put_message_field, put_tag, put_varint, LEN,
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

    #[test]
    fn other_kinds_and_other_states_take_the_derived_encoder() {
        let skipped = Event::<[f64; 2]>::SampleSkipped(crate::event::SampleSkipped { iteration: 1, node: 0, tree: 0 });
        assert!(!write_payload(&skipped, &mut Vec::new()));
    }
}
