//! One complete run on a map: planner, then shortcutting, with every input in one value.
//!
//! [`RunSpec`] is what a recording's header describes; [`execute`] runs it against any sink.
//! `plan`, `bench` and (later) `verify` all go through here, so they cannot disagree.

use crate::collision::MotionChecker;
use crate::map::{Map, RobotSpec};
use crate::nn::NnKind;
use crate::planner::kino_rrt::ControlSet;
use crate::planner::sampler::Sampler;

/// The time-parameterised trajectory's default sampling interval, seconds.
pub const DEFAULT_TRAJECTORY_DT: f64 = 0.01;
use crate::planner::{plan_rrt, ParamError, PlanResult, Problem};
use crate::postprocess::shortcut;
use crate::recording::{fnv1a_hex, RunHeader, VERSION};
use crate::rng::{ChaChaSource, PlannerRng, PythonRandom, RngKind};
use crate::scenario::{EdgeCheck, Scenario};
use crate::sink::EventSink;
use crate::space::{CarMetric, CarSpace, State, StateSpace};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Planners that can be run on a map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum PlannerKind {
    /// Single-tree RRT, as in the tutorial.
    Rrt,
    /// Bidirectional RRT-Connect.
    RrtConnect,
    /// RRT* (choose-parent, rewire, propagate), anytime to the budget.
    RrtStar,
    /// Informed RRT*: RRT* sampling the ellipse of improving states once solved, with pruning.
    InformedRrtStar,
    /// Grid A* (8-connected, octile heuristic) on the map rasterised at `resolution`.
    Astar,
    /// PRM, multi-query: a roadmap of `prm_nodes` milestones (k nearest), A* per query.
    Prm,
    /// Kinodynamic RRT (the car): every edge a simulated trajectory under a chosen control.
    KinoRrt,
    /// Lazy RRT: edges deferred until a candidate path exists, then checked from the root.
    LazyRrt,
    /// Lazy PRM: roadmap edges unchecked; a query checks its candidate path, removes bad edges.
    LazyPrm,
}

impl PlannerKind {
    /// Name used in files and output.
    pub fn name(self) -> &'static str {
        match self {
            PlannerKind::Rrt => "rrt",
            PlannerKind::RrtConnect => "rrt-connect",
            PlannerKind::RrtStar => "rrt-star",
            PlannerKind::InformedRrtStar => "informed-rrt-star",
            PlannerKind::Astar => "astar",
            PlannerKind::Prm => "prm",
            PlannerKind::KinoRrt => "kino-rrt",
            PlannerKind::LazyRrt => "lazy-rrt",
            PlannerKind::LazyPrm => "lazy-prm",
        }
    }

    /// Every planner: the six geometric ones (`ALL`) first, then kinodynamic RRT and the lazy ones.
    pub const EVERY: [PlannerKind; 9] = [
        PlannerKind::Rrt,
        PlannerKind::RrtConnect,
        PlannerKind::RrtStar,
        PlannerKind::InformedRrtStar,
        PlannerKind::Astar,
        PlannerKind::Prm,
        PlannerKind::KinoRrt,
        PlannerKind::LazyRrt,
        PlannerKind::LazyPrm,
    ];

    /// Every geometric planner, each in its eager form (kinodynamic RRT, for the car alone, is
    /// not among them): the first six of [`EVERY`](Self::EVERY).
    pub const ALL: [PlannerKind; 6] = {
        let e = Self::EVERY;
        [e[0], e[1], e[2], e[3], e[4], e[5]]
    };

    /// Whether the planner builds a roadmap (takes `prm_nodes`, `k`, `prm_radius`).
    pub fn is_prm(self) -> bool {
        matches!(self, PlannerKind::Prm | PlannerKind::LazyPrm)
    }

    /// Whether the planner is RRT* or a variant of it (takes `gamma` and `propagate`).
    pub fn is_star(self) -> bool {
        matches!(self, PlannerKind::RrtStar | PlannerKind::InformedRrtStar)
    }

    /// The planner called `name` (as in files and on the command line).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::EVERY.into_iter().find(|k| k.name() == name)
    }

    /// Whether the planner runs to its budget (anytime) rather than stopping at a first path.
    pub fn is_anytime(self) -> bool {
        self.is_star()
    }
}

pub use crate::spec::{
    default_step, ConnectParams, ControlSetKind, GridSpec, KinoSpec, NarrowSampling, PlannerSpec, RoadmapParams,
    RunSpec, SamplerSpec, SetOutcome, StarParams, TreeParams, DEFAULT_STEP,
};

/// How `rrtrace replan` runs (see [`crate::replan`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReplanParams {
    /// The robot's speed along its path, map units per second.
    pub speed: f64,
    /// Seconds between replanning cycles.
    pub cycle: f64,
    /// How far ahead, seconds, the obstacles' current velocities are extrapolated for the stale
    /// check and the new plans (0: the snapshot only).
    pub horizon: f64,
    /// Simulated seconds before giving up.
    pub max_time: f64,
    /// RRT family: replan only the blocked stretch, to a free waypoint after it, and keep the rest.
    pub warm_start: bool,
}

impl ReplanParams {
    /// The defaults: speed 1, a cycle of 0.5 s, a 1 s horizon, 120 s, warm start on.
    pub const DEFAULT: ReplanParams =
        ReplanParams { speed: 1.0, cycle: 0.5, horizon: 1.0, max_time: 120.0, warm_start: true };

    /// The most cycles a run may take (`max_time / cycle`).
    pub const MAX_CYCLES: f64 = 100_000.0;

    /// Checks the parameters, naming the one at fault.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (name, v) in [("speed", self.speed), ("cycle", self.cycle), ("max_time", self.max_time)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ParamError::new(name, format!("must be a finite number > 0, got {v}")));
            }
        }
        if !(self.horizon.is_finite() && self.horizon >= 0.0) {
            return Err(ParamError::new("horizon", format!("must be a finite number >= 0, got {}", self.horizon)));
        }
        if self.max_time / self.cycle > Self::MAX_CYCLES {
            return Err(ParamError::new(
                "max_time",
                format!("{} s at a {} s cycle is over {} cycles", self.max_time, self.cycle, Self::MAX_CYCLES),
            ));
        }
        Ok(())
    }
}

impl RunSpec {
    /// The scenario this run plans in: `map`'s robot with this run's edge check and metric.
    pub fn scenario<'m>(&self, map: &'m Map) -> Result<Scenario<'m>, crate::scenario::ScenarioError> {
        Ok(Scenario::new(map, self.edge_check, self.edge_resolution, self.rotation_weight)?
            .with_car_metric(self.metric()))
    }

    /// Checks the parameters; errors name the parameter.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.rrt_params().validate()?;
        if self.kind().is_star() {
            self.star_params().validate()?;
        }
        if self.kind().is_prm() {
            self.prm_params().validate()?;
        }
        if let Some(r) = &self.replan {
            r.validate()?;
        }
        match (&self.v_max, &self.a_max) {
            (Some(_), None) => return Err(ParamError::new("a_max", "needed with v_max")),
            (None, Some(_)) => return Err(ParamError::new("v_max", "needed with a_max")),
            _ => {}
        }
        if let Some(l) = &self.timing() {
            l.for_axes(l.v_max.len().max(l.a_max.len()).max(1)).map_err(|e| ParamError::new("v_max", e.to_string()))?;
            if !(self.trajectory_dt.is_finite() && self.trajectory_dt > 0.0) {
                return Err(ParamError::new(
                    "trajectory_dt",
                    format!("must be a finite number > 0, got {}", self.trajectory_dt),
                ));
            }
        }
        let resolution = self.resolution();
        if self.kind() == PlannerKind::Astar && !(resolution.is_finite() && resolution > 0.0) {
            return Err(ParamError::new("resolution", format!("must be a finite number > 0, got {resolution}")));
        }
        if !(self.goal_tol.is_finite() && self.goal_tol > 0.0) {
            return Err(ParamError::new("goal_tol", format!("must be a finite number > 0, got {}", self.goal_tol)));
        }
        if let PlannerSpec::KinoRrt(k) = &self.planner {
            if !(k.duration.is_finite() && k.duration > 0.0) {
                return Err(ParamError::new(
                    "duration",
                    format!("must be a finite number of seconds > 0, got {}", k.duration),
                ));
            }
            let most = crate::planner::kino_rrt::MAX_CONTROLS;
            if k.control_set == ControlSetKind::Random && !(1..=most).contains(&k.controls) {
                return Err(ParamError::new("controls", format!("must be in 1..={most}, got {}", k.controls)));
            }
        }
        Ok(())
    }

    /// The canonical command that reproduces this run (`map` as the user gave it), made from
    /// the serialised spec: each key its flag (`goal_bias` is `--goal-bias`), a list joined by
    /// commas, a bool `--key` or `--no-key`, an unset option left out. Recorded instead of the
    /// raw argv, so output paths and display flags (`--json`) never change a recording's bytes.
    pub fn command_line(&self, map: &str) -> Vec<String> {
        let command = if self.replan.is_some() { "replan" } else { "plan" };
        let mut c: Vec<String> = ["rrtrace", command, "--map", map].map(String::from).to_vec();
        let v = self.to_json();
        let Some(o) = v.as_object() else { return c };
        let mut keys: Vec<&String> = o.keys().collect();
        let order = |k: &String| crate::spec::KEYS.iter().position(|x| *x == k.as_str()).unwrap_or(usize::MAX);
        keys.sort_by_key(|k| order(k));
        for k in keys {
            push_flag(&mut c, k, &o[k]);
        }
        c
    }

    /// The header a recording of this run carries.
    pub fn header(&self, scenario: &Scenario<'_>, command_line: Vec<String>) -> RunHeader {
        let map = scenario.map;
        let info = scenario.info();
        RunHeader {
            rrtrace_version: VERSION.to_string(),
            format_version: crate::event::FORMAT_VERSION,
            planner: self.kind().name().to_string(),
            space: info.name.clone(),
            space_info: Some(info),
            rng: self.rng.name().to_string(),
            seed: self.seed,
            params: self.recorded_params(scenario.derived_edge_step()),
            map_name: map.name.clone(),
            map_hash: fnv1a_hex(map.source.as_bytes()),
            map_source: map.source.clone(),
            command_line,
        }
    }

    /// Rebuilds a spec from a recording's header (for `verify`, `plan --spec`): the
    /// serialised spec its parameters are (format 5 on), or, for older recordings, the
    /// hand-written parameter list they carry.
    pub fn from_header(h: &RunHeader) -> Result<Self, ParamError> {
        if h.format_version >= 5 {
            let spec = RunSpec::from_json(&h.params)?;
            if spec.kind().name() != h.planner {
                return Err(ParamError::new(
                    "planner",
                    format!("the header names {} but its parameters {}", h.planner, spec.kind().name()),
                ));
            }
            return Ok(spec);
        }
        Self::from_legacy_header(h)
    }

    /// A spec from the parameters of a recording before format 5 (a hand-written list whose
    /// keys depended on the planner; missing ones had their defaults).
    fn from_legacy_header(h: &RunHeader) -> Result<Self, ParamError> {
        let p = &h.params;
        let f =
            |k: &str| p.get(k).and_then(|v| v.as_f64()).ok_or_else(|| ParamError::new(k, "missing from the recording"));
        let u =
            |k: &str| p.get(k).and_then(|v| v.as_u64()).ok_or_else(|| ParamError::new(k, "missing from the recording"));
        let of = |k: &str| p.get(k).and_then(|v| v.as_f64());
        let Some(kind) = PlannerKind::from_name(&h.planner) else {
            return Err(ParamError::new("planner", format!("unknown planner {:?}", h.planner)));
        };
        let rng = match h.rng.as_str() {
            "chacha" => RngKind::Chacha,
            "python" => RngKind::Python,
            other => return Err(ParamError::new("rng", format!("unknown random source {other:?}"))),
        };
        let nn: NnKind = serde_json::from_value(p.get("nn").cloned().unwrap_or_default()).unwrap_or_default();
        let (step, goal_bias) = (f("step")?, f("goal_bias")?);
        let explore = p.get("explore").and_then(|v| v.as_bool()).unwrap_or(false);
        // Parameters added since format 5 were not in older recordings: their defaults.
        #[allow(clippy::needless_update)]
        let star = StarParams {
            step,
            goal_bias,
            gamma: of("gamma").unwrap_or(6.0),
            propagate: p.get("propagate").and_then(|v| v.as_bool()).unwrap_or(true),
            ..StarParams::default()
        };
        let roadmap = RoadmapParams {
            prm_nodes: p.get("prm_nodes").and_then(|v| v.as_u64()).unwrap_or(500),
            k: p.get("k").and_then(|v| v.as_u64()).unwrap_or(10).min(u64::from(u32::MAX)) as u32,
            prm_radius: of("prm_radius"),
        };
        let (controls, control_set) = match p.get("controls") {
            None => (8, ControlSetKind::Random),
            Some(c) => match serde_json::from_value(c.clone())
                .map_err(|e| ParamError::new("controls", format!("not a control set: {e}")))?
            {
                ControlSet::Random(k) => (k, ControlSetKind::Random),
                ControlSet::Fixed => (8, ControlSetKind::Fixed),
            },
        };
        let planner = match kind {
            PlannerKind::Rrt => PlannerSpec::Rrt(TreeParams { step, goal_bias, explore }),
            PlannerKind::LazyRrt => PlannerSpec::LazyRrt(TreeParams { step, goal_bias, explore }),
            PlannerKind::RrtConnect => PlannerSpec::RrtConnect(ConnectParams { step, goal_bias }),
            PlannerKind::RrtStar => PlannerSpec::RrtStar(star),
            PlannerKind::InformedRrtStar => PlannerSpec::InformedRrtStar(star),
            PlannerKind::Astar => PlannerSpec::Astar(GridSpec { resolution: of("resolution").unwrap_or(0.1) }),
            PlannerKind::Prm => PlannerSpec::Prm(roadmap),
            PlannerKind::LazyPrm => PlannerSpec::LazyPrm(roadmap),
            PlannerKind::KinoRrt => PlannerSpec::KinoRrt(KinoSpec {
                goal_bias,
                duration: of("duration").unwrap_or(1.0),
                controls,
                control_set,
                regret_nodes: p.get("regret_nodes").and_then(|v| v.as_u64()).unwrap_or(16).min(u64::from(u32::MAX))
                    as u32,
                metric: match p.get("metric").and_then(|v| v.as_str()) {
                    None => None,
                    Some(name) => Some(
                        CarMetric::from_name(name)
                            .ok_or_else(|| ParamError::new("metric", format!("unknown metric {name:?}")))?,
                    ),
                },
            }),
        };
        let sampler = match p.get("sampler").and_then(|v| v.as_str()) {
            None => Sampler::Uniform,
            Some(name) => Sampler::from_name(name, f("sampler_sigma")?, f("sampler_mix")?)
                .ok_or_else(|| ParamError::new("sampler", format!("unknown sampler {name:?}")))?,
        };
        let list = |k: &str| -> Result<Option<Vec<f64>>, ParamError> {
            p.get(k)
                .map(|v| {
                    serde_json::from_value(v.clone())
                        .map_err(|e| ParamError::new(k, format!("not a list of numbers: {e}")))
                })
                .transpose()
        };
        Ok(RunSpec {
            planner,
            rng,
            seed: h.seed,
            goal_tol: f("goal_tol")?,
            max_iter: u("max_iter")?,
            time_limit: of("time_limit"),
            nn,
            sampler: SamplerSpec::of(&sampler),
            shortcut: u("shortcut")?.min(u64::from(u32::MAX)) as u32,
            shortcut_seed: Some(u("shortcut_seed")?),
            edge_check: match p.get("edge_check").and_then(|v| v.as_str()) {
                None | Some("certified") => EdgeCheck::Certified,
                Some("discrete") => EdgeCheck::Discrete,
                Some("derived") => EdgeCheck::Derived,
                Some(other) => return Err(ParamError::new("edge_check", format!("unknown edge check {other:?}"))),
            },
            edge_resolution: of("edge_resolution"),
            rotation_weight: of("rotation_weight"),
            v_max: list("v_max")?,
            a_max: list("a_max")?,
            trajectory_dt: of("trajectory_dt").unwrap_or(DEFAULT_TRAJECTORY_DT),
            replan: match p.get("replan") {
                None => None,
                Some(r) => Some(
                    serde_json::from_value(r.clone())
                        .map_err(|e| ParamError::new("replan", format!("not replanning parameters: {e}")))?,
                ),
            },
        })
    }
}

/// Appends the flag of `key` with `value` to the command line `c` (an object's keys each
/// their own flag).
fn push_flag(c: &mut Vec<String>, key: &str, value: &serde_json::Value) {
    use serde_json::Value as V;
    let flag = format!("--{}", key.replace('_', "-"));
    match value {
        V::Null => {}
        V::Bool(true) => c.push(flag),
        V::Bool(false) => c.push(format!("--no-{}", key.replace('_', "-"))),
        V::Number(n) => c.extend([flag, n.to_string()]),
        V::String(s) => c.extend([flag, s.clone()]),
        V::Array(items) => {
            let joined = items.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(",");
            c.extend([flag, joined]);
        }
        V::Object(o) => {
            for (k, v) in o {
                push_flag(c, k, v);
            }
        }
    }
}

/// How a recording's edges were checked, read from its header: what the views and
/// `analyze edges` need, for any recording, including one of a planner rrtrace did not write.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedChecks {
    /// The edge check our planner used; `None` for a planner we did not write (its edges
    /// were checked by its own code, so views re-check them).
    pub edge_check: Option<EdgeCheck>,
    /// The fixed resolution of a discrete check, when one was given.
    pub edge_resolution: Option<f64>,
    /// The SE(2) rotation weight, when one was given.
    pub rotation_weight: Option<f64>,
}

impl RecordedChecks {
    /// Reads them from `h` (recordings older than the `edge_check` parameter were certified).
    pub fn of(h: &RunHeader) -> Result<Self, ParamError> {
        let p = &h.params;
        let ours = PlannerKind::from_name(&h.planner).is_some() && h.rng != "external";
        let edge_check = match p.get("edge_check").and_then(|v| v.as_str()) {
            None if ours => Some(EdgeCheck::Certified),
            None => None,
            Some("certified") => Some(EdgeCheck::Certified),
            Some("discrete") => Some(EdgeCheck::Discrete),
            Some("derived") => Some(EdgeCheck::Derived),
            Some(other) => return Err(ParamError::new("edge_check", format!("unknown edge check {other:?}"))),
        };
        Ok(RecordedChecks {
            edge_check,
            edge_resolution: p.get("edge_resolution").and_then(|v| v.as_f64()),
            rotation_weight: p.get("rotation_weight").and_then(|v| v.as_f64()),
        })
    }
}

/// What a run produced, in recorded form (configurations as numbers).
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutput {
    /// The planner's result.
    pub result: PlanResult<Vec<f64>>,
    /// The shortcut path (when solved and shortcutting is on).
    pub shortcut_path: Option<Vec<Vec<f64>>>,
    /// Length of the planner's path under the space's metric.
    pub path_length: Option<f64>,
    /// Length of the shortcut path under the space's metric.
    pub shortcut_length: Option<f64>,
    /// Wall-clock planning time in seconds (planner only, not shortcutting or I/O).
    pub planning_seconds: f64,
    /// The smoothed, time-parameterised solution (`--v-max`, `--a-max`).
    pub trajectory: Option<crate::postprocess::timing::Blended>,
    /// The certified checker's verdict on each path the run produced, when its own edge
    /// check was not certified (empty otherwise): the `path_checked` events it recorded.
    pub certified: Vec<crate::event::PathChecked>,
    /// The final path's smallest clearance (the shortcut path when there is one), for every
    /// solved run (see [`crate::event::PathChecked::min_clearance`]).
    pub min_clearance: Option<f64>,
}

impl RunOutput {
    /// Whether the certified checker found a segment of one of the run's paths colliding:
    /// the run did not solve the problem, whatever its planner believed.
    pub fn path_collides(&self) -> bool {
        self.certified.iter().any(|c| !c.colliding.is_empty())
    }
    /// Whether the run solved the problem: a path, and none the certified checker rejects.
    pub fn solved(&self) -> bool {
        self.result.path().is_some() && !self.path_collides()
    }
    /// The run's outcome as `plan`, `inspect` and `bench` name it: the planner's, except
    /// `path_collides` for a solved run whose path the certified checker rejects.
    pub fn outcome_name(&self) -> &'static str {
        if self.path_collides() {
            PATH_COLLIDES
        } else {
            self.result.outcome.kind().name()
        }
    }
    /// Raw path length.
    pub fn path_length(&self) -> Option<f64> {
        self.path_length
    }
    /// Shortcut path length.
    pub fn shortcut_length(&self) -> Option<f64> {
        self.shortcut_length
    }
}

pub use crate::space::polyline_length;

/// Every sink a run can record into: one that takes the states of every robot's space.
pub trait RunSink: EventSink<[f64; 2]> + EventSink<[f64; 3]> + EventSink<[f64; 4]> + EventSink<Vec<f64>> {}
impl<T: EventSink<[f64; 2]> + EventSink<[f64; 3]> + EventSink<[f64; 4]> + EventSink<Vec<f64>> + ?Sized> RunSink for T {}

/// Why a run could not start.
pub type RunError = crate::scenario::ScenarioError;

/// Runs `spec` on `map`, recording into `sink`: builds the scenario (robot, edge check), then
/// runs the planner and shortcutting in it.
pub fn execute<S: RunSink>(map: &Map, spec: &RunSpec, sink: &mut S) -> Result<RunOutput, RunError> {
    spec.validate()?;
    let scenario = spec.scenario(map)?;
    Ok(execute_in(&scenario, spec, sink)?)
}

/// Runs `spec` in an already built scenario.
pub fn execute_in<S: RunSink>(scenario: &Scenario<'_>, spec: &RunSpec, sink: &mut S) -> Result<RunOutput, ParamError> {
    spec.validate()?;
    // `run_started` carries the run's parameters as the header does: the spec serialised.
    let on = EventSink::<Vec<f64>>::enabled(sink);
    let params = if on { Some(spec.recorded_params(scenario.derived_edge_step())) } else { None };
    let mut sink = crate::sink::WithParams { inner: sink, params };
    let sink = &mut sink;
    let map = scenario.map;
    if spec.kind() == PlannerKind::Astar {
        let mut out = grid_astar(scenario, spec, sink)?;
        time_parameterise(scenario, spec, &mut out, sink)?;
        certify_paths(scenario, spec, &mut out, sink);
        return Ok(out);
    }
    if spec.kind() == PlannerKind::KinoRrt {
        // Not re-checked: its path's nodes are joined by simulated arcs, not by the straight
        // local paths a re-check would follow (each arc piece was checked by the run's check).
        return kino_rrt(scenario, spec, sink);
    }
    check_supported(scenario, spec)?;
    let mut out = crate::with_problem!(scenario, |space, checker| run_in(&space, &checker, map, spec, sink))?;
    time_parameterise(scenario, spec, &mut out, sink)?;
    certify_paths(scenario, spec, &mut out, sink);
    Ok(out)
}

/// The outcome of a solved run whose path the certified checker rejects (not an
/// [`crate::event::OutcomeKind`]: `finished` records the planner's own verdict, and the
/// `path_checked` events after it the certified one).
pub const PATH_COLLIDES: &str = "path_collides";

/// The certified checker goes over the run's paths: for a run whose check is not certified,
/// each path (the planner's, the shortcut, every other roadmap query's), segment by segment,
/// recorded as a `path_checked` event; for every solved run, the final path's smallest
/// clearance.
fn certify_paths<S: RunSink>(scenario: &Scenario<'_>, spec: &RunSpec, out: &mut RunOutput, sink: &mut S) {
    use crate::event::{CheckedPath, PathChecked, PathCollision};
    let recheck = scenario.mode != crate::collision::EdgeMode::Certified;
    let mut paths: Vec<(CheckedPath, u32, &[Vec<f64>])> = Vec::new();
    if recheck {
        if let Some(p) = out.result.path() {
            paths.push((CheckedPath::Planner, 0, p));
        }
        if let Some(p) = &out.shortcut_path {
            paths.push((CheckedPath::Shortcut, 0, p.as_slice()));
        }
        for (k, q) in out.result.queries.iter().enumerate().skip(1) {
            if let Some(p) = &q.path {
                paths.push((CheckedPath::Query, k as u32, p.as_slice()));
            }
        }
    }
    let final_path = out.shortcut_path.as_deref().or(out.result.path());
    let rebuilt;
    let certified = if recheck {
        rebuilt = scenario.recertified();
        &rebuilt
    } else {
        scenario
    };
    let (checked, min_clearance) = crate::with_problem!(certified, |space, checker| {
        let states =
            |p: &[Vec<f64>]| -> Option<Vec<_>> { p.iter().map(|q| crate::space::State::from_coords(q)).collect() };
        let clearance = |p: &[_]| {
            p.windows(2)
                .filter_map(|w| checker.motion_clearance(&w[0], &w[1]))
                .fold(crate::collision::CLEARANCE_CUTOFF, f64::min)
        };
        let mut checked = Vec::new();
        for (k, (which, query, p)) in paths.iter().enumerate() {
            let Some(qs) = states(p) else { continue };
            let colliding: Vec<PathCollision> = qs
                .windows(2)
                .enumerate()
                .filter(|(_, w)| !checker.motion_free(&w[0], &w[1]))
                .map(|(i, w)| {
                    let hit = checker.first_collision(&w[0], &w[1]);
                    PathCollision {
                        segment: i as u32,
                        obstacle: hit.and_then(|h| h.obstacle),
                        contact: hit.and_then(|h| h.contact),
                    }
                })
                .collect();
            checked.push(PathChecked {
                iteration: out.result.iterations,
                step: spec.effective_shortcut() + 3 + k as u32,
                path: *which,
                query: *query,
                segments: qs.len().saturating_sub(1) as u32,
                min_clearance: if colliding.is_empty() { clearance(&qs) } else { 0.0 },
                colliding,
            });
        }
        // The final path was just measured when it was re-checked: measure it again only
        // for a certified run.
        let final_kind = if out.shortcut_path.is_some() { CheckedPath::Shortcut } else { CheckedPath::Planner };
        let min_clearance = match checked.iter().find(|c: &&PathChecked| c.path == final_kind) {
            Some(c) => Some(c.min_clearance),
            None => final_path.and_then(states).map(|qs| clearance(&qs)),
        };
        for c in &checked {
            let event: crate::event::Event<Vec<f64>> = crate::event::Event::PathChecked(c.clone());
            if crate::planner::recording_on::<Vec<f64>, S>(sink) {
                EventSink::<Vec<f64>>::record(sink, &event);
            }
        }
        (checked, min_clearance)
    });
    out.certified = checked;
    out.min_clearance = min_clearance;
}

/// The most samples a time-parameterised trajectory records (its `dt` grows to stay within).
pub const MAX_TRAJECTORY_SAMPLES: usize = 100_000;

/// Smooths and time-parameterises the solution (`spec.timing`): the shortcut path, else the
/// planner's, with each blend's triangle checked exactly against the obstacles (for a disk,
/// kept farther than its radius from them). Records a `timed_trajectory` event.
fn time_parameterise<S: RunSink>(
    scenario: &Scenario<'_>,
    spec: &RunSpec,
    out: &mut RunOutput,
    sink: &mut S,
) -> Result<(), ParamError> {
    use crate::postprocess::timing;
    let Some(limits) = &spec.timing() else { return Ok(()) };
    let Some(path) = out.shortcut_path.clone().or_else(|| out.result.path().map(|p| p.to_vec())) else {
        return Ok(());
    };
    let limits = limits.for_axes(2).map_err(|e| ParamError::new("v_max", e.to_string()))?;
    let radius = match &scenario.map.robot {
        RobotSpec::Disk { radius } => *radius,
        _ => 0.0,
    };
    let world = &scenario.world;
    let blend_free = |t: &[Vec<f64>; 3]| {
        let (ab, ac) = ([t[1][0] - t[0][0], t[1][1] - t[0][1]], [t[2][0] - t[0][0], t[2][1] - t[0][1]]);
        let cross = ab[0] * ac[1] - ab[1] * ac[0];
        if cross.abs() <= 1e-12 * ab[0].hypot(ab[1]) * ac[0].hypot(ac[1]) {
            return true; // a straight continuation: the blend lies on the path itself
        }
        let p = |q: &Vec<f64>| parry2d_f64::math::Vector::new(q[0], q[1]);
        let tri = parry2d_f64::shape::Triangle::new(p(&t[0]), p(&t[1]), p(&t[2]));
        let pose = parry2d_f64::math::Pose::IDENTITY;
        let corner = [t[1][0], t[1][1]];
        if radius > 0.0 {
            world.shape_clearance(&tri, &pose, corner, 2.0 * radius + 1.0).0 > radius
        } else {
            world.shape_free(&tri, &pose, corner)
        }
    };
    let blended =
        timing::parameterise(&path, &limits, blend_free).map_err(|e| ParamError::new("v_max", e.to_string()))?;
    let duration = blended.duration();
    let dt = spec.trajectory_dt.max(duration / MAX_TRAJECTORY_SAMPLES as f64);
    let (times, points) = timing::sample(&blended, dt);
    let xy = |q: &[f64]| [q[0], q[1]];
    let event: crate::event::Event<[f64; 2]> =
        crate::event::Event::TimedTrajectory(Box::new(crate::event::TimedTrajectory {
            iteration: out.result.iterations,
            step: spec.effective_shortcut() + 2,
            v_max: limits.v_max.clone(),
            a_max: limits.a_max.clone(),
            waypoints: blended.waypoints.iter().map(|q| xy(q)).collect(),
            segment_durations: blended.segment_durations.clone(),
            half_blends: blended.half_blends.clone(),
            duration,
            stop_and_go_duration: blended.stop_and_go,
            dt,
            times,
            positions: points.iter().map(|p| xy(&p.position)).collect(),
            velocities: points.iter().map(|p| p.velocity.clone()).collect(),
            accelerations: points.iter().map(|p| p.acceleration.clone()).collect(),
        }));
    if crate::planner::recording_on::<[f64; 2], S>(sink) {
        EventSink::<[f64; 2]>::record(sink, &event);
    }
    out.trajectory = Some(blended);
    Ok(())
}

/// Runs `spec` with a concrete space and checker: the map's configurations become states.
fn run_in<Sp, Mc, S>(space: &Sp, checker: &Mc, map: &Map, spec: &RunSpec, sink: &mut S) -> Result<RunOutput, ParamError>
where
    Sp: StateSpace,
    Mc: MotionChecker<Sp::State>,
    S: EventSink<Sp::State>,
{
    let state = |c: &[f64], field: &str| {
        State::from_coords(c).ok_or_else(|| ParamError::new(field, format!("needs {} numbers", space.dimension())))
    };
    let problem = Problem {
        space,
        checker,
        start: state(&map.start, "start")?,
        goal: state(&map.goal, "goal")?,
        goal_tolerance: spec.goal_tol,
    };
    let mut queries = vec![(problem.start.clone(), problem.goal.clone())];
    for (i, q) in map.queries.iter().enumerate() {
        queries
            .push((state(&q.start, &format!("queries[{i}].start"))?, state(&q.goal, &format!("queries[{i}].goal"))?));
    }
    match spec.rng {
        RngKind::Chacha => finish(
            &problem,
            spec,
            &mut ChaChaSource::new(spec.seed),
            ChaChaSource::new(spec.resolved_shortcut_seed()),
            &queries,
            sink,
        ),
        RngKind::Python => finish(
            &problem,
            spec,
            &mut PythonRandom::new(spec.seed),
            PythonRandom::new(spec.resolved_shortcut_seed()),
            &queries,
            sink,
        ),
    }
}

/// The number of cells a grid over every coordinate of `scenario`'s space would need at
/// `resolution` (angles over (-pi, pi], positions over the bounds).
pub fn grid_cells(scenario: &Scenario<'_>, resolution: f64) -> f64 {
    let b = scenario.map.bounds;
    let per_angle = (std::f64::consts::TAU / resolution).ceil();
    let area = ((b.max[0] - b.min[0]) / resolution).ceil() * ((b.max[1] - b.min[1]) / resolution).ceil();
    match &scenario.map.robot {
        RobotSpec::Point | RobotSpec::Disk { .. } => area,
        RobotSpec::Polygon { .. } => area * per_angle,
        RobotSpec::Arm(arm) => (0..arm.links.len())
            .map(|i| arm.limit(i).map_or(per_angle, |[lo, hi]| ((hi - lo) / resolution).ceil()))
            .product(),
        RobotSpec::Car(car) => area * per_angle * ((car.v_max - car.v_min) / resolution).ceil(),
    }
}

/// Checks that `spec`'s planner can plan for `scenario`'s robot: grid A* only for point and
/// disk robots (for others the error names the number of cells a grid would need).
pub fn check_supported(scenario: &Scenario<'_>, spec: &RunSpec) -> Result<(), ParamError> {
    let car = matches!(scenario.map.robot, RobotSpec::Car(_));
    if car && spec.kind() != PlannerKind::KinoRrt {
        return Err(ParamError::new(
            "planner",
            format!(
                "{} joins states by straight lines, which a car cannot drive (it cannot move sideways); \
                 the car plans with `--planner kino-rrt`, whose edges are simulated trajectories",
                spec.kind().name()
            ),
        ));
    }
    if spec.v_max.is_some() && !matches!(scenario.map.robot, RobotSpec::Point | RobotSpec::Disk { .. }) {
        return Err(ParamError::new(
            "v_max",
            format!(
                "smoothing with time parameterisation is for point and disk robots (a blend is certified by its \
                 workspace triangle); this map's robot is a {}",
                scenario.map.robot.kind()
            ),
        ));
    }
    if !car && spec.kind() == PlannerKind::KinoRrt {
        return Err(ParamError::new(
            "planner",
            format!(
                "kino-rrt plans for a car (`[robot] kind = \"car\"`); this map's robot is a {}",
                scenario.map.robot.kind()
            ),
        ));
    }
    if spec.kind() != PlannerKind::Astar || matches!(scenario.map.robot, RobotSpec::Point | RobotSpec::Disk { .. }) {
        return Ok(());
    }
    let info = scenario.info();
    let cells = grid_cells(scenario, spec.resolution());
    let per = (std::f64::consts::TAU / spec.resolution()).ceil();
    Err(ParamError::new(
        "planner",
        format!(
            "grid A* plans for point and disk robots only: a grid over the {} robot's {} coordinates ({}) at \
             resolution {} would need {cells:.3e} cells ({per} per angle; at 100 cells per coordinate, {:.0e}); \
             use a sampling planner",
            scenario.map.robot.kind(),
            info.dimension,
            info.coordinates.join(", "),
            spec.resolution(),
            100f64.powi(info.dimension as i32)
        ),
    ))
}

fn grid_astar<S: RunSink>(scenario: &Scenario<'_>, spec: &RunSpec, sink: &mut S) -> Result<RunOutput, ParamError> {
    check_supported(scenario, spec)?;
    let map = scenario.map;
    let robot_radius = match &map.robot {
        RobotSpec::Disk { radius } => *radius,
        _ => 0.0,
    };
    let params = crate::planner::grid_astar::GridParams {
        resolution: spec.resolution(),
        max_expansions: spec.max_iter,
        robot_radius,
        time_limit: spec.time_limit,
    };
    let (start, goal) = ([map.start[0], map.start[1]], [map.goal[0], map.goal[1]]);
    let started = Instant::now();
    let result = crate::planner::grid_astar::plan(
        &scenario.world,
        map.grid.as_ref(),
        &map.bounds,
        start,
        goal,
        &params,
        spec.seed,
        sink,
    )?;
    let planning_seconds = started.elapsed().as_secs_f64();
    let path_length = result.path().map(polyline_length);
    // The grid path is shortcut like any other, with the robot's own checker.
    let space = crate::space::Point2Space::new(map.bounds);
    let world = &scenario.world;
    let shortcut_path = match result.path() {
        Some(path) if spec.shortcut > 0 => Some(if robot_radius > 0.0 {
            let body = crate::collision::DiskRobot { world, radius: robot_radius };
            let checker = crate::collision::RobotChecker { space: &space, body, mode: scenario.mode };
            shortcut_seeded(&space, &checker, path, spec, result.iterations, sink)
        } else {
            let body = crate::collision::PointRobot { world };
            let checker = crate::collision::RobotChecker { space: &space, body, mode: scenario.mode };
            shortcut_seeded(&space, &checker, path, spec, result.iterations, sink)
        }),
        _ => None,
    };
    let shortcut_length = shortcut_path.as_deref().map(polyline_length);
    Ok(RunOutput {
        result: to_recorded(result),
        shortcut_path: shortcut_path.map(|p| p.iter().map(|q| q.to_vec()).collect()),
        path_length,
        shortcut_length,
        planning_seconds,
        trajectory: None,
        certified: Vec::new(),
        min_clearance: None,
    })
}

/// Kinodynamic RRT on the map's car, with the run's random stream.
fn kino_rrt<S: RunSink>(scenario: &Scenario<'_>, spec: &RunSpec, sink: &mut S) -> Result<RunOutput, ParamError> {
    check_supported(scenario, spec)?;
    let map = scenario.map;
    let RobotSpec::Car(car) = &map.robot else {
        return Err(ParamError::new("planner", "kino-rrt plans for a car"));
    };
    let metric = scenario.car_metric.unwrap_or_else(|| CarMetric::cost_to_go_for(car));
    let space = CarSpace::new(map.bounds, car.clone(), metric, Some(scenario.rotation_weight));
    let body = crate::collision::PolygonRobot::new(&scenario.world, &car.footprint())
        .ok_or_else(|| ParamError::new("robot", "the car's rectangle has no hull"))?;
    let checker =
        crate::collision::RobotChecker { space: &space, body: crate::collision::CarBody { body }, mode: scenario.mode };
    let state = |c: &[f64], field: &str| -> Result<[f64; 4], ParamError> {
        c.try_into().map_err(|_| ParamError::new(field, "needs 4 numbers [x, y, theta, v]"))
    };
    let (start, goal) = (state(&map.start, "start")?, state(&map.goal, "goal")?);
    let params = spec.kino_params();
    let started = Instant::now();
    // The random stream behind a trait object: a draw costs little next to a simulation.
    let mut rng: Box<dyn PlannerRng> = match spec.rng {
        RngKind::Chacha => Box::new(ChaChaSource::new(spec.seed)),
        RngKind::Python => Box::new(PythonRandom::new(spec.seed)),
    };
    let result = crate::planner::kino_rrt::plan(
        &space,
        &checker,
        start,
        goal,
        spec.goal_tol,
        &params,
        spec.to_json(),
        rng.as_mut(),
        sink,
    )?;
    let planning_seconds = started.elapsed().as_secs_f64();
    let path_length = result.outcome.length();
    Ok(RunOutput {
        result: to_recorded(result),
        shortcut_path: None,
        path_length,
        shortcut_length: None,
        planning_seconds,
        trajectory: None,
        certified: Vec::new(),
        min_clearance: None,
    })
}

/// Shortcutting with the run's own shortcut random stream.
fn shortcut_seeded<Sp, Mc, S>(
    space: &Sp,
    checker: &Mc,
    path: &[Sp::State],
    spec: &RunSpec,
    iteration: u64,
    sink: &mut S,
) -> Vec<Sp::State>
where
    Sp: StateSpace,
    Mc: MotionChecker<Sp::State>,
    S: EventSink<Sp::State>,
{
    let seed = spec.resolved_shortcut_seed();
    match spec.rng {
        RngKind::Chacha => shortcut(space, checker, path, spec.shortcut, &mut ChaChaSource::new(seed), iteration, sink),
        RngKind::Python => shortcut(space, checker, path, spec.shortcut, &mut PythonRandom::new(seed), iteration, sink),
    }
}

/// A result with its states as numbers.
fn to_recorded<Q: State>(r: PlanResult<Q>) -> PlanResult<Vec<f64>> {
    let v = |q: &Q| q.coords().to_vec();
    PlanResult {
        outcome: match r.outcome {
            crate::planner::Outcome::Solved { path, length } => {
                crate::planner::Outcome::Solved { path: path.iter().map(v).collect(), length }
            }
            crate::planner::Outcome::NoSolution { budget } => crate::planner::Outcome::NoSolution { budget },
        },
        iterations: r.iterations,
        nodes: r.nodes,
        first_solution_iteration: r.first_solution_iteration,
        best_cost: r.best_cost,
        first_solution_seconds: r.first_solution_seconds,
        improvements: r.improvements,
        queries: r
            .queries
            .into_iter()
            .map(|q| crate::planner::QueryAnswer {
                start: v(&q.start),
                goal: v(&q.goal),
                path: q.path.map(|p| p.iter().map(v).collect()),
                cost: q.cost,
            })
            .collect(),
        interrupted: r.interrupted,
    }
}

fn finish<Sp, Mc, R, S>(
    problem: &Problem<'_, Sp, Mc>,
    spec: &RunSpec,
    rng: &mut R,
    mut shortcut_rng: R,
    queries: &[(Sp::State, Sp::State)],
    sink: &mut S,
) -> Result<RunOutput, ParamError>
where
    Sp: StateSpace,
    Mc: MotionChecker<Sp::State>,
    R: PlannerRng,
    S: EventSink<Sp::State>,
{
    let started = Instant::now();
    let result = match spec.kind() {
        PlannerKind::Rrt => plan_rrt(problem, &spec.rrt_params(), rng, sink)?,
        PlannerKind::RrtConnect => crate::planner::plan_rrt_connect(problem, &spec.rrt_params(), rng, sink)?,
        PlannerKind::RrtStar | PlannerKind::InformedRrtStar => {
            crate::planner::plan_rrt_star(problem, &spec.star_params(), rng, sink)?
        }
        PlannerKind::LazyRrt => crate::planner::rrt::plan_lazy(problem, &spec.rrt_params(), rng, sink)?,
        PlannerKind::Prm | PlannerKind::LazyPrm => {
            crate::planner::prm::plan(problem.space, problem.checker, queries, &spec.prm_params(), rng, sink)?
        }
        PlannerKind::Astar | PlannerKind::KinoRrt => {
            return Err(ParamError::new("planner", "grid A* and kino-rrt run outside the sampling planners' dispatch"));
        }
    };
    let planning_seconds = started.elapsed().as_secs_f64();
    let shortcut_path = match result.path() {
        Some(path) if spec.shortcut > 0 => Some(shortcut(
            problem.space,
            problem.checker,
            path,
            spec.shortcut,
            &mut shortcut_rng,
            result.iterations,
            sink,
        )),
        _ => None,
    };
    let path_length = result.path().map(|p| problem.space.path_length(p));
    let shortcut_length = shortcut_path.as_deref().map(|p| problem.space.path_length(p));
    let v = |p: Vec<Sp::State>| p.iter().map(|q| q.coords().to_vec()).collect::<Vec<_>>();
    Ok(RunOutput {
        result: to_recorded(result),
        shortcut_path: shortcut_path.map(v),
        path_length,
        shortcut_length,
        planning_seconds,
        trajectory: None,
        certified: Vec::new(),
        min_clearance: None,
    })
}
