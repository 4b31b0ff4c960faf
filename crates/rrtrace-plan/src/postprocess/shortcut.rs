//! The tutorial's random shortcutting: pick two waypoints, and if the straight motion
//! between them is free, drop everything in between.

use crate::collision::MotionChecker;
use crate::event::{Event, ShortcutAttempt, ShortcutFinished, ShortcutOutcome};
use crate::planner::recording_on;
use crate::rng::PlannerRng;
use crate::sink::EventSink;
use crate::space::StateSpace;

/// The shortcut seed used in chacha mode when none is given: derived from the run seed
/// (a fixed odd constant added, so it is never the run's own stream).
pub fn shortcut_seed_for(run_seed: u64) -> u64 {
    run_seed.wrapping_add(0x9e37_79b9_7f4a_7c15)
}

/// Shortcuts `path` with `tries` random attempts drawn from `rng`, exactly as the tutorial's
/// `shortcut(path, tries, seed)`: `i, j = sorted(rng.sample(range(len(path)), 2))`, and the
/// cut is made when `j - i > 1` and the motion `path[i]`–`path[j]` is free. Every attempt is
/// recorded; `iteration` is the planner's final iteration (the events' place in the run).
pub fn shortcut<Sp, Mc, R, S>(
    space: &Sp,
    checker: &Mc,
    path: &[Sp::State],
    tries: u32,
    rng: &mut R,
    iteration: u64,
    sink: &mut S,
) -> Vec<Sp::State>
where
    Sp: StateSpace,
    Mc: MotionChecker<Sp::State>,
    R: PlannerRng + ?Sized,
    S: EventSink<Sp::State>,
{
    let mut path = path.to_vec();
    let mut accepted = 0u32;
    let mut made = 0u32;
    if path.len() >= 2 {
        for attempt in 1..=tries {
            // Not the interrupt flag: shortcutting is a few hundred cheap attempts, and an
            // interrupted run's best path is still worth shortening. Only a sink that can no
            // longer record (or a reader that stopped listening) ends it early.
            if sink.stop_requested() {
                break;
            }
            made = attempt;
            let (a, b) = rng.sample_two(path.len() as u64);
            let (i, j) = (a.min(b) as usize, a.max(b) as usize);
            let (outcome, obstacle) = if j - i <= 1 {
                (ShortcutOutcome::Adjacent, None)
            } else if checker.motion_free(&path[i], &path[j]) {
                path.drain(i + 1..j);
                accepted += 1;
                (ShortcutOutcome::Accepted, None)
            } else {
                let hit = if recording_on(sink) { checker.first_collision(&path[i], &path[j]) } else { None };
                (ShortcutOutcome::Collision, hit.and_then(|h| h.obstacle))
            };
            if recording_on(sink) {
                sink.record(&Event::ShortcutAttempt(ShortcutAttempt {
                    iteration,
                    attempt,
                    i: i as u32,
                    j: j as u32,
                    outcome,
                    obstacle,
                    waypoints: path.len() as u32,
                    length: space.path_length(&path),
                }));
            }
        }
    }
    if recording_on(sink) {
        sink.record(&Event::ShortcutFinished(ShortcutFinished {
            iteration,
            tries: made,
            accepted,
            path: path.clone(),
            length: space.path_length(&path),
        }));
    }
    path
}
