//! Helpers shared by the integration tests.

use rrtrace::event::Event;
use std::path::{Path, PathBuf};
use std::process::Output;

/// The crate root (tests run with it as the working directory).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Whether this run re-blesses golden files: `RRTRACE_BLESS=1` and no other value (so
/// `RRTRACE_BLESS=0` or an empty value compares, as a reader of the command expects).
pub fn blessing() -> bool {
    std::env::var("RRTRACE_BLESS").is_ok_and(|v| v == "1")
}

/// Runs the `rrtrace` binary with `args` from the crate root.
pub fn rrtrace(args: &[&str]) -> Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_rrtrace"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("the rrtrace binary runs")
}

/// Runs `rrtrace plan` on `map` with extra args, writing `NAME.mcap` and `NAME.rrd` into `dir`.
pub fn plan_into(dir: &Path, name: &str, map: &str, extra: &[&str]) -> (Output, PathBuf, PathBuf) {
    let mcap = dir.join(format!("{name}.mcap"));
    let rrd = dir.join(format!("{name}.rrd"));
    let (m, r) = (mcap.display().to_string(), rrd.display().to_string());
    let mut args = vec!["plan", "--map", map];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--mcap", &m, "--rrd", &r]);
    let out = rrtrace(&args);
    (out, mcap, rrd)
}

/// Stdout and stderr as text, for assertion messages.
pub fn show(out: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// The first position where two event streams differ, with a little context, or `None`.
pub fn first_divergence(a: &[Event<Vec<f64>>], b: &[Event<Vec<f64>>]) -> Option<String> {
    let n = a.len().max(b.len());
    (0..n).find(|&i| a.get(i) != b.get(i)).map(|i| {
        let from = i.saturating_sub(2);
        let mut s = format!("first divergence at event {i} (of {} vs {}):\n", a.len(), b.len());
        for k in from..(i + 3).min(n) {
            let mark = if k == i { ">>" } else { "  " };
            s.push_str(&format!("{mark} {k}: expected {:?}\n{mark} {k}:   actual {:?}\n", a.get(k), b.get(k)));
        }
        s
    })
}

/// Every golden recording (`recordings/*.mcap`), sorted.
pub fn golden_mcaps() -> Vec<PathBuf> {
    let mut recordings: Vec<_> = std::fs::read_dir(root().join("recordings"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
        .collect();
    recordings.sort();
    recordings
}

/// A path as a command-line argument.
pub fn arg(p: &Path) -> String {
    p.display().to_string()
}
