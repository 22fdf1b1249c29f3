//! Odometry that drifts: the robot's reported motion is its true motion, step by step
//! between views, with the errors of wheel odometry. Each step's translation (in the base
//! frame at its start) is scaled by `1 + scale_error` and gets Gaussian noise of
//! `translation_sigma_m_per_sqrt_m * sqrt(d)` per axis; its rotation gets a yaw error of
//! `yaw_bias_rad_per_m * d * (1 + yaw_bias_jitter * g)` plus
//! `yaw_sigma_rad_per_sqrt_m * sqrt(d) * g'` plus `turn_scale_error * turn` (`d` the true
//! distance of the step, `turn` its true yaw change, `g`, `g'` standard normal). The reported
//! pose is the previous reported pose times the erroneous step, so errors accumulate as they
//! do on a robot. [`OdometryNoise::EXACT`] reports the true motion.

use super::SimError;
use super::sensor::gaussian;
use fpl_core::frames::rigid::Rigid3;
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand_chacha::ChaCha8Rng;

/// The error model of the reported odometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometryNoise {
    /// Relative error of every travelled distance (0.02: 2 % too long).
    pub scale_error: f64,
    /// Systematic yaw error per metre travelled, radians.
    pub yaw_bias_rad_per_m: f64,
    /// Relative standard deviation of each step's bias (the shorthand `drift_rad_per_m` of
    /// `SceneOptions` uses 0.3).
    pub yaw_bias_jitter: f64,
    /// Random yaw error, radians per square root of a metre travelled.
    pub yaw_sigma_rad_per_sqrt_m: f64,
    /// Random translation error per axis, metres per square root of a metre travelled.
    pub translation_sigma_m_per_sqrt_m: f64,
    /// Relative error of every turn (wheel slip when turning in place).
    pub turn_scale_error: f64,
}

impl Default for OdometryNoise {
    fn default() -> Self {
        Self::EXACT
    }
}

impl OdometryNoise {
    /// Exact odometry.
    pub const EXACT: Self = Self {
        scale_error: 0.0,
        yaw_bias_rad_per_m: 0.0,
        yaw_bias_jitter: 0.0,
        yaw_sigma_rad_per_sqrt_m: 0.0,
        translation_sigma_m_per_sqrt_m: 0.0,
        turn_scale_error: 0.0,
    };

    /// A yaw drift of `rad_per_m` per metre, each step's within 30 % (`drift_rad_per_m`).
    pub fn yaw_drift(rad_per_m: f64) -> Self {
        Self {
            yaw_bias_rad_per_m: rad_per_m,
            yaw_bias_jitter: 0.3,
            ..Self::EXACT
        }
    }

    /// True when the odometry is exact.
    pub fn is_exact(&self) -> bool {
        *self == Self::EXACT
    }

    /// Checks that every value is finite and the sigmas are not negative.
    pub fn validate(&self) -> Result<(), SimError> {
        for (name, v, signed) in [
            ("odometry.scale_error", self.scale_error, true),
            ("odometry.yaw_bias_rad_per_m", self.yaw_bias_rad_per_m, true),
            ("odometry.yaw_bias_jitter", self.yaw_bias_jitter, false),
            (
                "odometry.yaw_sigma_rad_per_sqrt_m",
                self.yaw_sigma_rad_per_sqrt_m,
                false,
            ),
            (
                "odometry.translation_sigma_m_per_sqrt_m",
                self.translation_sigma_m_per_sqrt_m,
                false,
            ),
            ("odometry.turn_scale_error", self.turn_scale_error, true),
        ] {
            if !v.is_finite() || (!signed && v < 0.0) {
                return Err(SimError::InvalidSetting {
                    name,
                    reason: format!(
                        "{v} must be finite{}",
                        if signed { "" } else { " and >= 0" }
                    ),
                });
            }
        }
        if self.scale_error <= -1.0 {
            return Err(SimError::InvalidSetting {
                name: "odometry.scale_error",
                reason: format!("{} would reverse the motion", self.scale_error),
            });
        }
        Ok(())
    }

    /// The reported odometry: starts at `start` and applies each true step
    /// (`base_i^-1 * base_i+1`) with this model's errors. Random draws come from `rng`, only
    /// for the terms that are not zero (exact odometry draws nothing).
    pub fn integrate(&self, start: Rigid3, steps: &[Rigid3], rng: &mut ChaCha8Rng) -> Vec<Rigid3> {
        let mut out = Vec::with_capacity(steps.len() + 1);
        let mut current = start;
        out.push(current);
        for step in steps {
            current *= self.erroneous(step, rng);
            out.push(current);
        }
        out
    }

    /// One step as the odometry reports it.
    fn erroneous(&self, step: &Rigid3, rng: &mut ChaCha8Rng) -> Rigid3 {
        if self.is_exact() {
            return *step;
        }
        let t = step.translation.vector;
        let d = t.norm();
        let root = d.sqrt();
        let mut yaw_err = 0.0;
        if self.yaw_bias_rad_per_m != 0.0 {
            let jitter = if self.yaw_bias_jitter != 0.0 {
                1.0 + self.yaw_bias_jitter * gaussian(rng)
            } else {
                1.0
            };
            yaw_err += self.yaw_bias_rad_per_m * d * jitter;
        }
        if self.yaw_sigma_rad_per_sqrt_m != 0.0 {
            yaw_err += self.yaw_sigma_rad_per_sqrt_m * root * gaussian(rng);
        }
        if self.turn_scale_error != 0.0 {
            let (_, _, turn) = step.rotation.euler_angles();
            yaw_err += self.turn_scale_error * turn;
        }
        let mut moved = t * (1.0 + self.scale_error);
        if self.translation_sigma_m_per_sqrt_m != 0.0 {
            let s = self.translation_sigma_m_per_sqrt_m * root;
            moved += Vector3::new(s * gaussian(rng), s * gaussian(rng), 0.0);
        }
        let err = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_err);
        Rigid3::from_parts(Translation3::from(moved), err * step.rotation)
    }
}

/// The true steps between consecutive poses: `pose_i^-1 * pose_i+1`.
pub fn steps_of(poses: &[Rigid3]) -> Vec<Rigid3> {
    poses.windows(2).map(|w| w[0].inverse() * w[1]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// A straight drive along x in `n` steps of `step_m`.
    fn straight(n: usize, step_m: f64) -> Vec<Rigid3> {
        (0..=n)
            .map(|i| Rigid3::translation(i as f64 * step_m, 0.0, 0.0))
            .collect()
    }

    fn yaw(p: &Rigid3) -> f64 {
        p.rotation.euler_angles().2
    }

    #[test]
    fn exact_odometry_is_the_truth_and_draws_nothing() {
        let poses = straight(10, 0.35);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let before = rng.clone();
        let out = OdometryNoise::EXACT.integrate(poses[0], &steps_of(&poses), &mut rng);
        for (a, b) in out.iter().zip(&poses) {
            assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
        }
        assert_eq!(rng, before);
    }

    #[test]
    fn scale_and_bias_accumulate_as_expected() {
        let poses = straight(20, 0.5);
        let model = OdometryNoise {
            scale_error: 0.1,
            ..OdometryNoise::EXACT
        };
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let out = model.integrate(poses[0], &steps_of(&poses), &mut rng);
        let end = out.last().unwrap().translation.vector;
        assert!((end.x - 11.0).abs() < 1e-9 && end.y.abs() < 1e-12, "{end}");
        let model = OdometryNoise {
            yaw_bias_rad_per_m: 0.02,
            ..OdometryNoise::EXACT
        };
        let out = model.integrate(poses[0], &steps_of(&poses), &mut rng);
        assert!((yaw(out.last().unwrap()) - 0.02 * 10.0).abs() < 1e-9);
        // Turning in place: only the turn error applies.
        let spin: Vec<Rigid3> = (0..=12)
            .map(|i| {
                Rigid3::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.1 * f64::from(i)),
                )
            })
            .collect();
        let model = OdometryNoise {
            turn_scale_error: 0.05,
            yaw_bias_rad_per_m: 0.02,
            ..OdometryNoise::EXACT
        };
        let out = model.integrate(spin[0], &steps_of(&spin), &mut rng);
        assert!((yaw(out.last().unwrap()) - 1.2 * 1.05).abs() < 1e-9);
        assert!(out.last().unwrap().translation.vector.norm() < 1e-12);
    }

    #[test]
    fn random_errors_grow_like_a_random_walk() {
        // Lateral error after L metres of straight driving with translation noise s / sqrt(m):
        // standard deviation s sqrt(L) (the yaw terms are off).
        let (n, step, s) = (100, 0.25, 0.05);
        let poses = straight(n, step);
        let model = OdometryNoise {
            translation_sigma_m_per_sqrt_m: s,
            ..OdometryNoise::EXACT
        };
        let trials = 400;
        let mut sum_sq = 0.0;
        for seed in 0..trials {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let out = model.integrate(poses[0], &steps_of(&poses), &mut rng);
            sum_sq += out.last().unwrap().translation.vector.y.powi(2);
        }
        let sd = (sum_sq / trials as f64).sqrt();
        let expected = s * (n as f64 * step).sqrt();
        assert!((sd / expected - 1.0).abs() < 0.15, "sd {sd} vs {expected}");
    }

    #[test]
    fn invalid_values_are_refused() {
        assert!(OdometryNoise::yaw_drift(0.01).validate().is_ok());
        for bad in [
            OdometryNoise {
                yaw_sigma_rad_per_sqrt_m: -0.1,
                ..OdometryNoise::EXACT
            },
            OdometryNoise {
                scale_error: f64::NAN,
                ..OdometryNoise::EXACT
            },
            OdometryNoise {
                scale_error: -1.0,
                ..OdometryNoise::EXACT
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
    }
}
