//! Parameters of the RANSAC driver, with OpenCV's `estimateAffinePartial2D` defaults
//! (method.md §1.6: threshold `0.04 * 512` px, confidence 0.99, 2000 iterations, 10 refinements).
//! The user-facing ones are the `ransac.*` parameter group ([`RansacParams`]); the driver's
//! [`RansacConfig`] adds the refinement and the seed.

use super::RansacError;
use crate::CANVAS_PX;
use crate::param_group;
use crate::params::Range;
use serde::{Deserialize, Serialize};

/// The inlier threshold of the reference implementation: 4 % of the 512 px map side.
pub const DEFAULT_THRESHOLD_PX: f64 = 0.04 * CANVAS_PX as f64;

param_group! {
    /// The Sim(2) RANSAC (`ransac.*`, method.md §1.6).
    #[derive(Copy)]
    pub struct RansacParams {
        /// Inlier threshold in floorplan pixels of the 512 canvas (0.04 * 512).
        threshold_px: f64 = DEFAULT_THRESHOLD_PX => Range::above(0.0, 1e6),
        /// Maximum number of RANSAC iterations.
        max_iterations: usize = 2000 => Range::closed(1.0, 1e6),
        /// Confidence of the adaptive iteration count, in (0, 1).
        confidence: f64 = 0.99 => Range::open(0.0, 1.0),
    }
}

/// How the RANSAC driver samples, scores, stops and refines.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RansacConfig {
    /// A datum is an inlier when its residual is `<= threshold_px` (OpenCV's
    /// `ransacReprojThreshold`).
    pub threshold_px: f64,
    /// Probability that at least one all-inlier sample is drawn; sets the adaptive
    /// iteration count `log(1 - p) / log(1 - w^m)`.
    pub confidence: f64,
    /// Upper bound on the number of minimal samples drawn.
    pub max_iterations: usize,
    /// Rounds of least-squares refit and inlier re-selection after a new best model
    /// (0 disables refinement: the model is then the best minimal-sample fit).
    pub refine_iterations: usize,
    /// Refine every new best model during the search (LO-RANSAC) rather than only the final
    /// one. It raises the inlier ratio estimate early, so the adaptive stop comes sooner.
    pub local_optimization: bool,
    /// Seed of the sampler's ChaCha8 stream.
    pub seed: u64,
}

impl From<&RansacParams> for RansacConfig {
    /// The parameters with 10 refinement rounds, LO-RANSAC and seed 0.
    fn from(p: &RansacParams) -> Self {
        Self {
            threshold_px: p.threshold_px,
            confidence: p.confidence,
            max_iterations: p.max_iterations,
            refine_iterations: 10,
            local_optimization: true,
            seed: 0,
        }
    }
}

impl Default for RansacConfig {
    fn default() -> Self {
        Self::from(&RansacParams::default())
    }
}

impl RansacConfig {
    /// The user-facing part.
    pub fn params(&self) -> RansacParams {
        RansacParams {
            threshold_px: self.threshold_px,
            max_iterations: self.max_iterations,
            confidence: self.confidence,
        }
    }

    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), RansacError> {
        Ok(self.params().validate()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_opencv_and_valid() {
        let config = RansacConfig::default();
        assert_eq!(config.threshold_px, 20.48);
        assert_eq!(config.confidence, 0.99);
        assert_eq!(config.max_iterations, 2000);
        assert!(config.validate().is_ok());
    }

    #[test]
    fn rejects_out_of_range_fields() {
        let field_of = |config: RansacConfig| match config.validate() {
            Err(RansacError::InvalidParam(e)) => e.field,
            other => panic!("{other:?}"),
        };
        let ok = RansacConfig::default();
        let bad_threshold = RansacConfig {
            threshold_px: f64::NAN,
            ..ok.clone()
        };
        assert_eq!(field_of(bad_threshold), "threshold_px");
        for confidence in [0.0, 1.0, -0.5, f64::NAN] {
            let config = RansacConfig {
                confidence,
                ..ok.clone()
            };
            assert_eq!(field_of(config), "confidence");
        }
        let zero_iterations = RansacConfig {
            max_iterations: 0,
            ..ok
        };
        assert_eq!(field_of(zero_iterations), "max_iterations");
    }

    #[test]
    fn parses_partial_json_and_rejects_unknown_fields() {
        let config: RansacConfig = serde_json::from_str(r#"{"seed": 7}"#).unwrap();
        assert_eq!(config.seed, 7);
        assert_eq!(config.threshold_px, DEFAULT_THRESHOLD_PX);
        assert!(serde_json::from_str::<RansacConfig>(r#"{"thresh": 1}"#).is_err());
    }
}
