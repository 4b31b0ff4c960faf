//! The bad-input matrix: one case file per row under `tests/cases/` (in the style of trycmd),
//! each naming the command, the exit code and what the message must say. The reference's table is
//! generated from the cases as they run; re-bless it (and the crafted recordings under
//! `tests/cases/inputs/`) with `RRTRACE_BLESS=1 cargo test --release --test integration cases`.

use crate::common::{blessing, root, rrtrace, show};
use rrtrace::read::rewrite::{rewrite_mcap, Item, RewriteOptions};
use std::path::Path;

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    /// The row's first column.
    what: String,
    /// Arguments; `{tmp}` is a fresh temporary directory.
    args: Vec<String>,
    /// Expected exit code.
    status: i32,
    /// Strings the combined stderr (and stdout) must contain.
    says: Vec<String>,
}

/// Sets a JSON field of a message payload.
fn set(data: &mut Vec<u8>, field: &str, value: serde_json::Value) {
    let mut j: serde_json::Value = serde_json::from_slice(data).unwrap();
    j[field] = value;
    *data = serde_json::to_vec(&j).unwrap();
}

/// Every crafted recording: its file name and how it is made from the base recording (a short
/// RRT run on the tutorial map). Each breaks exactly one rule.
fn crafted(base: &[u8]) -> Vec<(&'static str, Vec<u8>)> {
    let edit = |f: &mut dyn FnMut(Item<'_>) -> bool| rewrite_mcap(base, RewriteOptions::default(), f).unwrap();
    let on = |topic: &'static str, seq: u32, field: &'static str, value: serde_json::Value| {
        edit(&mut |item| {
            if let Item::Message { topic: t, sequence, data } = item {
                if t == topic && sequence == seq {
                    set(data, field, value.clone());
                }
            }
            true
        })
    };
    let mut out = vec![
        ("node_id_4e9.mcap", on("/planner/node_added", 6, "node", 4_000_000_000u32.into())),
        ("parent_missing.mcap", on("/planner/node_added", 6, "parent", 999.into())),
        ("nearest_missing.mcap", on("/planner/nearest", 9, "node", 77_777.into())),
        ("state_3d.mcap", on("/planner/sample", 4, "state", serde_json::json!([1.0, 2.0, 3.0]))),
        ("iteration_ahead.mcap", on("/planner/sample", 4, "iteration", 1_000_000_000_000_000u64.into())),
        ("finished_nodes.mcap", on("/planner/finished", 1, "nodes", 123_456.into())),
        ("long_name.mcap", on("/planner/run_started", 1, "planner", "x".repeat(10_000).into())),
    ];
    out.push((
        "node_missing.mcap",
        edit(&mut |item| !matches!(item, Item::Message { topic: "/planner/node_added", sequence: 3, .. })),
    ));
    out.push((
        "bad_json.mcap",
        edit(&mut |item| {
            if let Item::Message { topic: "/planner/steer", sequence: 2, data } = item {
                *data = b"{\"iteration\": 2, \"from\": ".to_vec();
            }
            true
        }),
    ));
    out.push((
        "embedded_map_broken.mcap",
        edit(&mut |item| {
            if let Item::Metadata { name: "rrtrace", entries } = item {
                let mut h: serde_json::Value = serde_json::from_str(&entries["header"]).unwrap();
                h["map_source"] = "name = \"broken\"\nbounds = { min = [0.0, 0.0], max = [1.0, 1.0] }\n".into();
                entries.insert("header".into(), h.to_string());
            }
            true
        }),
    ));
    out.push((
        "format_version_6.mcap",
        edit(&mut |item| {
            if let Item::Metadata { name: "rrtrace", entries } = item {
                entries.insert("format_version".into(), "6".into());
            }
            true
        }),
    ));
    // A zstd bomb: `finished.path` as 4 million [0, 0] waypoints, 24 MB of JSON that
    // compresses to a few kilobytes.
    out.push((
        "zstd_bomb.mcap",
        edit(&mut |item| {
            if let Item::Message { topic: "/planner/finished", data, .. } = item {
                let mut bomb = b"{\"iteration\":30,\"outcome\":\"iteration_budget\",\"nodes\":1,\"path\":[".to_vec();
                for k in 0..4_000_000 {
                    bomb.extend_from_slice(if k == 0 { b"[0,0]" } else { b",[0,0]" });
                }
                bomb.extend_from_slice(b"],\"path_length\":null}");
                *data = bomb;
            }
            true
        }),
    ));
    // A protobuf message whose `from` (a varint) arrives as a double.
    let proto = base_recording_encoded("protobuf");
    out.push((
        "bad_protobuf.mcap",
        rewrite_mcap(&proto, RewriteOptions::default(), &mut |item: Item<'_>| {
            if let Item::Message { topic: "/planner/steer", sequence: 2, data } = item {
                let mut bad = vec![0x08, 0x02, 0x11];
                bad.extend_from_slice(&1.0f64.to_le_bytes());
                *data = bad;
            }
            true
        })
        .unwrap(),
    ));
    // The default layout: a node id out of order inside a batch of events.
    let batched = base_recording_laid_out("json", "batched");
    out.push((
        "batch_node_id_4e9.mcap",
        rewrite_mcap(&batched, RewriteOptions::default(), &mut |item: Item<'_>| {
            if let Item::Message { topic: "/planner/events", data, .. } = item {
                let mut j: serde_json::Value = serde_json::from_slice(data).unwrap();
                for e in j["events"].as_array_mut().unwrap() {
                    if e.get("node_added").is_some_and(|n| n["node"] == 6) {
                        e["node_added"]["node"] = 4_000_000_000u32.into();
                    }
                }
                *data = serde_json::to_vec(&j).unwrap();
            }
            true
        })
        .unwrap(),
    ));
    out.push(("truncated.mcap", base[..base.len() / 2].to_vec()));
    let mut flipped = base.to_vec();
    let mid = flipped.len() / 4;
    flipped[mid] ^= 0x40;
    out.push(("bit_flipped.mcap", flipped));
    // The first chunk record claims to be a terabyte long.
    let mut huge = base.to_vec();
    let mut at = 8;
    while huge[at] != 0x06 {
        at += 9 + u64::from_le_bytes(huge[at + 1..at + 9].try_into().unwrap()) as usize;
    }
    huge[at + 1..at + 9].copy_from_slice(&(1u64 << 40).to_le_bytes());
    out.push(("chunk_length_1tb.mcap", huge));
    out.push(("empty.mcap", Vec::new()));
    out.push(("not_mcap.mcap", b"name = \"a map, not a recording\"\n".to_vec()));
    out
}

/// The base recording, made fresh (MCAP bytes are a function of the inputs), with JSON
/// messages, one topic per event kind, so that the cases can edit single fields.
fn base_recording() -> Vec<u8> {
    base_recording_encoded("json")
}

/// The base recording with messages in `encoding`, one topic per kind.
fn base_recording_encoded(encoding: &str) -> Vec<u8> {
    base_recording_laid_out(encoding, "per-kind")
}

/// The base recording with messages in `encoding`, events laid out as `layout` says.
fn base_recording_laid_out(encoding: &str, layout: &str) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("base.mcap");
    let out = rrtrace(&[
        "plan",
        "--map",
        "maps/tutorial.toml",
        "--seed",
        "0",
        "--max-iter",
        "30",
        "--mcap-encoding",
        encoding,
        "--mcap-layout",
        layout,
        "--mcap",
        p.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(3), "{}", show(&out));
    std::fs::read(p).unwrap()
}

#[test]
fn crafted_recordings_are_up_to_date() {
    let inputs = root().join("tests/cases/inputs");
    for (name, bytes) in crafted(&base_recording()) {
        let path = inputs.join(name);
        if blessing() {
            std::fs::write(&path, &bytes).unwrap();
        } else {
            let committed = std::fs::read(&path).unwrap_or_default();
            assert!(committed == bytes, "{name} is stale: re-bless with RRTRACE_BLESS=1");
        }
    }
}

fn load_cases() -> Vec<(String, Case)> {
    let mut files: Vec<_> = std::fs::read_dir(root().join("tests/cases"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
        .iter()
        .map(|p| {
            let case: Case =
                toml::from_str(&std::fs::read_to_string(p).unwrap()).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            (p.file_name().unwrap().to_string_lossy().into_owned(), case)
        })
        .collect()
}

/// The first line of the error output (what a user reads first), with the temp dir named `{tmp}`.
fn first_error_line(text: &str, tmp: &Path) -> String {
    let line = text
        .lines()
        .find(|l| l.starts_with("error") || l.starts_with("warning"))
        .or_else(|| text.lines().find(|l| !l.trim().is_empty()))
        .unwrap_or("");
    line.replace(&tmp.display().to_string(), "{tmp}").replace('|', "\\|")
}

#[test]
fn bad_input_matrix() {
    let cases = load_cases();
    assert!(cases.len() >= 30, "the matrix has {} rows; at least 30", cases.len());
    let mut table =
        String::from("| # | input | command | exit | message (first line) |\n| --- | --- | --- | --- | --- |\n");
    let mut failures = Vec::new();
    for (k, (file, case)) in cases.iter().enumerate() {
        let tmp = tempfile::tempdir().unwrap();
        let args: Vec<String> =
            case.args.iter().map(|a| a.replace("{tmp}", &tmp.path().display().to_string())).collect();
        let out = rrtrace(&args.iter().map(String::as_str).collect::<Vec<_>>());
        let text = format!("{}{}", String::from_utf8_lossy(&out.stderr), String::from_utf8_lossy(&out.stdout));
        if out.status.code() != Some(case.status) {
            failures.push(format!("{file}: exit {:?}, expected {}\n{}", out.status.code(), case.status, show(&out)));
        }
        for s in &case.says {
            let s = s.replace("{tmp}", &tmp.path().display().to_string());
            if !text.contains(s.as_str()) {
                failures.push(format!("{file}: output lacks {s:?}\n{}", show(&out)));
            }
        }
        table.push_str(&format!(
            "| {} | {} | `rrtrace {}` | {} | `{}` |\n",
            k + 1,
            case.what,
            case.args.join(" "),
            case.status,
            first_error_line(&text, tmp.path())
        ));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    check_reference_section("bad-input-matrix", &table);
}

/// Checks that docs/reference.md's section between `<!-- NAME:start -->` and
/// `<!-- NAME:end -->` is `text` (with `RRTRACE_BLESS=1`, writes it there).
pub fn check_reference_section(name: &str, text: &str) {
    check_section(&root().join("docs/reference.md"), name, text)
}

/// Checks that the section of `path` between `<!-- NAME:start -->` and `<!-- NAME:end -->` is
/// `text` (with `RRTRACE_BLESS=1`, writes it there).
pub fn check_section(path: &std::path::Path, name: &str, text: &str) {
    let doc = std::fs::read_to_string(path).unwrap();
    let file = path.file_name().unwrap().to_string_lossy();
    let (start, end) = (format!("<!-- {name}:start -->\n"), format!("<!-- {name}:end -->"));
    let a = doc.find(&start).unwrap_or_else(|| panic!("{file} has the {name} markers"));
    let b = doc.find(&end).unwrap();
    let current = &doc[a + start.len()..b];
    if blessing() {
        let updated = format!("{}{text}{}", &doc[..a + start.len()], &doc[b..]);
        std::fs::write(path, updated).unwrap();
    } else {
        assert_eq!(current, text, "{file}'s {name} section is stale: re-bless with RRTRACE_BLESS=1");
    }
}
