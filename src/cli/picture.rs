//! `rrtrace render` and `rrtrace animate`: pictures of a recording, headless.

use super::{InputError, EXIT_OK};
use anyhow::Context;
use clap::Args;
use rrtrace::analyze::region::HeatmapKind;
use rrtrace::analyze::Snapshot;
use rrtrace::map::Map;
use rrtrace::read::McapEvents;
use rrtrace::recording::RunHeader;
use rrtrace::render::scene::{draw, Frame, Layers};
use rrtrace::render::{write_picture, GifWriter};
use std::path::{Path, PathBuf};

/// Layer and size options shared by `render` and `animate`.
#[derive(Debug, Args)]
pub struct PictureArgs {
    /// Layers to draw, comma-separated, replacing the default set
    /// `world,tree,rejected,current,path,shortcut,legend`; also `samples` and `voronoi`.
    #[arg(long, value_delimiter = ',')]
    pub layers: Option<Vec<String>>,
    /// Add the Voronoi diagram of the tree's nodes (cells shaded by area).
    #[arg(long)]
    pub voronoi: bool,
    /// Add every sample so far as small dots.
    #[arg(long)]
    pub samples: bool,
    /// Add a heatmap underlay of samples, rejections or nodes.
    #[arg(long, value_enum)]
    pub heatmap: Option<HeatmapKind>,
    /// Width of the world area in pixels (height follows the map's aspect ratio).
    #[arg(long)]
    pub width: Option<u32>,
    /// Margin around the world, pixels.
    #[arg(long, default_value_t = 24)]
    pub margin: u32,
    /// Heatmap cells across the width.
    #[arg(long, default_value_t = 40)]
    pub heatmap_cells: usize,
    /// Draw only this part of the world, `x0,y0,x1,y1` (a zoom; lines keep the width they
    /// have in the whole map's picture).
    #[arg(long, value_name = "X0,Y0,X1,Y1")]
    pub view: Option<String>,
}

impl PictureArgs {
    fn layers(&self) -> Result<Layers, InputError> {
        let mut l = Layers::default();
        if let Some(list) = &self.layers {
            l = Layers {
                world: false,
                tree: false,
                rejected: false,
                samples: false,
                current: false,
                path: false,
                shortcut: false,
                voronoi: false,
                heatmap: None,
                legend: false,
            };
            for name in list {
                match name.trim() {
                    "world" => l.world = true,
                    "tree" => l.tree = true,
                    "rejected" => l.rejected = true,
                    "samples" => l.samples = true,
                    "current" => l.current = true,
                    "path" => l.path = true,
                    "shortcut" => l.shortcut = true,
                    "voronoi" => l.voronoi = true,
                    "legend" => l.legend = true,
                    other => {
                        return Err(InputError(format!(
                            "--layers: unknown layer {other:?} (world, tree, rejected, samples, current, path, shortcut, voronoi, legend)"
                        )))
                    }
                }
            }
        }
        l.voronoi |= self.voronoi;
        l.samples |= self.samples;
        l.heatmap = self.heatmap.or(l.heatmap);
        Ok(l)
    }

    fn frame(&self, default_width: u32) -> Result<Frame, InputError> {
        let width = self.width.unwrap_or(default_width);
        if !(16..=8192).contains(&width) {
            return Err(InputError(format!("--width: {width} pixels is outside 16..8192")));
        }
        if self.margin > 2000 {
            return Err(InputError(format!("--margin: {} pixels is too large", self.margin)));
        }
        let view = match &self.view {
            Some(v) => {
                let r = super::analyze::parse_rect(v).map_err(|e| InputError(e.0.replace("--rect", "--view")))?;
                Some(rrtrace::map::Bounds { min: r.min, max: r.max })
            }
            None => None,
        };
        Ok(Frame { width, margin: self.margin, heatmap_cells: self.heatmap_cells.clamp(1, 1000), view })
    }
}

/// Arguments of `rrtrace render`.
#[derive(Debug, Args)]
#[command(after_help = "Example:\n  rrtrace render recordings/tutorial.mcap --iter 100 --voronoi --out tree.png")]
pub struct RenderArgs {
    /// Recording (`.mcap`).
    pub recording: PathBuf,
    /// Iteration to show (default: the last, with the final and shortcut paths).
    #[arg(long)]
    pub iter: Option<u64>,
    /// Output picture, `.png` or `.svg`.
    #[arg(long)]
    pub out: PathBuf,
    /// Draw the configuration space instead of the workspace: C-obstacles rasterised and the
    /// tree in configuration coordinates (a two-link arm's joint angles; for an SE(2) body, the
    /// slice at `--heading`).
    #[arg(long)]
    pub cspace: bool,
    /// `--cspace` for an SE(2) body: the slice's heading in radians (default: the start's).
    #[arg(long)]
    pub heading: Option<f64>,
    /// Also draw the solution trajectory's speed, acceleration and steering against time to
    /// this picture (`.png` or `.svg`; kinodynamic recordings, which record a trajectory).
    #[arg(long)]
    pub speed_plot: Option<PathBuf>,
    /// Also draw the time-parameterised trajectory's velocity and acceleration of each axis,
    /// each over its limit (so the limits are the lines at -1 and 1), to this picture
    /// (recordings made with `--v-max` and `--a-max`).
    #[arg(long)]
    pub trajectory_plot: Option<PathBuf>,
    #[command(flatten)]
    pub picture: PictureArgs,
}

/// The path's speed (with the car's limits), acceleration and steering angle against time.
fn speed_plot(map: &Map, t: &rrtrace::event::PathTrajectory<Vec<f64>>) -> rrtrace::render::Svg {
    use rrtrace::render::{line_plot, LineSeries};
    let speed: Vec<(f64, f64)> = t.times.iter().zip(&t.states).filter_map(|(&x, q)| Some((x, *q.get(3)?))).collect();
    // Controls are piecewise constant: a step per edge.
    let (mut accel, mut steer, mut t0) = (Vec::new(), Vec::new(), 0.0);
    for (u, d) in t.controls.iter().zip(&t.durations) {
        accel.extend([(t0, u[0]), (t0 + d, u[0])]);
        steer.extend([(t0, u[1]), (t0 + d, u[1])]);
        t0 += d;
    }
    let mut series = vec![
        LineSeries { label: "speed".into(), points: speed },
        LineSeries { label: "accel (control)".into(), points: accel },
        LineSeries { label: "steer, rad (control)".into(), points: steer },
    ];
    if let rrtrace::map::RobotSpec::Car(car) = &map.robot {
        let end = t.times.last().copied().unwrap_or(0.0);
        series.push(LineSeries { label: "v_max".into(), points: vec![(0.0, car.v_max), (end, car.v_max)] });
        series.push(LineSeries { label: "v_min".into(), points: vec![(0.0, car.v_min), (end, car.v_min)] });
    }
    line_plot("The path over time", "time (s)", "value", &series, None)
}

/// Velocity and acceleration of each axis over its limit, against time.
fn trajectory_plot(t: &rrtrace::event::TimedTrajectory<Vec<f64>>) -> rrtrace::render::Svg {
    use rrtrace::render::{line_plot, LineSeries};
    let axes = ["x", "y"];
    let mut series = Vec::new();
    for (name, values, limits) in [("v", &t.velocities, &t.v_max), ("a", &t.accelerations, &t.a_max)] {
        for (i, axis) in axes.iter().enumerate() {
            let Some(&limit) = limits.get(i) else { continue };
            series.push(LineSeries {
                label: format!("{name}{axis} / {limit}"),
                points: t.times.iter().zip(values.iter()).filter_map(|(&x, v)| Some((x, v.get(i)? / limit))).collect(),
            });
        }
    }
    let end = t.duration;
    series
        .push(LineSeries {
            label: "limits ±1".into(), points: vec![(0.0, 1.0), (end, 1.0), (end, -1.0), (0.0, -1.0)]
        });
    let title =
        format!("Timed trajectory: {:.2} s (stopping at every waypoint: {:.2} s)", t.duration, t.stop_and_go_duration);
    line_plot(&title, "time (s)", "fraction of the limit", &series, Some((-1.1, 1.1)))
}

fn embedded_map(header: &RunHeader, recording: &Path) -> anyhow::Result<Map> {
    Ok(Map::parse(&header.map_source, &format!("{} (embedded map.toml)", recording.display()))?)
}

fn caption(h: &RunHeader, snap: &Snapshot) -> String {
    // Lengths as the run measured them (the space's metric: joint space for an arm), else the
    // drawn polyline's.
    let drawn = |p: &[[f64; 2]]| rrtrace::run::polyline_length(p);
    let path_len = snap.path_length.unwrap_or_else(|| drawn(&snap.path));
    let path = if snap.shortcut.len() >= 2 {
        format!(", path {path_len:.2}, shortcut {:.2}", snap.shortcut_length.unwrap_or_else(|| drawn(&snap.shortcut)))
    } else if snap.path.len() >= 2 {
        format!(", path {path_len:.2}")
    } else {
        String::new()
    };
    let mut sampler = match &snap.sampler_cost {
        Some(c) if c.samples > 0 => format!("\n{}", c.summary()),
        _ => String::new(),
    };
    if let Some(f) = &snap.replan_end {
        let stale = snap.replan_cycles.iter().filter(|c| c.stale).count();
        let end = f.arrival.map_or("goal not reached".to_string(), |t| format!("at the goal at {t:.1} s"));
        sampler.push_str(&format!(
            "\nreplanning: {} cycles, {stale} stale, {} new paths, {end}; collisions {} (without replanning {})",
            f.cycles, f.replans, f.collisions, f.baseline_collisions
        ));
    }
    format!(
        "{} on {} · {} seed {}\niteration {} · {} nodes · {} rejected{path}{sampler}",
        h.planner,
        h.map_name,
        h.rng,
        h.seed,
        snap.iteration,
        snap.node_count(),
        snap.rejected.len()
    )
}

/// The edges of a recording made without the certified check that pass through an obstacle,
/// up to iteration `upto` (none for certified recordings: the check is not repeated).
fn tunnels(
    recording: &Path,
    header: &RunHeader,
    map: &Map,
    upto: u64,
) -> anyhow::Result<Vec<rrtrace::analyze::edges::Tunnel>> {
    let checks = rrtrace::run::RecordedChecks::of(header)?;
    if checks.edge_check == Some(rrtrace::scenario::EdgeCheck::Certified) {
        return Ok(Vec::new());
    }
    let scenario =
        rrtrace::scenario::Scenario::new(map, rrtrace::scenario::EdgeCheck::Certified, None, checks.rotation_weight)?;
    let mut reader = McapEvents::open_ahead(recording)?;
    let report =
        rrtrace::analyze::edges::find_tunnels(&scenario, reader.by_ref().take_while(|e| e.iteration() <= upto));
    Ok(report.tunnels)
}

/// Runs `render`.
pub fn run_render(args: &RenderArgs) -> anyhow::Result<u8> {
    let layers = args.picture.layers()?;
    let frame = args.picture.frame(800)?;
    let mut reader = McapEvents::open_ahead(&args.recording)?;
    let header = reader.header().clone();
    let map = embedded_map(&header, &args.recording)?;
    let n = args.iter.unwrap_or(u64::MAX);
    let mut snap = Snapshot::at_in(rrtrace::scenario::View::new(&map.robot), reader.by_ref(), n);
    if args.cspace {
        let spec = rrtrace::run::RunSpec::from_header(&header)?;
        let scenario = super::plan::scenario(&map, &spec)?;
        let heading = args.heading.unwrap_or_else(|| map.start.get(2).copied().unwrap_or(0.0));
        let svg =
            rrtrace::render::cspace::draw_cspace(&scenario, &snap, frame.width, heading, &caption(&header, &snap))
                .map_err(|e| InputError(format!("--cspace: {e}")))?;
        write_picture(&svg, &args.out)?;
        println!(
            "wrote {} (configuration space, iteration {}, {} nodes)",
            args.out.display(),
            snap.iteration,
            snap.node_count()
        );
        return Ok(super::inspect::partial_exit(reader).unwrap_or(EXIT_OK));
    }
    let found = tunnels(&args.recording, &header, &map, snap.iteration)?;
    // The footprint where each tunnelling edge first touches, from the edge's full states.
    for t in &found {
        use rrtrace::analyze::edges::EdgeKind;
        let ends = match t.kind {
            EdgeKind::Shortcut => {
                (snap.shortcut_states.get(t.from as usize).cloned(), snap.shortcut_states.get(t.to as usize).cloned())
            }
            _ => (snap.node_state(t.from).map(<[f64]>::to_vec), snap.node_state(t.to).map(<[f64]>::to_vec)),
        };
        if let (Some(a), Some(b), true) = (ends.0, ends.1, snap.view.has_body()) {
            let pose = snap.view.pose_near(&a, &b, t.crossing);
            snap.collision_poses.push(pose);
        }
    }
    snap.tunnels = found.into_iter().map(|t| (t.segment, t.crossing)).collect();
    if reader.error().is_some() {
        eprintln!("note: drawing what was read before the problem below");
    }
    if args.iter.is_some_and(|n| n > snap.iteration) {
        eprintln!("note: the run ended at iteration {}; drawing that", snap.iteration);
    }
    let svg = draw(&map, &snap, &layers, &frame, &caption(&header, &snap));
    write_picture(&svg, &args.out)?;
    if let Some(out) = &args.speed_plot {
        let Some(t) = &snap.trajectory else {
            return Err(InputError(format!(
                "--speed-plot: {} records no trajectory (only a solved kinodynamic run does)",
                args.recording.display()
            ))
            .into());
        };
        write_picture(&speed_plot(&map, t), out)?;
        println!(
            "wrote {} (speed, acceleration and steering of the path over {} states)",
            out.display(),
            t.states.len()
        );
    }
    if let Some(out) = &args.trajectory_plot {
        let Some(t) = &snap.timed else {
            return Err(InputError(format!(
                "--trajectory-plot: {} records no timed trajectory (plan with --v-max and --a-max)",
                args.recording.display()
            ))
            .into());
        };
        write_picture(&trajectory_plot(t), out)?;
        println!("wrote {} (velocity and acceleration over their limits, {} samples)", out.display(), t.times.len());
    }
    println!(
        "wrote {} ({}x{}, iteration {}, {} nodes)",
        args.out.display(),
        svg.width(),
        svg.height(),
        snap.iteration,
        snap.node_count()
    );
    Ok(super::inspect::partial_exit(reader).unwrap_or(EXIT_OK))
}

/// Arguments of `rrtrace animate`.
#[derive(Debug, Args)]
#[command(after_help = "Example:\n  rrtrace animate recordings/tutorial.mcap --out growth.gif --every 2 --fps 15")]
pub struct AnimateArgs {
    /// Recording (`.mcap`).
    pub recording: PathBuf,
    /// Output GIF.
    #[arg(long)]
    pub out: PathBuf,
    /// One frame every K iterations (default: about 80 frames over the run).
    #[arg(long)]
    pub every: Option<u64>,
    /// Frames per second.
    #[arg(long, default_value_t = 12.0)]
    pub fps: f64,
    /// Seconds the last frame (final and shortcut paths) is held.
    #[arg(long, default_value_t = 2.5)]
    pub hold: f64,
    #[command(flatten)]
    pub picture: PictureArgs,
}

/// Runs `animate`: streams the recording, one frame every K iterations.
pub fn run_animate(args: &AnimateArgs) -> anyhow::Result<u8> {
    if !(args.fps.is_finite() && args.fps > 0.0 && args.fps <= 50.0) {
        return Err(InputError(format!("--fps: {} is outside (0, 50]", args.fps)).into());
    }
    if !(args.hold.is_finite() && args.hold >= 0.0) {
        return Err(InputError(format!("--hold: {} must be a non-negative number of seconds", args.hold)).into());
    }
    if args.every == Some(0) {
        return Err(InputError("--every: must be at least 1".into()).into());
    }
    let layers = args.picture.layers()?;
    let frame = args.picture.frame(480)?;
    // First pass: the last iteration, to space the frames.
    let last = match rrtrace::read::read_summary_record(&args.recording) {
        Some(s) => s.iterations,
        None => McapEvents::open_ahead(&args.recording)?.map(|e| e.iteration()).max().unwrap_or(0),
    };
    let every = args.every.unwrap_or((last / 80).max(1));
    let mut reader = McapEvents::open_ahead(&args.recording)?;
    let header = reader.header().clone();
    let map = embedded_map(&header, &args.recording)?;
    let mut snap = Snapshot::new(rrtrace::scenario::View::new(&map.robot));
    let mut gif: Option<GifWriter> = None;
    let push = |snap: &Snapshot, hold: u16, gif: &mut Option<GifWriter>| -> anyhow::Result<()> {
        let svg = draw(&map, snap, &layers, &frame, &caption(&header, snap));
        if gif.is_none() {
            *gif = Some(GifWriter::create(&args.out, svg.width(), svg.height(), args.fps)?);
        }
        if let Some(g) = gif.as_mut() {
            g.push(&svg, hold)?;
        }
        Ok(())
    };
    for e in reader.by_ref() {
        let it = e.iteration();
        if it != snap.iteration && snap.iteration.is_multiple_of(every) && e.shortcut_step().is_none() {
            push(&snap, 1, &mut gif)?;
        }
        snap.apply(&e);
    }
    let hold = (args.hold * args.fps).round().clamp(1.0, 5000.0) as u16;
    push(&snap, hold, &mut gif)?;
    let Some(g) = gif else { anyhow::bail!("no frames") };
    let frames = g.frames();
    g.finish().with_context(|| format!("finishing {}", args.out.display()))?;
    println!("wrote {} ({frames} frames, one every {every} iterations, {} fps)", args.out.display(), args.fps);
    Ok(super::inspect::partial_exit(reader).unwrap_or(EXIT_OK))
}
