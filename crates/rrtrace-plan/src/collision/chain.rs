//! The certified motion check of a planar chain (an arm): per-link motion bounds and
//! bisection, so that its cost follows the links near an obstacle rather than the whole arm.
//!
//! Along the local path `q(t) = a + t * d` (each joint turning by `d_i`, the shorter way for a
//! wrapping joint), a point of link `k` at distance `ρ` from joint `i <= k` moves at most
//! `|d_i| * ρ` per unit of `t` from joint `i`'s turn, and `ρ` is at most the length of links
//! `i..=k`. So link `k`'s centre segment moves at most `M_k = Σ_{i<=k} |d_i| * L(i..=k)` per
//! unit of `t`, and its distance to an obstacle changes no faster than that. For two links
//! `i < j` only the joints between them change their relative pose (the joints up to `i`
//! move both rigidly), so their distance changes at most `R_ij = Σ_{i<l<=j} |d_l| * L(l..=j)`.
//!
//! Each link (against the obstacles) and each pair of links that may not meet is one *item*
//! with its *rate*. An item whose clearance at `t_m` is `c` is free on `[t_m - c / rate,
//! t_m + c / rate]`. The check measures every item at both ends of the edge, keeps for each
//! the part of `[0, 1]` those two measurements do not cover, and then bisects: the middle of
//! each uncovered interval is measured, the part it covers is dropped, and the two remainders
//! are queued. Intervals are taken breadth first across all items, so a colliding edge is
//! usually caught at a coarse level; a free one costs measurements only where some link is
//! close to something, and only of that link. A measured clearance at or below
//! [`CONTACT_TOLERANCE`] is a collision; an interval narrower than [`MIN_INTERVAL`] or more
//! than [`MAX_CHAIN_QUERIES`] measurements count as one too (the check may reject a free edge
//! that grazes an obstacle; it never accepts one that touches).

use super::segment::segment_segment_distance;
use super::{ObstacleWorld, CONTACT_TOLERANCE};
use crate::map::ArmSpec;
use std::collections::VecDeque;

/// Parameter width below which an interval that still cannot be certified counts as touching.
pub const MIN_INTERVAL: f64 = 1e-9;

/// Measurements after which one edge's check gives up and reports a collision.
pub const MAX_CHAIN_QUERIES: usize = 1_000_000;

type P = [f64; 2];

#[derive(Debug, Clone, Copy)]
enum Item {
    /// Link `k` against the obstacles.
    Link(u16),
    /// Links `i < j` against each other.
    Pair(u16, u16),
}

/// What a chain check found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainContact {
    /// The parameter measured (touching there, or the middle of an interval it could not
    /// certify).
    pub t: f64,
    /// The obstacle there (`None`: a link touching another, or no certificate).
    pub obstacle: Option<u32>,
}

/// One edge of an arm, ready to be checked.
pub struct ChainEdge<'a> {
    arm: &'a ArmSpec,
    world: &'a ObstacleWorld,
    start: &'a [f64],
    turn: Vec<f64>,
    items: Vec<(Item, f64)>,
    joints: Vec<P>,
    /// Measurements made so far.
    pub queries: usize,
}

impl<'a> ChainEdge<'a> {
    /// The edge from `a` along the joint turns `turn` (so `b = a + turn`, joint by joint).
    pub fn new(arm: &'a ArmSpec, world: &'a ObstacleWorld, a: &'a [f64], turn: Vec<f64>) -> Self {
        let n = arm.links.len();
        // prefix[i]: the length of links 0..i.
        let mut prefix = Vec::with_capacity(n + 1);
        prefix.push(0.0);
        for l in &arm.links {
            prefix.push(prefix.last().copied().unwrap_or(0.0) + l);
        }
        // L(i..=k) = prefix[k + 1] - prefix[i].
        let rate =
            |from: usize, to: usize| -> f64 { (from..=to).map(|i| turn[i].abs() * (prefix[to + 1] - prefix[i])).sum() };
        let mut items: Vec<(Item, f64)> = (0..n).map(|k| (Item::Link(k as u16), rate(0, k))).collect();
        if arm.self_collision {
            for i in 0..n {
                for j in i + 2..n {
                    items.push((Item::Pair(i as u16, j as u16), rate(i + 1, j)));
                }
            }
        }
        ChainEdge { arm, world, start: a, turn, items, joints: vec![arm.base; n + 1], queries: 0 }
    }

    /// Forward kinematics at `t`, joints `0..=upto` (joint `k + 1` is link `k`'s far end).
    fn pose_at(&mut self, t: f64, upto: usize) {
        let mut heading = 0.0;
        let mut p = self.arm.base;
        self.joints[0] = p;
        for k in 0..upto.min(self.arm.links.len()) {
            heading += self.start[k] + t * self.turn[k];
            let (s, c) = crate::angle::sin_cos(heading);
            p = [p[0] + self.arm.links[k] * c, p[1] + self.arm.links[k] * s];
            self.joints[k + 1] = p;
        }
    }

    /// The last joint an item needs.
    fn reach(item: Item) -> usize {
        match item {
            Item::Link(k) => k as usize + 1,
            Item::Pair(_, j) => j as usize + 1,
        }
    }

    /// The item's clearance in the pose last computed, measured up to `cutoff`.
    fn clearance(&mut self, item: Item, cutoff: f64) -> (f64, Option<u32>) {
        self.queries += 1;
        let r = self.arm.link_radius;
        match item {
            Item::Link(k) => {
                let k = k as usize;
                let (d, o) = self.world.segment_clearance(self.joints[k], self.joints[k + 1], cutoff + r);
                ((d - r).max(0.0), o)
            }
            Item::Pair(i, j) => {
                let (i, j) = (i as usize, j as usize);
                let (a, b, c, d) = (self.joints[i], self.joints[i + 1], self.joints[j], self.joints[j + 1]);
                // Midpoints less half-lengths: a lower bound that spares the exact query.
                let (m1, m2) = ([(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0], [(c[0] + d[0]) / 2.0, (c[1] + d[1]) / 2.0]);
                let half = (self.arm.links[i] + self.arm.links[j]) / 2.0;
                let lower = ((m1[0] - m2[0]).hypot(m1[1] - m2[1]) - half - 2.0 * r).max(0.0);
                if lower >= cutoff {
                    return (lower, None);
                }
                ((segment_segment_distance(a, b, c, d) - 2.0 * r).max(0.0), None)
            }
        }
    }

    /// Whether the pose last computed (all joints) touches anything: `Some(obstacle)` (`None`
    /// inside for a link touching another).
    fn touching(&mut self) -> Option<Option<u32>> {
        let (n, r) = (self.arm.links.len(), self.arm.link_radius);
        self.queries += 1;
        for k in 0..n {
            if let Some(o) = self.world.capsule_first_hit(self.joints[k], self.joints[k + 1], r) {
                return Some(Some(o));
            }
        }
        for idx in n..self.items.len() {
            if let (Item::Pair(i, j), _) = self.items[idx] {
                let (i, j) = (i as usize, j as usize);
                let (a, b, c, d) = (self.joints[i], self.joints[i + 1], self.joints[j], self.joints[j + 1]);
                let meets = if r > 0.0 {
                    segment_segment_distance(a, b, c, d) <= 2.0 * r + CONTACT_TOLERANCE
                } else {
                    super::segment::segments_intersect(a, b, c, d)
                };
                if meets {
                    return Some(None);
                }
            }
        }
        None
    }

    /// Checks the edge: `None` if certified free, else where it touches (or could not be
    /// certified).
    pub fn check(&mut self) -> Option<ChainContact> {
        let n_items = self.items.len();
        let n = self.arm.links.len();
        // Both ends: the far end first, with a plain state check before any clearance (a new
        // state is the likelier to collide, and most rejected edges are rejected here).
        let mut reach_end = vec![0.0; n_items];
        self.pose_at(1.0, n);
        if let Some(obstacle) = self.touching() {
            return Some(ChainContact { t: 1.0, obstacle });
        }
        // A clearance of half the rate at both ends covers the whole edge, so no end needs
        // measuring farther.
        for (idx, reach) in reach_end.iter_mut().enumerate() {
            let (item, rate) = self.items[idx];
            let (c, o) = self.clearance(item, (rate / 2.0).max(2.0 * CONTACT_TOLERANCE));
            if c <= CONTACT_TOLERANCE {
                return Some(ChainContact { t: 1.0, obstacle: o });
            }
            *reach = if rate > 0.0 { c / rate } else { f64::INFINITY };
        }
        self.pose_at(0.0, n);
        let mut queue: VecDeque<(f64, f64, u32)> = VecDeque::new();
        for (idx, reach) in reach_end.iter().enumerate() {
            let (item, rate) = self.items[idx];
            let (c, o) = self.clearance(item, (rate / 2.0).max(2.0 * CONTACT_TOLERANCE));
            if c <= CONTACT_TOLERANCE {
                return Some(ChainContact { t: 0.0, obstacle: o });
            }
            let lo = if rate > 0.0 { c / rate } else { f64::INFINITY };
            let hi = 1.0 - reach;
            if lo < hi {
                queue.push_back((lo, hi, idx as u32));
            }
        }
        while let Some((t0, t1, idx)) = queue.pop_front() {
            let (item, rate) = self.items[idx as usize];
            let (tm, h) = ((t0 + t1) / 2.0, (t1 - t0) / 2.0);
            if self.queries >= MAX_CHAIN_QUERIES {
                return Some(ChainContact { t: tm, obstacle: None });
            }
            self.pose_at(tm, Self::reach(item));
            // The cutoff never below the contact tolerance: a sliver left between two covered
            // parts needs little clearance, and nothing within a tiny cutoff is not a contact.
            let (c, o) = self.clearance(item, (rate * h).max(2.0 * CONTACT_TOLERANCE));
            if c <= CONTACT_TOLERANCE {
                return Some(ChainContact { t: tm, obstacle: o });
            }
            let covered = c / rate;
            if covered < h {
                if 2.0 * h < MIN_INTERVAL {
                    return Some(ChainContact { t: tm, obstacle: o });
                }
                queue.push_back((t0, tm - covered, idx));
                queue.push_back((tm + covered, t1, idx));
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::Obstacle;
    use crate::rng::{ChaChaSource, PlannerRng};

    fn arm(n: usize, self_collision: bool) -> ArmSpec {
        ArmSpec { base: [0.0, 0.0], links: vec![1.0 / n as f64; n], link_radius: 0.0, self_collision, limits: None }
    }

    /// Dense sampling's verdict: the first colliding parameter among `samples + 1` states.
    fn sampled_collision(arm: &ArmSpec, world: &ObstacleWorld, a: &[f64], turn: &[f64], samples: usize) -> bool {
        let n = arm.links.len();
        (0..=samples).any(|s| {
            let t = s as f64 / samples as f64;
            let q: Vec<f64> = a.iter().zip(turn).map(|(x, d)| x + t * d).collect();
            let p = arm.joint_positions(&q);
            (0..n).any(|k| world.capsule_first_hit(p[k], p[k + 1], arm.link_radius).is_some())
                || (arm.self_collision
                    && (0..n).any(|i| {
                        (i + 2..n)
                            .any(|j| segment_segment_distance(p[i], p[i + 1], p[j], p[j + 1]) <= 2.0 * arm.link_radius)
                    }))
        })
    }

    #[test]
    fn the_chain_check_never_accepts_an_edge_dense_sampling_finds_colliding() {
        // A chain of 7 among short walls near its reach, and edges of every length.
        let mut rng = ChaChaSource::new(3);
        let walls: Vec<Obstacle> = (0..12)
            .map(|_| {
                let (x, y) = (rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
                let (dx, dy) = (rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3));
                Obstacle::Segment { a: [x, y], b: [x + dx, y + dy] }
            })
            .collect();
        let world = ObstacleWorld::new(&walls);
        for (self_collision, link_radius) in [(false, 0.0), (true, 0.0), (true, 0.03)] {
            let arm = ArmSpec { link_radius, ..arm(7, self_collision) };
            let (mut accepted, mut rejected) = (0, 0);
            for _ in 0..3000 {
                let a: Vec<f64> = (0..7).map(|_| rng.uniform(-3.1, 3.1)).collect();
                let scale = rng.uniform(0.01, 1.5);
                let turn: Vec<f64> = (0..7).map(|_| rng.uniform(-1.0, 1.0) * scale).collect();
                let verdict = ChainEdge::new(&arm, &world, &a, turn.clone()).check();
                if verdict.is_none() {
                    accepted += 1;
                    assert!(
                        !sampled_collision(&arm, &world, &a, &turn, 4000),
                        "accepted a colliding edge from {a:?} by {turn:?}"
                    );
                } else {
                    rejected += 1;
                }
            }
            assert!(accepted > 100 && rejected > 300, "accepted {accepted}, rejected {rejected}");
        }
    }

    #[test]
    fn a_zero_length_edge_in_free_space_is_free() {
        let world = ObstacleWorld::new(&[Obstacle::Segment { a: [-1.0, 1.5], b: [1.0, 1.5] }]);
        let arm = arm(5, true);
        let a = vec![0.3, 0.2, 0.1, -0.2, 0.4];
        assert_eq!(ChainEdge::new(&arm, &world, &a, vec![0.0; 5]).check(), None);
        // Only the wrist turning: the links before it are measured once at each end.
        let mut edge = ChainEdge::new(&arm, &world, &a, vec![0.0, 0.0, 0.0, 0.0, 1.0]);
        assert_eq!(edge.check(), None);
    }

    #[test]
    fn a_grazing_edge_is_certified_without_running_out_of_queries() {
        // A straight chain of 2 swinging past a wall 0.01 beyond its reach.
        let world = ObstacleWorld::new(&[Obstacle::Segment { a: [-1.0, 1.01], b: [1.0, 1.01] }]);
        let arm = arm(2, false);
        let a = vec![0.2, 0.0];
        let mut edge = ChainEdge::new(&arm, &world, &a, vec![std::f64::consts::PI - 0.4, 0.0]);
        assert_eq!(edge.check(), None);
        assert!(edge.queries < 200, "{} queries", edge.queries);
        // Grown by 0.02 the links reach it.
        let thick = ArmSpec { link_radius: 0.02, ..arm.clone() };
        let hit = ChainEdge::new(&thick, &world, &a, vec![std::f64::consts::PI - 0.4, 0.0]).check();
        assert!(hit.is_some_and(|c| c.obstacle == Some(0)));
    }
}
