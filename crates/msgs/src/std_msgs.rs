//! `std_msgs`: the header every stamped message carries.

use super::builtin_interfaces::Time;
use super::ros_message;
use serde::{Deserialize, Serialize};

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Header {
    /// Acquisition time.
    pub stamp: Time,
    /// Coordinate frame of the data.
    pub frame_id: String,
}
ros_message!(Header, "std_msgs", "Header");
