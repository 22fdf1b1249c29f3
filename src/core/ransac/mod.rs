//! Robust model fitting: a generic RANSAC driver and the Sim(2) estimator the method needs.
//!
//! SceneAligner aligns the density map to the floorplan with a 4-DoF similarity estimated by
//! RANSAC from the learned correspondences (paper Sec. 3.3; SPEC 1.6). The reference
//! implementation calls OpenCV's `estimateAffinePartial2D` (2-point minimal solver, inlier
//! threshold `0.04 * 512 = 20.48` px, confidence 0.99, at most 2000 iterations, then
//! Levenberg-Marquardt on the inliers). This module reproduces that procedure with the same
//! defaults and three deliberate improvements, each documented where it lives:
//! - MSAC scoring instead of a plain inlier count ([`driver`]);
//! - local optimisation of every new best model (LO-RANSAC, Chum et al. 2003) and iterated
//!   re-estimation of the inlier set after the least-squares refit ([`driver`]);
//! - the refit in closed form by Umeyama (1991) instead of Levenberg-Marquardt ([`umeyama`]):
//!   both reach the same least-squares optimum.
//!
//! The layout follows COLMAP's `RANSAC<Estimator, Sampler>` and kornia-rs `ransac/`: an
//! [`Estimator`] knows its minimal sample size, how to fit, score and refit a model; a
//! [`Sampler`] owns a seeded RNG; [`Ransac`] drives them under a [`RansacConfig`] and returns a
//! [`RansacResult`] whose `model` is `None` for degenerate input. Everything is deterministic
//! given `RansacConfig::seed`.

pub mod config;
pub mod driver;
pub mod estimator;
pub mod result;
pub mod sampler;
pub mod sim2_estimator;
pub mod umeyama;

#[cfg(test)]
mod synthetic;

pub use config::{DEFAULT_THRESHOLD_PX, RansacConfig};
pub use driver::{Ransac, adaptive_iterations};
pub use estimator::Estimator;
pub use result::RansacResult;
pub use sampler::{Sampler, UniformSampler};
pub use sim2_estimator::{RefitWeighting, ScaleMode, Sim2Estimator};

use thiserror::Error;

/// Why a RANSAC configuration or estimator cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RansacError {
    /// The inlier threshold must be finite and positive.
    #[error("threshold_px must be finite and > 0, got {threshold_px}")]
    InvalidThreshold {
        /// The rejected threshold, in pixels.
        threshold_px: f64,
    },
    /// The confidence must lie strictly between 0 and 1.
    #[error("confidence must be in (0, 1), got {confidence}")]
    InvalidConfidence {
        /// The rejected confidence.
        confidence: f64,
    },
    /// At least one iteration is needed.
    #[error("max_iterations must be >= 1, got {max_iterations}")]
    InvalidMaxIterations {
        /// The rejected iteration limit.
        max_iterations: usize,
    },
    /// A fixed Sim(2) scale must be finite and positive.
    #[error("fixed scale must be finite and > 0, got {scale}")]
    InvalidFixedScale {
        /// The rejected scale.
        scale: f64,
    },
}
