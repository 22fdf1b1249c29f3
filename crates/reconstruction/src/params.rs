//! The reconstruction stage's parameters (`reconstruction.*`), declared once with their ranges:
//! which backend makes the chunk's 3D scene, and how the depth backend samples pixels and which
//! depths it trusts.

use fpl_core::param_group;
use fpl_core::params::{ParamError, Range};

/// Largest accepted pixel stride.
pub const MAX_STRIDE_PX: usize = 64;

fpl_core::param_choice! {
    /// Where a chunk's 3D scene comes from (`reconstruction.backend`).
    ReconstructionBackend, "string (depth | pi3 | vggt)" {
        /// Depth images back-projected with the camera intrinsics and odometry (metric).
        Depth = "depth",
        /// The pi3 feed-forward model on the chunk's images (method.md §1.1; needs a model file).
        Pi3 = "pi3",
        /// The VGGT model (method.md §2; needs a model file).
        Vggt = "vggt",
    }
}

impl ReconstructionBackend {
    /// Whether the backend loads a model from `reconstruction.model_path`.
    pub fn needs_model(&self) -> bool {
        !matches!(self, Self::Depth)
    }

    /// Whether the backend's scene is in metres (so the Sim(2) scale may be fixed).
    pub fn is_metric(&self) -> bool {
        matches!(self, Self::Depth)
    }
}

param_group! {
    /// The 3D reconstruction of a chunk (`reconstruction.*`, method.md §1.1, 2).
    pub struct ReconstructionParams {
        /// Backend: depth (metric, from depth images), pi3 or vggt (ONNX models).
        backend: ReconstructionBackend = ReconstructionBackend::Depth,
        /// ONNX model file of the pi3 / vggt backend.
        model_path: String = String::new(),
        /// Depth backend: back-project every n-th pixel in both directions (1 = all); 0 = by the image's width: 2, and width / 160 for images wider than 320 px (4 for 640 x 480), the sampling the suites measure.
        depth_stride_px: usize = 0 => Range::closed(0.0, MAX_STRIDE_PX as f64),
        /// Depth backend: ignore depths below this (sensor blind zone, the robot itself), metres.
        min_depth_m: f64 = 0.1 => Range::closed(0.0, 1e6),
        /// Depth backend: ignore depths above this (noise grows with the square of depth), metres.
        max_depth_m: f64 = 20.0 => Range::above(0.0, 1e6),
        /// pi3 / vggt backends: keep the point of every n-th pixel in both directions (1 = all).
        point_stride_px: usize = 1 => Range::closed(1.0, MAX_STRIDE_PX as f64),
    }
    rules = rules;
}

/// The depth band is not empty; a learned backend names its model.
fn rules(p: &ReconstructionParams) -> Result<(), ParamError> {
    ParamError::check(
        p.max_depth_m > p.min_depth_m,
        "max_depth_m",
        p.max_depth_m,
        "must be above min_depth_m",
    )?;
    ParamError::check(
        !p.backend.needs_model() || !p.model_path.is_empty(),
        "model_path",
        format!("{:?}", p.model_path),
        format!("reconstruction.backend `{}` needs a model file", p.backend),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_bad_values_do_not() {
        let ok = ReconstructionParams::default();
        assert!(ok.validate().is_ok());
        let bad = [
            (
                "depth_stride_px",
                ReconstructionParams {
                    depth_stride_px: MAX_STRIDE_PX + 1,
                    ..ok.clone()
                },
            ),
            (
                "min_depth_m",
                ReconstructionParams {
                    min_depth_m: -0.1,
                    ..ok.clone()
                },
            ),
            (
                "min_depth_m",
                ReconstructionParams {
                    min_depth_m: f64::NAN,
                    ..ok.clone()
                },
            ),
            (
                "max_depth_m",
                ReconstructionParams {
                    max_depth_m: 0.1,
                    ..ok.clone()
                },
            ),
            (
                "max_depth_m",
                ReconstructionParams {
                    max_depth_m: f64::INFINITY,
                    ..ok.clone()
                },
            ),
            (
                "model_path",
                ReconstructionParams {
                    backend: ReconstructionBackend::Pi3,
                    ..ok.clone()
                },
            ),
        ];
        for (field, p) in bad {
            assert_eq!(p.validate().unwrap_err().field, field, "{p:?}");
        }
    }

    #[test]
    fn backend_names_round_trip() {
        for b in ReconstructionBackend::ALL {
            assert_eq!(ReconstructionBackend::from_name(b.as_str()), Some(*b));
        }
        use fpl_core::params::{ParamField, ParamValue};
        assert_eq!(
            ReconstructionBackend::from_param(&ParamValue::String("colmap".into())),
            None
        );
    }
}
