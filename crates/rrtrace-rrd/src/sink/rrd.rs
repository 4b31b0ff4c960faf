//! The Rerun `.rrd` sink: the visual view.
//!
//! Application id `rrtrace`, a recording id derived from the run's inputs, one `iteration`
//! timeline (the wall-clock `log_time` is disabled), the world logged static, the tree in
//! chunk entities (slots and blocks, see [`super::rrd_blocks`]; never one entity per node),
//! the current iteration's sample / nearest / steer / rejected edge under `world/current`, the path,
//! time series under `stats/`, and a default blueprint (2D world + time series + run info).

use super::foxglove::palette;
use super::rrd_blocks::Blocks;
use super::rrd_columns::{Clock, ColumnBuffer, ReadyChunk};
use super::scene::{Chunk, Frame, SceneTracker, Seg, ShortcutView};
use super::{EventSink, RecordingSink, SinkError};
use crate::event::Event;
use crate::event::ShortcutOutcome;
use crate::map::{Map, Obstacle};
use crate::recording::RunHeader;
use crate::space::State;
use rerun::blueprint::{Blueprint, Horizontal, Spatial2DView, TextDocumentView, TimeSeriesView, Vertical};
use rerun::{AsComponents, Color, LineStrips2D, Points2D, RecordingStream, Scalars, SeriesLines, TextDocument};
use std::path::Path;

/// The application id of every recording.
pub const APPLICATION_ID: &str = "rrtrace";
/// The timeline events are logged on.
pub const ITERATION_TIMELINE: &str = "iteration";
/// The timeline of shortcut attempts (after the planner's last iteration).
pub const SHORTCUT_TIMELINE: &str = "shortcut";

fn rgba(c: [f64; 4]) -> Color {
    let b = |x: f64| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    Color::from_unmultiplied_rgba(b(c[0]), b(c[1]), b(c[2]), b(c[3]))
}

fn p32(p: [f64; 2]) -> [f32; 2] {
    [p[0] as f32, p[1] as f32]
}

fn circle_strip(center: [f64; 2], r: f64) -> Vec<[f32; 2]> {
    (0..=64)
        .map(|i| {
            let a = i as f64 / 64.0 * std::f64::consts::TAU;
            p32([center[0] + r * a.cos(), center[1] + r * a.sin()])
        })
        .collect()
}

fn seg_iter(segs: &[Seg]) -> impl Iterator<Item = [[f32; 2]; 2]> + '_ {
    segs.iter().map(|s| [p32(s[0]), p32(s[1])])
}

fn seg_strips(segs: &[Seg]) -> Vec<Vec<[f32; 2]>> {
    segs.iter().map(|s| vec![p32(s[0]), p32(s[1])]).collect()
}

/// Streams events to an `.rrd` file.
pub struct RrdSink {
    path: String,
    rec: RecordingStream,
    tracker: SceneTracker,
    error: Option<SinkError>,
    /// Log the Voronoi diagram of the tree every K iterations (off when `None`).
    voronoi_every: Option<u64>,
    /// The iteration from which the next Voronoi layer is due (the first frame at or after
    /// each multiple of `voronoi_every`: with frames every few iterations, a multiple of
    /// one need not be a multiple of the other).
    voronoi_due: u64,
    /// Whether a rewire has been drawn (from then on the rewire entity is logged every frame).
    rewires_seen: bool,
    /// Node positions, kept only when the Voronoi layer is on.
    sites: Vec<[f64; 2]>,
    bounds: crate::map::Bounds,
    /// The iteration at which the gathered rows are next sent.
    next_send: u64,
    /// Whether the fresh goal-tree entities exist (from then on they are logged with the rest).
    goal_fresh_seen: bool,
    /// The map's obstacles (moving ones are drawn where each replanning cycle saw them).
    obstacles: Vec<Obstacle>,
    /// Collisions logged so far (replanning, without replanning), drawn as they accumulate.
    collisions: [Vec<[f32; 2]>; 2],
    /// The time point rows are logged at.
    clock: Clock,
    /// The tree's chunk entities, grouped into blocks (see [`super::rrd_blocks`]).
    tree_blocks: Blocks,
    /// The rejected edges' chunk entities, likewise.
    rejected_blocks: Blocks,
    /// Whether a goal-tree chunk was drawn (from then on every tree entity has goal parts).
    goal_tree_seen: bool,
    /// Rows gathered per entity, sent as chunks.
    columns: ColumnBuffer,
}

/// Rows per entity chunk (as the SDK's batcher was configured to cut them).
const ROWS_PER_CHUNK: usize = 4096;

/// Iterations between sends of the gathered rows. Each send first waits for the file writer
/// to finish the one before (which it has had these iterations to write), so the writer
/// works while the planner runs, memory holds at most two windows of rows, and a killed run
/// has its scene on disk up to the window before last.
///
/// Long windows matter: each entity's rows in a window become one chunk, and the file
/// writer's cost is mostly per chunk (arrow IPC schema, compression frame, footer entry).
/// The tree's slot entities are reused once per block of 4,096 edges (about 5,800 RRT
/// iterations), so 4,096-iteration windows gave a chunk per slot per block: 7,554 chunks
/// averaging 13 rows at 2*10^5 iterations, against 2,692 with 16,384-iteration windows (the
/// run took 0.55 s instead of 0.95 s).
const SEND_EVERY: u64 = 32_768;

/// Component instances (points, colours, radii...) gathered before the rows go to the SDK
/// early, whatever [`SEND_EVERY`] says: about 64 MB of line points, a cap on a window's
/// memory whatever the planner logs. No run we make reaches it: RRT's windows hold at most
/// about 340,000 instances (10^6 iterations), RRT*'s (whose rewires re-send whole chunks)
/// and Informed RRT*'s about 4.5 million (2*10^5 and 10^5 iterations). A cap at 2 million
/// made RRT*'s `.rrd` 37 % larger at 2*10^5 iterations (more, smaller chunks) for 8 % less
/// peak memory, so it sits above them.
const SEND_AT_INSTANCES: usize = 1 << 23;

impl std::fmt::Debug for RrdSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "RrdSink {{ path: {:?} }}", self.path)
    }
}

/// Chunk batching driven by size only (never by the clock), so the same events always give
/// the same chunks; still flushed often enough that memory stays bounded.
fn deterministic_batching() -> rerun::log::ChunkBatcherConfig {
    rerun::log::ChunkBatcherConfig {
        flush_tick: std::time::Duration::from_secs(10 * 365 * 24 * 3600),
        flush_num_bytes: 1024 * 1024,
        flush_num_rows: 4096,
        ..rerun::log::ChunkBatcherConfig::DEFAULT
    }
}

/// The default layout: the world on the left, time series and run info on the right; for a
/// kinodynamic robot (the car) also the path's speed over its own time.
pub fn default_blueprint(kinodynamic: bool) -> Blueprint {
    if kinodynamic {
        return Blueprint::new(
            Horizontal::new([
                Spatial2DView::new("World").with_origin("/world").into(),
                Vertical::new([
                    TimeSeriesView::new("Tree size and rejections").with_origin("/stats/counts").into(),
                    TimeSeriesView::new("Path length and best cost").with_origin("/stats/cost").into(),
                    TimeSeriesView::new("Path speed over time (timeline path_time)").with_origin("/path").into(),
                    TextDocumentView::new("Run").with_origin("/run").into(),
                ])
                .with_row_shares([0.25, 0.25, 0.25, 0.25])
                .into(),
            ])
            .with_column_shares([0.65, 0.35]),
        );
    }
    Blueprint::new(
        Horizontal::new([
            Spatial2DView::new("World").with_origin("/world").into(),
            Vertical::new([
                TimeSeriesView::new("Tree size and rejections").with_origin("/stats/counts").into(),
                TimeSeriesView::new("Path length and best cost").with_origin("/stats/cost").into(),
                TextDocumentView::new("Run").with_origin("/run").into(),
            ])
            .with_row_shares([0.35, 0.35, 0.3])
            .into(),
        ])
        .with_column_shares([0.65, 0.35]),
    )
}

/// The name Rerun's viewer lists a recording under: `rrt on tutorial, seed 0 (chacha)`.
pub fn recording_name(header: &RunHeader) -> String {
    format!("{} on {}, seed {} ({})", header.planner, header.map_name, header.seed, header.rng)
}

impl RrdSink {
    /// Creates the file and logs the static world and the run description.
    pub fn create(path: impl AsRef<Path>, header: &RunHeader, map: &Map) -> Result<Self, SinkError> {
        let path_str = path.as_ref().display().to_string();
        let rrd_err = |e: &dyn std::fmt::Display| SinkError::Rrd { path: path_str.clone(), message: e.to_string() };
        let rec = rerun::RecordingStreamBuilder::new(APPLICATION_ID)
            .recording_id(header.run_id())
            .with_blueprint(default_blueprint(matches!(map.robot, crate::map::RobotSpec::Car(_))))
            .batcher_config(deterministic_batching())
            .save(path.as_ref())
            .map_err(|e| rrd_err(&e))?;
        rec.set_log_time_enabled(false);
        // The viewer's recording list shows this name (else `<unknown>`); no start time is
        // sent, so the file stays the same for the same inputs.
        rec.send_recording_name(recording_name(header)).map_err(|e| rrd_err(&e))?;
        let mut sink = RrdSink {
            path: path_str,
            rec,
            tracker: SceneTracker::with_view(crate::view::View::new(&map.robot))
                .frame_every(crate::format::default_scene_every(&header.params)),
            error: None,
            voronoi_every: None,
            voronoi_due: 0,
            rewires_seen: false,
            sites: Vec::new(),
            bounds: map.bounds,
            next_send: SEND_EVERY,
            goal_fresh_seen: false,
            obstacles: map.obstacles.clone(),
            collisions: [Vec::new(), Vec::new()],
            clock: Clock::default(),
            tree_blocks: Blocks::new("world/tree"),
            rejected_blocks: Blocks::new("world/rejected"),
            goal_tree_seen: false,
            columns: ColumnBuffer::new(ROWS_PER_CHUNK),
        };
        sink.log_world(map, header);
        // Flush the static data on its own: the batcher orders the chunks of one entity by a
        // randomly keyed hash when rows with different timelines share a flush, and
        // `rerun rrd compare` compares chunks in order.
        let r = sink.rec.flush_blocking();
        sink.check(r);
        if let Some(e) = sink.error.take() {
            return Err(e);
        }
        Ok(sink)
    }

    /// Draws the view every `k` iterations instead of the default
    /// ([`crate::format::default_scene_every`] of the run's parameters: every iteration up to
    /// 10^4 iterations, about 10^4 frames beyond); `None` keeps the default. Each frame holds
    /// what changed since the last (see [`SceneTracker::frame_every`]).
    pub fn with_scene_every(mut self, k: Option<u64>) -> Self {
        if let Some(k) = k {
            self.tracker.set_frame_every(k);
        }
        self
    }

    /// Also logs `world/voronoi`, the Voronoi diagram of the tree's nodes clipped to the bounds,
    /// every `k` iterations (cells coloured by area: darker is larger). Keeps every node's
    /// position in memory (16 bytes a node) while on; `k = 0` turns it off.
    pub fn with_voronoi_every(mut self, k: u64) -> Self {
        self.voronoi_every = (k > 0).then_some(k);
        self.voronoi_due = 0;
        self
    }

    fn log_voronoi(&mut self) {
        let live: Vec<[f64; 2]> = self.sites.iter().copied().filter(|p| !p[0].is_nan()).collect();
        let cells = crate::geometry::cells(&live, &self.bounds);
        let area = (self.bounds.max[0] - self.bounds.min[0]) * (self.bounds.max[1] - self.bounds.min[1]);
        let shares: Vec<f64> = cells.iter().map(|c| crate::geometry::signed_area(c).abs() / area).collect();
        let max = shares.iter().copied().fold(1e-12, f64::max);
        let strips: Vec<Vec<[f32; 2]>> =
            cells.iter().map(|c| c.iter().chain(c.first()).map(|p| p32(*p)).collect()).collect();
        let colors: Vec<Color> = shares.iter().map(|s| rgba([0.5, 0.3, 0.8, 0.2 + 0.8 * (s / max).sqrt()])).collect();
        self.log(
            "world/voronoi",
            &LineStrips2D::new(strips).with_colors(colors).with_radii([0.008]).with_draw_order(10.0),
        );
    }

    fn check<T, E: std::fmt::Display>(&mut self, r: Result<T, E>) {
        if let Err(e) = r {
            if self.error.is_none() {
                self.error = Some(SinkError::Rrd { path: self.path.clone(), message: e.to_string() });
            }
        }
    }

    fn log_static(&mut self, entity: &str, what: &dyn AsComponents) {
        let r = self.rec.log_static(entity, what);
        self.check(r);
    }

    /// Gathers a row for `entity` at the clock's time point (sent as part of a chunk, see
    /// [`super::rrd_columns`]).
    fn log(&mut self, entity: &str, what: &dyn AsComponents) {
        if let Some(chunk) = self.columns.push(entity, &self.clock, what) {
            self.send(chunk);
        }
    }

    /// A `LineStrips2D` row without going through the archetype: strips, one colour per strip
    /// or one for all, radii likewise, a draw order.
    fn log_strips<S: IntoIterator<Item = [f32; 2]>>(
        &mut self,
        entity: &str,
        strips: impl IntoIterator<Item = S>,
        colors: impl IntoIterator<Item = Color>,
        radii: impl IntoIterator<Item = f32>,
        draw_order: f32,
    ) {
        let mut row = self.columns.row(entity, &self.clock);
        row.strips(LineStrips2D::descriptor_strips(), strips);
        row.radii(LineStrips2D::descriptor_radii(), radii);
        row.colors(LineStrips2D::descriptor_colors(), colors);
        row.draw_order(LineStrips2D::descriptor_draw_order(), draw_order);
        if let Some(chunk) = row.finish() {
            self.send(chunk);
        }
    }

    /// A `Points2D` row without going through the archetype (labels only when given).
    fn log_points(
        &mut self,
        entity: &str,
        points: impl IntoIterator<Item = [f32; 2]>,
        colors: impl IntoIterator<Item = Color>,
        radii: impl IntoIterator<Item = f32>,
        labels: Option<&[&str]>,
        draw_order: f32,
    ) {
        let mut row = self.columns.row(entity, &self.clock);
        row.positions(Points2D::descriptor_positions(), points);
        row.radii(Points2D::descriptor_radii(), radii);
        row.colors(Points2D::descriptor_colors(), colors);
        if let Some(labels) = labels {
            row.texts(Points2D::descriptor_labels(), labels.iter().copied());
        }
        row.draw_order(Points2D::descriptor_draw_order(), draw_order);
        if let Some(chunk) = row.finish() {
            self.send(chunk);
        }
    }

    /// A `Scalars` row.
    fn log_scalars(&mut self, entity: &str, values: impl IntoIterator<Item = f64>) {
        let mut row = self.columns.row(entity, &self.clock);
        row.scalars(Scalars::descriptor_scalars(), values);
        if let Some(chunk) = row.finish() {
            self.send(chunk);
        }
    }

    fn send(&mut self, chunk: ReadyChunk) {
        let r = self.rec.send_columns(chunk.entity, chunk.times, chunk.components);
        self.check(r);
    }

    /// Sends every gathered row, then waits for the file writer.
    fn flush(&mut self) {
        for chunk in self.columns.drain() {
            self.send(chunk);
        }
        let r = self.rec.flush_blocking();
        self.check(r);
    }

    fn log_world(&mut self, map: &Map, header: &RunHeader) {
        let b = map.bounds;
        let frame = vec![p32(b.min), p32([b.max[0], b.min[1]]), p32(b.max), p32([b.min[0], b.max[1]]), p32(b.min)];
        self.log_static(
            "world/bounds",
            &LineStrips2D::new([frame]).with_colors([rgba(palette::BOUNDS)]).with_radii([0.015]),
        );
        let mut outlines: Vec<Vec<[f32; 2]>> = Vec::new();
        let (mut disc_centers, mut disc_radii) = (Vec::new(), Vec::new());
        for o in &map.obstacles {
            outlines.push(obstacle_strip(o));
            if let Obstacle::Circle { center, radius } = o {
                disc_centers.push(p32(*center));
                disc_radii.push(*radius as f32);
            }
        }
        self.log_static(
            "world/obstacles/outlines",
            &LineStrips2D::new(outlines)
                .with_colors([rgba(palette::OBSTACLE)])
                .with_radii([0.03])
                .with_draw_order(10.0),
        );
        if !disc_centers.is_empty() {
            let mut fill = palette::OBSTACLE;
            fill[3] = 0.6;
            self.log_static(
                "world/obstacles/discs",
                &Points2D::new(disc_centers).with_radii(disc_radii).with_colors([rgba(fill)]).with_draw_order(5.0),
            );
        }
        let view = crate::view::View::new(&map.robot);
        let (start, goal) = (view.point(&map.start), view.point(&map.goal));
        if view.has_body() {
            let strip = |q: &[f64]| {
                let mut o: Vec<[f32; 2]> = view.outline(q).iter().map(|p| p32(*p)).collect();
                if view.outline_closed() {
                    o.extend(o.first().copied());
                }
                o
            };
            self.log_static(
                "world/robot/start",
                &LineStrips2D::new([strip(&map.start)]).with_colors([rgba(palette::START)]).with_radii([0.025]),
            );
            self.log_static(
                "world/robot/goal",
                &LineStrips2D::new([strip(&map.goal)]).with_colors([rgba(palette::GOAL)]).with_radii([0.025]),
            );
        }
        self.log_static(
            "world/start",
            &Points2D::new([p32(start)])
                .with_radii([0.12])
                .with_colors([rgba(palette::START)])
                .with_labels(["start"])
                .with_draw_order(40.0),
        );
        self.log_static(
            "world/goal",
            &LineStrips2D::new([circle_strip(goal, map.goal_tolerance)])
                .with_colors([rgba(palette::GOAL)])
                .with_radii([0.02])
                .with_labels(["goal"]),
        );
        self.log_static(
            "stats/counts",
            &SeriesLines::new().with_names(["nodes", "rejections", "samples", "skipped"]).with_colors([
                rgba(palette::TREE),
                rgba(palette::REJECTED_NOW),
                rgba(palette::SAMPLE),
                rgba(palette::NEAREST),
            ]),
        );
        self.log_static(
            "stats/cost/path_length",
            &SeriesLines::new().with_names(["path length"]).with_colors([rgba(palette::PATH)]),
        );
        self.log_static(
            "stats/cost/best_cost",
            &SeriesLines::new().with_names(["best cost (RRT*)"]).with_colors([rgba(palette::INFORMED)]),
        );
        self.log_static(
            "stats/cost/shortcut_length",
            &SeriesLines::new().with_names(["shortcut length"]).with_colors([rgba(palette::SHORTCUT)]),
        );
        let params = serde_json::to_string_pretty(&header.params).unwrap_or_default();
        let text = format!(
            "# {} on `{}`\n\n- rng: `{}`, seed: `{}`\n- rrtrace {}\n- map hash `{}`\n\n```json\n{}\n```\n",
            header.planner, header.map_name, header.rng, header.seed, header.rrtrace_version, header.map_hash, params
        );
        self.log_static("run", &TextDocument::from_markdown(text));
    }

    /// Logs a tree chunk's (or the fresh range's) edges and nodes under `id`, and the goal
    /// tree's (bidirectional planners) when `goal_tree`.
    fn log_tree_part(&mut self, id: &str, c: &Chunk, goal_tree: bool) {
        let parts = [
            (palette::TREE, "", &c.segments, &c.points),
            (palette::GOAL_TREE, "goal_", &c.goal_segments, &c.goal_points),
        ];
        for (colour, prefix, segments, points) in parts.into_iter().rev().filter(|p| goal_tree || p.1.is_empty()) {
            self.log_strips(&format!("{id}/{prefix}edges"), seg_iter(segments), [rgba(colour)], [0.012], 20.0);
            self.log_points(
                &format!("{id}/{prefix}nodes"),
                points.iter().map(|p| p32(*p)),
                [rgba(colour)],
                [0.035],
                None,
                21.0,
            );
        }
    }

    /// The iteration's highlights: the sample, the nearest node, the sampler's rejected tries,
    /// contacts, the steer and the rejected edges, and (robots with a body) its outlines.
    fn log_highlights(&mut self, f: &Frame) {
        // The iteration's highlights: two entities, replaced every iteration (empty when unused).
        let mut points: Vec<[f32; 2]> = Vec::new();
        let mut colors: Vec<Color> = Vec::new();
        let mut radii: Vec<f32> = Vec::new();
        let mut labels: Vec<&str> = Vec::new();
        if let Some((p, goal)) = f.sample {
            points.push(p32(p));
            colors.push(rgba(palette::SAMPLE));
            radii.push(0.08);
            labels.push(if goal { "goal sample" } else { "sample" });
        }
        if let Some(p) = f.nearest {
            points.push(p32(p));
            colors.push(rgba(palette::NEAREST));
            radii.push(0.08);
            labels.push("nearest");
        }
        for p in &f.sampler_rejects {
            points.push(p32(*p));
            colors.push(rgba(palette::SAMPLER_REJECT));
            radii.push(0.04);
            labels.push("rejected sampler try");
        }
        for c in f.rejected_now.iter().filter_map(|(_, c)| *c) {
            points.push(p32(c));
            colors.push(rgba(palette::REJECTED_NOW));
            radii.push(0.06);
            labels.push("contact");
        }
        self.log_points("world/current/points", points, colors, radii, Some(&labels), 50.0);
        let mut strips: Vec<Seg> = Vec::new();
        let mut colors: Vec<Color> = Vec::new();
        if let Some(s) = f.steer {
            strips.push(s);
            colors.push(rgba(palette::SAMPLE));
        }
        for (seg, _) in &f.rejected_now {
            strips.push(*seg);
            colors.push(rgba(palette::REJECTED_NOW));
        }
        self.log_strips("world/current/edges", seg_iter(&strips), colors, [0.022], 46.0);
        if self.tracker.view().has_body() {
            let strip = |(o, closed): &(Vec<[f64; 2]>, bool)| {
                let mut s: Vec<[f32; 2]> = o.iter().map(|p| p32(*p)).collect();
                if *closed {
                    s.extend(s.first().copied());
                }
                s
            };
            let colors: Vec<Color> =
                (0..f.robot_now.len()).map(|k| rgba(if k == 0 { palette::NEAREST } else { palette::SAMPLE })).collect();
            self.log(
                "world/robot/current",
                &LineStrips2D::new(f.robot_now.iter().map(strip).collect::<Vec<_>>())
                    .with_colors(colors)
                    .with_radii([0.018])
                    .with_draw_order(48.0),
            );
            if !f.ghosts.is_empty() {
                self.log(
                    "world/robot/ghosts",
                    &LineStrips2D::new(f.ghosts.iter().map(strip).collect::<Vec<_>>())
                        .with_colors([rgba(palette::PATH)])
                        .with_radii([0.015])
                        .with_draw_order(55.0),
                );
            }
        }
    }

    fn log_frame(&mut self, f: &Frame) {
        // The gathered rows go to the SDK every SEND_EVERY iterations (or sooner once
        // SEND_AT_INSTANCES are waiting), after the file writer has written the window
        // before: memory stays bounded by what two windows log.
        if f.iteration >= self.next_send || self.columns.buffered() >= SEND_AT_INSTANCES {
            self.next_send = f.iteration + SEND_EVERY;
            let r = self.rec.flush_blocking();
            self.check(r);
            for chunk in self.columns.drain() {
                self.send(chunk);
            }
        }
        self.clock.set_sequence(ITERATION_TIMELINE, f.iteration as i64);
        let mut draws = Vec::new();
        let tracker = &self.tracker;
        for c in &f.tree {
            self.tree_blocks.update(c, &mut draws, &|k| tracker.build_chunk(k));
        }
        for d in draws.drain(..) {
            self.goal_tree_seen |= !d.chunk.goal_segments.is_empty() || !d.chunk.goal_points.is_empty();
            self.log_tree_part(&d.entity, &d.chunk, self.goal_tree_seen);
        }
        if let Some(c) = &f.fresh {
            // The tree's newest edges, not yet in their chunk's entity (cleared when empty).
            self.goal_fresh_seen |= !c.goal_segments.is_empty() || !c.goal_points.is_empty();
            self.log_tree_part("world/tree/fresh", c, self.goal_fresh_seen);
        }
        if let Some(c) = &f.rejected_fresh {
            self.log_strips("world/rejected/fresh", seg_iter(&c.segments), [rgba(palette::REJECTED)], [0.01], 15.0);
        }
        for c in &f.rejected {
            // Rejected edges are only ever appended: a finished block never changes.
            self.rejected_blocks.update(c, &mut draws, &|_| Chunk::default());
        }
        for d in draws {
            self.log_strips(&d.entity, seg_iter(&d.chunk.segments), [rgba(palette::REJECTED)], [0.01], 15.0);
        }
        self.log_highlights(f);
        if let Some(path) = &f.path {
            self.log(
                "world/path",
                &LineStrips2D::new([path.iter().map(|p| p32(*p)).collect::<Vec<_>>()])
                    .with_colors([rgba(palette::PATH)])
                    .with_radii([0.045])
                    .with_draw_order(60.0),
            );
        }
        let s = f.stats;
        self.log_scalars("stats/counts", [s.nodes as f64, s.rejections as f64, s.samples as f64, s.skipped as f64]);
        if let Some(l) = s.path_length {
            self.log_scalars("stats/cost/path_length", [l]);
        }
        if let Some(c) = s.best_cost {
            self.log_scalars("stats/cost/best_cost", [c]);
        }
        for c in &f.roadmap {
            self.log(
                &format!("world/roadmap/chunk_{:05}", c.index),
                &LineStrips2D::new(seg_strips(&c.segments))
                    .with_colors([rgba(palette::TREE)])
                    .with_radii([0.01])
                    .with_draw_order(19.0),
            );
        }
        for (q, path) in &f.query_paths {
            self.log(
                &format!("world/queries/{q:03}"),
                &LineStrips2D::new([path.iter().map(|p| p32(*p)).collect::<Vec<_>>()])
                    .with_colors([rgba(if *q == 0 { palette::PATH } else { palette::QUERY })])
                    .with_radii([0.035])
                    .with_draw_order(58.0),
            );
        }
        for c in &f.expanded {
            self.log(
                &format!("world/expanded/chunk_{:05}", c.index),
                &rerun::Boxes2D::from_centers_and_sizes(
                    c.points.iter().map(|p| p32(*p)),
                    c.points.iter().map(|_| [c.cell as f32, c.cell as f32]),
                )
                .with_colors([rgba(palette::EXPANDED)])
                .with_draw_order(8.0),
            );
        }
        if let Some(ring) = &f.ellipse {
            self.log(
                "world/informed",
                &LineStrips2D::new([ring.iter().map(|p| p32(*p)).collect::<Vec<_>>()])
                    .with_colors([rgba(palette::INFORMED)])
                    .with_radii([0.02])
                    .with_draw_order(12.0),
            );
        }
        if !f.rewired_now.is_empty() || self.rewires_seen {
            self.rewires_seen = true;
            self.log_strips("world/current/rewired", seg_iter(&f.rewired_now), [rgba(palette::REWIRED)], [0.025], 47.0);
        }
        if let Some(k) = self.voronoi_every.filter(|_| f.iteration >= self.voronoi_due && !self.sites.is_empty()) {
            self.log_voronoi();
            self.voronoi_due = (f.iteration / k + 1) * k;
        }
    }
}

impl RrdSink {
    fn log_shortcut(&mut self, iteration: u64, v: &ShortcutView) {
        self.clock.set_sequence(ITERATION_TIMELINE, iteration as i64);
        self.clock.set_sequence(SHORTCUT_TIMELINE, v.step as i64);
        let path: Vec<[f32; 2]> = v.path.iter().map(|p| p32(*p)).collect();
        self.log(
            "world/shortcut/path",
            &LineStrips2D::new([path]).with_colors([rgba(palette::SHORTCUT)]).with_radii([0.04]).with_draw_order(62.0),
        );
        match v.attempt {
            Some((seg, outcome)) => {
                let (c, label) = match outcome {
                    ShortcutOutcome::Accepted => (palette::PATH, "accepted"),
                    ShortcutOutcome::Adjacent => (palette::ADJACENT, "adjacent"),
                    ShortcutOutcome::Collision => (palette::REJECTED_NOW, "collision"),
                };
                self.log(
                    "world/shortcut/attempt",
                    &LineStrips2D::new(seg_strips(&[seg]))
                        .with_colors([rgba(c)])
                        .with_radii([0.03])
                        .with_labels([label])
                        .with_draw_order(63.0),
                );
            }
            // Same components as above (empty), so every row of the entity has one datatype set.
            None => self.log(
                "world/shortcut/attempt",
                &LineStrips2D::new(Vec::<Vec<[f32; 2]>>::new())
                    .with_colors(Vec::<Color>::new())
                    .with_radii([0.03])
                    .with_labels(Vec::<&str>::new())
                    .with_draw_order(63.0),
            ),
        }
        self.log("stats/cost/shortcut_length", &Scalars::single(v.length));
    }
}

impl RrdSink {
    /// The solution trajectory's speed against its own time (kinodynamic planners): a time
    /// series on the `path_time` timeline, in seconds.
    fn log_path_speed<Q: State>(&mut self, t: &crate::event::PathTrajectory<Q>) {
        for (time, q) in t.times.iter().zip(&t.states) {
            if let Some(&v) = q.coords().get(3) {
                self.clock.set_duration_secs(PATH_TIME_TIMELINE, *time);
                self.log("path/speed", &Scalars::single(v));
            }
        }
        self.clock.disable(PATH_TIME_TIMELINE);
    }
}

impl RrdSink {
    /// The time-parameterised trajectory: its path in the world, and position, velocity and
    /// acceleration of each axis (with the limits) as time series on `path_time`.
    fn log_timed_trajectory<Q: State>(&mut self, t: &crate::event::TimedTrajectory<Q>) {
        let pts: Vec<[f32; 2]> = t
            .positions
            .iter()
            .map(|q| {
                let c = q.coords();
                [c[0] as f32, c.get(1).copied().unwrap_or(0.0) as f32]
            })
            .collect();
        self.log(
            "world/timed_path",
            &rerun::LineStrips2D::new([pts]).with_colors([rgba(palette::TIMED)]).with_radii([0.02]),
        );
        let axes = ["x", "y"];
        for (k, time) in t.times.iter().enumerate() {
            self.clock.set_duration_secs(PATH_TIME_TIMELINE, *time);
            let coords = t.positions[k].coords();
            for (i, axis) in axes.iter().enumerate() {
                if let (Some(p), Some(v), Some(a)) = (coords.get(i), t.velocities[k].get(i), t.accelerations[k].get(i))
                {
                    self.log(&format!("trajectory/position/{axis}"), &Scalars::single(*p));
                    self.log(&format!("trajectory/velocity/{axis}"), &Scalars::single(*v));
                    self.log(&format!("trajectory/acceleration/{axis}"), &Scalars::single(*a));
                }
                if k == 0 || k + 1 == t.times.len() {
                    if let (Some(v), Some(a)) = (t.v_max.get(i), t.a_max.get(i)) {
                        self.log(&format!("trajectory/velocity/limit_{axis}"), &Scalars::single(*v));
                        self.log(&format!("trajectory/acceleration/limit_{axis}"), &Scalars::single(*a));
                    }
                }
            }
        }
        self.clock.disable(PATH_TIME_TIMELINE);
    }
}

/// An obstacle's outline as a line strip (closed for areas).
fn obstacle_strip(o: &Obstacle) -> Vec<[f32; 2]> {
    match o {
        Obstacle::Circle { center, radius } => circle_strip(*center, *radius),
        Obstacle::Rect { min, max } => {
            vec![p32(*min), p32([max[0], min[1]]), p32(*max), p32([min[0], max[1]]), p32(*min)]
        }
        Obstacle::Polygon { points } => {
            let mut s: Vec<[f32; 2]> = points.iter().map(|p| p32(*p)).collect();
            s.extend(points.first().map(|p| p32(*p)));
            s
        }
        Obstacle::Segment { a, b } => vec![p32(*a), p32(*b)],
    }
}

/// The simulated time of `rrtrace replan` (seconds).
pub const TIME_TIMELINE: &str = "time";

impl RrdSink {
    /// `rrtrace replan`'s events on the `time` timeline: the moving obstacles where the cycle
    /// saw them, the robot, its path, the stale contact, the work per cycle, the collisions.
    fn log_replan<Q: State>(&mut self, event: &Event<Q>) {
        let Some(t) = event.replan_time() else { return };
        self.clock.set_duration_secs(TIME_TIMELINE, t);
        let xy = |q: &Q| {
            let c = q.coords();
            [c.first().copied().unwrap_or(0.0) as f32, c.get(1).copied().unwrap_or(0.0) as f32]
        };
        match event {
            Event::ReplanCycle(c) => {
                let strips: Vec<Vec<[f32; 2]>> = c
                    .obstacles
                    .iter()
                    .filter_map(|p| {
                        self.obstacles.get(p.obstacle as usize).map(|o| obstacle_strip(&o.translated(p.offset)))
                    })
                    .collect();
                self.log(
                    "world/replan/moving",
                    &LineStrips2D::new(strips)
                        .with_colors([rgba(palette::MOVING)])
                        .with_radii([0.04])
                        .with_draw_order(12.0),
                );
                self.log(
                    "world/replan/robot",
                    &Points2D::new([xy(&c.robot)])
                        .with_colors([rgba(palette::ROBOT)])
                        .with_radii([0.12])
                        .with_draw_order(20.0),
                );
                let path: Vec<[f32; 2]> = c.path.iter().map(xy).collect();
                self.log(
                    "world/replan/path",
                    &LineStrips2D::new([path])
                        .with_colors([rgba(palette::ROBOT)])
                        .with_radii([0.03])
                        .with_draw_order(15.0),
                );
                let contact: Vec<[f32; 2]> = c.contact.iter().map(|p| p32(*p)).collect();
                self.log(
                    "world/replan/stale_contact",
                    &Points2D::new(contact).with_colors([rgba(palette::REJECTED_NOW)]).with_radii([0.1]),
                );
                self.log("replan/work", &Scalars::single(c.work as f64));
                if let Some(w) = c.scratch_work {
                    self.log("replan/astar_from_scratch", &Scalars::single(w as f64));
                }
                self.log("replan/stale", &Scalars::single(f64::from(u8::from(c.stale))));
            }
            Event::RobotCollided(c) => {
                let k = usize::from(c.baseline);
                self.collisions[k].push(xy(&c.robot));
                let mut color = palette::COLLISION;
                if c.baseline {
                    color[3] = 0.45;
                }
                let entity =
                    if c.baseline { "world/replan/collisions_without_replanning" } else { "world/replan/collisions" };
                let pts = self.collisions[k].clone();
                self.log(
                    entity,
                    &Points2D::new(pts).with_colors([rgba(color)]).with_radii([0.18]).with_draw_order(25.0),
                );
            }
            _ => {}
        }
        self.clock.disable(TIME_TIMELINE);
    }
}

/// The timeline of a kinodynamic solution's own time (seconds along the trajectory).
pub const PATH_TIME_TIMELINE: &str = "path_time";

impl<Q: State> EventSink<Q> for RrdSink {
    /// A write failed: the run stops rather than plan into a dead file.
    fn stop_requested(&self) -> bool {
        self.error.is_some()
    }
    fn record(&mut self, event: &Event<Q>) {
        if event.replan_time().is_some() {
            if let Some(frame) = self.tracker.finish() {
                self.log_frame(&frame);
            }
            self.log_replan(event);
            return;
        }
        if event.shortcut_step().is_some() {
            if let Some(frame) = self.tracker.finish() {
                self.log_frame(&frame);
            }
            if let Some(view) = self.tracker.shortcut(event) {
                self.log_shortcut(event.iteration(), &view);
            }
            if let Event::TimedTrajectory(t) = event {
                self.log_timed_trajectory(t);
            }
            return;
        }
        if let Some(frame) = self.tracker.push(event) {
            self.log_frame(&frame);
        }
        if let Event::PathTrajectory(t) = event {
            self.log_path_speed(t);
        }
        if let (Some(_), Event::NodesPruned(p)) = (self.voronoi_every, event) {
            // Pruned nodes leave the tree: drop them from the diagram (ids keep their slots).
            for &k in &p.nodes {
                if let Some(site) = self.sites.get_mut(k as usize) {
                    *site = [f64::NAN, f64::NAN];
                }
            }
        }
        if let (Some(_), Event::NodeAdded(n)) = (self.voronoi_every, event) {
            let c = n.state.coords();
            let id = n.node as usize;
            let p = [c.first().copied().unwrap_or(0.0), c.get(1).copied().unwrap_or(0.0)];
            if id >= self.sites.len() {
                self.sites.resize(id + 1, p);
            }
            self.sites[id] = p;
        }
    }
}

impl RecordingSink for RrdSink {
    fn finish(mut self) -> Result<(), SinkError> {
        if let Some(frame) = self.tracker.finish() {
            self.log_frame(&frame);
        }
        self.flush();
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        // Dropping the stream closes the file sink (it joins its writer thread).
        drop(self.rec);
        Ok(())
    }
}
