//! The fuzz corpus (`fuzz/corpus/<target>/`, grown by `cargo fuzz`) and every input a fuzzer
//! ever crashed on (`fuzz/regressions/<target>/`) replay through the same target bodies on
//! stable, in the ordinary test run: none may panic.

use crate::common::{golden_mcaps, root};

fn replay(target: &str, f: fn(&[u8])) -> usize {
    let mut n = 0;
    for dir in ["fuzz/corpus", "fuzz/regressions"] {
        let Ok(entries) = std::fs::read_dir(root().join(dir).join(target)) else { continue };
        let mut files: Vec<_> = entries.map(|e| e.unwrap().path()).filter(|p| p.is_file()).collect();
        files.sort();
        for p in files {
            let data = std::fs::read(&p).unwrap();
            let outcome = std::panic::catch_unwind(|| f(&data));
            assert!(outcome.is_ok(), "{target}: {} panics", p.display());
            n += 1;
        }
    }
    n
}

#[test]
fn map_parse_corpus_replays() {
    assert!(replay("map_parse", rrtrace::fuzz_targets::map_parse) >= 10);
}

#[test]
fn mcap_events_corpus_replays() {
    assert!(replay("mcap_events", rrtrace::fuzz_targets::mcap_events) >= 10);
}

#[test]
fn replay_corpus_replays() {
    assert!(replay("replay", rrtrace::fuzz_targets::replay) >= 10);
}

/// The golden MCAP recordings, sorted.
#[test]
fn jsonl_events_corpus_replays() {
    assert!(replay("jsonl_events", rrtrace::fuzz_targets::jsonl_events) >= 10);
}

/// Writes the seed corpus of `jsonl_events`: each golden recording's stream cut after 60
/// lines, and the same with one line broken (a wrong type, an unknown field, a node that does
/// not exist, a cut object).
/// Run by hand: `cargo test --release --test integration make_jsonl_fuzz_seeds -- --ignored`.
#[test]
#[ignore = "writes the seed corpus into fuzz/corpus; run by hand"]
fn make_jsonl_fuzz_seeds() {
    let dir = root().join("fuzz/corpus/jsonl_events");
    std::fs::create_dir_all(&dir).unwrap();
    for p in &golden_mcaps() {
        let stem = p.file_stem().unwrap().to_string_lossy().into_owned();
        let rec = rrtrace::read::read_mcap(p).unwrap();
        let mut text = Vec::new();
        rrtrace::jsonl::write_header(&mut text, &rec.header).unwrap();
        for e in rec.events.iter().take(59) {
            rrtrace::jsonl::write_event(&mut text, e).unwrap();
        }
        let text = String::from_utf8(text).unwrap();
        std::fs::write(dir.join(format!("seed-{stem}.jsonl")), &text).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let broken = [
            ("type", lines[..30].join("\n") + "\n{\"kind\":\"sample\",\"iteration\":\"x\"}\n"),
            ("unknown", lines[..30].join("\n") + "\n{\"kind\":\"nearest\",\"iteration\":9,\"zz\":1}\n"),
            (
                "node",
                lines[..30].join("\n") + "\n{\"kind\":\"nearest\",\"iteration\":9,\"node\":999,\"distance\":1.0}\n",
            ),
            ("cut", text[..text.len() * 2 / 3].to_string()),
        ];
        for (what, t) in broken {
            std::fs::write(dir.join(format!("seed-{stem}-{what}.jsonl")), t).unwrap();
        }
    }
}

/// Writes the seed corpus: every bundled, reference and bad-input map for `map_parse`; for the
/// MCAP targets each golden recording's first 40 and 400 planner messages (uncompressed, CRCs
/// off, so a fuzzer's edits reach the decoders; without the derived scene and stats topics), a
/// compressed one as written, and every crafted file.
/// Run by hand: `cargo test --release --test integration make_fuzz_seeds -- --ignored`.
#[test]
#[ignore = "writes the seed corpus into fuzz/corpus; run by hand"]
fn make_fuzz_seeds() {
    use rrtrace::read::rewrite::{rewrite_mcap, RewriteOptions};
    let corpus = root().join("fuzz/corpus");
    let write = |target: &str, name: &str, data: &[u8]| {
        let dir = corpus.join(target);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(format!("seed-{name}")), data).unwrap();
    };
    for dir in ["maps", "tests/reference/maps", "tests/cases/inputs"] {
        for e in std::fs::read_dir(root().join(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                write("map_parse", &p.file_name().unwrap().to_string_lossy(), &std::fs::read(&p).unwrap());
            }
        }
    }
    for p in &golden_mcaps() {
        let stem = p.file_stem().unwrap().to_string_lossy().into_owned();
        let bytes = std::fs::read(p).unwrap();
        for n in [40, 400] {
            let opts = RewriteOptions { compress: false, crcs: false, max_messages: Some(n), strip: true };
            // Only the planner's own topics: the reader skips the derived scene and stats.
            let planner_only = |item: rrtrace::read::rewrite::Item<'_>| match item {
                rrtrace::read::rewrite::Item::Message { topic, .. } => {
                    topic.starts_with("/planner/") && topic != "/planner/stats"
                }
                _ => true,
            };
            let seed = rewrite_mcap(&bytes, opts, planner_only).unwrap();
            for target in ["mcap_events", "replay"] {
                write(target, &format!("{stem}-{n}.mcap"), &seed);
            }
        }
    }
    let small = rewrite_mcap(
        &std::fs::read(root().join("recordings/tutorial.mcap")).unwrap(),
        RewriteOptions { max_messages: Some(200), ..RewriteOptions::default() },
        |_| true,
    )
    .unwrap();
    write("mcap_events", "tutorial-zstd-200.mcap", &small);
    for e in std::fs::read_dir(root().join("tests/cases/inputs")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "mcap") {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            write("mcap_events", &name, &std::fs::read(&p).unwrap());
            write("replay", &name, &std::fs::read(&p).unwrap());
        }
    }
}
