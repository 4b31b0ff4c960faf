//! Planner benchmarks (criterion). Reported as ratios between cases of one run.
//!
//! - `rrt_sinks`: RRT on the tutorial map with `--explore` (no early stop, 20,000
//!   iterations): no sink, a counting sink, the MCAP sink and the .rrd sink.
//! - `rrt_nn`: the same run with the linear scan and the k-d tree.
//! - `scale`: unrecorded RRT with `--explore` at 2*10^4 and 2*10^5 iterations next to the
//!   bare k-d loop (kiddo's `KdTree`: uniform sample, nearest, steer by 0.5, insert; no
//!   collision checks), the limit of the data structure; also at 10^6 iterations. The same
//!   bare loop on rrtrace's own tree tells the tree's cost from the planner's.
//! - `family`: every planner on the tutorial map (3,000-iteration budget; RRT and RRT-Connect
//!   stop at their first path) with no sink, a counting sink and the MCAP sink.
//!
//! The no-op sink compiling away is checked against a build without instrumentation:
//! `cargo bench --bench planner -- --save-baseline instrumented rrt_sinks/none` then
//! `cargo bench --bench planner --features uninstrumented -- --baseline instrumented rrt_sinks/none`.

// Benchmarks may unwrap: a panic is the failure report.
#![allow(clippy::unwrap_used)]

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rrtrace::map::Map;
use rrtrace::nn::NnKind;
use rrtrace::prelude::*;
use rrtrace::run::{execute_in, RunSpec};
use rrtrace::scenario::Scenario;
use std::hint::black_box;
use std::time::Duration;

const ITERATIONS: u64 = 20_000;

fn tutorial() -> Map {
    Map::parse(include_str!("../maps/tutorial.toml"), "maps/tutorial.toml").unwrap()
}

/// The tutorial run with `--explore` to 20,000 iterations, no shortcutting.
fn spec(map: &Map, nn: NnKind) -> RunSpec {
    let mut spec = RunSpec::defaults(map);
    spec.max_iter = ITERATIONS;
    spec.nn = nn;
    spec.set("explore", "true").expect("RRT explores");
    spec.shortcut = 0;
    spec
}

fn run<S: rrtrace::run::RunSink>(scenario: &Scenario<'_>, spec: &RunSpec, sink: &mut S) -> u64 {
    execute_in(scenario, spec, sink).unwrap().result.nodes
}

fn sinks(c: &mut Criterion) {
    let map = tutorial();
    let scenario = Scenario::certified(&map).unwrap();
    let p = spec(&map, NnKind::KdTree);
    let header = p.header(&scenario, Vec::new());
    let dir = tempfile::tempdir().unwrap();
    let mut g = c.benchmark_group("rrt_sinks");
    g.sample_size(10).measurement_time(Duration::from_secs(20)).warm_up_time(Duration::from_secs(2));
    g.bench_function("none", |b| b.iter(|| black_box(run(&scenario, &p, &mut ()))));
    g.bench_function("counting", |b| b.iter(|| black_box(run(&scenario, &p, &mut CountingSink::default()))));
    g.bench_function("mcap", |b| {
        b.iter(|| {
            let mut sink = McapSink::create(dir.path().join("b.mcap"), &header, &map).unwrap();
            let n = run(&scenario, &p, &mut sink);
            sink.finish().unwrap();
            black_box(n)
        })
    });
    #[cfg(feature = "rrd")]
    g.bench_function("rrd", |b| {
        b.iter(|| {
            let mut sink = rrtrace::sink::RrdSink::create(dir.path().join("b.rrd"), &header, &map).unwrap();
            let n = run(&scenario, &p, &mut sink);
            sink.finish().unwrap();
            black_box(n)
        })
    });
    g.finish();
}

fn family(c: &mut Criterion) {
    let map = tutorial();
    let scenario = Scenario::certified(&map).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut g = c.benchmark_group("family");
    g.sample_size(10).measurement_time(Duration::from_secs(5)).warm_up_time(Duration::from_secs(1));
    for planner in rrtrace::run::PlannerKind::ALL {
        let mut p = RunSpec { shortcut: 0, ..RunSpec::for_planner(&map, planner) };
        p.max_iter = if planner == rrtrace::run::PlannerKind::Astar { 1_000_000 } else { 3000 };
        let header = p.header(&scenario, Vec::new());
        let name = planner.name();
        g.bench_function(format!("{name}/none"), |b| b.iter(|| black_box(run(&scenario, &p, &mut ()))));
        g.bench_function(format!("{name}/counting"), |b| {
            b.iter(|| black_box(run(&scenario, &p, &mut CountingSink::default())))
        });
        g.bench_function(format!("{name}/mcap"), |b| {
            b.iter(|| {
                let mut sink = McapSink::create(dir.path().join("f.mcap"), &header, &map).unwrap();
                let n = run(&scenario, &p, &mut sink);
                sink.finish().unwrap();
                black_box(n)
            })
        });
    }
    g.finish();
}

fn nearest_neighbours(c: &mut Criterion) {
    let map = tutorial();
    let scenario = Scenario::certified(&map).unwrap();
    let mut g = c.benchmark_group("rrt_nn");
    g.sample_size(10).measurement_time(Duration::from_secs(20)).warm_up_time(Duration::from_secs(2));
    for nn in [NnKind::Linear, NnKind::KdTree] {
        let p = spec(&map, nn);
        g.bench_with_input(BenchmarkId::from_parameter(format!("{nn:?}")), &p, |b, p| {
            b.iter(|| black_box(run(&scenario, p, &mut ())))
        });
    }
    g.finish();
}

/// The bare k-d loop: the tutorial map's bounds, ChaCha samples with the same goal bias,
/// nearest by kiddo, steer by 0.5, insert every new point. Returns the nodes.
fn bare_kiddo_loop(iterations: u64) -> usize {
    use kiddo::{KdTree, SquaredEuclidean};
    let mut rng = ChaChaSource::new(0);
    let (goal, step) = ([9.5, 9.5], 0.5);
    let mut pts: Vec<[f64; 2]> = vec![[0.5, 0.5]];
    let mut kd: KdTree<f64, 2> = KdTree::new();
    kd.add(&pts[0], 0);
    for _ in 0..iterations {
        let s = if rng.random() < 0.05 { goal } else { [rng.uniform(0.0, 10.0), rng.uniform(0.0, 10.0)] };
        let nn = kd.nearest_one::<SquaredEuclidean>(&s);
        let d = nn.distance.sqrt();
        if d == 0.0 {
            continue;
        }
        let from = pts[nn.item as usize];
        let t = (step / d).min(1.0);
        let new = [from[0] + t * (s[0] - from[0]), from[1] + t * (s[1] - from[1])];
        kd.add(&new, pts.len() as u64);
        pts.push(new);
    }
    pts.len()
}

/// The same bare loop on rrtrace's own k-d tree (answers under the tree's exactness rules,
/// ties to the smallest id), to tell the data structure's cost from the planner's.
fn bare_rrtrace_loop(iterations: u64) -> usize {
    use rrtrace::nn::{KdTree, NearestNeighbors};
    let mut rng = ChaChaSource::new(0);
    let (goal, step) = ([9.5, 9.5], 0.5);
    let mut pts: Vec<[f64; 2]> = vec![[0.5, 0.5]];
    let mut kd = KdTree::new(2);
    kd.insert(&pts[0]);
    for _ in 0..iterations {
        let s = if rng.random() < 0.05 { goal } else { [rng.uniform(0.0, 10.0), rng.uniform(0.0, 10.0)] };
        let dist = |id: u32| {
            let p = pts[id as usize];
            ((p[0] - s[0]) * (p[0] - s[0]) + (p[1] - s[1]) * (p[1] - s[1])).sqrt()
        };
        let (near, d) = kd.nearest(&s, &dist).unwrap();
        if d == 0.0 {
            continue;
        }
        let from = pts[near as usize];
        let t = (step / d).min(1.0);
        let new = [from[0] + t * (s[0] - from[0]), from[1] + t * (s[1] - from[1])];
        kd.insert(&new);
        pts.push(new);
    }
    pts.len()
}

fn scale(c: &mut Criterion) {
    let map = tutorial();
    let scenario = Scenario::certified(&map).unwrap();
    let mut g = c.benchmark_group("scale");
    g.sample_size(10).measurement_time(Duration::from_secs(15)).warm_up_time(Duration::from_secs(1));
    for iterations in [20_000u64, 200_000, 1_000_000] {
        let mut p = spec(&map, NnKind::KdTree);
        p.max_iter = iterations;
        g.bench_function(format!("rrt_unrecorded/{iterations}"), |b| b.iter(|| black_box(run(&scenario, &p, &mut ()))));
        g.bench_function(format!("bare_kiddo_loop/{iterations}"), |b| {
            b.iter(|| black_box(bare_kiddo_loop(iterations)))
        });
        g.bench_function(format!("bare_rrtrace_loop/{iterations}"), |b| {
            b.iter(|| black_box(bare_rrtrace_loop(iterations)))
        });
    }
    g.finish();
}

criterion_group!(benches, sinks, nearest_neighbours, scale, family);
criterion_main!(benches);
