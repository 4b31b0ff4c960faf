//! `render`, `animate`, `analyze voronoi|region` and `sweep` against the golden recordings:
//! pictures decoded and checked where colours should be, measurements checked against what
//! the recording itself says.

use crate::common::{root, rrtrace, show};
use rrtrace::event::Event;
use rrtrace::map::Map;
use rrtrace::read::read_mcap;
use rrtrace::sink::foxglove::palette;

/// The pixel colour at (x, y).
fn pixel(p: &resvg::tiny_skia::Pixmap, x: f64, y: f64) -> [u8; 3] {
    let c = p.pixel(x.round() as u32, y.round() as u32).unwrap();
    [c.red(), c.green(), c.blue()]
}

fn close(c: [u8; 3], want: [f64; 4], tol: i32) -> bool {
    (0..3).all(|k| (i32::from(c[k]) - (want[k] * 255.0).round() as i32).abs() <= tol)
}

#[test]
fn render_draws_obstacles_path_and_legend_where_they_belong() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("final.png");
    // The last iteration, world and path only (no shortcut drawn over it: the raw path).
    let out =
        rrtrace(&["render", "recordings/tutorial.mcap", "--layers", "world,path", "--out", png.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let pm = resvg::tiny_skia::Pixmap::decode_png(&std::fs::read(&png).unwrap()).unwrap();
    let map = Map::parse(&std::fs::read_to_string(root().join("maps/tutorial.toml")).unwrap(), "t").unwrap();
    let (w, margin) = (800.0, 24.0);
    let scale = w / (map.bounds.max[0] - map.bounds.min[0]);
    let h = (map.bounds.max[1] - map.bounds.min[1]) * scale;
    assert_eq!((pm.width(), pm.height()), ((w + 2.0 * margin) as u32, (h + 2.0 * margin) as u32));
    let px = |p: [f64; 2]| (margin + (p[0] - map.bounds.min[0]) * scale, margin + (map.bounds.max[1] - p[1]) * scale);
    for o in &map.obstacles {
        if let rrtrace::map::Obstacle::Circle { center, .. } = o {
            let (x, y) = px(*center);
            assert!(
                close(pixel(&pm, x, y), palette::OBSTACLE, 2),
                "obstacle centre {center:?}: {:?}",
                pixel(&pm, x, y)
            );
        }
    }
    let rec = read_mcap(root().join("recordings/tutorial.mcap")).unwrap();
    let path = rec.events.iter().find_map(|e| if let Event::Finished(f) = e { Some(f.path.clone()) } else { None });
    let path = path.unwrap();
    let mut hits = 0;
    for seg in path.windows(2) {
        let mid = [(seg[0][0] + seg[1][0]) / 2.0, (seg[0][1] + seg[1][1]) / 2.0];
        let (x, y) = px(mid);
        hits += usize::from(close(pixel(&pm, x, y), palette::PATH, 3));
    }
    assert!(hits * 10 >= (path.len() - 1) * 9, "path colour at {hits} of {} segment midpoints", path.len() - 1);
    // Far from every obstacle and the path, the background is white.
    assert_eq!(pixel(&pm, 3.0, 3.0), [255, 255, 255]);

    // The default layers at iteration 100 with the Voronoi layer, as SVG: a legend, cells.
    let svg = dir.path().join("it100.svg");
    let out =
        rrtrace(&["render", "recordings/tutorial.mcap", "--iter", "100", "--voronoi", "--out", svg.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let text = std::fs::read_to_string(&svg).unwrap();
    let nodes_at_100 = rec.events.iter().filter(|e| matches!(e, Event::NodeAdded(n) if n.iteration <= 100)).count();
    assert!(text.contains("iteration 100") && text.contains(&format!("{nodes_at_100} nodes")), "caption");
    assert!(text.contains("Voronoi cell") && text.contains("nearest") && text.contains("rejected edge"), "legend");
    assert_eq!(text.matches("<polygon").count(), nodes_at_100, "one Voronoi cell per node");
    // Bad layer names and formats are input errors.
    let out = rrtrace(&["render", "recordings/tutorial.mcap", "--layers", "trees", "--out", svg.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    let bmp = dir.path().join("x.bmp");
    let out = rrtrace(&["render", "recordings/tutorial.mcap", "--out", bmp.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
}

#[test]
fn animate_writes_a_gif_with_one_frame_per_k_iterations() {
    let dir = tempfile::tempdir().unwrap();
    let gif_path = dir.path().join("growth.gif");
    let out = rrtrace(&[
        "animate",
        "recordings/tutorial.mcap",
        "--every",
        "10",
        "--width",
        "300",
        "--out",
        gif_path.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let rec = read_mcap(root().join("recordings/tutorial.mcap")).unwrap();
    let last = rec.events.iter().map(|e| e.iteration()).max().unwrap();
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut d = options.read_info(std::fs::File::open(&gif_path).unwrap()).unwrap();
    assert_eq!(d.width(), 300 + 48);
    let (w, h) = (usize::from(d.width()), usize::from(d.height()));
    let mut canvas = vec![255u8; w * h * 4];
    let mut frames = 0;
    let mut last_delay = 0;
    while let Some(f) = d.read_next_frame().unwrap() {
        frames += 1;
        last_delay = f.delay;
        // Frames after the first hold only the rectangle that changed; the rest is kept.
        assert_eq!(f.dispose, gif::DisposalMethod::Keep);
        for y in 0..usize::from(f.height) {
            for x in 0..usize::from(f.width) {
                let s = (y * usize::from(f.width) + x) * 4;
                let t = ((y + usize::from(f.top)) * w + x + usize::from(f.left)) * 4;
                canvas[t..t + 4].copy_from_slice(&f.buffer[s..s + 4]);
            }
        }
    }
    // The composed last frame shows the path and the shortcut (drawn over it).
    let count = |c: [f64; 4]| canvas.chunks(4).filter(|p| close([p[0], p[1], p[2]], c, 40)).count();
    assert!(count(palette::PATH) > 100, "path pixels: {}", count(palette::PATH));
    assert!(count(palette::SHORTCUT) > 100, "shortcut pixels: {}", count(palette::SHORTCUT));
    // Iterations 0, 10, 20, ... before the last, then the final frame (the last iteration), held.
    assert_eq!(frames as u64, last.div_ceil(10) + 1, "{frames} frames for {last} iterations");
    assert!(last_delay > 100, "the final frame is held ({last_delay} cs)");
}

#[test]
fn analyze_voronoi_pools_runs_and_region_counts_add_up() {
    let out = rrtrace(&["analyze", "voronoi", "recordings/tutorial.mcap", "recordings/corridor.mcap", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let pooled = &v["pooled"];
    let runs = v["runs"].as_array().unwrap();
    let n: u64 = runs.iter().map(|r| r["summary"]["selections"].as_u64().unwrap()).sum();
    assert_eq!(pooled["selections"].as_u64().unwrap(), n);
    // One selection per iteration that had a nearest node.
    let rec = read_mcap(root().join("recordings/tutorial.mcap")).unwrap();
    let nearest = rec.events.iter().filter(|e| matches!(e, Event::Nearest(_))).count() as u64;
    assert_eq!(runs[0]["summary"]["selections"].as_u64().unwrap(), nearest);
    let share = pooled["mean_share_uniform"].as_f64().unwrap();
    let random = pooled["mean_share_random_node"].as_f64().unwrap();
    assert!(share > 0.0 && share < 1.0 && random > 0.0 && random < 1.0);

    // The whole world as the region: every sample and every extension falls inside.
    let out =
        rrtrace(&["analyze", "region", "recordings/corridor.mcap", "--rect", "0,0,10,10", "--window", "25", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let corridor = read_mcap(root().join("recordings/corridor.mcap")).unwrap();
    let count = |f: fn(&Event<Vec<f64>>) -> bool| corridor.events.iter().filter(|e| f(e)).count() as u64;
    assert_eq!(r["total"]["samples"].as_u64().unwrap(), count(|e| matches!(e, Event::Sample(_))));
    assert_eq!(
        r["total"]["extensions"].as_u64().unwrap(),
        count(|e| matches!(e, Event::NodeAdded(n) if n.iteration > 0))
    );
    assert_eq!(r["total"]["nearest"].as_u64().unwrap(), count(|e| matches!(e, Event::Nearest(_))));
    assert_eq!(r["first_entered"].as_u64(), Some(0));
    let windows = r["windows"].as_array().unwrap();
    let sum: u64 = windows.iter().map(|w| w["samples"].as_u64().unwrap()).sum();
    assert_eq!(sum, r["total"]["samples"].as_u64().unwrap());
    // The corridor itself: the tree enters it, later than the start.
    let out = rrtrace(&["analyze", "region", "recordings/corridor.mcap", "--rect", "4.6,3.5,5.4,6.5", "--json"]);
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(r["first_entered"].as_u64().unwrap() > 0, "{r}");
    let out = rrtrace(&["analyze", "region", "recordings/corridor.mcap", "--rect", "5,5,4,6"]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
}

#[test]
fn sweep_success_falls_as_the_corridor_narrows() {
    let dir = tempfile::tempdir().unwrap();
    let plot = dir.path().join("sweep.svg");
    let out = rrtrace(&[
        "sweep",
        "--widths",
        "1,0.3,0.1,0.05",
        "--seeds",
        "0..20",
        "--max-iter",
        "1500",
        "--json",
        "--plot",
        plot.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rates: Vec<f64> = v["rows"].as_array().unwrap().iter().map(|r| r["success_rate"].as_f64().unwrap()).collect();
    assert_eq!(rates.len(), 4);
    assert!(rates[0] >= 0.9, "{rates:?}");
    assert!(rates[3] < rates[0] - 0.5, "success must fall as the corridor narrows: {rates:?}");
    assert!(std::fs::read_to_string(&plot).unwrap().contains("corridor width"));
}

#[test]
fn the_rrd_can_carry_the_voronoi_layer_every_k_iterations() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("v.rrd");
    let out =
        rrtrace(&["convert", "recordings/tutorial.mcap", "--rrd", rrd.to_str().unwrap(), "--voronoi-every", "25"]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let rows = rrtrace::read::rrd_content(&rrd).unwrap();
    let voronoi: Vec<&String> = rows.iter().filter(|r| r.starts_with("/world/voronoi ")).collect();
    // Iterations 0, 25, ..., 150 of a 170-iteration run.
    assert_eq!(voronoi.len(), 7, "{voronoi:#?}");
    assert!(voronoi.iter().any(|r| r.contains("iteration=150")), "{voronoi:#?}");

    // Drawn every 7 iterations, the layer comes with the first frame at or after each
    // multiple of 25 (not only on common multiples, which 170 iterations hardly reach).
    let thin = dir.path().join("thin.rrd");
    let out = rrtrace(&[
        "convert",
        "recordings/tutorial.mcap",
        "--rrd",
        thin.to_str().unwrap(),
        "--voronoi-every",
        "25",
        "--scene-every",
        "7",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let rows = rrtrace::read::rrd_content(&thin).unwrap();
    let at: Vec<&String> = rows.iter().filter(|r| r.starts_with("/world/voronoi ")).collect();
    assert_eq!(at.len(), 7, "{at:#?}");
    for it in [0, 28, 56, 77, 105, 126, 154] {
        assert!(at.iter().any(|r| r.contains(&format!("iteration={it} "))), "iteration {it}: {at:#?}");
    }
}

#[test]
fn heatmap_layer_has_one_cell_per_occupied_bin() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("heat.svg");
    let out = rrtrace(&[
        "render",
        "recordings/corridor.mcap",
        "--heatmap",
        "rejections",
        "--layers",
        "world,legend",
        "--out",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let text = std::fs::read_to_string(&svg).unwrap();
    let rec = read_mcap(root().join("recordings/corridor.mcap")).unwrap();
    let map = Map::parse(&rec.header.map_source, "m").unwrap();
    let hits = rec.events.iter().filter_map(|e| match e {
        Event::EdgeRejected(r) => Some(r.contact.unwrap_or([r.to[0], r.to[1]])),
        _ => None,
    });
    let hm = rrtrace::analyze::region::Heatmap::from_points(hits, &map.bounds, 40, 40);
    let occupied = hm.counts.iter().filter(|&&c| c > 0).count();
    assert!(occupied > 5);
    let drawn = text.lines().filter(|l| l.starts_with("<rect") && l.contains(r#"fill="rgba(255,"#)).count();
    let scale = rrtrace::render::colour::STEPS;
    assert_eq!(
        drawn,
        occupied + 1 + scale,
        "one heatmap cell per occupied bin, the legend swatch and the colour scale's steps"
    );
    assert!(text.contains("rejection density"));
    // The colour scale: its title and its ends (0 and the largest count).
    assert!(text.contains("rejected edges (where they touched) per cell (40 x 40 cells)"), "the scale's title");
    assert!(
        text.contains(&format!(">{}</text>", hm.max())),
        "the scale's upper end is the largest count, {}",
        hm.max()
    );
}

/// `render --view` draws a part of the world at the picture's width: the slot's two wall
/// faces where the view puts them, nothing of the world outside it, and (for the disc whose
/// coarse discrete path collides) the disc drawn where each colliding segment first touches.
#[test]
fn render_view_zooms_and_draws_the_footprint_at_colliding_segments() {
    let dir = tempfile::tempdir().unwrap();
    let (mcap, png) = (dir.path().join("coarse.mcap"), dir.path().join("view.png"));
    let p = rrtrace(&[
        "plan",
        "--map",
        "maps/slot.toml",
        "--seed",
        "0",
        "--edge-check",
        "discrete",
        "--edge-resolution",
        "1.5",
        "--mcap",
        mcap.to_str().unwrap(),
    ]);
    assert_eq!(p.status.code(), Some(4), "{}", show(&p));
    let args = ["render", mcap.to_str().unwrap(), "--view", "4,3.5,6,6.5", "--layers", "world,path", "--out"];
    let out = rrtrace(&[&args[..], &[png.to_str().unwrap()]].concat());
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let pm = resvg::tiny_skia::Pixmap::decode_png(&std::fs::read(&png).unwrap()).unwrap();
    // 2 x 3 world units at 800 pixels across: 400 pixels a unit.
    let (margin, scale) = (24.0, 400.0);
    assert_eq!(pm.width(), 848);
    let px = |p: [f64; 2]| (margin + (p[0] - 4.0) * scale, margin + (6.5 - p[1]) * scale);
    let (x, y) = px([4.4, 5.0]);
    assert!(close(pixel(&pm, x, y), palette::OBSTACLE, 2), "the left wall at (4.4, 5)");
    let (x, y) = px([5.0, 4.2]);
    assert!(!close(pixel(&pm, x, y), palette::OBSTACLE, 30), "the slot is free");
    // The margins hold nothing of the world (the walls run past the view's sides).
    let (_, y) = px([4.4, 5.0]);
    assert_eq!(pixel(&pm, 4.0, y), [255, 255, 255], "outside the view is blank");
    // The recording's colliding segments, and a disc outline drawn at each first contact.
    let rec = read_mcap(&mcap).unwrap();
    let contacts: Vec<[f64; 2]> = rec
        .events
        .iter()
        .filter_map(|e| match e {
            Event::PathChecked(c) => Some(c.colliding.iter().filter_map(|k| k.contact).collect::<Vec<_>>()),
            _ => None,
        })
        .flatten()
        .filter(|c| c[0] > 4.0 && c[0] < 6.0 && c[1] > 3.5 && c[1] < 6.5)
        .collect();
    assert!(!contacts.is_empty(), "a colliding segment touches inside the view");
    let red = |c: [u8; 3]| close(c, palette::TUNNEL, 40);
    for c in &contacts {
        // The disc (radius 0.1, 40 px) is outlined around the contact's robot position.
        let (cx, cy) = px(*c);
        let ring = (0..32).any(|k| {
            let a = std::f64::consts::TAU * k as f64 / 32.0;
            red(pixel(&pm, cx + 40.0 * a.cos(), cy + 40.0 * a.sin()))
        });
        assert!(ring, "no footprint outline around the contact at {c:?}");
    }
}
