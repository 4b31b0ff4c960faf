//! Joint space of a planar serial arm: one angle per joint.

use super::{angle_diff, wrap_angle, AxisMetric, SpaceInfo, StateSpace};
use crate::map::ArmSpec;
use crate::rng::PlannerRng;
use std::f64::consts::PI;

/// Configurations are joint angles; a joint without limits wraps in (-pi, pi], a joint with
/// limits `[lo, hi]` does not. The metric is the Euclidean norm of the per-joint differences
/// (the shorter way round for wrapping joints): every joint's radian counts the same. That is
/// the usual choice (OMPL's default for revolute joints) and keeps the metric a product of
/// per-joint terms, so the k-d tree can prune exactly; it does not weigh a base joint, which
/// swings the whole arm, above a wrist joint (see ARCHITECTURE.md).
#[derive(Debug, Clone)]
pub struct JointSpace {
    /// The arm (for the end effector, the point the views draw the tree through).
    pub arm: ArmSpec,
}

impl JointSpace {
    /// The joint space of `arm`.
    pub fn new(arm: ArmSpec) -> Self {
        JointSpace { arm }
    }

    fn joint_gap(&self, i: usize, a: f64, b: f64) -> f64 {
        match self.arm.limit(i) {
            Some(_) => b - a,
            None => angle_diff(a, b),
        }
    }
}

impl StateSpace for JointSpace {
    type State = Vec<f64>;

    fn name(&self) -> &'static str {
        "joints"
    }

    fn dimension(&self) -> usize {
        self.arm.links.len()
    }

    fn sample_uniform<R: PlannerRng + ?Sized>(&self, rng: &mut R) -> Vec<f64> {
        (0..self.dimension())
            .map(|i| match self.arm.limit(i) {
                Some([lo, hi]) => rng.uniform(lo, hi),
                None => wrap_angle(rng.uniform(-PI, PI)),
            })
            .collect()
    }

    fn distance(&self, a: &Vec<f64>, b: &Vec<f64>) -> f64 {
        a.iter()
            .zip(b)
            .enumerate()
            .map(|(i, (x, y))| {
                let d = self.joint_gap(i, *x, *y);
                d * d
            })
            .sum::<f64>()
            .sqrt()
    }

    /// Each joint along its shorter arc (straight between limits); `t = 1` gives `b` exactly.
    fn interpolate(&self, a: &Vec<f64>, b: &Vec<f64>, t: f64) -> Vec<f64> {
        if t >= 1.0 {
            return b.clone();
        }
        a.iter()
            .zip(b)
            .enumerate()
            .map(|(i, (x, y))| match self.arm.limit(i) {
                Some(_) => x + t * (y - x),
                None => wrap_angle(x + t * angle_diff(*x, *y)),
            })
            .collect()
    }

    fn axis_metrics(&self) -> Option<Vec<AxisMetric>> {
        Some((0..self.dimension()).map(|i| AxisMetric { weight: 1.0, wraps: self.arm.limit(i).is_none() }).collect())
    }

    fn info(&self) -> SpaceInfo {
        let n = self.dimension();
        SpaceInfo {
            name: "joints".into(),
            dimension: n,
            coordinates: (1..=n).map(|i| format!("q{i}")).collect(),
            wraps: (0..n).map(|i| self.arm.limit(i).is_none()).collect(),
        }
    }

    /// The end effector.
    fn workspace_point(&self, s: &Vec<f64>) -> [f64; 2] {
        self.arm.joint_positions(s).last().copied().unwrap_or(self.arm.base)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm() -> ArmSpec {
        ArmSpec { base: [0.0, 0.0], links: vec![1.0, 1.0], link_radius: 0.0, self_collision: true, limits: None }
    }

    #[test]
    fn forward_kinematics_and_wrapping_metric() {
        let sp = JointSpace::new(arm());
        let p = sp.arm.joint_positions(&[PI / 2.0, -PI / 2.0]);
        assert!((p[2][0] - 1.0).abs() < 1e-12 && (p[2][1] - 1.0).abs() < 1e-12, "{p:?}");
        let d = sp.distance(&vec![3.0, 0.0], &vec![-3.0, 0.0]);
        assert!((d - (2.0 * PI - 6.0)).abs() < 1e-12);
        let limited = JointSpace::new(ArmSpec { limits: Some(vec![[-3.1, 3.1], [-3.1, 3.1]]), ..arm() });
        assert!((limited.distance(&vec![3.0, 0.0], &vec![-3.0, 0.0]) - 6.0).abs() < 1e-12);
    }
}
