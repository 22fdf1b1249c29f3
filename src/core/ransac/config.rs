//! Parameters of the RANSAC driver, with OpenCV's `estimateAffinePartial2D` defaults
//! (SPEC 1.6: threshold `0.04 * 512` px, confidence 0.99, 2000 iterations, 10 refinements).

use super::RansacError;
use serde::{Deserialize, Serialize};

/// The inlier threshold of the reference implementation: 4 % of the 512 px map side.
pub const DEFAULT_THRESHOLD_PX: f64 = 0.04 * 512.0;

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

impl Default for RansacConfig {
    fn default() -> Self {
        Self {
            threshold_px: DEFAULT_THRESHOLD_PX,
            confidence: 0.99,
            max_iterations: 2000,
            refine_iterations: 10,
            local_optimization: true,
            seed: 0,
        }
    }
}

impl RansacConfig {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), RansacError> {
        if !(self.threshold_px.is_finite() && self.threshold_px > 0.0) {
            return Err(RansacError::InvalidThreshold {
                threshold_px: self.threshold_px,
            });
        }
        if !(self.confidence > 0.0 && self.confidence < 1.0) {
            return Err(RansacError::InvalidConfidence {
                confidence: self.confidence,
            });
        }
        if self.max_iterations == 0 {
            return Err(RansacError::InvalidMaxIterations {
                max_iterations: self.max_iterations,
            });
        }
        Ok(())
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
        let bad_threshold = RansacConfig {
            threshold_px: f64::NAN,
            ..RansacConfig::default()
        };
        assert!(matches!(
            bad_threshold.validate(),
            Err(RansacError::InvalidThreshold { .. })
        ));
        for confidence in [0.0, 1.0, -0.5, f64::NAN] {
            let config = RansacConfig {
                confidence,
                ..RansacConfig::default()
            };
            assert!(matches!(
                config.validate(),
                Err(RansacError::InvalidConfidence { .. })
            ));
        }
        let zero_iterations = RansacConfig {
            max_iterations: 0,
            ..RansacConfig::default()
        };
        assert_eq!(
            zero_iterations.validate(),
            Err(RansacError::InvalidMaxIterations { max_iterations: 0 })
        );
    }

    #[test]
    fn parses_partial_json_and_rejects_unknown_fields() {
        let config: RansacConfig = serde_json::from_str(r#"{"seed": 7}"#).unwrap();
        assert_eq!(config.seed, 7);
        assert_eq!(config.threshold_px, DEFAULT_THRESHOLD_PX);
        assert!(serde_json::from_str::<RansacConfig>(r#"{"thresh": 1}"#).is_err());
    }
}
