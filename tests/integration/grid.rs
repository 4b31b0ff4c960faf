//! `bench --set` grids over any planner flag (strings and enums too), skipped cells, labels
//! naming what varies, and `--runs-out` rows as wide as their header for every planner.

use crate::common::{rrtrace, show};

fn csv_lines(path: &std::path::Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path).unwrap().lines().map(|l| l.split(',').map(String::from).collect()).collect()
}

#[test]
fn a_grid_over_a_sampler_and_an_edge_check_runs_each_valid_cell_and_lists_the_others() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("runs.csv");
    let csv_arg = csv.display().to_string();
    let out = rrtrace(&[
        "bench",
        "--map",
        "maps/corridor.toml",
        "--seeds",
        "0..3",
        "--set",
        "sampler=uniform,bridge",
        "--set",
        "edge_check=certified,discrete",
        "--set",
        "edge_resolution=0.25",
        "--runs-out",
        &csv_arg,
        "--format",
        "csv",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    // A resolution beside the certified check is skipped (for each sampler) and listed.
    let skipped: Vec<&str> = stderr.lines().filter(|l| l.starts_with("skipped ")).collect();
    assert_eq!(skipped.len(), 2, "{}", show(&out));
    assert!(skipped[0].contains("sampler=uniform edge_check=certified edge_resolution=0.25"), "{}", show(&out));
    assert!(skipped[0].contains("has no effect with `--edge-check certified`"), "{}", show(&out));
    // The summary: two configurations, labelled by the axes that vary (not the fixed one).
    let stdout = String::from_utf8_lossy(&out.stdout);
    let configs: Vec<&str> = stdout.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(configs, ["sampler=uniform edge_check=discrete", "sampler=bridge edge_check=discrete"], "{stdout}");
    let lines = csv_lines(&csv);
    // config, planner, seed, every parameter of the spec (the axes among them), the results.
    assert_eq!(lines[0][..3], ["config", "planner", "seed"]);
    let column = |key: &str| lines[0].iter().position(|h| h == key).unwrap_or_else(|| panic!("no {key}: {lines:?}"));
    for key in ["sampler", "sampler_sigma", "sampler_mix", "edge_check", "edge_resolution", "step", "max_iter"] {
        column(key);
    }
    assert!(!lines[0].iter().any(|h| h == "gamma" || h == "prm_nodes"), "no planner here has them: {lines:?}");
    let tail = [
        "solved",
        "path_collides",
        "iterations",
        "nodes",
        "path_length",
        "shortcut_length",
        "seconds",
        "first_iteration",
        "first_seconds",
        "best_cost",
        "min_clearance",
    ];
    assert_eq!(lines[0][lines[0].len() - tail.len()..], tail);
    assert_eq!(lines.len(), 1 + 2 * 3);
    assert!(lines.iter().all(|l| l.len() == lines[0].len()), "{lines:?}");
    let row = &lines[4];
    assert_eq!(row[..3], ["sampler=bridge edge_check=discrete", "rrt", "0"]);
    assert_eq!(
        (&*row[column("sampler")], &*row[column("edge_check")], &*row[column("edge_resolution")]),
        ("bridge", "discrete", "0.25")
    );
    assert_eq!(lines[1][column("sampler_sigma")], "", "the uniform sampler has no sigma");
}

#[test]
fn runs_out_rows_are_as_wide_as_the_header_for_every_planner() {
    let dir = tempfile::tempdir().unwrap();
    for (map, planners) in [
        ("maps/tutorial.toml", "rrt,rrt-connect,rrt-star,informed-rrt-star,astar,prm,lazy-rrt,lazy-prm"),
        ("maps/car_parking.toml", "kino-rrt"),
    ] {
        let csv = dir.path().join("runs.csv");
        let csv_arg = csv.display().to_string();
        let out = rrtrace(&[
            "bench",
            "--map",
            map,
            "--seeds",
            "0..2",
            "--planners",
            planners,
            "--max-iter",
            "300",
            "--prm-nodes",
            "100",
            "--set",
            "goal_bias=0.05,0.2",
            "--runs-out",
            &csv_arg,
        ]);
        assert!(matches!(out.status.code(), Some(0)), "{}", show(&out));
        let lines = csv_lines(&csv);
        let count = planners.split(',').count();
        // Grid A* and the PRMs draw no goal samples: their goal_bias=0.2 cell is the same run
        // as their 0.05 one, so it is skipped.
        let biased: Vec<&str> = planners.split(',').filter(|p| !matches!(*p, "astar" | "prm" | "lazy-prm")).collect();
        assert_eq!(lines.len(), 1 + (count + biased.len()) * 2, "{map}: {lines:?}");
        assert!(lines.iter().all(|l| l.len() == lines[0].len()), "{map}: {lines:?}");
        // The planner names the configuration when several are compared.
        for planner in biased {
            let name = if count > 1 { format!("{planner} goal_bias=0.2") } else { "goal_bias=0.2".to_string() };
            assert!(lines.iter().any(|l| l[1] == planner && l[0] == name), "{planner}: {lines:?}");
        }
    }
}

#[test]
fn a_grid_value_plan_refuses_is_refused_with_plans_message_and_a_switch_takes_true_or_false() {
    let out = rrtrace(&["bench", "--map", "maps/tutorial.toml", "--seeds", "0..1", "--set", "sampler=sobol"]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    let text = String::from_utf8_lossy(&out.stderr);
    assert!(text.contains("skipped sampler=sobol: invalid value 'sobol' for '--sampler"), "{}", show(&out));
    assert!(text.contains("every cell of the grid was skipped"), "{}", show(&out));
    let out = rrtrace(&[
        "bench",
        "--map",
        "maps/tutorial.toml",
        "--seeds",
        "0..2",
        "--max-iter",
        "400",
        "--set",
        "explore=false,true",
        "--format",
        "csv",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let rows: Vec<Vec<&str>> = stdout.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows[0][0], "explore=false");
    assert_eq!(rows[1][0], "explore=true");
    // Exploring runs the whole budget.
    assert_eq!(rows[1][3], "400", "{stdout}");
    assert_ne!(rows[0][3], "400", "{stdout}");
}

#[test]
fn sweep_takes_any_parameter_as_an_axis_and_skips_values_without_effect() {
    let out = rrtrace(&[
        "sweep",
        "--planners",
        "rrt,prm",
        "--widths",
        "1",
        "--seeds",
        "0..2",
        "--max-iter",
        "300",
        "--set",
        "goal_bias=0.05,0.3",
        "--set",
        "edge_check=certified,derived",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["rows"].as_array().unwrap();
    let configs: Vec<(&str, &str)> =
        rows.iter().map(|r| (r["planner"].as_str().unwrap(), r["config"].as_str().unwrap())).collect();
    // RRT: every cell; PRM has no goal bias, so its goal_bias=0.3 cells are skipped and listed.
    assert_eq!(configs.len(), 4 + 2, "{configs:?}");
    assert!(configs.contains(&("rrt", "goal_bias=0.3 edge_check=derived")), "{configs:?}");
    assert!(!configs.iter().any(|(p, c)| *p == "prm" && c.contains("goal_bias=0.3")), "{configs:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.lines().filter(|l| l.starts_with("skipped prm goal_bias=0.3")).count(), 2, "{stderr}");
    let out = rrtrace(&["sweep", "--widths", "1", "--seeds", "0..1", "--set", "colour=red"]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown parameter \"colour\""), "{}", show(&out));
}

#[test]
fn a_switch_and_its_negation_are_one_grid_axis() {
    // `propagate=false` turns propagation off whatever the bench's own flags say, as
    // `no_propagate=true` does; RRT*'s stale costs then show in the path length.
    let run = |extra: &[&str], set: &str| -> Vec<String> {
        let mut args = vec!["bench", "--map", "maps/tutorial.toml", "--planners", "rrt-star", "--seeds", "0..2"];
        args.extend(["--max-iter", "300", "--format", "csv", "--set", set]);
        args.extend(extra);
        let out = rrtrace(&args);
        assert_eq!(out.status.code(), Some(0), "{}", show(&out));
        let text = String::from_utf8_lossy(&out.stdout).to_string();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let at = header.iter().position(|h| *h == "path_length_median").unwrap();
        text.lines().skip(1).map(|l| l.split(',').nth(at).unwrap().to_string()).collect()
    };
    let by_key = run(&[], "propagate=true,false");
    assert_eq!(by_key.len(), 2);
    assert_ne!(by_key[0], by_key[1], "propagation on and off are different runs");
    assert_eq!(run(&[], "no_propagate=false,true"), by_key);
    assert_eq!(run(&["--no-propagate"], "propagate=true,false"), by_key);
}
