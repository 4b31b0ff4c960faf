//! Columnar batching for the `.rrd` sink.
//!
//! `RecordingStream::log` costs one row through the SDK's batcher per call: component
//! serialisation, a `PendingRow`, a channel send, and the batcher's per-row grouping,
//! hashing and concatenation (perf at 5*10^4 iterations: malloc/free and the batcher were
//! most of the sink's time, and the allocator churn across its threads most of its resident
//! memory). Here the rows of each entity are gathered by the sink itself and sent with
//! `send_columns` as one chunk: the same rows (entity, time point, component lists, in the
//! same order), so a viewer shows exactly what the row-by-row logging showed, and
//! [`crate::read::rrd_content`] of the file is unchanged.

use rerun::external::arrow::array::{Array, ArrayRef, FixedSizeListArray, Float32Array, ListArray, StringArray};
use rerun::external::arrow::buffer::{Buffer, NullBuffer, OffsetBuffer};
use rerun::external::arrow::datatypes::{DataType, Field};
use rerun::log::TimeColumn;
use rerun::{AsComponents, Color, ComponentDescriptor, SerializedComponentColumn};
use std::collections::HashMap;
use std::sync::Arc;

/// How a timeline's values are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimeKind {
    /// A sequence number (`set_time_sequence`).
    Sequence,
    /// A duration in nanoseconds (`set_duration_secs`).
    Duration,
}

/// The sink's current time point: what `set_time_*` / `disable_timeline` hold for `log`.
#[derive(Debug, Default, Clone)]
pub struct Clock {
    /// (timeline, kind, value), sorted by timeline name.
    cells: Vec<(&'static str, TimeKind, i64)>,
}

impl Clock {
    /// Sets a sequence timeline.
    pub fn set_sequence(&mut self, timeline: &'static str, value: i64) {
        self.set(timeline, TimeKind::Sequence, value);
    }

    /// Sets a duration timeline to `secs` seconds, rounded as the SDK's `set_duration_secs`
    /// does it; a negative or non-finite value leaves the timeline as it was (as the SDK does).
    pub fn set_duration_secs(&mut self, timeline: &'static str, secs: f64) {
        if let Ok(d) = std::time::Duration::try_from_secs_f64(secs) {
            let nanos = i64::try_from(d.as_nanos()).unwrap_or(i64::MAX);
            self.set(timeline, TimeKind::Duration, nanos);
        }
    }

    /// Removes a timeline from the time point.
    pub fn disable(&mut self, timeline: &'static str) {
        self.cells.retain(|c| c.0 != timeline);
    }

    fn set(&mut self, timeline: &'static str, kind: TimeKind, value: i64) {
        match self.cells.binary_search_by(|c| c.0.cmp(timeline)) {
            Ok(i) => self.cells[i] = (timeline, kind, value),
            Err(i) => self.cells.insert(i, (timeline, kind, value)),
        }
    }
}

/// One component's rows: its values (all rows' instances, in order) and each row's count
/// (`None` where a row lacks the component).
#[derive(Debug)]
struct ComponentRows {
    descriptor: ComponentDescriptor,
    values: Values,
    lengths: Vec<Option<usize>>,
}

/// A component's gathered instances: serialised per row (any archetype, through
/// [`ColumnBuffer::push`]), or kept as plain values and serialised once per chunk (the
/// per-iteration entities, through [`ColumnBuffer::row`]).
#[derive(Debug)]
enum Values {
    Arrays(Vec<ArrayRef>),
    Positions(Vec<[f32; 2]>),
    /// Every strip's points, one after another, and each strip's point count.
    Strips(Vec<[f32; 2]>, Vec<usize>),
    Colors(Vec<Color>),
    Radii(Vec<f32>),
    DrawOrders(Vec<f32>),
    Scalars(Vec<f64>),
    /// Every text, one after another, and each one's length in bytes.
    Texts(String, Vec<usize>),
}

impl Values {
    fn same_kind(&self, other: &Values) -> bool {
        std::mem::discriminant(self) == std::mem::discriminant(other)
    }

    fn into_array(self) -> Option<ArrayRef> {
        use rerun::components::{DrawOrder, Position2D, Radius, Scalar};
        use rerun::Loggable;
        let array = match self {
            Values::Arrays(arrays) => {
                let refs: Vec<&dyn Array> = arrays.iter().map(|a| a.as_ref()).collect();
                return rerun::external::arrow::compute::concat(&refs).ok();
            }
            Values::Positions(p) => return Some(vec2_array(p)),
            Values::Strips(points, lengths) => {
                // `LineStrip2D`'s layout (a list of `Vec2D`), built from the flat points
                // rather than one `Vec` per strip.
                let field = Arc::new(Field::new("item", Position2D::arrow_datatype(), false));
                let offsets = OffsetBuffer::from_lengths(lengths);
                return ListArray::try_new(field, offsets, vec2_array(points), None)
                    .ok()
                    .map(|a| Arc::new(a) as ArrayRef);
            }
            Values::Colors(c) => Color::to_arrow(c),
            Values::Radii(r) => Radius::to_arrow(r.into_iter().map(Radius::from)),
            Values::DrawOrders(d) => DrawOrder::to_arrow(d.into_iter().map(DrawOrder::from)),
            Values::Scalars(v) => Scalar::to_arrow(v.into_iter().map(Scalar::from)),
            Values::Texts(text, lengths) => {
                let offsets = OffsetBuffer::from_lengths(lengths);
                return StringArray::try_new(offsets, Buffer::from(text.into_bytes()), None)
                    .ok()
                    .map(|a| Arc::new(a) as ArrayRef);
            }
        };
        array.ok()
    }
}

/// The gathered rows of one entity on one set of timelines.
#[derive(Debug)]
struct EntityRows {
    entity: String,
    timelines: Vec<(&'static str, TimeKind)>,
    times: Vec<Vec<i64>>,
    components: Vec<ComponentRows>,
    rows: usize,
    /// Component instances in these rows (a strip's points counted one by one).
    instances: usize,
}

/// A chunk ready for `send_columns`.
pub struct ReadyChunk {
    /// Entity path.
    pub entity: String,
    /// One column per timeline.
    pub times: Vec<TimeColumn>,
    /// One column per component.
    pub components: Vec<SerializedComponentColumn>,
}

/// Rows gathered per entity until a chunk is full or the sink drains them.
#[derive(Debug)]
pub struct ColumnBuffer {
    entities: Vec<EntityRows>,
    /// Slots by entity path (one per set of timelines the entity was logged on).
    index: HashMap<String, Vec<usize>>,
    /// Rows per chunk.
    max_rows: usize,
    /// Component instances waiting, over every entity (see [`buffered`](Self::buffered)).
    buffered: usize,
}

impl ColumnBuffer {
    /// A buffer that cuts an entity's chunk every `max_rows` rows.
    pub fn new(max_rows: usize) -> Self {
        ColumnBuffer { entities: Vec::new(), index: HashMap::new(), max_rows: max_rows.max(1), buffered: 0 }
    }

    /// Adds a row for `entity` at the clock's time point; returns the entity's chunk when it
    /// is full.
    pub fn push(&mut self, entity: &str, clock: &Clock, what: &dyn AsComponents) -> Option<ReadyChunk> {
        let mut row = self.row(entity, clock);
        for batch in what.as_serialized_batches() {
            let n = batch.array.len();
            let array = batch.array;
            row.add(
                batch.descriptor,
                || Values::Arrays(Vec::new()),
                |v| match v {
                    Values::Arrays(a) => {
                        a.push(array);
                        n
                    }
                    _ => 0,
                },
            );
        }
        row.finish()
    }

    /// Starts a row for `entity` at the clock's time point, whose components are added with
    /// the writer's methods (plain values, serialised once per chunk).
    pub fn row<'a>(&'a mut self, entity: &str, clock: &Clock) -> RowWriter<'a> {
        let same_timelines = |e: &EntityRows| {
            e.timelines.len() == clock.cells.len() && e.timelines.iter().zip(&clock.cells).all(|(a, b)| a.0 == b.0)
        };
        let found =
            self.index.get(entity).and_then(|slots| slots.iter().copied().find(|&i| same_timelines(&self.entities[i])));
        let slot = match found {
            Some(i) => i,
            None => {
                let i = self.entities.len();
                self.entities.push(EntityRows {
                    entity: entity.to_string(),
                    timelines: clock.cells.iter().map(|c| (c.0, c.1)).collect(),
                    times: vec![Vec::new(); clock.cells.len()],
                    components: Vec::new(),
                    rows: 0,
                    instances: 0,
                });
                self.index.entry(entity.to_string()).or_default().push(i);
                i
            }
        };
        let rows = &mut self.entities[slot];
        for (times, cell) in rows.times.iter_mut().zip(&clock.cells) {
            times.push(cell.2);
        }
        RowWriter { rows, max_rows: self.max_rows, buffered: &mut self.buffered }
    }

    /// Component instances waiting to be drained (points, colours, radii..., a strip's
    /// points one by one): what the buffer's memory grows with.
    pub fn buffered(&self) -> usize {
        self.buffered
    }

    /// Every entity's gathered rows as chunks, in the order the entities were first logged;
    /// the buffer is empty afterwards.
    pub fn drain(&mut self) -> Vec<ReadyChunk> {
        self.index.clear();
        self.buffered = 0;
        let mut out = Vec::new();
        for mut rows in self.entities.drain(..) {
            if rows.rows > 0 {
                out.push(take(&mut rows));
            }
        }
        out
    }

    /// Whether no rows are waiting.
    #[cfg(test)]
    fn is_empty(&self) -> bool {
        self.entities.iter().all(|e| e.rows == 0)
    }
}

/// Writer methods for the components kept as one plain `Vec` of values.
macro_rules! plain_values {
    ($($(#[$doc:meta])* $name:ident($item:ty) => $variant:ident;)*) => {
        $(
            $(#[$doc])*
            pub fn $name(&mut self, descriptor: ComponentDescriptor, values: impl IntoIterator<Item = $item>) {
                self.add(descriptor, || Values::$variant(Vec::new()), |v| match v {
                    Values::$variant(all) => extend_count(all, values),
                    _ => 0,
                });
            }
        )*
    };
}

/// Adds one row's components to an entity's rows; [`RowWriter::finish`] ends the row.
pub struct RowWriter<'a> {
    rows: &'a mut EntityRows,
    max_rows: usize,
    buffered: &'a mut usize,
}

impl RowWriter<'_> {
    /// A component logged both ways (a bug in the sink): the row keeps no value for it.
    fn mismatch(&mut self) {
        debug_assert!(false, "an .rrd component was logged both as arrays and as plain values");
    }

    /// Adds this row's instances of `descriptor` with `fill` (which returns their count);
    /// the component is created, with no value in earlier rows, when new.
    fn add(&mut self, descriptor: ComponentDescriptor, new: fn() -> Values, fill: impl FnOnce(&mut Values) -> usize) {
        let row = self.rows.rows;
        let k = match self.rows.components.iter().position(|c| c.descriptor == descriptor) {
            Some(k) => k,
            None => {
                self.rows.components.push(ComponentRows { descriptor, values: new(), lengths: vec![None; row] });
                self.rows.components.len() - 1
            }
        };
        let c = &mut self.rows.components[k];
        if !c.values.same_kind(&new()) || c.lengths.len() > row {
            // Logged both ways, or twice in one row: a bug in the sink.
            self.mismatch();
            return;
        }
        let n = fill(&mut c.values);
        c.lengths.push(Some(n));
        self.count(n);
    }

    /// Counts `n` more instances in the entity's rows and the buffer.
    fn count(&mut self, n: usize) {
        self.rows.instances += n;
        *self.buffered += n;
    }

    /// Line strips, each an iterator of points.
    pub fn strips<S: IntoIterator<Item = [f32; 2]>>(
        &mut self,
        descriptor: ComponentDescriptor,
        strips: impl IntoIterator<Item = S>,
    ) {
        let mut all_points = 0;
        self.add(
            descriptor,
            || Values::Strips(Vec::new(), Vec::new()),
            |v| match v {
                Values::Strips(points, lengths) => {
                    let before = (lengths.len(), points.len());
                    for strip in strips {
                        lengths.push(extend_count(points, strip));
                    }
                    all_points = points.len() - before.1;
                    lengths.len() - before.0
                }
                _ => 0,
            },
        );
        self.count(all_points);
    }

    plain_values! {
        /// Positions (`Points2D`, `Boxes2D` centres).
        positions([f32; 2]) => Positions;
        /// Colours.
        colors(Color) => Colors;
        /// Radii.
        radii(f32) => Radii;
        /// Draw orders (one a row).
        draw_orders(f32) => DrawOrders;
        /// Scalars (`Scalars`).
        scalars(f64) => Scalars;
    }

    /// The draw order (one value).
    pub fn draw_order(&mut self, descriptor: ComponentDescriptor, order: f32) {
        self.draw_orders(descriptor, [order]);
    }

    /// Texts (labels).
    pub fn texts<'s>(&mut self, descriptor: ComponentDescriptor, texts: impl IntoIterator<Item = &'s str>) {
        self.add(
            descriptor,
            || Values::Texts(String::new(), Vec::new()),
            |v| match v {
                Values::Texts(all, lengths) => {
                    let before = lengths.len();
                    for t in texts {
                        all.push_str(t);
                        lengths.push(t.len());
                    }
                    lengths.len() - before
                }
                _ => 0,
            },
        );
    }

    /// Ends the row; returns the entity's chunk when it is full.
    pub fn finish(self) -> Option<ReadyChunk> {
        let rows = self.rows;
        rows.rows += 1;
        for c in &mut rows.components {
            if c.lengths.len() < rows.rows {
                c.lengths.push(None);
            }
        }
        if rows.rows < self.max_rows {
            return None;
        }
        *self.buffered -= std::mem::take(&mut rows.instances);
        Some(take(rows))
    }
}

/// `Vec2D`'s layout (two `f32` in a fixed-size list), without a value per point.
fn vec2_array(points: Vec<[f32; 2]>) -> ArrayRef {
    let flat: Vec<f32> = points.into_iter().flatten().collect();
    let field = Arc::new(Field::new("item", DataType::Float32, false));
    Arc::new(FixedSizeListArray::new(field, 2, Arc::new(Float32Array::from(flat)), None))
}

fn extend_count<T>(all: &mut Vec<T>, items: impl IntoIterator<Item = T>) -> usize {
    let before = all.len();
    all.extend(items);
    all.len() - before
}

/// Turns an entity's rows into a chunk and empties them (the entity keeps its slot).
fn take(rows: &mut EntityRows) -> ReadyChunk {
    let times = rows
        .timelines
        .iter()
        .zip(rows.times.iter_mut())
        .map(|(&(name, kind), values)| {
            let values = std::mem::take(values);
            match kind {
                TimeKind::Sequence => TimeColumn::new_sequence(name, values),
                TimeKind::Duration => TimeColumn::new_duration_nanos(name, values),
            }
        })
        .collect();
    let components = rows
        .components
        .drain(..)
        .filter_map(|c| {
            let values = c.values.into_array()?;
            let data_type = values.data_type().clone();
            let offsets = OffsetBuffer::from_lengths(c.lengths.iter().map(|l| l.unwrap_or(0)));
            let nulls = c
                .lengths
                .iter()
                .any(Option::is_none)
                .then(|| NullBuffer::from(c.lengths.iter().map(Option::is_some).collect::<Vec<bool>>()));
            let field = Arc::new(Field::new_list_field(data_type, true));
            let list_array = ListArray::try_new(field, offsets, values, nulls).ok()?;
            Some(SerializedComponentColumn::new(list_array, c.descriptor))
        })
        .collect();
    rows.rows = 0;
    ReadyChunk { entity: rows.entity.clone(), times, components }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rerun::{Points2D, Scalars};

    #[test]
    fn rows_keep_their_times_lengths_and_missing_components() {
        let mut buf = ColumnBuffer::new(100);
        let mut clock = Clock::default();
        clock.set_sequence("iteration", 1);
        assert!(buf.push("a", &clock, &Points2D::new([[0.0, 0.0], [1.0, 1.0]])).is_none());
        clock.set_sequence("iteration", 2);
        assert!(buf.push("a", &clock, &Points2D::new([[2.0, 2.0]]).with_radii([0.5])).is_none());
        clock.set_duration_secs("time", 1.5);
        assert!(buf.push("s", &clock, &Scalars::single(3.0)).is_none());
        let chunks = buf.drain();
        assert!(buf.is_empty());
        assert_eq!(chunks.len(), 2);
        let a = &chunks[0];
        assert_eq!(a.entity, "a");
        assert_eq!(a.times.len(), 1);
        assert_eq!(a.times[0].times_raw(), &[1, 2]);
        let positions = a.components.iter().find(|c| c.descriptor.component.as_str().ends_with("positions")).unwrap();
        assert_eq!((positions.list_array.value_length(0), positions.list_array.value_length(1)), (2, 1));
        let radii = a.components.iter().find(|c| c.descriptor.component.as_str().ends_with("radii")).unwrap();
        assert!(!radii.list_array.is_valid(0) && radii.list_array.is_valid(1));
        let s = &chunks[1];
        assert_eq!(s.times.len(), 2);
        let time = s.times.iter().find(|t| t.timeline().name().as_str() == "time").unwrap();
        assert_eq!(time.times_raw(), &[1_500_000_000]);
    }

    #[test]
    fn the_buffer_counts_what_waits_in_it() {
        use rerun::LineStrips2D;
        let mut buf = ColumnBuffer::new(2);
        let mut clock = Clock::default();
        clock.set_sequence("iteration", 0);
        let mut row = buf.row("a", &clock);
        row.strips(LineStrips2D::descriptor_strips(), [vec![[0.0, 0.0], [1.0, 1.0]], vec![[2.0, 2.0]; 3]]);
        row.radii(LineStrips2D::descriptor_radii(), [0.5]);
        assert!(row.finish().is_none());
        // Two strips (one instance each) and their five points, and one radius.
        assert_eq!(buf.buffered(), 2 + 5 + 1);
        assert!(buf.push("b", &clock, &Scalars::single(1.0)).is_none());
        let waiting = buf.buffered();
        assert!(waiting > 8);
        // A full entity leaves the buffer with its chunk.
        let mut row = buf.row("a", &clock);
        row.radii(LineStrips2D::descriptor_radii(), [0.5, 0.25]);
        assert!(row.finish().is_some());
        assert_eq!(buf.buffered(), waiting - 8);
        buf.drain();
        assert_eq!(buf.buffered(), 0);
    }

    #[test]
    fn a_full_entity_is_cut_into_a_chunk() {
        let mut buf = ColumnBuffer::new(2);
        let mut clock = Clock::default();
        clock.set_sequence("iteration", 0);
        assert!(buf.push("a", &clock, &Scalars::single(1.0)).is_none());
        let full = buf.push("a", &clock, &Scalars::single(2.0)).unwrap();
        assert_eq!(full.times[0].times_raw().len(), 2);
        assert!(buf.is_empty());
        clock.disable("iteration");
        assert!(buf.push("a", &clock, &Scalars::single(3.0)).is_none());
        let rest = buf.drain();
        assert_eq!(rest.len(), 1);
        assert!(rest[0].times.is_empty());
    }
}
