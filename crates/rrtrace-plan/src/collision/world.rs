//! Obstacles as parry2d shapes with a BVH broad phase.

use super::{Collision, MotionChecker};
use crate::map::obstacle_geometry::{is_convex, point_in_polygon, segment_hits_circle};
use crate::map::Obstacle;
use parry2d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::partitioning::{Bvh, BvhBuildStrategy};
use parry2d_f64::query::{intersection_test, Ray, RayCast};
use parry2d_f64::shape::{Ball, ConvexPolygon, Cuboid, Polyline, Segment, Shape};

enum Part {
    /// A disc: verdict by the tutorial's exact formula, contact point by parry's ray cast.
    Circle { center: [f64; 2], radius: f64, ball: Ball },
    /// A convex shape (rect, convex polygon) or a wall segment, placed at `pose`.
    Convex { shape: Box<dyn Shape>, pose: Pose },
    /// A non-convex polygon: its closed boundary plus an inside test.
    Concave { points: Vec<[f64; 2]>, boundary: Polyline },
}

/// The axis-aligned box with corners `a` and `b` (in any order).
fn corner_aabb(a: [f64; 2], b: [f64; 2]) -> Aabb {
    Aabb::new(Vector::new(a[0].min(b[0]), a[1].min(b[1])), Vector::new(a[0].max(b[0]), a[1].max(b[1])))
}

fn v(p: [f64; 2]) -> Vector {
    Vector::new(p[0], p[1])
}

/// Whether the segment `a`-`b` comes within `radius` of obstacle `o` (closed forms).
fn segment_within(o: &Obstacle, a: [f64; 2], b: [f64; 2], radius: f64) -> bool {
    match o {
        Obstacle::Segment { a: c, b: d } if radius <= 0.0 => super::segment::segments_intersect(a, b, *c, *d),
        _ => segment_distance(o, a, b) <= radius,
    }
}

/// The distance from the segment `a`-`b` to obstacle `o` (0 when they meet; closed forms).
#[inline]
fn segment_distance(o: &Obstacle, a: [f64; 2], b: [f64; 2]) -> f64 {
    use super::segment::{segment_disc_distance, segment_polygon_distance, segment_segment_distance};
    match o {
        Obstacle::Circle { center, radius } => segment_disc_distance(a, b, *center, *radius),
        Obstacle::Segment { a: c, b: d } => segment_segment_distance(a, b, *c, *d),
        Obstacle::Rect { min, max } => {
            segment_polygon_distance(a, b, &[*min, [max[0], min[1]], *max, [min[0], max[1]]])
        }
        Obstacle::Polygon { points } => segment_polygon_distance(a, b, points),
    }
}

/// A map's obstacles, ready for queries. Obstacle ids are map-file indices.
pub struct ObstacleWorld {
    parts: Vec<Part>,
    /// The obstacles as the map gives them (for the closed-form segment queries).
    obstacles: Vec<Obstacle>,
    /// Each obstacle's bounding box, `[min, max]`.
    boxes: Vec<[[f64; 2]; 2]>,
    /// A point of each obstacle (inside it, or on it for a segment).
    probes: Vec<[f64; 2]>,
    bvh: Bvh,
}

impl std::fmt::Debug for ObstacleWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ObstacleWorld {{ {} obstacles }}", self.parts.len())
    }
}

impl ObstacleWorld {
    /// Builds shapes and the broad phase for `obstacles`.
    pub fn new(obstacles: &[Obstacle]) -> Self {
        let parts: Vec<Part> = obstacles
            .iter()
            .map(|o| match o {
                Obstacle::Circle { center, radius } => {
                    Part::Circle { center: *center, radius: *radius, ball: Ball::new(*radius) }
                }
                Obstacle::Rect { min, max } => Part::Convex {
                    shape: Box::new(Cuboid::new(Vector::new((max[0] - min[0]) / 2.0, (max[1] - min[1]) / 2.0))),
                    pose: Pose::from_translation(Vector::new((min[0] + max[0]) / 2.0, (min[1] + max[1]) / 2.0)),
                },
                Obstacle::Segment { a, b } => {
                    Part::Convex { shape: Box::new(Segment::new(v(*a), v(*b))), pose: Pose::IDENTITY }
                }
                Obstacle::Polygon { points } => {
                    let verts: Vec<Vector> = points.iter().map(|p| v(*p)).collect();
                    match is_convex(points).then(|| ConvexPolygon::from_convex_hull(&verts)).flatten() {
                        Some(poly) => Part::Convex { shape: Box::new(poly), pose: Pose::IDENTITY },
                        None => {
                            let n = verts.len() as u32;
                            let idx = (0..n).map(|i| [i, (i + 1) % n]).collect();
                            Part::Concave { points: points.clone(), boundary: Polyline::new(verts, Some(idx)) }
                        }
                    }
                }
            })
            .collect();
        let aabbs: Vec<Aabb> = obstacles
            .iter()
            .map(|o| {
                let (lo, hi) = o.aabb();
                Aabb::new(v(lo), v(hi))
            })
            .collect();
        let bvh = Bvh::from_leaves(BvhBuildStrategy::default(), &aabbs);
        let probes = obstacles
            .iter()
            .map(|o| match o {
                Obstacle::Circle { center, .. } => *center,
                Obstacle::Rect { min, max } => [(min[0] + max[0]) / 2.0, (min[1] + max[1]) / 2.0],
                Obstacle::Segment { a, .. } => *a,
                Obstacle::Polygon { points } => {
                    let n = points.len().max(1) as f64;
                    let (x, y) = points.iter().fold((0.0, 0.0), |(x, y), p| (x + p[0], y + p[1]));
                    if is_convex(points) {
                        [x / n, y / n]
                    } else {
                        points.first().copied().unwrap_or([0.0, 0.0])
                    }
                }
            })
            .collect();
        let boxes = obstacles
            .iter()
            .map(|o| {
                let (lo, hi) = o.aabb();
                [lo, hi]
            })
            .collect();
        ObstacleWorld { parts, obstacles: obstacles.to_vec(), boxes, probes, bvh }
    }

    /// The distance from the segment `a`-`b` to the nearest obstacle, when below `cutoff` (0
    /// when touching or inside), else `cutoff`; with the obstacle measured to (the lowest id
    /// among equally near ones). Closed forms behind the BVH: what an arm's links ask.
    pub fn segment_clearance(&self, a: [f64; 2], b: [f64; 2], cutoff: f64) -> (f64, Option<u32>) {
        let cutoff = cutoff.max(0.0);
        let (lo, hi) = ([a[0].min(b[0]), a[1].min(b[1])], [a[0].max(b[0]), a[1].max(b[1])]);
        let query = Aabb::new(Vector::new(lo[0], lo[1]), Vector::new(hi[0], hi[1])).loosened(cutoff);
        let gap = |i: u32| {
            let [blo, bhi] = self.boxes[i as usize];
            let gx = (blo[0] - hi[0]).max(lo[0] - bhi[0]).max(0.0);
            let gy = (blo[1] - hi[1]).max(lo[1] - bhi[1]).max(0.0);
            (gx * gx + gy * gy).sqrt()
        };
        let mut best = (cutoff, None::<u32>);
        let consider = |best: &mut (f64, Option<u32>), i: u32| {
            let d = segment_distance(&self.obstacles[i as usize], a, b);
            if d < best.0 || (d == best.0 && best.1.is_some_and(|j| i < j)) {
                *best = (d, Some(i));
            }
        };
        // The candidates nearest by their boxes first, so that the best distance falls fast
        // and the gap between boxes (a lower bound) rules out the rest unmeasured.
        const SORTED: usize = 48;
        let mut near = [(0.0f64, 0u32); SORTED];
        let mut count = 0;
        for i in self.bvh.intersect_aabb(&query) {
            let g = gap(i);
            if g > best.0 {
                continue;
            }
            if count == SORTED {
                consider(&mut best, i);
                continue;
            }
            let mut k = count;
            while k > 0 && near[k - 1].0 > g {
                near[k] = near[k - 1];
                k -= 1;
            }
            near[k] = (g, i);
            count += 1;
        }
        for &(g, i) in &near[..count] {
            if g > best.0 {
                break;
            }
            consider(&mut best, i);
        }
        best
    }

    /// The lowest-id obstacle within `radius` of the segment `a`-`b` (a capsule of that radius
    /// touching it), if any.
    pub fn capsule_first_hit(&self, a: [f64; 2], b: [f64; 2], radius: f64) -> Option<u32> {
        let (lo, hi) = ([a[0].min(b[0]), a[1].min(b[1])], [a[0].max(b[0]), a[1].max(b[1])]);
        let query = Aabb::new(Vector::new(lo[0], lo[1]), Vector::new(hi[0], hi[1])).loosened(radius.max(0.0));
        self.bvh.intersect_aabb(&query).filter(|&i| segment_within(&self.obstacles[i as usize], a, b, radius)).min()
    }

    /// Number of obstacles.
    pub fn len(&self) -> usize {
        self.parts.len()
    }

    /// Whether there are no obstacles.
    pub fn is_empty(&self) -> bool {
        self.parts.is_empty()
    }

    /// The obstacle parts whose boxes touch `aabb`.
    fn candidates<'s>(&'s self, aabb: &'s Aabb) -> impl Iterator<Item = usize> + 's {
        self.bvh.intersect_aabb(aabb).map(|i| i as usize)
    }

    fn part_hits(&self, part: &Part, a: [f64; 2], b: [f64; 2]) -> bool {
        match part {
            Part::Circle { center, radius, .. } => segment_hits_circle(a, b, *center, *radius),
            Part::Convex { shape, pose } => {
                if a == b {
                    return shape.contains_point(pose, v(a));
                }
                let seg = Segment::new(v(a), v(b));
                intersection_test(&Pose::IDENTITY, &seg, pose, shape.as_ref()).map_or(true, |r| r.intersecting)
            }
            Part::Concave { points, boundary } => {
                if point_in_polygon(a, points) {
                    return true;
                }
                if a == b {
                    return false;
                }
                let seg = Segment::new(v(a), v(b));
                intersection_test(&Pose::IDENTITY, &seg, &Pose::IDENTITY, boundary).map_or(true, |r| r.intersecting)
            }
        }
    }

    /// Fraction along `a`-`b` where it first enters the part (0 if `a` is inside).
    fn entry_time(&self, part: &Part, a: [f64; 2], b: [f64; 2]) -> Option<f64> {
        let ray = Ray::new(v(a), v(b) - v(a));
        match part {
            Part::Circle { center, ball, .. } => ball.cast_ray(&Pose::from_translation(v(*center)), &ray, 1.0, true),
            Part::Convex { shape, pose } => shape.cast_ray(pose, &ray, 1.0, true),
            Part::Concave { points, boundary } => {
                if point_in_polygon(a, points) {
                    Some(0.0)
                } else {
                    boundary.cast_ray(&Pose::IDENTITY, &ray, 1.0, false)
                }
            }
        }
    }

    /// Obstacles whose bounding box meets `aabb`, in increasing id order.
    fn candidates_in(&self, aabb: &Aabb) -> Vec<usize> {
        let mut ids: Vec<usize> = self.bvh.intersect_aabb(aabb).map(|i| i as usize).collect();
        ids.sort_unstable();
        ids
    }

    /// Whether `shape` at `pose` touches obstacle `i`; `probe` is a point of the shape (it
    /// catches a shape lying wholly inside a non-convex obstacle).
    fn shape_hits(&self, i: usize, shape: &dyn Shape, pose: &Pose, probe: [f64; 2]) -> bool {
        let touching =
            |p2: &Pose, s2: &dyn Shape| intersection_test(pose, shape, p2, s2).map_or(true, |r| r.intersecting);
        match &self.parts[i] {
            Part::Circle { center, ball, .. } => touching(&Pose::from_translation(v(*center)), ball),
            Part::Convex { shape: s2, pose: p2 } => touching(p2, s2.as_ref()),
            Part::Concave { points, boundary } => {
                point_in_polygon(probe, points) || touching(&Pose::IDENTITY, boundary)
            }
        }
    }

    /// The distance from `shape` at `pose` to obstacle `i` (0 when touching or overlapping).
    fn shape_distance(&self, i: usize, shape: &dyn Shape, pose: &Pose, probe: [f64; 2]) -> f64 {
        let dist = |p2: &Pose, s2: &dyn Shape| {
            // An unsupported pair counts as touching: never report more clearance than known.
            parry2d_f64::query::distance(pose, shape, p2, s2).map_or(0.0, |d| d.distance.max(0.0))
        };
        match &self.parts[i] {
            Part::Circle { center, ball, .. } => dist(&Pose::from_translation(v(*center)), ball),
            Part::Convex { shape: s2, pose: p2 } => dist(p2, s2.as_ref()),
            Part::Concave { points, boundary } => {
                if point_in_polygon(probe, points) {
                    0.0
                } else {
                    dist(&Pose::IDENTITY, boundary)
                }
            }
        }
    }

    /// Whether `shape` at `pose` touches no obstacle (`probe`: any point of the shape).
    pub fn shape_free(&self, shape: &dyn Shape, pose: &Pose, probe: [f64; 2]) -> bool {
        let aabb = shape.compute_aabb(pose);
        self.candidates_in(&aabb).into_iter().all(|i| !self.shape_hits(i, shape, pose, probe))
    }

    /// The lowest-id obstacle `shape` at `pose` touches.
    pub fn shape_first_hit(&self, shape: &dyn Shape, pose: &Pose, probe: [f64; 2]) -> Option<u32> {
        let aabb = shape.compute_aabb(pose);
        self.candidates_in(&aabb).into_iter().find(|&i| self.shape_hits(i, shape, pose, probe)).map(|i| i as u32)
    }

    /// The distance from `shape` at `pose` to the nearest obstacle, when it is below `cutoff`
    /// (0 when touching), else `cutoff`. With the obstacle it was measured to.
    pub fn shape_clearance(&self, shape: &dyn Shape, pose: &Pose, probe: [f64; 2], cutoff: f64) -> (f64, Option<u32>) {
        let aabb = shape.compute_aabb(pose).loosened(cutoff.max(0.0));
        let mut best = (cutoff, None);
        for i in self.candidates_in(&aabb) {
            let d = self.shape_distance(i, shape, pose, probe);
            if d < best.0 {
                best = (d, Some(i as u32));
                if d <= 0.0 {
                    break;
                }
            }
        }
        best
    }

    /// The narrowest gap wider than `wider_than` and at most `up_to`: the distance between
    /// two obstacles, or between an obstacle and a side of `bounds` (`[min, max]`), that a
    /// robot `wider_than` across could pass through. Pairs farther apart than `up_to` are not
    /// looked at (the broad phase bounds the work). `None` when no gap is in that range.
    pub fn narrowest_gap(&self, bounds: [[f64; 2]; 2], wider_than: f64, up_to: f64) -> Option<f64> {
        let [lo, hi] = bounds;
        let sides = [[lo, [hi[0], lo[1]]], [[hi[0], lo[1]], hi], [hi, [lo[0], hi[1]]], [[lo[0], hi[1]], lo]];
        let sides: Vec<Segment> = sides.iter().map(|[a, b]| Segment::new(v(*a), v(*b))).collect();
        let mut best: Option<f64> = None;
        let mut consider = |d: f64| {
            if d > wider_than && d <= up_to && best.is_none_or(|b| d < b) {
                best = Some(d);
            }
        };
        for (i, part) in self.parts.iter().enumerate() {
            let probe = self.probes[i];
            let (shape, pose): (&dyn Shape, Pose) = match part {
                Part::Circle { center, ball, .. } => (ball, Pose::from_translation(v(*center))),
                Part::Convex { shape, pose } => (shape.as_ref(), *pose),
                Part::Concave { boundary, .. } => (boundary, Pose::IDENTITY),
            };
            let aabb = shape.compute_aabb(&pose).loosened(up_to.max(0.0));
            for j in self.candidates_in(&aabb).into_iter().filter(|&j| j > i) {
                consider(self.shape_distance(j, shape, &pose, probe));
            }
            for side in &sides {
                let d = parry2d_f64::query::distance(&pose, shape, &Pose::IDENTITY, side).map_or(0.0, |d| d.distance);
                consider(d);
            }
        }
        best
    }

    /// Whether segment `a`-`b` touches any obstacle.
    pub fn segment_free(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        self.candidates(&corner_aabb(a, b)).all(|i| !self.part_hits(&self.parts[i], a, b))
    }

    /// Whether the closed axis-aligned rectangle `min`-`max` touches no obstacle (grid
    /// planners: a cell is blocked if any obstacle touches it).
    pub fn rect_free(&self, min: [f64; 2], max: [f64; 2]) -> bool {
        let half = Vector::new((max[0] - min[0]) / 2.0, (max[1] - min[1]) / 2.0);
        let centre = [(min[0] + max[0]) / 2.0, (min[1] + max[1]) / 2.0];
        let cell = Cuboid::new(half);
        let cell_pose = Pose::from_translation(v(centre));
        self.candidates(&corner_aabb(min, max)).all(|i| match &self.parts[i] {
            Part::Circle { center, radius, .. } => {
                let q = [center[0].clamp(min[0], max[0]), center[1].clamp(min[1], max[1])];
                let (dx, dy) = (q[0] - center[0], q[1] - center[1]);
                dx * dx + dy * dy > radius * radius
            }
            Part::Convex { shape, pose } => {
                !intersection_test(&cell_pose, &cell, pose, shape.as_ref()).map_or(true, |r| r.intersecting)
            }
            Part::Concave { points, boundary } => {
                !point_in_polygon(centre, points)
                    && !intersection_test(&cell_pose, &cell, &Pose::IDENTITY, boundary).map_or(true, |r| r.intersecting)
            }
        })
    }

    /// Whether every obstacle is farther than `margin` from the rectangle `min`-`max`.
    pub fn rect_clear_by(&self, min: [f64; 2], max: [f64; 2], margin: f64) -> bool {
        let cell = Cuboid::new(Vector::new((max[0] - min[0]) / 2.0, (max[1] - min[1]) / 2.0));
        let pose = Pose::from_translation(Vector::new((min[0] + max[0]) / 2.0, (min[1] + max[1]) / 2.0));
        self.shape_clearance(&cell, &pose, min, margin * 2.0 + 1.0).0 > margin
    }

    /// The obstacle `a`-`b` enters first (lowest id on ties), with the entry point.
    pub fn segment_first_hit(&self, a: [f64; 2], b: [f64; 2]) -> Option<Collision> {
        let mut best: Option<(f64, usize, Option<[f64; 2]>)> = None;
        let aabb = corner_aabb(a, b);
        let mut ids: Vec<usize> = self.candidates(&aabb).filter(|&i| self.part_hits(&self.parts[i], a, b)).collect();
        ids.sort_unstable();
        for i in ids {
            let t = self.entry_time(&self.parts[i], a, b);
            let contact = t.map(|t| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
            let key = t.unwrap_or(f64::INFINITY);
            if best.as_ref().is_none_or(|(bt, _, _)| key < *bt) {
                best = Some((key, i, contact));
            }
        }
        best.map(|(_, i, contact)| Collision { obstacle: Some(i as u32), contact })
    }
}

/// A point robot: states are `[x, y]`, motions are straight segments.
#[derive(Debug)]
pub struct PointRobot<'w> {
    /// The obstacles.
    pub world: &'w ObstacleWorld,
}

impl MotionChecker<[f64; 2]> for PointRobot<'_> {
    fn state_free(&self, q: &[f64; 2]) -> bool {
        self.world.segment_free(*q, *q)
    }
    fn motion_free(&self, a: &[f64; 2], b: &[f64; 2]) -> bool {
        self.world.segment_free(*a, *b)
    }
    fn first_collision(&self, a: &[f64; 2], b: &[f64; 2]) -> Option<Collision> {
        self.world.segment_first_hit(*a, *b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world() -> ObstacleWorld {
        ObstacleWorld::new(&[
            Obstacle::Circle { center: [3.0, 3.0], radius: 1.0 },
            Obstacle::Rect { min: [5.0, 0.0], max: [6.0, 2.0] },
            Obstacle::Segment { a: [8.0, 0.0], b: [8.0, 5.0] },
            Obstacle::Polygon { points: vec![[0.0, 6.0], [4.0, 6.0], [4.0, 9.0], [2.0, 7.0], [0.0, 9.0]] },
        ])
    }

    #[test]
    fn every_shape_blocks_and_frees() {
        let w = world();
        assert!(!w.segment_free([0.0, 3.0], [6.0, 3.0])); // through the circle
        assert!(w.segment_free([0.0, 4.5], [4.5, 4.5]));
        assert!(!w.segment_free([4.0, 1.0], [7.0, 1.0])); // through the rect
        assert!(!w.segment_free([7.5, 1.0], [8.5, 1.0])); // through the thin wall
        assert!(w.segment_free([8.5, 1.0], [9.5, 1.0]));
        assert!(!w.segment_free([1.0, 5.0], [1.0, 7.0])); // into the concave polygon
        assert!(w.segment_free([2.0, 8.5], [2.0, 9.5])); // in its notch, above the reflex vertex
        assert!(!w.segment_free([1.0, 7.0], [1.0, 7.0])); // a point inside it
    }

    #[test]
    fn touching_counts_as_collision() {
        let w = world();
        assert!(!w.segment_free([0.0, 4.0], [6.0, 4.0])); // tangent to the circle
        assert!(!w.segment_free([4.0, 2.0], [7.0, 2.0])); // along the rect's top edge
        assert!(!w.segment_free([7.0, 5.0], [9.0, 5.0])); // touching the wall's end
    }

    #[test]
    fn first_hit_reports_obstacle_and_entry_point() {
        let w = world();
        let c = w.segment_first_hit([0.0, 3.0], [9.0, 1.0]).unwrap();
        assert_eq!(c.obstacle, Some(0));
        let c = w.segment_first_hit([7.0, 1.0], [9.0, 1.0]).unwrap();
        assert_eq!(c.obstacle, Some(2));
        let p = c.contact.unwrap();
        assert!((p[0] - 8.0).abs() < 1e-12 && (p[1] - 1.0).abs() < 1e-12, "{p:?}");
        let c = w.segment_first_hit([0.0, 3.0], [2.5, 3.0]).unwrap();
        let p = c.contact.unwrap();
        assert!((p[0] - 2.0).abs() < 1e-12, "{p:?}");
        assert!(w.segment_first_hit([0.0, 4.5], [4.5, 4.5]).is_none());
    }

    #[test]
    fn parry_agrees_with_tutorial_formula_on_circles() {
        let ball = Ball::new(1.5);
        let pose = Pose::from_translation(Vector::new(3.0, 3.0));
        let mut r = crate::rng::ChaChaSource::new(1);
        use crate::rng::PlannerRng;
        let mut disagreements = 0;
        for _ in 0..20_000 {
            let a = [r.uniform(0.0, 6.0), r.uniform(0.0, 6.0)];
            let b = [a[0] + r.uniform(-1.0, 1.0), a[1] + r.uniform(-1.0, 1.0)];
            let ours = segment_hits_circle(a, b, [3.0, 3.0], 1.5);
            let seg = Segment::new(v(a), v(b));
            let parry = intersection_test(&Pose::IDENTITY, &seg, &pose, &ball).unwrap().intersecting;
            disagreements += usize::from(ours != parry);
        }
        assert_eq!(disagreements, 0);
    }
}
