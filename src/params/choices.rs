//! The string-valued choices of SPEC 3.3 as Rust enums, spelled in lowercase as the SPEC
//! writes them (`reconstruction.backend: pi3`), so a typo is an error, not a silent default.

use super::value::{ParamField, ParamValue};

/// Declares a string enum ([`named_enum!`](crate::named_enum::named_enum)) with its
/// parameter conversion.
macro_rules! choice_enum {
    (
        $(#[doc = $doc:literal])*
        $name:ident, $type_text:literal {
            $( $(#[doc = $vdoc:literal])* $variant:ident = $text:literal, )+
        }
    ) => {
        crate::named_enum::named_enum! {
            $(#[doc = $doc])*
            pub enum $name ($type_text) {
                $( $(#[doc = $vdoc])* $variant = $text, )+
            }
        }

        impl ParamField for $name {
            const TYPE: &'static str = $type_text;
            fn to_param(&self) -> ParamValue {
                ParamValue::String(self.as_str().to_string())
            }
            fn from_param(value: &ParamValue) -> Option<Self> {
                match value {
                    ParamValue::String(s) => Self::from_name(s),
                    _ => None,
                }
            }
        }
    };
}

choice_enum! {
    /// Where a chunk's 3D scene comes from (`reconstruction.backend`).
    ReconstructionBackend, "string (depth | pi3 | vggt)" {
        /// Depth images back-projected with the camera intrinsics and odometry (metric).
        Depth = "depth",
        /// The pi3 feed-forward model on the chunk's images (SPEC 1.1; needs a model file).
        Pi3 = "pi3",
        /// The VGGT model (SPEC 2; needs a model file).
        Vggt = "vggt",
    }
}

choice_enum! {
    /// Where gravity comes from (`gravity.source`, SPEC 1.2).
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

choice_enum! {
    /// Where ONNX models run (`onnx.device`).
    OnnxDevice, "string (cpu | cuda)" {
        /// The CPU execution provider.
        Cpu = "cpu",
        /// NVIDIA GPUs through the CUDA execution provider.
        Cuda = "cuda",
    }
}

choice_enum! {
    /// How density-map pixels are matched to floorplan pixels (`matcher.backend`, SPEC 1.5).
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

choice_enum! {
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

impl GravitySource {
    /// Whether the source loads a model from `gravity.model_path`.
    pub fn needs_model(&self) -> bool {
        matches!(self, Self::Geocalib)
    }
}

impl MatcherBackend {
    /// Whether the matcher loads a model from `matcher.model_path`.
    pub fn needs_model(&self) -> bool {
        matches!(self, Self::Learned)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
