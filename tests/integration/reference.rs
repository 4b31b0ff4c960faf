//! Fidelity: `--rng python` replays the tutorial's own Python planners bit for bit
//! (`../shared/reference/tutorial_reference.py`), and `bench` reproduces the tutorial's numbers.

use crate::common::{root, rrtrace, show};
use std::path::PathBuf;
use std::process::Command;

/// `RRTRACE_REFERENCE` if set, else `../shared/reference/tutorial_reference.py` beside the repository.
fn reference_script() -> PathBuf {
    let p = std::env::var_os("RRTRACE_REFERENCE")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("../shared/reference/tutorial_reference.py"));
    assert!(p.exists(), "the tutorial reference script is missing at {}: this test needs it", p.display());
    p
}

fn python() -> &'static str {
    let ok = Command::new("python3").arg("--version").output().map(|o| o.status.success()).unwrap_or(false);
    assert!(ok, "python3 is not installed: the reference cross-check cannot run (install python3 >= 3.11)");
    "python3"
}

pub fn reference(args: &[&str]) -> serde_json::Value {
    let out = Command::new(python()).arg(reference_script()).args(args).output().unwrap();
    assert!(out.status.success(), "reference script failed: {}", show(&out));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn ours(args: &[&str]) -> serde_json::Value {
    let out = rrtrace(args);
    assert!(out.status.code() == Some(0) || out.status.code() == Some(3), "{}", show(&out));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Points as exact f64 bit patterns (JSON floats round-trip exactly on both sides).
fn bits(v: &serde_json::Value) -> Vec<[u64; 2]> {
    v.as_array()
        .map(|a| a.iter().map(|p| [p[0].as_f64().unwrap().to_bits(), p[1].as_f64().unwrap().to_bits()]).collect())
        .unwrap_or_default()
}

/// A circle map of our own making.
fn circle_map(
    dir: &std::path::Path,
    name: &str,
    bounds: [f64; 4],
    start: [f64; 2],
    goal: [f64; 2],
    tol: f64,
    circles: &[[f64; 3]],
) -> String {
    let mut s = format!(
        "name = \"{name}\"\nbounds = {{ min = [{:?}, {:?}], max = [{:?}, {:?}] }}\nstart = [{:?}, {:?}]\ngoal = [{:?}, {:?}]\ngoal_tolerance = {tol:?}\n",
        bounds[0], bounds[1], bounds[2], bounds[3], start[0], start[1], goal[0], goal[1]
    );
    for c in circles {
        s.push_str(&format!(
            "\n[[obstacles]]\nshape = \"circle\"\ncenter = [{:?}, {:?}]\nradius = {:?}\n",
            c[0], c[1], c[2]
        ));
    }
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, s).unwrap();
    p.display().to_string()
}

#[test]
fn python_mode_matches_the_reference_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let mut gen = rrtrace::rng::PythonRandom::new(99);
    use rrtrace::rng::PlannerRng;
    let mut many = Vec::new();
    for _ in 0..25 {
        let (x, y, r) = (gen.uniform(2.0, 18.0), gen.uniform(-8.0, 8.0), gen.uniform(0.3, 1.4));
        if ((x - 1.0).powi(2) + (y + 9.0).powi(2)).sqrt() > r + 0.5
            && ((x - 19.0).powi(2) + (y - 9.0).powi(2)).sqrt() > r + 0.5
        {
            many.push([x, y, r]);
        }
    }
    let maps = [
        (
            circle_map(
                dir.path(),
                "tutorial_copy",
                [0.0, 0.0, 10.0, 10.0],
                [0.5, 0.5],
                [9.5, 9.5],
                0.5,
                &[[3.0, 3.0, 1.5], [6.5, 6.0, 1.8], [3.0, 7.5, 1.2], [7.5, 2.5, 1.2]],
            ),
            "0.5",
            "0.05",
        ),
        (circle_map(dir.path(), "wide", [0.0, -10.0, 20.0, 10.0], [1.0, -9.0], [19.0, 9.0], 0.8, &many), "0.7", "0.1"),
        (
            circle_map(
                dir.path(),
                "offset",
                [-5.0, 3.0, 2.0, 9.5],
                [-4.5, 3.5],
                [1.5, 9.0],
                0.3,
                &[[-1.5, 6.0, 1.1], [0.5, 4.5, 0.6]],
            ),
            "0.25",
            "0.2",
        ),
        (circle_map(dir.path(), "empty", [0.0, 0.0, 4.0, 4.0], [0.2, 0.2], [3.8, 3.8], 0.4, &[]), "0.3", "0.0"),
    ];
    let mut compared = 0;
    for (map, step, bias) in &maps {
        for seed in ["0", "1", "17", "123456789012"] {
            let common = ["--seed", seed, "--step", step, "--goal-bias", bias];
            let r = reference(&[&["rrt", map.as_str()][..], &common].concat());
            let o = ours(&[&["plan", "--map", map.as_str(), "--rng", "python", "--json"][..], &common].concat());
            let what = format!("{map} seed {seed}");
            assert_eq!(r["solved"], o["solved"], "{what}");
            assert_eq!(r["iterations"], o["iterations"], "{what}");
            assert_eq!(r["nodes"], o["nodes"], "{what}");
            assert_eq!(bits(&r["path"]), bits(&o["path"]), "{what}: raw path");
            assert_eq!(bits(&r["shortcut_path"]), bits(&o["shortcut_path"]), "{what}: shortcut path");
            compared += 1;
        }
    }
    assert_eq!(compared, 16);
}

#[test]
fn shortcut_seed_and_tries_match_the_reference() {
    for (tries, seed) in [("50", "3"), ("1000", "42")] {
        let r = reference(&["rrt", "maps/tutorial.toml", "--seed", "5", "--shortcut", tries, "--shortcut-seed", seed]);
        let o = ours(&[
            "plan",
            "--map",
            "maps/tutorial.toml",
            "--rng",
            "python",
            "--seed",
            "5",
            "--shortcut",
            tries,
            "--shortcut-seed",
            seed,
            "--json",
        ]);
        assert_eq!(bits(&r["shortcut_path"]), bits(&o["shortcut_path"]), "tries {tries} seed {seed}");
    }
}

#[test]
fn bench_reproduces_the_tutorials_goal_bias_table() {
    let out = rrtrace(&[
        "bench",
        "--map",
        "maps/tutorial.toml",
        "--rng",
        "python",
        "--seeds",
        "0..50",
        "--set",
        "goal_bias=0,0.05,0.2,0.5",
        "--format",
        "json",
    ]);
    assert!(out.status.success(), "{}", show(&out));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let got: Vec<(f64, u64)> = j["configs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| (c["iterations_median"].as_f64().unwrap(), c["iterations_max"].as_u64().unwrap()))
        .collect();
    // The tutorial's table: median / worst of 50 for goal bias 0.00, 0.05, 0.20, 0.50.
    assert_eq!(got, vec![(359.0, 760), (190.5, 319), (144.0, 240), (185.0, 510)]);
}

#[test]
fn bench_reproduces_the_tutorials_twenty_seed_figures() {
    let out =
        rrtrace(&["bench", "--map", "maps/tutorial.toml", "--rng", "python", "--seeds", "0..20", "--format", "json"]);
    assert!(out.status.success(), "{}", show(&out));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let c = &j["configs"][0];
    assert_eq!(c["iterations_median"], 191.5);
    assert_eq!((c["iterations_min"].as_u64(), c["iterations_max"].as_u64()), (Some(138), Some(312)));
    assert_eq!(format!("{:.2}", c["path_length_median"].as_f64().unwrap()), "16.04");
    assert_eq!(format!("{:.2}", c["shortcut_length_median"].as_f64().unwrap()), "13.75");
    assert_eq!(c["success_rate"], 1.0);
}

#[test]
fn bench_results_do_not_depend_on_threads() {
    let run = |threads: &str| {
        let out = rrtrace(&[
            "bench",
            "--map",
            "maps/cluttered.toml",
            "--seeds",
            "0..12",
            "--set",
            "step=0.4,0.8",
            "--threads",
            threads,
            "--format",
            "csv",
        ]);
        assert!(out.status.success(), "{}", show(&out));
        // Drop the (machine-dependent) time column.
        String::from_utf8(out.stdout)
            .unwrap()
            .lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_string())
            .collect::<Vec<_>>()
    };
    assert_eq!(run("1"), run("2"));
}

#[test]
fn bench_writes_runs_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, png, svg) = (dir.path().join("runs.csv"), dir.path().join("it.png"), dir.path().join("it.svg"));
    for plot in [&png, &svg] {
        let out = rrtrace(&[
            "bench",
            "--map",
            "maps/tutorial.toml",
            "--seeds",
            "0..10",
            "--set",
            "goal_bias=0,0.2",
            "--runs-out",
            csv.to_str().unwrap(),
            "--plot",
            plot.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", show(&out));
    }
    let rows = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(rows.lines().count(), 21, "header + 2 configs x 10 seeds");
    assert!(rows.lines().next().unwrap().starts_with("config,seed,step,goal_bias"));
    let png = std::fs::read(&png).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    assert!(std::fs::read_to_string(&svg).unwrap().contains("goal_bias=0.2"));
    let out = rrtrace(&["bench", "--map", "maps/tutorial.toml", "--seeds", "0..2", "--plot", "x.jpg"]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    let out = rrtrace(&["bench", "--map", "maps/tutorial.toml", "--seeds", "5..2"]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    let out = rrtrace(&["bench", "--map", "maps/tutorial.toml", "--set", "colour=1,2"]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
}
