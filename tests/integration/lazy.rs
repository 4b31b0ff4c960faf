//! Lazy collision checking: lazy RRT and lazy PRM against their eager versions, counted with
//! a checker that counts every query; their paths re-checked with the certified checker.

use crate::common::{plan_into, root, rrtrace, show};
use rrtrace::collision::{
    CountingChecker, DiskRobot, EdgeMode, MotionChecker, ObstacleWorld, PointRobot, RobotChecker,
};
use rrtrace::map::{Map, RobotSpec};
use rrtrace::planner::prm::PrmParams;
use rrtrace::planner::{Problem, RrtParams};
use rrtrace::rng::ChaChaSource;
use rrtrace::space::Point2Space;

/// (solved, motion checks, state checks) of one run.
fn run<C: MotionChecker<[f64; 2]>>(
    planner: &str,
    space: &Point2Space,
    inner: &C,
    map: &Map,
    seed: u64,
) -> (bool, u64, u64) {
    let checker = CountingChecker::new(inner);
    let (start, goal) = ([map.start[0], map.start[1]], [map.goal[0], map.goal[1]]);
    let problem = Problem { space, checker: &checker, start, goal, goal_tolerance: map.goal_tolerance };
    let params = RrtParams { max_iter: 20_000, ..RrtParams::default() };
    let mut rng = ChaChaSource::new(seed);
    let path = match planner {
        "rrt" => rrtrace::planner::plan_rrt(&problem, &params, &mut rng, &mut ()).unwrap().path().map(|p| p.to_vec()),
        "lazy-rrt" => {
            rrtrace::planner::rrt::plan_lazy(&problem, &params, &mut rng, &mut ()).unwrap().path().map(|p| p.to_vec())
        }
        _ => {
            let p = PrmParams {
                nodes: 500,
                k: 10,
                radius: None,
                max_draws: 20_000,
                sampler: Default::default(),
                lazy: planner == "lazy-prm",
                time_limit: None,
            };
            rrtrace::planner::prm::plan(space, &checker, &[(start, goal)], &p, &mut rng, &mut ())
                .unwrap()
                .path()
                .map(|p| p.to_vec())
        }
    };
    if let Some(p) = &path {
        for w in p.windows(2) {
            assert!(inner.motion_free(&w[0], &w[1]), "{planner} seed {seed}: {:?} -> {:?} collides", w[0], w[1]);
        }
    }
    (path.is_some(), checker.motions.get(), checker.states.get())
}

#[test]
fn lazy_planners_check_fewer_edges_for_valid_paths() {
    let mut table = String::from(
        "| map | planner | solved | edge checks | state checks | lazy: edge checks | lazy: state checks |\n| --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for name in ["tutorial", "corridor", "cluttered", "thin_wall"] {
        let map = Map::load(root().join(format!("maps/{name}.toml"))).unwrap();
        let world = ObstacleWorld::new(&map.obstacles);
        let space = Point2Space::new(map.bounds);
        for planner in ["rrt", "prm"] {
            let lazy = format!("lazy-{planner}");
            let (mut solved, mut eager_m, mut eager_s, mut lazy_m, mut lazy_s, mut lazy_solved) = (0, 0, 0, 0, 0, 0);
            for seed in 0..10 {
                let (e, l) = match map.robot {
                    RobotSpec::Disk { radius } => {
                        let c = RobotChecker {
                            space: &space,
                            body: DiskRobot { world: &world, radius },
                            mode: EdgeMode::Certified,
                        };
                        (run(planner, &space, &c, &map, seed), run(&lazy, &space, &c, &map, seed))
                    }
                    _ => {
                        let c = RobotChecker {
                            space: &space,
                            body: PointRobot { world: &world },
                            mode: EdgeMode::Certified,
                        };
                        (run(planner, &space, &c, &map, seed), run(&lazy, &space, &c, &map, seed))
                    }
                };
                solved += u32::from(e.0);
                lazy_solved += u32::from(l.0);
                (eager_m, eager_s, lazy_m, lazy_s) = (eager_m + e.1, eager_s + e.2, lazy_m + l.1, lazy_s + l.2);
            }
            assert!(lazy_m < eager_m, "{name} {planner}: lazy {lazy_m} edge checks against {eager_m}");
            table.push_str(&format!(
                "| {name} | {planner} / {lazy} | {solved}/10, {lazy_solved}/10 | {:.0} | {:.0} | {:.0} | {:.0} |\n",
                eager_m as f64 / 10.0,
                eager_s as f64 / 10.0,
                lazy_m as f64 / 10.0,
                lazy_s as f64 / 10.0
            ));
        }
    }
    crate::cases::check_reference_section("lazy-table", &table);
}

#[test]
fn lazy_runs_record_their_edges_and_replay() {
    let tmp = tempfile::tempdir().unwrap();
    for (planner, map) in [("lazy-rrt", "maps/thin_wall.toml"), ("lazy-prm", "maps/cluttered.toml")] {
        let (out, mcap, rrd) =
            plan_into(tmp.path(), planner, map, &["--planner", planner, "--seed", "1", "--max-iter", "20000"]);
        assert_eq!(out.status.code(), Some(0), "{planner}: {}", show(&out));
        assert!(rrd.exists());
        let v = rrtrace(&["verify", mcap.to_str().unwrap()]);
        assert_eq!(v.status.code(), Some(0), "{planner}: {}", show(&v));
        let rec = rrtrace::read::read_mcap(&mcap).unwrap();
        let status = |s: rrtrace::event::LazyStatus| {
            rec.events.iter().filter(|e| matches!(e, rrtrace::event::Event::LazyEdge(l) if l.status == s)).count()
        };
        use rrtrace::event::LazyStatus::*;
        assert!(status(Deferred) > 0 && status(Valid) > 0 && status(Removed) > 0, "{planner}");
        let i = rrtrace(&["inspect", mcap.to_str().unwrap()]);
        assert!(String::from_utf8_lossy(&i.stdout).contains("lazy edges"), "{}", show(&i));
    }
}
