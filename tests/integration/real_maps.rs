//! Real maps: ROS map_server and MovingAI files, `--start`/`--goal`, and `rrtrace scen`.

use crate::common::{plan_into, root, rrtrace, show};
use rrtrace::map::{Endpoints, Map};

fn endpoints(start: [f64; 2], goal: [f64; 2]) -> Endpoints {
    Endpoints { start: Some(start.to_vec()), goal: Some(goal.to_vec()) }
}

/// The map a recording embeds.
fn embedded(mcap: &std::path::Path) -> Map {
    let rec = rrtrace::read::read_mcap(mcap).unwrap();
    Map::parse(&rec.header.map_source, "embedded").unwrap()
}

const WAREHOUSE_START: [f64; 2] = [-0.5, 5.0];
const WAREHOUSE_GOAL: [f64; 2] = [7.75, 1.5];

#[test]
fn ros_map_reads_the_same_from_pgm_and_png_by_map_servers_rules() {
    let e = endpoints(WAREHOUSE_START, WAREHOUSE_GOAL);
    let pgm = Map::load_with(root().join("maps/real/warehouse.yaml"), &e).unwrap();
    let png = Map::load_with(root().join("maps/real/warehouse_png.yaml"), &e).unwrap();
    let (g, h) = (pgm.grid.as_ref().unwrap(), png.grid.as_ref().unwrap());
    assert_eq!(g.blocked, h.blocked, "the PGM and the PNG of one picture give one grid");
    // map_server's quirk, kept: in trinary mode the alpha channel is averaged in with the grey,
    // so the PNG's grey (unknown) store room, (205 + 255) / 2, reads as free.
    let tmp = tempfile::tempdir().unwrap();
    std::fs::copy(root().join("maps/real/warehouse.png"), tmp.path().join("warehouse.png")).unwrap();
    let yaml = std::fs::read_to_string(root().join("maps/real/warehouse_png.yaml")).unwrap();
    std::fs::write(tmp.path().join("trinary.yaml"), yaml.replace("mode: scale", "mode: trinary")).unwrap();
    let trinary = Map::load_with(tmp.path().join("trinary.yaml"), &e).unwrap();
    let t = trinary.grid.as_ref().unwrap();
    assert!(g.is_blocked(170, 119 - 20) && !t.is_blocked(170, 119 - 20));
    assert_eq!((g.cols, g.rows, g.resolution, g.origin), (200, 120, 0.05, [-1.0, -0.5]));
    assert_eq!(pgm.bounds.min, [-1.0, -0.5]);
    assert!((pgm.bounds.max[0] - 9.0).abs() < 1e-12 && (pgm.bounds.max[1] - 5.5).abs() < 1e-12);
    // Independently of the importer: the PGM's pixels (header is 4 lines), free iff
    // (255 - v) / 255 < free_thresh, the image's first row the map's top.
    let bytes = std::fs::read(root().join("maps/real/warehouse.pgm")).unwrap();
    let mut newlines = 0;
    let start = bytes.iter().position(|b| {
        newlines += usize::from(*b == b'\n');
        newlines == 4
    });
    let pixels = &bytes[start.unwrap() + 1..];
    assert_eq!(pixels.len(), 200 * 120);
    for (k, v) in pixels.iter().enumerate() {
        let (x, y) = (k % 200, k / 200);
        let free = (255.0 - *v as f64) / 255.0 < 0.196;
        assert_eq!(g.is_blocked(x, 119 - y), !free, "pixel ({x}, {y}) = {v}");
    }
    // The grey store room (unknown) is blocked; the doorway is free; every blocked cell is
    // covered by exactly one rectangle obstacle.
    assert!(g.is_blocked(170, 119 - 20));
    assert!(!g.is_blocked(151, 119 - 78));
    for (x, y) in [(170, 99), (151, 41), (30, 60), (0, 0), (100, 60)] {
        let c = g.centre(x, y);
        let n = pgm.obstacles.iter().filter(|o| o.contains_point(c)).count();
        assert_eq!(n, usize::from(g.is_blocked(x, y)), "cell ({x}, {y})");
    }
}

#[test]
fn imported_maps_plan_record_and_verify() {
    let tmp = tempfile::tempdir().unwrap();
    let cases: [(&str, &str, [&str; 4], &[&str]); 3] = [
        (
            "warehouse",
            "maps/real/warehouse.yaml",
            ["--start", "-0.5,5.0", "--goal", "7.75,1.5"],
            &["--max-iter", "20000"],
        ),
        (
            "maze_rrt",
            "maps/real/maze.map",
            ["--start", "1.5,62.5", "--goal", "60.5,1.5"],
            &["--max-iter", "40000", "--step", "2"],
        ),
        ("maze_astar", "maps/real/maze.map", ["--start", "1.5,62.5", "--goal", "60.5,1.5"], &["--planner", "astar"]),
    ];
    for (name, map, ends, extra) in cases {
        let mut args: Vec<&str> = ends.to_vec();
        args.extend_from_slice(extra);
        let (out, mcap, rrd) = plan_into(tmp.path(), name, map, &args);
        assert_eq!(out.status.code(), Some(0), "{name}: {}", show(&out));
        assert!(rrd.exists());
        let v = rrtrace(&["verify", mcap.to_str().unwrap()]);
        assert_eq!(v.status.code(), Some(0), "{name}: {}", show(&v));
        // The recording embeds the imported grid as map text, with the endpoints given.
        let map = embedded(&mcap);
        assert!(map.grid.is_some(), "{name}");
        let coords = |s: &str| s.split(',').map(|c| c.parse::<f64>().unwrap()).collect::<Vec<_>>();
        assert_eq!((map.start.clone(), map.goal.clone()), (coords(ends[1]), coords(ends[3])), "{name}");
        let inspect = rrtrace(&["inspect", mcap.to_str().unwrap()]);
        assert!(String::from_utf8_lossy(&inspect.stdout).contains("--start"), "{}", show(&inspect));
    }
}

#[test]
fn start_and_goal_override_a_toml_map_and_replay() {
    let tmp = tempfile::tempdir().unwrap();
    let (out, mcap, _) =
        plan_into(tmp.path(), "moved", "maps/tutorial.toml", &["--start", "1,9", "--goal", "9,1", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["path"][0], serde_json::json!([1.0, 9.0]));
    let v = rrtrace(&["verify", mcap.to_str().unwrap()]);
    assert_eq!(v.status.code(), Some(0), "{}", show(&v));
    // Everything but the endpoints is the map's own text.
    let map = embedded(&mcap);
    let original = std::fs::read_to_string(root().join("maps/tutorial.toml")).unwrap();
    assert_eq!(
        map.source,
        original.replace("start = [0.5, 0.5]", "start = [1.0, 9.0]").replace("goal = [9.5, 9.5]", "goal = [9.0, 1.0]")
    );
}

/// Grid A* on the bundled MovingAI scenario reaches every goal with exactly the optimal
/// length, which `maps/real/make_maps.py` computed with its own Dijkstra.
#[test]
fn scen_grid_astar_lengths_equal_the_optimal_ones() {
    let out = rrtrace(&["scen", "maps/real/maze.map.scen", "--planners", "astar,rrt", "--max-iter", "20000", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    let rows: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let scen = std::fs::read_to_string(root().join("maps/real/maze.map.scen")).unwrap();
    assert_eq!(rows.len(), scen.lines().count() - 1, "one row a problem");
    let mut rrt_solved = 0;
    for row in &rows {
        let astar = &row["results"]["astar"];
        let optimal = row["optimal"].as_f64().unwrap();
        let length = astar["length"].as_f64().unwrap();
        assert!((length - optimal).abs() < 1e-7 * optimal, "{row}");
        assert_eq!(astar["equal"], true, "{row}");
        let rrt = &row["results"]["rrt"];
        if rrt["solved"] == true {
            rrt_solved += 1;
            // Any-angle within the goal tolerance can beat the octile optimum only by a little.
            assert!(rrt["length"].as_f64().unwrap() >= optimal * 0.9 - 1.0, "{row}");
        }
    }
    assert!(rrt_solved >= rows.len() / 2, "RRT solved {rrt_solved} of {}", rows.len());
    // The reference quotes the table's summary lines.
    let out = rrtrace(&["scen", "maps/real/maze.map.scen", "--max-iter", "20000"]);
    let text = String::from_utf8(out.stdout).unwrap();
    let summary: Vec<&str> = text.lines().filter(|l| l.contains(": solved ")).collect();
    assert_eq!(summary.len(), 2, "{text}");
    crate::cases::check_reference_section("scen-summary", &format!("```text\n{}\n```\n", summary.join("\n")));
}

/// A 10^6-cell MovingAI map: grid A* on its cells matches a Dijkstra over the same text, and
/// RRT plans on it (the cells are merged into rectangles in the broad phase).
#[test]
fn million_cell_map_grid_astar_is_optimal_and_rrt_plans() {
    let (w, h) = (1000usize, 1000usize);
    let mut cells = vec![b'.'; w * h];
    let mut state = 12345u64;
    let mut next = |n: usize| {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((state >> 33) as usize) % n
    };
    for _ in 0..2500 {
        let (x, y, a, b) = (next(w), next(h), 2 + next(28), 2 + next(6));
        let (a, b) = if next(2) == 0 { (a, b) } else { (b, a) };
        for yy in y..(y + b).min(h) {
            for xx in x..(x + a).min(w) {
                cells[yy * w + xx] = b'@';
            }
        }
    }
    for (cx, cy) in [(5usize, 5usize), (994, 994)] {
        for y in cy - 5..=cy + 5 {
            for x in cx - 5..=cx + 5 {
                cells[y * w + x] = b'.';
            }
        }
    }
    let mut text = format!("type octile\nheight {h}\nwidth {w}\nmap\n").into_bytes();
    for row in cells.chunks(w) {
        text.extend_from_slice(row);
        text.push(b'\n');
    }
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("big.map");
    std::fs::write(&path, &text).unwrap();
    // Dijkstra with MovingAI's rules over the text (row 0 at the top).
    let free = |x: isize, y: isize| {
        x >= 0 && y >= 0 && x < w as isize && y < h as isize && cells[y as usize * w + x as usize] == b'.'
    };
    let (s, t) = ((5isize, 5isize), (994isize, 994isize));
    let mut dist = vec![f64::INFINITY; w * h];
    let mut heap = std::collections::BinaryHeap::new();
    dist[s.1 as usize * w + s.0 as usize] = 0.0;
    heap.push((std::cmp::Reverse(0u64), s));
    while let Some((std::cmp::Reverse(d), (x, y))) = heap.pop() {
        let d = f64::from_bits(d);
        if d > dist[y as usize * w + x as usize] {
            continue;
        }
        for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)] {
            let (nx, ny) = (x + dx, y + dy);
            if !free(nx, ny) || (dx != 0 && dy != 0 && !(free(x + dx, y) && free(x, y + dy))) {
                continue;
            }
            let nd = d + if dx != 0 && dy != 0 { std::f64::consts::SQRT_2 } else { 1.0 };
            if nd < dist[ny as usize * w + nx as usize] {
                dist[ny as usize * w + nx as usize] = nd;
                // Non-negative floats order as their bits.
                heap.push((std::cmp::Reverse(nd.to_bits()), (nx, ny)));
            }
        }
    }
    let optimal = dist[t.1 as usize * w + t.0 as usize];
    assert!(optimal.is_finite());
    let start = "5.5,994.5"; // cell (5, 5): world (5.5, 1000 - 5 - 0.5)
    let goal = "994.5,5.5";
    let p = path.to_str().unwrap();
    let out = rrtrace(&[
        "plan",
        "--map",
        p,
        "--start",
        start,
        "--goal",
        goal,
        "--planner",
        "astar",
        "--shortcut",
        "0",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let length = json["path_length"].as_f64().unwrap();
    assert!((length - optimal).abs() < 1e-9 * optimal, "A* {length} against Dijkstra {optimal}");
    let out = rrtrace(&[
        "plan",
        "--map",
        p,
        "--start",
        start,
        "--goal",
        goal,
        "--step",
        "5",
        "--max-iter",
        "200000",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
}
