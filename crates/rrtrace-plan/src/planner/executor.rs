//! The one loop every planner runs under.
//!
//! A planner is a [`StepPlanner`]: its state lives in a struct, and [`execute`] calls its
//! [`step`](StepPlanner::step) once per iteration. The executor owns everything a run shares:
//! the `run_started` and `finished` events, the iteration budget (`max_iter`), the wall-clock
//! budget (`time_limit`), the interrupt flag and the sink's stop request (checked before every
//! iteration), the clock, and the record of solutions (first iteration, seconds, every
//! improvement). A planner only says what one iteration does.
//!
//! What one iteration is, planner by planner (documented once, here):
//!
//! | planner | one iteration |
//! |---|---|
//! | RRT, lazy RRT, RRT*, Informed RRT*, kino-RRT | one sample: draw, nearest, steer, check, add |
//! | RRT-Connect | one sample of the active tree, its EXTEND and the other tree's CONNECT |
//! | PRM, lazy PRM | one draw while building the roadmap (`max_iter` draws at most), then one query |
//! | grid A* | one expansion (a cell leaves the open set); rasterising the map precedes them |
//!
//! Work inside an iteration that can take long (a PRM query's A* over a big roadmap,
//! rasterising a fine grid) asks [`Cx::budget_stop`] as it goes, so every planner stops at
//! `--time-limit` the same way.

use super::{recording_on, Outcome, PlanResult, QueryAnswer};
use crate::event::{Event, OutcomeKind, RunStarted};
use crate::rng::PlannerRng;
use crate::sink::EventSink;
use std::time::{Duration, Instant};

/// What one step of a planner did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// The iteration is done; go on while the budget lasts.
    Continue,
    /// The iteration is done, and so is the run (the trees joined, every query answered, the
    /// goal cell expanded, no node left to grow from).
    Done,
    /// There was nothing left to do at this iteration (A*'s open set ran dry): the run is over
    /// and this iteration does not count.
    NothingLeft,
    /// Work inside this iteration found the budget spent (see [`Cx::budget_stop`]): the run
    /// ends with this reason.
    Stopped(OutcomeKind),
}

/// The budgets a run stops at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    /// The iteration budget.
    pub max_iter: u64,
    /// The wall-clock budget in seconds (`None`: none).
    pub time_limit: Option<f64>,
    /// Stop at the first solution (planners that are not anytime, or RRT without `explore`).
    pub stop_at_first: bool,
}

/// The run's context as a step sees it: the random source, the sink, the iteration, and the
/// budget for work inside the step.
pub struct Cx<'a, R: ?Sized, S> {
    /// The random source.
    pub rng: &'a mut R,
    /// Where every event goes.
    pub sink: &'a mut S,
    iteration: u64,
    clock: Instant,
    deadline: Option<Instant>,
    improvements: Vec<(u64, f64)>,
    first_seconds: Option<f64>,
    improved: bool,
}

impl<R: ?Sized, S> Cx<'_, R, S> {
    /// The current iteration (1 for the first step; 0 in [`StepPlanner::begin`]; in
    /// [`StepPlanner::finish`], the last iteration run).
    #[inline(always)]
    pub fn iteration(&self) -> u64 {
        self.iteration
    }

    /// Notes a solution of `cost` found at this iteration: the first, or one better than the
    /// last (anytime planners). The executor keeps when, and stops if the run stops at its first.
    pub fn solved(&mut self, cost: f64) {
        if self.first_seconds.is_none() {
            self.first_seconds = Some(self.clock.elapsed().as_secs_f64());
        }
        self.improvements.push((self.iteration, cost));
        self.improved = true;
    }

    /// Why the run must stop now, if it must: an interrupt, the sink's request, the deadline.
    /// The executor asks before every step; a step that works long asks as it goes.
    #[inline(always)]
    pub fn budget_stop<Q>(&self) -> Option<OutcomeKind>
    where
        S: EventSink<Q>,
    {
        if crate::interrupt::requested() || self.sink.stop_requested() {
            return Some(OutcomeKind::Interrupted);
        }
        if self.deadline.is_some_and(|d| Instant::now() >= d) {
            return Some(OutcomeKind::TimeBudget);
        }
        None
    }
}

/// The answer a planner gives when its run ends.
#[derive(Debug, Clone, PartialEq)]
pub struct Answer<Q> {
    /// The solution, if any: waypoints, start first, and its length.
    pub path: Option<(Vec<Q>, f64)>,
    /// Nodes in the tree or roadmap (grid A*: cells expanded).
    pub nodes: u64,
    /// Multi-query planners: every query's answer.
    pub queries: Vec<QueryAnswer<Q>>,
}

/// A planner as a step function: state in `self`, one iteration per [`step`](Self::step).
pub trait StepPlanner<Q> {
    /// Work before the first iteration, at iteration 0: the roots' events, rasterising. Returns
    /// [`Step::Continue`] to go on to the iterations, or why the run is already over.
    fn begin<R: PlannerRng + ?Sized, S: EventSink<Q>>(&mut self, cx: &mut Cx<'_, R, S>) -> Step;

    /// One iteration, [`Cx::iteration`].
    fn step<R: PlannerRng + ?Sized, S: EventSink<Q>>(&mut self, cx: &mut Cx<'_, R, S>) -> Step;

    /// The answer, once the run is over (events the answer needs, like kino-RRT's path
    /// trajectory, go to the sink here, before `finished`).
    fn finish<R: PlannerRng + ?Sized, S: EventSink<Q>>(self, cx: &mut Cx<'_, R, S>) -> Answer<Q>;
}

/// What `run_started` says about a run besides the random source.
#[derive(Debug)]
pub struct RunHeader<'a, Q, F> {
    /// The planner's name as recorded (`rrt`, `lazy-prm`, ...).
    pub planner: &'static str,
    /// The state space's name.
    pub space: &'a str,
    /// The recorded parameters (built only when recording).
    pub params: F,
    /// The start state.
    pub start: &'a Q,
    /// The goal state.
    pub goal: &'a Q,
}

/// Runs `planner` to its end or its budget: records `run_started`, calls
/// [`begin`](StepPlanner::begin), then one [`step`](StepPlanner::step) per iteration while the
/// budget lasts, then [`finish`](StepPlanner::finish), and records `finished`.
pub fn execute<Q, P, R, S, F>(
    mut planner: P,
    header: RunHeader<'_, Q, F>,
    budget: Budget,
    rng: &mut R,
    sink: &mut S,
) -> PlanResult<Q>
where
    Q: Clone,
    P: StepPlanner<Q>,
    R: PlannerRng + ?Sized,
    S: EventSink<Q>,
    F: FnOnce() -> serde_json::Value,
{
    if recording_on(sink) {
        sink.record(&Event::RunStarted(Box::new(RunStarted {
            iteration: 0,
            planner: header.planner.into(),
            space: header.space.into(),
            rng: rng.name().into(),
            seed: rng.seed(),
            params: (header.params)(),
            start: header.start.clone(),
            goal: header.goal.clone(),
        })));
    }
    let clock = Instant::now();
    let deadline = budget.time_limit.map(|t| clock + Duration::from_secs_f64(t));
    let mut cx =
        Cx { rng, sink, iteration: 0, clock, deadline, improvements: Vec::new(), first_seconds: None, improved: false };
    let mut stop = OutcomeKind::IterationBudget;
    let mut iterations = 0;
    let begun = planner.begin(&mut cx);
    if let Step::Stopped(why) = begun {
        stop = why;
    }
    let stopped_at_first = |cx: &mut Cx<'_, R, S>| std::mem::take(&mut cx.improved) && budget.stop_at_first;
    if begun == Step::Continue && !stopped_at_first(&mut cx) {
        for it in 1..=budget.max_iter {
            if let Some(why) = cx.budget_stop() {
                stop = why;
                break;
            }
            cx.iteration = it;
            match planner.step(&mut cx) {
                Step::Continue => {}
                Step::Done => {
                    iterations = it;
                    break;
                }
                Step::NothingLeft => break,
                Step::Stopped(why) => {
                    iterations = it;
                    stop = why;
                    break;
                }
            }
            iterations = it;
            if stopped_at_first(&mut cx) {
                break;
            }
        }
    }
    cx.iteration = iterations;
    let answer = planner.finish(&mut cx);
    let interrupted = stop == OutcomeKind::Interrupted;
    let outcome = match answer.path {
        Some((path, length)) => Outcome::Solved { path, length },
        None => Outcome::NoSolution { budget: stop },
    };
    super::record_finished(cx.sink, iterations, answer.nodes, &outcome, interrupted);
    let first = cx.improvements.first().map(|f| f.0);
    PlanResult {
        outcome,
        iterations,
        nodes: answer.nodes,
        first_solution_iteration: first,
        best_cost: cx.improvements.last().map(|l| l.1),
        first_solution_seconds: cx.first_seconds,
        improvements: cx.improvements,
        queries: answer.queries,
        interrupted,
    }
}

/// The random source of a planner that draws nothing (grid A*): recorded as `none`, with the
/// run's seed.
#[derive(Debug, Clone, Copy)]
pub struct NoRandomness(pub u64);

impl PlannerRng for NoRandomness {
    fn name(&self) -> &'static str {
        "none"
    }
    fn seed(&self) -> u64 {
        self.0
    }
    fn random(&mut self) -> f64 {
        0.0
    }
    fn below(&mut self, _n: u64) -> u64 {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::event::Finished;

    /// A planner that solves at iteration `solve_at` (cost = the iteration) and then goes on
    /// or ends as `then` says at iteration `end_at`.
    struct Scripted {
        solve_at: Option<u64>,
        end_at: Option<(u64, Step)>,
        begin: Step,
        steps: u64,
    }

    impl StepPlanner<[f64; 2]> for Scripted {
        fn begin<R: PlannerRng + ?Sized, S: EventSink<[f64; 2]>>(&mut self, _cx: &mut Cx<'_, R, S>) -> Step {
            self.begin
        }
        fn step<R: PlannerRng + ?Sized, S: EventSink<[f64; 2]>>(&mut self, cx: &mut Cx<'_, R, S>) -> Step {
            self.steps += 1;
            let it = cx.iteration();
            assert_eq!(it, self.steps, "iterations count from 1, one a step");
            if self.solve_at.is_some_and(|s| it >= s) {
                cx.solved(it as f64);
            }
            match self.end_at {
                Some((at, how)) if at == it => how,
                _ => Step::Continue,
            }
        }
        fn finish<R: PlannerRng + ?Sized, S: EventSink<[f64; 2]>>(self, cx: &mut Cx<'_, R, S>) -> Answer<[f64; 2]> {
            let path = self.solve_at.filter(|&s| s <= cx.iteration()).map(|_| (vec![[0.0; 2], [1.0; 2]], 2f64.sqrt()));
            Answer { path, nodes: self.steps, queries: Vec::new() }
        }
    }

    fn run(p: Scripted, budget: Budget) -> (PlanResult<[f64; 2]>, Vec<Event<[f64; 2]>>) {
        let mut events = crate::sink::VecSink::default();
        let header = RunHeader {
            planner: "scripted",
            space: "point2",
            params: || serde_json::json!({}),
            start: &[0.0; 2],
            goal: &[1.0; 2],
        };
        let r = execute(p, header, budget, &mut NoRandomness(7), &mut events);
        (r, events.0)
    }

    fn scripted(solve_at: Option<u64>, end_at: Option<(u64, Step)>) -> Scripted {
        Scripted { solve_at, end_at, begin: Step::Continue, steps: 0 }
    }

    fn finished(events: &[Event<[f64; 2]>]) -> &Finished<[f64; 2]> {
        match events.last() {
            Some(Event::Finished(f)) => f,
            other => panic!("the last event is not finished: {other:?}"),
        }
    }

    const BUDGET: Budget = Budget { max_iter: 10, time_limit: None, stop_at_first: true };

    #[test]
    fn the_run_starts_and_finishes_with_the_executors_events() {
        let (r, events) = run(scripted(None, None), BUDGET);
        assert!(
            matches!(&events[0], Event::RunStarted(s) if s.planner == "scripted" && s.rng == "none" && s.seed == 7)
        );
        assert_eq!(events.len(), 2);
        assert_eq!((r.iterations, r.outcome_kind()), (10, OutcomeKind::IterationBudget));
        assert_eq!((finished(&events).iteration, finished(&events).nodes), (10, 10));
    }

    #[test]
    fn a_run_stops_at_its_first_solution_or_runs_on_when_anytime() {
        let (r, _) = run(scripted(Some(4), None), BUDGET);
        assert_eq!((r.iterations, r.first_solution_iteration, r.best_cost), (4, Some(4), Some(4.0)));
        let (r, _) = run(scripted(Some(4), None), Budget { stop_at_first: false, ..BUDGET });
        assert_eq!((r.iterations, r.first_solution_iteration, r.best_cost), (10, Some(4), Some(10.0)));
        assert_eq!(r.improvements.len(), 7);
        assert_eq!(r.outcome_kind(), OutcomeKind::Solved);
    }

    #[test]
    fn how_a_step_ends_the_run_decides_what_counts() {
        let (r, _) = run(scripted(None, Some((3, Step::Done))), BUDGET);
        assert_eq!((r.iterations, r.outcome_kind()), (3, OutcomeKind::IterationBudget));
        let (r, _) = run(scripted(None, Some((3, Step::NothingLeft))), BUDGET);
        assert_eq!(r.iterations, 2, "an iteration with nothing to do does not count");
        let (r, events) = run(scripted(None, Some((3, Step::Stopped(OutcomeKind::TimeBudget)))), BUDGET);
        assert_eq!((r.iterations, r.outcome_kind()), (3, OutcomeKind::TimeBudget));
        assert_eq!(finished(&events).outcome, OutcomeKind::TimeBudget);
        let (r, _) = run(scripted(None, Some((3, Step::Stopped(OutcomeKind::Interrupted)))), BUDGET);
        assert!(r.interrupted);
    }

    #[test]
    fn a_run_can_end_before_its_first_iteration() {
        let p = Scripted { begin: Step::Stopped(OutcomeKind::TimeBudget), ..scripted(None, None) };
        let (r, events) = run(p, BUDGET);
        assert_eq!((r.iterations, r.nodes, r.outcome_kind()), (0, 0, OutcomeKind::TimeBudget));
        assert_eq!(finished(&events).iteration, 0);
    }

    #[test]
    fn the_time_budget_is_checked_before_every_iteration() {
        let p = scripted(None, None);
        let budget = Budget { max_iter: u64::MAX, time_limit: Some(0.05), stop_at_first: true };
        let (r, _) = run(p, budget);
        assert_eq!(r.outcome_kind(), OutcomeKind::TimeBudget);
        assert!(r.iterations > 0);
    }
}
