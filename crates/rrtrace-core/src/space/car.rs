//! The car: states `[x, y, theta, v]` of the rear axle's centre, moved by the kinematic
//! bicycle model integrated with fixed-step RK4, and the metrics kinodynamic RRT can pick
//! its nearest node by.
//!
//! The tutorial: "the difficulty moves into the metric... a poor metric makes the tree extend
//! from nodes that cannot reach the sample. Use a cost-to-go approximation where one exists."
//! [`CarMetric`] offers the poor ones (Euclidean on position, a weighted norm of the whole
//! state) and two cost-to-go approximations: the Dubins path length (a forward-only car at its
//! smallest turning radius, from the `dubins_paths` crate) and the Reeds-Shepp path length (a
//! car that may reverse; our own, after Reeds and Shepp 1990 with the corrections OMPL's
//! implementation carries, tested against OMPL's values).

use super::{AxisMetric, SpaceInfo, StateSpace};
use crate::angle::{angle_diff, sin_cos, wrap_angle};
use crate::map::{Bounds, CarSpec};
use crate::rng::PlannerRng;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

impl super::State for [f64; 4] {
    fn coords(&self) -> &[f64] {
        self
    }
    fn from_coords(c: &[f64]) -> Option<Self> {
        c.try_into().ok()
    }
}

/// How kinodynamic RRT measures how far a node is from a sample (`--metric`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum CarMetric {
    /// Euclidean distance of the positions; heading and speed ignored.
    Euclidean,
    /// `sqrt(dx^2 + dy^2 + (w_theta * dtheta)^2 + (w_v * dv)^2)`, `w_theta` the turning radius
    /// (or `--rotation-weight`), `w_v` one second.
    Weighted,
    /// Length of the shortest Dubins path (forward only, smallest turning radius); speed ignored.
    Dubins,
    /// Length of the shortest Reeds-Shepp path (forwards and backwards); speed ignored.
    ReedsShepp,
}

impl CarMetric {
    /// Name in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            CarMetric::Euclidean => "euclidean",
            CarMetric::Weighted => "weighted",
            CarMetric::Dubins => "dubins",
            CarMetric::ReedsShepp => "reeds-shepp",
        }
    }

    /// The metric called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        [CarMetric::Euclidean, CarMetric::Weighted, CarMetric::Dubins, CarMetric::ReedsShepp]
            .into_iter()
            .find(|m| m.name() == name)
    }

    /// The cost-to-go metric suited to `car`: Reeds-Shepp if it reverses, else Dubins.
    pub fn cost_to_go_for(car: &CarSpec) -> Self {
        if car.reverses() {
            CarMetric::ReedsShepp
        } else {
            CarMetric::Dubins
        }
    }
}

/// The car's state space and dynamics.
#[derive(Debug, Clone)]
pub struct CarSpace {
    bounds: Bounds,
    /// The car.
    pub car: CarSpec,
    /// The metric nearest-neighbour search uses.
    pub metric: CarMetric,
    /// Weight of a radian of heading in the weighted metric (workspace length).
    pub heading_weight: f64,
    /// Weight of a unit of speed in the weighted metric (seconds).
    pub speed_weight: f64,
}

/// Controls of the bicycle model: `[acceleration, steering angle]`.
pub type CarControl = [f64; 2];

impl CarSpace {
    /// The car's space over `bounds` with `metric`; `heading_weight` defaults to the turning radius.
    pub fn new(bounds: Bounds, car: CarSpec, metric: CarMetric, heading_weight: Option<f64>) -> Self {
        let heading_weight = heading_weight.unwrap_or_else(|| car.turning_radius());
        CarSpace { bounds, car, metric, heading_weight, speed_weight: 1.0 }
    }

    /// The sampling bounds (trajectories must stay inside them).
    pub fn bounds(&self) -> Bounds {
        self.bounds
    }

    /// The state derivative under `control`: `x' = v cos theta`, `y' = v sin theta`,
    /// `theta' = v tan(steer) / wheelbase`, `v' = accel`.
    pub fn derivative(&self, s: &[f64; 4], control: CarControl) -> [f64; 4] {
        let [accel, steer] = control;
        let (sin, cos) = sin_cos(s[2]);
        let v = s[3];
        [v * cos, v * sin, v * libm::tan(steer) / self.car.wheelbase, accel]
    }

    fn rk4(&self, s: &[f64; 4], control: CarControl, h: f64) -> [f64; 4] {
        let add =
            |a: &[f64; 4], k: &[f64; 4], f: f64| [a[0] + f * k[0], a[1] + f * k[1], a[2] + f * k[2], a[3] + f * k[3]];
        let k1 = self.derivative(s, control);
        let k2 = self.derivative(&add(s, &k1, h / 2.0), control);
        let k3 = self.derivative(&add(s, &k2, h / 2.0), control);
        let k4 = self.derivative(&add(s, &k3, h), control);
        let mut n = [0.0; 4];
        for i in 0..4 {
            n[i] = s[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        n
    }

    /// One RK4 step of length `h`. The speed saturates at its limits: a step in which the
    /// acceleration would carry it past one is split where it reaches the limit, and the rest
    /// is integrated with no acceleration (so the model stays smooth within each RK4 step).
    /// The heading is wrapped and the speed kept within its limits against rounding.
    pub fn rk4_step(&self, s: &[f64; 4], control: CarControl, h: f64) -> [f64; 4] {
        let [accel, steer] = control;
        let limit = if accel > 0.0 { self.car.v_max } else { self.car.v_min };
        let to_limit = if accel != 0.0 { (limit - s[3]) / accel } else { f64::INFINITY };
        let mut n = if to_limit <= 0.0 {
            self.rk4(s, [0.0, steer], h)
        } else if to_limit < h {
            let mut mid = self.rk4(s, control, to_limit);
            mid[3] = limit;
            self.rk4(&mid, [0.0, steer], h - to_limit)
        } else {
            self.rk4(s, control, h)
        };
        n[2] = wrap_angle(n[2]);
        n[3] = n[3].clamp(self.car.v_min, self.car.v_max);
        n
    }

    /// The number of integration steps of a trajectory of `duration` (the last may be shorter
    /// than `dt`); at most 100,000.
    pub fn steps(&self, duration: f64) -> usize {
        let n = (duration / self.car.dt - 1e-9).ceil();
        n.clamp(1.0, 100_000.0) as usize
    }

    /// The time of integration state `i` of a trajectory of `duration` (state 0 is the start).
    pub fn time_of(&self, i: usize, duration: f64) -> f64 {
        (i as f64 * self.car.dt).min(duration)
    }

    /// Simulates `control` for `duration` from `from`: every integration state after the
    /// start, the last one at `duration`.
    pub fn simulate(&self, from: &[f64; 4], control: CarControl, duration: f64) -> Vec<[f64; 4]> {
        let n = self.steps(duration);
        let mut out = Vec::with_capacity(n);
        let mut s = *from;
        for i in 0..n {
            let h = self.time_of(i + 1, duration) - self.time_of(i, duration);
            s = self.rk4_step(&s, control, h);
            out.push(s);
        }
        out
    }

    /// Whether `s` is in the goal region of `goal`: position within `position_tolerance`,
    /// heading within the car's heading tolerance, speed within its speed tolerance.
    pub fn in_goal_region(&self, s: &[f64; 4], goal: &[f64; 4], position_tolerance: f64) -> bool {
        (s[0] - goal[0]).hypot(s[1] - goal[1]) <= position_tolerance
            && angle_diff(s[2], goal[2]).abs() <= self.car.heading_tolerance
            && (s[3] - goal[3]).abs() <= self.car.speed_tolerance
    }

    /// The weighted norm of the state difference (the `weighted` metric, whatever metric the
    /// space searches by): the fixed measure metric regret is reported in.
    pub fn weighted_distance(&self, a: &[f64; 4], b: &[f64; 4]) -> f64 {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let dt = self.heading_weight * angle_diff(a[2], b[2]);
        let dv = self.speed_weight * (b[3] - a[3]);
        (dx * dx + dy * dy + dt * dt + dv * dv).sqrt()
    }

    /// The Dubins path length from `a` to `b` at the car's turning radius.
    pub fn dubins_length(&self, a: &[f64; 4], b: &[f64; 4]) -> f64 {
        use dubins_paths::f64::{DubinsPath, PosRot};
        let rho = self.car.turning_radius();
        DubinsPath::shortest_from(PosRot::from_floats(a[0], a[1], a[2]), PosRot::from_floats(b[0], b[1], b[2]), rho)
            .map_or(f64::INFINITY, |p| p.length())
    }

    /// The Reeds-Shepp path length from `a` to `b` at the car's turning radius.
    pub fn reeds_shepp_length(&self, a: &[f64; 4], b: &[f64; 4]) -> f64 {
        reeds_shepp_length([a[0], a[1], a[2]], [b[0], b[1], b[2]], self.car.turning_radius())
    }
}

impl StateSpace for CarSpace {
    type State = [f64; 4];

    fn name(&self) -> &'static str {
        "car"
    }

    fn dimension(&self) -> usize {
        4
    }

    /// `x`, `y` within the bounds, `theta` in (-pi, pi), `v` within the speed limits.
    fn sample_uniform<R: PlannerRng + ?Sized>(&self, rng: &mut R) -> [f64; 4] {
        let x = rng.uniform(self.bounds.min[0], self.bounds.max[0]);
        let y = rng.uniform(self.bounds.min[1], self.bounds.max[1]);
        let theta = rng.uniform(-PI, PI);
        let v = rng.uniform(self.car.v_min, self.car.v_max);
        [x, y, theta, v]
    }

    /// The chosen metric, from `a` to `b` (Dubins and Reeds-Shepp are not symmetric in
    /// general: from the node to the sample).
    fn distance(&self, a: &[f64; 4], b: &[f64; 4]) -> f64 {
        match self.metric {
            CarMetric::Euclidean => (b[0] - a[0]).hypot(b[1] - a[1]),
            CarMetric::Weighted => self.weighted_distance(a, b),
            CarMetric::Dubins => self.dubins_length(a, b),
            CarMetric::ReedsShepp => self.reeds_shepp_length(a, b),
        }
    }

    /// Position and speed linearly, heading the shorter way round.
    fn interpolate(&self, a: &[f64; 4], b: &[f64; 4], t: f64) -> [f64; 4] {
        [
            a[0] + t * (b[0] - a[0]),
            a[1] + t * (b[1] - a[1]),
            wrap_angle(a[2] + t * angle_diff(a[2], b[2])),
            a[3] + t * (b[3] - a[3]),
        ]
    }

    /// Every metric here is at least the Euclidean distance of the positions (a path of the
    /// car's reference point is at least as long as the straight line), so the k-d tree
    /// prunes on `x`, `y` for all of them, and on heading and speed too for the weighted norm.
    /// For Dubins and Reeds-Shepp this is a lower bound only, not the metric itself: kinodynamic
    /// RRT searches with [`NearestNeighbors::nearest_bounded`](crate::nn::NearestNeighbors::nearest_bounded),
    /// which measures every node the bound cannot rule out.
    fn axis_metrics(&self) -> Option<Vec<AxisMetric>> {
        let xy = AxisMetric { weight: 1.0, wraps: false };
        let (theta, v) = match self.metric {
            CarMetric::Weighted => (self.heading_weight, self.speed_weight),
            _ => (0.0, 0.0),
        };
        Some(vec![xy, xy, AxisMetric { weight: theta, wraps: true }, AxisMetric { weight: v, wraps: false }])
    }

    fn info(&self) -> SpaceInfo {
        SpaceInfo {
            name: "car".into(),
            dimension: 4,
            coordinates: ["x", "y", "theta", "v"].map(String::from).to_vec(),
            wraps: vec![false, false, true, false],
        }
    }

    fn workspace_point(&self, s: &[f64; 4]) -> [f64; 2] {
        [s[0], s[1]]
    }
}

/// The length of the shortest Reeds-Shepp path from pose `a` to pose `b` (`[x, y, theta]`)
/// for turning radius `rho`: the shortest of the CSC, CCC, CCCC, CCSC and CCSCC families
/// (Reeds and Shepp 1990, formulas 8.1 to 8.11, with the corrections in OMPL's
/// `ReedsSheppStateSpace`), each under time-flip, reflection and (CCC, CCSC) backwards.
pub fn reeds_shepp_length(a: [f64; 3], b: [f64; 3], rho: f64) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let (s, c) = sin_cos(a[2]);
    let x = (c * dx + s * dy) / rho;
    let y = (-s * dx + c * dy) / rho;
    rho * rs::shortest(x, y, b[2] - a[2])
}

mod rs {
    //! Normalised Reeds-Shepp words (turning radius 1). Each `word` function returns the
    //! segment lengths `(t, u, v)` of one path type when it exists for the goal pose
    //! `(x, y, phi)`; `shortest` takes the smallest total over every type and symmetry.

    use std::f64::consts::PI;
    const ZERO: f64 = 10.0 * f64::EPSILON;

    fn mod2pi(x: f64) -> f64 {
        let v = x % (2.0 * PI);
        if v < -PI {
            v + 2.0 * PI
        } else if v > PI {
            v - 2.0 * PI
        } else {
            v
        }
    }

    fn polar(x: f64, y: f64) -> (f64, f64) {
        ((x * x + y * y).sqrt(), libm::atan2(y, x))
    }

    fn sin(x: f64) -> f64 {
        libm::sin(x)
    }

    fn cos(x: f64) -> f64 {
        libm::cos(x)
    }

    fn tau_omega(u: f64, v: f64, xi: f64, eta: f64, phi: f64) -> (f64, f64) {
        let delta = mod2pi(u - v);
        let a = sin(u) - sin(delta);
        let b = cos(u) - cos(delta) - 1.0;
        let t1 = libm::atan2(eta * a - xi * b, xi * a + eta * b);
        let t2 = 2.0 * (cos(delta) - cos(v) - cos(u)) + 3.0;
        let tau = if t2 < 0.0 { mod2pi(t1 + PI) } else { mod2pi(t1) };
        (tau, mod2pi(tau - u + v - phi))
    }

    // 8.1
    fn lp_sp_lp(x: f64, y: f64, phi: f64) -> Option<(f64, f64, f64)> {
        let (u, t) = polar(x - sin(phi), y - 1.0 + cos(phi));
        if t >= -ZERO {
            let v = mod2pi(phi - t);
            if v >= -ZERO {
                return Some((t, u, v));
            }
        }
        None
    }

    // 8.2
    fn lp_sp_rp(x: f64, y: f64, phi: f64) -> Option<(f64, f64, f64)> {
        let (u1, t1) = polar(x + sin(phi), y - 1.0 - cos(phi));
        let u1 = u1 * u1;
        if u1 >= 4.0 {
            let u = (u1 - 4.0).sqrt();
            let theta = libm::atan2(2.0, u);
            let t = mod2pi(t1 + theta);
            let v = mod2pi(t - phi);
            if t >= -ZERO && v >= -ZERO {
                return Some((t, u, v));
            }
        }
        None
    }

    // 8.3 / 8.4
    fn lp_rm_l(x: f64, y: f64, phi: f64) -> Option<(f64, f64, f64)> {
        let (u1, theta) = polar(x - sin(phi), y - 1.0 + cos(phi));
        if u1 <= 4.0 {
            let u = -2.0 * libm::asin(0.25 * u1);
            let t = mod2pi(theta + 0.5 * u + PI);
            let v = mod2pi(phi - t + u);
            if t >= -ZERO && u <= ZERO {
                return Some((t, u, v));
            }
        }
        None
    }

    // 8.7
    fn lp_rup_lum_rm(x: f64, y: f64, phi: f64) -> Option<(f64, f64, f64)> {
        let (xi, eta) = (x + sin(phi), y - 1.0 - cos(phi));
        let rho = 0.25 * (2.0 + (xi * xi + eta * eta).sqrt());
        if rho <= 1.0 {
            let u = libm::acos(rho);
            let (t, v) = tau_omega(u, -u, xi, eta, phi);
            if t >= -ZERO && v <= ZERO {
                return Some((t, u, v));
            }
        }
        None
    }

    // 8.8
    fn lp_rum_lum_rp(x: f64, y: f64, phi: f64) -> Option<(f64, f64, f64)> {
        let (xi, eta) = (x + sin(phi), y - 1.0 - cos(phi));
        let rho = (20.0 - xi * xi - eta * eta) / 16.0;
        if (0.0..=1.0).contains(&rho) {
            let u = -libm::acos(rho);
            if u >= -0.5 * PI {
                let (t, v) = tau_omega(u, u, xi, eta, phi);
                if t >= -ZERO && v >= -ZERO {
                    return Some((t, u, v));
                }
            }
        }
        None
    }

    // 8.9
    fn lp_rm_sm_lm(x: f64, y: f64, phi: f64) -> Option<(f64, f64, f64)> {
        let (rho, theta) = polar(x - sin(phi), y - 1.0 + cos(phi));
        if rho >= 2.0 {
            let r = (rho * rho - 4.0).sqrt();
            let u = 2.0 - r;
            let t = mod2pi(theta + libm::atan2(r, -2.0));
            let v = mod2pi(phi - 0.5 * PI - t);
            if t >= -ZERO && u <= ZERO && v <= ZERO {
                return Some((t, u, v));
            }
        }
        None
    }

    // 8.10
    fn lp_rm_sm_rm(x: f64, y: f64, phi: f64) -> Option<(f64, f64, f64)> {
        let (xi, eta) = (x + sin(phi), y - 1.0 - cos(phi));
        let (rho, theta) = polar(-eta, xi);
        if rho >= 2.0 {
            let t = theta;
            let u = 2.0 - rho;
            let v = mod2pi(t + 0.5 * PI - phi);
            if t >= -ZERO && u <= ZERO && v <= ZERO {
                return Some((t, u, v));
            }
        }
        None
    }

    // 8.11
    fn lp_rm_s_lm_rp(x: f64, y: f64, phi: f64) -> Option<(f64, f64, f64)> {
        let (xi, eta) = (x + sin(phi), y - 1.0 - cos(phi));
        let (rho, _) = polar(xi, eta);
        if rho >= 2.0 {
            let u = 4.0 - (rho * rho - 4.0).sqrt();
            if u <= ZERO {
                let t = mod2pi(libm::atan2((4.0 - u) * xi - 2.0 * eta, -2.0 * xi + (u - 4.0) * eta));
                let v = mod2pi(t - phi);
                if t >= -ZERO && v >= -ZERO {
                    return Some((t, u, v));
                }
            }
        }
        None
    }

    type Word = fn(f64, f64, f64) -> Option<(f64, f64, f64)>;

    /// The smallest `extra + |t| + k * |u| + |v|` of `word` over the goal pose, its time-flip,
    /// its reflection and both (and, with `backwards`, the same four of the reversed path).
    fn best(word: Word, x: f64, y: f64, phi: f64, k: f64, extra: f64, backwards: bool) -> f64 {
        let mut poses = vec![(x, y, phi), (-x, y, -phi), (x, -y, -phi), (-x, -y, phi)];
        if backwards {
            let xb = x * cos(phi) + y * sin(phi);
            let yb = x * sin(phi) - y * cos(phi);
            poses.extend([(xb, yb, phi), (-xb, yb, -phi), (xb, -yb, -phi), (-xb, -yb, phi)]);
        }
        poses
            .into_iter()
            .filter_map(|(x, y, phi)| word(x, y, phi))
            .map(|(t, u, v)| extra + t.abs() + k * u.abs() + v.abs())
            .fold(f64::INFINITY, f64::min)
    }

    /// The shortest normalised Reeds-Shepp length to `(x, y, phi)`.
    pub(super) fn shortest(x: f64, y: f64, phi: f64) -> f64 {
        [
            best(lp_sp_lp, x, y, phi, 1.0, 0.0, false),
            best(lp_sp_rp, x, y, phi, 1.0, 0.0, false),
            best(lp_rm_l, x, y, phi, 1.0, 0.0, true),
            best(lp_rup_lum_rm, x, y, phi, 2.0, 0.0, false),
            best(lp_rum_lum_rp, x, y, phi, 2.0, 0.0, false),
            best(lp_rm_sm_lm, x, y, phi, 1.0, 0.5 * PI, true),
            best(lp_rm_sm_rm, x, y, phi, 1.0, 0.5 * PI, true),
            best(lp_rm_s_lm_rp, x, y, phi, 1.0, PI, false),
        ]
        .into_iter()
        .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn car(v_min: f64) -> CarSpec {
        CarSpec {
            length: 4.0,
            width: 1.8,
            rear_overhang: 0.8,
            wheelbase: 2.5,
            max_steer: 0.6,
            v_min,
            v_max: 3.0,
            max_accel: 2.0,
            dt: 0.05,
            heading_tolerance: 0.3,
            speed_tolerance: 1.0,
        }
    }

    fn space(metric: CarMetric) -> CarSpace {
        CarSpace::new(Bounds { min: [0.0, 0.0], max: [40.0, 40.0] }, car(-2.0), metric, None)
    }

    #[test]
    fn straight_and_turning_motion_match_the_closed_form() {
        let sp = space(CarMetric::Weighted);
        // Straight at constant speed: x advances v * t exactly (up to rounding).
        let s = sp.simulate(&[1.0, 2.0, 0.0, 2.0], [0.0, 0.0], 1.0);
        assert_eq!(s.len(), 20);
        let end = s[19];
        assert!((end[0] - 3.0).abs() < 1e-12 && (end[1] - 2.0).abs() < 1e-12 && end[3] == 2.0, "{end:?}");
        // Constant steering at constant speed: a circle of radius L / tan(steer).
        let steer = 0.4;
        let r = 2.5 / libm::tan(steer);
        let t = 2.0;
        let s = sp.simulate(&[0.0, 0.0, 0.0, 1.5], [0.0, steer], t);
        let phi = 1.5 * t / r;
        let exact = [r * phi.sin(), r * (1.0 - phi.cos()), phi];
        let end = s.last().unwrap();
        for i in 0..3 {
            assert!((end[i] - exact[i]).abs() < 1e-7, "coordinate {i}: {} vs {}", end[i], exact[i]);
        }
        // Accelerating into the speed limit stops there.
        let s = sp.simulate(&[0.0, 0.0, 0.0, 2.5], [2.0, 0.0], 1.0);
        assert!(s.iter().all(|q| q[3] <= 3.0) && s.last().unwrap()[3] == 3.0);
    }

    #[test]
    fn durations_that_are_not_a_multiple_of_dt_end_on_time() {
        let sp = space(CarMetric::Weighted);
        assert_eq!(sp.steps(0.12), 3);
        assert_eq!(sp.steps(0.1), 2);
        assert!((sp.time_of(3, 0.12) - 0.12).abs() < 1e-15);
        let s = sp.simulate(&[0.0, 0.0, 0.0, 1.0], [0.0, 0.0], 0.12);
        assert!((s[2][0] - 0.12).abs() < 1e-12);
    }

    #[test]
    fn reeds_shepp_and_dubins_match_ompl() {
        // integrations/ompl/car_metric_reference.py: OMPL 2.0.1's distances, turning radius 2.
        let text = include_str!("../../../../tests/golden/car/ompl_car_metrics.json");
        let v: serde_json::Value = serde_json::from_str(text).unwrap();
        let rho = v["rho"].as_f64().unwrap();
        let pose = |p: &serde_json::Value| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap(), p[2].as_f64().unwrap()];
        let mut spec = car(-1.0);
        spec.max_steer = (spec.wheelbase / rho).atan();
        let sp = CarSpace::new(Bounds { min: [-10.0, -10.0], max: [10.0, 10.0] }, spec, CarMetric::Dubins, None);
        assert!((sp.car.turning_radius() - rho).abs() < 1e-12);
        let pairs = v["pairs"].as_array().unwrap();
        assert_eq!(pairs.len(), 300);
        for p in pairs {
            let (a, b) = (pose(&p["a"]), pose(&p["b"]));
            let rs = reeds_shepp_length(a, b, rho);
            let want = p["reeds_shepp"].as_f64().unwrap();
            assert!((rs - want).abs() < 1e-6, "{a:?} -> {b:?}: Reeds-Shepp {rs}, OMPL {want}");
            let du = sp.dubins_length(&[a[0], a[1], a[2], 0.0], &[b[0], b[1], b[2], 0.0]);
            let want = p["dubins"].as_f64().unwrap();
            assert!((du - want).abs() < 1e-6, "{a:?} -> {b:?}: Dubins {du}, OMPL {want}");
        }
    }

    #[test]
    fn reeds_shepp_is_bounded_by_euclid_and_dubins_and_symmetric() {
        let rs = space(CarMetric::ReedsShepp);
        let mut rng = crate::rng::ChaChaSource::new(3);
        for _ in 0..2000 {
            let a = rs.sample_uniform(&mut rng);
            let b = rs.sample_uniform(&mut rng);
            let (d_rs, d_du) = (rs.reeds_shepp_length(&a, &b), rs.dubins_length(&a, &b));
            let eu = (b[0] - a[0]).hypot(b[1] - a[1]);
            assert!(d_rs.is_finite());
            assert!(d_rs >= eu - 1e-9, "{a:?} {b:?}: RS {d_rs} below Euclid {eu}");
            assert!(d_rs <= d_du + 1e-9, "{a:?} {b:?}: RS {d_rs} above Dubins {d_du}");
            let back = rs.reeds_shepp_length(&b, &a);
            assert!((d_rs - back).abs() < 1e-6 * (1.0 + d_rs), "RS not symmetric: {d_rs} vs {back}");
        }
        assert!(rs.reeds_shepp_length(&[1.0, 1.0, 0.3, 0.0], &[1.0, 1.0, 0.3, 0.0]) < 1e-9);
        // Straight back by d: reversing, length d.
        let d = rs.reeds_shepp_length(&[5.0, 5.0, 0.0, 0.0], &[3.0, 5.0, 0.0, 0.0]);
        assert!((d - 2.0).abs() < 1e-9, "{d}");
    }
}
