//! `rrtrace replan`: a robot follows its path among moving obstacles, and replans on a cycle.
//!
//! Every `cycle` seconds the robot looks at the world: each moving obstacle where it is and how
//! fast it moves ([`crate::map::Motion`]). Its velocity is extrapolated `horizon` seconds ahead
//! (copies of the obstacle along that stretch, no farther apart than half its size), and the
//! robot's remaining path is checked against that prediction with the certified checker: the
//! path is **stale** if any segment touches it. Then, by the planner:
//!
//! - **RRT family** (`--planner rrt|rrt-connect|rrt-star|...`): a stale path is repaired (warm
//!   start): the planner runs from the robot to the first waypoint after the blocked stretch
//!   whose remainder is free, and that remainder is kept; if there is none or the repair fails,
//!   it plans again to the goal. Cycle `k` seeds its planner with `seed + k`.
//! - **LPA\*** (`--planner astar`): the prediction is rasterised on a coarse grid
//!   (`--resolution`); the cells that changed since the last cycle go to an incremental search
//!   ([`lpa::Lpa`]), whose path is followed. Each cycle also counts what grid A* from scratch
//!   would expand for the same query.
//!
//! If the robot's own place is inside the prediction, the cycle plans against the snapshot alone;
//! if no path is found the robot waits. Between cycles the robot moves at `speed` along its path,
//! and every tenth of a cycle its body is checked against the obstacles where they really are:
//! each contact is a collision. The same robot following its first path and never replanning is
//! simulated too, for the collisions replanning avoided.
//!
//! With a check other than `certified`, every path a cycle's planner finds (the first plan's
//! included) goes through the certified re-check as a run's final path does; one that collides
//! is not followed (the robot waits or plans again), and its cycle's `rejected_paths` counts it.
//!
//! The first plan is recorded as a normal run (its own `iteration` timeline), then each cycle,
//! collision and the end as events on the `time` timeline. Point and disk robots.

pub mod lpa;

use crate::collision::{Collision, EdgeMode, MotionChecker, ObstacleWorld, PointRobot, RobotChecker};
use crate::event::{Event, ObstaclePose, ReplanAction, ReplanCycle, ReplanFinished, RobotCollided};
use crate::map::{Map, Obstacle, RobotSpec};
use crate::planner::grid_astar::Grid;
use crate::planner::ParamError;
use crate::run::{execute_in, PlannerKind, ReplanParams, RunSink, RunSpec};
use crate::scenario::Scenario;
use crate::sink::EventSink;
use crate::space::Point2Space;
use std::time::Instant;

/// Robot checks per cycle while the robot moves.
pub const SIM_STEPS_PER_CYCLE: u32 = 10;

/// The most copies one moving obstacle's prediction holds.
pub const MAX_PREDICTION_COPIES: usize = 32;

/// One cycle as the command reports it (wall-clock time included, which recordings leave out).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CycleReport {
    /// Cycle number.
    pub cycle: u32,
    /// Simulated time, seconds.
    pub time: f64,
    /// The remaining path was stale.
    pub stale: bool,
    /// What was done.
    pub action: &'static str,
    /// Planner iterations or LPA* expansions.
    pub work: u64,
    /// LPA*: grid A* expansions from scratch.
    pub scratch_work: Option<u64>,
    /// Wall-clock seconds the cycle's check and planning took.
    pub seconds: f64,
    /// Length of the path followed from here.
    pub path_length: f64,
    /// LPA*: its grid cost from the robot's cell to the goal's, and A*'s from scratch (equal
    /// but for rounding: LPA* sums integers).
    pub grid_costs: Option<(f64, f64)>,
    /// Paths found this cycle that the certified re-check rejected (see `ReplanCycle`).
    pub rejected_paths: u32,
}

/// What a replanning run did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ReplanOutput {
    /// Every cycle.
    pub cycles: Vec<CycleReport>,
    /// The robot reached the goal.
    pub reached: bool,
    /// When, seconds.
    pub arrival: Option<f64>,
    /// Collisions while replanning.
    pub collisions: u32,
    /// Collisions following the first path without replanning.
    pub baseline_collisions: u32,
    /// When the first of those happened.
    pub baseline_first_collision: Option<f64>,
    /// Distance travelled.
    pub travelled: f64,
    /// The first plan found a path.
    pub first_plan_solved: bool,
}

/// The robot's body for the checks here.
#[derive(Debug, Clone, Copy)]
enum Body {
    Point,
    Disk(f64),
}

impl Body {
    fn of(robot: &RobotSpec) -> Result<Body, ParamError> {
        match robot {
            RobotSpec::Point => Ok(Body::Point),
            RobotSpec::Disk { radius } => Ok(Body::Disk(*radius)),
            other => Err(ParamError::new(
                "robot",
                format!("replanning is for point and disk robots, the map's robot is a {}", other.kind()),
            )),
        }
    }

    fn radius(self) -> f64 {
        match self {
            Body::Point => 0.0,
            Body::Disk(r) => r,
        }
    }

    /// The first contact of the straight motion `a` → `b` in `world` (certified).
    fn motion_hit(self, world: &ObstacleWorld, space: &Point2Space, a: [f64; 2], b: [f64; 2]) -> Option<Collision> {
        match self {
            Body::Point => {
                RobotChecker { space, body: PointRobot { world }, mode: EdgeMode::Certified }.first_collision(&a, &b)
            }
            Body::Disk(radius) => {
                RobotChecker { space, body: crate::collision::DiskRobot { world, radius }, mode: EdgeMode::Certified }
                    .first_collision(&a, &b)
            }
        }
    }

    /// The obstacle the body at `q` touches, if any.
    fn state_hit(self, world: &ObstacleWorld, space: &Point2Space, q: [f64; 2]) -> Option<Collision> {
        match self {
            Body::Point => {
                RobotChecker { space, body: PointRobot { world }, mode: EdgeMode::Certified }.state_collision(&q)
            }
            Body::Disk(radius) => {
                RobotChecker { space, body: crate::collision::DiskRobot { world, radius }, mode: EdgeMode::Certified }
                    .state_collision(&q)
            }
        }
    }
}

/// The world a cycle at time `t` plans in: every obstacle where it is at `t` (index as in the
/// map), then for each moving one copies along its extrapolated motion over `horizon`
/// (`source` maps every obstacle back to the map's index).
struct Prediction {
    obstacles: Vec<Obstacle>,
    source: Vec<u32>,
}

impl Prediction {
    fn at(map: &Map, t: f64, horizon: f64) -> Prediction {
        let mut obstacles = map.obstacles_at(t);
        let mut source: Vec<u32> = (0..obstacles.len() as u32).collect();
        for m in &map.motions {
            let (base, v) = (m.offset_at(t), m.velocity_at(t));
            let speed = v[0].hypot(v[1]);
            let Some(shape) = map.obstacles.get(m.obstacle) else { continue };
            if horizon <= 0.0 || speed == 0.0 {
                continue;
            }
            let (lo, hi) = shape.aabb();
            let size = (hi[0] - lo[0]).min(hi[1] - lo[1]).max(1e-9);
            let copies = ((speed * horizon / (0.5 * size)).ceil() as usize).clamp(1, MAX_PREDICTION_COPIES);
            for j in 1..=copies {
                let tau = horizon * j as f64 / copies as f64;
                obstacles.push(shape.translated([base[0] + v[0] * tau, base[1] + v[1] * tau]));
                source.push(m.obstacle as u32);
            }
        }
        Prediction { obstacles, source }
    }
}

/// The moving obstacles' poses at `t`.
fn poses(map: &Map, t: f64) -> Vec<ObstaclePose> {
    map.motions
        .iter()
        .map(|m| ObstaclePose { obstacle: m.obstacle as u32, offset: m.offset_at(t), velocity: m.velocity_at(t) })
        .collect()
}

/// Checks the robot's body at time `t` against the obstacles where they really are: the
/// obstacle touched, if any.
struct Truth<'m> {
    map: &'m Map,
    body: Body,
    space: Point2Space,
    static_world: ObstacleWorld,
    static_index: Vec<u32>,
}

impl<'m> Truth<'m> {
    fn new(map: &'m Map, body: Body) -> Truth<'m> {
        let moving: Vec<usize> = map.motions.iter().map(|m| m.obstacle).collect();
        let static_index: Vec<u32> =
            (0..map.obstacles.len()).filter(|i| !moving.contains(i)).map(|i| i as u32).collect();
        let statics: Vec<Obstacle> = static_index.iter().map(|&i| map.obstacles[i as usize].clone()).collect();
        Truth {
            map,
            body,
            space: Point2Space::new(map.bounds),
            static_world: ObstacleWorld::new(&statics),
            static_index,
        }
    }

    fn hit(&self, q: [f64; 2], t: f64) -> Option<u32> {
        if let Some(c) = self.body.state_hit(&self.static_world, &self.space, q) {
            return Some(c.obstacle.and_then(|i| self.static_index.get(i as usize).copied()).unwrap_or(u32::MAX));
        }
        for m in &self.map.motions {
            let Some(shape) = self.map.obstacles.get(m.obstacle) else { continue };
            let world = ObstacleWorld::new(&[shape.translated(m.offset_at(t))]);
            if self.body.state_hit(&world, &self.space, q).is_some() {
                return Some(m.obstacle as u32);
            }
        }
        None
    }
}

/// Moves `d` along `path` (its first point is the robot): returns the new position, dropping
/// the waypoints passed, and the distance actually moved.
fn advance(path: &mut Vec<[f64; 2]>, mut d: f64) -> f64 {
    let mut moved = 0.0;
    while path.len() >= 2 && d > 0.0 {
        let (a, b) = (path[0], path[1]);
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        if len <= d {
            d -= len;
            moved += len;
            path.remove(0);
        } else {
            let s = d / len;
            path[0] = [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])];
            moved += d;
            d = 0.0;
        }
    }
    moved
}

fn length(path: &[[f64; 2]]) -> f64 {
    // From +0: an empty sum of floats is -0, which prints as "-0.00".
    path.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).fold(0.0, |a, b| a + b)
}

fn xy(q: &[f64]) -> [f64; 2] {
    [q.first().copied().unwrap_or(0.0), q.get(1).copied().unwrap_or(0.0)]
}

/// The sink's recording, if on.
fn emit<S: RunSink>(sink: &mut S, event: Event<[f64; 2]>) {
    if crate::planner::recording_on::<[f64; 2], S>(sink) {
        EventSink::<[f64; 2]>::record(sink, &event);
    }
}

/// The map a cycle plans in: the prediction's obstacles, from `start` to `goal`.
fn snapshot(map: &Map, prediction: &Prediction, start: [f64; 2], goal: [f64; 2]) -> Map {
    let mut m = map.clone();
    m.obstacles = prediction.obstacles.clone();
    m.motions.clear();
    m.grid = None;
    m.queries.clear();
    m.start = start.to_vec();
    m.goal = goal.to_vec();
    m
}

/// What one unrecorded plan of a cycle gave.
struct CyclePlan {
    /// The path, `None` when the endpoints are blocked, no path was found, or the one found
    /// collides.
    path: Option<Vec<[f64; 2]>>,
    /// The planner's iterations.
    iterations: u64,
    /// The planner's path was found but the certified re-check rejected it.
    rejected: bool,
}

/// Plans `from` → `to` in `prediction` with the RRT family (unrecorded). With a check other
/// than `certified`, the run's own re-check goes over the path and one that collides is not
/// taken.
fn plan_rrt(map: &Map, prediction: &Prediction, spec: &RunSpec, seed: u64, from: [f64; 2], to: [f64; 2]) -> CyclePlan {
    let m = snapshot(map, prediction, from, to);
    let nothing = CyclePlan { path: None, iterations: 0, rejected: false };
    let Ok(scenario) = Scenario::new(&m, spec.edge_check, spec.edge_resolution, spec.rotation_weight) else {
        return nothing;
    };
    let inner = RunSpec { seed, shortcut_seed: None, v_max: None, a_max: None, replan: None, ..spec.clone() };
    match execute_in(&scenario, &inner, &mut ()) {
        Ok(out) if out.path_collides() => CyclePlan { path: None, iterations: out.result.iterations, rejected: true },
        Ok(out) => {
            let path = out.shortcut_path.clone().or_else(|| out.result.path().map(|p| p.to_vec()));
            let mut path: Option<Vec<[f64; 2]>> = path.map(|p| p.iter().map(|q| xy(q)).collect());
            // The planner stops within the goal tolerance; a repair must end on its waypoint.
            if let Some(p) = &mut path {
                if p.last() != Some(&to) {
                    p.push(to);
                }
            }
            CyclePlan { path, iterations: out.result.iterations, rejected: false }
        }
        Err(_) => nothing,
    }
}

/// The first blocked segment of `path` in `world` and its contact.
fn first_blocked(
    body: Body,
    world: &ObstacleWorld,
    space: &Point2Space,
    path: &[[f64; 2]],
) -> Option<(usize, Collision)> {
    path.windows(2).enumerate().find_map(|(i, w)| body.motion_hit(world, space, w[0], w[1]).map(|c| (i, c)))
}

/// LPA*'s path from `q` to `goal` (cell centres between), if any.
fn lpa_path(l: &lpa::Lpa, q: [f64; 2], goal: [f64; 2]) -> Option<Vec<[f64; 2]>> {
    let cells = l.path()?;
    let mut p = vec![q];
    p.extend(cells.iter().skip(1).map(|&c| l.grid.centre(c)));
    p.push(goal);
    p.dedup();
    Some(p)
}

/// Runs the replanning simulation of `spec` (whose `replan` is set) on `map`, recording into
/// `sink`: the first plan, then every cycle.
pub fn execute<S: RunSink>(map: &Map, spec: &RunSpec, sink: &mut S) -> Result<ReplanOutput, ParamError> {
    let rp: ReplanParams = spec.replan.ok_or_else(|| ParamError::new("replan", "not a replanning run"))?;
    rp.validate()?;
    spec.validate()?;
    let body = Body::of(&map.robot)?;
    let lpa_mode = replans_with_lpa(spec)?;
    let space = Point2Space::new(map.bounds);
    let goal = xy(&map.goal);
    let truth = Truth::new(map, body);

    // Cycle 0: the first plan, recorded as a run of its own.
    let t0 = Instant::now();
    let prediction0 = Prediction::at(map, 0.0, rp.horizon);
    let m0 = snapshot(map, &prediction0, xy(&map.start), goal);
    let scenario0 = Scenario::new(&m0, spec.edge_check, spec.edge_resolution, spec.rotation_weight)
        .or_else(|_| {
            // The start or goal is inside the prediction: plan in the snapshot at time 0.
            Scenario::new(map, spec.edge_check, spec.edge_resolution, spec.rotation_weight)
        })
        .map_err(|e| ParamError::new("map", e.to_string()))?;
    let first = execute_in(&scenario0, spec, sink)?;
    let last_iteration = first.result.iterations;
    // A first path the certified re-check rejects (its `path_checked` events say where) is
    // not followed: the robot waits and plans again next cycle.
    let first_rejected = first.path_collides();
    let first_path: Option<Vec<[f64; 2]>> = first
        .shortcut_path
        .clone()
        .or_else(|| first.result.path().map(|p| p.to_vec()))
        .filter(|_| !first_rejected)
        .map(|p| p.iter().map(|q| xy(q)).collect());
    let first_work = first.result.iterations;

    // The baseline: the first path followed, never replanned.
    let cycle_steps = u64::from(SIM_STEPS_PER_CYCLE);
    let dt = rp.cycle / SIM_STEPS_PER_CYCLE as f64;
    let max_steps = (rp.max_time / dt).ceil() as u64;
    let baseline =
        first_path.as_ref().map_or_else(Vec::new, |p| baseline_collisions(p, &truth, rp.speed, dt, max_steps));
    let mut pending = baseline.iter().peekable();
    let mut flush = |sink: &mut S, upto: f64| {
        while let Some((t, q, o)) = pending.next_if(|b| b.0 <= upto) {
            emit(
                sink,
                Event::RobotCollided(RobotCollided {
                    iteration: last_iteration,
                    time: *t,
                    robot: *q,
                    obstacle: *o,
                    baseline: true,
                }),
            );
        }
    };

    let mut lpa: Option<lpa::Lpa> = None;
    let mut drive = Drive { q: xy(&map.start), ..Drive::default() };
    let mut path: Vec<[f64; 2]> = first_path.clone().unwrap_or_default();
    let mut reports = Vec::new();
    let mut replans = 0u32;
    let mut cycle: u32 = 0;
    loop {
        let (q, t) = (drive.q, drive.step as f64 * dt);
        let started = if cycle == 0 { t0 } else { Instant::now() };
        let prediction = Prediction::at(map, t, rp.horizon);
        let prediction_source = prediction.source.clone();
        let world = ObstacleWorld::new(&prediction.obstacles);
        let blocked = if path.len() >= 2 { first_blocked(body, &world, &space, &path) } else { None };
        let stale = blocked.is_some() || (path.is_empty() && cycle > 0);
        let mut work = 0;
        let mut scratch_work = None;
        let mut costs = None;
        let mut rejected_paths = u32::from(cycle == 0 && first_rejected);
        let action;
        if lpa_mode {
            let l = lpa_cycle(&mut lpa, map, spec, body, &prediction, (q, goal, t));
            work = l.work;
            scratch_work = Some(l.scratch_work);
            costs = Some(l.costs);
            action = match l.path {
                // Nothing expanded: the search is unchanged, and so is the way from here.
                Some(_) if work == 0 && path.len() >= 2 && cycle > 0 => ReplanAction::Keep,
                Some(p) if p[1..] == path.get(1..).unwrap_or(&[])[..] && cycle > 0 => ReplanAction::Keep,
                Some(p) => {
                    path = p;
                    ReplanAction::Lpa
                }
                None => {
                    path.clear();
                    ReplanAction::Wait
                }
            };
        } else if cycle == 0 {
            work = first_work;
            action = if path.is_empty() { ReplanAction::Wait } else { ReplanAction::Replan };
        } else if !stale {
            action = ReplanAction::Keep;
        } else {
            let world = (body, &world, &space);
            let blocked_at = blocked.as_ref().map(|b| b.0);
            let (p, a, w, r) = rrt_replan(map, spec, &rp, world, prediction, (blocked_at, &path), (q, goal, t, cycle));
            path = p;
            action = a;
            work = w;
            rejected_paths = r;
        }
        if cycle > 0 && matches!(action, ReplanAction::Repair | ReplanAction::Replan | ReplanAction::Lpa) {
            replans += 1;
        }
        let seconds = started.elapsed().as_secs_f64();
        flush(sink, t);
        drive.last_time = drive.last_time.max(t);
        let done = CycleDone { cycle, time: t, robot: q, action, work, scratch_work, costs, seconds, rejected_paths };
        reports.push(record_cycle(sink, map, last_iteration, &done, (&blocked, &prediction_source), &path));
        cycle += 1;
        // Move until the next cycle (waiting without a path), checking the body as it goes.
        let limits = (rp.speed, dt, cycle_steps, max_steps);
        let arrived = drive.cycle(&mut path, &truth, limits, (goal, spec.goal_tol), last_iteration, sink, &mut flush);
        if arrived || drive.step >= max_steps {
            break;
        }
    }
    let Drive { step, travelled, collisions, arrival, last_time, .. } = drive;
    let end = step as f64 * dt;
    flush(sink, f64::INFINITY);
    let last = baseline.last().map_or(end, |b| b.0.max(end)).max(last_time);
    let out = ReplanOutput {
        cycles: reports,
        reached: arrival.is_some(),
        arrival,
        collisions,
        baseline_collisions: baseline.len() as u32,
        baseline_first_collision: baseline.first().map(|b| b.0),
        travelled,
        first_plan_solved: first_path.is_some(),
    };
    emit(
        sink,
        Event::ReplanFinished(Box::new(ReplanFinished {
            iteration: last_iteration,
            time: last,
            reached: out.reached,
            arrival,
            cycles: cycle,
            replans,
            collisions,
            travelled,
            baseline_collisions: out.baseline_collisions,
            baseline_first_collision: out.baseline_first_collision,
        })),
    );
    Ok(out)
}

/// Whether `spec` replans with LPA* (grid A*'s incremental form) rather than the RRT family;
/// an error for the planners replanning does not run.
fn replans_with_lpa(spec: &RunSpec) -> Result<bool, ParamError> {
    match spec.kind() {
        PlannerKind::Astar => Ok(true),
        PlannerKind::Rrt
        | PlannerKind::RrtConnect
        | PlannerKind::RrtStar
        | PlannerKind::InformedRrtStar
        | PlannerKind::LazyRrt => Ok(false),
        other => Err(ParamError::new(
            "planner",
            format!("replanning runs the RRT family or (astar) LPA*, not {}", other.name()),
        )),
    }
}

/// The baseline: `first_path` followed at `speed`, never replanned, in steps of `dt` up to
/// `max_steps`: when, where and into which obstacle the robot touches one (once per contact).
fn baseline_collisions(
    first_path: &[[f64; 2]],
    truth: &Truth<'_>,
    speed: f64,
    dt: f64,
    max_steps: u64,
) -> Vec<(f64, [f64; 2], u32)> {
    let mut baseline = Vec::new();
    let mut path = first_path.to_vec();
    let mut touching = false;
    for step in 1..=max_steps {
        if path.len() < 2 {
            break;
        }
        advance(&mut path, speed * dt);
        let t = step as f64 * dt;
        match truth.hit(path[0], t) {
            Some(o) if !touching => {
                baseline.push((t, path[0], o));
                touching = true;
            }
            Some(_) => {}
            None => touching = false,
        }
    }
    baseline
}

/// The RRT family's answer to a stale path in cycle `cycle` at time `t`, the robot at `q`:
/// with warm start, a repair of the blocked stretch (segment `blocked_at`) to the first free
/// waypoint after it; else, or if that fails, a new plan to `goal`. The robot inside the
/// prediction plans in the snapshot alone. Returns the path (empty: wait), the action and the
/// planners' iterations.
fn rrt_replan(
    map: &Map,
    spec: &RunSpec,
    rp: &ReplanParams,
    (body, world, space): (Body, &ObstacleWorld, &Point2Space),
    prediction: Prediction,
    (blocked_at, path): (Option<usize>, &[[f64; 2]]),
    (q, goal, t, cycle): ([f64; 2], [f64; 2], f64, u32),
) -> (Vec<[f64; 2]>, ReplanAction, u64, u32) {
    let seed = spec.seed.wrapping_add(u64::from(cycle));
    let here = if truth_free(body, world, space, q) { prediction } else { Prediction::at(map, t, 0.0) };
    let here_world = ObstacleWorld::new(&here.obstacles);
    let mut work = 0;
    let mut rejected = 0;
    if let (true, Some(j)) = (rp.warm_start, blocked_at) {
        // The first waypoint after the blocked segment whose remainder is free.
        let resume = (j + 1..path.len().saturating_sub(1)).find(|&m| {
            first_blocked(body, &here_world, space, &path[m..]).is_none()
                && truth_free(body, &here_world, space, path[m])
        });
        if let Some(m) = resume {
            let repair = plan_rrt(map, &here, spec, seed, q, path[m]);
            work += repair.iterations;
            rejected += u32::from(repair.rejected);
            if let Some(mut p) = repair.path {
                p.extend_from_slice(&path[m + 1..]);
                return (p, ReplanAction::Repair, work, rejected);
            }
        }
    }
    let plan = plan_rrt(map, &here, spec, seed, q, goal);
    work += plan.iterations;
    rejected += u32::from(plan.rejected);
    match plan.path {
        Some(p) => (p, ReplanAction::Replan, work, rejected),
        None => (Vec::new(), ReplanAction::Wait, work, rejected),
    }
}

/// One LPA* cycle's search.
struct LpaCycle {
    /// Cells LPA* expanded this cycle.
    work: u64,
    /// Cells A* from scratch expands on the same grid.
    scratch_work: u64,
    /// LPA*'s cost and A*'s from scratch.
    costs: (f64, f64),
    /// LPA*'s path from the robot, if any.
    path: Option<Vec<[f64; 2]>>,
}

/// LPA*'s cycle at time `t`, the robot at `q`: the prediction on the coarse grid (the snapshot
/// alone if the robot is inside it), the search moved to the robot and updated with the
/// cells that changed, and A* from scratch on the same grid to compare.
fn lpa_cycle(
    lpa: &mut Option<lpa::Lpa>,
    map: &Map,
    spec: &RunSpec,
    body: Body,
    prediction: &Prediction,
    (q, goal, t): ([f64; 2], [f64; 2], f64),
) -> LpaCycle {
    let rasterise = |p: &Prediction| {
        Grid::inflated(&ObstacleWorld::new(&p.obstacles), &map.bounds, spec.resolution(), body.radius())
    };
    let mut grid = rasterise(prediction);
    if grid.blocked[cell_index(&grid, q)] {
        grid = rasterise(&Prediction::at(map, t, 0.0));
    }
    let l = lpa.get_or_insert_with(|| lpa::Lpa::new(grid.clone(), q, goal));
    l.move_robot(q);
    l.update_cells(&grid.blocked);
    let work = l.compute();
    let (scratch_work, scratch_cost) = lpa::astar_expansions(&l.grid, q, goal);
    LpaCycle { work, scratch_work, costs: (l.cost(), scratch_cost), path: lpa_path(l, q, goal) }
}

/// The robot's simulation between replanning cycles.
#[derive(Debug, Default)]
struct Drive {
    /// Where the robot is.
    q: [f64; 2],
    /// Simulated steps so far.
    step: u64,
    /// Distance travelled.
    travelled: f64,
    /// Whether the robot touches an obstacle now (a contact is counted once).
    touching: bool,
    /// Contacts so far.
    collisions: u32,
    /// When the robot reached the goal.
    arrival: Option<f64>,
    /// The latest time an event was recorded at.
    last_time: f64,
}

impl Drive {
    /// Moves along `path` until the next cycle (`steps` steps of `dt` at `speed`, never past
    /// `max_steps`; waiting without a path), checking the body against `truth` as it goes:
    /// each new contact is recorded after the baseline's up to then (`flush`). Returns whether
    /// the robot arrived within `goal_tol` of `goal`.
    #[allow(clippy::too_many_arguments)]
    fn cycle<S: RunSink>(
        &mut self,
        path: &mut Vec<[f64; 2]>,
        truth: &Truth<'_>,
        (speed, dt, steps, max_steps): (f64, f64, u64, u64),
        (goal, goal_tol): ([f64; 2], f64),
        last_iteration: u64,
        sink: &mut S,
        flush: &mut impl FnMut(&mut S, f64),
    ) -> bool {
        for _ in 0..steps {
            if self.step >= max_steps {
                break;
            }
            self.step += 1;
            let t = self.step as f64 * dt;
            if path.len() >= 2 {
                self.travelled += advance(path, speed * dt);
                self.q = path[0];
            }
            let q = self.q;
            match truth.hit(q, t) {
                Some(o) if !self.touching => {
                    flush(sink, t);
                    self.last_time = self.last_time.max(t);
                    emit(
                        sink,
                        Event::RobotCollided(RobotCollided {
                            iteration: last_iteration,
                            time: t,
                            robot: q,
                            obstacle: o,
                            baseline: false,
                        }),
                    );
                    self.collisions += 1;
                    self.touching = true;
                }
                Some(_) => {}
                None => self.touching = false,
            }
            if path.len() == 1 && (q[0] - goal[0]).hypot(q[1] - goal[1]) <= goal_tol {
                self.arrival = Some(t);
                return true;
            }
        }
        false
    }
}

/// What a replanning cycle decided, for its event and its report.
struct CycleDone {
    cycle: u32,
    time: f64,
    robot: [f64; 2],
    action: ReplanAction,
    work: u64,
    scratch_work: Option<u64>,
    costs: Option<(f64, f64)>,
    seconds: f64,
    rejected_paths: u32,
}

/// Records `done`'s `replan_cycle` event (the blocked segment of the path as it was, with the
/// map obstacle behind the predicted one that blocks it) and returns its report.
fn record_cycle<S: RunSink>(
    sink: &mut S,
    map: &Map,
    last_iteration: u64,
    done: &CycleDone,
    (blocked, source): (&Option<(usize, Collision)>, &[u32]),
    path: &[[f64; 2]],
) -> CycleReport {
    let (blocked_segment, contact, blocked_by) = match blocked {
        Some((j, c)) => (Some(*j as u32), c.contact, c.obstacle.and_then(|i| source.get(i as usize).copied())),
        None => (None, None, None),
    };
    let stale = blocked_segment.is_some();
    emit(
        sink,
        Event::ReplanCycle(Box::new(ReplanCycle {
            iteration: last_iteration,
            cycle: done.cycle,
            time: done.time,
            robot: done.robot,
            obstacles: poses(map, done.time),
            stale,
            blocked_segment,
            contact,
            blocked_by,
            action: done.action,
            work: done.work,
            scratch_work: done.scratch_work,
            path: path.to_vec(),
            rejected_paths: done.rejected_paths,
        })),
    );
    CycleReport {
        cycle: done.cycle,
        time: done.time,
        stale,
        action: done.action.name(),
        work: done.work,
        scratch_work: done.scratch_work,
        seconds: done.seconds,
        path_length: length(path),
        grid_costs: done.costs,
        rejected_paths: done.rejected_paths,
    }
}

fn cell_index(grid: &Grid, q: [f64; 2]) -> usize {
    let (c, r) = grid.cell_of(q);
    r * grid.cols + c
}

fn truth_free(body: Body, world: &ObstacleWorld, space: &Point2Space, q: [f64; 2]) -> bool {
    body.state_hit(world, space, q).is_none()
}
