//! rrtrace-core: the data model and the recorder of rrtrace, for embedding in any planner.
//!
//! One event enum ([`event::Event`], generic over the state type) is the single data model.
//! A planner emits events into an [`sink::EventSink`]; the MCAP sink ([`sink::McapSink`], the
//! canonical, deterministic log) and the [`recorder::Recorder`] (which checks each event
//! before writing it) turn them into files, and the readers ([`read::McapEvents`],
//! [`jsonl::JsonlEvents`]) turn files back into the same events. Maps ([`map`]), state
//! spaces ([`space`]) and nearest-neighbour indexes ([`nn`]) are here too, since states and
//! the world a recording embeds are part of the data model. Nothing here depends on rerun,
//! resvg or clap: the planners are `rrtrace-plan`, the `.rrd` view `rrtrace-rrd`, the
//! pictures and analyses `rrtrace-views`, and the command line `rrtrace`.
//!
//! ```
//! use rrtrace_core::event::{Event, NodeAdded};
//! use rrtrace_core::map::Map;
//! use rrtrace_core::recording::RunHeader;
//! use rrtrace_core::sink::{EventSink, VecSink};
//! use rrtrace_core::space::{Point2Space, StateSpace};
//!
//! let map = Map::parse(include_str!("../../../maps/tutorial.toml"), "tutorial.toml").unwrap();
//! let header = RunHeader::new("my_planner", &map, Point2Space::new(map.bounds).info(), 7);
//! assert_eq!(header.planner, "my_planner");
//! let mut sink = VecSink::default();
//! sink.record(&Event::NodeAdded(NodeAdded { iteration: 0, node: 0, parent: None, state: [0.5, 0.5], cost: 0.0, tree: 0 }));
//! assert_eq!(sink.0.len(), 1);
//! ```

pub mod angle;
pub mod event;
pub mod format;
pub mod geometry;
pub mod interrupt;
pub mod jsonl;
pub mod map;
pub mod nn;
pub mod proto;
pub mod read;
pub mod recorder;
pub mod recording;
pub mod rng;
pub mod sink;
pub mod space;
pub mod summary;
pub mod view;
