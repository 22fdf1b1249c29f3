//! The string-valued choices of the engine's and the node's own parameters (method.md §3.3) as
//! Rust enums, spelled as method.md §3.3 writes them, so a typo is an error, not a silent default.
//! The stages' choices live with their stages ([`ReconstructionBackend`], [`MatcherBackend`]).

pub use fpl_matcher::MatcherBackend;
pub use fpl_reconstruction::ReconstructionBackend;

fpl_core::param_choice! {
    /// Where gravity comes from (`gravity.source`, method.md §1.2).
    GravitySource, "string (odom | imu | geocalib | upright)" {
        /// The odometry frame's -z (REP-105: odom is gravity-aligned on ground robots).
        Odom = "odom",
        /// The IMU's gravity measurement.
        Imu = "imu",
        /// GeoCalib per photo, spherical medoid (the authors' choice; needs a model file).
        Geocalib = "geocalib",
        /// Consensus of the cameras' down axes (photos taken upright).
        Upright = "upright",
    }
}

fpl_core::param_choice! {
    /// Where ONNX models run (`onnx.device`).
    OnnxDevice, "string (cpu | cuda)" {
        /// The CPU execution provider.
        Cpu = "cpu",
        /// NVIDIA GPUs through the CUDA execution provider.
        Cuda = "cuda",
    }
}

fpl_core::param_choice! {
    /// Which transform the node broadcasts (`tf_mode`; REP-105, nav2_amcl's conventions).
    TfMode, "string (map_odom | none | map_base)" {
        /// map -> odom from the alignment and odom -> base (the default, as amcl).
        MapOdom = "map_odom",
        /// No transform: a fusing node (robot_localization) consumes `floorplan_pose`.
        None = "none",
        /// map -> frames.base, only for robots without odometry.
        MapBase = "map_base",
    }
}

impl GravitySource {
    /// Whether the source loads a model from `gravity.model_path`.
    pub fn needs_model(&self) -> bool {
        matches!(self, Self::Geocalib)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fpl_core::params::{ParamField, ParamValue};

    #[test]
    fn names_round_trip() {
        for b in ReconstructionBackend::ALL {
            assert_eq!(ReconstructionBackend::from_name(b.as_str()), Some(*b));
        }
        for g in GravitySource::ALL {
            assert_eq!(GravitySource::from_name(&g.to_string()), Some(*g));
        }
        assert_eq!(MatcherBackend::from_name("Learned"), None);
        assert_eq!(
            MatcherBackend::from_name("ground_truth"),
            Some(MatcherBackend::GroundTruth)
        );
        assert!(!MatcherBackend::GroundTruth.needs_model());
        assert_eq!(
            serde_json::to_string(&GravitySource::Geocalib).unwrap(),
            "\"geocalib\""
        );
    }

    #[test]
    fn parameter_conversion_is_strict() {
        assert_eq!(
            ReconstructionBackend::from_param(&ParamValue::String("pi3".into())),
            Some(ReconstructionBackend::Pi3)
        );
        assert_eq!(
            ReconstructionBackend::from_param(&ParamValue::String("colmap".into())),
            None
        );
        assert_eq!(MatcherBackend::from_param(&ParamValue::Integer(1)), None);
    }

    #[test]
    fn tf_modes_round_trip() {
        for m in TfMode::ALL {
            assert_eq!(TfMode::from_param(&m.to_param()), Some(*m));
        }
        assert_eq!(TfMode::from_name("map-odom"), None);
        assert_eq!(
            serde_json::to_string(&TfMode::MapBase).unwrap(),
            "\"map_base\""
        );
    }
}
