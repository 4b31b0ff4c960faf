//! Golden recordings under `recordings/`: re-running each must give identical MCAP bytes
//! and equal decoded .rrd content. `RRTRACE_BLESS=1` (that value alone) rewrites them; each
//! golden is its own test (`cargo test --release --test integration golden_`).

use crate::common::{blessing, first_divergence, plan_into, root, show};
use rrtrace::read::{read_mcap, rrd_content};

/// One test per golden recording, so one failure hides none of the others:
/// `golden!(test_name, "recording name", "map", [extra args])` with the reference's arguments.
macro_rules! golden {
    ($($test:ident: $name:literal, $map:literal, [$($arg:literal),*];)*) => {
        $(
            #[test]
            fn $test() {
                check($name, $map, &[$($arg),*]);
            }
        )*
        /// Every golden recording's name, for the test that each committed file has its test.
        const GOLDEN_NAMES: &[&str] = &[$($name),*];
    };
}

golden! {
    golden_tutorial: "tutorial", "maps/tutorial.toml", ["--seed", "0"];
    golden_corridor: "corridor", "maps/corridor.toml", ["--seed", "0"];
    golden_tutorial_rrt_connect: "tutorial_rrt_connect", "maps/tutorial.toml", ["--planner", "rrt-connect", "--seed", "0"];
    golden_tutorial_rrt_star: "tutorial_rrt_star", "maps/tutorial.toml",
        ["--planner", "rrt-star", "--seed", "0", "--max-iter", "400"];
    golden_tutorial_informed_rrt_star: "tutorial_informed_rrt_star", "maps/tutorial.toml",
        ["--planner", "informed-rrt-star", "--seed", "0", "--max-iter", "400"];
    golden_tutorial_prm: "tutorial_prm", "maps/tutorial_queries.toml", ["--planner", "prm", "--seed", "0", "--prm-nodes", "200"];
    golden_tutorial_astar: "tutorial_astar", "maps/tutorial.toml", ["--planner", "astar", "--resolution", "0.2"];
    // One per robot: a disk (and the same map tunnelling with a coarse discrete check), an
    // SE(2) bar, a seven-joint arm.
    golden_thin_wall_disk: "thin_wall_disk", "maps/thin_wall.toml", ["--seed", "0"];
    golden_thin_wall_tunnels: "thin_wall_tunnels", "maps/thin_wall.toml",
        ["--seed", "0", "--step", "2", "--edge-check", "discrete", "--edge-resolution", "1"];
    golden_se2_doorway_rrt_connect: "se2_doorway_rrt_connect", "maps/se2_doorway.toml", ["--planner", "rrt-connect", "--seed", "0"];
    golden_arm7_rrt: "arm7_rrt", "maps/arm7.toml", ["--planner", "rrt", "--seed", "1"];
    // RRT-Connect at the arm's default step meets in one iteration on arm7: the golden keeps
    // the tutorial's 0.5 so that its trees grow.
    golden_arm7_rrt_connect: "arm7_rrt_connect", "maps/arm7.toml", ["--planner", "rrt-connect", "--seed", "0", "--step", "0.5"];
    // The car: kinodynamic RRT, edges simulated trajectories.
    golden_car_parking_kino: "car_parking_kino", "maps/car_parking.toml", ["--planner", "kino-rrt", "--metric", "weighted", "--seed", "1"];
}

/// Every committed recording under `recordings/` is some golden test's (none left unchecked).
#[test]
fn every_committed_recording_has_a_golden_test() {
    let mut files: Vec<String> = std::fs::read_dir(root().join("recordings"))
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|f| f.ends_with(".mcap") || f.ends_with(".rrd"))
        .collect();
    files.sort();
    let mut named: Vec<String> = GOLDEN_NAMES.iter().flat_map(|n| [format!("{n}.mcap"), format!("{n}.rrd")]).collect();
    named.sort();
    assert_eq!(files, named);
}

fn check(name: &str, map: &str, extra: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let (out, mcap, rrd) = plan_into(dir.path(), name, map, extra);
    // The coarse discrete check's path goes through the wall: the certified re-check says so
    // (exit 4, `path_collides`), and the recording is still written.
    let want = if extra.contains(&"discrete") { 4 } else { 0 };
    assert_eq!(out.status.code(), Some(want), "{}", show(&out));
    let golden_mcap = root().join("recordings").join(format!("{name}.mcap"));
    let golden_rrd = root().join("recordings").join(format!("{name}.rrd"));
    if blessing() {
        std::fs::copy(&mcap, &golden_mcap).unwrap();
        std::fs::copy(&rrd, &golden_rrd).unwrap();
        eprintln!("blessed {} and {}", golden_mcap.display(), golden_rrd.display());
        return;
    }
    let (want, got) = (std::fs::read(&golden_mcap).unwrap(), std::fs::read(&mcap).unwrap());
    if want != got {
        let (a, b) = (read_mcap(&golden_mcap).unwrap(), read_mcap(&mcap).unwrap());
        // The same comparison as `rrtrace diff golden new`.
        let d = rrtrace::analyze::diff(&a, &b);
        let mut why: String = d.inputs.iter().map(|(f, x, y)| format!("input {f}: {x} | {y}\n")).collect();
        match d.first_divergence {
            Some(i) => {
                for k in i.saturating_sub(2)..i + 3 {
                    let line = |e: Option<&rrtrace::event::Event<Vec<f64>>>| {
                        e.map_or("<end>".into(), |e| rrtrace::analyze::event_line(k, e))
                    };
                    why.push_str(&format!("golden {}\nactual {}\n", line(a.events.get(k)), line(b.events.get(k))));
                }
            }
            None => why.push_str("events equal; the bytes differ in the header, derived topics or encoding\n"),
        }
        panic!("{name}.mcap differs from the golden file ({} vs {} bytes)\n{why}\nre-bless with RRTRACE_BLESS=1 if the change is intended", want.len(), got.len());
    }
    let (want, got) = (rrd_content(&golden_rrd).unwrap(), rrd_content(&rrd).unwrap());
    assert!(!want.is_empty());
    if want != got {
        let i = (0..want.len().max(got.len())).find(|&i| want.get(i) != got.get(i)).unwrap_or(0);
        panic!(
            "{name}.rrd content differs from the golden file at row {i}:\n  golden: {:?}\n  actual: {:?}",
            want.get(i),
            got.get(i)
        );
    }
}

#[test]
fn same_inputs_give_identical_bytes() {
    let (d1, d2) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let (o1, m1, _) = plan_into(d1.path(), "run", "maps/cluttered.toml", &["--seed", "3"]);
    // Display flags and output locations are not inputs: `--json` must not change the bytes.
    let (o2, m2, _) = plan_into(d2.path(), "other_name", "maps/cluttered.toml", &["--seed", "3", "--json"]);
    assert!(o1.status.success() && o2.status.success(), "{}\n{}", show(&o1), show(&o2));
    assert_eq!(std::fs::read(m1).unwrap(), std::fs::read(m2).unwrap());
}

#[test]
fn kd_tree_and_linear_scan_give_the_same_run() {
    let dir = tempfile::tempdir().unwrap();
    let (o1, m1, _) = plan_into(
        dir.path(),
        "kd",
        "maps/cluttered.toml",
        &["--seed", "5", "--nn", "kd-tree", "--explore", "--max-iter", "3000"],
    );
    let (o2, m2, _) = plan_into(
        dir.path(),
        "lin",
        "maps/cluttered.toml",
        &["--seed", "5", "--nn", "linear", "--explore", "--max-iter", "3000"],
    );
    assert!(o1.status.success() && o2.status.success(), "{}\n{}", show(&o1), show(&o2));
    let (a, b) = (read_mcap(m1).unwrap(), read_mcap(m2).unwrap());
    // Only the recorded `nn` parameter differs.
    let strip = |evs: &[rrtrace::event::Event<Vec<f64>>]| evs.iter().skip(1).cloned().collect::<Vec<_>>();
    if let Some(d) = first_divergence(&strip(&a.events), &strip(&b.events)) {
        panic!("k-d tree and linear scan diverge:\n{d}");
    }
    assert!(a.events.len() > 3000);
}
