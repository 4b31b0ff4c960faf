//! Stopping a run from outside: Ctrl-C, SIGTERM, or a library caller.
//!
//! Every planner checks [`requested`] once per iteration (one relaxed atomic load) and, when
//! set, ends the run as [`OutcomeKind::Interrupted`](crate::event::OutcomeKind::Interrupted):
//! its `finished` event is recorded and the files are completed as for any other outcome. The
//! `rrtrace` binary sets the flag from its SIGINT/SIGTERM handler; a library user may call
//! [`request`] from theirs.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Asks every running planner in this process to stop at its next iteration.
pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Whether a stop has been requested.
#[inline(always)]
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// Clears the request (for a process that goes on planning after an interrupted run).
pub fn clear() {
    REQUESTED.store(false, Ordering::SeqCst);
}
