//! rrtrace: sampling-based motion planners (the RRT family), fully instrumented.
//!
//! Data flows one way (see ARCHITECTURE.md):
//! `map` → `space` + `collision` → `planner` → [`event::Event`]s → `sink` (MCAP, .rrd);
//! files → `read` → events again, for analysis, diffing and conversion.
//!
//! ```
//! use rrtrace::prelude::*;
//! let map = Map::parse(include_str!("../maps/tutorial.toml"), "tutorial.toml").unwrap();
//! let world = ObstacleWorld::new(&map.obstacles);
//! let space = Point2Space::new(map.bounds);
//! let robot = PointRobot { world: &world };
//! let (start, goal) = ([map.start[0], map.start[1]], [map.goal[0], map.goal[1]]);
//! let problem = Problem { space: &space, checker: &robot, start, goal, goal_tolerance: map.goal_tolerance };
//! let mut events = VecSink::default();
//! let result = plan_rrt(&problem, &RrtParams::default(), &mut ChaChaSource::new(0), &mut events).unwrap();
//! assert!(result.path().is_some());
//! assert_eq!(events.0.iter().filter(|e| e.kind() == EventKind::Sample).count() as u64, result.iterations);
//!
//! // RRT* on the same problem: anytime, its best cost only improves.
//! let params = RrtStarParams { base: RrtParams { max_iter: 500, ..RrtParams::default() }, ..RrtStarParams::default() };
//! let star = plan_rrt_star(&problem, &params, &mut ChaChaSource::new(0), &mut ()).unwrap();
//! assert!(star.improvements.windows(2).all(|w| w[1].1 < w[0].1));
//! // A whole run as the CLI does it, with any planner (here PRM), into no sink.
//! let spec = rrtrace::run::RunSpec::for_planner(&map, rrtrace::run::PlannerKind::Prm);
//! assert!(rrtrace::run::execute(&map, &spec, &mut ()).unwrap().result.path().is_some());
//!
//! // Any robot through the same pipeline: the map names it, the scenario builds its space
//! // and certified checker (here a seven-joint arm).
//! let arm = Map::parse(include_str!("../maps/arm7.toml"), "arm7.toml").unwrap();
//! let spec = rrtrace::run::RunSpec::for_planner(&arm, rrtrace::run::PlannerKind::RrtConnect);
//! let out = rrtrace::run::execute(&arm, &spec, &mut ()).unwrap();
//! assert_eq!(out.result.path().unwrap()[0].len(), 7);
//! ```

/// The README's Rust snippets, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

/// The reference's Rust snippets (docs/reference.md), compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../docs/reference.md")]
pub struct ReferenceDoctests;

// The layers, each a crate of this workspace (see ARCHITECTURE.md): the data model and
// recorder (`rrtrace-core`), the planners and robots (`rrtrace-plan`), the `.rrd` view
// (`rrtrace-rrd`), the analyses and pictures (`rrtrace-views`). Their modules appear here
// under one path, so `rrtrace::event` is the core's event module.
pub use rrtrace_core::{
    angle, emit, event, format, geometry, interrupt, jsonl, map, nn, proto, recording, rng, space, summary, view,
};
pub use rrtrace_plan::{bench, collision, planner, postprocess, replan, run, scenario, with_problem};
pub use rrtrace_views::{analyze, html, render};

#[doc(hidden)]
pub mod fuzz_targets;

/// Event sinks: the core's (MCAP, in-memory, fan-out) and, with the `rrd` feature, the `.rrd` view.
pub mod sink {
    pub use rrtrace_core::sink::*;
    #[cfg(feature = "rrd")]
    pub use rrtrace_rrd::sink::{RrdSink, PATH_TIME_TIMELINE};
}

/// Readers: MCAP and its validator, and, with the `rrd` feature, the `.rrd` decoder.
pub mod read {
    pub use rrtrace_core::read::*;
    #[cfg(feature = "rrd")]
    pub use rrtrace_rrd::read::rrd_content;
}

/// The recorder for planners outside this crate, and, with the `rrd` feature, its `.rrd` view.
pub mod recorder {
    pub use rrtrace_core::recorder::*;
    #[cfg(feature = "rrd")]
    pub use rrtrace_rrd::RecorderRrd;
}

/// The names most programs need.
pub mod prelude {
    pub use crate::collision::{MotionChecker, ObstacleWorld, PointRobot};
    pub use crate::event::{Event, EventKind, OutcomeKind};
    pub use crate::map::Map;
    pub use crate::planner::{
        plan_rrt, plan_rrt_connect, plan_rrt_star, Outcome, PlanResult, Problem, RrtParams, RrtStarParams,
    };
    pub use crate::rng::{ChaChaSource, PlannerRng, PythonRandom, RngKind};
    pub use crate::sink::{CountingSink, EventSink, McapSink, RecordingSink, VecSink};
    pub use crate::space::{Point2Space, State, StateSpace};
    #[cfg(feature = "rrd")]
    pub use rrtrace_rrd::RecorderRrd;
}
