//! The page's events in columns: how `rrtrace html` packs millions of events into a page a
//! browser opens in seconds.
//!
//! The five kinds that make up almost every event of a tree planner (sample, nearest, steer,
//! node added, edge rejected) are written as numbers, not text: a kind byte and an iteration
//! step per event, their integers as LEB128 varints and their states and figures as `f32`.
//! What one event repeats of the one before it (the steer's node is the nearest one, the new
//! node's state is the steer's, its id the next) is a bit instead of a copy. Every other
//! event, and any of the five whose state has an unexpected length, is a JSON line. The page
//! therefore holds positions, costs and distances to single precision (seven significant
//! digits; the recording keeps them exactly), which is finer than a pixel at the page's
//! deepest zoom on any map that fits in `f32`.
//!
//! The stream is a sequence of blocks of at most [`BLOCK_EVENTS`] events, so writing a page
//! holds one block in memory (and, for a point robot, each node's point and cost as the reader
//! will hold them, 16 bytes a node, to derive from). A block is five little-endian `u32`s — events, bytes of
//! iteration steps, bytes of integers, count of floats, bytes of JSON lines — then the kind
//! bytes, the iteration steps, the integers, the floats as four byte planes (every float's
//! lowest byte, then every float's second byte, ...: a plane of exponents compresses far
//! better than interleaved bytes), and the JSON lines. The page's script (`page.js`,
//! `decodeColumns`) and [`decode_events`] read it; the context that references resolve
//! against runs on across blocks.

use crate::event::{Event, EventKind};
use serde_json::{json, Value};
use std::io::Write;

/// Events per block: bounds what a page's writer holds in memory.
pub const BLOCK_EVENTS: usize = 65_536;

/// The bit of a kind byte that marks a JSON line.
pub const JSON_LINE: u8 = 0x80;

// A kind's index must leave the JSON-line bit free.
const _: () = assert!(EventKind::ALL.len() < JSON_LINE as usize);

/// Bits of a packed event's flags. What each means depends on the kind:
/// - sample: goal-biased;
/// - steer: truncated, from the nearest node, at the sample;
/// - node added: has a parent, whose id is the steer's node; its id is the next; at the steer's
///   state; its cost derived;
/// - edge rejected: from the steer's node, to the steer's state, has an obstacle, has a contact.
/// - nearest: its distance derived.
mod flag {
    pub const GOAL_BIASED: u64 = 1;
    pub const FIRST: u64 = 1;
    pub const SECOND: u64 = 2;
    pub const THIRD: u64 = 4;
    pub const FOURTH: u64 = 8;
    /// Nearest: the distance is left out, node added: the cost is left out; the reader
    /// derives them (`derive`).
    pub const DERIVED: u64 = 16;
    /// The tree id sits above the flag bits.
    pub const TREE_SHIFT: u32 = 5;
}

/// What the next event may refer to instead of repeating it.
#[derive(Default)]
struct Context {
    sample: Option<Vec<f64>>,
    nearest: Option<u32>,
    steer_from: Option<u32>,
    steer: Option<Vec<f64>>,
    next_node: u64,
    iteration: u64,
    /// A point robot's figures the reader can derive: the last sample as the reader holds it,
    /// and each node (added in id order from 0) as the reader holds it, with its cost.
    derive: Option<Derive>,
}

/// The numbers a reader holds of a point robot's tree, to derive distances and costs from.
#[derive(Default)]
struct Derive {
    sample: Option<[f32; 2]>,
    nodes: Vec<([f32; 2], f64)>,
}

/// How far a derived figure may be from the recorded one: about a millionth (2^-20) of it,
/// or of 1 for figures below 1.
fn close_enough(derived: f64, recorded: f64) -> bool {
    (derived - recorded).abs() <= recorded.abs().max(1.0) * (1.0 / 1_048_576.0)
}

/// The distance between two points as the reader computes it (the same operations in the
/// same order, so the page's script gets the same bits).
fn derive(a: [f32; 2], b: [f32; 2]) -> f64 {
    let dx = f64::from(a[0]) - f64::from(b[0]);
    let dy = f64::from(a[1]) - f64::from(b[1]);
    (dx * dx + dy * dy).sqrt()
}

fn as_f32(q: &[f64]) -> [f32; 2] {
    [q[0] as f32, q[1] as f32]
}

fn same(a: &Option<Vec<f64>>, b: &[f64]) -> bool {
    a.as_deref() == Some(b)
}

fn keep(slot: &mut Option<Vec<f64>>, q: &[f64]) {
    let v = slot.get_or_insert_with(Vec::new);
    v.clear();
    v.extend_from_slice(q);
}

/// `flag` if `on`.
fn bit(on: bool, flag: u64) -> u64 {
    if on {
        flag
    } else {
        0
    }
}

fn varint(out: &mut Vec<u8>, mut v: u128) {
    loop {
        let byte = (v & 0x7f) as u8;
        v >>= 7;
        if v == 0 {
            out.push(byte);
            return;
        }
        out.push(byte | 0x80);
    }
}

/// Packs events into blocks.
pub(crate) struct ColumnWriter {
    dim: usize,
    projected: bool,
    context: Context,
    events: usize,
    kinds: Vec<u8>,
    iterations: Vec<u8>,
    ints: Vec<u8>,
    floats: Vec<f32>,
    lines: Vec<u8>,
    planes: Vec<u8>,
}

impl ColumnWriter {
    /// A writer for states of `dim` numbers; `projected`: each state is followed by its
    /// workspace point (robots whose states are not `[x, y]`).
    pub(crate) fn new(dim: usize, projected: bool) -> Self {
        // Distances and costs are derived for a point robot: states are [x, y].
        let derive = (dim == 2 && !projected).then(Derive::default);
        ColumnWriter {
            dim,
            projected,
            context: Context { derive, ..Context::default() },
            events: 0,
            kinds: Vec::new(),
            iterations: Vec::new(),
            ints: Vec::new(),
            floats: Vec::new(),
            lines: Vec::new(),
            planes: Vec::new(),
        }
    }

    fn state(&mut self, q: &[f64], point: [f64; 2]) {
        self.floats.extend(q.iter().map(|&v| v as f32));
        if self.projected {
            self.floats.extend(point.iter().map(|&v| v as f32));
        }
    }

    /// Adds one event; `line` writes it as a JSON line when it is not one of the five packed
    /// kinds. Returns true when the block is full and should be written.
    pub(crate) fn push(
        &mut self,
        e: &Event<Vec<f64>>,
        point: impl Fn(&[f64]) -> [f64; 2],
        line: impl FnOnce(&mut Vec<u8>) -> serde_json::Result<()>,
    ) -> serde_json::Result<bool> {
        let iteration = e.iteration();
        let step = if iteration >= self.context.iteration {
            u128::from(iteration - self.context.iteration) << 1
        } else {
            (u128::from(self.context.iteration - iteration) << 1) - 1
        };
        varint(&mut self.iterations, step);
        self.context.iteration = iteration;
        // The kind byte is the kind's place in `EventKind::ALL`.
        let kind = (e.kind().batch_field() - 1) as u8;
        let dim = self.dim;
        let tree = |t: u8| u64::from(t) << flag::TREE_SHIFT;
        let packed = match e {
            Event::Sample(s) if s.state.len() == dim => {
                varint(&mut self.ints, u128::from(bit(s.goal_biased, flag::GOAL_BIASED) | tree(s.tree)));
                self.state(&s.state, point(&s.state));
                keep(&mut self.context.sample, &s.state);
                if let Some(d) = &mut self.context.derive {
                    d.sample = Some(as_f32(&s.state));
                }
                true
            }
            Event::Nearest(n) => {
                let derived = self.context.derive.as_ref().is_some_and(|d| {
                    let node = d.nodes.get(n.node as usize);
                    matches!((d.sample, node), (Some(s), Some(&(p, _))) if close_enough(derive(s, p), n.distance))
                });
                varint(&mut self.ints, u128::from(n.node));
                varint(&mut self.ints, u128::from(bit(derived, flag::DERIVED) | tree(n.tree)));
                if !derived {
                    self.floats.push(n.distance as f32);
                }
                self.context.nearest = Some(n.node);
                true
            }
            Event::Steer(s) if s.state.len() == dim => {
                let same_from = self.context.nearest == Some(s.from);
                let same_state = same(&self.context.sample, &s.state);
                let flags = bit(s.truncated, flag::FIRST)
                    | bit(same_from, flag::SECOND)
                    | bit(same_state, flag::THIRD)
                    | tree(s.tree);
                varint(&mut self.ints, u128::from(flags));
                if !same_from {
                    varint(&mut self.ints, u128::from(s.from));
                }
                if !same_state {
                    self.state(&s.state, point(&s.state));
                }
                self.context.steer_from = Some(s.from);
                keep(&mut self.context.steer, &s.state);
                true
            }
            Event::NodeAdded(n) if n.state.len() == dim => {
                let next = u64::from(n.node) == self.context.next_node;
                let parent_is_steer = n.parent.is_some() && n.parent == self.context.steer_from;
                let state_is_steer = same(&self.context.steer, &n.state);
                // The cost as the reader would derive it: its parent's, plus the edge.
                let derived_cost = match (&self.context.derive, n.parent) {
                    (Some(d), Some(p)) => {
                        d.nodes.get(p as usize).map(|&(at, cost)| cost + derive(as_f32(&n.state), at))
                    }
                    _ => None,
                };
                let derived = derived_cost.is_some_and(|c| close_enough(c, n.cost));
                let flags = bit(n.parent.is_some(), flag::FIRST)
                    | bit(parent_is_steer, flag::SECOND)
                    | bit(next, flag::THIRD)
                    | bit(state_is_steer, flag::FOURTH)
                    | bit(derived, flag::DERIVED)
                    | tree(n.tree);
                varint(&mut self.ints, u128::from(flags));
                if !next {
                    varint(&mut self.ints, u128::from(n.node));
                }
                if let (Some(p), false) = (n.parent, parent_is_steer) {
                    varint(&mut self.ints, u128::from(p));
                }
                if !state_is_steer {
                    self.state(&n.state, point(&n.state));
                }
                if !derived {
                    self.floats.push(n.cost as f32);
                }
                if let Some(d) = &mut self.context.derive {
                    if d.nodes.len() as u64 == u64::from(n.node) {
                        let cost = match derived_cost {
                            Some(c) if derived => c,
                            _ => f64::from(n.cost as f32),
                        };
                        d.nodes.push((as_f32(&n.state), cost));
                    }
                }
                self.context.next_node = u64::from(n.node) + 1;
                true
            }
            Event::EdgeRejected(r) if r.to.len() == dim => {
                let same_from = self.context.steer_from == Some(r.from);
                let same_to = same(&self.context.steer, &r.to);
                let flags = bit(same_from, flag::FIRST)
                    | bit(same_to, flag::SECOND)
                    | bit(r.obstacle.is_some(), flag::THIRD)
                    | bit(r.contact.is_some(), flag::FOURTH)
                    | tree(r.tree);
                varint(&mut self.ints, u128::from(flags));
                if !same_from {
                    varint(&mut self.ints, u128::from(r.from));
                }
                if let Some(o) = r.obstacle {
                    varint(&mut self.ints, u128::from(o));
                }
                if !same_to {
                    self.state(&r.to, point(&r.to));
                }
                if let Some(c) = r.contact {
                    self.floats.extend(c.iter().map(|&v| v as f32));
                }
                true
            }
            _ => false,
        };
        if packed {
            self.kinds.push(kind);
        } else {
            self.kinds.push(kind | JSON_LINE);
            line(&mut self.lines)?;
            self.lines.push(b'\n');
        }
        self.events += 1;
        Ok(self.events >= BLOCK_EVENTS)
    }

    /// Writes the block held (if any) and starts the next.
    pub(crate) fn write_block(&mut self, out: &mut impl Write) -> std::io::Result<()> {
        if self.events == 0 {
            return Ok(());
        }
        let too_big = || std::io::Error::other("a page block of more than 4 GiB");
        let len = |n: usize| u32::try_from(n).map_err(|_| too_big());
        for n in [self.events, self.iterations.len(), self.ints.len(), self.floats.len(), self.lines.len()] {
            out.write_all(&len(n)?.to_le_bytes())?;
        }
        out.write_all(&self.kinds)?;
        out.write_all(&self.iterations)?;
        out.write_all(&self.ints)?;
        self.planes.clear();
        for plane in 0..4 {
            self.planes.extend(self.floats.iter().map(|f| f.to_le_bytes()[plane]));
        }
        out.write_all(&self.planes)?;
        out.write_all(&self.lines)?;
        self.events = 0;
        self.kinds.clear();
        self.iterations.clear();
        self.ints.clear();
        self.floats.clear();
        self.lines.clear();
        Ok(())
    }
}

/// Why a page's event stream could not be read back.
#[derive(Debug, thiserror::Error)]
#[error("page events, block at byte {offset}: {what}")]
pub struct ColumnError {
    /// Where the block starts in the inflated stream.
    pub offset: usize,
    /// What was wrong.
    pub what: String,
}

struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Cursor<'_> {
    fn varint(&mut self) -> Option<u128> {
        let mut v: u128 = 0;
        for shift in (0..128).step_by(7) {
            let b = *self.bytes.get(self.at)?;
            self.at += 1;
            v |= u128::from(b & 0x7f) << shift;
            if b & 0x80 == 0 {
                return Some(v);
            }
        }
        None
    }
    fn int(&mut self) -> Option<u64> {
        u64::try_from(self.varint()?).ok()
    }
}

/// Reads a page's inflated event stream back into the JSON objects the page's script shows
/// (each with `kind` and, for robots whose states are not `[x, y]`, `_xy`): what a test or a
/// tool compares with the recording. `dim` and `projected` are the page's `columns` fields.
pub fn decode_events(bytes: &[u8], dim: usize, projected: bool) -> Result<Vec<Value>, ColumnError> {
    let mut out = Vec::new();
    // The writer's context, derivations included: the reader keeps exactly what it keeps.
    let mut context = Context { derive: (dim == 2 && !projected).then(Derive::default), ..Context::default() };
    // The workspace points of the last sample and steer, for the events that share their state.
    let (mut sample_xy, mut steer_xy) = (None, None);
    let mut at = 0;
    while at < bytes.len() {
        let offset = at;
        let fail = |what: &str| ColumnError { offset, what: what.to_string() };
        let header = bytes.get(at..at + 20).ok_or_else(|| fail("cut short in its header"))?;
        let word = |k: usize| {
            u32::from_le_bytes([header[4 * k], header[4 * k + 1], header[4 * k + 2], header[4 * k + 3]]) as usize
        };
        let (events, iteration_bytes, int_bytes, floats, line_bytes) = (word(0), word(1), word(2), word(3), word(4));
        at += 20;
        let mut take = |n: usize| -> Result<&[u8], ColumnError> {
            let s = bytes.get(at..at.checked_add(n).ok_or_else(|| fail("a length past the end"))?);
            let s = s.ok_or_else(|| fail("a section past the end"))?;
            at += n;
            Ok(s)
        };
        let kinds = take(events)?;
        let mut steps = Cursor { bytes: take(iteration_bytes)?, at: 0 };
        let mut ints = Cursor { bytes: take(int_bytes)?, at: 0 };
        let planes = take(floats.checked_mul(4).ok_or_else(|| fail("too many floats"))?)?;
        let lines = take(line_bytes)?;
        let mut float_at = 0usize;
        let mut float = || -> Option<f64> {
            let k = float_at;
            float_at += 1;
            if k >= floats {
                return None;
            }
            Some(f64::from(f32::from_le_bytes([
                planes[k],
                planes[floats + k],
                planes[2 * floats + k],
                planes[3 * floats + k],
            ])))
        };
        let mut lines = lines.split(|&b| b == b'\n');
        for &kind_byte in kinds {
            let step = steps.varint().ok_or_else(|| fail("iteration steps cut short"))?;
            let iteration = if step & 1 == 0 {
                context.iteration.checked_add(u64::try_from(step >> 1).map_err(|_| fail("an iteration step"))?)
            } else {
                context.iteration.checked_sub(u64::try_from((step >> 1) + 1).map_err(|_| fail("an iteration step"))?)
            };
            context.iteration = iteration.ok_or_else(|| fail("an iteration out of range"))?;
            if kind_byte & JSON_LINE != 0 {
                let line = lines.next().ok_or_else(|| fail("JSON lines cut short"))?;
                out.push(serde_json::from_slice(line).map_err(|e| fail(&e.to_string()))?);
                continue;
            }
            let kind = EventKind::ALL.get(usize::from(kind_byte)).ok_or_else(|| fail("an unknown kind"))?;
            let short = || fail("integers or floats cut short");
            let state = |float: &mut dyn FnMut() -> Option<f64>| -> Result<(Vec<f64>, Option<[f64; 2]>), ColumnError> {
                let q = (0..dim).map(|_| float().ok_or_else(short)).collect::<Result<Vec<_>, _>>()?;
                let p = if projected { Some([float().ok_or_else(short)?, float().ok_or_else(short)?]) } else { None };
                Ok((q, p))
            };
            let tree_of = |flags: u64| flags >> flag::TREE_SHIFT;
            let mut e = serde_json::Map::new();
            e.insert("kind".into(), json!(kind.name()));
            e.insert("iteration".into(), json!(context.iteration));
            let mut xy = None;
            match kind {
                EventKind::Sample => {
                    let flags = ints.int().ok_or_else(short)?;
                    let (q, p) = state(&mut float)?;
                    e.insert("state".into(), json!(q));
                    e.insert("goal_biased".into(), json!(flags & flag::GOAL_BIASED != 0));
                    if tree_of(flags) != 0 {
                        e.insert("tree".into(), json!(tree_of(flags)));
                    }
                    if let Some(d) = &mut context.derive {
                        d.sample = Some(as_f32(&q));
                    }
                    context.sample = Some(q);
                    sample_xy = p;
                    xy = p;
                }
                EventKind::Nearest => {
                    let node = ints.int().ok_or_else(short)?;
                    let flags = ints.int().ok_or_else(short)?;
                    let distance = if flags & flag::DERIVED != 0 {
                        let d = context
                            .derive
                            .as_ref()
                            .ok_or_else(|| fail("a derived distance for a robot that has none"))?;
                        let at = usize::try_from(node)
                            .ok()
                            .and_then(|k| d.nodes.get(k))
                            .ok_or_else(|| fail("a distance to no node"))?;
                        derive(d.sample.ok_or_else(|| fail("a distance from no sample"))?, at.0)
                    } else {
                        float().ok_or_else(short)?
                    };
                    e.insert("node".into(), json!(node));
                    e.insert("distance".into(), json!(distance));
                    if tree_of(flags) != 0 {
                        e.insert("tree".into(), json!(tree_of(flags)));
                    }
                    context.nearest = u32::try_from(node).ok();
                }
                EventKind::Steer => {
                    let flags = ints.int().ok_or_else(short)?;
                    let from = if flags & flag::SECOND != 0 {
                        context.nearest.ok_or_else(|| fail("a steer from no nearest node"))?
                    } else {
                        u32::try_from(ints.int().ok_or_else(short)?).map_err(|_| fail("a node id"))?
                    };
                    let (q, p) = if flags & flag::THIRD != 0 {
                        let q = context.sample.clone().ok_or_else(|| fail("a steer to no sample"))?;
                        (q, sample_xy)
                    } else {
                        state(&mut float)?
                    };
                    e.insert("from".into(), json!(from));
                    e.insert("state".into(), json!(q));
                    e.insert("truncated".into(), json!(flags & flag::FIRST != 0));
                    if tree_of(flags) != 0 {
                        e.insert("tree".into(), json!(tree_of(flags)));
                    }
                    context.steer_from = Some(from);
                    context.steer = Some(q);
                    steer_xy = p;
                    xy = p;
                }
                EventKind::NodeAdded => {
                    let flags = ints.int().ok_or_else(short)?;
                    let node =
                        if flags & flag::THIRD != 0 { context.next_node } else { ints.int().ok_or_else(short)? };
                    let parent = match (flags & flag::FIRST != 0, flags & flag::SECOND != 0) {
                        (false, _) => None,
                        (true, true) => Some(u64::from(context.steer_from.ok_or_else(|| fail("no steer"))?)),
                        (true, false) => Some(ints.int().ok_or_else(short)?),
                    };
                    let (q, p) = if flags & flag::FOURTH != 0 {
                        (context.steer.clone().ok_or_else(|| fail("a node at no steer"))?, steer_xy)
                    } else {
                        state(&mut float)?
                    };
                    let cost = if flags & flag::DERIVED != 0 {
                        let d =
                            context.derive.as_ref().ok_or_else(|| fail("a derived cost for a robot that has none"))?;
                        let at = parent.and_then(|p| usize::try_from(p).ok()).and_then(|k| d.nodes.get(k));
                        let &(at, parent_cost) = at.ok_or_else(|| fail("a cost from no parent"))?;
                        parent_cost + derive(as_f32(&q), at)
                    } else {
                        float().ok_or_else(short)?
                    };
                    if let Some(d) = &mut context.derive {
                        if d.nodes.len() as u64 == node {
                            d.nodes.push((as_f32(&q), cost));
                        }
                    }
                    e.insert("node".into(), json!(node));
                    e.insert("parent".into(), json!(parent));
                    e.insert("state".into(), json!(q));
                    e.insert("cost".into(), json!(cost));
                    if tree_of(flags) != 0 {
                        e.insert("tree".into(), json!(tree_of(flags)));
                    }
                    context.next_node = node + 1;
                    xy = p;
                }
                EventKind::EdgeRejected => {
                    let flags = ints.int().ok_or_else(short)?;
                    let from = if flags & flag::FIRST != 0 {
                        u64::from(context.steer_from.ok_or_else(|| fail("no steer"))?)
                    } else {
                        ints.int().ok_or_else(short)?
                    };
                    let obstacle = if flags & flag::THIRD != 0 { Some(ints.int().ok_or_else(short)?) } else { None };
                    let (q, p) = if flags & flag::SECOND != 0 {
                        (context.steer.clone().ok_or_else(|| fail("no steer"))?, steer_xy)
                    } else {
                        state(&mut float)?
                    };
                    let contact = if flags & flag::FOURTH != 0 {
                        Some([float().ok_or_else(short)?, float().ok_or_else(short)?])
                    } else {
                        None
                    };
                    e.insert("from".into(), json!(from));
                    e.insert("to".into(), json!(q));
                    e.insert("obstacle".into(), json!(obstacle));
                    e.insert("contact".into(), json!(contact));
                    if tree_of(flags) != 0 {
                        e.insert("tree".into(), json!(tree_of(flags)));
                    }
                    xy = p;
                }
                _ => return Err(fail("a packed event of a kind that is never packed")),
            }
            if let Some(p) = xy {
                e.insert("_xy".into(), json!(p));
            }
            out.push(Value::Object(e));
        }
        if steps.at != steps.bytes.len() || ints.at != ints.bytes.len() || float_at != floats {
            return Err(fail("sections longer than their events"));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::event::{EdgeRejected, Nearest, NodeAdded, Sample, SampleSkipped, Steer};

    /// Packs events as `rrtrace html` does and reads them back.
    fn round_trip(events: &[Event<Vec<f64>>], dim: usize, projected: bool) -> (Vec<Value>, usize) {
        let mut writer = ColumnWriter::new(dim, projected);
        let mut bytes = Vec::new();
        let mut lines = 0;
        for e in events {
            let full = writer
                .push(
                    e,
                    |q| [q[0] + 100.0, q[1] - 100.0],
                    |line| {
                        lines += 1;
                        line.extend_from_slice(b"{\"kind\":\"");
                        line.extend_from_slice(e.kind().name().as_bytes());
                        line.extend_from_slice(b"\",\"iteration\":");
                        line.extend_from_slice(e.iteration().to_string().as_bytes());
                        line.push(b'}');
                        Ok(())
                    },
                )
                .unwrap();
            if full {
                writer.write_block(&mut bytes).unwrap();
            }
        }
        writer.write_block(&mut bytes).unwrap();
        (decode_events(&bytes, dim, projected).unwrap(), lines)
    }

    fn close(got: &Value, want: &Value) -> bool {
        match (got, want) {
            (Value::Object(g), Value::Object(w)) => {
                g.len() == w.len() && w.iter().all(|(k, v)| g.get(k).is_some_and(|x| close(x, v)))
            }
            (Value::Array(g), Value::Array(w)) => g.len() == w.len() && g.iter().zip(w).all(|(g, w)| close(g, w)),
            (Value::Number(g), Value::Number(w)) => {
                let (g, w) = (g.as_f64().unwrap(), w.as_f64().unwrap());
                (g - w).abs() <= w.abs().max(1.0) / 1_048_576.0
            }
            _ => got == want,
        }
    }

    /// A small RRT-like stream: each iteration samples, finds, steers, and adds or rejects.
    fn tree_events(dim: usize, iterations: u64) -> Vec<Event<Vec<f64>>> {
        let mut events = Vec::new();
        let mut states = vec![vec![0.5; dim]];
        let mut costs = vec![0.0];
        events.push(Event::NodeAdded(NodeAdded {
            iteration: 0,
            node: 0,
            parent: None,
            state: states[0].clone(),
            cost: 0.0,
            tree: 0,
        }));
        let mut x: u64 = 0x9e3779b97f4a7c15;
        let mut random = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 * 10.0
        };
        for iteration in 1..=iterations {
            let sample: Vec<f64> = (0..dim).map(|_| random()).collect();
            events.push(Event::Sample(Sample {
                iteration,
                state: sample.clone(),
                goal_biased: iteration % 7 == 0,
                tree: 0,
            }));
            let near = (iteration as usize * 31) % states.len();
            let d = states[near].iter().zip(&sample).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
            events.push(Event::Nearest(Nearest { iteration, node: near as u32, distance: d, tree: 0 }));
            let truncated = d > 0.5;
            let to: Vec<f64> = if truncated {
                states[near].iter().zip(&sample).map(|(a, b)| a + (b - a) * 0.5 / d).collect()
            } else {
                sample.clone()
            };
            events.push(Event::Steer(Steer { iteration, from: near as u32, state: to.clone(), truncated, tree: 0 }));
            if iteration % 4 == 0 {
                events.push(Event::EdgeRejected(EdgeRejected {
                    iteration,
                    from: near as u32,
                    to,
                    obstacle: (iteration % 8 == 0).then_some(3),
                    contact: (iteration % 3 == 0).then_some([random(), random()]),
                    tree: 0,
                }));
            } else {
                let step = states[near].iter().zip(&to).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
                // Now and then a cost the reader cannot derive (RRT*'s choose-parent).
                let cost = costs[near] + step + if iteration % 5 == 0 { 0.25 } else { 0.0 };
                let node = states.len() as u32;
                events.push(Event::NodeAdded(NodeAdded {
                    iteration,
                    node,
                    parent: Some(near as u32),
                    state: to.clone(),
                    cost,
                    tree: 0,
                }));
                states.push(to);
                costs.push(cost);
            }
            if iteration % 9 == 0 {
                events.push(Event::SampleSkipped(SampleSkipped { iteration, node: 0, tree: 0 }));
            }
        }
        events
    }

    fn payload(e: &Event<Vec<f64>>) -> Value {
        let mut v: Value = serde_json::from_slice(&e.payload_json().unwrap()).unwrap();
        v.as_object_mut().unwrap().insert("kind".into(), json!(e.kind().name()));
        v
    }

    #[test]
    fn a_tree_reads_back_as_recorded_to_single_precision() {
        for (dim, projected) in [(2, false), (3, true), (7, true)] {
            // More than one block, so references run across blocks.
            let events = tree_events(dim, 40_000);
            assert!(events.len() > BLOCK_EVENTS + 1000);
            let (got, lines) = round_trip(&events, dim, projected);
            assert_eq!(got.len(), events.len());
            assert_eq!(lines, events.iter().filter(|e| matches!(e, Event::SampleSkipped(_))).count());
            for (k, (g, e)) in got.iter().zip(&events).enumerate() {
                let mut g = g.clone();
                let xy = g.as_object_mut().unwrap().remove("_xy");
                if let Event::SampleSkipped(_) = e {
                    assert_eq!(g, json!({"kind": "sample_skipped", "iteration": e.iteration()}));
                    continue;
                }
                assert!(close(&g, &payload(e)), "dim {dim}, event {k}:\n{g}\n{}", payload(e));
                // Each packed state of a projected robot carries its point (here q0 + 100, q1 - 100).
                let state = match e {
                    Event::Sample(s) => Some(&s.state),
                    Event::Steer(s) => Some(&s.state),
                    Event::NodeAdded(n) => Some(&n.state),
                    Event::EdgeRejected(r) => Some(&r.to),
                    _ => None,
                };
                match (projected, state) {
                    (true, Some(q)) => assert!(close(&xy.unwrap(), &json!([q[0] + 100.0, q[1] - 100.0])), "event {k}"),
                    _ => assert!(xy.is_none(), "event {k}"),
                }
            }
        }
    }

    #[test]
    fn a_point_robots_distances_and_costs_are_mostly_derived_and_the_rest_stored() {
        let events = tree_events(2, 5_000);
        let mut writer = ColumnWriter::new(2, false);
        for e in &events {
            writer.push(e, |q| [q[0], q[1]], |_| Ok(())).unwrap();
        }
        let packed_states = events
            .iter()
            .map(|e| match e {
                Event::Sample(_) => 2,
                Event::Steer(s) if s.truncated => 2,
                Event::EdgeRejected(r) => 2 * usize::from(r.contact.is_some()),
                _ => 0,
            })
            .sum::<usize>();
        // The costs off by 0.25, and the root's (iteration 0, no parent).
        let stored_costs = events.iter().filter(|e| matches!(e, Event::NodeAdded(n) if n.iteration % 5 == 0)).count();
        // Every nearest distance and every other cost are derived: no float but the states,
        // the contacts and those costs is written (and the root's state, which no steer held).
        assert_eq!(writer.floats.len(), packed_states + stored_costs + 2);
    }

    #[test]
    fn odd_events_become_json_lines_and_iterations_may_go_back() {
        let events = vec![
            // A state of the wrong length, a node out of order, an iteration that goes back
            // and one far beyond 2^53.
            Event::Sample(Sample { iteration: 5, state: vec![1.0, 2.0, 3.0], goal_biased: false, tree: 0 }),
            Event::NodeAdded(NodeAdded {
                iteration: 3,
                node: 7,
                parent: Some(2),
                state: vec![1.0, f64::NAN],
                cost: 1.5,
                tree: 1,
            }),
            Event::Nearest(Nearest { iteration: u64::MAX, node: u32::MAX, distance: f64::INFINITY, tree: 255 }),
            Event::Sample(Sample { iteration: 0, state: vec![1e300, -0.0], goal_biased: true, tree: 1 }),
        ];
        let (got, lines) = round_trip(&events, 2, false);
        assert_eq!(lines, 1);
        assert_eq!(got[0], json!({"kind": "sample", "iteration": 5}));
        assert_eq!(got[1]["node"], 7);
        assert_eq!(got[1]["parent"], 2);
        assert_eq!(got[1]["tree"], 1);
        assert!(got[1]["state"][1].is_null(), "NaN is null in JSON");
        assert_eq!(got[2]["iteration"], u64::MAX);
        assert_eq!(got[2]["node"], u32::MAX);
        assert_eq!(got[2]["tree"], 255);
        assert_eq!(got[3]["iteration"], 0);
        assert!(got[3]["state"][0].is_null(), "1e300 is infinite in f32: null in JSON");
    }

    #[test]
    fn a_damaged_stream_is_an_error_not_a_panic() {
        let events = tree_events(2, 300);
        let mut writer = ColumnWriter::new(2, false);
        let mut bytes = Vec::new();
        for e in &events {
            writer.push(e, |q| [q[0], q[1]], |_| Ok(())).unwrap();
        }
        writer.write_block(&mut bytes).unwrap();
        for cut in [0, 7, 20, 100, bytes.len() / 2, bytes.len() - 1] {
            assert!(decode_events(&bytes[..cut], 2, false).map_or(true, |e| e.len() < events.len()), "cut at {cut}");
        }
        for at in (0..bytes.len()).step_by(37) {
            let mut damaged = bytes.clone();
            damaged[at] ^= 0x5a;
            let _ = decode_events(&damaged, 2, false);
        }
    }
}
