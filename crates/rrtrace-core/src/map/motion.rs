//! Moving obstacles: an obstacle's piecewise-linear motion over time (`motion` in a map's
//! `[[obstacles]]` table), what `rrtrace replan` plans around.
//!
//! A motion is a list of keyframes `[t, dx, dy]`: the obstacle is translated by `(dx, dy)`
//! from the shape as written at time `t` seconds, linearly in between. The first keyframe is
//! `[0.0, 0.0, 0.0]` (the shape as written is where the obstacle is at time 0), times strictly
//! increase, and after the last keyframe the obstacle holds still (`repeat = "hold"`, the
//! default), starts over (`"loop"`) or goes back along its keyframes (`"reverse"`, to and fro).

/// The most keyframes one motion may have.
pub const MAX_KEYFRAMES: usize = 10_000;

/// What an obstacle does after its last keyframe.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Repeat {
    /// Stays at the last keyframe.
    Hold,
    /// Jumps back to the first keyframe and runs again (a closed loop should end where it began).
    Loop,
    /// Runs the keyframes backwards, then forwards again: to and fro.
    Reverse,
}

impl Repeat {
    /// The name used in map files.
    pub fn name(self) -> &'static str {
        match self {
            Repeat::Hold => "hold",
            Repeat::Loop => "loop",
            Repeat::Reverse => "reverse",
        }
    }

    /// The repeat mode named `name`.
    pub fn from_name(name: &str) -> Option<Repeat> {
        [Repeat::Hold, Repeat::Loop, Repeat::Reverse].into_iter().find(|r| r.name() == name)
    }
}

/// One obstacle's motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// Index of the obstacle in the map's `obstacles`.
    pub obstacle: usize,
    /// Keyframes `[t, dx, dy]`, the first `[0, 0, 0]`, times strictly increasing.
    pub keyframes: Vec<[f64; 3]>,
    /// After the last keyframe.
    pub repeat: Repeat,
}

impl Motion {
    /// The time of the last keyframe, seconds.
    pub fn period(&self) -> f64 {
        self.keyframes.last().map_or(0.0, |k| k[0])
    }

    /// The time within the keyframes that `t` maps to under the repeat mode.
    fn local_time(&self, t: f64) -> f64 {
        let period = self.period();
        if t <= 0.0 || period <= 0.0 || !t.is_finite() {
            return t.clamp(0.0, period.max(0.0));
        }
        match self.repeat {
            Repeat::Hold => t.min(period),
            Repeat::Loop => t % period,
            Repeat::Reverse => {
                let phase = t % (2.0 * period);
                if phase <= period {
                    phase
                } else {
                    2.0 * period - phase
                }
            }
        }
    }

    /// The keyframe segment holding local time `u`: index `i` with `keyframes[i].t <= u`.
    fn segment(&self, u: f64) -> usize {
        let k = &self.keyframes;
        let i = k.partition_point(|f| f[0] <= u);
        i.saturating_sub(1).min(k.len().saturating_sub(2))
    }

    /// The translation at time `t`.
    pub fn offset_at(&self, t: f64) -> [f64; 2] {
        let k = &self.keyframes;
        if k.len() < 2 {
            return k.first().map_or([0.0, 0.0], |f| [f[1], f[2]]);
        }
        let u = self.local_time(t);
        let i = self.segment(u);
        let (a, b) = (k[i], k[i + 1]);
        let s = ((u - a[0]) / (b[0] - a[0])).clamp(0.0, 1.0);
        [a[1] + s * (b[1] - a[1]), a[2] + s * (b[2] - a[2])]
    }

    /// The velocity at time `t` (of the segment `t` lies in; zero once held still).
    pub fn velocity_at(&self, t: f64) -> [f64; 2] {
        let k = &self.keyframes;
        if k.len() < 2 || (self.repeat == Repeat::Hold && t >= self.period()) || t < 0.0 {
            return [0.0, 0.0];
        }
        let u = self.local_time(t);
        let i = self.segment(u);
        let (a, b) = (k[i], k[i + 1]);
        let dt = b[0] - a[0];
        let sign = match self.repeat {
            Repeat::Reverse if t % (2.0 * self.period()) > self.period() => -1.0,
            _ => 1.0,
        };
        [sign * (b[1] - a[1]) / dt, sign * (b[2] - a[2]) / dt]
    }

    /// The largest speed anywhere along the motion.
    pub fn max_speed(&self) -> f64 {
        self.keyframes
            .windows(2)
            .map(|w| (w[1][1] - w[0][1]).hypot(w[1][2] - w[0][2]) / (w[1][0] - w[0][0]))
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn motion(repeat: Repeat) -> Motion {
        Motion { obstacle: 0, keyframes: vec![[0.0, 0.0, 0.0], [2.0, 4.0, 0.0], [4.0, 4.0, 2.0]], repeat }
    }

    #[test]
    fn offsets_interpolate_and_repeat() {
        let m = motion(Repeat::Hold);
        assert_eq!(m.offset_at(1.0), [2.0, 0.0]);
        assert_eq!(m.offset_at(3.0), [4.0, 1.0]);
        assert_eq!(m.offset_at(10.0), [4.0, 2.0]);
        assert_eq!(m.offset_at(-1.0), [0.0, 0.0]);
        assert_eq!(m.velocity_at(1.0), [2.0, 0.0]);
        assert_eq!(m.velocity_at(5.0), [0.0, 0.0]);
        let l = motion(Repeat::Loop);
        assert_eq!(l.offset_at(5.0), [2.0, 0.0]);
        let r = motion(Repeat::Reverse);
        assert_eq!(r.offset_at(5.0), [4.0, 1.0]);
        assert_eq!(r.velocity_at(5.0), [0.0, -1.0]);
        assert_eq!(r.offset_at(8.0), [0.0, 0.0]);
        assert_eq!(m.max_speed(), 2.0);
    }
}
