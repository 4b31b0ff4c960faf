//! Bad input: exit code 2 and a message naming the file, position and field.

use crate::common::{rrtrace, show};

fn write_map(dir: &std::path::Path, body: &str) -> String {
    let p = dir.join("bad.toml");
    std::fs::write(&p, body).unwrap();
    p.display().to_string()
}

const HEAD: &str =
    "name = \"bad\"\nbounds = { min = [0.0, 0.0], max = [10.0, 10.0] }\nstart = [0.5, 0.5]\ngoal = [9.5, 9.5]\n";

fn expect_bad(args: &[&str], needles: &[&str]) {
    let out = rrtrace(args);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    for n in needles {
        assert!(err.contains(n), "stderr should mention {n:?}:\n{err}");
    }
}

#[test]
fn malformed_maps_exit_2_naming_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&str, &[&str])] = &[
        ("[[obstacles]]\nshape = \"blob\"\ncenter = [1.0, 1.0]\n", &["bad.toml:6:", "unknown shape", "blob"]),
        (
            "[[obstacles]]\nshape = \"circle\"\ncenter = [3.0, 3.0]\n",
            &["bad.toml:5:", "obstacles[0].radius", "missing"],
        ),
        (
            "[[obstacles]]\nshape = \"circle\"\ncenter = [3.0, nan]\nradius = 1.0\n",
            &["bad.toml:7:", "obstacles[0].center", "finite"],
        ),
        (
            "[[obstacles]]\nshape = \"circle\"\ncenter = [3.0, 3.0]\nradius = -1.5\n",
            &["bad.toml:8:", "obstacles[0].radius", "> 0"],
        ),
        (
            "[[obstacles]]\nshape = \"circle\"\ncenter = [0.5, 0.5]\nradius = 0.2\n",
            &["bad.toml:3:", "field `start`", "inside obstacle 0"],
        ),
        (
            "[[obstacles]]\nshape = \"rect\"\nmin = [9.0, 9.0]\nmax = [10.0, 10.0]\n",
            &["bad.toml:4:", "field `goal`", "inside obstacle 0"],
        ),
        ("goal_tolerance = nan\n", &["goal_tolerance", "finite"]),
        ("this is not toml\n", &["bad.toml:5:"]),
    ];
    for (extra, needles) in cases {
        let p = write_map(dir.path(), &format!("{HEAD}{extra}"));
        expect_bad(&["plan", "--map", &p], needles);
    }
    let p = write_map(
        dir.path(),
        "name = \"bad\"\nbounds = { min = [0.0, 0.0], max = [-1.0, 10.0] }\nstart = [0.5, 0.5]\ngoal = [9.5, 9.5]\n",
    );
    expect_bad(&["plan", "--map", &p], &["bad.toml:2:", "field `bounds`", "inverted"]);
    let p = write_map(
        dir.path(),
        "name = \"bad\"\nbounds = { min = [0.0, 0.0], max = [10.0, 10.0] }\nstart = [-0.5, 0.5]\ngoal = [9.5, 9.5]\n",
    );
    expect_bad(&["plan", "--map", &p], &["bad.toml:3:", "field `start`", "outside the bounds"]);
    let p = write_map(dir.path(), "name = \"bad\"\nstart = [0.5, 0.5]\ngoal = [9.5, 9.5]\n");
    expect_bad(&["plan", "--map", &p], &["bad.toml", "bounds"]);
    expect_bad(&["plan", "--map", "maps/does_not_exist.toml"], &["maps/does_not_exist.toml", "cannot read"]);
}

#[test]
fn bad_parameters_exit_2_naming_the_parameter() {
    expect_bad(&["plan", "--map", "maps/tutorial.toml", "--step", "NaN"], &["--step", "finite"]);
    expect_bad(&["plan", "--map", "maps/tutorial.toml", "--step=-0.5"], &["--step"]);
    expect_bad(&["plan", "--map", "maps/tutorial.toml", "--goal-bias", "1.5"], &["--goal-bias"]);
    expect_bad(&["plan", "--map", "maps/tutorial.toml", "--goal-tol=-1"], &["--goal-tol"]);
    expect_bad(&["plan", "--map", "maps/tutorial.toml", "--max-iter", "0"], &["--max-iter"]);
    expect_bad(&["plan", "--map", "maps/tutorial.toml", "--time-limit", "inf"], &["--time-limit"]);
    expect_bad(&["plan", "--map", "maps/tutorial.toml", "--seed", "abc"], &["--seed"]);
    expect_bad(&["plan", "--map", "maps/tutorial.toml", "--planner", "prm2"], &["--planner"]);
    expect_bad(&["plan"], &["--map"]);
}

#[test]
fn an_unwritable_output_is_a_failure_not_bad_input() {
    let out = rrtrace(&["plan", "--map", "maps/tutorial.toml", "--mcap", "/nonexistent-dir/x.mcap"]);
    assert_eq!(out.status.code(), Some(1), "{}", show(&out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent-dir/x.mcap"));
}
