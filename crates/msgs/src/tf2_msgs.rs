//! `tf2_msgs`: the message of `/tf` and `/tf_static` (method.md §3.1, 3.2).

use super::geometry_msgs::TransformStamped;
use super::ros_message;
use serde::{Deserialize, Serialize};

/// `tf2_msgs/msg/TFMessage`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TFMessage {
    /// The transforms, each `header.frame_id` from `child_frame_id`.
    pub transforms: Vec<TransformStamped>,
}
ros_message!(TFMessage, "tf2_msgs", "TFMessage");
