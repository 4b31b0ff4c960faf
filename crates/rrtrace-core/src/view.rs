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

/// Forward kinematics that tolerates a short or long configuration (hostile recordings).
fn arm_points(arm: &ArmSpec, q: &[f64]) -> Vec<[f64; 2]> {
    let n = arm.links.len().min(q.len());
    let mut a = arm.clone();
    a.links.truncate(n);
    a.joint_positions(&q[..n])
}
