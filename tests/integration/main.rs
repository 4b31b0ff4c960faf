//! Integration tests, one binary: the CLI, golden recordings, decoded-event invariants,
//! bad input and the Foxglove schemas.
//!
//! Re-bless the golden recordings with `RRTRACE_BLESS=1 cargo test --release --test integration golden`.

// Tests may unwrap: a panic is the failure report.
#![allow(clippy::unwrap_used)]

mod bad_input;
mod budgets;
mod car;
mod cases;
mod common;
mod compare;
mod debugger;
mod encoding;
mod family;
mod format_doc;
mod foxglove;
mod fuzz_corpus;
mod golden;
mod grid;
mod hostile;
mod html;
mod interrupt;
mod invariants;
mod lazy;
mod ompl;
mod pictures;
mod real_maps;
mod record;
mod reference;
mod replan;
mod robots;
mod samplers;
mod spec;
mod timing;
mod trust;
