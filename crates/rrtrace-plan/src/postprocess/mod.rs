//! Path post-processing. "Always post-process an RRT path": random shortcutting first.

mod shortcut;
pub mod timing;

pub use shortcut::{shortcut, shortcut_seed_for};
