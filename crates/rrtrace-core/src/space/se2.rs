//! SE(2): a rigid body in the plane, `[x, y, theta]`, theta wrapping in (-pi, pi].

use super::{angle_diff, wrap_angle, AxisMetric, SpaceInfo, StateSpace};
use crate::map::Bounds;
use crate::rng::PlannerRng;
use std::f64::consts::PI;

/// Positions in `bounds`, headings in (-pi, pi]. The metric weights rotation into
/// translation: `d = sqrt(dx^2 + dy^2 + (w * dtheta)^2)`, `dtheta` the shorter turn, so one
/// radian of turning counts as `w` units of travel. With `w` the footprint's radius (the
/// default), a turn of `dtheta` counts as far as the footprint's farthest point moves.
#[derive(Debug, Clone)]
pub struct Se2Space {
    /// Sampling bounds of the position.
    pub bounds: Bounds,
    /// `w`: workspace length per radian of rotation.
    pub rotation_weight: f64,
}

impl Se2Space {
    /// An SE(2) space over `bounds` with rotation weight `w`.
    pub fn new(bounds: Bounds, rotation_weight: f64) -> Self {
        Se2Space { bounds, rotation_weight }
    }
}

impl StateSpace for Se2Space {
    type State = [f64; 3];

    fn name(&self) -> &'static str {
        "se2"
    }

    fn dimension(&self) -> usize {
        3
    }

    fn sample_uniform<R: PlannerRng + ?Sized>(&self, rng: &mut R) -> [f64; 3] {
        let x = rng.uniform(self.bounds.min[0], self.bounds.max[0]);
        let y = rng.uniform(self.bounds.min[1], self.bounds.max[1]);
        let theta = wrap_angle(rng.uniform(-PI, PI));
        [x, y, theta]
    }

    fn distance(&self, a: &[f64; 3], b: &[f64; 3]) -> f64 {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let dt = self.rotation_weight * angle_diff(a[2], b[2]);
        (dx * dx + dy * dy + dt * dt).sqrt()
    }

    /// Straight in position, along the shorter arc in heading; `t = 1` gives `b` exactly.
    fn interpolate(&self, a: &[f64; 3], b: &[f64; 3], t: f64) -> [f64; 3] {
        if t >= 1.0 {
            return *b;
        }
        [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), wrap_angle(a[2] + t * angle_diff(a[2], b[2]))]
    }

    fn axis_metrics(&self) -> Option<Vec<AxisMetric>> {
        Some(vec![
            AxisMetric { weight: 1.0, wraps: false },
            AxisMetric { weight: 1.0, wraps: false },
            AxisMetric { weight: self.rotation_weight, wraps: true },
        ])
    }

    fn info(&self) -> SpaceInfo {
        SpaceInfo {
            name: "se2".into(),
            dimension: 3,
            coordinates: vec!["x".into(), "y".into(), "theta".into()],
            wraps: vec![false, false, true],
        }
    }

    fn workspace_point(&self, s: &[f64; 3]) -> [f64; 2] {
        [s[0], s[1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heading_wraps_and_interpolates_the_short_way() {
        let sp = Se2Space::new(Bounds { min: [0.0, 0.0], max: [10.0, 10.0] }, 2.0);
        let a = [0.0, 0.0, 3.0];
        let b = [0.0, 0.0, -3.0];
        // The short way round is 2*pi - 6 radians, through pi.
        let d = sp.distance(&a, &b);
        assert!((d - 2.0 * (2.0 * PI - 6.0)).abs() < 1e-12, "{d}");
        let mid = sp.interpolate(&a, &b, 0.5);
        assert!((mid[2].abs() - PI).abs() < 1e-12, "{mid:?}");
        assert_eq!(sp.interpolate(&a, &b, 1.0), b);
        assert!(wrap_angle(-PI) == PI && wrap_angle(3.0 * PI) == PI && wrap_angle(0.5) == 0.5);
        assert!((wrap_angle(-7.0) - (-7.0 + 2.0 * PI)).abs() < 1e-12);
    }
}
