//! Smoothing with time parameterisation: "shortcut them, then smooth with time
//! parameterization that respects velocity and acceleration limits before execution".
//!
//! The method is linear segments with parabolic blends (LSPB) through the path's waypoints,
//! under per-axis limits `|v_i| <= v_max[i]` and `|a_i| <= a_max[i]`:
//!
//! - segment `k` (waypoint `k-1` to `k`) is crossed at a constant velocity `V_k = d_k / T_k`,
//!   with `T_k` first the fastest the velocity limits allow (`max_i |d_k,i| / v_max[i]`);
//! - at each waypoint `j` the velocity changes from `V_j` to `V_j+1` (zero before the start and
//!   after the end) at constant acceleration over a blend of `2 h_j = max_i |dV_i| / a_max[i]`,
//!   centred on the time the segments' lines meet there. The blend is the smoothing: the
//!   corner is replaced by a parabolic arc, a quadratic Bezier curve with control points
//!   `w_j - V_j h_j`, `w_j`, `w_j + V_j+1 h_j`, so it lies inside that triangle;
//! - a segment whose two half-blends do not fit in it, or a blend whose triangle is not free
//!   (checked exactly against the obstacles by the caller), is slowed down (`T_k` grows), which
//!   shrinks the blends, until everything fits. This is done twice, once with each path segment
//!   cut in thirds (a corner that must be taken slowly then slows only the thirds next to it),
//!   and the faster result is kept.
//!
//! Every limit then holds everywhere: velocities are constant or linear between two allowed
//! ones, accelerations zero or at most the limit. It is not time-optimal (TOPP would ride the
//! limits along the blends too); it is the classical, checkable scheme, and its duration is
//! compared with stopping at every waypoint (trapezoidal profile per segment) in
//! [`stop_and_go_duration`].

/// Why a path cannot be time-parameterised.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TimingError {
    /// A limit is not a positive finite number, or has the wrong number of axes.
    #[error("{0}")]
    Limits(String),
    /// No blend fitted within the slow-down budget.
    #[error("no collision-free blend fits at waypoint {0} (the path passes too close to an obstacle there)")]
    NoBlend(usize),
}

/// Per-axis limits.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Limits {
    /// Largest speed along each axis.
    pub v_max: Vec<f64>,
    /// Largest acceleration along each axis.
    pub a_max: Vec<f64>,
}

impl Limits {
    /// Checks the limits for `dim` axes (a single value applies to every axis).
    pub fn for_axes(&self, dim: usize) -> Result<Limits, TimingError> {
        let expand = |name: &str, v: &[f64]| -> Result<Vec<f64>, TimingError> {
            let out = match v.len() {
                1 => vec![v[0]; dim],
                n if n == dim => v.to_vec(),
                n => return Err(TimingError::Limits(format!("--{name}: {n} values for {dim} axes (give 1 or {dim})"))),
            };
            if let Some(bad) = out.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
                return Err(TimingError::Limits(format!(
                    "--{name}: each limit must be a finite number > 0, got {bad}"
                )));
            }
            Ok(out)
        };
        Ok(Limits { v_max: expand("v-max", &self.v_max)?, a_max: expand("a-max", &self.a_max)? })
    }
}

/// A time-parameterised path: linear segments with parabolic blends.
#[derive(Debug, Clone, PartialEq)]
pub struct Blended {
    /// The waypoints: the path's (zero-length segments removed), each segment maybe cut in thirds.
    pub waypoints: Vec<Vec<f64>>,
    /// Each segment's duration on its line, `T_k` (the blends overlap it).
    pub segment_durations: Vec<f64>,
    /// Each waypoint's half-blend duration `h_j` (start and end included).
    pub half_blends: Vec<f64>,
    /// The limits it respects.
    pub limits: Limits,
    /// The duration of the input path stopping at each of its waypoints (for comparison).
    pub stop_and_go: f64,
}

/// Position, velocity and acceleration at one time.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryPoint {
    /// Position.
    pub position: Vec<f64>,
    /// Velocity.
    pub velocity: Vec<f64>,
    /// Acceleration.
    pub acceleration: Vec<f64>,
}

/// Slow-down rounds before giving up.
const MAX_ROUNDS: usize = 2_000;

impl Blended {
    /// The velocity on segment `k` (1-based; 0 and `n + 1` are rest).
    fn velocity(&self, k: usize) -> Vec<f64> {
        let n = self.segment_durations.len();
        let dim = self.waypoints[0].len();
        if k == 0 || k > n {
            return vec![0.0; dim];
        }
        let (a, b) = (&self.waypoints[k - 1], &self.waypoints[k]);
        (0..dim).map(|i| (b[i] - a[i]) / self.segment_durations[k - 1]).collect()
    }

    /// The time the segments' lines meet at waypoint `j` (before the start blend's shift).
    fn line_time(&self, j: usize) -> f64 {
        self.segment_durations[..j].iter().sum()
    }

    /// Total duration, seconds.
    pub fn duration(&self) -> f64 {
        self.line_time(self.segment_durations.len())
            + self.half_blends[0]
            + self.half_blends[self.half_blends.len() - 1]
    }

    /// The blend at waypoint `j` as its triangle (start, corner, end).
    pub fn blend_triangle(&self, j: usize) -> [Vec<f64>; 3] {
        let (vin, vout, h, w) = (self.velocity(j), self.velocity(j + 1), self.half_blends[j], &self.waypoints[j]);
        let at = |v: &[f64], s: f64| w.iter().zip(v).map(|(p, v)| p + s * v).collect::<Vec<f64>>();
        [at(&vin, -h), w.clone(), at(&vout, h)]
    }

    /// Position, velocity and acceleration at time `t` (clamped to `[0, duration]`).
    pub fn eval(&self, t: f64) -> TrajectoryPoint {
        let n = self.segment_durations.len();
        let dim = self.waypoints[0].len();
        let tau = t.clamp(0.0, self.duration()) - self.half_blends[0];
        // The blend or segment holding `tau`: blends first (they overlap the segments' ends).
        let mut line_t = 0.0;
        for j in 0..=n {
            if j > 0 {
                line_t += self.segment_durations[j - 1];
            }
            let h = self.half_blends[j];
            if (tau - line_t).abs() <= h && h > 0.0 {
                let (vin, vout, w) = (self.velocity(j), self.velocity(j + 1), &self.waypoints[j]);
                let s = tau - line_t + h; // time into the blend
                let mut p = TrajectoryPoint {
                    position: vec![0.0; dim],
                    velocity: vec![0.0; dim],
                    acceleration: vec![0.0; dim],
                };
                for i in 0..dim {
                    let a = (vout[i] - vin[i]) / (2.0 * h);
                    p.position[i] = w[i] + vin[i] * (tau - line_t) + a / 2.0 * s * s;
                    p.velocity[i] = vin[i] + a * s;
                    p.acceleration[i] = a;
                }
                return p;
            }
            if j < n && tau >= line_t + h && tau <= line_t + self.segment_durations[j] - self.half_blends[j + 1] {
                let (v, w) = (self.velocity(j + 1), &self.waypoints[j]);
                return TrajectoryPoint {
                    position: (0..dim).map(|i| w[i] + v[i] * (tau - line_t)).collect(),
                    velocity: v,
                    acceleration: vec![0.0; dim],
                };
            }
        }
        // Past the end (rounding): at rest on the last waypoint.
        TrajectoryPoint { position: self.waypoints[n].clone(), velocity: vec![0.0; dim], acceleration: vec![0.0; dim] }
    }
}

/// Time-parameterises `path` under `limits` (already expanded to the path's axes), asking
/// `blend_free(triangle)` whether each interior blend's triangle is free of obstacles.
pub fn parameterise(
    path: &[Vec<f64>],
    limits: &Limits,
    mut blend_free: impl FnMut(&[Vec<f64>; 3]) -> bool,
) -> Result<Blended, TimingError> {
    // Both ways; the faster wins (the thirds help where a corner must be slow, and cost where
    // every blend is wide, since a blend must then fit in a third).
    let whole = parameterise_split(path, limits, &mut blend_free, false);
    let thirds = parameterise_split(path, limits, &mut blend_free, true);
    match (whole, thirds) {
        (Ok(a), Ok(b)) => Ok(if b.duration() < a.duration() { b } else { a }),
        (Ok(a), Err(_)) | (Err(_), Ok(a)) => Ok(a),
        (Err(e), Err(_)) => Err(e),
    }
}

fn parameterise_split(
    path: &[Vec<f64>],
    limits: &Limits,
    blend_free: &mut impl FnMut(&[Vec<f64>; 3]) -> bool,
    in_thirds: bool,
) -> Result<Blended, TimingError> {
    let mut waypoints: Vec<Vec<f64>> = Vec::new();
    for p in path {
        if waypoints.last() != Some(p) {
            waypoints.push(p.clone());
        }
    }
    if waypoints.len() < 2 {
        // Start is goal: an empty trajectory at rest.
        let w = waypoints.first().cloned().unwrap_or_default();
        return Ok(Blended {
            waypoints: vec![w.clone(), w],
            segment_durations: vec![0.0],
            half_blends: vec![0.0, 0.0],
            limits: limits.clone(),
            stop_and_go: 0.0,
        });
    }
    // Each segment in thirds (`in_thirds`): a corner whose blend must be slow slows only the
    // thirds next to it, and the middle third keeps its speed (the blends between thirds are
    // straight).
    let dim = waypoints[0].len();
    let mut split = vec![waypoints[0].clone()];
    for w in waypoints.windows(2) {
        for f in if in_thirds { &[1.0 / 3.0, 2.0 / 3.0][..] } else { &[][..] } {
            split.push((0..dim).map(|i| w[0][i] + f * (w[1][i] - w[0][i])).collect());
        }
        split.push(w[1].clone());
    }
    let stop_and_go = stop_and_go_duration(&waypoints, limits);
    let waypoints = split;
    let n = waypoints.len() - 1;
    let fastest = |k: usize| {
        (0..dim).map(|i| (waypoints[k + 1][i] - waypoints[k][i]).abs() / limits.v_max[i]).fold(0.0, f64::max)
    };
    let mut b = Blended {
        segment_durations: (0..n).map(fastest).collect(),
        half_blends: vec![0.0; n + 1],
        waypoints,
        limits: limits.clone(),
        stop_and_go,
    };
    for _ in 0..MAX_ROUNDS {
        for j in 0..=n {
            let (vin, vout) = (b.velocity(j), b.velocity(j + 1));
            b.half_blends[j] = (0..dim).map(|i| (vout[i] - vin[i]).abs() / limits.a_max[i]).fold(0.0, f64::max) / 2.0;
        }
        let mut changed = false;
        for k in 0..n {
            // The blends at both ends of segment k must fit in it.
            let need = b.half_blends[k] + b.half_blends[k + 1];
            if need > b.segment_durations[k] * (1.0 + 1e-12) {
                b.segment_durations[k] *= (need / b.segment_durations[k]).sqrt().max(1.05);
                changed = true;
            }
        }
        if changed {
            continue;
        }
        let blocked: Vec<usize> =
            (1..n).filter(|&j| b.half_blends[j] > 0.0 && !blend_free(&b.blend_triangle(j))).collect();
        if blocked.is_empty() {
            return Ok(b);
        }
        for j in blocked {
            b.segment_durations[j - 1] *= 1.25;
            b.segment_durations[j] *= 1.25;
        }
    }
    let j = (1..n).find(|&j| !blend_free(&b.blend_triangle(j))).unwrap_or(0);
    Err(TimingError::NoBlend(j))
}

/// The duration of following `path` stopping at every waypoint: per segment, the fastest
/// trapezoidal (or triangular) speed profile along the straight line under the per-axis limits.
pub fn stop_and_go_duration(path: &[Vec<f64>], limits: &Limits) -> f64 {
    path.windows(2)
        .map(|w| {
            let d: Vec<f64> = w[0].iter().zip(&w[1]).map(|(a, b)| b - a).collect();
            let len = d.iter().map(|x| x * x).sum::<f64>().sqrt();
            if len == 0.0 {
                return 0.0;
            }
            // Path speed and acceleration limits: the tightest axis.
            let vs = d.iter().zip(&limits.v_max).map(|(x, v)| v * len / x.abs()).fold(f64::INFINITY, f64::min);
            let acc = d.iter().zip(&limits.a_max).map(|(x, a)| a * len / x.abs()).fold(f64::INFINITY, f64::min);
            if len >= vs * vs / acc {
                len / vs + vs / acc
            } else {
                2.0 * (len / acc).sqrt()
            }
        })
        .sum()
}

/// Samples `b` every `dt` seconds (and at its end): times and points.
pub fn sample(b: &Blended, dt: f64) -> (Vec<f64>, Vec<TrajectoryPoint>) {
    let total = b.duration();
    let steps = ((total / dt).ceil() as usize).max(1);
    let times: Vec<f64> = (0..=steps).map(|k| (k as f64 * dt).min(total)).collect();
    let points = times.iter().map(|&t| b.eval(t)).collect();
    (times, points)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> Limits {
        Limits { v_max: vec![1.0, 0.5], a_max: vec![2.0, 1.0] }
    }

    #[test]
    fn limits_hold_everywhere_and_the_path_is_followed_at_its_ends() {
        let path = vec![vec![0.0, 0.0], vec![3.0, 0.0], vec![3.0, 2.0], vec![5.0, 4.0], vec![5.2, 4.0]];
        let b = parameterise(&path, &limits(), |_| true).unwrap();
        let (times, pts) = sample(&b, 1e-3);
        assert_eq!(pts[0].position, vec![0.0, 0.0]);
        let last = pts.last().unwrap();
        assert!((last.position[0] - 5.2).abs() < 1e-9 && (last.position[1] - 4.0).abs() < 1e-9);
        for (k, p) in pts.iter().enumerate() {
            for i in 0..2 {
                assert!(p.velocity[i].abs() <= limits().v_max[i] * (1.0 + 1e-9), "v at {}", times[k]);
                assert!(p.acceleration[i].abs() <= limits().a_max[i] * (1.0 + 1e-9), "a at {}", times[k]);
            }
        }
        // Continuous position and velocity: finite differences agree with the velocities.
        for w in pts.windows(2).zip(times.windows(2)) {
            let (pair, t) = w;
            let (a, b2) = (&pair[0], &pair[1]);
            let dt = t[1] - t[0];
            if dt <= 0.0 {
                continue;
            }
            for i in 0..2 {
                let fd = (b2.position[i] - a.position[i]) / dt;
                // Exact where the acceleration is constant; off by at most dt * |a jump| at a
                // blend's edge.
                assert!((fd - (a.velocity[i] + b2.velocity[i]) / 2.0).abs() <= 4.0 * dt, "{fd}");
            }
        }
        assert!(b.duration() < b.stop_and_go);
        assert_eq!(b.stop_and_go, stop_and_go_duration(&path, &limits()));
    }

    #[test]
    fn a_blocked_blend_slows_the_corner_until_it_is_free() {
        let path = vec![vec![0.0, 0.0], vec![4.0, 0.0], vec![4.0, 4.0]];
        let free = parameterise(&path, &limits(), |_| true).unwrap();
        // Only blends whose triangle stays within 0.05 of the corner are allowed.
        let tight = parameterise(&path, &limits(), |t| {
            t[1] != vec![4.0, 0.0] || t.iter().all(|p| ((p[0] - 4.0).powi(2) + p[1].powi(2)).sqrt() <= 0.05)
        })
        .unwrap();
        assert!(tight.duration() > free.duration());
        let corner = tight.waypoints.iter().position(|w| *w == vec![4.0, 0.0]).unwrap();
        let tri = tight.blend_triangle(corner);
        assert!(tri.iter().all(|p| ((p[0] - 4.0).powi(2) + p[1].powi(2)).sqrt() <= 0.05));
    }

    #[test]
    fn bad_limits_are_named() {
        let e = Limits { v_max: vec![1.0, 2.0, 3.0], a_max: vec![1.0] }.for_axes(2).unwrap_err();
        assert!(e.to_string().contains("--v-max: 3 values for 2 axes"), "{e}");
        let e = Limits { v_max: vec![1.0], a_max: vec![-1.0] }.for_axes(2).unwrap_err();
        assert!(e.to_string().contains("--a-max"), "{e}");
    }
}
