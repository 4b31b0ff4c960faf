//! OMPL's planners recorded from outside (`integrations/ompl/record_ompl.py`): the streams it
//! wrote, committed under `tests/golden/ompl/`, record into files whose trees are consistent
//! and that every view reads. Regenerate the streams (needs `pip install ompl==2.0.1`) with
//! `python3 integrations/ompl/record_ompl.py maps/tutorial.toml --planner RRTConnect --seed 1 >
//! tests/golden/ompl/tutorial_rrtconnect.jsonl` and, for RRTstar, `--planner RRTstar --seed 1
//! --max-iter 600 > tests/golden/ompl/tutorial_rrtstar.jsonl`.

use crate::common::{arg, root, rrtrace, show};
use rrtrace::event::{Event, OutcomeKind};
use std::path::Path;

/// Records a committed OMPL stream into MCAP and `.rrd`; returns the MCAP's path.
fn record(dir: &Path, name: &str) -> std::path::PathBuf {
    let stream = root().join(format!("tests/golden/ompl/{name}.jsonl"));
    let (mcap, rrd) = (dir.join(format!("{name}.mcap")), dir.join(format!("{name}.rrd")));
    let out = rrtrace(&["record", "--events", &arg(&stream), "--mcap", &arg(&mcap), "--rrd", &arg(&rrd)]);
    assert!(out.status.success(), "{name}: {}", show(&out));
    mcap
}

#[test]
fn ompl_trees_replay_consistently_from_their_recordings() {
    let dir = tempfile::tempdir().unwrap();
    for (name, rewires) in [("tutorial_rrtconnect", false), ("tutorial_rrtstar", true)] {
        let rec = rrtrace::read::read_mcap(record(dir.path(), name)).unwrap();
        assert!(rec.header.planner.starts_with("ompl_"), "{name}: {}", rec.header.planner);
        let (mut states, mut parent, mut cost) = (Vec::new(), Vec::new(), Vec::new());
        let (mut motions, mut invalid, mut rejected, mut rewired, mut finished) = (0, 0, 0, 0, None);
        let mut goal = None;
        let mut invalid_in_iteration = std::collections::HashMap::new();
        for e in &rec.events {
            match e {
                Event::NodeAdded(n) => {
                    states.push(n.state.clone());
                    parent.push(n.parent);
                    cost.push(n.cost);
                }
                Event::Rewired(r) => {
                    assert_eq!(parent[r.node as usize], Some(r.old_parent), "{name}: rewired from its parent");
                    parent[r.node as usize] = Some(r.new_parent);
                    cost[r.node as usize] = r.new_cost;
                    rewired += 1;
                }
                Event::CostsPropagated(c) => {
                    for (&n, &c) in c.nodes.iter().zip(&c.costs) {
                        cost[n as usize] = c;
                    }
                }
                Event::MotionChecked(m) => {
                    motions += 1;
                    if !m.valid {
                        invalid += 1;
                        assert!(m.obstacle.is_some(), "{name}: an invalid motion names its obstacle");
                        *invalid_in_iteration.entry(m.iteration).or_insert(0) += 1;
                    }
                }
                Event::EdgeRejected(r) => {
                    // A rejection is derived from an invalid motion check of the same iteration.
                    let left = invalid_in_iteration.get_mut(&r.iteration).unwrap();
                    assert!(*left > 0, "{name}: edge_rejected at {} without an invalid motion", r.iteration);
                    *left -= 1;
                    rejected += 1;
                }
                Event::GoalReached(g) => goal = Some(g.clone()),
                Event::Finished(f) => finished = Some(f.clone()),
                _ => {}
            }
        }
        // Every cost is the tree's path length: rewires and propagation kept them current.
        for k in 0..states.len() {
            let expected = parent[k].map_or(0.0, |p| {
                let p = p as usize;
                cost[p] + states[p].iter().zip(&states[k]).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt()
            });
            assert!((cost[k] - expected).abs() < 1e-9, "{name}: node {k} cost {} != {expected}", cost[k]);
        }
        let f = finished.unwrap();
        assert_eq!(f.outcome, OutcomeKind::Solved, "{name}");
        assert_eq!(f.nodes as usize, states.len(), "{name}");
        assert_eq!(f.path.first(), Some(&vec![0.5, 0.5]), "{name}: the path starts at the start");
        let goal = goal.unwrap();
        assert_eq!(states[goal.node as usize], *f.path.last().unwrap(), "{name}: goal_reached is the path's end");
        if rewires {
            // RRTstar's goal node is in the start tree: its tree cost is OMPL's solution cost.
            assert!(rewired > 0, "{name}: no rewires observed");
            assert!((cost[goal.node as usize] - f.path_length.unwrap()).abs() < 1e-9, "{name}");
        }
        assert!(motions > 0 && invalid > 0 && rejected > 0 && rejected <= invalid, "{name}");
    }
}

#[test]
fn views_read_ompl_recordings() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = record(dir.path(), "tutorial_rrtstar");
    let out = rrtrace(&["inspect", &arg(&mcap)]);
    let text = show(&out);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("planner    ompl_rrtstar on point2, rng ompl seed 1"), "{text}");
    assert!(text.contains("% of motion checks"), "{text}");
    // Every tree edge OMPL kept passes rrtrace's own certified check (the Python checker agrees).
    let out = rrtrace(&["analyze", "edges", &arg(&mcap)]);
    assert!(out.status.success() && show(&out).contains(" 0 pass through an obstacle"), "{}", show(&out));
    let png = dir.path().join("ompl.png");
    let out = rrtrace(&["render", &arg(&mcap), "--out", &arg(&png), "--iter", "300"]);
    assert!(out.status.success() && png.exists(), "{}", show(&out));
    // The Voronoi analysis takes the extended node from each iteration's first motion check.
    let out = rrtrace(&["analyze", "voronoi", &arg(&mcap), "--every", "20"]);
    let text = show(&out);
    assert!(out.status.success() && text.contains("30 selections"), "{text}");
    // Recording the same stream twice gives the same bytes.
    let again = tempfile::tempdir().unwrap();
    assert!(std::fs::read(&mcap).unwrap() == std::fs::read(record(again.path(), "tutorial_rrtstar")).unwrap());
}

/// `rrtrace check` answers OMPL's (or anyone's) collision queries with our certified checker.
#[test]
fn check_answers_state_and_motion_queries_line_by_line() {
    use std::io::Write;
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_rrtrace"))
        .args(["check", "--map", &arg(&root().join("maps/se2_doorway.toml"))])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The bar upright at the start; lying flat through the doorway; upright into the wall; a
    // state with two numbers.
    let queries = concat!(
        "{\"state\":[2.0,5.0,1.5707963267948966]}\n",
        "{\"from\":[2.0,5.0,0.0],\"to\":[8.0,5.0,0.0]}\n",
        "{\"from\":[2.0,5.0,1.57],\"to\":[8.0,5.0,1.57]}\n",
        "{\"state\":[2.0,5.0]}\n",
    );
    child.stdin.take().unwrap().write_all(queries.as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    let answers: Vec<serde_json::Value> =
        String::from_utf8_lossy(&out.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(answers.len(), 3, "{}", show(&out));
    assert_eq!(answers[0]["valid"], true);
    assert_eq!(answers[1]["valid"], true);
    assert_eq!(answers[2]["valid"], false);
    assert_eq!(answers[2]["obstacle"], 1, "the upper wall");
    let contact = answers[2]["contact"].as_array().unwrap();
    assert!((contact[0].as_f64().unwrap() - 4.65).abs() < 0.01, "{contact:?}");
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    assert!(show(&out).contains("<stdin>:4: field `state`: 2 coordinates, the robot has 3"), "{}", show(&out));
}
