//! The string-valued choices of SPEC 3.3 as Rust enums, spelled in lowercase as the SPEC
//! writes them (`reconstruction.backend: pi3`), so a typo is an error, not a silent default.

use super::value::{ParamField, ParamValue};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Declares a lowercase string enum with its parameter conversion and `Display`.
macro_rules! choice_enum {
    (
        $(#[doc = $doc:literal])*
        $name:ident, $type_text:literal {
            $( $(#[doc = $vdoc:literal])* $variant:ident = $text:literal, )+
        }
    ) => {
        $(#[doc = $doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
        #[serde(rename_all = "lowercase")]
        pub enum $name {
            $( $(#[doc = $vdoc])* $variant, )+
        }

        impl $name {
            /// Every choice, in SPEC order.
            pub const ALL: &'static [$name] = &[$($name::$variant),+];

            /// The lowercase name used in parameters.
            pub fn as_str(&self) -> &'static str {
                match self {
                    $( $name::$variant => $text, )+
                }
            }

            /// The choice named `text` (exact lowercase spelling).
            pub fn from_name(text: &str) -> Option<Self> {
                match text {
                    $( $text => Some($name::$variant), )+
                    _ => None,
                }
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.as_str())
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

/// Which transform the node broadcasts (`tf_mode`; REP-105, nav2_amcl's conventions).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TfMode {
    /// map -> odom from the alignment and odom -> base (the default, as amcl).
    MapOdom,
    /// No transform: a fusing node (robot_localization) consumes `floorplan_pose`.
    None,
    /// map -> frames.base, only for robots without odometry.
    MapBase,
}

impl TfMode {
    /// Every choice.
    pub const ALL: &'static [TfMode] = &[Self::MapOdom, Self::None, Self::MapBase];

    /// The name used in parameters.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::MapOdom => "map_odom",
            Self::None => "none",
            Self::MapBase => "map_base",
        }
    }

    /// The choice named `text` (exact spelling).
    pub fn from_name(text: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|m| m.as_str() == text)
    }
}

impl fmt::Display for TfMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl ParamField for TfMode {
    const TYPE: &'static str = "string (map_odom | none | map_base)";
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
