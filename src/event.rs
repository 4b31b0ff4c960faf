//! The event model: every step a planner takes, as one value of [`Event`].
//!
//! Events carry states as the space's own type `Q` (recorded as arrays of numbers), the
//! iteration they belong to, and node ids (indices into the tree, in insertion order).
//! Each variant wraps a payload struct; a payload is what one MCAP message holds.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Node id: the index of a node in its tree, in insertion order (the start is 0).
pub type NodeId = u32;

/// Version of the event schema written to files. Bump on any incompatible change.
pub const FORMAT_VERSION: u32 = 1;

/// Why a run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum OutcomeKind {
    /// A path was found (and, without `--explore`, the run stopped there).
    Solved,
    /// `max_iter` iterations ran without a path.
    IterationBudget,
    /// The wall-clock `time_limit` ran out without a path.
    TimeBudget,
}

impl OutcomeKind {
    /// Name used in files and `--json`.
    pub fn name(self) -> &'static str {
        match self {
            OutcomeKind::Solved => "solved",
            OutcomeKind::IterationBudget => "iteration_budget",
            OutcomeKind::TimeBudget => "time_budget",
        }
    }
}

/// A run began.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct RunStarted<Q> {
    /// Always 0.
    pub iteration: u64,
    /// Planner name (`"rrt"`).
    pub planner: String,
    /// State space name (`"point2"`).
    pub space: String,
    /// Random source (`"chacha"`, `"python"`).
    pub rng: String,
    /// The seed.
    pub seed: u64,
    /// The planner's full parameters.
    pub params: serde_json::Value,
    /// Start state.
    pub start: Q,
    /// Goal state.
    pub goal: Q,
}

/// A configuration was drawn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Sample<Q> {
    /// Iteration, from 1.
    pub iteration: u64,
    /// The sample.
    pub state: Q,
    /// Whether the goal was used instead of a uniform draw.
    pub goal_biased: bool,
}

/// The nearest tree node to the sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Nearest {
    /// Iteration.
    pub iteration: u64,
    /// The node.
    pub node: NodeId,
    /// Its distance to the sample.
    pub distance: f64,
}

/// The sample was dropped without steering (it coincides with its nearest node: the tutorial's `d == 0`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct SampleSkipped {
    /// Iteration.
    pub iteration: u64,
    /// The node it coincides with.
    pub node: NodeId,
}

/// A step from a node towards the sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Steer<Q> {
    /// Iteration.
    pub iteration: u64,
    /// Node stepped from.
    pub from: NodeId,
    /// The new state.
    pub state: Q,
    /// Whether the step was cut to `step` (the sample was farther).
    pub truncated: bool,
}

/// An edge failed its collision check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct EdgeRejected<Q> {
    /// Iteration.
    pub iteration: u64,
    /// Node the edge starts at.
    pub from: NodeId,
    /// Where the edge was going.
    pub to: Q,
    /// The obstacle hit (map index), when known.
    pub obstacle: Option<u32>,
    /// Where the edge first touches it (workspace coordinates), when known.
    pub contact: Option<[f64; 2]>,
}

/// A node joined the tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct NodeAdded<Q> {
    /// Iteration (0 for the start node).
    pub iteration: u64,
    /// The new node's id.
    pub node: NodeId,
    /// Its parent (`None` for the root).
    pub parent: Option<NodeId>,
    /// Its state.
    pub state: Q,
    /// Cost (path length) from the start.
    pub cost: f64,
}

/// The goal was connected to the tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct GoalReached {
    /// Iteration.
    pub iteration: u64,
    /// The goal node.
    pub node: NodeId,
    /// Its cost from the start (the path length).
    pub cost: f64,
}

/// The run ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Finished<Q> {
    /// Iterations used.
    pub iteration: u64,
    /// Why it stopped.
    pub outcome: OutcomeKind,
    /// Nodes in the tree.
    pub nodes: u64,
    /// The path, start to goal (empty when unsolved).
    pub path: Vec<Q>,
    /// Its length (`None` when unsolved).
    pub path_length: Option<f64>,
}

/// Why a shortcut attempt was accepted or not.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ShortcutOutcome {
    /// The waypoints between `i` and `j` were dropped.
    Accepted,
    /// `j - i <= 1`: nothing between them to drop.
    Adjacent,
    /// The straight segment from waypoint `i` to `j` collides.
    Collision,
}

/// One random shortcutting attempt (the tutorial's `shortcut`), on the `shortcut` timeline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ShortcutAttempt {
    /// The planner's final iteration (shortcutting runs after it).
    pub iteration: u64,
    /// Attempt number, from 1.
    pub attempt: u32,
    /// Lower waypoint index, in the path as it stood.
    pub i: u32,
    /// Upper waypoint index.
    pub j: u32,
    /// Accepted, or why not.
    pub outcome: ShortcutOutcome,
    /// The obstacle hit, for `collision`.
    pub obstacle: Option<u32>,
    /// Waypoints after the attempt.
    pub waypoints: u32,
    /// Path length after the attempt.
    pub length: f64,
}

/// Shortcutting ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ShortcutFinished<Q> {
    /// The planner's final iteration.
    pub iteration: u64,
    /// Attempts made.
    pub tries: u32,
    /// Attempts accepted.
    pub accepted: u32,
    /// The shortcut path.
    pub path: Vec<Q>,
    /// Its length.
    pub length: f64,
}

/// One planner step. Marked non-exhaustive: new planners add variants.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Event<Q> {
    /// See [`RunStarted`].
    RunStarted(RunStarted<Q>),
    /// See [`Sample`].
    Sample(Sample<Q>),
    /// See [`Nearest`].
    Nearest(Nearest),
    /// See [`SampleSkipped`].
    SampleSkipped(SampleSkipped),
    /// See [`Steer`].
    Steer(Steer<Q>),
    /// See [`EdgeRejected`].
    EdgeRejected(EdgeRejected<Q>),
    /// See [`NodeAdded`].
    NodeAdded(NodeAdded<Q>),
    /// See [`GoalReached`].
    GoalReached(GoalReached),
    /// See [`Finished`].
    Finished(Finished<Q>),
    /// See [`ShortcutAttempt`].
    ShortcutAttempt(ShortcutAttempt),
    /// See [`ShortcutFinished`].
    ShortcutFinished(ShortcutFinished<Q>),
}

/// The kind of an event, without its data. Each kind is one MCAP topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// [`RunStarted`]
    RunStarted,
    /// [`Sample`]
    Sample,
    /// [`Nearest`]
    Nearest,
    /// [`SampleSkipped`]
    SampleSkipped,
    /// [`Steer`]
    Steer,
    /// [`EdgeRejected`]
    EdgeRejected,
    /// [`NodeAdded`]
    NodeAdded,
    /// [`GoalReached`]
    GoalReached,
    /// [`Finished`]
    Finished,
    /// [`ShortcutAttempt`]
    ShortcutAttempt,
    /// [`ShortcutFinished`]
    ShortcutFinished,
}

impl EventKind {
    /// Every kind, in topic order.
    pub const ALL: [EventKind; 11] = [
        EventKind::RunStarted,
        EventKind::Sample,
        EventKind::Nearest,
        EventKind::SampleSkipped,
        EventKind::Steer,
        EventKind::EdgeRejected,
        EventKind::NodeAdded,
        EventKind::GoalReached,
        EventKind::Finished,
        EventKind::ShortcutAttempt,
        EventKind::ShortcutFinished,
    ];

    /// Snake-case name (`"edge_rejected"`).
    pub fn name(self) -> &'static str {
        match self {
            EventKind::RunStarted => "run_started",
            EventKind::Sample => "sample",
            EventKind::Nearest => "nearest",
            EventKind::SampleSkipped => "sample_skipped",
            EventKind::Steer => "steer",
            EventKind::EdgeRejected => "edge_rejected",
            EventKind::NodeAdded => "node_added",
            EventKind::GoalReached => "goal_reached",
            EventKind::Finished => "finished",
            EventKind::ShortcutAttempt => "shortcut_attempt",
            EventKind::ShortcutFinished => "shortcut_finished",
        }
    }

    /// The MCAP topic (`"/planner/edge_rejected"`).
    pub fn topic(self) -> String {
        format!("/planner/{}", self.name())
    }

    /// The kind whose topic is `topic`.
    pub fn from_topic(topic: &str) -> Option<EventKind> {
        let name = topic.strip_prefix("/planner/")?;
        EventKind::ALL.into_iter().find(|k| k.name() == name)
    }
}

impl<Q> Event<Q> {
    /// The event's kind.
    pub fn kind(&self) -> EventKind {
        match self {
            Event::RunStarted(_) => EventKind::RunStarted,
            Event::Sample(_) => EventKind::Sample,
            Event::Nearest(_) => EventKind::Nearest,
            Event::SampleSkipped(_) => EventKind::SampleSkipped,
            Event::Steer(_) => EventKind::Steer,
            Event::EdgeRejected(_) => EventKind::EdgeRejected,
            Event::NodeAdded(_) => EventKind::NodeAdded,
            Event::GoalReached(_) => EventKind::GoalReached,
            Event::Finished(_) => EventKind::Finished,
            Event::ShortcutAttempt(_) => EventKind::ShortcutAttempt,
            Event::ShortcutFinished(_) => EventKind::ShortcutFinished,
        }
    }

    /// The iteration the event belongs to.
    pub fn iteration(&self) -> u64 {
        match self {
            Event::RunStarted(e) => e.iteration,
            Event::Sample(e) => e.iteration,
            Event::Nearest(e) => e.iteration,
            Event::SampleSkipped(e) => e.iteration,
            Event::Steer(e) => e.iteration,
            Event::EdgeRejected(e) => e.iteration,
            Event::NodeAdded(e) => e.iteration,
            Event::GoalReached(e) => e.iteration,
            Event::Finished(e) => e.iteration,
            Event::ShortcutAttempt(e) => e.iteration,
            Event::ShortcutFinished(e) => e.iteration,
        }
    }

    /// Position on the `shortcut` timeline (attempt number; `tries + 1` for the end), for
    /// shortcut events; `None` for planner events.
    pub fn shortcut_step(&self) -> Option<u32> {
        match self {
            Event::ShortcutAttempt(e) => Some(e.attempt),
            Event::ShortcutFinished(e) => Some(e.tries + 1),
            _ => None,
        }
    }
}

impl<Q: Serialize> Event<Q> {
    /// The payload as JSON (what an MCAP message holds).
    pub fn payload_json(&self) -> serde_json::Result<Vec<u8>> {
        let mut out = Vec::new();
        self.write_payload_json(&mut out)?;
        Ok(out)
    }

    /// Appends the payload as JSON to `out`.
    pub fn write_payload_json(&self, out: &mut Vec<u8>) -> serde_json::Result<()> {
        match self {
            Event::RunStarted(e) => serde_json::to_writer(out, e),
            Event::Sample(e) => serde_json::to_writer(out, e),
            Event::Nearest(e) => serde_json::to_writer(out, e),
            Event::SampleSkipped(e) => serde_json::to_writer(out, e),
            Event::Steer(e) => serde_json::to_writer(out, e),
            Event::EdgeRejected(e) => serde_json::to_writer(out, e),
            Event::NodeAdded(e) => serde_json::to_writer(out, e),
            Event::GoalReached(e) => serde_json::to_writer(out, e),
            Event::Finished(e) => serde_json::to_writer(out, e),
            Event::ShortcutAttempt(e) => serde_json::to_writer(out, e),
            Event::ShortcutFinished(e) => serde_json::to_writer(out, e),
        }
    }
}

impl Event<Vec<f64>> {
    /// Decodes a payload of the given kind (states become `Vec<f64>`).
    pub fn from_payload_json(kind: EventKind, data: &[u8]) -> serde_json::Result<Self> {
        Ok(match kind {
            EventKind::RunStarted => Event::RunStarted(serde_json::from_slice(data)?),
            EventKind::Sample => Event::Sample(serde_json::from_slice(data)?),
            EventKind::Nearest => Event::Nearest(serde_json::from_slice(data)?),
            EventKind::SampleSkipped => Event::SampleSkipped(serde_json::from_slice(data)?),
            EventKind::Steer => Event::Steer(serde_json::from_slice(data)?),
            EventKind::EdgeRejected => Event::EdgeRejected(serde_json::from_slice(data)?),
            EventKind::NodeAdded => Event::NodeAdded(serde_json::from_slice(data)?),
            EventKind::GoalReached => Event::GoalReached(serde_json::from_slice(data)?),
            EventKind::Finished => Event::Finished(serde_json::from_slice(data)?),
            EventKind::ShortcutAttempt => Event::ShortcutAttempt(serde_json::from_slice(data)?),
            EventKind::ShortcutFinished => Event::ShortcutFinished(serde_json::from_slice(data)?),
        })
    }
}

impl<Q: crate::space::State> Event<Q> {
    /// The same event with states as plain coordinate vectors (what readers produce).
    pub fn to_recorded(&self) -> Event<Vec<f64>> {
        let c = |q: &Q| q.coords().to_vec();
        match self {
            Event::RunStarted(e) => Event::RunStarted(RunStarted {
                iteration: e.iteration,
                planner: e.planner.clone(),
                space: e.space.clone(),
                rng: e.rng.clone(),
                seed: e.seed,
                params: e.params.clone(),
                start: c(&e.start),
                goal: c(&e.goal),
            }),
            Event::Sample(e) => {
                Event::Sample(Sample { iteration: e.iteration, state: c(&e.state), goal_biased: e.goal_biased })
            }
            Event::Nearest(e) => Event::Nearest(e.clone()),
            Event::SampleSkipped(e) => Event::SampleSkipped(e.clone()),
            Event::Steer(e) => {
                Event::Steer(Steer { iteration: e.iteration, from: e.from, state: c(&e.state), truncated: e.truncated })
            }
            Event::EdgeRejected(e) => Event::EdgeRejected(EdgeRejected {
                iteration: e.iteration,
                from: e.from,
                to: c(&e.to),
                obstacle: e.obstacle,
                contact: e.contact,
            }),
            Event::NodeAdded(e) => Event::NodeAdded(NodeAdded {
                iteration: e.iteration,
                node: e.node,
                parent: e.parent,
                state: c(&e.state),
                cost: e.cost,
            }),
            Event::GoalReached(e) => Event::GoalReached(e.clone()),
            Event::Finished(e) => Event::Finished(Finished {
                iteration: e.iteration,
                outcome: e.outcome,
                nodes: e.nodes,
                path: e.path.iter().map(c).collect(),
                path_length: e.path_length,
            }),
            Event::ShortcutAttempt(e) => Event::ShortcutAttempt(e.clone()),
            Event::ShortcutFinished(e) => Event::ShortcutFinished(ShortcutFinished {
                iteration: e.iteration,
                tries: e.tries,
                accepted: e.accepted,
                path: e.path.iter().map(c).collect(),
                length: e.length,
            }),
        }
    }
}

/// The JSON schema of a kind's payload (states as arrays of numbers), as embedded in MCAP.
pub fn payload_schema(kind: EventKind) -> serde_json::Value {
    type V = Vec<f64>;
    let schema = match kind {
        EventKind::RunStarted => schemars::schema_for!(RunStarted<V>),
        EventKind::Sample => schemars::schema_for!(Sample<V>),
        EventKind::Nearest => schemars::schema_for!(Nearest),
        EventKind::SampleSkipped => schemars::schema_for!(SampleSkipped),
        EventKind::Steer => schemars::schema_for!(Steer<V>),
        EventKind::EdgeRejected => schemars::schema_for!(EdgeRejected<V>),
        EventKind::NodeAdded => schemars::schema_for!(NodeAdded<V>),
        EventKind::GoalReached => schemars::schema_for!(GoalReached),
        EventKind::Finished => schemars::schema_for!(Finished<V>),
        EventKind::ShortcutAttempt => schemars::schema_for!(ShortcutAttempt),
        EventKind::ShortcutFinished => schemars::schema_for!(ShortcutFinished<V>),
    };
    schema.to_value()
}

impl EventKind {
    /// The schema name in MCAP (`"rrtrace.EdgeRejected"`).
    pub fn schema_name(self) -> String {
        let pascal: String = self
            .name()
            .split('_')
            .map(|w| {
                let mut c = w.chars();
                c.next().map(|f| f.to_ascii_uppercase().to_string() + c.as_str()).unwrap_or_default()
            })
            .collect();
        format!("rrtrace.{pascal}")
    }
}
