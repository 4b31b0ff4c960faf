//! Nearest-neighbour search over tree nodes.
//!
//! [`KdTree`] is our own rather than a crate's (kiddo's, say): it must prune with metrics
//! that wrap around (headings, joint angles) and are weighted per coordinate, measure every
//! surviving candidate with the planner's own distance (CPython's `math.dist` for the point
//! robot, so runs match Python prototypes bit for bit), and break ties by id. `benches/`
//! keeps a bare kiddo loop as the yardstick for its speed.
//!
//! Both indexes answer with the node of smallest distance and, on ties, the smallest id
//! (the first minimum of a linear scan, as the tutorial's `min(range(n), key=...)`), so
//! switching index never changes a run.

mod kdtree;
mod linear;

pub use kdtree::KdTree;
pub use linear::LinearScan;

/// Which index a planner uses; recorded with the parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum NnKind {
    /// O(n) scan per query.
    Linear,
    /// Incremental k-d tree (needs a Euclidean space; other spaces fall back to the scan).
    #[default]
    KdTree,
}

/// An index of node coordinates, with ids `0..len` in insertion order.
///
/// `dist(id)` is the caller's distance from node `id` to the query: the space's metric,
/// which must equal the weighted norm of the index's [`AxisMetric`](crate::space::AxisMetric)s
/// up to rounding. The index finds candidates with its own copy of the coordinates and calls
/// `dist` only to decide among them, so answers are exactly the linear scan's under `dist`.
pub trait NearestNeighbors {
    /// Adds node `len()` at `coords`.
    fn insert(&mut self, coords: &[f64]);
    /// Removes node `id` (inserted at `coords`): no later query returns it. Ids are not reused.
    fn remove(&mut self, id: u32, coords: &[f64]);
    /// Number of nodes inserted (removed ones included).
    fn len(&self) -> usize;
    /// Whether nothing was inserted.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The nearest node to `query` under `dist`, smallest id on ties.
    fn nearest(&self, query: &[f64], dist: &dyn Fn(u32) -> f64) -> Option<(u32, f64)>;
    /// The nearest node to `query` under a `dist` that the index's axis norm only bounds from
    /// below (`dist(id) >= norm`, as a path length bounds a straight line: the car's Dubins and
    /// Reeds-Shepp metrics). Calls `dist` on every node whose bound could still beat the best
    /// so far; smallest id on ties, the linear scan's answer.
    fn nearest_bounded(&self, query: &[f64], dist: &dyn Fn(u32) -> f64) -> Option<(u32, f64)>;
    /// All nodes with `dist(id) <= radius`, in increasing id order.
    fn within(&self, query: &[f64], radius: f64, dist: &dyn Fn(u32) -> f64) -> Vec<u32>;
    /// The `k` nodes of smallest `(dist(id), id)`, in that order (fewer if there are fewer).
    fn k_nearest(&self, query: &[f64], k: usize, dist: &dyn Fn(u32) -> f64) -> Vec<(f64, u32)>;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{ChaChaSource, PlannerRng};
    use crate::space::python_dist;

    #[test]
    fn kd_tree_equals_linear_scan() {
        let mut rng = ChaChaSource::new(3);
        let mut pts: Vec<[f64; 2]> = Vec::new();
        let (mut lin, mut kd) = (LinearScan::default(), KdTree::new(2));
        for i in 0..3000 {
            // Coarse grid coordinates make exact distance ties common.
            let p = if i % 3 == 0 {
                [rng.below(20) as f64 * 0.5, rng.below(20) as f64 * 0.5]
            } else {
                [rng.uniform(0.0, 10.0), rng.uniform(0.0, 10.0)]
            };
            pts.push(p);
            lin.insert(&p);
            kd.insert(&p);
            let q = if i % 2 == 0 {
                [rng.below(20) as f64 * 0.5 + 0.25, rng.below(20) as f64 * 0.5]
            } else {
                [rng.uniform(-1.0, 11.0), rng.uniform(-1.0, 11.0)]
            };
            let dist = |id: u32| python_dist(&pts[id as usize], &q);
            assert_eq!(lin.nearest(&q, &dist), kd.nearest(&q, &dist), "query {i}");
            if i % 50 == 0 {
                assert_eq!(lin.within(&q, 0.7, &dist), kd.within(&q, 0.7, &dist));
                for k in [1, 5, 40] {
                    assert_eq!(lin.k_nearest(&q, k, &dist), kd.k_nearest(&q, k, &dist), "k {k} query {i}");
                }
            }
        }
    }

    /// The k-d tree under a weighted metric with wrapping angles (SE(2), joint spaces) gives
    /// exactly the linear scan's answers, including across the +-pi seam.
    #[test]
    fn kd_tree_equals_linear_scan_with_wrapping_metrics() {
        use crate::space::{JointSpace, Se2Space, StateSpace};
        let bounds = crate::map::Bounds { min: [0.0, 0.0], max: [10.0, 10.0] };
        let se2 = Se2Space::new(bounds, 2.5);
        let arm = JointSpace::new(crate::map::ArmSpec {
            base: [0.0, 0.0],
            links: vec![1.0; 4],
            link_radius: 0.0,
            self_collision: false,
            limits: None,
        });
        let mut rng = ChaChaSource::new(11);
        let mut pts3: Vec<[f64; 3]> = Vec::new();
        let mut pts7: Vec<Vec<f64>> = Vec::new();
        let (mut lin3, mut kd3) = (LinearScan::default(), KdTree::with_axes(se2.axis_metrics().unwrap()));
        let (mut lin7, mut kd7) = (LinearScan::default(), KdTree::with_axes(arm.axis_metrics().unwrap()));
        for i in 0..4000 {
            let mut p = se2.sample_uniform(&mut rng);
            if i % 4 == 0 {
                // Headings near the seam, where the short way round crosses +-pi.
                p[2] = if i % 8 == 0 { 3.1 + 0.04 * rng.random() } else { -3.1 - 0.04 * rng.random() };
            }
            pts3.push(p);
            lin3.insert(&p);
            kd3.insert(&p);
            let q = arm.sample_uniform(&mut rng);
            pts7.push(q.clone());
            lin7.insert(&q);
            kd7.insert(&q);
            let s = se2.sample_uniform(&mut rng);
            let d3 = |id: u32| se2.distance(&pts3[id as usize], &s);
            assert_eq!(lin3.nearest(&s, &d3), kd3.nearest(&s, &d3), "se2 query {i}");
            let t = arm.sample_uniform(&mut rng);
            let d7 = |id: u32| arm.distance(&pts7[id as usize], &t);
            assert_eq!(lin7.nearest(&t, &d7), kd7.nearest(&t, &d7), "joint query {i}");
            if i % 97 == 0 {
                assert_eq!(lin3.within(&s, 1.5, &d3), kd3.within(&s, 1.5, &d3));
                assert_eq!(lin7.within(&t, 2.0, &d7), kd7.within(&t, 2.0, &d7));
                assert_eq!(lin3.k_nearest(&s, 10, &d3), kd3.k_nearest(&s, 10, &d3));
                assert_eq!(lin7.k_nearest(&t, 10, &d7), kd7.k_nearest(&t, 10, &d7));
            }
        }
    }

    #[test]
    fn bounded_search_equals_linear_scan_under_the_car_metrics() {
        use crate::space::{CarMetric, CarSpace, StateSpace};
        let bounds = crate::map::Bounds { min: [0.0, 0.0], max: [30.0, 20.0] };
        let car = crate::map::CarSpec {
            length: 4.0,
            width: 1.8,
            rear_overhang: 0.7,
            wheelbase: 2.6,
            max_steer: 0.6,
            v_min: -1.0,
            v_max: 2.0,
            max_accel: 1.5,
            dt: 0.05,
            heading_tolerance: 0.3,
            speed_tolerance: 0.5,
        };
        for metric in [CarMetric::Euclidean, CarMetric::Weighted, CarMetric::Dubins, CarMetric::ReedsShepp] {
            let sp = CarSpace::new(bounds, car.clone(), metric, None);
            let mut rng = ChaChaSource::new(5);
            let (mut lin, mut kd) = (LinearScan::default(), KdTree::with_axes(sp.axis_metrics().unwrap()));
            let mut pts: Vec<[f64; 4]> = Vec::new();
            for i in 0..1500 {
                let p = sp.sample_uniform(&mut rng);
                pts.push(p);
                lin.insert(&p);
                kd.insert(&p);
                let s = sp.sample_uniform(&mut rng);
                let d = |id: u32| sp.distance(&pts[id as usize], &s);
                assert_eq!(lin.nearest(&s, &d), kd.nearest_bounded(&s, &d), "{metric:?} query {i}");
            }
        }
    }

    #[test]
    fn kd_tree_survives_a_degenerate_insertion_order() {
        // Nodes along a line, in order (a corridor): the tree degenerates into a list.
        let pts: Vec<[f64; 2]> = (0..40_000).map(|i| [i as f64 * 1e-3, 0.5]).collect();
        let mut kd = KdTree::new(2);
        for p in &pts {
            kd.insert(p);
        }
        let q = [23.4567, 0.7];
        let dist = |id: u32| python_dist(&pts[id as usize], &q);
        let mut lin = LinearScan::default();
        for p in &pts {
            lin.insert(p);
        }
        assert_eq!(kd.nearest(&q, &dist), lin.nearest(&q, &dist));
        assert_eq!(kd.within(&q, 0.25, &dist), lin.within(&q, 0.25, &dist));
        assert_eq!(kd.k_nearest(&q, 7, &dist), lin.k_nearest(&q, 7, &dist));
        // Balanced despite the order: 40,000 points in the plane's buckets of 128 need about 9 levels.
        assert!(kd.depth() <= 24, "depth {}", kd.depth());
        kd.check_structure();
    }

    /// Nodes grown the way RRT grows them (each new point a short step from an existing one,
    /// starting in a corner) keep the tree shallow, and answers exact.
    #[test]
    fn kd_tree_stays_balanced_on_rrt_insertion_order() {
        let mut rng = ChaChaSource::new(5);
        let mut pts: Vec<[f64; 2]> = vec![[0.5, 0.5]];
        let mut kd = KdTree::new(2);
        let mut lin = LinearScan::default();
        kd.insert(&pts[0]);
        lin.insert(&pts[0]);
        for i in 0..60_000 {
            let s = [rng.uniform(0.0, 10.0), rng.uniform(0.0, 10.0)];
            let dist = |id: u32| python_dist(&pts[id as usize], &s);
            let (near, d) = kd.nearest(&s, &dist).expect("non-empty");
            if i % 1000 == 0 {
                assert_eq!(Some((near, d)), lin.nearest(&s, &dist));
            }
            let from = pts[near as usize];
            let t = (0.5 / d).min(1.0);
            let new = [from[0] + t * (s[0] - from[0]), from[1] + t * (s[1] - from[1])];
            pts.push(new);
            kd.insert(&new);
            lin.insert(&new);
            if i % 5000 == 0 {
                kd.check_structure();
            }
        }
        assert!(kd.depth() <= 26, "depth {}", kd.depth());
        kd.check_structure();
    }

    /// Orders that force many scapegoat rebuilds (sorted, reversed, zig-zag, clustered) keep
    /// the structure sound after every insert, and removals leave it answering as the scan.
    #[test]
    fn kd_tree_structure_survives_rebuilds_and_removals() {
        let orders: Vec<Vec<[f64; 2]>> = vec![
            (0..3000).map(|i| [i as f64, (i % 7) as f64]).collect(),
            (0..3000).rev().map(|i| [i as f64 * 0.01, 1.0]).collect(),
            (0..3000).map(|i| [if i % 2 == 0 { i as f64 } else { -(i as f64) }, 0.0]).collect(),
            (0..3000).map(|i| [(i / 100) as f64 + (i % 100) as f64 * 1e-6, (i % 100) as f64 * 1e-6]).collect(),
        ];
        for pts in orders {
            let (mut kd, mut lin) = (KdTree::new(2), LinearScan::default());
            for (i, p) in pts.iter().enumerate() {
                kd.insert(p);
                lin.insert(p);
                kd.check_structure();
                if i % 3 == 1 {
                    kd.remove(i as u32 - 1, &pts[i - 1]);
                    lin.remove(i as u32 - 1, &pts[i - 1]);
                }
            }
            kd.check_structure();
            let q = [12.3, 0.4];
            let dist = |id: u32| python_dist(&pts[id as usize], &q);
            assert_eq!(kd.nearest(&q, &dist), lin.nearest(&q, &dist));
            assert_eq!(kd.within(&q, 30.0, &dist), lin.within(&q, 30.0, &dist));
            assert_eq!(kd.k_nearest(&q, 25, &dist), lin.k_nearest(&q, 25, &dist));
        }
    }

    #[test]
    fn kd_tree_handles_many_identical_points() {
        let mut kd = KdTree::new(2);
        let mut lin = LinearScan::default();
        let mut pts = Vec::new();
        for i in 0..2000 {
            let p = if i % 2 == 0 { [1.0, 1.0] } else { [1.0 + i as f64 * 1e-3, 2.0] };
            pts.push(p);
            kd.insert(&p);
            lin.insert(&p);
        }
        let q = [1.0, 1.0];
        let dist = |id: u32| python_dist(&pts[id as usize], &q);
        assert_eq!(kd.nearest(&q, &dist), Some((0, 0.0)));
        assert_eq!(kd.within(&q, 0.0, &dist), lin.within(&q, 0.0, &dist));
        assert_eq!(kd.k_nearest(&q, 1200, &dist), lin.k_nearest(&q, 1200, &dist));
    }

    /// The plane's tagged scan and walk are for moderate values: points beyond their range
    /// (up to 1e300, where squares overflow and the far-side bound must not turn NaN),
    /// squared distances down in the subnormals, exact ties and immoderate queries still
    /// give the linear scan's answers, weighted or not, in the plane and in three axes.
    #[test]
    fn kd_tree_equals_linear_scan_at_extreme_coordinates() {
        let mut rng = ChaChaSource::new(11);
        // The plane (its own walk and scans), weighted or not, and three axes (the general
        // walk).
        for weights in [vec![1.0, 1.0], vec![2.0, 0.5], vec![1.0, 1.0, 1.0], vec![0.5, 3.0, 1.0]] {
            let axes: Vec<crate::space::AxisMetric> =
                weights.iter().map(|&weight| crate::space::AxisMetric { weight, wraps: false }).collect();
            let (mut kd, mut lin) = (KdTree::with_axes(axes), LinearScan::default());
            let mut pts: Vec<Vec<f64>> = Vec::new();
            let pick = |rng: &mut ChaChaSource| -> f64 {
                match rng.below(8) {
                    0 => 1e-160 * rng.below(4) as f64,
                    1 => rng.below(3) as f64,
                    2 => 1e120 * (rng.uniform(-1.0, 1.0)),
                    3 => 1e300 * (rng.uniform(-1.0, 1.0)),
                    4 => 1e100,
                    _ => rng.uniform(-5.0, 5.0),
                }
            };
            let dim = weights.len();
            for i in 0..3000 {
                let p: Vec<f64> = (0..dim).map(|_| pick(&mut rng)).collect();
                pts.push(p.clone());
                kd.insert(&p);
                lin.insert(&p);
                // (Infinite and NaN values: the next test.)
                let mut q: Vec<f64> = (0..dim).map(|_| pick(&mut rng)).collect();
                match i % 5 {
                    0 => q[0] = 1e300,
                    1 => q[0] = 1e200,
                    _ => {}
                }
                let dist = |id: u32| {
                    let c = &pts[id as usize];
                    let s: f64 = (0..dim).map(|k| ((q[k] - c[k]) * weights[k]).powi(2)).sum();
                    s.sqrt()
                };
                let what = format!("weights {weights:?} query {i} {q:?}");
                assert_eq!(lin.nearest(&q, &dist), kd.nearest(&q, &dist), "{what}");
                if i % 10 == 0 {
                    assert_eq!(lin.k_nearest(&q, 7, &dist), kd.k_nearest(&q, 7, &dist), "{what}");
                    assert_eq!(lin.within(&q, 1e150, &dist), kd.within(&q, 1e150, &dist), "{what}");
                }
            }
            kd.check_structure();
        }
    }

    /// Infinite and NaN coordinates, in points or queries, make NaN distances, which the
    /// scan ranks by its own rules (a first node at NaN is its answer, later NaNs never
    /// win, `total_cmp` orders them in `k_nearest`): the tree gives the same answers, also
    /// after removals, and its own again once the last such point is removed.
    #[test]
    fn kd_tree_answers_as_the_scan_with_nan_and_infinity() {
        let mut rng = ChaChaSource::new(12);
        let pick = |rng: &mut ChaChaSource| -> f64 {
            match rng.below(40) {
                0 => f64::NAN,
                1 => -f64::NAN,
                2 => f64::INFINITY,
                3 => f64::NEG_INFINITY,
                _ => rng.uniform(-5.0, 5.0),
            }
        };
        let (mut kd, mut lin) = (KdTree::new(2), LinearScan::default());
        let mut pts: Vec<[f64; 2]> = Vec::new();
        let mut removed = vec![false; 2000];
        for i in 0..2000 {
            // The first node is at NaN half the time the scan is asked.
            let p = if i == 0 { [f64::NAN, 0.0] } else { [pick(&mut rng), pick(&mut rng)] };
            pts.push(p);
            kd.insert(&p);
            lin.insert(&p);
            if i % 7 == 3 {
                let id = rng.below(i as u64 + 1) as usize;
                if !removed[id] {
                    removed[id] = true;
                    kd.remove(id as u32, &pts[id]);
                    lin.remove(id as u32, &pts[id]);
                }
            }
            let q = match i % 4 {
                0 => [f64::NAN, 1.0],
                1 => [f64::INFINITY, pick(&mut rng)],
                _ => [pick(&mut rng), pick(&mut rng)],
            };
            let dist = |id: u32| python_dist(&pts[id as usize], &q);
            let what = format!("query {i} {q:?}");
            assert_eq!(kd.nearest(&q, &dist).map(|(id, _)| id), lin.nearest(&q, &dist).map(|(id, _)| id), "{what}");
            assert_eq!(
                kd.nearest_bounded(&q, &dist).map(|(id, _)| id),
                lin.nearest_bounded(&q, &dist).map(|(id, _)| id),
                "{what}"
            );
            assert_eq!(kd.within(&q, 3.0, &dist), lin.within(&q, 3.0, &dist), "{what}");
            let ids = |v: Vec<(f64, u32)>| v.into_iter().map(|(_, id)| id).collect::<Vec<_>>();
            assert_eq!(ids(kd.k_nearest(&q, 9, &dist)), ids(lin.k_nearest(&q, 9, &dist)), "{what}");
        }
        kd.check_structure();
        // Every non-finite point removed: the tree's own search again, the same answers.
        for (id, p) in pts.iter().enumerate() {
            if !removed[id] && !p.iter().all(|v| v.is_finite()) {
                removed[id] = true;
                kd.remove(id as u32, p);
                lin.remove(id as u32, p);
            }
        }
        assert_eq!(kd.non_finite_points(), 0);
        kd.check_structure();
        for _ in 0..500 {
            let q = [rng.uniform(-6.0, 6.0), rng.uniform(-6.0, 6.0)];
            let dist = |id: u32| python_dist(&pts[id as usize], &q);
            assert_eq!(kd.nearest(&q, &dist), lin.nearest(&q, &dist));
            assert_eq!(kd.k_nearest(&q, 9, &dist), lin.k_nearest(&q, 9, &dist));
        }
    }
}
