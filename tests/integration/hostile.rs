//! Hostile recordings, generated: random byte flips, truncations and field edits of a real
//! recording never panic any reader path (the reader, the replay pictures start from, drawing).

use crate::common::root;
use proptest::prelude::*;
use rrtrace::read::rewrite::{rewrite_mcap, Item, RewriteOptions};

/// A short recording of every planner family member, with CRCs off so that edits reach the
/// decoders (with CRCs on, almost every flip stops at the checksum).
fn bases() -> &'static [Vec<u8>] {
    static BASES: std::sync::OnceLock<Vec<Vec<u8>>> = std::sync::OnceLock::new();
    BASES.get_or_init(|| {
        ["tutorial", "tutorial_rrt_star", "tutorial_prm", "tutorial_astar", "tutorial_rrt_connect"]
            .iter()
            .map(|name| {
                let bytes = std::fs::read(root().join(format!("recordings/{name}.mcap"))).unwrap();
                let opts = RewriteOptions { compress: false, crcs: false, max_messages: Some(400), strip: true };
                rewrite_mcap(&bytes, opts, |_| true).unwrap()
            })
            .collect()
    })
}

fn json_value() -> impl Strategy<Value = serde_json::Value> {
    prop_oneof![
        any::<u64>().prop_map(serde_json::Value::from),
        any::<i64>().prop_map(serde_json::Value::from),
        any::<f64>().prop_map(serde_json::Value::from),
        Just(serde_json::json!(u32::MAX)),
        Just(serde_json::json!([])),
        Just(serde_json::json!([1e300, -1e300])),
        Just(serde_json::json!([0.0, 0.0, 0.0])),
        Just(serde_json::json!(null)),
        "[a-z]{0,12}".prop_map(serde_json::Value::from),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn byte_flips_never_panic(base in 0usize..5, flips in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8)) {
        let mut bytes = bases()[base].clone();
        for (at, mask) in flips {
            let i = at.index(bytes.len());
            bytes[i] ^= mask.max(1);
        }
        rrtrace::fuzz_targets::replay(&bytes);
    }

    #[test]
    fn truncations_never_panic(base in 0usize..5, cut in any::<prop::sample::Index>()) {
        let bytes = &bases()[base];
        rrtrace::fuzz_targets::replay(&bytes[..cut.index(bytes.len())]);
    }

    #[test]
    fn field_edits_never_panic(base in 0usize..5, which in 0usize..400, field in 0usize..8, value in json_value()) {
        let mut seen = 0;
        let edited = rewrite_mcap(&bases()[base], RewriteOptions { compress: false, crcs: false, max_messages: None, strip: true }, |item| {
            if let Item::Message { data, .. } = item {
                seen += 1;
                if seen == which {
                    if let Ok(serde_json::Value::Object(mut m)) = serde_json::from_slice::<serde_json::Value>(data) {
                        let keys: Vec<String> = m.keys().cloned().collect();
                        if !keys.is_empty() {
                            m.insert(keys[field % keys.len()].clone(), value.clone());
                            *data = serde_json::to_vec(&m).unwrap();
                        }
                    }
                }
            }
            true
        }).unwrap();
        rrtrace::fuzz_targets::replay(&edited);
        rrtrace::fuzz_targets::mcap_events(&edited);
    }
}

/// What the fuzzers found: a record whose string length claims gigabytes (the mcap crate
/// reserved it before reading), kept under `fuzz/regressions/`. Each is now a clear error.
#[test]
fn fuzz_regressions_are_reported_not_allocated() {
    for target in ["mcap_events", "replay"] {
        for e in std::fs::read_dir(root().join("fuzz/regressions").join(target)).unwrap() {
            let p = e.unwrap().path();
            let data = std::fs::read(&p).unwrap();
            let err = match rrtrace::read::McapEvents::from_reader(Box::new(std::io::Cursor::new(data)), "f".into()) {
                Err(e) => e.to_string(),
                Ok(mut r) => {
                    let _ = r.by_ref().count();
                    r.finish().map_or_else(|e| e.to_string(), |_| String::new())
                }
            };
            assert!(!err.is_empty(), "{}: read without error", p.display());
        }
    }
}
