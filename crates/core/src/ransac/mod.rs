//! Robust model fitting: a generic RANSAC driver and the Sim(2) estimator the method needs.
//!
//! SceneAligner aligns the density map to the floorplan with a 4-DoF similarity estimated by
//! RANSAC from the learned correspondences (paper Sec. 3.3; method.md §1.6). The reference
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

pub use config::{DEFAULT_THRESHOLD_PX, RansacConfig, RansacParams};
pub use driver::{Ransac, adaptive_iterations};
pub use estimator::Estimator;
pub use result::RansacResult;
pub use sampler::{Sampler, UniformSampler};
pub use sim2_estimator::{RefitWeighting, ScaleMode, Sim2Estimator};

use thiserror::Error;

/// Why a RANSAC configuration or estimator cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RansacError {
    /// A parameter is out of range.
    #[error("RANSAC parameter {0}")]
    InvalidParam(#[from] crate::params::ParamError),
    /// A fixed Sim(2) scale must be finite and positive.
    #[error("fixed scale must be finite and > 0, got {scale}")]
    InvalidFixedScale {
        /// The rejected scale.
        scale: f64,
    },
}
