//! What a whole run amounts to, folded from its events in one pass: the figures `inspect`
//! prints.
//!
//! One fold, [`SummaryFold`], serves both ends. The MCAP sink feeds it every event it writes
//! and stores the result as the `rrtrace.summary` metadata record at the end of the file
//! ([`crate::format::SUMMARY_METADATA_NAME`]), so `inspect` reads a big recording's summary
//! without decoding its events; a reader of an older file (or one without the record) folds
//! the decoded events through the same code. Either way the figures are the same.
//!
//! The fold needs no tree: it counts, and keeps the few values it reports. Its memory is a
//! few hundred bytes whatever the run's length.

use crate::event::{CheckedPath, Event, EventKind, NodeId, OutcomeKind, PathCollision, ReplanFinished};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Version of the summary record's content; a reader ignores a record of another version.
pub const SUMMARY_VERSION: u32 = 1;

/// What a run amounts to: its outcome, its size, and what each kind of planner adds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// The run's outcome as `plan` and `bench` name it: the planner's, or `path_collides` for
    /// a run whose path the certified re-check rejects; `unfinished` without a `finished`
    /// event (a killed run). In JSON: `outcome`.
    #[serde(rename = "outcome")]
    pub verdict: String,
    /// The planner's own outcome (`None` if the recording has no `finished` event, e.g. a
    /// killed run). In JSON: `planner_outcome` (`outcome` is the verdict).
    #[serde(rename = "planner_outcome")]
    pub outcome: Option<OutcomeKind>,
    /// Iterations recorded.
    pub iterations: u64,
    /// Nodes added.
    pub nodes: u64,
    /// Events per kind (every kind this build knows, zero included).
    pub counts: BTreeMap<String, u64>,
    /// Rejected edges / steer attempts; for planners we did not write, which report motion
    /// checks and no steps, invalid motion checks / motion checks.
    pub rejection_rate: f64,
    /// What `rejection_rate` is a share of: `"steps"` or `"motion checks"`.
    pub rejection_of: String,
    /// Iteration at which the goal was first reached.
    pub first_solution_iteration: Option<u64>,
    /// Raw path length.
    pub path_length: Option<f64>,
    /// Shortcut path length.
    pub shortcut_length: Option<f64>,
    /// Kinodynamic planners: metric regret over the recording, when it holds any.
    pub regret: Option<RegretSummary>,
    /// Narrow-passage samplers: what the samples cost, when the recording holds any.
    pub sampler: Option<SamplerCost>,
    /// The time-parameterised trajectory's duration and the stop-at-every-waypoint one.
    pub timed: Option<(f64, f64)>,
    /// Lazy planners: edges deferred, checked late and free, checked late and removed.
    pub lazy: Option<[u64; 3]>,
    /// `rrtrace replan`: how it ended, and the cycles that were stale.
    pub replan: Option<(ReplanFinished, u32)>,
    /// Runs whose check was not certified: what the certified checker found going over
    /// their paths (`path_checked`), when the recording holds any.
    pub path_checks: Option<PathChecks>,
}

/// What the `path_checked` events of a recording say.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PathChecks {
    /// Paths checked.
    pub paths: u64,
    /// Of those, paths with a colliding segment.
    pub colliding_paths: u64,
    /// Colliding segments over all paths.
    pub colliding_segments: u64,
    /// The first colliding segments, up to [`PathChecks::LISTED`]: (path, query, segment).
    pub first: Vec<(CheckedPath, u32, PathCollision)>,
    /// The smallest clearance over the paths.
    pub min_clearance: Option<f64>,
}

impl PathChecks {
    /// How many colliding segments the summary lists.
    pub const LISTED: usize = 8;

    /// Whether a checked path collides: the run did not solve the problem.
    pub fn collides(&self) -> bool {
        self.colliding_paths > 0
    }
}

/// Metric regret over a recording (kinodynamic RRT's `metric_regret`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RegretSummary {
    /// Iterations measured.
    pub iterations: u64,
    /// Mean of `chosen_reach - best_reach`.
    pub mean: f64,
    /// The largest.
    pub max: f64,
    /// Share of iterations in which another node would have got closer.
    pub positive_share: f64,
}

/// What a narrow-passage sampler cost so far (`sampler_tries` events).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SamplerCost {
    /// The sampler's name.
    pub sampler: String,
    /// Samples it produced.
    pub samples: u64,
    /// Tries they took, accepted ones included.
    pub tries: u64,
    /// State collision checks the tries cost.
    pub state_checks: u64,
    /// Samples that fell back to a uniform draw.
    pub fallbacks: u64,
}

impl SamplerCost {
    /// Adds one sample's `sampler_tries` to `cost` (started at the first).
    pub fn count<Q>(cost: &mut Option<SamplerCost>, t: &crate::event::SamplerTries<Q>) {
        let c = cost.get_or_insert_with(|| SamplerCost { sampler: t.sampler.clone(), ..SamplerCost::default() });
        c.samples += 1;
        c.tries += u64::from(t.tries);
        c.state_checks += u64::from(t.state_checks);
        c.fallbacks += u64::from(t.fallback);
    }

    /// One line: samples, tries and checks a sample, fallbacks.
    pub fn summary(&self) -> String {
        let n = self.samples.max(1) as f64;
        format!(
            "{} sampler: {} samples, {:.1} tries and {:.1} collision checks a sample, {} fell back to uniform",
            self.sampler,
            self.samples,
            self.tries as f64 / n,
            self.state_checks as f64 / n,
            self.fallbacks
        )
    }
}

/// Folds a run's events, in file order, into a [`RunSummary`]. Events that break the format's
/// rules (a node added out of order, a solution through a node that does not exist) are
/// counted but change nothing else, as the replay ([`crate::read::TreeState`]) treats them.
#[derive(Debug, Clone)]
pub struct SummaryFold {
    by_kind: Vec<u64>,
    iterations: u64,
    nodes: u64,
    invalid_motions: u64,
    shortcut_length: Option<f64>,
    regret: (u64, f64, f64, u64),
    sampler: Option<SamplerCost>,
    timed: Option<(f64, f64)>,
    replan: Option<ReplanFinished>,
    stale: u32,
    path_checks: Option<PathChecks>,
    lazy: [u64; 3],
    first_solution: Option<u64>,
    ending: Option<(OutcomeKind, Option<f64>)>,
}

impl Default for SummaryFold {
    fn default() -> Self {
        SummaryFold {
            by_kind: vec![0; EventKind::ALL.len()],
            iterations: 0,
            nodes: 0,
            invalid_motions: 0,
            shortcut_length: None,
            regret: (0, 0.0, 0.0, 0),
            sampler: None,
            timed: None,
            replan: None,
            stale: 0,
            path_checks: None,
            lazy: [0; 3],
            first_solution: None,
            ending: None,
        }
    }
}

impl SummaryFold {
    /// An empty fold, before `run_started`.
    pub fn new() -> Self {
        Self::default()
    }

    fn has(&self, id: NodeId) -> bool {
        u64::from(id) < self.nodes
    }

    fn solved(&mut self, iteration: u64) {
        self.first_solution.get_or_insert(iteration);
    }

    /// Takes the next event of the run.
    pub fn observe<Q>(&mut self, e: &Event<Q>) {
        if let Some(n) = self.by_kind.get_mut(e.kind() as usize) {
            *n += 1;
        }
        match e {
            Event::Sample(s) => self.iterations = self.iterations.max(s.iteration),
            Event::NodeAdded(a) if u64::from(a.node) == self.nodes => self.nodes += 1,
            Event::Finished(f) => {
                self.iterations = f.iteration;
                self.ending = Some((f.outcome, f.path_length));
            }
            Event::GoalReached(g) if self.has(g.node) => self.solved(g.iteration),
            Event::BestCost(b) if self.has(b.node) => self.solved(b.iteration),
            Event::TreesJoined(j) if self.has(j.start_node) && self.has(j.goal_node) => self.solved(j.iteration),
            Event::QueryResult(q) if q.query == 0 && q.found && !q.path.is_empty() => self.solved(q.iteration),
            Event::LazyEdge(l) => {
                if let Some(n) = self.lazy.get_mut(l.status as usize) {
                    *n += 1;
                }
            }
            Event::ShortcutFinished(s) => self.shortcut_length = Some(s.length),
            Event::MotionChecked(m) if !m.valid => self.invalid_motions += 1,
            Event::TimedTrajectory(t) => self.timed = Some((t.duration, t.stop_and_go_duration)),
            Event::ReplanCycle(c) => self.stale += u32::from(c.stale),
            Event::ReplanFinished(f) => self.replan = Some((**f).clone()),
            Event::PathChecked(p) => {
                let c = self.path_checks.get_or_insert_with(PathChecks::default);
                c.paths += 1;
                c.colliding_paths += u64::from(!p.colliding.is_empty());
                c.colliding_segments += p.colliding.len() as u64;
                let room = PathChecks::LISTED.saturating_sub(c.first.len());
                c.first.extend(p.colliding.iter().take(room).map(|s| (p.path, p.query, s.clone())));
                c.min_clearance = Some(c.min_clearance.map_or(p.min_clearance, |m| m.min(p.min_clearance)));
            }
            Event::SamplerTries(t) => SamplerCost::count(&mut self.sampler, t),
            Event::MetricRegret(r) => {
                let x = r.chosen_reach - r.best_reach;
                if x.is_finite() {
                    let (n, sum, max, pos) = &mut self.regret;
                    *n += 1;
                    *sum += x;
                    *max = max.max(x);
                    *pos += u64::from(x > 0.0);
                }
            }
            _ => {}
        }
    }

    /// The summary of the events observed.
    pub fn finish(self) -> RunSummary {
        let (regret_n, regret_sum, regret_max, regret_pos) = self.regret;
        let regret = (regret_n > 0).then(|| RegretSummary {
            iterations: regret_n,
            mean: regret_sum / regret_n as f64,
            max: regret_max,
            positive_share: regret_pos as f64 / regret_n as f64,
        });
        let counts: BTreeMap<String, u64> =
            EventKind::ALL.iter().zip(self.by_kind).map(|(k, n)| (k.name().to_string(), n)).collect();
        let count = |name: &str| counts.get(name).copied().unwrap_or(0);
        let (steer, rejected, motions) = (count("steer"), count("edge_rejected"), count("motion_checked"));
        let (rejection_rate, rejection_of) = match (steer, motions) {
            (0, m) if m > 0 => (self.invalid_motions as f64 / m as f64, "motion checks"),
            (0, _) => (0.0, "steps"),
            (s, _) => (rejected as f64 / s as f64, "steps"),
        };
        let lazy = (count("lazy_edge") > 0).then_some(self.lazy);
        let outcome = self.ending.map(|(o, _)| o);
        let verdict = match (&self.path_checks, outcome) {
            (Some(c), _) if c.collides() => "path_collides",
            (_, Some(o)) => o.name(),
            (_, None) => "unfinished",
        };
        RunSummary {
            verdict: verdict.to_string(),
            outcome,
            iterations: self.iterations,
            nodes: self.nodes,
            counts,
            rejection_rate,
            rejection_of: rejection_of.to_string(),
            first_solution_iteration: self.first_solution,
            path_length: self.ending.and_then(|(_, l)| l),
            shortcut_length: self.shortcut_length,
            regret,
            sampler: self.sampler,
            timed: self.timed,
            lazy,
            replan: self.replan.map(|f| (f, self.stale)),
            path_checks: self.path_checks,
        }
    }
}

/// Folds a whole stream of events.
pub fn summarise_events<Q>(events: impl IntoIterator<Item = Event<Q>>) -> RunSummary {
    let mut fold = SummaryFold::new();
    for e in events {
        fold.observe(&e);
    }
    fold.finish()
}

impl RunSummary {
    /// The summary as the `rrtrace.summary` record stores it, or `None` if it would not read
    /// back the same (a non-finite figure, which JSON cannot hold): the record is then left
    /// out and readers fold the events.
    pub fn to_record(&self) -> Option<BTreeMap<String, String>> {
        let text = serde_json::to_string(self).ok()?;
        let back: RunSummary = serde_json::from_str(&text).ok()?;
        (back == *self).then(|| {
            BTreeMap::from([("version".to_string(), SUMMARY_VERSION.to_string()), ("summary".to_string(), text)])
        })
    }

    /// The summary a `rrtrace.summary` record holds, or `None` if it holds another version
    /// or does not decode.
    pub fn from_record(metadata: &BTreeMap<String, String>) -> Option<Self> {
        if metadata.get("version")?.parse::<u32>().ok()? != SUMMARY_VERSION {
            return None;
        }
        serde_json::from_str(metadata.get("summary")?).ok()
    }
}
