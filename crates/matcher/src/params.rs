//! The matcher stage's parameters (`matcher.*`), declared once with their ranges.

use fpl_core::param_group;
use fpl_core::params::{ParamError, Range};

/// Worker threads of the classical search by default.
pub const DEFAULT_THREADS: usize = 2;

fpl_core::param_choice! {
    /// How density-map pixels are matched to floorplan pixels (`matcher.backend`, method.md §1.5).
    MatcherBackend, "string (classical | learned | ground_truth)" {
        /// A weight-free classical matcher.
        Classical = "classical",
        /// DINOv3 with LoRA (the paper's matcher; needs a model file).
        Learned = "learned",
        /// TEST INSTRUMENT: correspondences made from the ground-truth poses of a bag
        /// (`topics.ground_truth`); it measures everything but the matcher.
        GroundTruth = "ground_truth",
    }
}

impl MatcherBackend {
    /// Whether the matcher loads a model from `matcher.model_path`.
    pub fn needs_model(&self) -> bool {
        matches!(self, Self::Learned)
    }
}

param_group! {
    /// Density-map to floorplan matching (`matcher.*`, method.md §1.5).
    pub struct MatcherParams {
        /// Backend: classical (weight-free) or learned (DINOv3 + LoRA ONNX model).
        backend: MatcherBackend = MatcherBackend::Classical,
        /// ONNX encoder file of the learned matcher.
        model_path: String = String::new(),
        /// Reject a chunk whose matcher confidence (in [0, 1]) is below this.
        min_confidence: f64 = 0.6 => Range::closed(0.0, 1.0),
        /// Worker threads of the classical search (1 or 2); the poses do not depend on it.
        threads: usize = DEFAULT_THREADS => Range::closed(1.0, 2.0),
    }
    rules = rules;
}

/// The learned backend names its model.
fn rules(p: &MatcherParams) -> Result<(), ParamError> {
    ParamError::check(
        !p.backend.needs_model() || !p.model_path.is_empty(),
        "model_path",
        format!("{:?}", p.model_path),
        format!("matcher.backend `{}` needs a model file", p.backend),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use fpl_core::params::{ParamField, ParamValue};

    #[test]
    fn ranges_and_the_model_rule() {
        assert!(MatcherParams::default().validate().is_ok());
        for threads in [0, 3] {
            let p = MatcherParams {
                threads,
                ..MatcherParams::default()
            };
            assert_eq!(p.validate().unwrap_err().field, "threads");
        }
        let learned = MatcherParams {
            backend: MatcherBackend::Learned,
            ..MatcherParams::default()
        };
        assert_eq!(learned.validate().unwrap_err().field, "model_path");
    }

    #[test]
    fn backend_names_are_strict() {
        assert_eq!(MatcherBackend::from_name("Learned"), None);
        assert_eq!(
            MatcherBackend::from_name("ground_truth"),
            Some(MatcherBackend::GroundTruth)
        );
        assert!(!MatcherBackend::GroundTruth.needs_model());
        assert_eq!(MatcherBackend::from_param(&ParamValue::Integer(1)), None);
    }
}
