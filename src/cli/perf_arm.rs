//! `rrtrace bench --perf-arm`: OMPL's kinematic-chain benchmark (the "horn" of
//! demos/KinematicChain.h, rebuilt as [`horn_map`]) for RRT and RRT-Connect at each chain
//! length, with the certified check and the discrete one at OMPL's resolution, unrecorded,
//! one run at a time; OMPL's own planners beside them when the harness of
//! `benches/ompl/chain_bench.cpp` is built.
//!
//! Each cell is the median planning time over the seeds, a run that finds no path within the
//! limit counted at the limit, with the success rate. A discrete run whose path the certified
//! re-check finds colliding is timed where its planner stopped (as OMPL's are: OMPL does not
//! re-check) and counted apart: it is not a success.

use super::InputError;
use rrtrace::bench::{median, run_grid, Config};
use rrtrace::map::{Map, MAX_ARM_LINKS};
use rrtrace::run::{PlannerKind, RunSpec};
use rrtrace::scenario::EdgeCheck;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The map of OMPL's kinematic-chain benchmark with `n` links (what `benches/ompl/horn.py n`
/// writes): zero-width links of length `1/n` from the origin, joints wrapping, the horn's
/// `2(n - 1)` wall segments `eps = ln(n)/n` apart at the mouth, the start curled inside it and
/// the goal stretched out.
pub fn horn_map(n: usize) -> String {
    let (d, w) = (n as f64, 1.0 / n as f64);
    let eps = d.ln() / d;
    let mut walls = Vec::new();
    for (y0, scale) in [(-eps, w * (1.0 + PI * eps)), (eps, w * (1.0 - PI * eps))] {
        let (mut x, mut y, mut theta) = (w, y0, 0.0f64);
        for _ in 0..n.saturating_sub(1) {
            theta += PI / d;
            let (xn, yn) = (x + theta.cos() * scale, y + theta.sin() * scale);
            walls.push([x, y, xn, yn]);
            (x, y) = (xn, yn);
        }
    }
    let list = |v: &[f64]| v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", ");
    let mut start = vec![PI / d; n];
    start[0] = 0.0;
    let mut goal = vec![0.0; n];
    goal[0] = PI - 0.001;
    let mut text = format!(
        "name = \"horn{n}\"\nbounds = {{ min = [-1.05, -1.05], max = [1.05, 1.05] }}\nstart = [{}]\ngoal = [{}]\n\
         goal_tolerance = 0.001\n\n[robot]\nkind = \"arm\"\nbase = [0.0, 0.0]\nlinks = [{}]\nlink_radius = 0.0\n\
         self_collision = true\n",
        list(&start),
        list(&goal),
        list(&vec![w; n])
    );
    for [x0, y0, x1, y1] in walls {
        text.push_str(&format!("\n[[obstacles]]\nshape = \"segment\"\na = [{x0:?}, {y0:?}]\nb = [{x1:?}, {y1:?}]\n"));
    }
    text
}

/// One cell: a planner and a check at one chain length, over the seeds.
#[derive(Debug, serde::Serialize)]
struct Cell {
    links: usize,
    planner: String,
    check: String,
    runs: usize,
    /// Runs with a path the certified checker accepts.
    solved: usize,
    /// Runs whose path the certified re-check finds colliding (discrete only).
    path_collides: usize,
    /// Median planning seconds, a run without a path counted at the limit.
    median_s: f64,
    /// Every run's seconds (at the limit when no path was found), by seed.
    seconds: Vec<f64>,
}

/// OMPL's planner at one chain length, over the seeds.
#[derive(Debug, serde::Serialize)]
struct OmplCell {
    links: usize,
    planner: String,
    runs: usize,
    solved: usize,
    median_s: f64,
    seconds: Vec<f64>,
}

/// The chain harness: as given, else `target/ompl/chain_bench` when it is there.
fn ompl_harness(given: Option<&Path>) -> Option<PathBuf> {
    match given {
        Some(p) => Some(p.to_path_buf()),
        None => Some(PathBuf::from("target/ompl/chain_bench")).filter(|p| p.is_file()),
    }
}

fn ompl_cell(exe: &Path, links: usize, planner: &str, seeds: &[u64], limit: f64) -> anyhow::Result<OmplCell> {
    let mut seconds = Vec::new();
    let mut solved = 0;
    for &seed in seeds {
        let out = Command::new(exe)
            .args([links.to_string(), planner.to_string(), seed.to_string(), limit.to_string()])
            .output()
            .map_err(|e| InputError(format!("--ompl {}: cannot run: {e}", exe.display())))?;
        let text = String::from_utf8_lossy(&out.stdout);
        let fields: Vec<&str> = text.split_whitespace().collect();
        let (Some(ok), Some(s)) = (fields.get(3), fields.get(4).and_then(|s| s.parse::<f64>().ok())) else {
            return Err(InputError(format!("--ompl {}: unexpected output {text:?}", exe.display())).into());
        };
        if *ok == "1" {
            solved += 1;
            seconds.push(s);
        } else {
            seconds.push(limit);
        }
    }
    Ok(OmplCell {
        links,
        planner: planner.into(),
        runs: seeds.len(),
        solved,
        median_s: median(&seconds).unwrap_or(f64::NAN),
        seconds,
    })
}

/// Runs the table; returns the exit code.
pub fn run(links: &[usize], seeds: &[u64], limit: f64, ompl: Option<&Path>, json: bool) -> anyhow::Result<u8> {
    if links.is_empty() || links.iter().any(|&n| !(2..=MAX_ARM_LINKS).contains(&n)) {
        return Err(InputError(format!("--perf-arm-links: give chain lengths from 2 to {MAX_ARM_LINKS}")).into());
    }
    if !(limit.is_finite() && limit > 0.0) {
        return Err(InputError("--perf-arm-limit: give a time limit in seconds > 0".into()).into());
    }
    let harness = ompl_harness(ompl);
    let (mut cells, mut ompl_cells) = (Vec::new(), Vec::new());
    for &n in links {
        let map = Map::parse(&horn_map(n), &format!("horn{n}.toml"))?;
        // OMPL's discrete resolution: 1 % of the space's extent (pi per wrapping joint).
        let resolution = 0.01 * PI * (n as f64).sqrt();
        let (mut configs, mut checks) = (Vec::new(), Vec::new());
        for planner in [PlannerKind::Rrt, PlannerKind::RrtConnect] {
            for discrete in [false, true] {
                let mut spec = RunSpec::for_planner(&map, planner);
                spec.max_iter = u64::MAX / 4;
                spec.time_limit = Some(limit);
                spec.shortcut = 0;
                if discrete {
                    spec.edge_check = EdgeCheck::Discrete;
                    spec.edge_resolution = Some(resolution);
                }
                checks.push(if discrete { format!("discrete {resolution:.4}") } else { "certified".to_string() });
                configs.push(Config { label: Vec::new(), spec, with_planner: true });
            }
        }
        // One run at a time: times are not shared with another run's work.
        let rows = run_grid(&map, &configs, seeds, 1, &|| {})?;
        for (c, config) in configs.iter().enumerate() {
            let mine: Vec<_> = rows.iter().filter(|r| r.config == c).collect();
            let seconds: Vec<f64> =
                mine.iter().map(|r| if r.solved || r.path_collides { r.seconds.min(limit) } else { limit }).collect();
            cells.push(Cell {
                links: n,
                planner: config.spec.kind().name().into(),
                check: checks[c].clone(),
                runs: mine.len(),
                solved: mine.iter().filter(|r| r.solved).count(),
                path_collides: mine.iter().filter(|r| r.path_collides).count(),
                median_s: median(&seconds).unwrap_or(f64::NAN),
                seconds,
            });
        }
        if let Some(exe) = &harness {
            for planner in ["RRT", "RRTConnect"] {
                ompl_cells.push(ompl_cell(exe, n, planner, seeds, limit)?);
            }
        }
    }
    if json {
        println!("{}", serde_json::json!({ "limit_s": limit, "seeds": seeds, "rrtrace": cells, "ompl": ompl_cells }));
        return Ok(0);
    }
    println!(
        "OMPL's kinematic chain (the horn), {} seeds, {limit} s limit (a run without a path counts at the limit); \
         median planning seconds, solved/runs",
        seeds.len()
    );
    println!(
        "| links, planner | OMPL (discrete, its defaults) | rrtrace certified | rrtrace discrete, 1 % of extent |"
    );
    println!("| --- | --- | --- | --- |");
    for &n in links {
        for (planner, ompl_name) in [("rrt", "RRT"), ("rrt-connect", "RRTConnect")] {
            let find =
                |check: &str| cells.iter().find(|c| c.links == n && c.planner == planner && c.check.starts_with(check));
            let show = |c: Option<&Cell>| {
                c.map_or("-".into(), |c| {
                    let collides = if c.path_collides > 0 {
                        format!(", {} paths collide", c.path_collides)
                    } else {
                        String::new()
                    };
                    format!("{:.4} s ({}/{}{collides})", c.median_s, c.solved, c.runs)
                })
            };
            let ompl = ompl_cells
                .iter()
                .find(|c| c.links == n && c.planner == ompl_name)
                .map_or("(not built: bash benches/ompl/build.sh)".into(), |c| {
                    format!("{:.4} s ({}/{})", c.median_s, c.solved, c.runs)
                });
            println!("| {n}, {planner} | {ompl} | {} | {} |", show(find("certified")), show(find("discrete")));
        }
    }
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rrtrace::map::Obstacle;

    #[test]
    fn the_generated_horn_is_the_committed_one() {
        for n in [7, 15, 25] {
            let committed = Map::load(format!("{}/maps/horn/horn{n}.toml", env!("CARGO_MANIFEST_DIR"))).unwrap();
            let generated = Map::parse(&horn_map(n), "horn.toml").unwrap();
            assert_eq!(generated.obstacles.len(), committed.obstacles.len());
            let close =
                |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
            for (a, b) in generated.obstacles.iter().zip(&committed.obstacles) {
                match (a, b) {
                    (Obstacle::Segment { a: a0, b: a1 }, Obstacle::Segment { a: b0, b: b1 }) => {
                        assert!(close(a0, b0) && close(a1, b1), "{a:?} vs {b:?}");
                    }
                    _ => panic!("not a wall: {a:?} {b:?}"),
                }
            }
            assert!(close(&generated.start, &committed.start));
            assert!(close(&generated.goal, &committed.goal));
        }
    }
}
