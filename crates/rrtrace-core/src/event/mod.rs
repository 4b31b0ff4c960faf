//! The event model: every step a planner takes, as one value of [`Event`].
//!
//! Events carry states as the space's own type `Q` (recorded as arrays of numbers), the
//! iteration they belong to, and node ids (indices into the tree, in insertion order).
//! Each variant wraps a payload struct; a payload is what one MCAP message holds.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Hand-written protobuf payloads for the hot kinds (byte for byte the derived encoder's).
mod hot;

/// Node id: the index of a node in its tree, in insertion order (the start is 0).
pub type NodeId = u32;

/// Which tree an event belongs to: 0 is the start tree, 1 the goal tree (RRT-Connect).
pub type TreeId = u8;

fn is_start_tree(t: &TreeId) -> bool {
    *t == 0
}

fn is_zero(n: &u32) -> bool {
    *n == 0
}

/// Version of the event schema written to files. Bump on any incompatible change.
/// 2: the header describes the configuration space (`space_info`: dimension, coordinate
/// names, wrapping) and states may be any robot's configuration, not only `[x, y]`.
/// 3: messages may be protobuf (each channel's `message_encoding` says which; the default), so
/// a reader of version 2, which decodes JSON only, refuses the file by its version instead of
/// failing on its first message. The events themselves are those of version 2.
/// 4: events are batched by default: one `/planner/events` message (`rrtrace.Events`) per
/// log time, holding that iteration's events in order (see [`EventKind::batch_field`]);
/// the per-kind topics of version 3 are an option. The events themselves are unchanged.
/// 5: the header's `params` and `run_started`'s `params` are one value, the typed run spec
/// serialised with every default (the planner's and sampler's own parameters under their tags
/// `planner` and `sampler`), plus `derived_edge_step` when `--edge-check derived` chose one.
/// Before 5 they were two hand-written lists that differed. The events are unchanged.
pub const FORMAT_VERSION: u32 = 5;

/// The oldest format version this build reads (1: point robots only, no `space_info`).
pub const MIN_FORMAT_VERSION: u32 = 1;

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
    /// Stopped from outside (Ctrl-C, SIGTERM, or the reader of the events went away) before
    /// the budget ran out; `finished.path` holds the best path so far, if any.
    Interrupted,
}

impl OutcomeKind {
    /// Name used in files and `--json`.
    pub fn name(self) -> &'static str {
        match self {
            OutcomeKind::Solved => "solved",
            OutcomeKind::IterationBudget => "iteration_budget",
            OutcomeKind::TimeBudget => "time_budget",
            OutcomeKind::Interrupted => "interrupted",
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
    /// The planner's full parameters (in protobuf: a string of JSON).
    #[serde(with = "crate::proto::json_text")]
    #[schemars(with = "serde_json::Value")]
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
    /// Whether the goal (for RRT-Connect's goal tree: the start) was used instead of a uniform draw.
    pub goal_biased: bool,
    /// The tree the sample is drawn for (RRT-Connect: the active tree).
    #[serde(default, skip_serializing_if = "is_start_tree")]
    pub tree: TreeId,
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
    /// The tree (0: the start tree; 1: the goal tree of a bidirectional planner).
    #[serde(default, skip_serializing_if = "is_start_tree")]
    pub tree: TreeId,
}

/// The sample was dropped without steering (it coincides with its nearest node: the tutorial's `d == 0`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct SampleSkipped {
    /// Iteration.
    pub iteration: u64,
    /// The node it coincides with.
    pub node: NodeId,
    /// The tree (RRT-Connect: the active tree).
    #[serde(default, skip_serializing_if = "is_start_tree")]
    pub tree: TreeId,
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
    /// The tree (0: the start tree; 1: the goal tree of a bidirectional planner).
    #[serde(default, skip_serializing_if = "is_start_tree")]
    pub tree: TreeId,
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
    /// The tree (0: the start tree; 1: the goal tree of a bidirectional planner).
    #[serde(default, skip_serializing_if = "is_start_tree")]
    pub tree: TreeId,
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
    /// The tree (0: the start tree; 1: the goal tree of a bidirectional planner).
    #[serde(default, skip_serializing_if = "is_start_tree")]
    pub tree: TreeId,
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

/// How a greedy connect (RRT-Connect's CONNECT) ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ConnectOutcome {
    /// The tree reached the target: the trees are joined.
    Reached,
    /// At least one step was added, then an obstacle stopped it.
    Advanced,
    /// Not a single step could be added.
    Trapped,
}

/// One greedy connect of a tree towards a target state (RRT-Connect).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ConnectAttempt<Q> {
    /// Iteration.
    pub iteration: u64,
    /// The tree that stepped towards the target.
    pub tree: TreeId,
    /// The target (the other tree's new node).
    pub target: Q,
    /// Steps added.
    pub steps: u32,
    /// How it ended.
    pub outcome: ConnectOutcome,
    /// The last node reached (the tree's nearest node when trapped).
    pub last: NodeId,
}

/// The trees swapped roles (RRT-Connect): `active` extends towards the next sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct TreesSwapped {
    /// Iteration.
    pub iteration: u64,
    /// The tree that extends next.
    pub active: TreeId,
}

/// The two trees met (RRT-Connect): the path runs start tree → joining edge → goal tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct TreesJoined {
    /// Iteration.
    pub iteration: u64,
    /// The node of the start tree at the joining edge.
    pub start_node: NodeId,
    /// The node of the goal tree at the joining edge.
    pub goal_node: NodeId,
    /// The joined path's length.
    pub cost: f64,
}

/// The near set of a new state (RRT*): nodes within `radius`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct NearSet {
    /// Iteration.
    pub iteration: u64,
    /// The radius: `min(gamma * (log n / n)^(1/d), 2 * step)`.
    pub radius: f64,
    /// Nodes within it, in id order.
    pub nodes: Vec<NodeId>,
}

/// Verdict on a parent candidate (RRT* choose-parent).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum CandidateOutcome {
    /// Cheaper than the best so far and collision-free: the new best.
    Accepted,
    /// Not cheaper than the best so far.
    RejectedCost,
    /// Cheaper, but the edge collides.
    RejectedCollision,
}

/// One parent candidate for a new node (RRT* choose-parent), in near-set order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ParentCandidate {
    /// Iteration.
    pub iteration: u64,
    /// The candidate.
    pub candidate: NodeId,
    /// Cost of the new node through it.
    pub cost: f64,
    /// The verdict.
    pub outcome: CandidateOutcome,
}

/// A node was rewired through the new node (RRT*).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Rewired {
    /// Iteration.
    pub iteration: u64,
    /// The rewired node.
    pub node: NodeId,
    /// Its previous parent.
    pub old_parent: NodeId,
    /// Its new parent (the iteration's new node).
    pub new_parent: NodeId,
    /// Its previous cost.
    pub old_cost: f64,
    /// Its new cost.
    pub new_cost: f64,
    /// Descendants whose cost was updated (0 with propagation off: their costs go stale).
    pub propagated: u32,
}

/// Descendants of a rewired node got new costs (RRT* propagation), in visiting order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct CostsPropagated {
    /// Iteration.
    pub iteration: u64,
    /// The rewired node whose descendants these are.
    pub root: NodeId,
    /// The updated nodes.
    pub nodes: Vec<NodeId>,
    /// Their new costs, in the same order.
    pub costs: Vec<f64>,
}

/// The informed set changed (Informed RRT*): samples now come from this ellipse.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct EllipseChanged {
    /// Iteration.
    pub iteration: u64,
    /// The best cost (the transverse diameter).
    pub c_best: f64,
    /// The distance between start and goal (the foci).
    pub c_min: f64,
    /// Centre.
    pub centre: [f64; 2],
    /// Semi-axes (transverse, conjugate).
    pub axes: [f64; 2],
    /// Angle of the transverse axis, radians.
    pub angle: f64,
}

/// Nodes that can no longer improve the solution were pruned (Informed RRT*): outside the
/// informed set and with no descendant inside it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct NodesPruned {
    /// Iteration.
    pub iteration: u64,
    /// The pruned nodes.
    pub nodes: Vec<NodeId>,
}

/// The map was rasterised (grid A*).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct GridBuilt {
    /// Always 0.
    pub iteration: u64,
    /// Cell size, world units.
    pub resolution: f64,
    /// Columns.
    pub cols: u32,
    /// Rows.
    pub rows: u32,
    /// Cells blocked (an obstacle touches them).
    pub blocked: u64,
    /// The start's cell.
    pub start_cell: [u32; 2],
    /// The goal's cell.
    pub goal_cell: [u32; 2],
}

/// A* took a cell off the open set (grid A*); `iteration` counts expansions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct CellExpanded {
    /// Expansion number, from 1.
    pub iteration: u64,
    /// Column and row.
    pub cell: [u32; 2],
    /// The cell's centre.
    pub at: [f64; 2],
    /// Cost from the start cell, world units.
    pub g: f64,
    /// `g` plus the octile heuristic.
    pub f: f64,
    /// Open-set size after the expansion.
    pub open: u32,
}

/// A roadmap edge passed its collision check and joined the roadmap (PRM).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct RoadmapEdge {
    /// Iteration.
    pub iteration: u64,
    /// One end (the newer node).
    pub a: NodeId,
    /// The other end.
    pub b: NodeId,
    /// Its length.
    pub length: f64,
}

/// A* on the roadmap took a node off the open set (PRM query).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct QueryExpansion {
    /// Iteration (construction draws, then one per query).
    pub iteration: u64,
    /// Query index (0: the map's start and goal; then the map's `[[queries]]`).
    pub query: u32,
    /// The node.
    pub node: NodeId,
    /// Cost from the query's start node.
    pub g: f64,
    /// `g` plus the straight-line distance to the goal.
    pub f: f64,
}

/// A query's answer (PRM).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct QueryResult<Q> {
    /// Iteration.
    pub iteration: u64,
    /// Query index.
    pub query: u32,
    /// The roadmap node of the query's start.
    pub start_node: NodeId,
    /// The roadmap node of the query's goal.
    pub goal_node: NodeId,
    /// Whether a path was found.
    pub found: bool,
    /// Its cost.
    pub cost: Option<f64>,
    /// The path.
    pub path: Vec<Q>,
    /// Nodes expanded.
    pub expansions: u32,
}

/// The best solution improved (RRT*, anytime).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct BestCost {
    /// Iteration.
    pub iteration: u64,
    /// The tree node the goal is connected from.
    pub node: NodeId,
    /// The solution's cost (the node's cost plus its distance to the goal).
    pub cost: f64,
}

/// A state-validity query a planner made (OMPL's `StateValidityChecker::isValid`), seen from
/// outside the planner: recorded for planners we did not write, whose samples and nodes we
/// cannot see directly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct StateChecked<Q> {
    /// Iteration.
    pub iteration: u64,
    /// The state asked about.
    pub state: Q,
    /// Whether it is free.
    pub valid: bool,
}

/// A motion-validity query a planner made (OMPL's `MotionValidator::checkMotion`: is the local
/// path from `from` to `to` free?), seen from outside the planner. Where `from` or `to` is a
/// known tree node and the motion is not free, the producer also writes an `edge_rejected`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct MotionChecked<Q> {
    /// Iteration.
    pub iteration: u64,
    /// Where the motion starts.
    pub from: Q,
    /// Where it ends.
    pub to: Q,
    /// Whether it is free.
    pub valid: bool,
    /// The obstacle hit (map index), when the checker says.
    pub obstacle: Option<u32>,
}

/// What a lazy planner did with an edge (`lazy-rrt`, `lazy-prm`): added without a collision
/// check (`deferred`), checked once it lay on a candidate path (`valid`), or found in
/// collision then and removed (`removed`; lazy RRT also prunes the subtree below it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum LazyStatus {
    /// Added unchecked.
    Deferred,
    /// Checked late, free.
    Valid,
    /// Checked late, in collision: removed.
    Removed,
}

/// An edge of a lazy planner changed status (see [`LazyStatus`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct LazyEdge {
    /// Iteration.
    pub iteration: u64,
    /// One end (lazy RRT: the parent).
    pub from: NodeId,
    /// The other end (lazy RRT: the child).
    pub to: NodeId,
    /// What happened.
    pub status: LazyStatus,
}

/// The solution smoothed and time-parameterised (`--v-max`, `--a-max`): linear segments with
/// parabolic blends through the (shortcut) path's waypoints under per-axis velocity and
/// acceleration limits, described exactly (waypoints, segment and half-blend durations) and
/// sampled every `dt` (the last sample at `duration`). After `shortcut_finished`, at step
/// `step` of the shortcut timeline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct TimedTrajectory<Q> {
    /// The run's last iteration.
    pub iteration: u64,
    /// Position on the shortcut timeline (after the shortcut's own steps).
    pub step: u32,
    /// Velocity limit of each axis.
    pub v_max: Vec<f64>,
    /// Acceleration limit of each axis.
    pub a_max: Vec<f64>,
    /// The waypoints the segments join (the blends round their corners).
    pub waypoints: Vec<Q>,
    /// Each segment's duration along its line, seconds.
    pub segment_durations: Vec<f64>,
    /// Each waypoint's half-blend duration, seconds (first and last: speeding up, stopping).
    pub half_blends: Vec<f64>,
    /// Total duration, seconds.
    pub duration: f64,
    /// The duration of the same waypoints with a stop at each (no smoothing), seconds.
    pub stop_and_go_duration: f64,
    /// Sampling interval of the samples below, seconds.
    pub dt: f64,
    /// Sample times.
    pub times: Vec<f64>,
    /// Positions at those times.
    pub positions: Vec<Q>,
    /// Velocities at those times.
    pub velocities: Vec<Vec<f64>>,
    /// Accelerations at those times.
    pub accelerations: Vec<Vec<f64>>,
}

/// A moving obstacle where a replanning cycle saw it: its translation from the shape as
/// written, and its velocity (what the cycle's prediction extrapolates).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ObstaclePose {
    /// Index of the obstacle in the map's `obstacles`.
    pub obstacle: u32,
    /// Translation from the shape as written.
    pub offset: [f64; 2],
    /// Velocity, per second.
    pub velocity: [f64; 2],
}

/// What a replanning cycle did with the robot's path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ReplanAction {
    /// The remaining path was still free: kept.
    Keep,
    /// The blocked stretch was replanned to a free waypoint after it and the rest kept (the
    /// warm start).
    Repair,
    /// Planned again from the robot to the goal.
    Replan,
    /// LPA* updated its grid search for the changed cells; its path is followed.
    Lpa,
    /// No free path was found: the robot waits where it is until the next cycle.
    Wait,
}

impl ReplanAction {
    /// The name used in files and tables.
    pub fn name(self) -> &'static str {
        match self {
            ReplanAction::Keep => "keep",
            ReplanAction::Repair => "repair",
            ReplanAction::Replan => "replan",
            ReplanAction::Lpa => "lpa",
            ReplanAction::Wait => "wait",
        }
    }
}

/// One replanning cycle of `rrtrace replan`, at `time` on the `time` timeline: the world then
/// (every moving obstacle's pose), the stale check of the robot's remaining path against the
/// predicted obstacles, what was done, the work it took and the path followed from here.
/// After the first plan's `finished` (and shortcut), at its last iteration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ReplanCycle<Q> {
    /// The first plan's last iteration.
    pub iteration: u64,
    /// Cycle number, from 0.
    pub cycle: u32,
    /// Simulated time, seconds.
    pub time: f64,
    /// Where the robot is.
    pub robot: Q,
    /// The moving obstacles' poses.
    pub obstacles: Vec<ObstaclePose>,
    /// The remaining path hits an obstacle where it is predicted to be.
    pub stale: bool,
    /// The first blocked segment of the remaining path (0: from the robot to its next waypoint).
    pub blocked_segment: Option<u32>,
    /// Where that segment first touches an obstacle.
    pub contact: Option<[f64; 2]>,
    /// The map's obstacle it touches (where it is, or where it is predicted to be).
    pub blocked_by: Option<u32>,
    /// What was done.
    pub action: ReplanAction,
    /// The work it took: planner iterations (RRT family) or vertex expansions (LPA*).
    pub work: u64,
    /// LPA* only: the expansions grid A* from scratch takes for the same search.
    pub scratch_work: Option<u64>,
    /// The path followed from here (empty: waiting).
    pub path: Vec<Q>,
    /// Paths this cycle's planning found that the certified re-check rejected, so the robot
    /// did not follow them (a check other than `certified` only; left out when none).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub rejected_paths: u32,
}

/// In `rrtrace replan`'s simulation the robot touched an obstacle (the first step of each
/// contact; `baseline`: in the run that never replans, for comparison).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct RobotCollided<Q> {
    /// The first plan's last iteration.
    pub iteration: u64,
    /// Simulated time, seconds.
    pub time: f64,
    /// Where the robot was.
    pub robot: Q,
    /// The obstacle it touched.
    pub obstacle: u32,
    /// In the run without replanning.
    pub baseline: bool,
}

/// Which path of a run the certified checker went over (`path_checked`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum CheckedPath {
    /// The planner's path (`finished`'s).
    Planner,
    /// The shortcut path (`shortcut_finished`'s).
    Shortcut,
    /// A roadmap query's path (`query_result`'s, by `query`; query 0's is also `finished`'s).
    Query,
}

/// A segment of a checked path that the certified checker finds colliding.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PathCollision {
    /// The segment: from waypoint `segment` to waypoint `segment + 1`.
    pub segment: u32,
    /// The obstacle it first touches (`None`: the robot meets itself, or not known).
    pub obstacle: Option<u32>,
    /// The robot's reference point where it first touches.
    pub contact: Option<[f64; 2]>,
}

/// After a run whose edge check is not certified (`--edge-check discrete` or `derived`), the
/// certified checker went over one of the paths it produced, segment by segment. Any
/// `colliding` segment means the run did not solve the problem, whatever `finished` says
/// (the planner believed its own check): `inspect`, `plan`'s exit code and `bench` report it
/// as `path_collides`. On the shortcut timeline, after the shortcut's and the timed
/// trajectory's steps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PathChecked {
    /// The run's last iteration.
    pub iteration: u64,
    /// Position on the shortcut timeline.
    pub step: u32,
    /// Which path.
    pub path: CheckedPath,
    /// The query, for a roadmap query's path (0 otherwise).
    pub query: u32,
    /// Segments checked (waypoints less one).
    pub segments: u32,
    /// The segments that collide, in path order.
    pub colliding: Vec<PathCollision>,
    /// The smallest clearance found along the path (workspace units; 0 where it touches): the
    /// robot's distance to the nearest obstacle at the states the certified check visited
    /// (for a point or a disc, exactly along each segment).
    pub min_clearance: f64,
}

/// `rrtrace replan` ended: reached the goal, or ran out of simulated time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ReplanFinished {
    /// The first plan's last iteration.
    pub iteration: u64,
    /// Simulated time of the last event, seconds (the end, or the baseline's last collision).
    pub time: f64,
    /// The robot reached the goal.
    pub reached: bool,
    /// When, seconds.
    pub arrival: Option<f64>,
    /// Cycles run.
    pub cycles: u32,
    /// Cycles that changed the path (repair, replan, LPA* with a new path).
    pub replans: u32,
    /// Contacts with obstacles while following the replanned paths.
    pub collisions: u32,
    /// Distance the robot travelled.
    pub travelled: f64,
    /// Contacts of the same robot following its first path without replanning.
    pub baseline_collisions: u32,
    /// When the first of those happened, seconds.
    pub baseline_first_collision: Option<f64>,
}

/// How a narrow-passage sampler (`--sampler bridge|gaussian`) found this iteration's sample,
/// just before its `sample`: the tries it took (the accepted one included), the collision
/// checks they cost, and the first point of each rejected try (the first 32). Not emitted for
/// uniform sampling.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct SamplerTries<Q> {
    /// Iteration.
    pub iteration: u64,
    /// `bridge` or `gaussian`.
    pub sampler: String,
    /// Tries drawn for this sample, the accepted one included.
    pub tries: u32,
    /// State collision checks the tries cost.
    pub state_checks: u32,
    /// The first point of each rejected try (at most 32; `tries - 1` were rejected).
    pub rejected: Vec<Q>,
    /// No try succeeded within the limit: the sample is a uniform draw.
    pub fallback: bool,
    /// The tree the sample is drawn for (RRT-Connect: the active tree).
    #[serde(default, skip_serializing_if = "is_start_tree")]
    pub tree: TreeId,
}

/// The controls a kinodynamic steer tried from a node (kinodynamic RRT): each simulated for
/// `duration` from the node, scored by the metric from its end state to the sample; the
/// lowest score is chosen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ControlsSampled<Q> {
    /// Iteration.
    pub iteration: u64,
    /// The node simulated from (the metric's nearest).
    pub from: NodeId,
    /// How long each control was applied, seconds.
    pub duration: f64,
    /// The candidate controls, `[acceleration, steering angle]`.
    pub controls: Vec<[f64; 2]>,
    /// Each candidate's end state.
    pub ends: Vec<Q>,
    /// Each end state's metric distance to the sample.
    pub scores: Vec<f64>,
    /// Index of the chosen control.
    pub chosen: u32,
}

/// A simulated edge (kinodynamic RRT): the chosen control's trajectory from a node, every
/// integration state of it, and its collision check. State `i` is at time
/// `min(i * dt, duration)` after the node; state 0 is the node's own.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct TrajectorySimulated<Q> {
    /// Iteration.
    pub iteration: u64,
    /// The node it starts at.
    pub from: NodeId,
    /// The control, `[acceleration, steering angle]`.
    pub control: [f64; 2],
    /// How long it was applied, seconds (cut short where it entered the goal region).
    pub duration: f64,
    /// The integration step, seconds.
    pub dt: f64,
    /// The states, from the node's to the end.
    pub states: Vec<Q>,
    /// Whether the whole trajectory is free (certified check of every piece, inside the bounds).
    pub valid: bool,
    /// Index of the first state whose piece from the previous state collides (or that leaves
    /// the bounds).
    pub first_collision: Option<u32>,
    /// The obstacle hit, when one was (`None` with `first_collision` set: the bounds).
    pub obstacle: Option<u32>,
}

/// How well the metric picked the node to extend (kinodynamic RRT), judged in hindsight: for
/// the chosen node and a sample of others (the nodes nearest the sample by position), the best
/// end state the iteration's candidate controls reach, measured from the sample by the
/// weighted state norm. `regret = chosen_reach - best_reach` (0: the metric chose as well as
/// hindsight could).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct MetricRegret {
    /// Iteration.
    pub iteration: u64,
    /// The metric's node.
    pub chosen: NodeId,
    /// How close the chosen node's best candidate got to the sample.
    pub chosen_reach: f64,
    /// The node that got closest among those sampled.
    pub best: NodeId,
    /// How close it got.
    pub best_reach: f64,
    /// Nodes compared (the chosen one included).
    pub nodes: u32,
}

/// The solution as a trajectory (kinodynamic RRT): every integration state from start to the
/// goal region with its time, and the control and duration of each edge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PathTrajectory<Q> {
    /// The final iteration.
    pub iteration: u64,
    /// Time of each state, seconds from the start.
    pub times: Vec<f64>,
    /// The states.
    pub states: Vec<Q>,
    /// Each edge's control, `[acceleration, steering angle]`, start first.
    pub controls: Vec<[f64; 2]>,
    /// Each edge's duration, seconds.
    pub durations: Vec<f64>,
}

/// Declares the event enum, its kinds and the per-variant plumbing from one list, so adding a
/// variant is one line here plus its payload struct. `Q` in a payload type is the state type;
/// decoding and schemas use `Vec<f64>` for it.
///
/// The payloads of rare kinds that are large (the run's start, trajectories, replanning) are
/// boxed, so the enum is 80 bytes, not 256: a reader moves millions of events.
macro_rules! events {
    ($( $(#[$doc:meta])* $variant:ident($payload:ty) = $name:literal; )*) => {
        /// One planner step. Marked non-exhaustive: new planners add variants.
        #[derive(Debug, Clone, PartialEq)]
        #[non_exhaustive]
        pub enum Event<Q> {
            $( $(#[$doc])* $variant($payload), )*
        }

        /// The kind of an event, without its data. Each kind is one MCAP topic.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
        #[serde(rename_all = "snake_case")]
        pub enum EventKind {
            $( $(#[$doc])* $variant, )*
        }

        impl EventKind {
            /// Every kind, in topic order.
            pub const ALL: &'static [EventKind] = &[ $( EventKind::$variant, )* ];

            /// Snake-case name (`"edge_rejected"`).
            pub fn name(self) -> &'static str {
                match self { $( EventKind::$variant => $name, )* }
            }
        }

        impl<Q> Event<Q> {
            /// The event's kind.
            pub fn kind(&self) -> EventKind {
                match self { $( Event::$variant(_) => EventKind::$variant, )* }
            }

            /// The iteration the event belongs to.
            pub fn iteration(&self) -> u64 {
                match self { $( Event::$variant(e) => e.iteration, )* }
            }
        }

        impl<Q: Serialize> Event<Q> {
            /// Appends the payload as JSON to `out`.
            pub fn write_payload_json(&self, out: &mut Vec<u8>) -> serde_json::Result<()> {
                match self { $( Event::$variant(e) => serde_json::to_writer(out, e), )* }
            }
        }

        impl<Q: Serialize> Event<Q> {
            /// Appends the payload as a protobuf message to `out` (see [`crate::proto`]).
            pub fn write_payload_proto(&self, out: &mut Vec<u8>) -> Result<(), crate::proto::ProtoError> {
                match self { $( Event::$variant(e) => crate::proto::encode(e, out), )* }
            }
        }

        impl Event<Vec<f64>> {
            /// Decodes a protobuf payload of the given kind (states become `Vec<f64>`).
            pub fn from_payload_proto(kind: EventKind, data: &[u8]) -> Result<Self, crate::proto::ProtoError> {
                #[allow(dead_code)]
                type Q = Vec<f64>;
                if let Some(event) = hot::read_payload(kind, data) {
                    return Ok(event);
                }
                Ok(match kind { $( EventKind::$variant => Event::$variant(crate::proto::decode::<$payload>(data)?), )* })
            }
        }

        /// The protobuf shape of a kind's payload (states as `rrtrace.Values`).
        pub fn payload_shape(kind: EventKind) -> Result<crate::proto::schema::Shape, crate::proto::ProtoError> {
            #[allow(dead_code)]
            type Q = Vec<f64>;
            match kind { $( EventKind::$variant => crate::proto::schema::trace::<$payload>(), )* }
        }

        impl Event<Vec<f64>> {
            /// Decodes a payload of the given kind (states become `Vec<f64>`).
            pub fn from_payload_json(kind: EventKind, data: &[u8]) -> serde_json::Result<Self> {
                #[allow(dead_code)]
                type Q = Vec<f64>;
                Ok(match kind { $( EventKind::$variant => Event::$variant(serde_json::from_slice::<$payload>(data)?), )* })
            }
        }

        impl Event<Vec<f64>> {
            /// Decodes a payload of the given kind from any serde deserializer (the JSON Lines
            /// reader passes one that tracks the field path and reports unknown fields).
            pub fn deserialize_payload<'de, D: serde::Deserializer<'de>>(kind: EventKind, d: D) -> Result<Self, D::Error> {
                #[allow(dead_code)]
                type Q = Vec<f64>;
                Ok(match kind { $( EventKind::$variant => Event::$variant(<$payload as Deserialize>::deserialize(d)?), )* })
            }
        }

        /// The JSON schema of a kind's payload (states as arrays of numbers), as embedded in MCAP.
        pub fn payload_schema(kind: EventKind) -> serde_json::Value {
            #[allow(dead_code)]
            type Q = Vec<f64>;
            let schema = match kind { $( EventKind::$variant => schemars::schema_for!($payload), )* };
            schema.to_value()
        }
    };
}

events! {
    /// See [`RunStarted`].
    RunStarted(Box<RunStarted<Q>>) = "run_started";
    /// See [`Sample`].
    Sample(Sample<Q>) = "sample";
    /// See [`Nearest`].
    Nearest(Nearest) = "nearest";
    /// See [`SampleSkipped`].
    SampleSkipped(SampleSkipped) = "sample_skipped";
    /// See [`Steer`].
    Steer(Steer<Q>) = "steer";
    /// See [`EdgeRejected`].
    EdgeRejected(EdgeRejected<Q>) = "edge_rejected";
    /// See [`NodeAdded`].
    NodeAdded(NodeAdded<Q>) = "node_added";
    /// See [`GoalReached`].
    GoalReached(GoalReached) = "goal_reached";
    /// See [`Finished`].
    Finished(Finished<Q>) = "finished";
    /// See [`ShortcutAttempt`].
    ShortcutAttempt(ShortcutAttempt) = "shortcut_attempt";
    /// See [`ShortcutFinished`].
    ShortcutFinished(ShortcutFinished<Q>) = "shortcut_finished";
    /// See [`ConnectAttempt`].
    ConnectAttempt(ConnectAttempt<Q>) = "connect_attempt";
    /// See [`TreesSwapped`].
    TreesSwapped(TreesSwapped) = "trees_swapped";
    /// See [`TreesJoined`].
    TreesJoined(TreesJoined) = "trees_joined";
    /// See [`NearSet`].
    NearSet(NearSet) = "near_set";
    /// See [`ParentCandidate`].
    ParentCandidate(ParentCandidate) = "parent_candidate";
    /// See [`Rewired`].
    Rewired(Rewired) = "rewired";
    /// See [`CostsPropagated`].
    CostsPropagated(CostsPropagated) = "costs_propagated";
    /// See [`BestCost`].
    BestCost(BestCost) = "best_cost";
    /// See [`EllipseChanged`].
    EllipseChanged(EllipseChanged) = "ellipse_changed";
    /// See [`NodesPruned`].
    NodesPruned(NodesPruned) = "nodes_pruned";
    /// See [`GridBuilt`].
    GridBuilt(GridBuilt) = "grid_built";
    /// See [`CellExpanded`].
    CellExpanded(CellExpanded) = "cell_expanded";
    /// See [`RoadmapEdge`].
    RoadmapEdge(RoadmapEdge) = "roadmap_edge";
    /// See [`QueryExpansion`].
    QueryExpansion(QueryExpansion) = "query_expansion";
    /// See [`QueryResult`].
    QueryResult(QueryResult<Q>) = "query_result";
    /// See [`StateChecked`].
    StateChecked(StateChecked<Q>) = "state_checked";
    /// See [`MotionChecked`].
    MotionChecked(MotionChecked<Q>) = "motion_checked";
    /// See [`ControlsSampled`].
    ControlsSampled(Box<ControlsSampled<Q>>) = "controls_sampled";
    /// See [`TrajectorySimulated`].
    TrajectorySimulated(Box<TrajectorySimulated<Q>>) = "trajectory_simulated";
    /// See [`MetricRegret`].
    MetricRegret(MetricRegret) = "metric_regret";
    /// See [`PathTrajectory`].
    PathTrajectory(Box<PathTrajectory<Q>>) = "path_trajectory";
    /// See [`SamplerTries`].
    SamplerTries(SamplerTries<Q>) = "sampler_tries";
    /// See [`TimedTrajectory`].
    TimedTrajectory(Box<TimedTrajectory<Q>>) = "timed_trajectory";
    /// See [`LazyEdge`].
    LazyEdge(LazyEdge) = "lazy_edge";
    /// See [`ReplanCycle`].
    ReplanCycle(Box<ReplanCycle<Q>>) = "replan_cycle";
    /// See [`RobotCollided`].
    RobotCollided(RobotCollided<Q>) = "robot_collided";
    /// See [`ReplanFinished`].
    ReplanFinished(Box<ReplanFinished>) = "replan_finished";
    /// See [`PathChecked`].
    PathChecked(PathChecked) = "path_checked";
}

impl EventKind {
    /// The MCAP topic (`"/planner/edge_rejected"`).
    pub fn topic(self) -> String {
        format!("/planner/{}", self.name())
    }

    /// The kind whose topic is `topic`.
    pub fn from_topic(topic: &str) -> Option<EventKind> {
        let name = topic.strip_prefix("/planner/")?;
        EventKind::ALL.iter().copied().find(|k| k.name() == name)
    }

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

/// The serialized `FileDescriptorSet` of a kind's protobuf payload (message
/// [`EventKind::schema_name`]), as embedded in MCAP.
pub fn payload_descriptor(kind: EventKind) -> Result<Vec<u8>, crate::proto::ProtoError> {
    let shape = payload_shape(kind)?;
    let name = kind.schema_name();
    crate::proto::schema::file_descriptor_set(name.trim_start_matches("rrtrace."), &shape)
}

impl EventKind {
    /// The kind's field number in the batch message's `oneof` (`rrtrace.Events.Event`): its
    /// position in [`EventKind::ALL`], from 1. Kinds are only ever appended to that list, so
    /// a number keeps its meaning across versions.
    pub fn batch_field(self) -> u32 {
        // The enum's variants and `ALL` come from one list, in one order (a test checks).
        self as u32 + 1
    }

    /// The kind whose batch field number is `n`.
    pub fn from_batch_field(n: u32) -> Option<EventKind> {
        EventKind::ALL.get((n as usize).checked_sub(1)?).copied()
    }
}

/// Schema name of the batch message (topic [`crate::format::EVENTS_TOPIC`]).
pub const BATCH_SCHEMA_NAME: &str = "rrtrace.Events";

/// The serialized `FileDescriptorSet` of the batch message: `rrtrace.Events { repeated Event
/// events = 1; }`, each `Event` a `oneof` of every kind's payload message (by
/// [`EventKind::batch_field`]).
pub fn batch_descriptor() -> Result<Vec<u8>, crate::proto::ProtoError> {
    let members = EventKind::ALL
        .iter()
        .map(|&k| {
            let name = k.schema_name().trim_start_matches("rrtrace.").to_string();
            payload_shape(k).map(|shape| (k.name(), name, shape))
        })
        .collect::<Result<Vec<_>, _>>()?;
    crate::proto::schema::batch_descriptor_set("Events", "Event", "events", &members)
}

/// The JSON schema of a batch message: `{"events": [{"<kind>": payload}, ...]}`, each element
/// an object with exactly one key, the kind's name, holding its payload.
pub fn batch_schema() -> serde_json::Value {
    use serde_json::{json, Map, Value};
    let mut defs = Map::new();
    let mut choices = Vec::new();
    for &kind in EventKind::ALL {
        let mut schema = payload_schema(kind);
        if let Some(obj) = schema.as_object_mut() {
            obj.remove("$schema");
            if let Some(Value::Object(d)) = obj.remove("$defs") {
                for (name, def) in d {
                    defs.entry(name).or_insert(def);
                }
            }
        }
        choices.push(json!({
            "type": "object",
            "properties": { kind.name(): schema },
            "required": [kind.name()],
            "additionalProperties": false,
        }));
    }
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": BATCH_SCHEMA_NAME,
        "type": "object",
        "properties": { "events": { "type": "array", "items": { "oneOf": choices } } },
        "required": ["events"],
        "$defs": defs,
    })
}

impl<Q: Serialize> Event<Q> {
    /// Appends the event as one element of a protobuf batch message (field 1 of
    /// `rrtrace.Events`, holding the payload in its kind's `oneof` field).
    pub fn write_batched_proto(&self, out: &mut Vec<u8>) -> Result<(), crate::proto::ProtoError> {
        self.write_batched_with(out, |out| self.write_payload_proto(out))
    }

    /// A batch element around the payload `payload` writes.
    fn write_batched_with(
        &self,
        out: &mut Vec<u8>,
        payload: impl FnOnce(&mut Vec<u8>) -> Result<(), crate::proto::ProtoError>,
    ) -> Result<(), crate::proto::ProtoError> {
        use crate::proto::wire::{close_len, open_len, put_tag, LEN};
        put_tag(out, 1, LEN);
        let element = open_len(out);
        put_tag(out, self.kind().batch_field(), LEN);
        let start = open_len(out);
        payload(out)?;
        close_len(out, start);
        close_len(out, element);
        Ok(())
    }

    /// [`write_batched_proto`](Self::write_batched_proto), the same bytes, with the kinds a
    /// run emits most encoded by hand (the `hot` module) where the states allow.
    pub fn write_batched_proto_fast(&self, out: &mut Vec<u8>) -> Result<(), crate::proto::ProtoError>
    where
        Q: crate::space::State,
    {
        self.write_batched_with(
            out,
            |out| {
                if hot::write_payload(self, out) {
                    Ok(())
                } else {
                    self.write_payload_proto(out)
                }
            },
        )
    }

    /// Appends the event as one element of a JSON batch message: `{"<kind>":payload}`.
    pub fn write_batched_json(&self, out: &mut Vec<u8>) -> serde_json::Result<()> {
        out.extend_from_slice(b"{\"");
        out.extend_from_slice(self.kind().name().as_bytes());
        out.extend_from_slice(b"\":");
        self.write_payload_json(out)?;
        out.push(b'}');
        Ok(())
    }
}

impl Event<Vec<f64>> {
    /// Decodes one element of a protobuf batch message (an `rrtrace.Events.Event`).
    pub fn from_batched_proto(element: &[u8]) -> Result<Self, crate::proto::ProtoError> {
        use crate::proto::wire::{Reader, Value};
        use crate::proto::ProtoError;
        let mut r = Reader::new(element);
        let mut event = None;
        while let Some((n, value)) = r.field()? {
            let Value::Len(payload) = value else {
                return Err(ProtoError::Shape(format!("an event's field {n} is not a payload message")));
            };
            let kind = EventKind::from_batch_field(n)
                .ok_or_else(|| ProtoError::Shape(format!("field {n} names no event kind this version knows")))?;
            // As protobuf does with a `oneof`: the last member present wins.
            event = Some(Event::from_payload_proto(kind, payload)?);
        }
        event.ok_or_else(|| ProtoError::Shape("an event with no payload".into()))
    }

    /// Decodes a JSON batch message into its events, in order.
    pub fn from_batch_json(data: &[u8]) -> Result<Vec<Self>, String> {
        #[derive(Deserialize)]
        struct Batch {
            events: Vec<serde_json::Map<String, serde_json::Value>>,
        }
        let batch: Batch = serde_json::from_slice(data).map_err(|e| e.to_string())?;
        let mut out = Vec::with_capacity(batch.events.len());
        for (i, element) in batch.events.into_iter().enumerate() {
            let mut entries = element.into_iter();
            let (Some((name, payload)), None) = (entries.next(), entries.next()) else {
                return Err(format!("events[{i}]: expected one key, the event kind"));
            };
            let kind = EventKind::ALL
                .iter()
                .copied()
                .find(|k| k.name() == name)
                .ok_or_else(|| format!("events[{i}]: unknown event kind `{name}`"))?;
            out.push(Event::deserialize_payload(kind, payload).map_err(|e| format!("events[{i}].{name}: {e}"))?);
        }
        Ok(out)
    }
}

impl<Q> Event<Q> {
    /// Position on the `shortcut` timeline (attempt number; `tries + 1` for the end), for
    /// shortcut events; `None` for planner events.
    pub fn shortcut_step(&self) -> Option<u32> {
        match self {
            Event::ShortcutAttempt(e) => Some(e.attempt),
            Event::ShortcutFinished(e) => Some(e.tries + 1),
            Event::TimedTrajectory(e) => Some(e.step),
            Event::PathChecked(e) => Some(e.step),
            _ => None,
        }
    }
}

impl<Q> Event<Q> {
    /// Position on the `time` timeline (simulated seconds), for `rrtrace replan`'s events;
    /// `None` for the others.
    pub fn replan_time(&self) -> Option<f64> {
        match self {
            Event::ReplanCycle(e) => Some(e.time),
            Event::RobotCollided(e) => Some(e.time),
            Event::ReplanFinished(e) => Some(e.time),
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
}

impl<Q: Serialize> Event<Q> {
    /// The same event with states as plain coordinate vectors (what readers produce), by
    /// the same JSON encoding the MCAP sink writes (exact: floats round-trip).
    pub fn to_recorded(&self) -> serde_json::Result<Event<Vec<f64>>> {
        Event::from_payload_json(self.kind(), &self.payload_json()?)
    }
}

impl<Q: crate::space::State> Event<Q> {
    /// As [`Event::to_recorded`], by the protobuf encoding (what a protobuf MCAP file holds,
    /// exactly as its reader decodes it), reusing `buffer`: several times faster for the
    /// kinds a run emits most.
    pub fn to_recorded_proto(&self, buffer: &mut Vec<u8>) -> Result<Event<Vec<f64>>, crate::proto::ProtoError> {
        buffer.clear();
        if !hot::write_payload(self, buffer) {
            self.write_payload_proto(buffer)?;
        }
        Event::from_payload_proto(self.kind(), buffer)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_events() -> Vec<Event<Vec<f64>>> {
        vec![
            Event::Sample(Sample { iteration: 7, state: vec![1.5, -0.25], goal_biased: false, tree: 1 }),
            Event::Nearest(Nearest { iteration: 7, node: 3, distance: 0.1 + 0.2, tree: 0 }),
            Event::NodeAdded(NodeAdded {
                iteration: 7,
                node: 4,
                parent: Some(3),
                state: vec![f64::MIN_POSITIVE, 1e300],
                cost: 0.0,
                tree: 0,
            }),
            Event::Finished(Finished {
                iteration: 7,
                outcome: OutcomeKind::IterationBudget,
                nodes: 5,
                path: vec![],
                path_length: None,
            }),
        ]
    }

    /// The oneof's field numbers are the kinds' positions, pinned: files depend on them.
    #[test]
    fn batch_field_numbers_are_the_kinds_positions() {
        assert_eq!(EventKind::RunStarted.batch_field(), 1);
        assert_eq!(EventKind::Sample.batch_field(), 2);
        assert_eq!(EventKind::NodeAdded.batch_field(), 7);
        // New kinds go at the end: the ones before keep their numbers.
        assert_eq!(EventKind::ReplanFinished.batch_field(), 38);
        assert_eq!(EventKind::PathChecked.batch_field(), EventKind::ALL.len() as u32);
        for &k in EventKind::ALL {
            assert_eq!(EventKind::from_batch_field(k.batch_field()), Some(k));
            // `CountingSink` indexes by discriminant: it must be the position in ALL.
            assert_eq!(k as usize + 1, k.batch_field() as usize);
        }
        assert_eq!(EventKind::from_batch_field(0), None);
        assert_eq!(EventKind::from_batch_field(EventKind::ALL.len() as u32 + 1), None);
    }

    #[test]
    fn batches_round_trip_in_both_encodings() {
        let events = sample_events();
        let mut proto = Vec::new();
        let mut json = b"{\"events\":[".to_vec();
        for (i, e) in events.iter().enumerate() {
            e.write_batched_proto(&mut proto).unwrap();
            if i > 0 {
                json.push(b',');
            }
            e.write_batched_json(&mut json).unwrap();
        }
        json.extend_from_slice(b"]}");
        let mut r = crate::proto::wire::Reader::new(&proto);
        let mut back = Vec::new();
        while let Some((n, v)) = r.field().unwrap() {
            let (1, crate::proto::wire::Value::Len(element)) = (n, v) else { panic!("field {n}") };
            back.push(Event::from_batched_proto(element).unwrap());
        }
        assert_eq!(back, events);
        assert_eq!(Event::from_batch_json(&json).unwrap(), events);
    }

    #[test]
    fn malformed_batch_elements_are_errors() {
        // Field 99 names no kind; field 2 (`sample`) as a varint is no payload; nothing at all.
        for bad in [&[0xfa, 0x06, 0x00][..], &[0x10, 0x01], &[]] {
            assert!(Event::from_batched_proto(bad).is_err(), "{bad:?}");
        }
        for bad in
            [&br#"{"events":[{}]}"#[..], br#"{"events":[{"sample":{},"nearest":{}}]}"#, br#"{"events":[{"nope":{}}]}"#]
        {
            assert!(Event::from_batch_json(bad).is_err(), "{}", String::from_utf8_lossy(bad));
        }
    }

    /// The batch's JSON schema merges every kind's definitions without a clash, and the batch's
    /// descriptor set names every kind's message.
    #[test]
    fn the_batch_schemas_describe_every_kind() {
        let mut defs = serde_json::Map::new();
        for &kind in EventKind::ALL {
            if let Some(serde_json::Value::Object(d)) = payload_schema(kind).get("$defs") {
                for (name, def) in d {
                    let seen = defs.entry(name.clone()).or_insert_with(|| def.clone());
                    assert_eq!(seen, def, "two kinds define `{name}` differently");
                }
            }
        }
        let schema = batch_schema();
        assert_eq!(
            schema["properties"]["events"]["items"]["oneOf"].as_array().map(Vec::len),
            Some(EventKind::ALL.len())
        );
        let fds = batch_descriptor().unwrap();
        for &kind in EventKind::ALL {
            let name = kind.schema_name();
            let short = name.trim_start_matches("rrtrace.");
            assert!(fds.windows(short.len()).any(|w| w == short.as_bytes()), "{name}");
        }
    }
}
