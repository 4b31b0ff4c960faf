//! Why some seeds fail: `bench --record` then `compare`, checked against the recordings read
//! independently.

use crate::common::{rrtrace, show};
use rrtrace::event::{Event, OutcomeKind};
use rrtrace::read::read_mcap;
use serde_json::Value;
use std::path::Path;

fn bench_record(dir: &Path, extra: &[&str]) -> std::process::Output {
    let d = dir.to_str().unwrap();
    let mut args = vec!["bench", "--map", "maps/slot.toml", "--seeds", "0..12", "--threads", "2", "--record", d];
    args.extend_from_slice(extra);
    rrtrace(&args)
}

/// Twelve seeds of plain RRT through the slot, recorded by bench and split by outcome by
/// compare: each group holds the runs the recordings say, the figures match what the files
/// hold, the slot's first entry is what the trees did, and the picture has its colour scale.
#[test]
fn compare_splits_bench_recordings_by_outcome_and_its_figures_are_the_files() {
    let dir = tempfile::tempdir().unwrap();
    let rec_dir = dir.path().join("slot");
    let out = bench_record(&rec_dir, &["--format", "json"]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let bench: Value = serde_json::from_slice(&out.stdout).unwrap();
    let success = bench["configs"][0]["success_rate"].as_f64().unwrap();
    let files: Vec<_> = (0..12).map(|s| rec_dir.join(format!("rrt_seed{s}.mcap"))).collect();
    assert!(files.iter().all(|f| f.exists()), "bench --record writes rrt_seed<N>.mcap");
    // A recorded run reproduces from its embedded inputs, as plan's would.
    let v = rrtrace(&["verify", files[3].to_str().unwrap()]);
    assert_eq!(v.status.code(), Some(0), "{}", show(&v));

    // Independently: each file's outcome, and the first iteration a node sat in the slot.
    let slot = ([4.86, 4.0], [5.14, 6.0]);
    let mut solved = 0;
    let mut entries = Vec::new();
    let mut nodes_failing = Vec::new();
    for f in &files {
        let rec = read_mcap(f).unwrap();
        let ok = rec.events.iter().any(|e| matches!(e, Event::Finished(x) if x.outcome == OutcomeKind::Solved));
        solved += usize::from(ok);
        let first = rec.events.iter().find_map(|e| match e {
            Event::NodeAdded(a)
                if a.state[0] >= slot.0[0]
                    && a.state[0] <= slot.1[0]
                    && a.state[1] >= slot.0[1]
                    && a.state[1] <= slot.1[1] =>
            {
                Some(a.iteration)
            }
            _ => None,
        });
        entries.push((ok, first));
        if !ok {
            nodes_failing.push(rec.events.iter().filter(|e| matches!(e, Event::NodeAdded(_))).count() as f64);
        }
    }
    assert_eq!(solved as f64 / 12.0, success, "bench and the files agree");
    assert!(solved > 0 && solved < 12, "the slot splits twelve seeds of plain RRT ({solved} solved)");

    let picture = dir.path().join("compare.png");
    let c = rrtrace(&[
        "compare",
        rec_dir.to_str().unwrap(),
        "--rect",
        "4.86,4,5.14,6",
        "--json",
        "--picture",
        picture.to_str().unwrap(),
    ]);
    assert_eq!(c.status.code(), Some(0), "{}", show(&c));
    let j: Value = serde_json::from_slice(&c.stdout).unwrap();
    let (failing, ok) = (&j["groups"][0], &j["groups"][1]);
    assert_eq!((failing["label"].as_str(), ok["label"].as_str()), (Some("failing"), Some("succeeding")));
    assert_eq!(ok["runs"].as_u64(), Some(solved as u64));
    assert_eq!(failing["runs"].as_u64(), Some(12 - solved as u64));
    assert_eq!(j["region"]["chosen"], "given");
    // First entry into the slot: the counts and the median, per group, as the files say.
    for (g, want_ok) in [(failing, false), (ok, true)] {
        let mine: Vec<f64> = entries.iter().filter(|e| e.0 == want_ok).filter_map(|e| e.1).map(|i| i as f64).collect();
        assert_eq!(g["entry"]["entered"].as_u64(), Some(mine.len() as u64), "{}", g["label"]);
        if let Some(m) = rrtrace::bench::median(&mine) {
            assert_eq!(g["entry"]["iteration"]["median"].as_f64(), Some(m), "{}", g["label"]);
        }
    }
    assert_eq!(ok["entry"]["entered"].as_u64(), Some(solved as u64), "every solved run went through the slot");
    assert_eq!(failing["nodes"]["median"].as_f64(), rrtrace::bench::median(&nodes_failing));
    // Densities are per iteration and the difference is the groups' difference, cell by cell.
    let d = j["density_difference"].as_array().unwrap();
    let (a, b) = (failing["density"].as_array().unwrap(), ok["density"].as_array().unwrap());
    let cols = j["grid"]["cols"].as_u64().unwrap() as usize;
    assert_eq!(d.len(), cols * j["grid"]["rows"].as_u64().unwrap() as usize);
    for k in 0..d.len() {
        let (x, y, z) = (a[k].as_f64().unwrap(), b[k].as_f64().unwrap(), d[k].as_f64().unwrap());
        assert!((x - y - z).abs() < 1e-15, "cell {k}");
    }
    let sum: f64 = b.iter().map(|x| x.as_f64().unwrap()).sum();
    assert!(sum > 0.0 && sum <= 1.0 + 1e-9, "at most one node per iteration: {sum}");
    // The walls are what rejects them, both groups.
    let obstacles: Vec<Option<u64>> =
        j["obstacles"].as_array().unwrap().iter().map(|o| o["obstacle"].as_u64()).collect();
    assert!(obstacles.contains(&Some(0)) && obstacles.contains(&Some(1)), "{obstacles:?}");
    // The closest approach: a succeeding run ends at the goal, a failing one on the near side.
    let last = |g: usize| j["closest"][g].as_array().unwrap().last().unwrap()["median"].as_f64().unwrap();
    assert!(last(1) < 0.5 && last(0) > 2.0, "{} {}", last(0), last(1));

    // The picture: a PNG holding the diverging scale's two ends (a blue and a red).
    let img = image_pixels(&picture);
    let blue = img.iter().any(|p| p[2] > 180 && p[0] < 90 && p[1] < 140);
    let red = img.iter().any(|p| p[0] > 190 && p[1] < 90 && p[2] < 90);
    assert!(blue && red, "the colour scale's ends are drawn");

    // The text: side by side, with the runs counted.
    let t = rrtrace(&["compare", rec_dir.to_str().unwrap(), "--rect", "4.86,4,5.14,6"]);
    let text = String::from_utf8_lossy(&t.stdout);
    assert!(text.contains(&format!("{solved} succeeding runs")), "{text}");
    assert!(text.contains(&format!("entered in {solved}/{solved} runs")), "{text}");
}

/// Decodes a PNG into RGBA pixels.
fn image_pixels(path: &Path) -> Vec<[u8; 4]> {
    let p = resvg::tiny_skia::Pixmap::load_png(path).unwrap();
    p.pixels()
        .iter()
        .map(|c| {
            let c = c.demultiply();
            [c.red(), c.green(), c.blue(), c.alpha()]
        })
        .collect()
}

/// Two sets given (`--against`): the groups are the sets, named by `--labels`; recordings of
/// another map are refused, naming the file; a directory without recordings is refused.
#[test]
fn compare_against_another_set_and_refuses_mixed_maps() {
    let dir = tempfile::tempdir().unwrap();
    let (u, g) = (dir.path().join("uniform"), dir.path().join("gaussian"));
    assert_eq!(bench_record(&u, &[]).status.code(), Some(0));
    assert_eq!(bench_record(&g, &["--sampler", "gaussian"]).status.code(), Some(0));
    let c = rrtrace(&[
        "compare",
        u.to_str().unwrap(),
        "--against",
        g.to_str().unwrap(),
        "--labels",
        "uniform,gaussian",
        "--json",
    ]);
    assert_eq!(c.status.code(), Some(0), "{}", show(&c));
    let j: Value = serde_json::from_slice(&c.stdout).unwrap();
    assert_eq!(j["groups"][0]["label"], "uniform");
    assert_eq!((j["groups"][0]["runs"].as_u64(), j["groups"][1]["runs"].as_u64()), (Some(12), Some(12)));
    assert!(j["region"]["chosen"].as_str().unwrap().contains("uniform runs' rejected edges"), "{}", j["region"]);

    let other = dir.path().join("corridor.mcap");
    let p = rrtrace(&["plan", "--map", "maps/corridor.toml", "--mcap", other.to_str().unwrap()]);
    assert_eq!(p.status.code(), Some(0), "{}", show(&p));
    let mixed = rrtrace(&["compare", u.to_str().unwrap(), "--against", other.to_str().unwrap()]);
    assert_eq!(mixed.status.code(), Some(2), "{}", show(&mixed));
    let err = String::from_utf8_lossy(&mixed.stderr);
    assert!(err.contains("corridor.mcap: recorded on another map than"), "{err}");
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let none = rrtrace(&["compare", empty.to_str().unwrap()]);
    assert_eq!(none.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&none.stderr).contains("no .mcap recordings in this directory"));
}

/// `analyze region` over a directory pools its runs: the pooled totals are the sums of each
/// run's own report, and the entries are counted per run.
#[test]
fn analyze_region_pools_a_directory_of_recordings() {
    let dir = tempfile::tempdir().unwrap();
    let rec_dir = dir.path().join("slot");
    assert_eq!(bench_record(&rec_dir, &[]).status.code(), Some(0));
    let rect = "4.86,4,5.14,6";
    let pooled = rrtrace(&["analyze", "region", rec_dir.to_str().unwrap(), "--rect", rect, "--json"]);
    assert_eq!(pooled.status.code(), Some(0), "{}", show(&pooled));
    let p: Value = serde_json::from_slice(&pooled.stdout).unwrap();
    let (mut samples, mut rejected, mut entered) = (0, 0, 0);
    for s in 0..12 {
        let f = rec_dir.join(format!("rrt_seed{s}.mcap"));
        let one = rrtrace(&["analyze", "region", f.to_str().unwrap(), "--rect", rect, "--json"]);
        let r: Value = serde_json::from_slice(&one.stdout).unwrap();
        samples += r["total"]["samples"].as_u64().unwrap();
        rejected += r["total"]["rejected"].as_u64().unwrap();
        entered += u64::from(!r["first_entered"].is_null());
    }
    let pool = &p["pooled"];
    assert_eq!(pool["runs"].as_u64(), Some(12));
    assert_eq!(p["runs"].as_array().unwrap().len(), 12);
    assert_eq!(
        (pool["total"]["samples"].as_u64(), pool["total"]["rejected"].as_u64()),
        (Some(samples), Some(rejected))
    );
    assert_eq!(pool["entered"].as_u64(), Some(entered));
    let text = rrtrace(&["analyze", "region", rec_dir.to_str().unwrap(), "--rect", rect]);
    let t = String::from_utf8_lossy(&text.stdout);
    assert!(t.contains(&format!("the tree entered it in {entered} of 12 runs")), "{t}");
}

/// The Voronoi analysis, incremental, gives what every cell from scratch gives on a lazy RRT
/// run, whose removed subtrees leave the diagram.
#[test]
fn incremental_voronoi_follows_lazy_rrt_removals() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = dir.path().join("lazy.mcap");
    let out =
        rrtrace(&["plan", "--map", "maps/cluttered.toml", "--planner", "lazy-rrt", "--mcap", mcap.to_str().unwrap()]);
    assert!(matches!(out.status.code(), Some(0 | 3)), "{}", show(&out));
    let rec = read_mcap(&mcap).unwrap();
    let removed =
        rec.events.iter().any(|e| matches!(e, Event::LazyEdge(l) if l.status == rrtrace::event::LazyStatus::Removed));
    assert!(removed, "the run removes edges");
    let map = rrtrace::map::Map::parse(&rec.header.map_source, "lazy").unwrap();
    use rrtrace::analyze::voronoi::{analyze_run, analyze_run_from_scratch};
    // Every 5th iteration: from scratch is cubic in the run's size.
    let fast = analyze_run(rec.events.iter().cloned(), &map.bounds, 5);
    let slow = analyze_run_from_scratch(rec.events.iter().cloned(), &map.bounds, 5);
    assert_eq!(fast.len(), slow.len());
    for (a, b) in fast.iter().zip(&slow) {
        assert_eq!(
            (a.iteration, a.nodes, a.frontier, a.above_median),
            (b.iteration, b.nodes, b.frontier, b.above_median)
        );
        assert!(
            (a.share - b.share).abs() < 1e-9 && (a.expected_if_proportional - b.expected_if_proportional).abs() < 1e-9
        );
    }
}
