//! The planner family: RRT-Connect and RRT*, what their recordings say and what the
//! tutorial says of them.

use crate::common::{plan_into, root, rrtrace, show};
use crate::invariants::check_recording;
use rrtrace::bench::{median, run_grid, Config};
use rrtrace::event::{ConnectOutcome, Event, OutcomeKind};
use rrtrace::map::Map;
use rrtrace::read::read_mcap;
use rrtrace::rng::RngKind;
use rrtrace::run::{PlannerKind, RunSpec};
use rrtrace::space::python_dist;

fn tutorial() -> Map {
    Map::parse(&std::fs::read_to_string(root().join("maps/tutorial.toml")).unwrap(), "tutorial.toml").unwrap()
}

fn p2(v: &[f64]) -> [f64; 2] {
    [v[0], v[1]]
}

#[test]
fn every_planner_solves_the_tutorial_and_corridor_maps_and_verifies() {
    let dir = tempfile::tempdir().unwrap();
    for planner in ["rrt-connect", "rrt-star", "informed-rrt-star", "prm", "astar"] {
        for map in ["tutorial", "corridor"] {
            let name = format!("{planner}-{map}");
            let extra = ["--planner", planner, "--seed", "3", "--max-iter", "1500"];
            let (out, mcap, rrd) = plan_into(dir.path(), &name, &format!("maps/{map}.toml"), &extra);
            assert_eq!(out.status.code(), Some(0), "{name}: {}", show(&out));
            let rec = read_mcap(&mcap).unwrap();
            assert_eq!(rec.header.planner, planner);
            assert_eq!(check_recording(&rec), OutcomeKind::Solved, "{name}");
            assert!(!rrtrace::read::rrd_content(&rrd).unwrap().is_empty());
            let out = rrtrace(&["verify", mcap.to_str().unwrap()]);
            assert_eq!(out.status.code(), Some(0), "{name} verify: {}", show(&out));
        }
    }
}

#[test]
fn rrt_connect_records_both_trees_and_joins_them() {
    let dir = tempfile::tempdir().unwrap();
    let (out, mcap, _) = plan_into(dir.path(), "c", "maps/tutorial.toml", &["--planner", "rrt-connect", "--seed", "1"]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let rec = read_mcap(&mcap).unwrap();
    let mut tree_of = std::collections::HashMap::new();
    let mut states = std::collections::HashMap::new();
    let (mut swaps, mut connects, mut joined) = (0, 0, None);
    let mut sample_trees = std::collections::BTreeSet::new();
    for e in &rec.events {
        match e {
            Event::NodeAdded(n) => {
                if let Some(p) = n.parent {
                    assert_eq!(tree_of[&p], n.tree, "a node's parent is in its own tree");
                }
                tree_of.insert(n.node, n.tree);
                states.insert(n.node, p2(&n.state));
            }
            Event::Nearest(n) => assert_eq!(tree_of[&n.node], n.tree, "nearest is searched in the named tree"),
            Event::TreesSwapped(_) => swaps += 1,
            Event::Sample(x) => {
                sample_trees.insert(x.tree);
            }
            Event::ConnectAttempt(c) => {
                connects += 1;
                if c.outcome == ConnectOutcome::Trapped {
                    assert_eq!(c.steps, 0);
                }
            }
            Event::TreesJoined(j) => joined = Some(j.clone()),
            _ => {}
        }
    }
    assert!(tree_of.values().any(|&t| t == 1) && tree_of.values().any(|&t| t == 0), "two trees");
    assert!(swaps > 0 && connects > 0);
    assert_eq!(sample_trees.into_iter().collect::<Vec<_>>(), vec![0, 1], "samples name the tree they extend");
    let j = joined.expect("the trees join");
    assert_eq!((tree_of[&j.start_node], tree_of[&j.goal_node]), (0, 1));
    let f = rec.events.iter().find_map(|e| if let Event::Finished(f) = e { Some(f.clone()) } else { None }).unwrap();
    let path: Vec<[f64; 2]> = f.path.iter().map(|q| p2(q)).collect();
    let (a, b) = (states[&j.start_node], states[&j.goal_node]);
    assert!(
        path.windows(2).any(|w| w[0] == a && (w[1] == b || a == b)) || path.contains(&a) && path.contains(&b),
        "the path runs through the joining edge"
    );
    assert_eq!(f.path_length, Some(j.cost));
}

#[test]
fn rrt_connect_needs_fewer_iterations_than_rrt_on_the_tutorial_map() {
    let map = tutorial();
    let seeds: Vec<u64> = (0..50).collect();
    let configs: Vec<Config> = [PlannerKind::Rrt, PlannerKind::RrtConnect]
        .into_iter()
        .map(|planner| Config {
            label: vec![],
            spec: RunSpec { shortcut: 0, ..RunSpec::for_planner(&map, planner) },
            with_planner: true,
        })
        .collect();
    let rows = run_grid(&map, &configs, &seeds, 2, &|| {}).unwrap();
    let med =
        |c: usize| median(&rows.iter().filter(|r| r.config == c).map(|r| r.iterations as f64).collect::<Vec<_>>());
    let (rrt, connect) = (med(0).unwrap(), med(1).unwrap());
    assert!(rows.iter().all(|r| r.solved));
    assert!(connect < rrt, "median iterations: RRT-Connect {connect} vs RRT {rrt}");
}

/// RRT*'s best cost in python mode: the tutorial's `rrt_star` numbers.
#[test]
fn rrt_star_python_medians_are_the_tutorials() {
    let map = tutorial();
    for (budget, want) in [(500, "13.97"), (1000, "13.91"), (3000, "13.82"), (6000, "13.60")] {
        let costs: Vec<f64> = (0..5)
            .map(|seed| {
                let mut spec = RunSpec::for_planner(&map, PlannerKind::RrtStar);
                spec.rng = RngKind::Python;
                spec.seed = seed;
                spec.max_iter = budget;
                spec.shortcut = 0;
                rrtrace::run::execute(&map, &spec, &mut ()).unwrap().result.best_cost.unwrap()
            })
            .collect();
        assert_eq!(format!("{:.2}", median(&costs).unwrap()), want, "{budget} iterations: {costs:?}");
    }
}

// RRT* against the reference script bit for bit: `reference.rs` (cases `rrt-star-tutorial-seed*`).

/// Replays an RRT* recording; after every rewire (and its propagation) checks every node's
/// recorded cost against the cost recomputed along its parents. Returns the number of
/// (iteration, node) pairs whose recorded cost was stale.
fn stale_costs_after_rewires(rec: &rrtrace::read::Recording) -> usize {
    let (mut state, mut parent, mut cost): (Vec<[f64; 2]>, Vec<Option<u32>>, Vec<f64>) = (vec![], vec![], vec![]);
    let check = |state: &[[f64; 2]], parent: &[Option<u32>], cost: &[f64]| {
        (0..state.len())
            .filter(|&k| match parent[k] {
                None => cost[k] != 0.0,
                Some(p) => cost[k] != cost[p as usize] + python_dist(&state[p as usize], &state[k]),
            })
            .count()
    };
    let mut stale = 0;
    let mut pending = false;
    let mut best = f64::INFINITY;
    for e in &rec.events {
        if pending && !matches!(e, Event::CostsPropagated(_)) {
            stale += check(&state, &parent, &cost);
            pending = false;
        }
        match e {
            Event::NodeAdded(n) => {
                state.push(p2(&n.state));
                parent.push(n.parent);
                cost.push(n.cost);
            }
            Event::Rewired(r) => {
                assert_eq!(cost[r.node as usize], r.old_cost, "old cost is the recorded one");
                parent[r.node as usize] = Some(r.new_parent);
                cost[r.node as usize] = r.new_cost;
                pending = true;
            }
            Event::CostsPropagated(c) => {
                for (&k, &v) in c.nodes.iter().zip(&c.costs) {
                    cost[k as usize] = v;
                }
            }
            Event::BestCost(b) => {
                assert!(b.cost < best, "the best cost never increases: {} after {best}", b.cost);
                best = b.cost;
            }
            _ => {}
        }
    }
    stale
}

#[test]
fn rrt_star_costs_stay_true_with_propagation_and_go_stale_without() {
    let dir = tempfile::tempdir().unwrap();
    let args = ["--planner", "rrt-star", "--seed", "2", "--max-iter", "700", "--shortcut", "0"];
    let (out, mcap, _) = plan_into(dir.path(), "star", "maps/tutorial.toml", &args);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let rec = read_mcap(&mcap).unwrap();
    let rewires = rec.events.iter().filter(|e| matches!(e, Event::Rewired(_))).count();
    assert!(rewires > 20, "enough rewires to test: {rewires}");
    assert!(rec.events.iter().any(|e| matches!(e, Event::CostsPropagated(_))));
    assert_eq!(stale_costs_after_rewires(&rec), 0, "with propagation every cost is true after every rewire");

    let mut args = args.to_vec();
    args.push("--no-propagate");
    let (out, mcap, _) = plan_into(dir.path(), "stale", "maps/tutorial.toml", &args);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let rec = read_mcap(&mcap).unwrap();
    assert!(!rec.events.iter().any(|e| matches!(e, Event::CostsPropagated(_))));
    assert!(rec.events.iter().all(|e| !matches!(e, Event::Rewired(r) if r.propagated != 0)));
    assert!(stale_costs_after_rewires(&rec) > 0, "without propagation descendants keep stale costs");
}

#[test]
fn informed_samples_lie_in_their_ellipse_and_pruned_nodes_stay_out() {
    let dir = tempfile::tempdir().unwrap();
    let args = ["--planner", "informed-rrt-star", "--seed", "4", "--max-iter", "1500"];
    let (out, mcap, _) = plan_into(dir.path(), "inf", "maps/tutorial.toml", &args);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let rec = read_mcap(&mcap).unwrap();
    assert_eq!(check_recording(&rec), OutcomeKind::Solved);
    let map = tutorial();
    let mut ellipse: Option<rrtrace::event::EllipseChanged> = None;
    let (mut informed, mut pruned_total) = (0, 0);
    let mut pruned = std::collections::HashSet::new();
    let mut last_best = f64::INFINITY;
    for e in &rec.events {
        match e {
            Event::EllipseChanged(x) => {
                assert!(x.c_best < last_best + 1e-12 && x.c_best >= x.c_min);
                ellipse = Some(x.clone());
            }
            Event::BestCost(b) => last_best = b.cost,
            Event::Sample(s) if !s.goal_biased => {
                if let Some(x) = &ellipse {
                    let p = p2(&s.state);
                    let d = python_dist(&map.start, &p) + python_dist(&p, &map.goal);
                    assert!(d <= x.c_best + 1e-9, "sample {p:?} at iteration {} outside its ellipse", s.iteration);
                    assert!(map.bounds.contains(p));
                    informed += 1;
                }
            }
            Event::NodesPruned(p) => {
                pruned_total += p.nodes.len();
                pruned.extend(p.nodes.iter().copied());
            }
            Event::Nearest(n) => assert!(!pruned.contains(&n.node), "a pruned node was selected"),
            Event::NearSet(n) => assert!(n.nodes.iter().all(|k| !pruned.contains(k)), "a pruned node is near"),
            Event::Rewired(r) => assert!(!pruned.contains(&r.node)),
            _ => {}
        }
    }
    assert!(informed > 500, "{informed} informed samples");
    assert!(pruned_total > 0, "something was pruned");
}

/// An independent Dijkstra over the same grid (8-connected, no corner cutting).
fn dijkstra(grid: &rrtrace::planner::grid_astar::Grid, s: (usize, usize), t: (usize, usize)) -> Option<f64> {
    let n = grid.cols * grid.rows;
    let mut dist = vec![f64::INFINITY; n];
    let mut done = vec![false; n];
    dist[s.1 * grid.cols + s.0] = 0.0;
    loop {
        // O(n^2) selection: simple and obviously right.
        let u = (0..n).filter(|&k| !done[k] && dist[k].is_finite()).min_by(|&a, &b| dist[a].total_cmp(&dist[b]))?;
        if u == t.1 * grid.cols + t.0 {
            return Some(dist[u]);
        }
        done[u] = true;
        let (c, r) = (u % grid.cols, u / grid.cols);
        for dc in -1isize..=1 {
            for dr in -1isize..=1 {
                if (dc, dr) == (0, 0) {
                    continue;
                }
                let (nc, nr) = (c as isize + dc, r as isize + dr);
                if !grid.free(nc, nr)
                    || (dc != 0 && dr != 0 && !(grid.free(nc, r as isize) && grid.free(c as isize, nr)))
                {
                    continue;
                }
                let w = if dc != 0 && dr != 0 { std::f64::consts::SQRT_2 } else { 1.0 } * grid.resolution;
                let k = nr as usize * grid.cols + nc as usize;
                dist[k] = dist[k].min(dist[u] + w);
            }
        }
    }
}

#[test]
fn grid_astar_length_equals_dijkstra_on_the_same_grid() {
    for (map, res) in [("tutorial", "0.25"), ("corridor", "0.2"), ("thin_wall", "0.25")] {
        let m = Map::parse(&std::fs::read_to_string(root().join(format!("maps/{map}.toml"))).unwrap(), map).unwrap();
        let out = rrtrace(&[
            "plan",
            "--map",
            &format!("maps/{map}.toml"),
            "--planner",
            "astar",
            "--resolution",
            res,
            "--json",
        ]);
        assert_eq!(out.status.code(), Some(0), "{map}: {}", show(&out));
        let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let world = rrtrace::collision::ObstacleWorld::new(&m.obstacles);
        let radius = match m.robot {
            rrtrace::map::RobotSpec::Disk { radius } => radius,
            _ => 0.0,
        };
        let grid = rrtrace::planner::grid_astar::Grid::inflated(&world, &m.bounds, res.parse().unwrap(), radius);
        let want =
            dijkstra(&grid, grid.cell_of([m.start[0], m.start[1]]), grid.cell_of([m.goal[0], m.goal[1]])).unwrap();
        let got = j["best_cost"].as_f64().unwrap();
        assert!((got - want).abs() < 1e-9, "{map}: A* {got} vs Dijkstra {want}");
        // The path: start, free cell centres one move apart, goal; no segment collides.
        let path: Vec<[f64; 2]> = serde_json::from_value(j["path"].clone()).unwrap();
        assert_eq!((path[0].to_vec(), path.last().unwrap().to_vec()), (m.start.clone(), m.goal.clone()));
        for w in path.windows(2) {
            assert!(world.segment_free(w[0], w[1]), "{map}: segment {w:?}");
        }
        for c in &path[1..path.len() - 1] {
            let (cc, rr) = grid.cell_of(*c);
            assert!(grid.free(cc as isize, rr as isize));
        }
    }
}

#[test]
fn prm_answers_every_query_from_one_roadmap_as_dijkstra_would() {
    // k nearest (the default), then a connection radius.
    for extra in [&[][..], &["--prm-radius", "1.2"][..]] {
        prm_check(extra);
    }
}

fn prm_check(extra: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec!["--planner", "prm", "--json"];
    args.extend_from_slice(extra);
    let (out, mcap, _) = plan_into(dir.path(), "prm", "maps/tutorial_queries.toml", &args);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let queries = j["queries"].as_array().unwrap();
    assert_eq!(queries.len(), 5, "the map's own query and its four [[queries]]");
    assert!(queries.iter().all(|q| q["cost"].as_f64().is_some()), "all answered: {queries:?}");
    // Rebuild the roadmap from the recording and answer each query with Dijkstra.
    let rec = read_mcap(&mcap).unwrap();
    let map = Map::parse(&rec.header.map_source, "m").unwrap();
    let world = rrtrace::collision::ObstacleWorld::new(&map.obstacles);
    let mut states: Vec<[f64; 2]> = Vec::new();
    let mut adj: Vec<Vec<(usize, f64)>> = Vec::new();
    let mut results = Vec::new();
    for e in &rec.events {
        match e {
            Event::NodeAdded(n) => {
                states.push(p2(&n.state));
                adj.push(Vec::new());
            }
            Event::RoadmapEdge(r) => {
                let (a, b) = (r.a as usize, r.b as usize);
                assert!(world.segment_free(states[a], states[b]), "roadmap edges are collision-free");
                assert_eq!(r.length, python_dist(&states[a], &states[b]));
                if let Some(r) = extra.get(1).and_then(|v| v.parse::<f64>().ok()) {
                    assert!(python_dist(&states[a], &states[b]) <= r, "edges stay within the radius");
                }
                adj[a].push((b, r.length));
                adj[b].push((a, r.length));
            }
            Event::QueryResult(q) => {
                // Dijkstra on the roadmap as it stands at this query.
                let n = states.len();
                let mut dist = vec![f64::INFINITY; n];
                let mut done = vec![false; n];
                dist[q.start_node as usize] = 0.0;
                while let Some(u) =
                    (0..n).filter(|&k| !done[k] && dist[k].is_finite()).min_by(|&a, &b| dist[a].total_cmp(&dist[b]))
                {
                    done[u] = true;
                    for &(v, w) in &adj[u] {
                        dist[v] = dist[v].min(dist[u] + w);
                    }
                }
                let want = dist[q.goal_node as usize];
                let got = q.cost.unwrap();
                assert!((got - want).abs() < 1e-9, "query {}: A* {got} vs Dijkstra {want}", q.query);
                results.push(q.clone());
            }
            _ => {}
        }
    }
    assert_eq!(results.len(), 5);
    for (q, r) in results.iter().enumerate() {
        let path = &r.path;
        let want = if q == 0 {
            (map.start.clone(), map.goal.clone())
        } else {
            (map.queries[q - 1].start.clone(), map.queries[q - 1].goal.clone())
        };
        assert_eq!((path[0].clone(), path.last().unwrap().clone()), want, "query {q} runs from its start to its goal");
    }
    let out = rrtrace(&["verify", mcap.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
}

#[test]
fn tradeoffs_table_covers_every_planner_on_both_maps() {
    let out = rrtrace(&["tradeoffs", "--seeds", "0..4", "--budget", "800", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = j["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2 * PlannerKind::ALL.len());
    for r in rows {
        assert_eq!(r["summary"]["success_rate"], 1.0, "{r}");
        assert!(r["summary"]["best_cost_median"].as_f64().unwrap() > 11.0, "{r}");
    }
}
