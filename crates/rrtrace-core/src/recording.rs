//! What a recording carries about its run: everything needed to reproduce it.

use serde::{Deserialize, Serialize};

/// The rrtrace version that wrote a file.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The inputs of a run, embedded in every recording (MCAP metadata `rrtrace` and attachment
/// `run.json`), so the file alone reproduces the run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RunHeader {
    /// rrtrace version that wrote the file.
    pub rrtrace_version: String,
    /// Event schema version ([`crate::event::FORMAT_VERSION`]).
    pub format_version: u32,
    /// Planner name.
    pub planner: String,
    /// State space name.
    pub space: String,
    /// The configuration space: dimension, coordinate names, which coordinates wrap (format 2;
    /// absent in format 1, whose space is always `point2`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub space_info: Option<crate::space::SpaceInfo>,
    /// Random source name.
    pub rng: String,
    /// The seed.
    pub seed: u64,
    /// Full planner parameters.
    pub params: serde_json::Value,
    /// The map's `name`.
    pub map_name: String,
    /// FNV-1a 64 hash of the map text, hex.
    pub map_hash: String,
    /// The map file's text, verbatim.
    pub map_source: String,
    /// The command line that produced the file (empty for library use).
    pub command_line: Vec<String>,
}

impl RunHeader {
    /// The header of a run of `planner` on `map` in `space` from `seed`: what a planner
    /// outside this crate records (see [`crate::recorder::Recorder`]). `params` starts empty
    /// and `rng` as `"external"`; set them, and `command_line`, on the result.
    pub fn new(planner: &str, map: &crate::map::Map, space: crate::space::SpaceInfo, seed: u64) -> RunHeader {
        RunHeader {
            rrtrace_version: VERSION.to_string(),
            format_version: crate::event::FORMAT_VERSION,
            planner: planner.to_string(),
            space: space.name.clone(),
            space_info: Some(space),
            rng: "external".to_string(),
            seed,
            params: serde_json::Value::Object(Default::default()),
            map_name: map.name.clone(),
            map_hash: fnv1a_hex(map.source.as_bytes()),
            map_source: map.source.clone(),
            command_line: Vec::new(),
        }
    }

    /// A stable id for the run derived from its inputs (not the command line or version),
    /// used as the Rerun recording id.
    pub fn run_id(&self) -> String {
        let params = serde_json::to_string(&self.params).unwrap_or_default();
        let key =
            format!("{}\n{}\n{}\n{}\n{}\n{}", self.planner, self.space, self.rng, self.seed, params, self.map_source);
        format!("rrtrace-{}-{}", self.map_name, fnv1a_hex(key.as_bytes()))
    }
}

/// FNV-1a 64-bit hash as 16 hex digits (stable across machines and versions).
pub fn fnv1a_hex(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}
