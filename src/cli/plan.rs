//! `rrtrace plan`: run a planner on a map and write recordings.

use super::output::PartialFile;
use super::{InputError, EXIT_INTERRUPTED, EXIT_NO_SOLUTION, EXIT_OK, EXIT_PATH_COLLIDES};
use anyhow::Context;
use clap::Args;
use rrtrace::event::EventKind;
use rrtrace::map::{Endpoints, Map};
use rrtrace::nn::NnKind;
use rrtrace::rng::RngKind;
use rrtrace::run::{execute_in, PlannerKind, RunOutput, RunSpec};
use rrtrace::scenario::{EdgeCheck, Scenario};
use rrtrace::sink::{CountingSink, McapSink, RecordingSink};
use std::path::{Path, PathBuf};

/// `--max-iter` when not given.
pub const DEFAULT_MAX_ITER: u64 = 5000;

/// Planner options shared by `plan` and `bench`.
#[derive(Debug, Args, Clone)]
pub struct PlannerArgs {
    /// Planner.
    #[arg(long, value_enum, default_value = "rrt")]
    pub planner: PlannerKind,
    /// Random source: `chacha` (default) or `python` (CPython's random.Random stream).
    #[arg(long, value_enum, default_value = "chacha")]
    pub rng: RngKind,
    /// Maximum step from the nearest node towards the sample [default: 0.5; for an arm, a
    /// fifth of its joint space's extent, 0.2 * pi * sqrt(joints) without joint limits].
    #[arg(long)]
    pub step: Option<f64>,
    /// Probability of sampling the goal.
    #[arg(long, default_value_t = 0.05)]
    pub goal_bias: f64,
    /// Goal tolerance (default: the map's `goal_tolerance`, else 0.5).
    #[arg(long)]
    pub goal_tol: Option<f64>,
    /// Iteration budget [default: 5000; grid A*: at least the grid's cell count, so a
    /// reachable goal is always found].
    #[arg(long)]
    pub max_iter: Option<u64>,
    /// Wall-clock budget in seconds (the stopping point then depends on the machine).
    #[arg(long)]
    pub time_limit: Option<f64>,
    /// Keep growing the tree until the budget even after the goal is reached.
    #[arg(long, overrides_with = "no_explore")]
    pub explore: bool,
    /// Stop at the first solution (the default; as recorded command lines write it).
    #[arg(long, hide = true)]
    pub no_explore: bool,
    /// Where samples come from: `uniform`, or for narrow passages `bridge` (two points in
    /// collision a Gaussian distance apart, their free midpoint) or `gaussian` (one point in
    /// collision, one free: the free one).
    #[arg(long, value_enum, default_value = "uniform")]
    pub sampler: SamplerArg,
    /// `--sampler bridge|gaussian`: standard deviation of the pair's distance, in the space's
    /// metric; a bridge must straddle the passage, so it should exceed the passage's width
    /// [default: twice --step].
    #[arg(long)]
    pub sampler_sigma: Option<f64>,
    /// `--sampler bridge|gaussian`: the fraction of samples drawn that way (the rest uniform).
    #[arg(long, default_value_t = 0.5)]
    pub sampler_mix: f64,
    /// Nearest-neighbour index (both give identical runs).
    #[arg(long, value_enum, default_value = "kd-tree")]
    pub nn: NnKind,
    /// Random shortcutting attempts on the found path (0 disables).
    #[arg(long, default_value_t = 200)]
    pub shortcut: u32,
    /// Seed of the shortcut attempts (default: 0 with `--rng python`, as the tutorial's
    /// `shortcut(path, seed=0)`; derived from `--seed` with `--rng chacha`).
    #[arg(long)]
    pub shortcut_seed: Option<u64>,
    /// RRT*: near-set constant gamma (radius min(gamma (log n / n)^(1/d), 2 step)).
    #[arg(long, default_value_t = 6.0)]
    pub gamma: f64,
    /// RRT*: do not propagate cost changes to descendants after a rewire (the bug the
    /// tutorial warns about, for teaching: their recorded costs go stale).
    #[arg(long, overrides_with = "propagate")]
    pub no_propagate: bool,
    /// RRT*: the near-set radius never exceeds this many steps (the tutorial caps it at 2 steps).
    #[arg(long, default_value_t = 2.0)]
    pub radius_cap: f64,
    /// RRT*: propagate cost changes after a rewire (the default; as recorded command lines write it).
    #[arg(long, hide = true)]
    pub propagate: bool,
    /// Grid A*: cell size in world units (`--max-iter` bounds the expansions) [default: the
    /// map's `[grid]` cell size, else 0.1].
    #[arg(long)]
    pub resolution: Option<f64>,
    /// PRM: milestones in the roadmap (`--max-iter` bounds the draws).
    #[arg(long, default_value_t = 500)]
    pub prm_nodes: u64,
    /// PRM: each milestone connects to this many nearest ones.
    #[arg(long, default_value_t = 10)]
    pub k: u32,
    /// PRM: connect each milestone to every one within this distance instead of the k nearest.
    #[arg(long)]
    pub prm_radius: Option<f64>,
    /// How edges are checked: `certified` never accepts an edge through an obstacle;
    /// `discrete` checks states every `--edge-resolution` (can tunnel through thin walls);
    /// `derived` picks the resolution from the map's smallest obstacle feature.
    #[arg(long, value_enum, default_value = "certified")]
    pub edge_check: EdgeCheck,
    /// `--edge-check discrete`: distance between checked states, in the space's metric.
    #[arg(long)]
    pub edge_resolution: Option<f64>,
    /// SE(2) robots: workspace length one radian of turning counts as in the metric
    /// (default: the footprint's radius, the farthest any vertex is from the reference point).
    #[arg(long)]
    pub rotation_weight: Option<f64>,
    /// Car (kino-rrt): the metric nearest neighbours are chosen by (default: reeds-shepp for
    /// a car that reverses, dubins for one that does not).
    #[arg(long, value_enum)]
    pub metric: Option<rrtrace::space::CarMetric>,
    /// Car (kino-rrt): seconds each candidate control is simulated for.
    #[arg(long, default_value_t = 1.0)]
    pub duration: f64,
    /// Car (kino-rrt): random candidate controls per steer (the one ending nearest the sample wins).
    #[arg(long, default_value_t = 8)]
    pub controls: u32,
    /// Car (kino-rrt): `random` (`--controls` of them) or `fixed` (the nine of
    /// {-max_accel, 0, max_accel} x {-max_steer, 0, max_steer}).
    #[arg(long, value_enum, default_value = "random")]
    pub control_set: ControlSetArg,
    /// Smooth and time-parameterise the solution (after shortcutting): velocity limit of each
    /// axis (`V` for all, or `VX,VY`); needs `--a-max`. Point and disk robots.
    #[arg(long, value_name = "V[,V]")]
    pub v_max: Option<super::plan::Configuration>,
    /// Acceleration limit of each axis (`A` or `AX,AY`), with `--v-max`.
    #[arg(long, value_name = "A[,A]")]
    pub a_max: Option<super::plan::Configuration>,
    /// Sampling interval of the time-parameterised trajectory, seconds.
    #[arg(long, default_value_t = rrtrace::run::DEFAULT_TRAJECTORY_DT)]
    pub trajectory_dt: f64,
    /// Car (kino-rrt): nodes nearest the sample that metric regret compares the chosen one with (0: off).
    #[arg(long, default_value_t = 16)]
    pub regret_nodes: u32,
}

/// `--sampler`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SamplerArg {
    /// Uniform over the space.
    Uniform,
    /// The bridge test.
    Bridge,
    /// Gaussian obstacle-biased sampling.
    Gaussian,
}

/// `--control-set`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ControlSetArg {
    /// `--controls K` random controls per steer.
    Random,
    /// The nine extreme and zero controls.
    Fixed,
}

impl PlannerArgs {
    /// The run these options describe on `map` with `seed`; errors name the option.
    pub fn spec(&self, map: &Map, seed: u64) -> Result<RunSpec, InputError> {
        use rrtrace::run::{
            ConnectParams, ControlSetKind, GridSpec, KinoSpec, NarrowSampling, PlannerSpec, RoadmapParams, SamplerSpec,
            StarParams, TreeParams,
        };
        let resolution = self.resolution.unwrap_or_else(|| map.grid.as_ref().map_or(0.1, |g| g.resolution));
        let max_iter = self.max_iter.unwrap_or_else(|| {
            let size = map.bounds.size();
            let cells = (size[0] / resolution).ceil() * (size[1] / resolution).ceil();
            match self.planner {
                // Bounded: an absurd resolution is refused by the parameter check, not here.
                PlannerKind::Astar if cells.is_finite() => (cells.min(2.0e7) as u64).max(DEFAULT_MAX_ITER),
                _ => DEFAULT_MAX_ITER,
            }
        });
        let step = self.step.unwrap_or_else(|| rrtrace::run::default_step(map));
        let (goal_bias, explore) = (self.goal_bias, self.explore && !self.no_explore);
        let star = StarParams {
            step,
            goal_bias,
            gamma: self.gamma,
            propagate: !self.no_propagate,
            radius_cap: self.radius_cap,
        };
        let roadmap = RoadmapParams { prm_nodes: self.prm_nodes, k: self.k, prm_radius: self.prm_radius };
        let planner = match self.planner {
            PlannerKind::Rrt => PlannerSpec::Rrt(TreeParams { step, goal_bias, explore }),
            PlannerKind::LazyRrt => PlannerSpec::LazyRrt(TreeParams { step, goal_bias, explore }),
            PlannerKind::RrtConnect => PlannerSpec::RrtConnect(ConnectParams { step, goal_bias }),
            PlannerKind::RrtStar => PlannerSpec::RrtStar(star),
            PlannerKind::InformedRrtStar => PlannerSpec::InformedRrtStar(star),
            PlannerKind::Astar => PlannerSpec::Astar(GridSpec { resolution }),
            PlannerKind::Prm => PlannerSpec::Prm(roadmap),
            PlannerKind::LazyPrm => PlannerSpec::LazyPrm(roadmap),
            PlannerKind::KinoRrt => PlannerSpec::KinoRrt(KinoSpec {
                goal_bias,
                duration: self.duration,
                controls: self.controls,
                control_set: match self.control_set {
                    ControlSetArg::Random => ControlSetKind::Random,
                    ControlSetArg::Fixed => ControlSetKind::Fixed,
                },
                regret_nodes: self.regret_nodes,
                metric: self.metric,
            }),
        };
        let narrow =
            NarrowSampling { sampler_sigma: self.sampler_sigma.unwrap_or(2.0 * step), sampler_mix: self.sampler_mix };
        match (&self.v_max, &self.a_max) {
            (Some(_), None) => return Err(InputError("--v-max: needs --a-max too".into())),
            (None, Some(_)) => return Err(InputError("--a-max: needs --v-max too".into())),
            _ => {}
        }
        let spec = RunSpec {
            planner,
            rng: self.rng,
            seed,
            goal_tol: self.goal_tol.unwrap_or(map.goal_tolerance),
            max_iter,
            time_limit: self.time_limit,
            nn: self.nn,
            sampler: match self.sampler {
                SamplerArg::Uniform => SamplerSpec::Uniform,
                SamplerArg::Bridge => SamplerSpec::Bridge(narrow),
                SamplerArg::Gaussian => SamplerSpec::Gaussian(narrow),
            },
            shortcut: self.shortcut,
            shortcut_seed: self.shortcut_seed,
            edge_check: self.edge_check,
            edge_resolution: self.edge_resolution,
            rotation_weight: self.rotation_weight,
            v_max: self.v_max.as_ref().map(|v| v.0.clone()),
            a_max: self.a_max.as_ref().map(|a| a.0.clone()),
            trajectory_dt: self.trajectory_dt,
            replan: None,
        };
        spec.validate().map_err(|e| InputError(format!("--{}: {}", e.name.replace('_', "-"), e.message)))?;
        Ok(spec)
    }
}

/// Loads a map and checks that its configurations (start, goal, queries) are free for its robot.
pub fn load_map(path: &Path) -> anyhow::Result<Map> {
    checked(Map::load(path)?)
}

/// [`load_map`] with the start and goal replaced (`--start`, `--goal`).
pub fn load_map_with(path: &Path, endpoints: &Endpoints) -> anyhow::Result<Map> {
    checked(Map::load_with(path, endpoints)?)
}

/// A configuration on the command line: comma-separated numbers (`X,Y`, `X,Y,THETA`, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct Configuration(pub Vec<f64>);

impl std::str::FromStr for Configuration {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let q = s
            .split(',')
            .map(|c| c.trim().parse::<f64>().map_err(|_| format!("`{}` is not a number", c.trim())))
            .collect::<Result<Vec<f64>, String>>()?;
        if let Some(bad) = q.iter().find(|c| !c.is_finite()) {
            return Err(format!("coordinates must be finite numbers, got {bad}"));
        }
        Ok(Configuration(q))
    }
}

/// `--start` and `--goal` of `plan` and `check`.
#[derive(Debug, Args, Clone, Default)]
pub struct EndpointArgs {
    /// Start configuration in world coordinates, comma-separated (`X,Y`; `X,Y,THETA` for a
    /// polygon robot, ...): replaces the map's. A ROS or MovingAI map needs it.
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true)]
    pub start: Option<Configuration>,
    /// Goal configuration, as `--start`.
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true)]
    pub goal: Option<Configuration>,
}

impl EndpointArgs {
    /// The endpoints to load a map with.
    pub fn endpoints(&self) -> Endpoints {
        Endpoints { start: self.start.as_ref().map(|c| c.0.clone()), goal: self.goal.as_ref().map(|c| c.0.clone()) }
    }

    /// The options as command-line words (for a recording's command line).
    pub fn words(&self) -> Vec<String> {
        let list = |q: &Configuration| q.0.iter().map(|c| format!("{c:?}")).collect::<Vec<_>>().join(",");
        let mut out = Vec::new();
        for (name, q) in [("--start", &self.start), ("--goal", &self.goal)] {
            if let Some(q) = q {
                out.push(name.to_string());
                out.push(list(q));
            }
        }
        out
    }
}

/// `plan --spec PATH`: the map, the command line to record (a recording repeated on its own
/// map records its own, so the new file is the same bytes), and the spec, from a spec file
/// (with `--map`; keys it leaves out take `plan`'s defaults for its planner on that map) or
/// a recording (its embedded map unless `--map` is given). Planner flags beside `--spec` are
/// refused: the spec holds every parameter.
fn spec_from(path: &Path, args: &PlanArgs) -> anyhow::Result<(Map, Option<Vec<String>>, RunSpec)> {
    #[derive(clap::Parser, Debug)]
    struct Defaults {
        #[command(flatten)]
        planner: PlannerArgs,
    }
    let mut defaults = <Defaults as clap::Parser>::parse_from(["rrtrace"]).planner;
    if format!("{:?}", args.planner) != format!("{defaults:?}") {
        return Err(InputError(
            "--spec: takes no planner flags (the spec holds every parameter: edit it instead)".into(),
        )
        .into());
    }
    let shown = path.display().to_string();
    // A recording by its magic bytes: only the first five are read (a recording can be large).
    let is_recording = {
        use std::io::Read;
        let mut magic = [0u8; 5];
        std::fs::File::open(path).and_then(|mut f| f.read_exact(&mut magic)).is_ok() && &magic == b"\x89MCAP"
    };
    let bad = |e: rrtrace::planner::ParamError| InputError(format!("{shown}: parameter `{}`: {}", e.name, e.message));
    let map_given = || -> anyhow::Result<Map> {
        let m = args
            .map
            .as_ref()
            .ok_or_else(|| InputError(format!("--map: a spec file ({shown}) needs the map it runs on")))?;
        load_map_with(m, &args.endpoints.endpoints())
    };
    let (map, command_line, spec) = if is_recording {
        let header = rrtrace::read::McapEvents::open(path)?.header().clone();
        let spec = RunSpec::from_header(&header).map_err(bad)?;
        match &args.map {
            Some(_) => (map_given()?, None, spec),
            None => (
                load_map_text(&header.map_source, &format!("{shown} (embedded map.toml)"))?,
                Some(header.command_line),
                spec,
            ),
        }
    } else {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading spec file {shown}"))?;
        let mut value: serde_json::Value = if path.extension().is_some_and(|e| e == "json") {
            serde_json::from_str(&text).map_err(|e| InputError(format!("{shown}: not JSON: {e}")))?
        } else {
            let t: toml::Value = toml::from_str(&text).map_err(|e| InputError(format!("{shown}: not TOML: {e}")))?;
            serde_json::to_value(t).map_err(|e| InputError(format!("{shown}: {e}")))?
        };
        let map = map_given()?;
        let Some(given) = value.as_object_mut() else {
            return Err(InputError(format!("{shown}: must be a table of parameters")).into());
        };
        let planner = given.get("planner").and_then(|p| p.as_str()).unwrap_or("rrt");
        defaults.planner = PlannerKind::from_name(planner)
            .ok_or_else(|| InputError(format!("{shown}: parameter `planner`: unknown planner {planner:?}")))?;
        let mut merged = serde_json::to_value(defaults.spec(&map, 0)?).unwrap_or_default();
        if let Some(m) = merged.as_object_mut() {
            if given.contains_key("sampler") {
                m.remove("sampler_sigma");
                m.remove("sampler_mix");
            }
            for (k, v) in given.iter() {
                // TOML has no null: `"none"` unsets an option.
                let v = if v.as_str() == Some("none") { serde_json::Value::Null } else { v.clone() };
                m.insert(k.clone(), v);
            }
        }
        (map, None, RunSpec::from_json(&merged).map_err(bad)?)
    };
    spec.validate().map_err(bad)?;
    Ok((map, command_line, spec))
}

/// Parses map text (e.g. embedded in a recording) and checks it as [`load_map`] does.
pub fn load_map_text(text: &str, origin: &str) -> anyhow::Result<Map> {
    checked(Map::parse(text, origin)?)
}

fn checked(map: Map) -> anyhow::Result<Map> {
    Scenario::certified(&map)?;
    Ok(map)
}

/// The scenario `spec` plans in on `map`; option errors name the option.
pub fn scenario<'m>(map: &'m Map, spec: &RunSpec) -> anyhow::Result<Scenario<'m>> {
    spec.scenario(map).map_err(|e| match e {
        rrtrace::scenario::ScenarioError::Param(p) => {
            InputError(format!("--{}: {}", p.name.replace('_', "-"), p.message)).into()
        }
        other => anyhow::Error::from(other),
    })
}

/// Arguments of `rrtrace plan`.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  rrtrace plan --map maps/tutorial.toml --seed 0 --mcap out/tutorial.mcap --rrd out/tutorial.rrd\n  rrtrace plan --map maps/tutorial.toml --rng python --seed 17 --json\n  rrtrace plan --map maps/corridor.toml --max-iter 20000 --explore --json"
)]
pub struct PlanArgs {
    /// Map file: rrtrace TOML, a ROS map_server `.yaml` or a MovingAI `.map` (these two need
    /// `--start` and `--goal`). With `--spec RECORDING`: the recording's embedded map if not given.
    #[arg(long, required_unless_present = "spec")]
    pub map: Option<PathBuf>,
    #[command(flatten)]
    pub endpoints: EndpointArgs,
    /// Random seed (logged in every recording).
    #[arg(long, default_value_t = 0, conflicts_with = "spec")]
    pub seed: u64,
    /// Repeat a run from its spec instead of planner flags: a spec file (TOML, or JSON by its
    /// `.json` extension, with the keys a recording's `params` has) or a recording (`.mcap`:
    /// its header's parameters, and its embedded map unless `--map` is given).
    #[arg(long, value_name = "FILE|RECORDING")]
    pub spec: Option<PathBuf>,
    #[command(flatten)]
    pub planner: PlannerArgs,
    #[command(flatten)]
    pub recording: RecordingArgs,
    /// Also log the Voronoi diagram of the tree into the .rrd every K iterations.
    #[arg(long, value_name = "K")]
    pub rrd_voronoi_every: Option<u64>,
    /// Print one JSON object on stdout instead of a summary.
    #[arg(long)]
    pub json: bool,
}

/// Runs `plan`; returns the exit code (0 solved, 3 no solution, 4 the path collides under the
/// certified check).
pub fn run(args: &PlanArgs) -> anyhow::Result<u8> {
    let (map, command_line, spec) = match &args.spec {
        Some(path) => spec_from(path, args)?,
        None => {
            let path = args.map.as_ref().ok_or_else(|| InputError("--map: required".into()))?;
            let map = load_map_with(path, &args.endpoints.endpoints())?;
            let spec = args.planner.spec(&map, args.seed)?;
            (map, None, spec)
        }
    };
    if args.spec.is_none() {
        warn_unread_flags(&map, &spec, std::env::args().skip(1));
    }
    let scenario = scenario(&map, &spec)?;
    // Refused before any file is created (grid A* for an arm: the cell count).
    rrtrace::run::check_supported(&scenario, &spec)
        .map_err(|e| InputError(format!("--{}: {}", e.name.replace('_', "-"), e.message)))?;
    let command_line = command_line.unwrap_or_else(|| {
        let map_arg = args.map.as_ref().map_or(String::new(), |m| m.display().to_string());
        let mut c = spec.command_line(&map_arg);
        c.extend(args.endpoints.words());
        c
    });
    let header = spec.header(&scenario, command_line);
    let files = args.recording.create(&header, &map, args.rrd_voronoi_every.unwrap_or(0))?;
    let mut counts = CountingSink::default();
    let mut sink = (files.sinks, &mut counts);
    let output = execute_in(&scenario, &spec, &mut sink)?;
    let (sinks, _) = sink;
    Recordings::finish(sinks, &files.files)?;
    report(args, &spec, &output, &counts, scenario.derived_edge_step())?;
    if output.result.interrupted {
        eprintln!(
            "interrupted at iteration {}: the recordings are complete up to there (outcome `interrupted`)",
            output.result.iterations
        );
        return Ok(EXIT_INTERRUPTED);
    }
    Ok(if output.path_collides() {
        EXIT_PATH_COLLIDES
    } else if output.result.path().is_some() {
        EXIT_OK
    } else {
        EXIT_NO_SOLUTION
    })
}

/// The planner flags among `argv` that this run does not read (a parameter of another planner,
/// or of a sampler not chosen): one warning each, naming who reads it. The run goes ahead.
pub fn warn_unread_flags(map: &Map, spec: &RunSpec, argv: impl IntoIterator<Item = String>) -> Vec<String> {
    let keys_of =
        |s: &RunSpec| -> Vec<String> { s.to_json().as_object().map_or(Vec::new(), |o| o.keys().cloned().collect()) };
    let mine = keys_of(spec);
    let known = rrtrace_plan::spec::known_keys();
    let mut warned = Vec::new();
    for arg in argv {
        let Some(flag) = arg.strip_prefix("--") else { continue };
        let key = flag.split('=').next().unwrap_or(flag).replace('-', "_");
        if !known.contains(&key.as_str()) || mine.contains(&key) || warned.contains(&key) {
            continue;
        }
        let readers: Vec<&str> = PlannerKind::EVERY
            .iter()
            .filter(|&&k| keys_of(&RunSpec::for_planner(map, k)).contains(&key))
            .map(|k| k.name())
            .collect();
        let who = if readers.is_empty() {
            "a narrow-passage sampler reads it (--sampler bridge or gaussian)".to_string()
        } else {
            format!("read by --planner {}", readers.join(", "))
        };
        eprintln!("warning: --{} has no effect with --planner {}: {who}", key.replace('_', "-"), spec.kind().name());
        warned.push(key);
    }
    warned
}

/// How an MCAP log is written (`plan`, `replan`, `convert`, `record`).
#[derive(Debug, Args, Clone)]
pub struct McapFormatArgs {
    /// Message encoding of the MCAP log: protobuf (compact; Foxglove and the mcap tools decode
    /// it from the schemas in the file) or json (readable with a text tool).
    #[arg(long, value_name = "ENCODING", default_value_t = rrtrace::format::MessageEncoding::Protobuf)]
    pub mcap_encoding: rrtrace::format::MessageEncoding,
    /// How the MCAP log lays out events: batched (one `/planner/events` message per scene
    /// frame) or per-kind (one `/planner/<kind>` topic per event kind, as format 3 did).
    #[arg(long, value_name = "LAYOUT", default_value_t = rrtrace::format::McapLayout::Batched)]
    pub mcap_layout: rrtrace::format::McapLayout,
    /// Draw the views (the MCAP log's `/scene` and stats, the .rrd) every N iterations
    /// (default: every ceil(max_iter / 10000), so at most about 10^4 frames).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub scene_every: Option<u64>,
}

impl McapFormatArgs {
    /// The MCAP options these flags ask for.
    pub fn mcap_options(&self) -> rrtrace::sink::McapOptions {
        rrtrace::sink::McapOptions {
            encoding: self.mcap_encoding,
            layout: self.mcap_layout,
            scene_every: self.scene_every,
        }
    }
}

/// Where a run's recordings go (`plan`, `replan`).
#[derive(Debug, Args, Clone)]
pub struct RecordingArgs {
    /// Write the canonical MCAP log here.
    #[arg(long)]
    pub mcap: Option<PathBuf>,
    #[command(flatten)]
    pub format: McapFormatArgs,
    /// Write the Rerun .rrd view here.
    #[arg(long)]
    pub rrd: Option<PathBuf>,
}

impl RecordingArgs {
    /// Creates the files asked for (the `.rrd` with the Voronoi layer every `voronoi_every`
    /// iterations, 0: off).
    pub fn create(
        &self,
        header: &rrtrace::recording::RunHeader,
        map: &Map,
        voronoi_every: u64,
    ) -> anyhow::Result<Recordings> {
        Recordings::create(
            self.mcap.as_deref(),
            self.rrd.as_deref(),
            header,
            map,
            self.format.mcap_options(),
            voronoi_every,
        )
    }

    /// The files asked for, as given.
    pub fn files(&self) -> Vec<String> {
        [&self.mcap, &self.rrd].into_iter().flatten().map(|p| p.display().to_string()).collect()
    }
}

#[cfg(feature = "rrd")]
type RrdFileSink = rrtrace::sink::RrdSink;
#[cfg(not(feature = "rrd"))]
type RrdFileSink = McapSink;

/// A run's recording files, each written as NAME.partial and renamed once complete (a file
/// under its own name is always a finished recording), and the sinks writing them.
pub struct Recordings {
    /// The MCAP and `.rrd` sinks (each when asked for).
    pub sinks: (Option<McapSink>, Option<RrdFileSink>),
    /// Their files.
    pub files: [Option<PartialFile>; 2],
}

impl Recordings {
    /// Creates the files asked for.
    pub fn create(
        mcap: Option<&Path>,
        rrd: Option<&Path>,
        header: &rrtrace::recording::RunHeader,
        map: &Map,
        options: rrtrace::sink::McapOptions,
        voronoi_every: u64,
    ) -> anyhow::Result<Recordings> {
        let mcap_file = mcap.map(PartialFile::new).transpose()?;
        let rrd_file = rrd.map(PartialFile::new).transpose()?;
        let mcap = match &mcap_file {
            Some(f) => {
                Some(McapSink::create_with(&f.partial, header, map, options).context("cannot create the recording")?)
            }
            None => None,
        };
        #[cfg(feature = "rrd")]
        let rrd = match &rrd_file {
            Some(f) => Some(
                rrtrace::sink::RrdSink::create(&f.partial, header, map)
                    .context("cannot create the recording")?
                    .with_scene_every(options.scene_every)
                    .with_voronoi_every(voronoi_every),
            ),
            None => None,
        };
        #[cfg(not(feature = "rrd"))]
        let rrd: Option<McapSink> = match &rrd_file {
            Some(_) => {
                let _ = voronoi_every;
                return Err(InputError(
                    "--rrd: this build has no .rrd support (built without the `rrd` feature)".into(),
                )
                .into());
            }
            None => None,
        };
        Ok(Recordings { sinks: (mcap, rrd), files: [mcap_file, rrd_file] })
    }

    /// Finishes both files (both are finished, or fail, before either error is reported) and
    /// gives them their names.
    pub fn finish(
        sinks: (Option<McapSink>, Option<RrdFileSink>),
        files: &[Option<PartialFile>; 2],
    ) -> anyhow::Result<()> {
        let (mcap, rrd) = sinks;
        let mcap_done =
            mcap.map(|s| s.finish().context("finishing the MCAP recording (what was written stays readable)"));
        let rrd_done = rrd.map(|s| s.finish().context("finishing the .rrd recording"));
        for (done, file) in [(mcap_done, &files[0]), (rrd_done, &files[1])] {
            if let (Some(done), Some(file)) = (done, file) {
                done?;
                file.commit()?;
            }
        }
        Ok(())
    }
}

/// Prints the run's outcome, paths and counts (`derived_step`: the step a derived edge check
/// chose, printed beside the seed).
fn report(
    args: &PlanArgs,
    spec: &RunSpec,
    out: &RunOutput,
    counts: &CountingSink,
    derived_step: Option<f64>,
) -> anyhow::Result<()> {
    let result = &out.result;
    let path = result.path();
    let files = args.recording.files();
    let name = spec.kind().name();
    if args.json {
        let events: serde_json::Map<String, serde_json::Value> =
            EventKind::ALL.iter().map(|k| (k.name().to_string(), serde_json::json!(counts.get(*k)))).collect();
        let json = serde_json::json!({
            "planner": name,
            "map": args.map.as_ref().or(args.spec.as_ref()).map(|p| p.display().to_string()),
            "seed": spec.seed,
            "rng": spec.rng.name(),
            "solved": out.solved(),
            "outcome": out.outcome_name(),
            "min_clearance": out.min_clearance,
            "path_checks": out.certified.iter().map(|c| serde_json::json!({
                "path": c.path, "query": c.query, "segments": c.segments,
                "colliding": c.colliding, "min_clearance": c.min_clearance,
            })).collect::<Vec<_>>(),
            "iterations": result.iterations,
            "nodes": result.nodes,
            "path": path,
            "path_length": out.path_length(),
            "best_cost": result.best_cost,
            "queries": if result.queries.is_empty() { serde_json::Value::Null } else { serde_json::to_value(&result.queries)? },
            "first_solution_iteration": result.first_solution_iteration,
            "shortcut_path": out.shortcut_path,
            "shortcut_length": out.shortcut_length(),
            "trajectory_duration": out.trajectory.as_ref().map(|t| t.duration()),
            "stop_and_go_duration": out.trajectory.as_ref().map(|t| t.stop_and_go),
            "events": events,
            "files": files,
            "planning_s": out.planning_seconds,
            "peak_rss_bytes": super::perf::peak_rss_bytes(),
        });
        println!("{}", serde_json::to_string(&json)?);
        return Ok(());
    }
    // A path the certified check rejects was found, not a solution.
    let solved = if out.path_collides() { "found a path (outcome path_collides)" } else { "solved" };
    match (path, out.path_length()) {
        (Some(p), Some(l)) if spec.kind() == PlannerKind::KinoRrt => println!(
            "{name}: {solved} in {} iterations, {} nodes; a trajectory through {} nodes, duration {l:.2} s",
            result.iterations,
            result.nodes,
            p.len()
        ),
        (Some(p), Some(l)) => {
            println!(
                "{name}: {solved} in {} iterations, {} nodes; path of {} waypoints, length {l:.2}",
                result.iterations,
                result.nodes,
                p.len()
            )
        }
        _ => println!(
            "{name}: no solution within the budget ({}) after {} iterations, {} nodes",
            result.outcome_kind().name(),
            result.iterations,
            result.nodes
        ),
    }
    if let (Some(p), Some(l)) = (&out.shortcut_path, out.shortcut_length()) {
        println!("  shortcut ({} tries): {} waypoints, length {l:.2}", spec.shortcut, p.len());
    }
    if let Some(t) = &out.trajectory {
        let stop = t.stop_and_go;
        println!(
            "  timed trajectory: {:.2} s with parabolic blends (stopping at each waypoint: {stop:.2} s), v_max {:?}, a_max {:?}",
            t.duration(),
            t.limits.v_max,
            t.limits.a_max
        );
    }
    if spec.kind().is_anytime() {
        if let (Some(first), Some(best)) = (result.first_solution_iteration, result.best_cost) {
            println!(
                "  first solution at iteration {first}, best cost {best:.4} after {} improvements",
                result.improvements.len()
            );
        }
    }
    for (i, q) in result.queries.iter().enumerate().skip(1) {
        let answer = q.cost.map_or("no path".to_string(), |c| format!("cost {c:.2}"));
        println!("  query {i}: {:?} -> {:?}: {answer}", q.start, q.goal);
    }
    if let Some(c) = out.min_clearance {
        println!("  smallest clearance along the final path: {c:.4}");
    }
    for c in out.certified.iter().filter(|c| !c.colliding.is_empty()) {
        let which = match c.path {
            rrtrace::event::CheckedPath::Query => format!("query {}'s path", c.query),
            p => format!(
                "the {} path",
                if p == rrtrace::event::CheckedPath::Shortcut { "shortcut" } else { "planner's" }
            ),
        };
        let segments: Vec<String> = c
            .colliding
            .iter()
            .map(|s| {
                let obstacle = s.obstacle.map_or("itself".to_string(), |o| format!("obstacle {o}"));
                let at = s.contact.map_or(String::new(), |p| format!(" at ({:.3}, {:.3})", p[0], p[1]));
                format!("segment {} hits {obstacle}{at}", s.segment)
            })
            .collect();
        println!(
            "  NOT SOLVED: the certified check finds {which} colliding ({} of {} segments): {}",
            c.colliding.len(),
            c.segments,
            segments.join("; ")
        );
    }
    let rejected = counts.get(EventKind::EdgeRejected);
    let check = derived_step.map_or(String::new(), |s| format!(", derived edge check with step {s:.4}"));
    println!(
        "  seed {} ({}), {rejected} edges rejected{check}, planning {:.3} s",
        spec.seed,
        spec.rng.name(),
        out.planning_seconds
    );
    for f in files {
        println!("  wrote {f}");
    }
    Ok(())
}
