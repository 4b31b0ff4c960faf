//! `rrtrace html`: one self-contained page per recording, holding every event. (The page's
//! behaviour in a browser is tested by `tests/browser`, which CI runs in Chromium.)

use crate::common::{arg, golden_mcaps, root, rrtrace, show};
use base64::Engine;
use std::io::Read;

/// The page's description (its `rrtrace-meta` element).
fn page_meta(page: &str) -> serde_json::Value {
    let (_, rest) = page.split_once("id=\"rrtrace-meta\">").unwrap();
    let (meta, _) = rest.split_once("</script>").unwrap();
    serde_json::from_str(meta).unwrap()
}

/// The events a page holds (base64 of gzip of packed columns in its `rrtrace-events` element),
/// as the page's script reads them.
fn page_events(page: &str) -> Vec<serde_json::Value> {
    let (_, rest) = page.split_once("<script type=\"application/octet-stream\" id=\"rrtrace-events\">").unwrap();
    let (b64, _) = rest.split_once("</script>").unwrap();
    let gz = base64::engine::general_purpose::STANDARD.decode(b64.trim()).unwrap();
    let mut bytes = Vec::new();
    flate2::read::GzDecoder::new(&gz[..]).read_to_end(&mut bytes).unwrap();
    let columns = &page_meta(page)["columns"];
    assert_eq!(columns["format"], "rrtrace-page-columns-1");
    let dim = columns["dim"].as_u64().unwrap() as usize;
    rrtrace::html::columns::decode_events(&bytes, dim, columns["projected"].as_bool().unwrap()).unwrap()
}

/// Whether a page's event says what the recording's says: the same fields, integers equal, and
/// other numbers to the page's single precision (a millionth, 2^-20, of the value or of 1).
fn same_event(got: &serde_json::Value, want: &serde_json::Value) -> Result<(), String> {
    use serde_json::Value;
    match (got, want) {
        (Value::Object(g), Value::Object(w)) => {
            let keys =
                |m: &serde_json::Map<String, Value>| m.keys().filter(|k| *k != "_xy").cloned().collect::<Vec<_>>();
            if keys(g) != keys(w) {
                return Err(format!("fields {:?}, recorded {:?}", keys(g), keys(w)));
            }
            w.iter().try_for_each(|(k, v)| same_event(&g[k], v).map_err(|e| format!("{k}: {e}")))
        }
        (Value::Array(g), Value::Array(w)) if g.len() == w.len() => {
            g.iter().zip(w).enumerate().try_for_each(|(k, (g, w))| same_event(g, w).map_err(|e| format!("[{k}] {e}")))
        }
        (Value::Number(g), Value::Number(w)) if w.is_f64() || g.is_f64() => {
            let (g, w) = (g.as_f64().unwrap(), w.as_f64().unwrap());
            let ok = (g - w).abs() <= w.abs().max(1.0) / 1_048_576.0;
            ok.then_some(()).ok_or_else(|| format!("{g} for {w}"))
        }
        _ => (got == want).then_some(()).ok_or_else(|| format!("{got} for {want}")),
    }
}

#[test]
fn every_golden_recording_becomes_one_self_contained_page_with_all_its_events() {
    let dir = tempfile::tempdir().unwrap();
    let mut checked = 0;
    for path in golden_mcaps() {
        let page_path = dir.path().join("page.html");
        let out = rrtrace(&["html", &arg(&path), "--out", &arg(&page_path)]);
        assert!(out.status.success(), "{}", show(&out));
        let page = std::fs::read_to_string(&page_path).unwrap();
        // Nothing is loaded from anywhere: no addresses, no external scripts, styles or fonts.
        for needle in ["http://", "https://", " src=", "<link", "@import", "url("] {
            assert!(!page.contains(needle), "{}: contains {needle:?}", path.display());
        }
        let rec = rrtrace::read::read_mcap(&path).unwrap();
        let events = page_events(&page);
        assert_eq!(events.len(), rec.events.len(), "{}", path.display());
        for (k, (got, e)) in events.iter().zip(&rec.events).enumerate() {
            let want: serde_json::Value = serde_json::from_slice(&e.payload_json().unwrap()).unwrap();
            let mut got = got.clone();
            assert_eq!(
                got.as_object_mut().unwrap().remove("kind").unwrap(),
                e.kind().name(),
                "{}: event {k}",
                path.display()
            );
            if let Err(why) = same_event(&got, &want) {
                panic!("{}: event {k} ({}): {why}\npage:     {got}\nrecorded: {want}", path.display(), e.kind().name());
            }
        }
        checked += 1;
    }
    assert!(checked >= 10, "{checked} golden recordings");
}

#[test]
fn a_hostile_recording_cannot_put_markup_into_its_page() {
    let dir = tempfile::tempdir().unwrap();
    // A map whose text and name try to close the data element and open a script.
    let map = std::fs::read_to_string(root().join("maps/tutorial.toml")).unwrap().replace(
        "name = \"tutorial\"",
        "name = \"</script><script>alert(1)</script>\"\n# <!-- </script><img onerror=alert(2)>",
    );
    let header =
        serde_json::json!({"kind": "header", "planner": "evil</script>", "space": "point2", "map_source": map});
    let jsonl = dir.path().join("evil.jsonl");
    let lines = [
        header.to_string(),
        r#"{"kind":"run_started","iteration":0,"planner":"x","space":"point2","rng":"r","seed":1,"params":{"note":"</script><b>"},"start":[0.5,0.5],"goal":[9.5,9.5]}"#.to_string(),
        r#"{"kind":"node_added","iteration":0,"node":0,"parent":null,"state":[0.5,0.5],"cost":0.0}"#.to_string(),
        r#"{"kind":"finished","iteration":0,"outcome":"iteration_budget","nodes":1,"path":[],"path_length":null}"#.to_string(),
    ];
    std::fs::write(&jsonl, lines.join("\n") + "\n").unwrap();
    let mcap = dir.path().join("evil.mcap");
    let out = rrtrace(&["record", "--events", &arg(&jsonl), "--mcap", &arg(&mcap)]);
    assert!(out.status.success(), "{}", show(&out));
    let page_path = dir.path().join("evil.html");
    let out = rrtrace(&["html", &arg(&mcap), "--out", &arg(&page_path)]);
    assert!(out.status.success(), "{}", show(&out));
    let page = std::fs::read_to_string(&page_path).unwrap();
    let template_scripts = include_str!("../../crates/rrtrace-views/src/html/page.html").matches("</script>").count();
    assert_eq!(page.matches("</script>").count(), template_scripts, "a script element was closed early");
    assert_eq!(page.matches("<script").count(), template_scripts);
    assert!(!page.contains("<!-- </script>") && !page.contains("<img"));
    // The header still reads back whole.
    assert_eq!(page_meta(&page)["header"]["planner"], "evil</script>");
}

#[test]
fn a_truncated_recording_gives_a_page_of_what_was_recovered_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let page_path = dir.path().join("cut.html");
    let input = root().join("tests/cases/inputs/truncated.mcap");
    let out = rrtrace(&["html", &arg(&input), "--out", &arg(&page_path)]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    let events = page_events(&std::fs::read_to_string(&page_path).unwrap());
    // Every event recovered is in the page.
    assert!(show(&out).contains(&format!("{} events recovered", events.len())), "{}: {}", events.len(), show(&out));
    assert!(events.len() > 100, "{} events", events.len());
}
