//! Decoding a payload by its ROS type name, as a bag record or a DDS topic hands it over.
//!
//! The one dispatch table from `pkg/msg/Type` to a typed message (STYLE: "parse at the edge");
//! a type this crate does not know is `Ok(None)`, for the caller to skip or pass through.

use super::builtin_interfaces::{Duration, Time};
use super::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use super::floorplan_localizer::ChunkAlignment;
use super::geometry_msgs::{
    Point, Pose, PoseArray, PoseStamped, PoseWithCovariance, PoseWithCovarianceStamped, Quaternion,
    Transform, TransformStamped, Vector3,
};
use super::lifecycle_msgs::{State, Transition, TransitionDescription, TransitionEvent};
use super::nav_msgs::{MapMetaData, OccupancyGrid};
use super::rosgraph_msgs::Clock;
use super::sensor_msgs::{
    CameraInfo, CompressedImage, Image, Imu, PointCloud2, PointField, RegionOfInterest,
};
use super::std_msgs::{ColorRGBA, Header};
use super::tf2_msgs::TFMessage;
use super::visualization_msgs::{Marker, MarkerArray, MeshFile, UVCoordinate};
use super::{CdrError, RosMessage};
use serde::Serialize;

macro_rules! any_message {
    ($($variant:ident),* $(,)?) => {
        /// Any message type of this crate, tagged by its type.
        ///
        /// Serializes as the inner message alone (for JSON dumps); use
        /// [`AnyMessage::ros_name`] for the type.
        #[derive(Debug, Clone, PartialEq, Serialize)]
        #[serde(untagged)]
        #[allow(missing_docs)]
        pub enum AnyMessage {
            $($variant($variant),)*
        }

        /// The ROS names of every type [`AnyMessage`] can hold.
        pub const KNOWN_TYPES: &[&str] = &[$(<$variant as RosMessage>::ROS_NAME,)*];

        impl AnyMessage {
            /// Decodes `payload` as the type named `ros_name` (`pkg/msg/Type`);
            /// `Ok(None)` for a type this crate does not know.
            pub fn decode(ros_name: &str, payload: &[u8]) -> Result<Option<Self>, CdrError> {
                $(
                    if ros_name == <$variant as RosMessage>::ROS_NAME {
                        return $variant::from_cdr(payload).map(|m| Some(Self::$variant(m)));
                    }
                )*
                Ok(None)
            }

            /// The ROS name of the held type.
            pub fn ros_name(&self) -> &'static str {
                match self {
                    $(Self::$variant(_) => <$variant as RosMessage>::ROS_NAME,)*
                }
            }

            /// Encodes the held message to a ROS 2 payload.
            pub fn to_cdr(&self) -> Result<Vec<u8>, CdrError> {
                match self {
                    $(Self::$variant(m) => m.to_cdr(),)*
                }
            }
        }

        $(
            impl From<$variant> for AnyMessage {
                fn from(message: $variant) -> Self {
                    Self::$variant(message)
                }
            }
        )*
    };
}

any_message!(
    Time,
    Duration,
    Header,
    Image,
    CompressedImage,
    RegionOfInterest,
    CameraInfo,
    Imu,
    PointField,
    PointCloud2,
    Point,
    Quaternion,
    Vector3,
    Pose,
    PoseStamped,
    PoseArray,
    PoseWithCovariance,
    PoseWithCovarianceStamped,
    Transform,
    TransformStamped,
    TFMessage,
    MapMetaData,
    OccupancyGrid,
    Clock,
    KeyValue,
    DiagnosticStatus,
    DiagnosticArray,
    ChunkAlignment,
    ColorRGBA,
    State,
    Transition,
    TransitionDescription,
    TransitionEvent,
    UVCoordinate,
    MeshFile,
    Marker,
    MarkerArray,
);
