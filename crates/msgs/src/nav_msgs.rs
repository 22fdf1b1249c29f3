//! `nav_msgs`: the occupancy grid a floorplan may arrive as (method.md §3.1 `floorplan`).

use super::builtin_interfaces::Time;
use super::geometry_msgs::Pose;
use super::ros_message;
use super::serde_fields;
use super::std_msgs::Header;
use serde::{Deserialize, Serialize};

/// `nav_msgs/msg/MapMetaData`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct MapMetaData {
    /// When the map was loaded.
    pub map_load_time: Time,
    /// Metres per cell.
    pub resolution: f32,
    /// Cells per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Pose of cell (0, 0)'s corner in the map frame.
    pub origin: Pose,
}
ros_message!(MapMetaData, "nav_msgs", "MapMetaData");

/// `nav_msgs/msg/OccupancyGrid`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct OccupancyGrid {
    /// Stamp and map frame.
    pub header: Header,
    /// Grid geometry.
    pub info: MapMetaData,
    /// Row-major occupancy in [0, 100], -1 unknown; row 0 is at the origin.
    #[serde(with = "serde_fields::int8_bytes")]
    pub data: Vec<i8>,
}
ros_message!(OccupancyGrid, "nav_msgs", "OccupancyGrid");
