//! What files look like, shared by writers and readers: MCAP names and the colours every view
//! uses (sinks, pictures), so readers and renderers need not reach into a sink.

/// The MCAP library string (pinned: part of the bytes).
pub const MCAP_LIBRARY: &str = concat!("rrtrace ", env!("CARGO_PKG_VERSION"));
/// The MCAP profile (none: plain protobuf or JSON channels, no ROS conventions).
pub const MCAP_PROFILE: &str = "";
/// Topic of the numeric stats messages.
pub const STATS_TOPIC: &str = "/planner/stats";
/// Topic of the batched planner events (one message per log time; see [`McapLayout`]).
pub const EVENTS_TOPIC: &str = "/planner/events";
/// Topic of the Foxglove scene.
pub const SCENE_TOPIC: &str = "/scene";
/// Name of the metadata record holding the run header.
pub const METADATA_NAME: &str = "rrtrace";

/// Name of the MCAP metadata record that holds the run's summary (`inspect`'s figures),
/// written after the last event of a finished run ([`crate::summary`]).
pub const SUMMARY_METADATA_NAME: &str = "rrtrace.summary";

/// Colours shared by the Foxglove scene, the .rrd view and the pictures (RGBA, 0..1).
pub mod palette {
    /// Obstacles.
    pub const OBSTACLE: [f64; 4] = [0.35, 0.38, 0.45, 1.0];
    /// World bounds.
    pub const BOUNDS: [f64; 4] = [0.6, 0.6, 0.6, 1.0];
    /// Tree edges and nodes.
    pub const TREE: [f64; 4] = [0.25, 0.55, 0.95, 1.0];
    /// The goal tree of a bidirectional planner.
    pub const GOAL_TREE: [f64; 4] = [0.93, 0.55, 0.12, 1.0];
    /// The smoothed, time-parameterised path.
    pub const TIMED: [f64; 4] = [0.75, 0.1, 0.75, 1.0];
    /// A moving obstacle where a replanning cycle saw it.
    pub const MOVING: [f64; 4] = [0.55, 0.35, 0.15, 1.0];
    /// The robot during replanning, and the path it follows.
    pub const ROBOT: [f64; 4] = [0.05, 0.45, 0.85, 1.0];
    /// A collision of the robot with an obstacle (replanning: solid; without: faded).
    pub const COLLISION: [f64; 4] = [0.95, 0.05, 0.1, 1.0];
    /// A narrow-passage sampler's rejected try (where it started).
    pub const SAMPLER_REJECT: [f64; 4] = [0.45, 0.45, 0.5, 0.8];
    /// Paths of a PRM's extra queries.
    pub const QUERY: [f64; 4] = [0.85, 0.45, 0.05, 0.9];
    /// Cells expanded by grid A*.
    pub const EXPANDED: [f64; 4] = [0.55, 0.75, 1.0, 0.45];
    /// The informed set (Informed RRT*'s ellipse).
    pub const INFORMED: [f64; 4] = [0.05, 0.55, 0.25, 0.9];
    /// Edges created by a rewire this iteration.
    pub const REWIRED: [f64; 4] = [0.95, 0.2, 0.75, 1.0];
    /// Rejected edges, accumulated.
    pub const REJECTED: [f64; 4] = [0.9, 0.3, 0.3, 0.35];
    /// The rejected edge of the current iteration.
    pub const REJECTED_NOW: [f64; 4] = [1.0, 0.1, 0.1, 1.0];
    /// An accepted edge that passes through an obstacle (edge tunnelling).
    pub const TUNNEL: [f64; 4] = [0.85, 0.0, 0.25, 1.0];
    /// A segment of a final path that the certified check finds colliding (`path_checked`).
    pub const PATH_COLLIDES: [f64; 4] = [0.75, 0.0, 0.85, 1.0];
    /// The current sample.
    pub const SAMPLE: [f64; 4] = [1.0, 0.75, 0.0, 1.0];
    /// The nearest node.
    pub const NEAREST: [f64; 4] = [0.6, 0.2, 0.9, 1.0];
    /// The path.
    pub const PATH: [f64; 4] = [0.1, 0.8, 0.3, 1.0];
    /// Start.
    pub const START: [f64; 4] = [0.1, 0.7, 0.2, 1.0];
    /// Goal region.
    pub const GOAL: [f64; 4] = [0.95, 0.5, 0.1, 0.5];
    /// The shortcut path.
    pub const SHORTCUT: [f64; 4] = [0.0, 0.75, 0.85, 1.0];
    /// A shortcut attempt that was adjacent (nothing to cut).
    pub const ADJACENT: [f64; 4] = [0.55, 0.55, 0.55, 1.0];
}

/// How an MCAP file's messages are encoded (every channel alike; the run header and the
/// attachments are JSON and TOML either way).
///
/// Protobuf is the default: an event takes about a third of the bytes and a fraction of the
/// time to write and read, and each channel's schema is a `FileDescriptorSet` that Foxglove
/// and the `mcap` tools decode without rrtrace. JSON stays available for reading messages
/// with a text tool (`mcap cat --json`, `jq`); readers accept both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub enum MessageEncoding {
    /// `protobuf` messages with `protobuf` schemas (serialized `FileDescriptorSet`s).
    #[default]
    Protobuf,
    /// `json` messages with `jsonschema` schemas.
    Json,
}

impl MessageEncoding {
    /// Every encoding, default first.
    pub const ALL: [MessageEncoding; 2] = [MessageEncoding::Protobuf, MessageEncoding::Json];

    /// The MCAP `message_encoding` of the channels.
    pub fn name(self) -> &'static str {
        match self {
            MessageEncoding::Protobuf => "protobuf",
            MessageEncoding::Json => "json",
        }
    }

    /// The MCAP schema encoding that goes with it.
    pub fn schema_encoding(self) -> &'static str {
        match self {
            MessageEncoding::Protobuf => "protobuf",
            MessageEncoding::Json => "jsonschema",
        }
    }
}

impl std::fmt::Display for MessageEncoding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for MessageEncoding {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        MessageEncoding::ALL
            .into_iter()
            .find(|e| e.name() == s)
            .ok_or_else(|| format!("unknown message encoding `{s}` (expected protobuf or json)"))
    }
}

/// How an MCAP file lays out the planner's events.
///
/// Batched is the default: one `/planner/events` message per log time (an iteration, a
/// shortcut step, a replanning cycle) holds that step's events in order, so a 10^6-iteration
/// run writes 10^6 event messages rather than 4*10^6, and each message's index entry (16
/// bytes, uncompressed) and record header are paid once per iteration. Per-kind writes one
/// topic per event kind (`/planner/<kind>`), as format 3 did: more bytes, but Foxglove's Plot
/// and Raw Messages panels address each kind's fields by topic. Readers accept both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub enum McapLayout {
    /// One `/planner/events` message (`rrtrace.Events`) per log time.
    #[default]
    Batched,
    /// One message per event on `/planner/<kind>`.
    PerKind,
}

impl McapLayout {
    /// Every layout, default first.
    pub const ALL: [McapLayout; 2] = [McapLayout::Batched, McapLayout::PerKind];

    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            McapLayout::Batched => "batched",
            McapLayout::PerKind => "per-kind",
        }
    }
}

impl std::fmt::Display for McapLayout {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for McapLayout {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        McapLayout::ALL
            .into_iter()
            .find(|l| l.name() == s)
            .ok_or_else(|| format!("unknown MCAP layout `{s}` (expected batched or per-kind)"))
    }
}

/// Scene frames an MCAP file holds at most by default: `/scene` and the stats are written
/// every `ceil(max_iter / SCENE_FRAMES)` iterations (every iteration for runs of up to this
/// many), each frame carrying what changed since the last. See [`default_scene_every`].
pub const SCENE_FRAMES: u64 = 10_000;

/// The default scene interval for a run whose parameters are `params` (its `max_iter`; 1
/// when it has none, as for a stream recorded from another planner).
pub fn default_scene_every(params: &serde_json::Value) -> u64 {
    params.get("max_iter").and_then(serde_json::Value::as_u64).map_or(1, |n| n.div_ceil(SCENE_FRAMES).max(1))
}
