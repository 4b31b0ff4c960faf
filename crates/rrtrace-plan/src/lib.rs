//! rrtrace-plan: the planners and the robots they plan for, above `rrtrace-core`.
//!
//! A map names its robot; [`scenario::Scenario`] and [`with_problem!`] build the robot's state
//! space and certified motion checker ([`collision`]) and run one generic body with them.
//! Planners ([`planner`]: RRT, RRT-Connect, RRT*, Informed RRT*, PRM, lazy RRT and PRM, grid
//! A*, kinodynamic RRT) are generic over the space, the checker and an
//! [`EventSink`](rrtrace_core::sink::EventSink); [`run`] is one complete run (planner,
//! shortcutting, time parameterisation) from a [`run::RunSpec`], [`bench`] a grid of runs over
//! seeds, and [`replan`] a robot following its path among moving obstacles.

// The core's modules under their own names, so this crate's paths (and its macros'
// `$crate::space`, `$crate::map`) read as the core's.
#[doc(no_inline)]
pub use rrtrace_core::{angle, emit, event, format, geometry, interrupt, map, nn, recording, rng, sink, space, view};

pub mod bench;
pub mod collision;
pub mod planner;
pub mod postprocess;
pub mod replan;
pub mod run;
pub mod scenario;
pub mod spec;
