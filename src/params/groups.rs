//! The parameter groups of the node (SPEC 3.3 names, plus the chunking, alignment, density,
//! RANSAC and TF knobs a chunked localizer needs), each a typed struct.
//!
//! Every field is declared once, with its doc line, type and default: [`param_group!`] turns
//! that into the struct (serde, `deny_unknown_fields`), its `Default`, and the by-name access
//! that params files, `-p` overrides and the parameter listing use. The defaults equal
//! `config/floorplan_localizer.yaml` (a test checks it) and SPEC 1 / 3.3.

use super::choices::{GravitySource, MatcherBackend, OnnxDevice, ReconstructionBackend};
use super::value::{ParamField, ParamValue};
use serde::{Deserialize, Serialize};

/// One field of a group as the listing shows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct FieldInfo {
    /// The field name inside its group.
    pub name: &'static str,
    /// The expected type.
    pub type_name: &'static str,
    /// The doc line.
    pub doc: &'static str,
}

/// Why a value could not be stored in a field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum SetError {
    /// The group has no such field.
    Unknown,
    /// The value has the wrong type; the expected type.
    WrongType(&'static str),
}

/// Stores `value` in `field` if it converts.
pub(crate) fn set_typed<T: ParamField>(field: &mut T, value: &ParamValue) -> Result<(), SetError> {
    *field = T::from_param(value).ok_or(SetError::WrongType(T::TYPE))?;
    Ok(())
}

/// Declares a parameter group: struct, `Default`, field table and by-name get / set.
macro_rules! param_group {
    (
        $(#[doc = $gdoc:literal])*
        pub struct $group:ident {
            $( $(#[doc = $doc:literal])+ $field:ident : $ty:ty = $default:expr, )+
        }
    ) => {
        $(#[doc = $gdoc])*
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct $group {
            $( $(#[doc = $doc])+ pub $field: $ty, )+
        }

        impl Default for $group {
            fn default() -> Self {
                Self { $( $field: $default, )+ }
            }
        }

        impl $group {
            /// The fields, in declaration order.
            pub(crate) const FIELDS: &'static [FieldInfo] = &[
                $( FieldInfo {
                    name: stringify!($field),
                    type_name: <$ty as ParamField>::TYPE,
                    doc: concat!($($doc),+),
                }, )+
            ];

            /// The value of `field`, if the group has it.
            pub(crate) fn get_field(&self, field: &str) -> Option<ParamValue> {
                match field {
                    $( stringify!($field) => Some(ParamField::to_param(&self.$field)), )+
                    _ => None,
                }
            }

            /// Stores `value` in `field`.
            pub(crate) fn set_field(&mut self, field: &str, value: &ParamValue) -> Result<(), SetError> {
                match field {
                    $( stringify!($field) => set_typed(&mut self.$field, value), )+
                    _ => Err(SetError::Unknown),
                }
            }
        }
    };
}

param_group! {
    /// Frame ids (`frames.*`, SPEC 3.3).
    pub struct FrameParams {
        /// Fixed frame of the floorplan; poses are published in it.
        map: String = "map".to_string(),
        /// Odometry frame (REP-105); the node publishes map -> odom.
        odom: String = "odom".to_string(),
        /// Robot base frame whose pose `floorplan_pose` reports.
        base: String = "base_link".to_string(),
    }
}

param_group! {
    /// Input topic names (`topics.*`, SPEC 3.1); relative names resolve in the node namespace.
    pub struct TopicParams {
        /// Camera images (sensor_msgs/Image, or CompressedImage on `.../compressed`).
        image: String = "camera/image_raw".to_string(),
        /// Depth images (32FC1 metres or 16UC1 millimetres).
        depth: String = "camera/depth/image_raw".to_string(),
        /// Camera intrinsics (sensor_msgs/CameraInfo).
        camera_info: String = "camera/camera_info".to_string(),
        /// Floorplan image or occupancy grid (reliable, transient local).
        floorplan: String = "floorplan".to_string(),
        /// IMU (sensor_msgs/Imu), used by `gravity.source: imu`.
        imu: String = "imu/data".to_string(),
        /// Ground-truth camera poses, read by replay reports only.
        ground_truth: String = "ground_truth/camera_pose".to_string(),
        /// Initial pose prior for the tracker (PoseWithCovarianceStamped in frames.map, RViz).
        initial_pose: String = "/initialpose".to_string(),
    }
}

param_group! {
    /// The floorplan drawing (`floorplan.*`, SPEC 3.3).
    pub struct FloorplanParams {
        /// PNG/JPG or map_server YAML used instead of the topic; empty = use the topic.
        path: String = String::new(),
        /// Metres per floorplan pixel; 0 = unknown (poses are then in floorplan pixels).
        resolution: f64 = 0.0,
        /// [x, y, yaw] of the image's bottom-left corner in frames.map (map_server convention).
        origin: [f64; 3] = [0.0, 0.0, 0.0],
    }
}

param_group! {
    /// The 3D reconstruction of a chunk (`reconstruction.*`, SPEC 1.1, 2).
    pub struct ReconstructionParams {
        /// Backend: depth (metric, from depth images), pi3 or vggt (ONNX models).
        backend: ReconstructionBackend = ReconstructionBackend::Depth,
        /// ONNX model file of the pi3 / vggt backend.
        model_path: String = String::new(),
        /// Depth backend: back-project every n-th pixel in both directions (1 = all).
        depth_stride_px: usize = 2,
        /// Depth backend: ignore depths below this (metres).
        min_depth_m: f64 = 0.1,
        /// Depth backend: ignore depths above this (metres).
        max_depth_m: f64 = 20.0,
        /// pi3 / vggt backends: keep the point of every n-th pixel in both directions (1 = all).
        point_stride_px: usize = 1,
    }
}

param_group! {
    /// The gravity direction of a chunk (`gravity.*`, SPEC 1.2).
    pub struct GravityParams {
        /// Source: odom, imu, geocalib (ONNX model) or upright (photos taken upright).
        source: GravitySource = GravitySource::Odom,
        /// ONNX model file of GeoCalib's network (gravity.source: geocalib).
        model_path: String = String::new(),
    }
}

param_group! {
    /// Density-map to floorplan matching (`matcher.*`, SPEC 1.5).
    pub struct MatcherParams {
        /// Backend: classical (weight-free) or learned (DINOv3 + LoRA ONNX model).
        backend: MatcherBackend = MatcherBackend::Classical,
        /// ONNX encoder file of the learned matcher.
        model_path: String = String::new(),
        /// Reject a chunk whose matcher confidence (in [0, 1]) is below this.
        min_confidence: f64 = 0.6,
        /// Worker threads of the classical search (1 or 2); the poses do not depend on it.
        threads: usize = 2,
    }
}

param_group! {
    /// ONNX Runtime for the learned backends (`onnx.*`, docs/models.md).
    pub struct OnnxParams {
        /// libonnxruntime.so to load; empty = ORT_DYLIB_PATH, then .onnxruntime/ (scripts/setup_onnxruntime.sh).
        runtime_path: String = String::new(),
        /// Execution provider: cpu or cuda (needs the GPU build of ONNX Runtime and a build with --features cuda).
        device: OnnxDevice = OnnxDevice::Cpu,
        /// Intra-op threads of each model (0 = ONNX Runtime's choice).
        threads: usize = 2,
    }
}

param_group! {
    /// The Sim(2) alignment and when a chunk's result is rejected (`alignment.*`, SPEC 1.6).
    pub struct AlignmentParams {
        /// Fix the Sim(2) scale from a metric scene and floorplan.resolution (else estimate it).
        known_scale: bool = false,
        /// Reject a chunk whose inlier fraction (RANSAC inliers / correspondences) is below this.
        min_score: f64 = 0.0,
        /// Reject a chunk with fewer RANSAC inliers than this.
        min_inliers: usize = 10,
    }
}

param_group! {
    /// Localization over time (`tracker.*`): hypotheses of map <- odom chained by odometry.
    pub struct TrackingParams {
        /// Robot mode: chain chunks by odometry and publish only when LOCALIZED; false = each chunk on its own.
        enabled: bool = true,
        /// Odometry translation drift, standard deviation per metre travelled.
        drift_m_per_m: f64 = 0.05,
        /// Odometry yaw drift, standard deviation per radian turned.
        drift_rad_per_rad: f64 = 0.05,
        /// Odometry yaw drift, standard deviation (rad) per metre travelled.
        drift_rad_per_m: f64 = 0.01,
        /// LOCALIZED needs the leading hypothesis at least this probable.
        localized_probability: f64 = 0.95,
        /// LOCALIZED needs the leader this many times as probable as the runner-up (null included).
        localized_ratio: f64 = 10.0,
        /// LOCALIZED needs the leader matched by at least this many chunks.
        min_support: usize = 3,
        /// LOCALIZED needs the chunks since the tracker started to span at least this much travel (m).
        min_travel_m: f64 = 1.0,
        /// A new leader must lead this many consecutive chunks before poses switch to it.
        switch_chunks: usize = 2,
        /// Chunks merged in odom into the submap that verifies the hypotheses (0 or 1 = off).
        submap_chunks: usize = 3,
        /// Most hypotheses kept.
        max_hypotheses: usize = 20,
        /// Start from tracker.initial_pose instead of global localization.
        set_initial_pose: bool = false,
        /// [x, y, yaw] of frames.base in frames.map used when set_initial_pose is true.
        initial_pose: [f64; 3] = [0.0, 0.0, 0.0],
        /// Standard deviation of the initial pose's x and y (m).
        initial_pose_sigma_m: f64 = 0.5,
        /// Standard deviation of the initial pose's yaw (rad).
        initial_pose_sigma_rad: f64 = 0.26,
    }
}

param_group! {
    /// How views are grouped into chunks (`chunk.*`, SPEC 1.1: at most 150, best <= 10).
    pub struct ChunkParams {
        /// Views per chunk; a chunk closes when it has this many (1..=150).
        max_views: usize = 10,
        /// A view is skipped when it moved less than this and less than min_rotation_deg.
        min_translation_m: f64 = 0.25,
        /// A view is skipped when it turned less than this and moved less than min_translation_m.
        min_rotation_deg: f64 = 10.0,
        /// A chunk closes before its views would span more than this; 0 = no time limit.
        max_time_span_s: f64 = 30.0,
    }
}

param_group! {
    /// Overrides of the density-map constants (`density.*`, SPEC 1.3).
    pub struct DensityParams {
        /// Side of the square density map in pixels.
        size_px: usize = 512,
        /// Margin on each side as a fraction of the map side.
        margin_fraction: f64 = 0.1,
        /// Keep points whose confidence is above this percentile.
        confidence_percentile: f64 = 45.0,
        /// Lower height percentile kept (drops the ceiling; +Y points down).
        height_percentile_min: f64 = 5.0,
        /// Upper height percentile kept (drops the floor).
        height_percentile_max: f64 = 80.0,
        /// Horizontal percentile trimmed on each side of x and z.
        horizontal_percentile: f64 = 2.5,
        /// Exponent applied to the per-pixel point counts.
        gamma: f64 = 0.5,
    }
}

param_group! {
    /// The Sim(2) RANSAC (`ransac.*`, SPEC 1.6).
    pub struct RansacParams {
        /// Inlier threshold in floorplan pixels of the 512 canvas (0.04 * 512).
        threshold_px: f64 = crate::core::ransac::DEFAULT_THRESHOLD_PX,
        /// Maximum number of RANSAC iterations.
        max_iterations: usize = 2000,
        /// Confidence of the adaptive iteration count, in (0, 1).
        confidence: f64 = 0.99,
    }
}

param_group! {
    /// The TF buffer (`tf.*`).
    pub struct TfParams {
        /// How long dynamic transforms are kept, back from each edge's newest stamp.
        buffer_duration_s: f64 = 10.0,
        /// A lookup this far outside an edge's stored stamps uses the nearest stamp.
        tolerance_s: f64 = 0.05,
        /// How long (receive time) an image waits for its transform before it is dropped.
        message_wait_s: f64 = 0.5,
    }
}

param_group! {
    /// The live node's queues between DDS and the engine (`queue.*`).
    pub struct QueueParams {
        /// Messages kept per input stream while the engine is busy; the oldest is dropped.
        depth: usize = 10,
    }
}

param_group! {
    /// Optional outputs of the live node (`publish.*`), off by default.
    pub struct PublishParams {
        /// Publish ~/overlay (sensor_msgs/Image rgb8): each aligned chunk's density map and cameras drawn on the floorplan.
        overlay: bool = false,
    }
}

param_group! {
    /// The live node's DDS participant (`dds.*`, SPEC 5).
    pub struct DdsParams {
        /// Announce and multicast on 127.0.0.1 only (also set by ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST).
        only_loopback: bool = false,
    }
}
