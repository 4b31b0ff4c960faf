//! Recordings are untrusted input: every decoded event is checked against what the file has
//! held so far before any reader, analysis or picture sees it.
//!
//! The rules keep every later allocation, loop and index bounded by what the file really holds:
//! node ids are dense and in insertion order, and every id an event names is a node already
//! added; iterations never go back and never run ahead of the events read (each iteration has
//! at least one event); lists (paths, near sets, pruned sets) are no longer than the nodes or
//! events they can refer to; states have the space's dimension and finite coordinates; names
//! are short. A violation names the field; [`super::McapEvents`] adds the file, topic,
//! sequence and log time.

use crate::event::{Event, NodeId};
use crate::recording::RunHeader;

/// The largest state dimension accepted for a space this build does not know.
pub const MAX_STATE_DIM: usize = 64;

/// The longest planner, space or rng name accepted in `run_started`.
pub const MAX_NAME_LEN: usize = 64;

/// A field of an event breaks a rule.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// The field (`node`, `parent`, `path[3]`, ...).
    pub field: String,
    /// What is wrong with it.
    pub message: String,
}

fn bad(field: impl Into<String>, message: impl Into<String>) -> Violation {
    Violation { field: field.into(), message: message.into() }
}

/// The running model of a recording that each event is checked against.
#[derive(Debug, Clone)]
pub struct Validator {
    /// State dimension, from the header's space (None: unknown space, any dimension up to
    /// [`MAX_STATE_DIM`], but the same throughout the file).
    dim: Option<usize>,
    nodes: u64,
    events: u64,
    iteration: u64,
    started: bool,
    /// The final path's waypoint count, once `finished` was read (shortcut indices refer to it).
    finished_path: Option<usize>,
    /// Grid size from `grid_built` (grid A*): cells must lie inside it.
    grid: Option<[u32; 2]>,
    cells: u64,
    /// `rrtrace replan`: cycles read, the time reached, and whether `replan_finished` came.
    replan_cycles: u32,
    replan_time: f64,
    replan_done: bool,
}

/// The state dimension of a space named in a header (`point2` → 2).
pub fn space_dimension(space: &str) -> Option<usize> {
    match space {
        "point2" => Some(2),
        "se2" => Some(3),
        _ => None,
    }
}

/// The state dimension a header declares: its `space_info` (when within the bound), else what
/// the space's name implies.
pub fn header_dimension(header: &RunHeader) -> Option<usize> {
    match &header.space_info {
        Some(info) if (1..=MAX_STATE_DIM).contains(&info.dimension) => Some(info.dimension),
        _ => space_dimension(&header.space),
    }
}

impl Validator {
    /// A validator for a recording with this header.
    pub fn new(header: &RunHeader) -> Self {
        Validator {
            dim: header_dimension(header),
            nodes: 0,
            events: 0,
            iteration: 0,
            started: false,
            finished_path: None,
            grid: None,
            cells: 0,
            replan_cycles: 0,
            replan_time: 0.0,
            replan_done: false,
        }
    }

    fn node(&self, field: &str, id: NodeId) -> Result<(), Violation> {
        if u64::from(id) < self.nodes {
            Ok(())
        } else {
            Err(bad(field, format!("node {id} does not exist ({} nodes added so far)", self.nodes)))
        }
    }

    fn nodes_list(&self, field: &str, ids: &[NodeId]) -> Result<(), Violation> {
        if ids.len() as u64 > self.nodes {
            return Err(bad(field, format!("lists {} nodes, but only {} exist", ids.len(), self.nodes)));
        }
        for (k, &id) in ids.iter().enumerate() {
            self.node(&format!("{field}[{k}]"), id)?;
        }
        Ok(())
    }

    fn state(&mut self, field: &str, q: &[f64]) -> Result<(), Violation> {
        match self.dim {
            Some(d) if q.len() != d => {
                return Err(bad(field, format!("has {} coordinates, the space has {d}", q.len())));
            }
            None if q.len() > MAX_STATE_DIM || q.is_empty() => {
                return Err(bad(field, format!("has {} coordinates (1 to {MAX_STATE_DIM} accepted)", q.len())));
            }
            None => self.dim = Some(q.len()),
            _ => {}
        }
        if let Some(k) = q.iter().position(|c| !c.is_finite()) {
            return Err(bad(format!("{field}[{k}]"), "is not a finite number"));
        }
        Ok(())
    }

    /// A workspace point (a contact, a cell centre): finite, whatever the space.
    fn point(&self, field: &str, p: &[f64; 2]) -> Result<(), Violation> {
        if let Some(k) = p.iter().position(|c| !c.is_finite()) {
            return Err(bad(format!("{field}[{k}]"), "is not a finite number"));
        }
        Ok(())
    }

    fn path(&mut self, field: &str, path: &[Vec<f64>], limit: u64) -> Result<(), Violation> {
        if path.len() as u64 > limit {
            return Err(bad(
                field,
                format!("has {} waypoints, more than the {limit} the file can account for", path.len()),
            ));
        }
        for (k, q) in path.iter().enumerate() {
            self.state(&format!("{field}[{k}]"), q)?;
        }
        Ok(())
    }

    fn finite(field: &str, x: f64) -> Result<(), Violation> {
        if x.is_finite() {
            Ok(())
        } else {
            Err(bad(field, format!("{x} is not a finite number")))
        }
    }

    fn tree(t: u8) -> Result<(), Violation> {
        if t <= 1 {
            Ok(())
        } else {
            Err(bad("tree", format!("{t} is not a tree (0 = start tree, 1 = goal tree)")))
        }
    }

    /// Checks one event (in file order) and, if it passes, takes it into the model.
    pub fn check(&mut self, e: &Event<Vec<f64>>) -> Result<(), Violation> {
        self.order(e)?;
        // Anything that refers to nodes can only refer to those added so far.
        let any_list = self.nodes.max(self.cells) + 2;
        match e {
            Event::RunStarted(r) => self.run_started(r)?,
            Event::Sample(s) => {
                Self::tree(s.tree)?;
                self.state("state", &s.state)?;
            }
            Event::ReplanCycle(c) => self.replan_cycle(c)?,
            Event::RobotCollided(c) => self.state("robot", &c.robot)?,
            Event::ReplanFinished(f) => self.replan_finished(f)?,
            Event::LazyEdge(l) => {
                self.node("from", l.from)?;
                self.node("to", l.to)?;
            }
            Event::TimedTrajectory(t) => self.timed_trajectory(t)?,
            Event::SamplerTries(t) => self.sampler_tries(t)?,
            Event::Nearest(n) => {
                Self::tree(n.tree)?;
                self.node("node", n.node)?;
                Self::finite("distance", n.distance)?;
            }
            Event::SampleSkipped(s) => {
                Self::tree(s.tree)?;
                self.node("node", s.node)?;
            }
            Event::Steer(s) => {
                Self::tree(s.tree)?;
                self.node("from", s.from)?;
                self.state("state", &s.state)?;
            }
            Event::EdgeRejected(r) => {
                Self::tree(r.tree)?;
                self.node("from", r.from)?;
                self.state("to", &r.to)?;
                if let Some(c) = r.contact {
                    self.point("contact", &c)?;
                }
            }
            Event::NodeAdded(a) => self.node_added(a)?,
            Event::GoalReached(g) => self.node("node", g.node)?,
            Event::Finished(f) => {
                let counted = if self.grid.is_some() { self.cells } else { self.nodes };
                if f.nodes != counted {
                    return Err(bad("nodes", format!("says {} nodes, the file added {counted}", f.nodes)));
                }
                self.path("path", &f.path, any_list)?;
                self.finished_path = Some(f.path.len());
            }
            Event::ShortcutAttempt(s) => {
                let n = self.finished_path.unwrap_or(0) as u64;
                if !(s.i < s.j && u64::from(s.j) < n.max(1)) {
                    return Err(bad("j", format!("waypoints {}..{} are not in a path of {n}", s.i, s.j)));
                }
            }
            Event::ShortcutFinished(s) => {
                let n = self.finished_path.unwrap_or(0) as u64;
                self.path("path", &s.path, n)?;
            }
            Event::ConnectAttempt(c) => {
                Self::tree(c.tree)?;
                self.state("target", &c.target)?;
                self.node("last", c.last)?;
            }
            Event::TreesSwapped(t) => Self::tree(t.active)?,
            Event::TreesJoined(j) => {
                self.node("start_node", j.start_node)?;
                self.node("goal_node", j.goal_node)?;
            }
            Event::NearSet(n) => self.nodes_list("nodes", &n.nodes)?,
            Event::ParentCandidate(p) => self.node("candidate", p.candidate)?,
            Event::Rewired(r) => {
                self.node("node", r.node)?;
                self.node("old_parent", r.old_parent)?;
                self.node("new_parent", r.new_parent)?;
            }
            Event::CostsPropagated(c) => {
                self.node("root", c.root)?;
                self.nodes_list("nodes", &c.nodes)?;
                if c.costs.len() != c.nodes.len() {
                    return Err(bad("costs", format!("has {} entries for {} nodes", c.costs.len(), c.nodes.len())));
                }
            }
            Event::BestCost(b) => self.node("node", b.node)?,
            Event::EllipseChanged(el) => {
                for (field, x) in [("c_best", el.c_best), ("c_min", el.c_min), ("angle", el.angle)] {
                    Self::finite(field, x)?;
                }
                self.point("centre", &el.centre)?;
                self.state("axes", &el.axes)?;
            }
            Event::NodesPruned(p) => self.nodes_list("nodes", &p.nodes)?,
            Event::GridBuilt(g) => {
                if self.grid.is_some() {
                    return Err(bad("(kind)", "a second grid_built"));
                }
                self.grid = Some([g.cols, g.rows]);
            }
            Event::CellExpanded(c) => {
                let Some([cols, rows]) = self.grid else {
                    return Err(bad("cell", "a cell before grid_built"));
                };
                if c.cell[0] >= cols || c.cell[1] >= rows {
                    return Err(bad("cell", format!("{:?} lies outside the {cols} x {rows} grid", c.cell)));
                }
                self.point("at", &c.at)?;
                self.cells += 1;
            }
            Event::RoadmapEdge(r) => {
                self.node("a", r.a)?;
                self.node("b", r.b)?;
            }
            Event::QueryExpansion(q) => self.node("node", q.node)?,
            Event::StateChecked(c) => self.state("state", &c.state)?,
            Event::MotionChecked(m) => {
                self.state("from", &m.from)?;
                self.state("to", &m.to)?;
            }
            Event::ControlsSampled(c) => self.controls_sampled(c)?,
            Event::TrajectorySimulated(t) => self.trajectory_simulated(t)?,
            Event::MetricRegret(r) => {
                self.node("chosen", r.chosen)?;
                self.node("best", r.best)?;
            }
            Event::PathTrajectory(p) => self.path_trajectory(p)?,
            Event::QueryResult(q) => {
                self.node("start_node", q.start_node)?;
                self.node("goal_node", q.goal_node)?;
                self.path("path", &q.path, any_list)?;
            }
            Event::PathChecked(p) => self.path_checked(p, any_list)?,
        }
        Ok(())
    }
}

/// The rules of the kinds with more than a few fields.
impl Validator {
    /// The rules of where an event may stand: `run_started` first, iterations never going back
    /// nor running ahead of the events read, replanning events after `finished` in time order,
    /// nothing else after `finished` but shortcutting.
    fn order(&mut self, e: &Event<Vec<f64>>) -> Result<(), Violation> {
        self.events += 1;
        let it = e.iteration();
        if !self.started && !matches!(e, Event::RunStarted(_)) {
            return Err(bad("(kind)", "the first event must be run_started"));
        }
        if it < self.iteration {
            return Err(bad("iteration", format!("{it} goes back (the previous event was at {})", self.iteration)));
        }
        if it > self.events {
            return Err(bad(
                "iteration",
                format!("{it} runs ahead of the file: only {} events read (every iteration has one)", self.events),
            ));
        }
        if let Some(t) = e.replan_time() {
            Self::finite("time", t)?;
            if self.finished_path.is_none() {
                return Err(bad("(kind)", format!("a {} event before finished", e.kind().name())));
            }
            if self.replan_done {
                return Err(bad("(kind)", format!("a {} event after replan_finished", e.kind().name())));
            }
            if t < self.replan_time {
                return Err(bad(
                    "time",
                    format!("{t} goes back (the previous replan event was at {})", self.replan_time),
                ));
            }
            self.replan_time = t;
        } else if self.finished_path.is_some() && e.shortcut_step().is_none() {
            return Err(bad("(kind)", format!("a {} event after finished", e.kind().name())));
        }
        self.iteration = it;
        Ok(())
    }

    /// The rules of `run_started`.
    fn run_started(&mut self, r: &crate::event::RunStarted<Vec<f64>>) -> Result<(), Violation> {
        if self.started {
            return Err(bad("(kind)", "a second run_started"));
        }
        self.started = true;
        for (field, s) in [("planner", &r.planner), ("space", &r.space), ("rng", &r.rng)] {
            if s.len() > MAX_NAME_LEN {
                return Err(bad(field, format!("is {} bytes long (at most {MAX_NAME_LEN})", s.len())));
            }
        }
        self.state("start", &r.start)?;
        self.state("goal", &r.goal)?;
        Ok(())
    }

    /// The rules of `replan_cycle`.
    fn replan_cycle(&mut self, c: &crate::event::ReplanCycle<Vec<f64>>) -> Result<(), Violation> {
        if c.cycle != self.replan_cycles {
            return Err(bad(
                "cycle",
                format!("{} is out of order: cycles are numbered densely, the next is {}", c.cycle, self.replan_cycles),
            ));
        }
        self.replan_cycles += 1;
        self.state("robot", &c.robot)?;
        for (k, o) in c.obstacles.iter().enumerate() {
            for x in o.offset.iter().chain(&o.velocity) {
                Self::finite(&format!("obstacles[{k}]"), *x)?;
            }
        }
        if let Some(p) = c.contact {
            self.point("contact", &p)?;
        }
        if c.blocked_segment.is_some() != c.stale {
            return Err(bad("blocked_segment", "is given exactly when the path is stale"));
        }
        // The points come from the message itself: its length bounds them.
        self.path("path", &c.path, u64::MAX)?;
        Ok(())
    }

    /// The rules of `replan_finished`.
    fn replan_finished(&mut self, f: &crate::event::ReplanFinished) -> Result<(), Violation> {
        if f.cycles != self.replan_cycles {
            return Err(bad("cycles", format!("says {} cycles, the file has {}", f.cycles, self.replan_cycles)));
        }
        Self::finite("travelled", f.travelled)?;
        if let Some(t) = f.baseline_first_collision {
            Self::finite("baseline_first_collision", t)?;
        }
        self.replan_done = true;
        Ok(())
    }

    /// The rules of `timed_trajectory`.
    fn timed_trajectory(&mut self, t: &crate::event::TimedTrajectory<Vec<f64>>) -> Result<(), Violation> {
        let n = t.waypoints.len();
        if t.segment_durations.len() + 1 != n || t.half_blends.len() != n {
            return Err(bad(
                "segment_durations",
                format!("{} segments and {} blends for {n} waypoints", t.segment_durations.len(), t.half_blends.len()),
            ));
        }
        let m = t.times.len();
        if t.positions.len() != m || t.velocities.len() != m || t.accelerations.len() != m {
            return Err(bad("positions", format!("samples of unequal lengths for {m} times")));
        }
        for (field, xs) in [
            ("v_max", &t.v_max),
            ("a_max", &t.a_max),
            ("segment_durations", &t.segment_durations),
            ("half_blends", &t.half_blends),
            ("times", &t.times),
        ] {
            for x in xs.iter() {
                Self::finite(field, *x)?;
            }
        }
        Self::finite("duration", t.duration)?;
        Self::finite("stop_and_go_duration", t.stop_and_go_duration)?;
        // The points come from the message itself: its length bounds them.
        self.path("waypoints", &t.waypoints, u64::MAX)?;
        self.path("positions", &t.positions, u64::MAX)?;
        for v in t.velocities.iter().chain(&t.accelerations) {
            for x in v {
                Self::finite("velocities", *x)?;
            }
        }
        Ok(())
    }

    /// The rules of `sampler_tries`.
    fn sampler_tries(&mut self, t: &crate::event::SamplerTries<Vec<f64>>) -> Result<(), Violation> {
        Self::tree(t.tree)?;
        if t.sampler.len() > MAX_NAME_LEN {
            return Err(bad("sampler", format!("is {} bytes long (at most {MAX_NAME_LEN})", t.sampler.len())));
        }
        if t.tries == 0 || t.rejected.len() as u64 > u64::from(t.tries) {
            return Err(bad("tries", format!("{} tries cannot have {} rejected points", t.tries, t.rejected.len())));
        }
        // The points come from the message itself: its length bounds them.
        self.path("rejected", &t.rejected, u64::MAX)?;
        Ok(())
    }

    /// The rules of `node_added`.
    fn node_added(&mut self, a: &crate::event::NodeAdded<Vec<f64>>) -> Result<(), Violation> {
        Self::tree(a.tree)?;
        if u64::from(a.node) != self.nodes {
            return Err(bad(
                "node",
                format!("{} is out of order: node ids are dense, the next is {}", a.node, self.nodes),
            ));
        }
        if let Some(p) = a.parent {
            self.node("parent", p)?;
        }
        self.state("state", &a.state)?;
        Self::finite("cost", a.cost)?;
        self.nodes += 1;
        Ok(())
    }

    /// The rules of `path_checked`: no more segments than a path of the file can have, each
    /// colliding segment one of them, in order, with a finite contact.
    fn path_checked(&mut self, p: &crate::event::PathChecked, any_list: u64) -> Result<(), Violation> {
        if u64::from(p.segments) > any_list {
            return Err(bad(
                "segments",
                format!("{} segments, more than the {any_list} the file can account for", p.segments),
            ));
        }
        if p.colliding.len() > p.segments as usize {
            return Err(bad("colliding", format!("lists {} segments of {}", p.colliding.len(), p.segments)));
        }
        let mut previous = None;
        for (k, c) in p.colliding.iter().enumerate() {
            if c.segment >= p.segments || previous.is_some_and(|s| c.segment <= s) {
                return Err(bad(
                    format!("colliding[{k}].segment"),
                    format!("{} is not a later segment of {}", c.segment, p.segments),
                ));
            }
            previous = Some(c.segment);
            if let Some(at) = c.contact {
                self.point(&format!("colliding[{k}].contact"), &at)?;
            }
        }
        if p.min_clearance.is_nan() || p.min_clearance < 0.0 {
            return Err(bad("min_clearance", format!("{} is not a clearance (a number >= 0)", p.min_clearance)));
        }
        Ok(())
    }

    /// The rules of `controls_sampled`.
    fn controls_sampled(&mut self, c: &crate::event::ControlsSampled<Vec<f64>>) -> Result<(), Violation> {
        self.node("from", c.from)?;
        Self::finite("duration", c.duration)?;
        let n = c.controls.len();
        if c.ends.len() != n || c.scores.len() != n {
            return Err(bad("ends", format!("{} ends and {} scores for {n} controls", c.ends.len(), c.scores.len())));
        }
        if c.chosen as usize >= n {
            return Err(bad("chosen", format!("{} is not one of the {n} controls", c.chosen)));
        }
        for (k, u) in c.controls.iter().enumerate() {
            self.point(&format!("controls[{k}]"), u)?;
        }
        // The states come from the message itself: its length bounds them.
        self.path("ends", &c.ends, u64::MAX)?;
        Ok(())
    }

    /// The rules of `trajectory_simulated`.
    fn trajectory_simulated(&mut self, t: &crate::event::TrajectorySimulated<Vec<f64>>) -> Result<(), Violation> {
        self.node("from", t.from)?;
        self.point("control", &t.control)?;
        Self::finite("duration", t.duration)?;
        Self::finite("dt", t.dt)?;
        if t.states.is_empty() {
            return Err(bad("states", "is empty (state 0 is the node's own)"));
        }
        if let Some(k) = t.first_collision {
            if k as usize >= t.states.len() {
                return Err(bad("first_collision", format!("{k} is not one of {} states", t.states.len())));
            }
        }
        self.path("states", &t.states, u64::MAX)?;
        Ok(())
    }

    /// The rules of `path_trajectory`.
    fn path_trajectory(&mut self, p: &crate::event::PathTrajectory<Vec<f64>>) -> Result<(), Violation> {
        if p.times.len() != p.states.len() {
            return Err(bad("times", format!("{} times for {} states", p.times.len(), p.states.len())));
        }
        if p.controls.len() != p.durations.len() {
            return Err(bad("durations", format!("{} durations for {} controls", p.durations.len(), p.controls.len())));
        }
        for (k, t) in p.times.iter().enumerate() {
            Self::finite(&format!("times[{k}]"), *t)?;
        }
        self.path("states", &p.states, u64::MAX)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::event::{NodeAdded, RunStarted};

    fn header() -> RunHeader {
        RunHeader { space: "point2".into(), ..RunHeader::default() }
    }

    fn started() -> Event<Vec<f64>> {
        Event::RunStarted(Box::new(RunStarted {
            iteration: 0,
            planner: "rrt".into(),
            space: "point2".into(),
            rng: "chacha".into(),
            seed: 0,
            params: serde_json::Value::Null,
            start: vec![0.0, 0.0],
            goal: vec![1.0, 1.0],
        }))
    }

    fn add(iteration: u64, node: u32, parent: Option<u32>, state: Vec<f64>) -> Event<Vec<f64>> {
        Event::NodeAdded(NodeAdded { iteration, node, parent, state, cost: 0.0, tree: 0 })
    }

    #[test]
    fn accepts_dense_ids_and_rejects_the_rest() {
        let mut v = Validator::new(&header());
        v.check(&started()).unwrap();
        v.check(&add(0, 0, None, vec![0.0, 0.0])).unwrap();
        v.check(&add(1, 1, Some(0), vec![0.5, 0.0])).unwrap();
        assert_eq!(v.check(&add(2, 4_000_000_000, Some(0), vec![0.5, 0.0])).unwrap_err().field, "node");
        let mut v = Validator::new(&header());
        v.check(&started()).unwrap();
        v.check(&add(0, 0, None, vec![0.0, 0.0])).unwrap();
        assert_eq!(v.check(&add(1, 1, Some(7), vec![0.5, 0.0])).unwrap_err().field, "parent");
        assert_eq!(v.check(&add(1, 1, Some(0), vec![0.5])).unwrap_err().field, "state");
        assert_eq!(v.check(&add(1, 1, Some(0), vec![0.5, f64::INFINITY])).unwrap_err().field, "state[1]");
        assert_eq!(v.check(&add(999, 1, Some(0), vec![0.5, 0.0])).unwrap_err().field, "iteration");
    }

    #[test]
    fn a_path_check_lists_only_segments_the_file_can_have() {
        use crate::event::{CheckedPath, Finished, OutcomeKind, PathChecked, PathCollision};
        let mut v = Validator::new(&header());
        v.check(&started()).unwrap();
        v.check(&add(0, 0, None, vec![0.0, 0.0])).unwrap();
        let path = vec![vec![0.0, 0.0], vec![1.0, 1.0]];
        let finished = Finished { iteration: 0, outcome: OutcomeKind::Solved, nodes: 1, path, path_length: Some(1.4) };
        v.check(&Event::Finished(finished)).unwrap();
        let hit = |segment| PathCollision { segment, obstacle: Some(0), contact: Some([0.5, 0.5]) };
        let check = |segments, colliding, min_clearance| {
            Event::PathChecked(PathChecked {
                iteration: 0,
                step: 3,
                path: CheckedPath::Planner,
                query: 0,
                segments,
                colliding,
                min_clearance,
            })
        };
        v.check(&check(1, vec![hit(0)], 0.0)).unwrap();
        assert_eq!(v.clone().check(&check(4_000_000_000, vec![], 0.0)).unwrap_err().field, "segments");
        assert_eq!(v.clone().check(&check(2, vec![hit(1), hit(0)], 0.0)).unwrap_err().field, "colliding[1].segment");
        assert_eq!(v.clone().check(&check(1, vec![hit(5)], 0.0)).unwrap_err().field, "colliding[0].segment");
        assert_eq!(v.clone().check(&check(1, vec![], f64::NAN)).unwrap_err().field, "min_clearance");
    }

    #[test]
    fn the_first_event_is_run_started() {
        let mut v = Validator::new(&header());
        assert_eq!(v.check(&add(0, 0, None, vec![0.0, 0.0])).unwrap_err().field, "(kind)");
    }
}
