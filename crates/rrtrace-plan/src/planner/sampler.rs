//! Where samples come from: uniform draws, or the tutorial's cure for narrow passages
//! ("use bridge or obstacle-biased sampling").
//!
//! - **Bridge test**: draw `a` uniformly; it must be in collision. Draw `b` at a Gaussian
//!   distance from `a`; it must be in collision too. Their midpoint, if free, is the sample: a
//!   free state between two obstacles, which is what a narrow passage is made of.
//! - **Gaussian (obstacle-biased)**: draw `a` uniformly and `b` at a Gaussian distance from
//!   it; if exactly one of them is free, it is the sample: free states near obstacle borders.
//!
//! "A Gaussian distance" is `|N(0, sigma)|` in the space's metric, towards a second uniform
//! draw (so the pair is built from the space's own `interpolate`, for every robot, with
//! angles wrapping as they do). A sampler that finds nothing in [`MAX_TRIES`] tries returns a
//! uniform draw and says so (`fallback`). A fraction `mix` of the samples is drawn this way,
//! the rest uniformly (a sampler that only looks near obstacles never explores the open
//! space: RRT with bridge samples alone fills the passage and stalls). Every non-uniform sample is preceded by a
//! [`SamplerTries`] event: how many tries it took, the collision checks they cost, and where
//! the rejected tries started (the first [`MAX_RECORDED_REJECTS`]).

use super::ParamError;
use crate::collision::MotionChecker;
use crate::emit;
use crate::event::{Event, SamplerTries, TreeId};
use crate::rng::PlannerRng;
use crate::sink::EventSink;
use crate::space::StateSpace;

/// Tries a narrow-passage sampler makes for one sample before it falls back to a uniform draw.
pub const MAX_TRIES: u32 = 1000;

/// Rejected tries recorded per sample (the count is always whole).
pub const MAX_RECORDED_REJECTS: usize = 32;

/// How samples are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Sampler {
    /// Uniform over the space (the tutorial's `sample_free` without the free test).
    #[default]
    Uniform,
    /// The bridge test, pairs `sigma` apart on average.
    Bridge {
        /// Standard deviation of the pair's distance, in the space's metric.
        sigma: f64,
        /// Fraction of samples drawn by the bridge test; the rest are uniform.
        mix: f64,
    },
    /// Gaussian obstacle-biased sampling.
    Gaussian {
        /// Standard deviation of the pair's distance.
        sigma: f64,
        /// Fraction of samples drawn this way; the rest are uniform.
        mix: f64,
    },
}

impl Sampler {
    /// The name on the command line and in recordings.
    pub fn name(&self) -> &'static str {
        match self {
            Sampler::Uniform => "uniform",
            Sampler::Bridge { .. } => "bridge",
            Sampler::Gaussian { .. } => "gaussian",
        }
    }

    /// The sampler named `name` with `sigma` and `mix` (ignored for uniform).
    pub fn from_name(name: &str, sigma: f64, mix: f64) -> Option<Self> {
        match name {
            "uniform" => Some(Sampler::Uniform),
            "bridge" => Some(Sampler::Bridge { sigma, mix }),
            "gaussian" => Some(Sampler::Gaussian { sigma, mix }),
            _ => None,
        }
    }

    /// The pair distance's standard deviation and the mix (`None` for uniform).
    pub fn sigma_mix(&self) -> Option<(f64, f64)> {
        match self {
            Sampler::Uniform => None,
            Sampler::Bridge { sigma, mix } | Sampler::Gaussian { sigma, mix } => Some((*sigma, *mix)),
        }
    }

    /// Checks `sigma` and `mix`.
    pub fn validate(&self) -> Result<(), ParamError> {
        match self.sigma_mix() {
            Some((s, _)) if !(s.is_finite() && s > 0.0) => {
                Err(ParamError::new("sampler_sigma", format!("must be a finite number > 0, got {s}")))
            }
            Some((_, m)) if !(0.0..=1.0).contains(&m) => {
                Err(ParamError::new("sampler_mix", format!("must lie in [0, 1], got {m}")))
            }
            _ => Ok(()),
        }
    }
}

/// A standard normal draw (Box-Muller with `libm`, so every machine draws the same numbers).
fn standard_normal<R: PlannerRng + ?Sized>(rng: &mut R) -> f64 {
    let u1 = 1.0 - rng.random(); // (0, 1]: the logarithm stays finite
    let u2 = rng.random();
    libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(std::f64::consts::TAU * u2)
}

/// A state at distance `|N(0, sigma)|` from `a` (at most as far as the uniform draw it heads to).
fn near<Sp: StateSpace, R: PlannerRng + ?Sized>(space: &Sp, a: &Sp::State, sigma: f64, rng: &mut R) -> Sp::State {
    let r = (sigma * standard_normal(rng)).abs();
    let towards = space.sample_uniform(rng);
    let d = space.distance(a, &towards);
    if d <= r || d == 0.0 {
        towards
    } else {
        space.interpolate(a, &towards, r / d)
    }
}

/// Draws a sample with `sampler`; for the narrow-passage samplers, records how it was found.
#[allow(clippy::too_many_arguments)]
pub fn draw<Sp, Mc, R, S>(
    sampler: &Sampler,
    space: &Sp,
    checker: &Mc,
    rng: &mut R,
    iteration: u64,
    tree: TreeId,
    sink: &mut S,
) -> Sp::State
where
    Sp: StateSpace,
    Mc: MotionChecker<Sp::State>,
    R: PlannerRng + ?Sized,
    S: EventSink<Sp::State>,
{
    let Some((sigma, mix)) = sampler.sigma_mix() else {
        return space.sample_uniform(rng);
    };
    // The mix draw comes first; a uniform sample then records nothing beyond `sample`.
    if rng.random() >= mix {
        return space.sample_uniform(rng);
    }
    let bridge = matches!(sampler, Sampler::Bridge { .. });
    let mut rejected: Vec<Sp::State> = Vec::new();
    let mut checks = 0u32;
    let mut found = None;
    let mut tries = 0;
    while tries < MAX_TRIES {
        tries += 1;
        let a = space.sample_uniform(rng);
        checks += 1;
        let a_free = checker.state_free(&a);
        let accepted = if bridge {
            if a_free {
                None
            } else {
                let b = near(space, &a, sigma, rng);
                checks += 1;
                if checker.state_free(&b) {
                    None
                } else {
                    let m = space.interpolate(&a, &b, 0.5);
                    checks += 1;
                    checker.state_free(&m).then_some(m)
                }
            }
        } else {
            let b = near(space, &a, sigma, rng);
            checks += 1;
            match (a_free, checker.state_free(&b)) {
                (true, false) => Some(a.clone()),
                (false, true) => Some(b),
                _ => None,
            }
        };
        match accepted {
            Some(s) => {
                found = Some(s);
                break;
            }
            None if rejected.len() < MAX_RECORDED_REJECTS => rejected.push(a),
            None => {}
        }
    }
    let fallback = found.is_none();
    let sample = found.unwrap_or_else(|| space.sample_uniform(rng));
    emit!(
        sink,
        Event::SamplerTries(SamplerTries {
            iteration,
            sampler: sampler.name().to_string(),
            tries,
            state_checks: checks,
            rejected,
            fallback,
            tree,
        })
    );
    sample
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::{ObstacleWorld, PointRobot, RobotChecker};
    use crate::map::{Bounds, Obstacle};
    use crate::rng::ChaChaSource;
    use crate::space::Point2Space;

    /// A wall across the middle with a 0.2-wide gap.
    fn world() -> ObstacleWorld {
        ObstacleWorld::new(&[
            Obstacle::Rect { min: [0.0, 4.5], max: [4.9, 5.5] },
            Obstacle::Rect { min: [5.1, 4.5], max: [10.0, 5.5] },
        ])
    }

    #[test]
    fn samplers_return_free_states_where_they_should() {
        let w = world();
        let space = Point2Space::new(Bounds { min: [0.0, 0.0], max: [10.0, 10.0] });
        let checker =
            RobotChecker { space: &space, body: PointRobot { world: &w }, mode: crate::collision::EdgeMode::Certified };
        for sampler in [Sampler::Bridge { sigma: 0.8, mix: 1.0 }, Sampler::Gaussian { sigma: 0.3, mix: 1.0 }] {
            let mut rng = ChaChaSource::new(1);
            let (mut accepted, mut near_wall) = (0, 0);
            for it in 0..200 {
                let mut events = crate::sink::VecSink::<[f64; 2]>::default();
                let s = draw(&sampler, &space, &checker, &mut rng, it, 0, &mut events);
                let Some(Event::SamplerTries(t)) = events.0.first() else { panic!("no sampler_tries event") };
                assert!(t.tries >= 1 && t.tries <= MAX_TRIES && t.state_checks >= t.tries);
                assert_eq!(t.rejected.len(), (t.tries as usize - 1).min(MAX_RECORDED_REJECTS));
                if t.fallback {
                    continue;
                }
                accepted += 1;
                assert!(checker.state_free(&s), "{sampler:?} gave {s:?} in collision");
                if matches!(sampler, Sampler::Bridge { .. }) {
                    // Midway between two points of the wall band, and free: inside the gap.
                    assert!((4.5..=5.5).contains(&s[1]) && (4.9..=5.1).contains(&s[0]), "bridge sample {s:?}");
                }
                near_wall += usize::from((s[1] - 5.0).abs() < 1.5);
            }
            // Uniform samples would fall within 1.5 of the wall band's centre 30 % of the time.
            assert!(
                accepted > 20 && near_wall * 10 > accepted * 6,
                "{sampler:?}: {near_wall} of {accepted} near the wall"
            );
        }
    }

    #[test]
    fn uniform_draws_exactly_what_the_space_draws_and_records_nothing() {
        let w = world();
        let space = Point2Space::new(Bounds { min: [0.0, 0.0], max: [10.0, 10.0] });
        let checker =
            RobotChecker { space: &space, body: PointRobot { world: &w }, mode: crate::collision::EdgeMode::Certified };
        let (mut a, mut b) = (ChaChaSource::new(3), ChaChaSource::new(3));
        let mut events = crate::sink::VecSink::<[f64; 2]>::default();
        for it in 0..10 {
            assert_eq!(
                draw(&Sampler::Uniform, &space, &checker, &mut a, it, 0, &mut events),
                space.sample_uniform(&mut b)
            );
        }
        assert!(events.0.is_empty());
    }

    #[test]
    fn a_world_without_obstacles_falls_back_after_the_limit() {
        let w = ObstacleWorld::new(&[]);
        let space = Point2Space::new(Bounds { min: [0.0, 0.0], max: [1.0, 1.0] });
        let checker =
            RobotChecker { space: &space, body: PointRobot { world: &w }, mode: crate::collision::EdgeMode::Certified };
        let mut events = crate::sink::VecSink::<[f64; 2]>::default();
        let mut rng = ChaChaSource::new(0);
        draw(&Sampler::Bridge { sigma: 0.1, mix: 1.0 }, &space, &checker, &mut rng, 1, 0, &mut events);
        let Some(Event::SamplerTries(t)) = events.0.first() else { panic!() };
        assert!(t.fallback && t.tries == MAX_TRIES && t.rejected.len() == MAX_RECORDED_REJECTS);
    }
}
