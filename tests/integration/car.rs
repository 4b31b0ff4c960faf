//! The car and kinodynamic RRT: paths that re-simulate from their recorded controls, respect
//! every limit and stay free by a check that shares no code with the planner's, a recording
//! that `verify` replays and `diff` tells apart by metric, and the reference's metric table.

use crate::common::{plan_into, root, rrtrace, show};
use rrtrace::event::{Event, MetricRegret, PathTrajectory};
use rrtrace::map::{CarSpec, Map, Obstacle, RobotSpec};
use rrtrace::run::{execute_in, PlannerKind, RunSpec};
use rrtrace::sink::{EventSink, RecordedSink};
use rrtrace::space::{CarMetric, CarSpace};

fn car_map(name: &str) -> (Map, CarSpec) {
    let map = Map::load(root().join(format!("maps/{name}.toml"))).unwrap();
    let RobotSpec::Car(car) = map.robot.clone() else { panic!("{name} has a car") };
    (map, car)
}

fn kino(map: &Map, metric: CarMetric, seed: u64, max_iter: u64) -> RunSpec {
    let mut spec = RunSpec { seed, max_iter, ..RunSpec::for_planner(map, PlannerKind::KinoRrt) };
    if let rrtrace::run::PlannerSpec::KinoRrt(k) = &mut spec.planner {
        k.metric = Some(metric);
    }
    spec
}

/// The independent model: the bicycle's derivative written out again, integrated by Heun's
/// method on substeps 50 times finer than the planner's RK4 step.
fn heun(car: &CarSpec, s: [f64; 4], u: [f64; 2], t: f64) -> Vec<[f64; 4]> {
    let f = |s: [f64; 4]| {
        let a = if (s[3] >= car.v_max && u[0] > 0.0) || (s[3] <= car.v_min && u[0] < 0.0) { 0.0 } else { u[0] };
        [s[3] * s[2].cos(), s[3] * s[2].sin(), s[3] * u[1].tan() / car.wheelbase, a]
    };
    let n = ((t / car.dt).ceil() as usize * 50).max(1);
    let h = t / n as f64;
    let mut out = vec![s];
    let mut s = s;
    for _ in 0..n {
        let k1 = f(s);
        let p = [s[0] + h * k1[0], s[1] + h * k1[1], s[2] + h * k1[2], s[3] + h * k1[3]];
        let k2 = f(p);
        for i in 0..4 {
            s[i] += h / 2.0 * (k1[i] + k2[i]);
        }
        s[3] = s[3].clamp(car.v_min, car.v_max);
        out.push(s);
    }
    out
}

/// The car's rectangle at `s`, by its own corner arithmetic.
fn corners(car: &CarSpec, s: &[f64; 4]) -> [[f64; 2]; 4] {
    let (sin, cos) = s[2].sin_cos();
    let (b, f, w) = (-car.rear_overhang, car.length - car.rear_overhang, car.width / 2.0);
    [[b, -w], [f, -w], [f, w], [b, w]].map(|p| [s[0] + cos * p[0] - sin * p[1], s[1] + sin * p[0] + cos * p[1]])
}

/// Separating axes: whether the car's rectangle and an axis-aligned box overlap.
fn overlaps(rect: &[[f64; 2]; 4], min: [f64; 2], max: [f64; 2]) -> bool {
    let boxc = [min, [max[0], min[1]], max, [min[0], max[1]]];
    let axes = [
        [1.0, 0.0],
        [0.0, 1.0],
        [rect[1][0] - rect[0][0], rect[1][1] - rect[0][1]],
        [rect[3][0] - rect[0][0], rect[3][1] - rect[0][1]],
    ];
    axes.iter().all(|a| {
        let proj = |pts: &[[f64; 2]]| {
            pts.iter()
                .map(|p| p[0] * a[0] + p[1] * a[1])
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)))
        };
        let ((l1, h1), (l2, h2)) = (proj(rect), proj(&boxc));
        h1 >= l2 && h2 >= l1
    })
}

fn trajectory(events: &[Event<Vec<f64>>]) -> Option<PathTrajectory<Vec<f64>>> {
    events.iter().find_map(|e| match e {
        Event::PathTrajectory(t) => Some((**t).clone()),
        _ => None,
    })
}

#[test]
fn car_paths_resimulate_respect_the_limits_and_stay_free() {
    let mut solved = 0;
    for name in ["car_parking", "car_uturn"] {
        let (map, car) = car_map(name);
        let space = CarSpace::new(map.bounds, car.clone(), CarMetric::Weighted, None);
        for seed in [0, 1, 2] {
            let spec = kino(&map, CarMetric::Weighted, seed, 8000);
            let scenario = spec.scenario(&map).unwrap();
            let mut sink = RecordedSink::default();
            let out = execute_in(&scenario, &spec, &mut sink).unwrap();
            let Some(path) = out.result.path() else { continue };
            solved += 1;
            let t = trajectory(&sink.0).expect("a solved kinodynamic run records its trajectory");
            assert_eq!(t.times.len(), t.states.len());
            assert_eq!(t.controls.len(), path.len() - 1, "{name} seed {seed}: one control per edge");
            let total: f64 = t.durations.iter().sum();
            assert!((total - out.path_length.unwrap()).abs() < 1e-9, "the path's cost is its duration");
            assert!((t.times.last().unwrap() - total).abs() < 1e-9);
            // Re-simulated from the recorded controls, the states come back bit for bit, and
            // each edge ends at its node.
            let mut k = 0;
            let mut resim = vec![t.states[0].clone()];
            for (e, (u, d)) in t.controls.iter().zip(&t.durations).enumerate() {
                let from: [f64; 4] = t.states[k].as_slice().try_into().unwrap();
                let states = space.simulate(&from, *u, *d);
                k += states.len();
                resim.extend(states.iter().map(|s| s.to_vec()));
                assert_eq!(t.states[k], path[e + 1], "{name} seed {seed}: edge {e} ends at its node");
            }
            assert_eq!(resim, t.states, "{name} seed {seed}: re-simulation reproduces the states");
            // The independent model agrees, no limit is broken and no footprint touches an obstacle.
            let mut k = 0;
            for (u, d) in t.controls.iter().zip(&t.durations) {
                assert!(u[0].abs() <= car.max_accel && u[1].abs() <= car.max_steer, "control {u:?} within limits");
                let from: [f64; 4] = t.states[k].as_slice().try_into().unwrap();
                let fine = heun(&car, from, *u, *d);
                let n = space.steps(*d);
                let end = t.states[k + n].as_slice();
                let last = fine.last().unwrap();
                for i in 0..4 {
                    let gap = if i == 2 {
                        rrtrace::space::angle_diff(last[2], end[2]).abs()
                    } else {
                        (last[i] - end[i]).abs()
                    };
                    assert!(gap < 1e-3, "{name} seed {seed}: coordinate {i} off by {gap} from the independent model");
                }
                for q in &fine {
                    assert!(q[3] >= car.v_min - 1e-9 && q[3] <= car.v_max + 1e-9);
                    let rect = corners(&car, q);
                    for o in &map.obstacles {
                        let Obstacle::Rect { min, max } = o else { panic!("the car maps have boxes only") };
                        assert!(!overlaps(&rect, *min, *max), "{name} seed {seed}: footprint at {q:?} touches {o:?}");
                    }
                }
                for w in t.states[k..=k + n].windows(2) {
                    let dt = 1e-12 + space.car.dt;
                    assert!((w[1][3] - w[0][3]).abs() <= car.max_accel * dt + 1e-9, "acceleration within its limit");
                    assert!(w[1][3] >= car.v_min && w[1][3] <= car.v_max, "speed within its limits");
                }
                k += n;
            }
            let goal: [f64; 4] = map.goal.as_slice().try_into().unwrap();
            let last: [f64; 4] = t.states.last().unwrap().as_slice().try_into().unwrap();
            assert!(
                space.in_goal_region(&last, &goal, map.goal_tolerance),
                "{name} seed {seed}: ends in the goal region"
            );
        }
    }
    assert!(solved >= 4, "most of these runs solve ({solved} of 6)");
}

#[test]
fn the_fixed_control_set_tries_its_nine_controls() {
    let (map, car) = car_map("car_uturn");
    let mut spec = kino(&map, CarMetric::Weighted, 0, 5000);
    spec.set("control_set", "fixed").unwrap();
    let scenario = spec.scenario(&map).unwrap();
    let mut sink = RecordedSink::default();
    let out = execute_in(&scenario, &spec, &mut sink).unwrap();
    assert!(out.result.path().is_some(), "the nine extreme controls turn the car round (seed 0)");
    let (a, d) = (car.max_accel, car.max_steer);
    let nine: Vec<[f64; 2]> = [-a, 0.0, a].iter().flat_map(|&x| [-d, 0.0, d].map(|y| [x, y])).collect();
    let mut steers = 0;
    for e in &sink.0 {
        if let Event::ControlsSampled(c) = e {
            assert_eq!(c.controls, nine);
            let best = c.scores.iter().copied().fold(f64::INFINITY, f64::min);
            assert_eq!(c.scores[c.chosen as usize], best, "the chosen control scores lowest");
            steers += 1;
        }
    }
    assert!(steers > 0);
}

#[test]
fn a_car_recording_verifies_and_two_metrics_diverge_at_the_first_nearest() {
    let dir = tempfile::tempdir().unwrap();
    let args = ["--planner", "kino-rrt", "--seed", "1", "--max-iter", "3000"];
    let (o1, weighted, rrd) =
        plan_into(dir.path(), "weighted", "maps/car_uturn.toml", &[&args[..], &["--metric", "weighted"]].concat());
    assert_eq!(o1.status.code(), Some(0), "{}", show(&o1));
    assert!(std::fs::metadata(&rrd).unwrap().len() > 0);
    let (o2, rs, _) =
        plan_into(dir.path(), "rs", "maps/car_uturn.toml", &[&args[..], &["--metric", "reeds-shepp"]].concat());
    assert!(o2.status.code() == Some(0) || o2.status.code() == Some(3), "{}", show(&o2));
    let v = rrtrace(&["verify", &weighted.display().to_string()]);
    assert_eq!(v.status.code(), Some(0), "{}", show(&v));
    let d = rrtrace(&["diff", &weighted.display().to_string(), &rs.display().to_string()]);
    let text = String::from_utf8_lossy(&d.stdout);
    assert!(text.contains("input params.metric: \"weighted\" | \"reeds-shepp\""), "{}", show(&d));
    // Same seed, same sample; the metrics first disagree on the nearest node's distance.
    assert!(text.contains("first divergence at event #3"), "{}", show(&d));
    assert!(text.contains("nearest"), "{}", show(&d));
}

#[test]
fn geometric_planners_refuse_the_car_and_kino_rrt_refuses_other_robots() {
    let out = rrtrace(&["plan", "--map", "maps/car_parking.toml", "--planner", "rrt"]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--planner kino-rrt"), "{}", show(&out));
    let out = rrtrace(&["plan", "--map", "maps/tutorial.toml", "--planner", "kino-rrt"]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("plans for a car"), "{}", show(&out));
}

/// The reference's nearest-neighbour table: how many metric evaluations a query costs under each
/// car metric with the bounded k-d search, against the linear scan's one per node (counted,
/// not timed), on 10,000 uniform states of `car_parking`'s space.
#[test]
fn car_nearest_neighbour_evaluations() {
    use rrtrace::nn::{KdTree, NearestNeighbors};
    use rrtrace::rng::ChaChaSource;
    use rrtrace::space::StateSpace;
    use std::cell::Cell;
    let (map, car) = car_map("car_parking");
    let mut table = String::from(
        "| metric | nodes | queries | metric evaluations per query (bounded k-d search) | linear scan |\n|---|---|---|---|---|\n",
    );
    for metric in [CarMetric::Euclidean, CarMetric::Weighted, CarMetric::Dubins, CarMetric::ReedsShepp] {
        let space = CarSpace::new(map.bounds, car.clone(), metric, None);
        let mut rng = ChaChaSource::new(9);
        let mut kd = KdTree::with_axes(space.axis_metrics().unwrap());
        let nodes: Vec<[f64; 4]> = (0..10_000).map(|_| space.sample_uniform(&mut rng)).collect();
        for q in &nodes {
            kd.insert(q);
        }
        let calls = Cell::new(0u64);
        let queries = 200;
        for _ in 0..queries {
            let s = space.sample_uniform(&mut rng);
            let d = |id: u32| {
                calls.set(calls.get() + 1);
                space.distance(&nodes[id as usize], &s)
            };
            let (id, best) = kd.nearest_bounded(&s, &d).unwrap();
            let scan = (0..nodes.len()).map(|i| space.distance(&nodes[i], &s)).fold(f64::INFINITY, f64::min);
            assert_eq!(best, scan, "{metric:?}: the bounded search finds the scan's nearest (node {id})");
        }
        table.push_str(&format!(
            "| {} | {} | {queries} | {:.0} | {} |\n",
            metric.name(),
            nodes.len(),
            calls.get() as f64 / queries as f64,
            nodes.len()
        ));
    }
    eprintln!("{table}");
    crate::cases::check_reference_section("car-nn-table", &table);
}

/// Collects metric regret and ignores every other event.
#[derive(Default)]
struct RegretSink(Vec<MetricRegret>);

impl<Q> EventSink<Q> for RegretSink {
    fn record(&mut self, event: &Event<Q>) {
        if let Event::MetricRegret(r) = event {
            self.0.push(r.clone());
        }
    }
}

/// One seed's outcome: (first-solution iteration, path duration) when solved, and its regrets.
type SeedRun = (Option<(u64, f64)>, Vec<MetricRegret>);

fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 })
}

/// The reference's table: kinodynamic RRT on both car maps, 20 seeds per metric, 10,000
/// iterations, 8 random controls of 1 s; success, median iterations and path duration of the
/// solved runs, and metric regret over every iteration of every run. Slow (a few minutes):
/// run by CI and to re-bless (`RRTRACE_BLESS=1 cargo test --release --test integration -- --ignored car_metric`).
#[test]
#[ignore]
fn car_metric_table_over_20_seeds() {
    let metrics = [CarMetric::Euclidean, CarMetric::Weighted, CarMetric::Dubins, CarMetric::ReedsShepp];
    let mut table = String::from(
        "| map | metric | solved | median iterations | median path duration (s) | mean regret | iterations with regret > 0 |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for name in ["car_parking", "car_uturn"] {
        let (map, _) = car_map(name);
        for metric in metrics {
            let runs: Vec<SeedRun> = std::thread::scope(|s| {
                let handles: Vec<_> = (0..2u64)
                    .map(|half| {
                        let map = &map;
                        s.spawn(move || {
                            (0..20u64)
                                .filter(|seed| seed % 2 == half)
                                .map(|seed| {
                                    let spec = kino(map, metric, seed, 10_000);
                                    let scenario = spec.scenario(map).unwrap();
                                    let mut sink = RegretSink::default();
                                    let out = execute_in(&scenario, &spec, &mut sink).unwrap();
                                    let solved = out.result.first_solution_iteration.zip(out.path_length);
                                    (solved, sink.0)
                                })
                                .collect::<Vec<_>>()
                        })
                    })
                    .collect();
                handles.into_iter().flat_map(|h| h.join().unwrap()).collect()
            });
            let solved: Vec<(u64, f64)> = runs.iter().filter_map(|r| r.0).collect();
            let mut its: Vec<f64> = solved.iter().map(|s| s.0 as f64).collect();
            let mut durations: Vec<f64> = solved.iter().map(|s| s.1).collect();
            let regrets: Vec<f64> =
                runs.iter().flat_map(|r| r.1.iter().map(|m| m.chosen_reach - m.best_reach)).collect();
            assert!(regrets.iter().all(|&r| r >= 0.0), "regret is never negative (the chosen node is compared too)");
            let mean = regrets.iter().sum::<f64>() / regrets.len().max(1) as f64;
            let positive = regrets.iter().filter(|&&r| r > 0.0).count() as f64 / regrets.len().max(1) as f64;
            let fmt = |x: Option<f64>, d: usize| x.map_or("-".to_string(), |x| format!("{x:.d$}"));
            table.push_str(&format!(
                "| {name} | {} | {} / 20 | {} | {} | {mean:.2} | {:.0}% |\n",
                metric.name(),
                solved.len(),
                fmt(median(&mut its), 0),
                fmt(median(&mut durations), 1),
                100.0 * positive
            ));
        }
    }
    eprintln!("{table}");
    crate::cases::check_reference_section("car-metric-table", &table);
}
