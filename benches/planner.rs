//! Planner benchmarks (criterion). Reported as ratios between cases of one run.
//!
//! - `rrt_sinks`: RRT on the tutorial map with `--explore` (no early stop, 20,000
//!   iterations): no sink, a counting sink, the MCAP sink and the .rrd sink.
//! - `rrt_nn`: the same run with the linear scan and the k-d tree.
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
use rrtrace::recording::{fnv1a_hex, RunHeader};
use std::hint::black_box;
use std::time::Duration;

const ITERATIONS: u64 = 20_000;

fn tutorial() -> Map {
    Map::parse(include_str!("../maps/tutorial.toml"), "maps/tutorial.toml").unwrap()
}

fn params(nn: NnKind) -> RrtParams {
    RrtParams { max_iter: ITERATIONS, explore: true, nn, ..RrtParams::default() }
}

fn header(map: &Map) -> RunHeader {
    RunHeader {
        rrtrace_version: rrtrace::recording::VERSION.into(),
        format_version: rrtrace::event::FORMAT_VERSION,
        planner: "rrt".into(),
        space: "point2".into(),
        rng: "chacha".into(),
        seed: 0,
        params: serde_json::json!({}),
        map_name: map.name.clone(),
        map_hash: fnv1a_hex(map.source.as_bytes()),
        map_source: map.source.clone(),
        command_line: vec![],
    }
}

fn run<S: EventSink<[f64; 2]>>(map: &Map, params: &RrtParams, sink: &mut S) -> u64 {
    let world = ObstacleWorld::new(&map.obstacles);
    let space = Point2Space::new(map.bounds);
    let robot = PointRobot { world: &world };
    let problem = Problem {
        space: &space,
        checker: &robot,
        start: map.start,
        goal: map.goal,
        goal_tolerance: map.goal_tolerance,
    };
    plan_rrt(&problem, params, &mut ChaChaSource::new(0), sink).unwrap().nodes
}

fn sinks(c: &mut Criterion) {
    let map = tutorial();
    let p = params(NnKind::KdTree);
    let dir = tempfile::tempdir().unwrap();
    let mut g = c.benchmark_group("rrt_sinks");
    g.sample_size(10).measurement_time(Duration::from_secs(20)).warm_up_time(Duration::from_secs(2));
    g.bench_function("none", |b| b.iter(|| black_box(run(&map, &p, &mut ()))));
    g.bench_function("counting", |b| b.iter(|| black_box(run(&map, &p, &mut CountingSink::default()))));
    g.bench_function("mcap", |b| {
        b.iter(|| {
            let mut sink = McapSink::create(dir.path().join("b.mcap"), &header(&map), &map).unwrap();
            let n = run(&map, &p, &mut sink);
            sink.finish().unwrap();
            black_box(n)
        })
    });
    #[cfg(feature = "rrd")]
    g.bench_function("rrd", |b| {
        b.iter(|| {
            let mut sink = rrtrace::sink::RrdSink::create(dir.path().join("b.rrd"), &header(&map), &map).unwrap();
            let n = run(&map, &p, &mut sink);
            sink.finish().unwrap();
            black_box(n)
        })
    });
    g.finish();
}

fn nearest_neighbours(c: &mut Criterion) {
    let map = tutorial();
    let mut g = c.benchmark_group("rrt_nn");
    g.sample_size(10).measurement_time(Duration::from_secs(20)).warm_up_time(Duration::from_secs(2));
    for nn in [NnKind::Linear, NnKind::KdTree] {
        let p = params(nn);
        g.bench_with_input(BenchmarkId::from_parameter(format!("{nn:?}")), &p, |b, p| {
            b.iter(|| black_box(run(&map, p, &mut ())))
        });
    }
    g.finish();
}

criterion_group!(benches, sinks, nearest_neighbours);
criterion_main!(benches);
