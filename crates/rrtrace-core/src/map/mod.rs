//! Map files: the world a planner runs in (bounds, start, goal, obstacles), read from TOML.
//!
//! A map is parsed with spans so that every error names the file, the line and column and
//! the field at fault. The source text is kept so recordings can embed the map verbatim.

pub mod grid;
pub mod import;
pub mod motion;
mod obstacle;
mod robot;

/// Exact point and segment predicates shared with collision checking.
pub mod obstacle_geometry {
    pub use super::obstacle::{point_in_polygon, segment_hits_circle};
    pub use super::robot::is_convex;
}

pub use grid::OccupancyGrid;
pub use motion::{Motion, Repeat};
pub use obstacle::{segment_hits_circle, Obstacle};
pub use robot::{ArmSpec, CarSpec, RobotSpec, MAX_ARM_LINKS};

use serde::Deserialize;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Default goal tolerance when a map does not set `goal_tolerance` (the tutorial's 0.5).
pub const DEFAULT_GOAL_TOLERANCE: f64 = 0.5;

/// An axis-aligned rectangle, `min` to `max`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Bounds {
    /// Lower-left corner.
    pub min: [f64; 2],
    /// Upper-right corner.
    pub max: [f64; 2],
}

impl Bounds {
    /// Whether `p` lies inside or on the border.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        p[0] >= self.min[0] && p[0] <= self.max[0] && p[1] >= self.min[1] && p[1] <= self.max[1]
    }
    /// Width and height.
    pub fn size(&self) -> [f64; 2] {
        [self.max[0] - self.min[0], self.max[1] - self.min[1]]
    }
}

/// An extra start/goal query listed in a map (`[[queries]]`), for multi-query planners.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Query {
    /// Start configuration.
    pub start: Vec<f64>,
    /// Goal configuration.
    pub goal: Vec<f64>,
}

/// Where each configuration was written in the file, so checks that need the robot's geometry
/// (a footprint or arm in collision, checked by the scenario layer) can name the position.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ConfigSpans {
    /// The name the file was parsed under.
    pub origin: String,
    /// `start`'s byte range.
    pub start: Range<usize>,
    /// `goal`'s byte range.
    pub goal: Range<usize>,
    /// Each query's start and goal byte ranges.
    pub queries: Vec<(Range<usize>, Range<usize>)>,
}

/// A validated map.
#[derive(Debug, Clone, PartialEq)]
pub struct Map {
    /// The map's name (`name = "..."`).
    pub name: String,
    /// World bounds; positions are sampled inside them.
    pub bounds: Bounds,
    /// The robot (`[robot]`; a point by default).
    pub robot: RobotSpec,
    /// Start configuration, in the robot's coordinates.
    pub start: Vec<f64>,
    /// Goal configuration.
    pub goal: Vec<f64>,
    /// Distance to the goal under which a node may connect to it.
    pub goal_tolerance: f64,
    /// Obstacles, in file order, then the grid's blocked cells as rectangles; their index is
    /// the obstacle id used in events.
    pub obstacles: Vec<Obstacle>,
    /// The moving obstacles' motions (`motion` in `[[obstacles]]`), by obstacle index; the
    /// shapes in `obstacles` are where they are at time 0.
    pub motions: Vec<Motion>,
    /// The occupancy grid (`[grid]`), if the map has one; its cells are also in `obstacles`.
    pub grid: Option<OccupancyGrid>,
    /// Extra queries (`[[queries]]`), possibly empty.
    pub queries: Vec<Query>,
    /// The file's text, embedded verbatim in recordings.
    pub source: String,
    /// Where the map was read from (for messages); `None` for in-memory maps.
    pub path: Option<PathBuf>,
    /// Where the configurations were written (for messages).
    pub spans: ConfigSpans,
}

/// What is wrong with a map file. The `Display` text names the file, the position and the field.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// The file could not be read.
    #[error("{path}: cannot read map file: {error}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        error: std::io::Error,
    },
    /// A file the map is read from (an image, a foreign map format) is malformed.
    #[error("{path}: {message}")]
    Format {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A configuration given on the command line (`--start`, `--goal`) is not allowed.
    #[error("{option}: {message} (map {path})")]
    Endpoint {
        /// The option.
        option: &'static str,
        /// The map file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The TOML did not parse or did not have the expected shape (missing field, unknown shape, wrong type).
    #[error("{path}:{line}:{column}: {message}")]
    Syntax {
        /// The file.
        path: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What toml/serde said.
        message: String,
    },
    /// The map parsed but a value is not allowed (NaN, negative radius, start inside an obstacle, ...).
    #[error("{path}:{line}:{column}: field `{field}`: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The field at fault, as a dotted path (`obstacles[2].radius`).
        field: String,
        /// What is wrong.
        message: String,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBounds {
    min: Spanned<[f64; 2]>,
    max: Spanned<[f64; 2]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawQuery {
    start: Spanned<Vec<f64>>,
    goal: Spanned<Vec<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMap {
    name: Option<Spanned<String>>,
    bounds: Spanned<RawBounds>,
    robot: Option<Spanned<robot::RawRobot>>,
    start: Spanned<Vec<f64>>,
    goal: Spanned<Vec<f64>>,
    goal_tolerance: Option<Spanned<f64>>,
    #[serde(default)]
    obstacles: Vec<Spanned<obstacle::RawObstacle>>,
    #[serde(default)]
    queries: Vec<Spanned<RawQuery>>,
    grid: Option<Spanned<grid::RawGrid>>,
}

/// A configuration as TOML text, every number written so it reads back the same.
fn configuration_text(q: &[f64]) -> String {
    format!("[{}]", q.iter().map(|c| format!("{c:?}")).collect::<Vec<_>>().join(", "))
}

/// 1-based (line, column) of a byte offset in `text`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let upto = &text[..offset.min(text.len())];
    let line = upto.matches('\n').count() + 1;
    let column = upto.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// The largest coordinate magnitude accepted: squares of differences of coordinates (distances,
/// areas, the segment tests) then stay finite in f64.
pub const MAX_COORDINATE: f64 = 1e150;

/// The most vertices a polygon may have (its self-intersection check is quadratic).
pub const MAX_POLYGON_POINTS: usize = 10_000;

/// Collects validation failures with their positions.
pub(crate) struct Validator<'a> {
    path: &'a str,
    text: &'a str,
}

impl Validator<'_> {
    /// A positioned error about `field` at byte range `span`.
    pub(crate) fn err<T>(
        &self,
        span: std::ops::Range<usize>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Result<T, MapError> {
        let (line, column) = line_col(self.text, span.start);
        Err(MapError::Invalid {
            path: self.path.to_string(),
            line,
            column,
            field: field.into(),
            message: message.into(),
        })
    }

    pub(crate) fn point(&self, p: &Spanned<[f64; 2]>, field: &str) -> Result<[f64; 2], MapError> {
        let v = *p.get_ref();
        if !v.iter().all(|c| c.is_finite()) {
            return self.err(p.span(), field, format!("coordinates must be finite numbers, got {v:?}"));
        }
        if !v.iter().all(|c| c.abs() <= MAX_COORDINATE) {
            return self.err(
                p.span(),
                field,
                format!(
                    "coordinates must lie within ±{MAX_COORDINATE:e} (squared distances must stay finite), got {v:?}"
                ),
            );
        }
        Ok(v)
    }

    /// A configuration of `robot`: the right number of finite coordinates; headings wrapped
    /// into (-pi, pi]; joint angles wrapped, or inside the joint's limits.
    pub(crate) fn configuration(
        &self,
        p: &Spanned<Vec<f64>>,
        field: &str,
        robot: &RobotSpec,
    ) -> Result<Vec<f64>, MapError> {
        let q = p.get_ref();
        if q.len() != robot.dimension() {
            return self.err(
                p.span(),
                field,
                format!(
                    "a {} robot's configuration is {} ({} numbers), got {} numbers",
                    robot.kind(),
                    robot.configuration_form(),
                    robot.dimension(),
                    q.len()
                ),
            );
        }
        if !q.iter().all(|c| c.is_finite() && c.abs() <= MAX_COORDINATE) {
            return self.err(
                p.span(),
                field,
                format!("coordinates must be finite numbers within ±{MAX_COORDINATE:e}, got {q:?}"),
            );
        }
        let mut q = q.clone();
        match robot {
            RobotSpec::Point | RobotSpec::Disk { .. } => {}
            RobotSpec::Polygon { .. } => q[2] = crate::angle::wrap_angle(q[2]),
            RobotSpec::Car(car) => {
                q[2] = crate::angle::wrap_angle(q[2]);
                if !(car.v_min <= q[3] && q[3] <= car.v_max) {
                    return self.err(
                        p.span(),
                        format!("{field}[3]"),
                        format!("speed {} lies outside [v_min, v_max] = [{}, {}]", q[3], car.v_min, car.v_max),
                    );
                }
            }
            RobotSpec::Arm(arm) => {
                for (i, a) in q.iter_mut().enumerate() {
                    match arm.limit(i) {
                        Some([lo, hi]) if !(lo <= *a && *a <= hi) => {
                            return self.err(
                                p.span(),
                                format!("{field}[{i}]"),
                                format!("joint {i} angle {a} lies outside its limits [{lo}, {hi}]"),
                            );
                        }
                        Some(_) => {}
                        None => *a = crate::angle::wrap_angle(*a),
                    }
                }
            }
        }
        Ok(q)
    }

    pub(crate) fn positive(&self, x: &Spanned<f64>, field: &str) -> Result<f64, MapError> {
        let v = *x.get_ref();
        if !v.is_finite() || v <= 0.0 {
            return self.err(x.span(), field, format!("must be a finite number > 0, got {v}"));
        }
        Ok(v)
    }
}

/// Start and goal given apart from the map file (`--start`, `--goal`): they replace the map's
/// own, and are the only endpoints an imported grid map has.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Endpoints {
    /// The start configuration.
    pub start: Option<Vec<f64>>,
    /// The goal configuration.
    pub goal: Option<Vec<f64>>,
}

impl Map {
    /// Reads and validates a map file: rrtrace TOML, or (by extension) a ROS map_server
    /// `.yaml` or a MovingAI `.map`, which need start and goal from [`Map::load_with`].
    pub fn load(path: impl AsRef<Path>) -> Result<Map, MapError> {
        Map::load_with(path, &Endpoints::default())
    }

    /// [`Map::load`] with `endpoints` replacing the map's start and goal. The map's text (what
    /// recordings embed) is rewritten to hold them, so a replay plans the same problem.
    pub fn load_with(path: impl AsRef<Path>, endpoints: &Endpoints) -> Result<Map, MapError> {
        let path = path.as_ref();
        let origin = path.display().to_string();
        let format = import::MapFormat::of(path);
        let text = match format {
            import::MapFormat::Toml => {
                let text =
                    std::fs::read_to_string(path).map_err(|error| MapError::Io { path: origin.clone(), error })?;
                if endpoints == &Endpoints::default() {
                    text
                } else {
                    // Splice the new configurations into the text where the old ones stand.
                    let map = Map::parse(&text, &origin)?;
                    let mut pieces =
                        vec![(map.spans.start.clone(), &endpoints.start), (map.spans.goal.clone(), &endpoints.goal)];
                    pieces.sort_by_key(|(span, _)| std::cmp::Reverse(span.start));
                    let mut text = text;
                    for (span, q) in pieces {
                        if let Some(q) = q {
                            text.replace_range(span, &configuration_text(q));
                        }
                    }
                    text
                }
            }
            import::MapFormat::RosYaml | import::MapFormat::MovingAi => {
                let grid = match format {
                    import::MapFormat::RosYaml => import::read_ros(path)?,
                    _ => import::read_movingai(path)?,
                };
                let missing = |option: &'static str| MapError::Endpoint {
                    option,
                    path: origin.clone(),
                    message: format!("a {} has no start or goal: give --start and --goal", format.describe()),
                };
                let start = endpoints.start.as_ref().ok_or_else(|| missing("--start"))?;
                let goal = endpoints.goal.as_ref().ok_or_else(|| missing("--goal"))?;
                grid.to_map_text(start, goal)
            }
        };
        let mut map = Map::parse(&text, &origin).map_err(|e| match e {
            // An error about a configuration given on the command line names the option.
            MapError::Invalid { field, message, .. }
                if (field.starts_with("start") && endpoints.start.is_some())
                    || (field.starts_with("goal") && endpoints.goal.is_some()) =>
            {
                MapError::Endpoint {
                    option: if field.starts_with("start") { "--start" } else { "--goal" },
                    path: origin.clone(),
                    message,
                }
            }
            other => other,
        })?;
        map.path = Some(path.to_path_buf());
        Ok(map)
    }

    /// Whether any obstacle moves.
    pub fn is_dynamic(&self) -> bool {
        !self.motions.is_empty()
    }

    /// The obstacles where they are at time `t` (static ones as written).
    pub fn obstacles_at(&self, t: f64) -> Vec<Obstacle> {
        let mut out = self.obstacles.clone();
        for m in &self.motions {
            if let Some(o) = out.get_mut(m.obstacle) {
                *o = o.translated(m.offset_at(t));
            }
        }
        out
    }

    /// Parses and validates map text; `origin` names it in error messages.
    pub fn parse(text: &str, origin: &str) -> Result<Map, MapError> {
        let raw: RawMap = toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map_or((1, 1), |s| line_col(text, s.start));
            MapError::Syntax { path: origin.to_string(), line, column, message: e.message().to_string() }
        })?;
        let v = Validator { path: origin, text };
        let b = raw.bounds.get_ref();
        let bounds = Bounds { min: v.point(&b.min, "bounds.min")?, max: v.point(&b.max, "bounds.max")? };
        if !(bounds.min[0] < bounds.max[0] && bounds.min[1] < bounds.max[1]) {
            return v.err(
                raw.bounds.span(),
                "bounds",
                format!("empty or inverted: min {:?} must be below max {:?} on both axes", bounds.min, bounds.max),
            );
        }
        let goal_tolerance = match &raw.goal_tolerance {
            Some(t) => v.positive(t, "goal_tolerance")?,
            None => DEFAULT_GOAL_TOLERANCE,
        };
        let mut obstacles = raw
            .obstacles
            .iter()
            .enumerate()
            .map(|(i, o)| o.get_ref().validate(&v, &format!("obstacles[{i}]"), o.span()))
            .collect::<Result<Vec<_>, _>>()?;
        let motions = raw
            .obstacles
            .iter()
            .enumerate()
            .filter_map(|(i, o)| o.get_ref().validate_motion(&v, &format!("obstacles[{i}]"), i).transpose())
            .collect::<Result<Vec<_>, _>>()?;
        let grid = raw.grid.as_ref().map(|g| g.get_ref().validate(&v)).transpose()?;
        if let Some(g) = &grid {
            obstacles.extend(g.blocked_rects());
        }
        let robot = match &raw.robot {
            Some(r) => r.get_ref().validate(&v, r.span())?,
            None => RobotSpec::Point,
        };
        let check_free = |p: &Spanned<Vec<f64>>, field: &str| -> Result<Vec<f64>, MapError> {
            let q = v.configuration(p, field, &robot)?;
            if matches!(
                robot,
                RobotSpec::Point | RobotSpec::Disk { .. } | RobotSpec::Polygon { .. } | RobotSpec::Car(_)
            ) {
                let xy = [q[0], q[1]];
                if !bounds.contains(xy) {
                    return v.err(
                        p.span(),
                        field,
                        format!("{xy:?} lies outside the bounds {:?}..{:?}", bounds.min, bounds.max),
                    );
                }
            }
            if robot == RobotSpec::Point {
                let xy = [q[0], q[1]];
                if let Some(i) = obstacles.iter().position(|o| o.contains_point(xy)) {
                    return v.err(
                        p.span(),
                        field,
                        format!("{xy:?} lies inside obstacle {i} ({})", obstacles[i].shape_name()),
                    );
                }
            }
            Ok(q)
        };
        let start = check_free(&raw.start, "start")?;
        let goal = check_free(&raw.goal, "goal")?;
        let queries = raw
            .queries
            .iter()
            .enumerate()
            .map(|(i, q)| {
                let q = q.get_ref();
                Ok(Query {
                    start: check_free(&q.start, &format!("queries[{i}].start"))?,
                    goal: check_free(&q.goal, &format!("queries[{i}].goal"))?,
                })
            })
            .collect::<Result<Vec<_>, MapError>>()?;
        // Without `name`, the map is named after its file (`maps/corridor.toml` → `corridor`).
        let name = match &raw.name {
            Some(n) if n.get_ref().trim().is_empty() => return v.err(n.span(), "name", "must not be empty"),
            Some(n) => n.get_ref().trim().to_string(),
            None => Path::new(origin).file_stem().map_or("map".into(), |s| s.to_string_lossy().into_owned()),
        };
        let spans = ConfigSpans {
            origin: origin.to_string(),
            start: raw.start.span(),
            goal: raw.goal.span(),
            queries: raw.queries.iter().map(|q| (q.get_ref().start.span(), q.get_ref().goal.span())).collect(),
        };
        Ok(Map {
            name,
            bounds,
            robot,
            start,
            goal,
            goal_tolerance,
            obstacles,
            motions,
            grid,
            queries,
            source: text.to_string(),
            path: None,
            spans,
        })
    }

    /// A positioned error about `field`, written at byte range `span` of this map's text
    /// (see [`ConfigSpans`]).
    pub fn invalid(&self, span: &Range<usize>, field: impl Into<String>, message: impl Into<String>) -> MapError {
        let (line, column) = line_col(&self.source, span.start);
        MapError::Invalid {
            path: self.spans.origin.clone(),
            line,
            column,
            field: field.into(),
            message: message.into(),
        }
    }

    /// Where the map came from, for messages.
    pub fn origin(&self) -> String {
        self.path.as_ref().map_or_else(|| format!("<map {}>", self.name), |p| p.display().to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str =
        "name = \"t\"\nbounds = { min = [0.0, 0.0], max = [10.0, 10.0] }\nstart = [0.5, 0.5]\ngoal = [9.5, 9.5]\n";

    fn err(extra: &str) -> String {
        match Map::parse(&format!("{BASE}{extra}"), "m.toml") {
            Ok(_) => panic!("expected an error for {extra:?}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn parses_all_shapes() {
        let m = Map::parse(
            &format!(
                "{BASE}[[obstacles]]\nshape = \"circle\"\ncenter = [3.0, 3.0]\nradius = 1.0\n\
                 [[obstacles]]\nshape = \"rect\"\nmin = [5.0, 1.0]\nmax = [6.0, 2.0]\n\
                 [[obstacles]]\nshape = \"polygon\"\npoints = [[1.0, 6.0], [3.0, 6.0], [3.0, 8.0], [2.0, 7.0], [1.0, 8.0]]\n\
                 [[obstacles]]\nshape = \"segment\"\na = [7.0, 5.0]\nb = [8.0, 9.0]\n"
            ),
            "m.toml",
        )
        .unwrap();
        assert_eq!(m.obstacles.len(), 4);
        assert_eq!(m.goal_tolerance, DEFAULT_GOAL_TOLERANCE);
    }

    #[test]
    fn errors_name_position_and_field() {
        let e = err("[[obstacles]]\nshape = \"blob\"\n");
        assert!(e.starts_with("m.toml:6:"), "{e}");
        assert!(e.contains("blob"), "{e}");
        let e = err("[[obstacles]]\nshape = \"circle\"\ncenter = [1.0, 1.0]\nradius = -1.0\n");
        assert!(e.contains("m.toml:8:") && e.contains("obstacles[0].radius"), "{e}");
        let e = err("[[obstacles]]\nshape = \"circle\"\ncenter = [1.0, nan]\nradius = 1.0\n");
        assert!(e.contains("obstacles[0].center") && e.contains("finite"), "{e}");
        let e = err("[[obstacles]]\nshape = \"circle\"\nradius = 1.0\n");
        assert!(e.contains("center"), "{e}");
        let e = err("[[obstacles]]\nshape = \"circle\"\ncenter = [0.5, 0.7]\nradius = 1.0\n");
        assert!(e.contains("field `start`") && e.contains("inside obstacle 0"), "{e}");
        let e = Map::parse(
            "name = \"t\"\nbounds = { min = [0.0, 0.0], max = [0.0, 10.0] }\nstart = [0.5, 0.5]\ngoal = [9.5, 9.5]\n",
            "m.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("field `bounds`") && e.contains("inverted"), "{e}");
        let e = Map::parse(
            "name = \"t\"\nbounds = { min = [0.0, 0.0], max = [10.0, 10.0] }\nstart = [0.5, 0.5]\ngoal = [19.5, 9.5]\n",
            "m.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("m.toml:4:") && e.contains("field `goal`") && e.contains("outside"), "{e}");
    }
}
