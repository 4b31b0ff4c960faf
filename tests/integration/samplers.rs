//! Narrow-passage samplers: recorded, replayed, for every planner and robot; the sweep that
//! measures them against corridor width.

use crate::common::{plan_into, rrtrace, show};

fn sampler_tries(mcap: &std::path::Path) -> (usize, usize) {
    let rec = rrtrace::read::read_mcap(mcap).unwrap();
    let tries = rec.events.iter().filter(|e| matches!(e, rrtrace::event::Event::SamplerTries(_))).count();
    let samples = rec.events.iter().filter(|e| matches!(e, rrtrace::event::Event::Sample(_))).count();
    (tries, samples)
}

#[test]
fn every_planner_and_robot_records_its_sampler_and_replays() {
    let tmp = tempfile::tempdir().unwrap();
    let cases: &[(&str, &str, &[&str])] = &[
        ("maps/corridor.toml", "rrt", &[]),
        ("maps/corridor.toml", "rrt-connect", &[]),
        ("maps/corridor.toml", "rrt-star", &["--max-iter", "600"]),
        ("maps/corridor.toml", "prm", &["--prm-nodes", "200"]),
        ("maps/se2_doorway.toml", "rrt-connect", &["--max-iter", "3000"]),
        ("maps/arm2.toml", "rrt", &["--max-iter", "2000"]),
        ("maps/car_parking.toml", "kino-rrt", &["--max-iter", "300"]),
    ];
    for (map, planner, extra) in cases {
        for sampler in ["bridge", "gaussian"] {
            let name = format!("{}-{planner}-{sampler}", map.trim_start_matches("maps/").trim_end_matches(".toml"));
            let mut args = vec!["--planner", planner, "--sampler", sampler, "--seed", "4"];
            args.extend_from_slice(extra);
            let (out, mcap, _) = plan_into(tmp.path(), &name, map, &args);
            assert!(matches!(out.status.code(), Some(0 | 3)), "{name}: {}", show(&out));
            let (tries, samples) = sampler_tries(&mcap);
            // --sampler-mix 0.5: about half the samples come from the sampler.
            assert!(tries > 0 && tries < samples, "{name}: {tries} sampler_tries for {samples} samples");
            let v = rrtrace(&["verify", mcap.to_str().unwrap()]);
            assert_eq!(v.status.code(), Some(0), "{name}: {}", show(&v));
            let i = rrtrace(&["inspect", mcap.to_str().unwrap()]);
            let text = String::from_utf8_lossy(&i.stdout);
            assert!(text.contains(&format!("{sampler} sampler: {tries} samples")), "{name}: {text}");
        }
    }
}

#[test]
fn a_bad_sampler_parameter_is_refused() {
    for (flag, value) in [("--sampler-sigma", "0"), ("--sampler-sigma", "nan"), ("--sampler-mix", "1.5")] {
        let out = rrtrace(&["plan", "--map", "maps/corridor.toml", "--sampler", "bridge", flag, value]);
        assert_eq!(out.status.code(), Some(2), "{flag} {value}: {}", show(&out));
        assert!(String::from_utf8_lossy(&out.stderr).contains(flag), "{}", show(&out));
    }
}

/// The reference's sweep table: success against corridor width for RRT and PRM with each
/// sampler (20 seeds, 1500 iterations; PRM 500 milestones), re-measured here.
#[test]
fn sampler_sweep_table() {
    let out = rrtrace(&[
        "sweep",
        "--planners",
        "rrt,prm",
        "--samplers",
        "uniform,bridge,gaussian",
        "--widths",
        "1,0.5,0.3,0.2,0.15,0.1,0.07",
        "--seeds",
        "0..20",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["rows"].as_array().unwrap();
    let mut table = String::from("| width |");
    let combos: Vec<(String, String)> = ["rrt", "prm"]
        .iter()
        .flat_map(|p| ["uniform", "bridge", "gaussian"].iter().map(move |s| (p.to_string(), s.to_string())))
        .collect();
    for (p, s) in &combos {
        table.push_str(&format!(" {p} {s} |"));
    }
    table.push('\n');
    table.push_str(&format!("| ---{} |\n", " | ---".repeat(combos.len())));
    let rate = |w: f64, p: &str, s: &str| {
        let r = rows.iter().find(|r| r["width"] == w && r["planner"] == p && r["sampler"] == s).unwrap();
        (r["success_rate"].as_f64().unwrap(), r["iterations_median"].as_f64())
    };
    for w in [1.0, 0.5, 0.3, 0.2, 0.15, 0.1, 0.07] {
        table.push_str(&format!("| {w} |"));
        for (p, s) in &combos {
            let (ok, it) = rate(w, p, s);
            table.push_str(&format!(" {:.0}% ({}) |", 100.0 * ok, it.map_or("-".into(), |m| format!("{m:.0}"))));
        }
        table.push('\n');
    }
    // The cure works where the failure is: at the narrowest corridors the bridge test
    // solves more than uniform sampling does, with both planners.
    for p in ["rrt", "prm"] {
        let (uniform, _) = rate(0.07, p, "uniform");
        let (bridge, _) = rate(0.07, p, "bridge");
        assert!(bridge > uniform, "{p}: bridge {bridge} against uniform {uniform} at width 0.07");
    }
    crate::cases::check_reference_section("sampler-sweep", &table);
}
