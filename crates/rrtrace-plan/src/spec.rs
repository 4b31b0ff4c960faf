//! The typed run spec: every input of a run besides the map, in one serialisable value.
//!
//! [`RunSpec`] is serialised once, defaults included, and that value is what a recording
//! carries: the header's `params` and `run_started`'s `params` (plus what a check derived at
//! run time, see [`RunSpec::recorded_params`]). The planner's own parameters are a tagged enum
//! ([`PlannerSpec`], tag `planner`), and the sampler's a tagged enum too ([`SamplerSpec`], tag
//! `sampler`), both flattened: a recording lists exactly the parameters that act on its run,
//! each under one name, the snake_case of its `plan` flag (`--goal-bias` is `goal_bias`).
//! The same names are the keys of `plan --spec` files, the axes of `bench --set` and
//! `sweep --set`, and the CSV columns of `bench --runs-out`.
//!
//! Adding a parameter touches three places: its field here (doc, default), its flag in the
//! command line's `PlannerArgs` (flag and the one line that puts it in the spec), and the
//! planner that uses it. Everything else (recording, `verify`, `plan --spec`, command lines,
//! grids, CSV columns) reads the serialised spec.

use crate::map::Map;
use crate::nn::NnKind;
use crate::planner::kino_rrt::{ControlSet, KinoRrtParams};
use crate::planner::sampler::Sampler;
use crate::planner::{ParamError, RrtParams};
use crate::postprocess::shortcut_seed_for;
use crate::postprocess::timing::Limits;
use crate::rng::RngKind;
use crate::run::{PlannerKind, ReplanParams, DEFAULT_TRAJECTORY_DT};
use crate::scenario::EdgeCheck;
use crate::space::CarMetric;
use serde::{Deserialize, Serialize};

/// Every input of a run besides the map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    /// The planner and its own parameters (tag `planner`).
    #[serde(flatten)]
    pub planner: PlannerSpec,
    /// The random source.
    pub rng: RngKind,
    /// The seed.
    pub seed: u64,
    /// Goal tolerance (the map's unless overridden).
    pub goal_tol: f64,
    /// Iteration budget (what an iteration is, planner by planner: [`crate::planner::executor`]).
    pub max_iter: u64,
    /// Wall-clock budget in seconds (makes the stopping point machine-dependent).
    pub time_limit: Option<f64>,
    /// Nearest-neighbour index.
    pub nn: NnKind,
    /// Where samples come from (tag `sampler`).
    #[serde(flatten)]
    pub sampler: SamplerSpec,
    /// Shortcut attempts (0: none).
    pub shortcut: u32,
    /// Shortcut seed (`None`: see [`RunSpec::resolved_shortcut_seed`]; recorded resolved).
    pub shortcut_seed: Option<u64>,
    /// How edges are checked.
    pub edge_check: EdgeCheck,
    /// The discrete check's resolution (space metric).
    pub edge_resolution: Option<f64>,
    /// SE(2) metric: workspace length per radian (default: the footprint's radius; the car's
    /// weighted metric: its turning radius).
    pub rotation_weight: Option<f64>,
    /// Smoothing with time parameterisation: the largest speed per axis (`None`: off).
    pub v_max: Option<Vec<f64>>,
    /// Smoothing with time parameterisation: the largest acceleration per axis.
    pub a_max: Option<Vec<f64>>,
    /// The time-parameterised trajectory's sampling interval, seconds.
    pub trajectory_dt: f64,
    /// `rrtrace replan`: follow the path among moving obstacles and replan (`None`: plan once).
    pub replan: Option<ReplanParams>,
}

/// The planner and the parameters that are its alone.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "planner", rename_all = "kebab-case")]
pub enum PlannerSpec {
    /// Single-tree RRT, as in the tutorial.
    Rrt(TreeParams),
    /// Lazy RRT: edges deferred until a candidate path exists, then checked from the root.
    LazyRrt(TreeParams),
    /// Bidirectional RRT-Connect.
    RrtConnect(ConnectParams),
    /// RRT* (choose-parent, rewire, propagate), anytime to the budget.
    RrtStar(StarParams),
    /// Informed RRT*: RRT* sampling the ellipse of improving states once solved, with pruning.
    InformedRrtStar(StarParams),
    /// Grid A* on the map rasterised at `resolution`.
    Astar(GridSpec),
    /// PRM, multi-query.
    Prm(RoadmapParams),
    /// Lazy PRM: roadmap edges unchecked; a query checks its candidate path.
    LazyPrm(RoadmapParams),
    /// Kinodynamic RRT (the car).
    KinoRrt(KinoSpec),
}

/// RRT's and lazy RRT's own parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TreeParams {
    /// Maximum step from the nearest node towards the sample (eta).
    pub step: f64,
    /// Probability of sampling the goal instead.
    pub goal_bias: f64,
    /// Keep growing after the goal is reached, until the budget.
    pub explore: bool,
}

impl Default for TreeParams {
    /// The tutorial's: step 0.5, goal bias 0.05.
    fn default() -> Self {
        TreeParams { step: 0.5, goal_bias: 0.05, explore: false }
    }
}

/// RRT-Connect's own parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ConnectParams {
    /// Maximum step of an EXTEND.
    pub step: f64,
    /// Probability of sampling the other tree's root instead.
    pub goal_bias: f64,
}

impl Default for ConnectParams {
    fn default() -> Self {
        ConnectParams { step: 0.5, goal_bias: 0.05 }
    }
}

/// RRT*'s and Informed RRT*'s own parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct StarParams {
    /// Maximum step from the nearest node towards the sample.
    pub step: f64,
    /// Probability of sampling the goal instead.
    pub goal_bias: f64,
    /// Near-set constant gamma (the tutorial's 6.0).
    pub gamma: f64,
    /// Update descendants' costs after a rewire (off only to show the bug).
    pub propagate: bool,
    /// The near-set radius never exceeds this many steps (the tutorial's 2).
    pub radius_cap: f64,
}

impl Default for StarParams {
    fn default() -> Self {
        StarParams { step: 0.5, goal_bias: 0.05, gamma: 6.0, propagate: true, radius_cap: 2.0 }
    }
}

/// Grid A*'s own parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct GridSpec {
    /// Cell size, world units.
    pub resolution: f64,
}

impl Default for GridSpec {
    fn default() -> Self {
        GridSpec { resolution: 0.1 }
    }
}

/// PRM's and lazy PRM's own parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RoadmapParams {
    /// Milestones to place.
    pub prm_nodes: u64,
    /// Each milestone connects to this many nearest earlier ones.
    pub k: u32,
    /// Instead of `k`: connect to every earlier milestone within this distance.
    pub prm_radius: Option<f64>,
}

impl Default for RoadmapParams {
    fn default() -> Self {
        RoadmapParams { prm_nodes: 500, k: 10, prm_radius: None }
    }
}

/// Kinodynamic RRT's own parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct KinoSpec {
    /// Probability of sampling the goal state instead.
    pub goal_bias: f64,
    /// How long each candidate control is simulated, seconds.
    pub duration: f64,
    /// Candidate controls a steer draws (with `control_set = random`).
    pub controls: u32,
    /// Which controls a steer tries.
    pub control_set: ControlSetKind,
    /// Nodes metric regret compares with (0: none).
    pub regret_nodes: u32,
    /// The car's metric (`None`: Reeds-Shepp if it reverses, else Dubins).
    pub metric: Option<CarMetric>,
}

impl Default for KinoSpec {
    fn default() -> Self {
        KinoSpec {
            goal_bias: 0.05,
            duration: 1.0,
            controls: 8,
            control_set: ControlSetKind::Random,
            regret_nodes: 16,
            metric: None,
        }
    }
}

/// Which controls a kinodynamic steer tries (`--control-set`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum ControlSetKind {
    /// `controls` drawn at random.
    #[default]
    Random,
    /// The nine extremes and zeros.
    Fixed,
}

/// Where samples come from, with the parameters of the narrow-passage samplers.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "sampler", rename_all = "kebab-case")]
pub enum SamplerSpec {
    /// Uniform over the space.
    #[default]
    Uniform,
    /// The bridge test.
    Bridge(NarrowSampling),
    /// Gaussian obstacle-biased sampling.
    Gaussian(NarrowSampling),
}

/// A narrow-passage sampler's parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct NarrowSampling {
    /// Standard deviation of the pair's distance, in the space's metric.
    pub sampler_sigma: f64,
    /// Fraction of samples drawn this way; the rest are uniform.
    pub sampler_mix: f64,
}

impl Default for NarrowSampling {
    /// sigma 1.0 (twice the default step), mix 0.5.
    fn default() -> Self {
        NarrowSampling { sampler_sigma: 1.0, sampler_mix: 0.5 }
    }
}

impl SamplerSpec {
    /// The planner's sampler.
    pub fn sampler(&self) -> Sampler {
        match *self {
            SamplerSpec::Uniform => Sampler::Uniform,
            SamplerSpec::Bridge(n) => Sampler::Bridge { sigma: n.sampler_sigma, mix: n.sampler_mix },
            SamplerSpec::Gaussian(n) => Sampler::Gaussian { sigma: n.sampler_sigma, mix: n.sampler_mix },
        }
    }

    /// The spec of a planner's sampler.
    pub fn of(sampler: &Sampler) -> Self {
        match *sampler {
            Sampler::Uniform => SamplerSpec::Uniform,
            Sampler::Bridge { sigma, mix } => {
                SamplerSpec::Bridge(NarrowSampling { sampler_sigma: sigma, sampler_mix: mix })
            }
            Sampler::Gaussian { sigma, mix } => {
                SamplerSpec::Gaussian(NarrowSampling { sampler_sigma: sigma, sampler_mix: mix })
            }
        }
    }
}

impl PlannerSpec {
    /// The planner with its default parameters.
    pub fn default_for(kind: PlannerKind) -> Self {
        match kind {
            PlannerKind::Rrt => PlannerSpec::Rrt(TreeParams::default()),
            PlannerKind::LazyRrt => PlannerSpec::LazyRrt(TreeParams::default()),
            PlannerKind::RrtConnect => PlannerSpec::RrtConnect(ConnectParams::default()),
            PlannerKind::RrtStar => PlannerSpec::RrtStar(StarParams::default()),
            PlannerKind::InformedRrtStar => PlannerSpec::InformedRrtStar(StarParams::default()),
            PlannerKind::Astar => PlannerSpec::Astar(GridSpec::default()),
            PlannerKind::Prm => PlannerSpec::Prm(RoadmapParams::default()),
            PlannerKind::LazyPrm => PlannerSpec::LazyPrm(RoadmapParams::default()),
            PlannerKind::KinoRrt => PlannerSpec::KinoRrt(KinoSpec::default()),
        }
    }

    /// Which planner.
    pub fn kind(&self) -> PlannerKind {
        match self {
            PlannerSpec::Rrt(_) => PlannerKind::Rrt,
            PlannerSpec::LazyRrt(_) => PlannerKind::LazyRrt,
            PlannerSpec::RrtConnect(_) => PlannerKind::RrtConnect,
            PlannerSpec::RrtStar(_) => PlannerKind::RrtStar,
            PlannerSpec::InformedRrtStar(_) => PlannerKind::InformedRrtStar,
            PlannerSpec::Astar(_) => PlannerKind::Astar,
            PlannerSpec::Prm(_) => PlannerKind::Prm,
            PlannerSpec::LazyPrm(_) => PlannerKind::LazyPrm,
            PlannerSpec::KinoRrt(_) => PlannerKind::KinoRrt,
        }
    }

    /// The tree step (`None` for planners without one).
    pub fn step(&self) -> Option<f64> {
        match self {
            PlannerSpec::Rrt(p) | PlannerSpec::LazyRrt(p) => Some(p.step),
            PlannerSpec::RrtConnect(p) => Some(p.step),
            PlannerSpec::RrtStar(p) | PlannerSpec::InformedRrtStar(p) => Some(p.step),
            _ => None,
        }
    }

    /// Sets the tree step (planners without one ignore it).
    pub fn set_step(&mut self, step: f64) {
        match self {
            PlannerSpec::Rrt(p) | PlannerSpec::LazyRrt(p) => p.step = step,
            PlannerSpec::RrtConnect(p) => p.step = step,
            PlannerSpec::RrtStar(p) | PlannerSpec::InformedRrtStar(p) => p.step = step,
            _ => {}
        }
    }

    /// The goal bias (0 for planners that draw no goal samples).
    pub fn goal_bias(&self) -> f64 {
        match self {
            PlannerSpec::Rrt(p) | PlannerSpec::LazyRrt(p) => p.goal_bias,
            PlannerSpec::RrtConnect(p) => p.goal_bias,
            PlannerSpec::RrtStar(p) | PlannerSpec::InformedRrtStar(p) => p.goal_bias,
            PlannerSpec::KinoRrt(p) => p.goal_bias,
            PlannerSpec::Astar(_) | PlannerSpec::Prm(_) | PlannerSpec::LazyPrm(_) => 0.0,
        }
    }
}

/// The tree step a planner takes on `map` unless told otherwise: the tutorial's 0.5 for a
/// robot in the plane, and for an arm a fifth of its joint space's extent (the largest
/// distance between two configurations: `π` per wrapping joint, its range per limited one,
/// combined as the metric does), as OMPL's planners take a fifth of the space's extent. A
/// joint space's extent grows with the number of joints; a fixed step would not.
pub fn default_step(map: &Map) -> f64 {
    match &map.robot {
        crate::map::RobotSpec::Arm(arm) => {
            let extent = (0..arm.links.len())
                .map(|i| match arm.limit(i) {
                    Some([lo, hi]) => (hi - lo).powi(2),
                    None => std::f64::consts::PI.powi(2),
                })
                .sum::<f64>()
                .sqrt();
            0.2 * extent
        }
        _ => DEFAULT_STEP,
    }
}

/// The tutorial's step (`step = 0.5`).
pub const DEFAULT_STEP: f64 = 0.5;

impl RunSpec {
    /// The tutorial's defaults on `map`: RRT, step 0.5 (an arm's: [`default_step`]), goal
    /// bias 0.05, 5000 iterations, 200 shortcut attempts.
    pub fn defaults(map: &Map) -> Self {
        Self::for_planner(map, PlannerKind::Rrt)
    }

    /// The defaults of `planner` with goal tolerance `goal_tol`.
    pub fn base(planner: PlannerKind, goal_tol: f64) -> Self {
        RunSpec {
            planner: PlannerSpec::default_for(planner),
            rng: RngKind::Chacha,
            seed: 0,
            goal_tol,
            max_iter: 5000,
            time_limit: None,
            nn: NnKind::KdTree,
            sampler: SamplerSpec::Uniform,
            shortcut: 200,
            shortcut_seed: None,
            edge_check: EdgeCheck::Certified,
            edge_resolution: None,
            rotation_weight: None,
            v_max: None,
            a_max: None,
            trajectory_dt: DEFAULT_TRAJECTORY_DT,
            replan: None,
        }
    }

    /// The defaults on `map` with `planner` and its default parameters (the step of
    /// [`default_step`]).
    pub fn for_planner(map: &Map, planner: PlannerKind) -> Self {
        let mut spec = Self::base(planner, map.goal_tolerance);
        spec.planner.set_step(default_step(map));
        spec
    }

    /// Which planner.
    pub fn kind(&self) -> PlannerKind {
        self.planner.kind()
    }

    /// The time-parameterisation limits (`None`: no smoothing).
    pub fn timing(&self) -> Option<Limits> {
        match (&self.v_max, &self.a_max) {
            (Some(v), Some(a)) => Some(Limits { v_max: v.clone(), a_max: a.clone() }),
            _ => None,
        }
    }

    /// Shortcut attempts this run makes: none for kinodynamic RRT (a straight shortcut is not
    /// a trajectory the car can drive).
    pub fn effective_shortcut(&self) -> u32 {
        if self.kind() == PlannerKind::KinoRrt {
            0
        } else {
            self.shortcut
        }
    }

    /// The shortcut seed: as given, else 0 in python mode (the tutorial's `shortcut(path,
    /// seed=0)`), else derived from the run seed.
    pub fn resolved_shortcut_seed(&self) -> u64 {
        self.shortcut_seed.unwrap_or(match self.rng {
            RngKind::Python => 0,
            RngKind::Chacha => shortcut_seed_for(self.seed),
        })
    }

    /// The tree planners' parameters of this run (RRT, lazy RRT, RRT-Connect; the base of RRT*).
    pub fn rrt_params(&self) -> RrtParams {
        let explore = matches!(&self.planner, PlannerSpec::Rrt(p) | PlannerSpec::LazyRrt(p) if p.explore);
        RrtParams {
            step: self.planner.step().unwrap_or(0.5),
            goal_bias: self.planner.goal_bias(),
            max_iter: self.max_iter,
            time_limit: self.time_limit,
            explore,
            nn: self.nn,
            sampler: self.sampler.sampler(),
        }
    }

    /// The RRT* parameters of this run (the radius form follows the random source: the
    /// tutorial's `n + 1` form in python mode).
    pub fn star_params(&self) -> crate::planner::RrtStarParams {
        let star = match &self.planner {
            PlannerSpec::RrtStar(p) | PlannerSpec::InformedRrtStar(p) => p.clone(),
            _ => StarParams::default(),
        };
        crate::planner::RrtStarParams {
            base: self.rrt_params(),
            gamma: star.gamma,
            propagate: star.propagate,
            radius_cap: star.radius_cap,
            radius_form: match self.rng {
                RngKind::Python => crate::planner::rrt_star::RadiusForm::Tutorial,
                RngKind::Chacha => crate::planner::rrt_star::RadiusForm::Standard,
            },
            informed: self.kind() == PlannerKind::InformedRrtStar,
        }
    }

    /// The PRM parameters of this run.
    pub fn prm_params(&self) -> crate::planner::prm::PrmParams {
        let r = match &self.planner {
            PlannerSpec::Prm(r) | PlannerSpec::LazyPrm(r) => r.clone(),
            _ => RoadmapParams::default(),
        };
        crate::planner::prm::PrmParams {
            nodes: r.prm_nodes,
            k: r.k,
            radius: r.prm_radius,
            max_draws: self.max_iter,
            sampler: self.sampler.sampler(),
            lazy: self.kind() == PlannerKind::LazyPrm,
            time_limit: self.time_limit,
        }
    }

    /// Grid A*'s cell size (its default for other planners: replanning's LPA* grid).
    pub fn resolution(&self) -> f64 {
        match &self.planner {
            PlannerSpec::Astar(g) => g.resolution,
            _ => GridSpec::default().resolution,
        }
    }

    /// The kinodynamic RRT parameters of this run.
    pub fn kino_params(&self) -> KinoRrtParams {
        let k = match &self.planner {
            PlannerSpec::KinoRrt(k) => k.clone(),
            _ => KinoSpec::default(),
        };
        KinoRrtParams {
            goal_bias: k.goal_bias,
            max_iter: self.max_iter,
            time_limit: self.time_limit,
            nn: self.nn,
            duration: k.duration,
            controls: match k.control_set {
                ControlSetKind::Random => ControlSet::Random(k.controls),
                ControlSetKind::Fixed => ControlSet::Fixed,
            },
            regret_nodes: k.regret_nodes,
            sampler: self.sampler.sampler(),
        }
    }

    /// The car's metric, when the run names one.
    pub fn metric(&self) -> Option<CarMetric> {
        match &self.planner {
            PlannerSpec::KinoRrt(k) => k.metric,
            _ => None,
        }
    }

    /// The spec as recorded: the shortcut as made and its seed resolved, so a recording names
    /// the run it holds whatever defaulted.
    pub fn resolved(&self) -> RunSpec {
        RunSpec {
            shortcut: self.effective_shortcut(),
            shortcut_seed: Some(self.resolved_shortcut_seed()),
            ..self.clone()
        }
    }

    /// The spec serialised: every key, defaults included (an object).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self.resolved()).unwrap_or_default()
    }

    /// The parameters a recording of this run carries (the header's and `run_started`'s): the
    /// spec serialised, plus what a check derived at run time (`derived_edge_step`, the
    /// workspace distance between checked states `--edge-check derived` chose).
    pub fn recorded_params(&self, derived_edge_step: Option<f64>) -> serde_json::Value {
        let mut v = self.to_json();
        if let (Some(step), Some(o)) = (derived_edge_step, v.as_object_mut()) {
            o.insert(DERIVED_EDGE_STEP.into(), step.into());
        }
        v
    }

    /// Reads a spec from its serialised form (a spec file, a recording's parameters). A key
    /// the run does not have is an error naming it (another planner's parameter, or none at
    /// all), except what a check derived at run time.
    pub fn from_json(value: &serde_json::Value) -> Result<Self, ParamError> {
        let spec: RunSpec = serde_json::from_value(value.clone()).map_err(|e| explain(value, &e))?;
        let kept = serde_json::to_value(&spec).unwrap_or_default();
        let given = value.as_object().map(|o| o.keys().cloned().collect::<Vec<_>>()).unwrap_or_default();
        if let Some(key) = given.into_iter().find(|k| k != DERIVED_EDGE_STEP && kept.get(k).is_none()) {
            let hint = if known_keys().contains(&key.as_str()) {
                format!(
                    "has no effect on this run (planner {}, sampler {})",
                    spec.kind().name(),
                    spec.sampler.sampler().name()
                )
            } else {
                "is not a parameter".to_string()
            };
            return Err(ParamError::new(key, hint));
        }
        Ok(spec)
    }

    /// Sets the parameter `key` (the snake_case of its flag) to `value` as a flag would.
    /// `planner` and `sampler` switch the variant (its parameters at their defaults, common
    /// ones kept). Returns [`SetOutcome::NoEffect`] when the run has no such parameter (a
    /// resolution for RRT, a sigma for the uniform sampler); errors name an unknown key or a
    /// bad value.
    pub fn set(&mut self, key: &str, value: &str) -> Result<SetOutcome, ParamError> {
        let mut v = serde_json::to_value(&*self).unwrap_or_default();
        let Some(o) = v.as_object_mut() else { return Err(ParamError::new(key, "the spec is not an object")) };
        if key == "planner" || key == "sampler" {
            let tagged = match key {
                "planner" => object_keys(serde_json::to_value(&self.planner).unwrap_or_default()),
                _ => object_keys(serde_json::to_value(self.sampler).unwrap_or_default()),
            };
            for k in tagged {
                o.remove(&k);
            }
            o.insert(key.into(), value.into());
        } else {
            let Some(old) = o.get(key) else {
                return if known_keys().contains(&key) {
                    Ok(SetOutcome::NoEffect)
                } else {
                    Err(ParamError::new(key, "is not a parameter"))
                };
            };
            let parsed = parse_like(old, value)
                .ok_or_else(|| ParamError::new(key, format!("{value:?} is not a valid value")))?;
            o.insert(key.into(), parsed);
        }
        *self = RunSpec::from_json(&v)?;
        Ok(SetOutcome::Set)
    }
}

/// What [`RunSpec::set`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SetOutcome {
    /// The parameter has the new value.
    Set,
    /// The run has no such parameter (another planner's or sampler's): nothing changed.
    NoEffect,
}

/// The recorded key of the step `--edge-check derived` chose.
pub const DERIVED_EDGE_STEP: &str = "derived_edge_step";

/// Every parameter key of every planner and sampler, in a fixed order.
pub fn known_keys() -> Vec<&'static str> {
    let mut keys: Vec<&'static str> = Vec::new();
    let mut add = |v: serde_json::Value| {
        if let Some(o) = v.as_object() {
            for k in o.keys() {
                if let Some(known) = KEYS.iter().find(|s| **s == k.as_str()) {
                    if !keys.contains(known) {
                        keys.push(known);
                    }
                }
            }
        }
    };
    for kind in PlannerKind::EVERY {
        let mut spec = RunSpec::base(kind, 1.0);
        spec.sampler = SamplerSpec::Bridge(NarrowSampling::default());
        add(serde_json::to_value(&spec).unwrap_or_default());
    }
    keys
}

/// Every key a spec can hold, the planner and sampler tags first.
pub(crate) const KEYS: &[&str] = &[
    "planner",
    "rng",
    "seed",
    "step",
    "goal_bias",
    "explore",
    "gamma",
    "propagate",
    "radius_cap",
    "resolution",
    "prm_nodes",
    "k",
    "prm_radius",
    "duration",
    "controls",
    "control_set",
    "regret_nodes",
    "metric",
    "goal_tol",
    "max_iter",
    "time_limit",
    "nn",
    "sampler",
    "sampler_sigma",
    "sampler_mix",
    "shortcut",
    "shortcut_seed",
    "edge_check",
    "edge_resolution",
    "rotation_weight",
    "v_max",
    "a_max",
    "trajectory_dt",
    "replan",
];

fn object_keys(v: serde_json::Value) -> Vec<String> {
    v.as_object().map(|o| o.keys().cloned().collect()).unwrap_or_default()
}

/// `value` parsed as the kind of value `old` is (a number for a number or an unset option, a
/// bool for a bool, a name for a name, numbers with commas for a list).
fn parse_like(old: &serde_json::Value, value: &str) -> Option<serde_json::Value> {
    use serde_json::Value as V;
    let number = |s: &str| -> Option<V> {
        if let Ok(u) = s.parse::<u64>() {
            return Some(u.into());
        }
        s.parse::<f64>().ok().filter(|f| f.is_finite()).and_then(|f| serde_json::Number::from_f64(f).map(V::Number))
    };
    match old {
        V::Bool(_) => value.parse::<bool>().ok().map(V::Bool),
        V::Number(_) => number(value),
        V::String(_) => Some(value.into()),
        V::Array(_) => value.split(',').map(|s| number(s.trim())).collect::<Option<Vec<_>>>().map(V::Array),
        V::Null if value == "none" => Some(V::Null),
        V::Null => number(value)
            .or_else(|| value.split(',').map(|s| number(s.trim())).collect::<Option<Vec<_>>>().map(V::Array))
            .or_else(|| Some(value.into())),
        V::Object(_) => None,
    }
}

/// The error of reading `value` as a spec, naming the key at fault: serde's messages do not
/// (the planner's and sampler's keys are flattened), so each key is tried alone on the
/// defaults of the planner `value` names.
fn explain(value: &serde_json::Value, e: &serde_json::Error) -> ParamError {
    let Some(o) = value.as_object() else {
        return ParamError::new("spec", format!("must be a table of parameters: {e}"));
    };
    let planner = o.get("planner").and_then(|p| p.as_str()).unwrap_or("rrt");
    let Some(kind) = PlannerKind::from_name(planner) else {
        return ParamError::new("planner", format!("unknown planner {planner:?}"));
    };
    let base = serde_json::to_value(RunSpec::base(kind, 1.0)).unwrap_or_default();
    for (k, v) in o {
        let mut one = base.clone();
        if let Some(b) = one.as_object_mut() {
            if k == "sampler" {
                b.remove("sampler_sigma");
                b.remove("sampler_mix");
            }
            b.insert(k.clone(), v.clone());
        }
        if let Err(e) = serde_json::from_value::<RunSpec>(one) {
            return ParamError::new(k.clone(), e.to_string());
        }
    }
    ParamError::new("spec", e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_planners_spec_serialises_once_and_reads_back() {
        for kind in PlannerKind::EVERY {
            let spec = RunSpec::base(kind, 0.5);
            let v = spec.to_json();
            assert_eq!(v["planner"], kind.name());
            assert!(v.get("shortcut_seed").is_some_and(|s| s.is_u64()), "the shortcut seed is recorded resolved");
            let back = RunSpec::from_json(&v).unwrap();
            assert_eq!(back, spec.resolved(), "{kind:?}");
        }
    }

    #[test]
    fn a_run_records_only_the_parameters_that_act_on_it() {
        let rrt = RunSpec::base(PlannerKind::Rrt, 0.5).to_json();
        assert!(rrt.get("step").is_some() && rrt.get("gamma").is_none() && rrt.get("prm_nodes").is_none());
        assert!(rrt.get("sampler_sigma").is_none(), "the uniform sampler has no sigma");
        let prm = RunSpec::base(PlannerKind::Prm, 0.5).to_json();
        assert!(prm.get("step").is_none() && prm.get("k").is_some());
        let mut bridged = RunSpec::base(PlannerKind::RrtStar, 0.5);
        bridged.set("sampler", "bridge").unwrap();
        let v = bridged.to_json();
        assert_eq!(
            (v["sampler"].as_str(), v["sampler_mix"].as_f64(), v["gamma"].as_f64()),
            (Some("bridge"), Some(0.5), Some(6.0))
        );
    }

    #[test]
    fn set_takes_any_parameter_by_its_name_and_says_when_it_has_no_effect() {
        let mut spec = RunSpec::base(PlannerKind::Rrt, 0.5);
        assert_eq!(spec.set("step", "2").unwrap(), SetOutcome::Set);
        assert_eq!(spec.planner.step(), Some(2.0));
        assert_eq!(spec.set("explore", "true").unwrap(), SetOutcome::Set);
        assert_eq!(spec.set("edge_check", "derived").unwrap(), SetOutcome::Set);
        assert_eq!(spec.edge_check, EdgeCheck::Derived);
        assert_eq!(spec.set("time_limit", "0.5").unwrap(), SetOutcome::Set);
        assert_eq!(spec.time_limit, Some(0.5));
        assert_eq!(spec.set("gamma", "4").unwrap(), SetOutcome::NoEffect);
        assert_eq!(spec.set("sampler_sigma", "1").unwrap(), SetOutcome::NoEffect);
        assert_eq!(spec.set("planner", "rrt-star").unwrap(), SetOutcome::Set);
        assert_eq!(spec.kind(), PlannerKind::RrtStar);
        assert_eq!(spec.time_limit, Some(0.5), "common parameters survive a change of planner");
        assert_eq!(spec.set("gamma", "4").unwrap(), SetOutcome::Set);
        assert_eq!(spec.star_params().gamma, 4.0);
        assert_eq!(spec.set("colour", "red").unwrap_err().name, "colour");
        assert_eq!(spec.set("gamma", "lots").unwrap_err().name, "gamma");
        assert_eq!(spec.set("planner", "rrt-sharp").unwrap_err().name, "planner");
        assert_eq!(spec.set("edge_check", "psychic").unwrap_err().name, "edge_check");
    }

    #[test]
    fn a_spec_file_key_that_does_not_apply_is_named() {
        let mut v = RunSpec::base(PlannerKind::Rrt, 0.5).to_json();
        v["gamma"] = 4.0.into();
        let e = RunSpec::from_json(&v).unwrap_err();
        assert_eq!(e.name, "gamma");
        assert!(e.message.contains("no effect"), "{e}");
        let mut v = RunSpec::base(PlannerKind::Rrt, 0.5).to_json();
        v["colour"] = "red".into();
        assert!(RunSpec::from_json(&v).unwrap_err().message.contains("not a parameter"));
        let mut v = RunSpec::base(PlannerKind::Rrt, 0.5).to_json();
        v[DERIVED_EDGE_STEP] = 0.25.into();
        assert!(RunSpec::from_json(&v).is_ok(), "what a check derived is not an input, and not an error");
        let mut v = RunSpec::base(PlannerKind::Rrt, 0.5).to_json();
        v["step"] = "long".into();
        assert_eq!(RunSpec::from_json(&v).unwrap_err().name, "step");
    }

    #[test]
    fn every_key_is_known_and_in_the_fixed_order() {
        let keys = known_keys();
        for kind in PlannerKind::EVERY {
            let v = RunSpec::base(kind, 0.5).recorded_params(Some(0.1));
            for k in v.as_object().unwrap().keys() {
                assert!(keys.contains(&k.as_str()) || k == DERIVED_EDGE_STEP, "{k} is missing from KEYS");
            }
        }
    }
}
