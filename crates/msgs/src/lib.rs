//! ROS 2 message types as plain serde structs, and the one CDR codec that carries them.
//!
//! The ROS 2 interface contract (method.md §3) names these types; ros2-client ships none of
//! them (method.md §5), so they are written here in `.msg` field order, which is all CDR
//! needs: plain CDR has no field names, only order, alignment and lengths. Bags
//! ([`fpl_io::bag`]) and, later, DDS parse bytes into these types once, through [`cdr`]
//! (STYLE: "parse at the edge").
//!
//! - one module per ROS package ([`sensor_msgs`], [`geometry_msgs`], ...) with the structs;
//! - [`RosMessage`]: each type's ROS name, DDS type name and complete `.msg` definition;
//! - [`definitions`]: the `.msg` texts, in one place, and the `ros2msg` schema text;
//! - [`AnyMessage`]: decode a payload by its type name, as a bag or a topic gives it.
#![deny(missing_docs)]

pub mod any;
pub mod builtin_interfaces;
pub mod cdr;
pub mod definitions;
pub mod diagnostic_msgs;
pub mod floorplan_localizer;
pub mod geometry_msgs;
pub mod lifecycle_msgs;
pub mod nav_msgs;
pub mod qos;
pub mod rosgraph_msgs;
pub mod sensor_msgs;
pub mod serde_fields;
pub mod std_msgs;
pub mod tf2_msgs;
pub mod visualization_msgs;

pub use any::AnyMessage;
pub use cdr::CdrError;
pub use definitions::DefinitionError;

use serde::Serialize;
use serde::de::DeserializeOwned;

/// A ROS 2 message type: its names and definition, and CDR encoding through [`cdr`].
pub trait RosMessage: Serialize + DeserializeOwned + Clone + PartialEq + std::fmt::Debug {
    /// The ROS 2 type name, `pkg/msg/Type` (as rosbag2 and `ros2 topic` print it).
    const ROS_NAME: &'static str;
    /// The DDS type name, `pkg::msg::dds_::Type_` (as rmw announces it on the wire).
    const DDS_NAME: &'static str;

    /// The type's own `.msg` text.
    fn definition() -> &'static str {
        definitions::definition_text(Self::ROS_NAME).unwrap_or_default()
    }

    /// The complete `ros2msg` definition: own text, then each dependency (rosbag2's format).
    fn schema() -> Result<String, DefinitionError> {
        definitions::schema_text(Self::ROS_NAME)
    }

    /// Encodes to a little-endian ROS 2 payload (encapsulation header included).
    fn to_cdr(&self) -> Result<Vec<u8>, CdrError> {
        cdr::encode(self)
    }

    /// Decodes a ROS 2 payload (little or big endian).
    fn from_cdr(payload: &[u8]) -> Result<Self, CdrError> {
        cdr::decode(payload)
    }
}

/// Implements [`RosMessage`] for `$ty` as `$pkg/msg/$name`.
macro_rules! ros_message {
    ($ty:ty, $pkg:literal, $name:literal) => {
        impl $crate::RosMessage for $ty {
            const ROS_NAME: &'static str = concat!($pkg, "/msg/", $name);
            const DDS_NAME: &'static str = concat!($pkg, "::msg::dds_::", $name, "_");
        }
    };
}
pub(crate) use ros_message;

#[cfg(test)]
mod tests;
