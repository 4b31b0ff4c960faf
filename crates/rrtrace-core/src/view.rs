//! How a recording is drawn: where each configuration sits in the workspace and the robot's
//! outline there, for pictures, the `.rrd` and the Foxglove scene (every view draws through it).

use crate::map::{ArmSpec, Map, RobotSpec};

/// Where configurations sit in the workspace and what the robot looks like there.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct View {
    /// The robot.
    pub robot: RobotSpec,
}

impl View {
    /// The view of `robot`.
    pub fn new(robot: &RobotSpec) -> Self {
        View { robot: robot.clone() }
    }

    /// The view of the map a recording embeds (`map_source`); a point view (the first two
    /// coordinates) when it does not parse.
    pub fn of_map_source(source: &str) -> Self {
        Map::parse(source, "<recorded map>").map(|m| View::new(&m.robot)).unwrap_or_default()
    }

    /// The point a configuration is drawn at: the position, or the arm's end effector.
    pub fn point(&self, q: &[f64]) -> [f64; 2] {
        match &self.robot {
            RobotSpec::Arm(arm) => arm_points(arm, q).last().copied().unwrap_or(arm.base),
            _ => [q.first().copied().unwrap_or(f64::NAN), q.get(1).copied().unwrap_or(f64::NAN)],
        }
    }

    /// The robot's outline at `q`: a closed polygon (disk: 32 vertices; footprint) or, for an
    /// arm, the open chain base → joints → end effector. Empty for a point robot.
    pub fn outline(&self, q: &[f64]) -> Vec<[f64; 2]> {
        match &self.robot {
            RobotSpec::Point => Vec::new(),
            RobotSpec::Disk { radius } => {
                let c = self.point(q);
                (0..32)
                    .map(|k| {
                        let (s, co) = crate::angle::sin_cos(std::f64::consts::TAU * k as f64 / 32.0);
                        [c[0] + radius * co, c[1] + radius * s]
                    })
                    .collect()
            }
            RobotSpec::Polygon { points } => RobotSpec::footprint_at(points, q),
            RobotSpec::Car(car) => RobotSpec::footprint_at(&car.footprint(), q),
            RobotSpec::Arm(arm) => arm_points(arm, q),
        }
    }

    /// Whether [`outline`](View::outline) is a closed polygon (else an open chain).
    pub fn outline_closed(&self) -> bool {
        !matches!(self.robot, RobotSpec::Arm(_))
    }

    /// Whether the robot has a body worth drawing.
    pub fn has_body(&self) -> bool {
        self.robot != RobotSpec::Point
    }
}

impl View {
    /// The configuration a fraction `t` of the way along the straight local path from `a` to
    /// `b`, as the robot's space interpolates it (headings and unlimited joints the short way
    /// round, everything else linearly).
    pub fn interpolate(&self, a: &[f64], b: &[f64], t: f64) -> Vec<f64> {
        use crate::angle::{angle_diff, wrap_angle};
        let turn = |i: usize| match &self.robot {
            RobotSpec::Arm(arm) => arm.limit(i).is_none(),
            RobotSpec::Polygon { .. } | RobotSpec::Car(_) => i == 2,
            _ => false,
        };
        a.iter()
            .zip(b)
            .enumerate()
            .map(|(i, (x, y))| if turn(i) { wrap_angle(x + t * angle_diff(*x, *y)) } else { x + t * (y - x) })
            .collect()
    }

    /// Where the drawn point goes along the local path from `a` to `b`: `pieces + 1` points
    /// (for an arm, the end effector's true curve; for the others, the straight segment).
    pub fn curve(&self, a: &[f64], b: &[f64], pieces: usize) -> Vec<[f64; 2]> {
        let n = pieces.max(1);
        (0..=n).map(|k| self.point(&self.interpolate(a, b, k as f64 / n as f64))).collect()
    }

    /// The configuration along the local path from `a` to `b` whose drawn point is nearest
    /// `at` (a contact recorded as the robot's reference point), to 1/64 of the path.
    pub fn pose_near(&self, a: &[f64], b: &[f64], at: [f64; 2]) -> Vec<f64> {
        let d = |t: f64| {
            let p = self.point(&self.interpolate(a, b, t));
            (p[0] - at[0]).hypot(p[1] - at[1])
        };
        let best = (0..=64).map(|k| k as f64 / 64.0).min_by(|x, y| d(*x).total_cmp(&d(*y))).unwrap_or(0.0);
        self.interpolate(a, b, best)
    }
}

/// Forward kinematics that tolerates a short or long configuration (hostile recordings).
fn arm_points(arm: &ArmSpec, q: &[f64]) -> Vec<[f64; 2]> {
    let n = arm.links.len().min(q.len());
    let mut a = arm.clone();
    a.links.truncate(n);
    a.joint_positions(&q[..n])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An arm turning its shoulder sweeps its end effector along a circle about the base (not
    /// the chord between the two end points), and turns the short way round without limits.
    #[test]
    fn an_arm_s_curve_is_its_end_effector_s_true_path() {
        let arm =
            ArmSpec { base: [0.0, 0.0], links: vec![1.0, 1.0], link_radius: 0.0, self_collision: false, limits: None };
        let v = View::new(&RobotSpec::Arm(arm));
        let (a, b) = ([0.0, 0.0], [std::f64::consts::PI * 0.9, 0.0]);
        let pts = v.curve(&a, &b, 8);
        assert_eq!(pts.len(), 9);
        assert!(pts.iter().all(|p| (p[0].hypot(p[1]) - 2.0).abs() < 1e-12), "on the circle of radius 2");
        assert!(
            pts[4][1] > 1.9,
            "the middle point is near the top, {:?}, where the chord passes near the base",
            pts[4]
        );
        // From 170 degrees to -170: 20 degrees through 180, not 340 the long way.
        let d = std::f64::consts::PI / 18.0;
        let mid = v.interpolate(&[std::f64::consts::PI - d, 0.0], &[-std::f64::consts::PI + d, 0.0], 0.5);
        assert!((mid[0].abs() - std::f64::consts::PI).abs() < 1e-12, "{mid:?}");
        // A pose along a disc's segment nearest a contact point.
        let disk = View::new(&RobotSpec::Disk { radius: 0.1 });
        let q = disk.pose_near(&[0.0, 0.0], &[4.0, 0.0], [1.0, 0.3]);
        assert!((q[0] - 1.0).abs() < 1e-12 && q[1].abs() < 1e-12, "{q:?}");
    }
}
