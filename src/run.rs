//! One complete run on a map: planner, then shortcutting, with every input in one value.
//!
//! [`RunSpec`] is what a recording's header describes; [`execute`] runs it against any sink.
//! `plan`, `bench` and (later) `verify` all go through here, so they cannot disagree.

use crate::collision::{ObstacleWorld, PointRobot};
use crate::map::Map;
use crate::nn::NnKind;
use crate::planner::{plan_rrt, ParamError, PlanResult, Problem, RrtParams};
use crate::postprocess::{shortcut, shortcut_seed_for};
use crate::recording::{fnv1a_hex, RunHeader, VERSION};
use crate::rng::{ChaChaSource, PlannerRng, PythonRandom, RngKind};
use crate::sink::EventSink;
use crate::space::Point2Space;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Planners that can be run on a map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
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
        }
    }

    /// Every planner.
    pub const ALL: [PlannerKind; 6] = [
        PlannerKind::Rrt,
        PlannerKind::RrtConnect,
        PlannerKind::RrtStar,
        PlannerKind::InformedRrtStar,
        PlannerKind::Astar,
        PlannerKind::Prm,
    ];

    /// Whether the planner is RRT* or a variant of it (takes `gamma` and `propagate`).
    pub fn is_star(self) -> bool {
        matches!(self, PlannerKind::RrtStar | PlannerKind::InformedRrtStar)
    }

    /// The planner called `name` (as in files and on the command line).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Whether the planner runs to its budget (anytime) rather than stopping at a first path.
    pub fn is_anytime(self) -> bool {
        self.is_star()
    }
}

/// Every input of a run besides the map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    /// The planner.
    pub planner: PlannerKind,
    /// The random source.
    pub rng: RngKind,
    /// The seed.
    pub seed: u64,
    /// Planner parameters.
    pub params: RrtParams,
    /// Goal tolerance (the map's unless overridden).
    pub goal_tol: f64,
    /// Shortcut attempts (0: none).
    pub shortcut: u32,
    /// Shortcut seed (resolved: see [`RunSpec::resolved_shortcut_seed`]).
    pub shortcut_seed: Option<u64>,
    /// RRT* near-set constant.
    pub gamma: f64,
    /// RRT* cost propagation after a rewire.
    pub propagate: bool,
    /// Grid A* cell size.
    pub resolution: f64,
    /// PRM milestones.
    pub prm_nodes: u64,
    /// PRM neighbours per milestone.
    pub k: u32,
    /// PRM connection radius (instead of `k`).
    pub prm_radius: Option<f64>,
}

impl RunSpec {
    /// The tutorial's defaults on `map`: RRT, step 0.5, goal bias 0.05, 5000 iterations,
    /// 200 shortcut attempts.
    pub fn defaults(map: &Map) -> Self {
        RunSpec {
            planner: PlannerKind::Rrt,
            rng: RngKind::Chacha,
            seed: 0,
            params: RrtParams::default(),
            goal_tol: map.goal_tolerance,
            shortcut: 200,
            shortcut_seed: None,
            gamma: 6.0,
            propagate: true,
            resolution: 0.1,
            prm_nodes: 500,
            k: 10,
            prm_radius: None,
        }
    }

    /// The RRT* parameters of this run (the radius form follows the random source: the
    /// tutorial's `n + 1` form in python mode).
    pub fn star_params(&self) -> crate::planner::RrtStarParams {
        crate::planner::RrtStarParams {
            base: self.params.clone(),
            gamma: self.gamma,
            propagate: self.propagate,
            radius_form: match self.rng {
                RngKind::Python => crate::planner::rrt_star::RadiusForm::Tutorial,
                RngKind::Chacha => crate::planner::rrt_star::RadiusForm::Standard,
            },
            informed: self.planner == PlannerKind::InformedRrtStar,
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

    /// Checks the parameters; errors name the parameter.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.params.validate()?;
        if self.planner.is_star() {
            self.star_params().validate()?;
        }
        if self.planner == PlannerKind::Prm {
            crate::planner::prm::PrmParams {
                nodes: self.prm_nodes,
                k: self.k,
                radius: self.prm_radius,
                max_draws: self.params.max_iter,
            }
            .validate()?;
        }
        if self.planner == PlannerKind::Astar && !(self.resolution.is_finite() && self.resolution > 0.0) {
            return Err(ParamError::new("resolution", format!("must be a finite number > 0, got {}", self.resolution)));
        }
        if !(self.goal_tol.is_finite() && self.goal_tol > 0.0) {
            return Err(ParamError::new("goal_tol", format!("must be a finite number > 0, got {}", self.goal_tol)));
        }
        Ok(())
    }

    /// The parameters as recorded (`params` of the header and of `run_started`).
    pub fn params_json(&self) -> serde_json::Value {
        let mut v = serde_json::json!({
            "step": self.params.step,
            "goal_bias": self.params.goal_bias,
            "goal_tol": self.goal_tol,
            "max_iter": self.params.max_iter,
            "time_limit": self.params.time_limit,
            "explore": self.params.explore,
            "nn": self.params.nn,
            "shortcut": self.shortcut,
            "shortcut_seed": self.resolved_shortcut_seed(),
        });
        if let Some(o) = v.as_object_mut() {
            if self.planner.is_star() {
                o.insert("gamma".into(), self.gamma.into());
                o.insert("propagate".into(), self.propagate.into());
            }
            if self.planner == PlannerKind::Astar {
                o.insert("resolution".into(), self.resolution.into());
            }
            if self.planner == PlannerKind::Prm {
                o.insert("prm_nodes".into(), self.prm_nodes.into());
                o.insert("k".into(), self.k.into());
                if let Some(r) = self.prm_radius {
                    o.insert("prm_radius".into(), r.into());
                }
            }
        }
        v
    }

    /// The canonical command that reproduces this run (`map` as the user gave it). Recorded
    /// instead of the raw argv, so output paths and display flags (`--json`) never change a
    /// recording's bytes.
    pub fn command_line(&self, map: &str) -> Vec<String> {
        let mut c: Vec<String> =
            ["rrtrace", "plan", "--map", map, "--planner", self.planner.name()].map(String::from).to_vec();
        let mut arg = |k: &str, v: String| {
            c.push(format!("--{k}"));
            c.push(v);
        };
        arg("seed", self.seed.to_string());
        arg("rng", self.rng.name().to_string());
        arg("step", self.params.step.to_string());
        arg("goal-bias", self.params.goal_bias.to_string());
        arg("goal-tol", self.goal_tol.to_string());
        arg("max-iter", self.params.max_iter.to_string());
        if let Some(t) = self.params.time_limit {
            arg("time-limit", t.to_string());
        }
        arg("nn", if self.params.nn == NnKind::Linear { "linear" } else { "kd-tree" }.to_string());
        arg("shortcut", self.shortcut.to_string());
        arg("shortcut-seed", self.resolved_shortcut_seed().to_string());
        if self.planner == PlannerKind::Astar {
            arg("resolution", self.resolution.to_string());
        }
        if self.planner == PlannerKind::Prm {
            arg("prm-nodes", self.prm_nodes.to_string());
            arg("k", self.k.to_string());
            if let Some(r) = self.prm_radius {
                arg("prm-radius", r.to_string());
            }
        }
        if self.planner.is_star() {
            arg("gamma", self.gamma.to_string());
            if !self.propagate {
                c.push("--no-propagate".into());
            }
        }
        if self.params.explore {
            c.push("--explore".into());
        }
        c
    }

    /// The header a recording of this run carries.
    pub fn header(&self, map: &Map, command_line: Vec<String>) -> RunHeader {
        RunHeader {
            rrtrace_version: VERSION.to_string(),
            format_version: crate::event::FORMAT_VERSION,
            planner: self.planner.name().to_string(),
            space: "point2".to_string(),
            rng: self.rng.name().to_string(),
            seed: self.seed,
            params: self.params_json(),
            map_name: map.name.clone(),
            map_hash: fnv1a_hex(map.source.as_bytes()),
            map_source: map.source.clone(),
            command_line,
        }
    }

    /// Rebuilds a spec from a recording's header (for `verify`).
    pub fn from_header(h: &RunHeader) -> Result<Self, ParamError> {
        let p = &h.params;
        let f =
            |k: &str| p.get(k).and_then(|v| v.as_f64()).ok_or_else(|| ParamError::new(k, "missing from the recording"));
        let u =
            |k: &str| p.get(k).and_then(|v| v.as_u64()).ok_or_else(|| ParamError::new(k, "missing from the recording"));
        let Some(planner) = PlannerKind::from_name(&h.planner) else {
            return Err(ParamError::new("planner", format!("unknown planner {:?}", h.planner)));
        };
        let rng = match h.rng.as_str() {
            "chacha" => RngKind::Chacha,
            "python" => RngKind::Python,
            other => return Err(ParamError::new("rng", format!("unknown random source {other:?}"))),
        };
        let nn: NnKind = serde_json::from_value(p.get("nn").cloned().unwrap_or_default()).unwrap_or_default();
        Ok(RunSpec {
            planner,
            rng,
            seed: h.seed,
            params: RrtParams {
                step: f("step")?,
                goal_bias: f("goal_bias")?,
                max_iter: u("max_iter")?,
                time_limit: p.get("time_limit").and_then(|v| v.as_f64()),
                explore: p.get("explore").and_then(|v| v.as_bool()).unwrap_or(false),
                nn,
            },
            goal_tol: f("goal_tol")?,
            shortcut: u("shortcut")? as u32,
            shortcut_seed: Some(u("shortcut_seed")?),
            gamma: p.get("gamma").and_then(|v| v.as_f64()).unwrap_or(6.0),
            propagate: p.get("propagate").and_then(|v| v.as_bool()).unwrap_or(true),
            resolution: p.get("resolution").and_then(|v| v.as_f64()).unwrap_or(0.1),
            prm_nodes: p.get("prm_nodes").and_then(|v| v.as_u64()).unwrap_or(500),
            k: p.get("k").and_then(|v| v.as_u64()).unwrap_or(10) as u32,
            prm_radius: p.get("prm_radius").and_then(|v| v.as_f64()),
        })
    }
}

/// What a run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutput {
    /// The planner's result.
    pub result: PlanResult<[f64; 2]>,
    /// The shortcut path (when solved and shortcutting is on).
    pub shortcut_path: Option<Vec<[f64; 2]>>,
    /// Wall-clock planning time in seconds (planner only, not shortcutting or I/O).
    pub planning_seconds: f64,
}

impl RunOutput {
    /// Raw path length.
    pub fn path_length(&self) -> Option<f64> {
        self.result.path().map(polyline_length)
    }
    /// Shortcut path length.
    pub fn shortcut_length(&self) -> Option<f64> {
        self.shortcut_path.as_deref().map(polyline_length)
    }
}

/// Length of a 2D polyline (the point space's metric).
pub fn polyline_length(path: &[[f64; 2]]) -> f64 {
    path.windows(2).map(|w| crate::space::python_dist(&w[0], &w[1])).sum()
}

/// Runs `spec` on `map` (whose obstacles are `world`), recording into `sink`.
pub fn execute<S: EventSink<[f64; 2]>>(
    map: &Map,
    world: &ObstacleWorld,
    spec: &RunSpec,
    sink: &mut S,
) -> Result<RunOutput, ParamError> {
    spec.validate()?;
    let space = Point2Space::new(map.bounds);
    let robot = PointRobot { world };
    let problem =
        Problem { space: &space, checker: &robot, start: map.start, goal: map.goal, goal_tolerance: spec.goal_tol };
    match spec.rng {
        RngKind::Chacha => finish(
            &problem,
            spec,
            &mut ChaChaSource::new(spec.seed),
            ChaChaSource::new(spec.resolved_shortcut_seed()),
            &map.queries,
            sink,
        ),
        RngKind::Python => finish(
            &problem,
            spec,
            &mut PythonRandom::new(spec.seed),
            PythonRandom::new(spec.resolved_shortcut_seed()),
            &map.queries,
            sink,
        ),
    }
}

fn finish<R: PlannerRng, S: EventSink<[f64; 2]>>(
    problem: &Problem<'_, Point2Space, PointRobot<'_>>,
    spec: &RunSpec,
    rng: &mut R,
    mut shortcut_rng: R,
    queries: &[crate::map::Query],
    sink: &mut S,
) -> Result<RunOutput, ParamError> {
    let started = Instant::now();
    let result = match spec.planner {
        PlannerKind::Rrt => plan_rrt(problem, &spec.params, rng, sink)?,
        PlannerKind::RrtConnect => crate::planner::plan_rrt_connect(problem, &spec.params, rng, sink)?,
        PlannerKind::RrtStar | PlannerKind::InformedRrtStar => {
            crate::planner::plan_rrt_star(problem, &spec.star_params(), rng, sink)?
        }
        PlannerKind::Prm => {
            let params = crate::planner::prm::PrmParams {
                nodes: spec.prm_nodes,
                k: spec.k,
                radius: spec.prm_radius,
                max_draws: spec.params.max_iter,
            };
            let mut all = vec![(problem.start, problem.goal)];
            all.extend(queries.iter().map(|q| (q.start, q.goal)));
            crate::planner::prm::plan(problem.space, problem.checker, &all, &params, rng, sink)?
        }
        PlannerKind::Astar => {
            let params = crate::planner::grid_astar::GridParams {
                resolution: spec.resolution,
                max_expansions: spec.params.max_iter,
            };
            let bounds = problem.space.bounds;
            crate::planner::grid_astar::plan(
                problem.checker.world,
                &bounds,
                problem.start,
                problem.goal,
                &params,
                spec.seed,
                sink,
            )?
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
    Ok(RunOutput { result, shortcut_path, planning_seconds })
}
