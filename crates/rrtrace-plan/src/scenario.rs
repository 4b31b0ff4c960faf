//! A scenario: the robot a map names, turned into a configuration space and a motion checker.
//!
//! Everything that runs a planner goes through [`Scenario`] and the [`with_problem!`](crate::with_problem) macro,
//! which builds the concrete space and checker for the map's robot and runs one generic body
//! with them, so the run layer, the CLI and every planner are written once for all robots.
//! [`View`] (from rrtrace-core) is the drawing side: where a configuration sits in the workspace
//! and the robot's outline there, for pictures, the `.rrd` and the Foxglove scene.

use crate::collision::{derived_step, polygon_width, EdgeMode, MotionChecker, ObstacleWorld};
use crate::map::{Map, MapError, RobotSpec};
use crate::planner::ParamError;
use crate::space::{CarMetric, SpaceInfo, State, StateSpace};
pub use crate::view::View;
use serde::{Deserialize, Serialize};

/// How edges are checked, as chosen on the command line (`--edge-check`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum EdgeCheck {
    /// Never accepts an edge that touches an obstacle (exact tests, or conservative advancement).
    #[default]
    Certified,
    /// States every `--edge-resolution` along the edge (space metric), each checked alone: the
    /// tutorial's discretised check, which can tunnel through thin walls.
    Discrete,
    /// States close enough that no robot point moves farther than the smallest obstacle
    /// feature between two of them (the tutorial's recommendation).
    Derived,
}

impl EdgeCheck {
    /// Name in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            EdgeCheck::Certified => "certified",
            EdgeCheck::Discrete => "discrete",
            EdgeCheck::Derived => "derived",
        }
    }
}

/// Why a scenario could not be built.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// A configuration in the map is in collision (names file, position, field).
    #[error(transparent)]
    Map(#[from] MapError),
    /// An option does not fit the map (names the parameter).
    #[error(transparent)]
    Param(#[from] ParamError),
}

/// A map's world, robot and edge check, ready to plan in.
#[derive(Debug)]
pub struct Scenario<'m> {
    /// The map.
    pub map: &'m Map,
    /// Its obstacles, with the broad phase.
    pub world: ObstacleWorld,
    /// How edges are checked.
    pub mode: EdgeMode,
    /// SE(2): workspace length per radian in the metric (the car: in its weighted metric).
    pub rotation_weight: f64,
    /// The car: the metric its nearest-neighbour search uses (default: the cost-to-go one,
    /// Reeds-Shepp for a car that reverses, else Dubins).
    pub car_metric: Option<CarMetric>,
}

/// The rotation weight used when none is given: the footprint's radius (the distance of its
/// farthest vertex from the reference point), so a turn counts as far as the farthest point of
/// the robot travels; 1 for robots without a footprint.
pub fn default_rotation_weight(robot: &RobotSpec) -> f64 {
    match robot {
        RobotSpec::Polygon { .. } => robot.radius(),
        RobotSpec::Car(car) => car.turning_radius(),
        _ => 1.0,
    }
}

/// The length of the workspace rectangle's diagonal.
fn diagonal(map: &Map) -> f64 {
    let [w, h] = map.bounds.size();
    w.hypot(h)
}

/// The body's thickness (for the derived check): 0 for a point or bare segments.
fn robot_thickness(robot: &RobotSpec) -> f64 {
    match robot {
        RobotSpec::Point => 0.0,
        RobotSpec::Disk { radius } => 2.0 * radius,
        RobotSpec::Polygon { points } => polygon_width(points),
        RobotSpec::Arm(a) => 2.0 * a.link_radius,
        RobotSpec::Car(c) => c.width.min(c.length),
    }
}

/// Builds the space and checker of `scenario`'s robot as `$space` and `$checker` and evaluates
/// `$body` with them (once per robot kind, each with concrete types).
#[macro_export]
macro_rules! with_problem {
    ($scenario:expr, |$space:ident, $checker:ident| $body:expr) => {{
        let sc: &$crate::scenario::Scenario<'_> = $scenario;
        let world = &sc.world;
        match &sc.map.robot {
            $crate::map::RobotSpec::Point => {
                let $space = $crate::space::Point2Space::new(sc.map.bounds);
                let $checker = $crate::collision::RobotChecker {
                    space: &$space,
                    body: $crate::collision::PointRobot { world },
                    mode: sc.mode,
                };
                $body
            }
            $crate::map::RobotSpec::Disk { radius } => {
                let $space = $crate::space::Point2Space::new(sc.map.bounds);
                let $checker = $crate::collision::RobotChecker {
                    space: &$space,
                    body: $crate::collision::DiskRobot { world, radius: *radius },
                    mode: sc.mode,
                };
                $body
            }
            $crate::map::RobotSpec::Polygon { points } => {
                let $space = $crate::space::Se2Space::new(sc.map.bounds, sc.rotation_weight);
                let body = $crate::collision::PolygonRobot::new(world, points)
                    .expect("the map checked that the footprint is convex");
                let $checker = $crate::collision::RobotChecker { space: &$space, body, mode: sc.mode };
                $body
            }
            $crate::map::RobotSpec::Car(car) => {
                let metric = sc.car_metric.unwrap_or_else(|| $crate::space::CarMetric::cost_to_go_for(car));
                let $space = $crate::space::CarSpace::new(sc.map.bounds, car.clone(), metric, Some(sc.rotation_weight));
                let body = $crate::collision::PolygonRobot::new(world, &car.footprint())
                    .expect("a car's rectangle has a hull (the map checked its sides)");
                let $checker = $crate::collision::RobotChecker {
                    space: &$space,
                    body: $crate::collision::CarBody { body },
                    mode: sc.mode,
                };
                $body
            }
            $crate::map::RobotSpec::Arm(arm) => {
                let $space = $crate::space::JointSpace::new(arm.clone());
                let $checker = $crate::collision::RobotChecker {
                    space: &$space,
                    body: $crate::collision::ArmRobot { world, arm: arm.clone() },
                    mode: sc.mode,
                };
                $body
            }
        }
    }};
}

impl<'m> Scenario<'m> {
    /// The scenario of `map` with an edge check and (SE(2)) a rotation weight; checks that
    /// every configuration of the map (start, goal, queries) is collision-free for its robot.
    pub fn new(
        map: &'m Map,
        edge_check: EdgeCheck,
        edge_resolution: Option<f64>,
        rotation_weight: Option<f64>,
    ) -> Result<Self, ScenarioError> {
        if let (Some(r), EdgeCheck::Certified | EdgeCheck::Derived) = (edge_resolution, edge_check) {
            return Err(ParamError::new(
                "edge_resolution",
                format!(
                    "{r} has no effect with `--edge-check {}` (a resolution is for `--edge-check discrete`)",
                    edge_check.name()
                ),
            )
            .into());
        }
        let world = ObstacleWorld::new(&map.obstacles);
        let mode = match edge_check {
            EdgeCheck::Certified => EdgeMode::Certified,
            EdgeCheck::Discrete => match edge_resolution {
                // Finer than a millionth of the workspace's diagonal checks nothing a user can
                // see, and a file could use it to make every edge check slow.
                Some(r) if r.is_finite() && r >= 1e-6 * diagonal(map) => EdgeMode::Discrete(r),
                Some(r) if r.is_finite() && r > 0.0 => {
                    return Err(ParamError::new(
                        "edge_resolution",
                        format!(
                            "{r} is finer than a millionth of the workspace's diagonal ({:e})",
                            1e-6 * diagonal(map)
                        ),
                    )
                    .into())
                }
                Some(r) => {
                    return Err(
                        ParamError::new("edge_resolution", format!("must be a finite number > 0, got {r}")).into()
                    )
                }
                None => {
                    return Err(ParamError::new(
                        "edge_resolution",
                        "`--edge-check discrete` needs `--edge-resolution R`",
                    )
                    .into())
                }
            },
            EdgeCheck::Derived => {
                let bounds = [map.bounds.min, map.bounds.max];
                EdgeMode::Derived(derived_step(&map.obstacles, &world, bounds, robot_thickness(&map.robot)))
            }
        };
        let rotation_weight = rotation_weight.unwrap_or_else(|| default_rotation_weight(&map.robot));
        if !(rotation_weight.is_finite() && rotation_weight > 0.0) {
            return Err(ParamError::new(
                "rotation_weight",
                format!("must be a finite number > 0, got {rotation_weight}"),
            )
            .into());
        }
        let sc = Scenario { map, world, mode, rotation_weight, car_metric: None };
        sc.check_configurations()?;
        Ok(sc)
    }

    /// The workspace distance between checked states `--edge-check derived` chose from the
    /// map's obstacles and the robot (`None` for the other checks): recorded with the run.
    pub fn derived_edge_step(&self) -> Option<f64> {
        match self.mode {
            EdgeMode::Derived(step) => Some(step),
            _ => None,
        }
    }

    /// The certified scenario of `map` (the default edge check and rotation weight).
    pub fn certified(map: &'m Map) -> Result<Self, ScenarioError> {
        Self::new(map, EdgeCheck::Certified, None, None)
    }

    /// This scenario with edges checked by the certified checker (same world and metric).
    pub fn recertified(&self) -> Scenario<'m> {
        Scenario {
            map: self.map,
            world: ObstacleWorld::new(&self.map.obstacles),
            mode: EdgeMode::Certified,
            rotation_weight: self.rotation_weight,
            car_metric: self.car_metric,
        }
    }

    /// This scenario with the car searching by `metric` (no effect for other robots).
    pub fn with_car_metric(mut self, metric: Option<CarMetric>) -> Self {
        self.car_metric = metric;
        self
    }

    /// The configuration space, as recorded in headers.
    pub fn info(&self) -> SpaceInfo {
        with_problem!(self, |space, _checker| space.info())
    }

    fn check_configurations(&self) -> Result<(), MapError> {
        let m = self.map;
        let mut configs =
            vec![("start".to_string(), &m.start, &m.spans.start), ("goal".into(), &m.goal, &m.spans.goal)];
        for (i, (q, spans)) in m.queries.iter().zip(&m.spans.queries).enumerate() {
            configs.push((format!("queries[{i}].start"), &q.start, &spans.0));
            configs.push((format!("queries[{i}].goal"), &q.goal, &spans.1));
        }
        for (field, q, span) in configs {
            let hit = with_problem!(self, |_space, checker| {
                let Some(state) = State::from_coords(q) else {
                    return Err(m.invalid(span, field, format!("needs {} numbers", m.robot.dimension())));
                };
                checker.state_collision(&state)
            });
            if let Some(c) = hit {
                let what = match c.obstacle {
                    Some(i) => format!(
                        "the {} robot at {q:?} touches obstacle {i} ({})",
                        m.robot.kind(),
                        m.obstacles.get(i as usize).map_or("?", |o| o.shape_name())
                    ),
                    None => format!("the arm at {q:?} touches itself (two non-adjacent links meet)"),
                };
                return Err(m.invalid(span, field, what));
            }
        }
        Ok(())
    }

    /// The drawing side of this scenario.
    pub fn view(&self) -> View {
        View::new(&self.map.robot)
    }
}
