//! rrtrace-views: what people look at in a recording, above the core and the planners.
//! [`analyze`] answers questions from event streams (summaries, node life, diffs, snapshots,
//! Voronoi bias, regions over time, tunnelling edges); [`render`] draws them (SVG and PNG
//! through resvg, GIFs, configuration space, plots); [`html`] writes one self-contained page
//! that replays a recording in a browser.

// The lower layers' modules under their own names, so this crate's paths read as theirs.
#[doc(no_inline)]
pub use rrtrace_core::{angle, event, format, geometry, jsonl, map, read, recording, sink, space, summary, view};
#[doc(no_inline)]
pub use rrtrace_plan::{collision, planner, run, scenario, with_problem};

pub mod analyze;
pub mod html;
pub mod render;
