//! `sensor_msgs`: camera images, calibration, IMU and point clouds (method.md §3.1 inputs,
//! 3.2 `~/density_map`). Byte payloads use [`serde_fields::bytes`] so a megabyte image is
//! one copy, not a million visits.

use super::geometry_msgs::{Quaternion, Vector3};
use super::ros_message;
use super::serde_fields;
use super::std_msgs::Header;
use serde::{Deserialize, Serialize};

/// `sensor_msgs/msg/Image`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Image {
    /// Acquisition time and optical frame.
    pub header: Header,
    /// Rows.
    pub height: u32,
    /// Columns.
    pub width: u32,
    /// Pixel encoding (`rgb8`, `mono8`, `16UC1`, `32FC1`, ...).
    pub encoding: String,
    /// 1 when multi-byte pixels are big endian.
    pub is_bigendian: u8,
    /// Bytes per row.
    pub step: u32,
    /// `step * height` bytes.
    #[serde(with = "serde_fields::bytes")]
    pub data: Vec<u8>,
}
ros_message!(Image, "sensor_msgs", "Image");

/// `sensor_msgs/msg/CompressedImage`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CompressedImage {
    /// Acquisition time and optical frame.
    pub header: Header,
    /// `jpeg`, `png`, or image_transport's longer form (`rgb8; jpeg compressed bgr8`).
    pub format: String,
    /// The compressed bytes.
    #[serde(with = "serde_fields::bytes")]
    pub data: Vec<u8>,
}
ros_message!(CompressedImage, "sensor_msgs", "CompressedImage");

/// `sensor_msgs/msg/RegionOfInterest`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RegionOfInterest {
    /// Left column.
    pub x_offset: u32,
    /// Top row.
    pub y_offset: u32,
    /// Rows (0 = full image).
    pub height: u32,
    /// Columns (0 = full image).
    pub width: u32,
    /// Whether the ROI should be rectified.
    pub do_rectify: bool,
}
ros_message!(RegionOfInterest, "sensor_msgs", "RegionOfInterest");

/// `sensor_msgs/msg/CameraInfo`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CameraInfo {
    /// Stamp and optical frame.
    pub header: Header,
    /// Image rows at calibration.
    pub height: u32,
    /// Image columns at calibration.
    pub width: u32,
    /// `plumb_bob`, `rational_polynomial`, `equidistant`, ...
    pub distortion_model: String,
    /// Distortion coefficients.
    pub d: Vec<f64>,
    /// Row-major 3x3 intrinsics.
    pub k: [f64; 9],
    /// Row-major 3x3 rectification rotation.
    pub r: [f64; 9],
    /// Row-major 3x4 projection.
    pub p: [f64; 12],
    /// Horizontal binning.
    pub binning_x: u32,
    /// Vertical binning.
    pub binning_y: u32,
    /// Region of interest.
    pub roi: RegionOfInterest,
}

impl CameraInfo {
    /// An undistorted pinhole camera (`plumb_bob` with zero coefficients, square pixels,
    /// identity rectification), as simulators and test scenes publish it.
    pub fn ideal_pinhole(
        header: Header,
        width: u32,
        height: u32,
        focal_px: f64,
        principal_point_px: (f64, f64),
    ) -> Self {
        let (f, (cx, cy)) = (focal_px, principal_point_px);
        Self {
            header,
            width,
            height,
            distortion_model: "plumb_bob".into(),
            d: vec![0.0; 5],
            k: [f, 0.0, cx, 0.0, f, cy, 0.0, 0.0, 1.0],
            r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            p: [f, 0.0, cx, 0.0, 0.0, f, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
            ..Self::default()
        }
    }
}
ros_message!(CameraInfo, "sensor_msgs", "CameraInfo");

/// `sensor_msgs/msg/Imu`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Imu {
    /// Stamp and IMU frame.
    pub header: Header,
    /// Orientation estimate.
    pub orientation: Quaternion,
    /// Row-major 3x3; element 0 = -1 when there is no orientation estimate.
    pub orientation_covariance: [f64; 9],
    /// Angular velocity (rad/s).
    pub angular_velocity: Vector3,
    /// Row-major 3x3.
    pub angular_velocity_covariance: [f64; 9],
    /// Linear acceleration (m/s^2), gravity included.
    pub linear_acceleration: Vector3,
    /// Row-major 3x3.
    pub linear_acceleration_covariance: [f64; 9],
}
ros_message!(Imu, "sensor_msgs", "Imu");

/// `sensor_msgs/msg/PointField`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PointField {
    /// Field name (`x`, `rgb`, ...).
    pub name: String,
    /// Byte offset in the point.
    pub offset: u32,
    /// One of the `PointField::*` datatype constants.
    pub datatype: u8,
    /// Elements in the field.
    pub count: u32,
}
ros_message!(PointField, "sensor_msgs", "PointField");

impl PointField {
    /// `INT8`.
    pub const INT8: u8 = 1;
    /// `UINT8`.
    pub const UINT8: u8 = 2;
    /// `INT16`.
    pub const INT16: u8 = 3;
    /// `UINT16`.
    pub const UINT16: u8 = 4;
    /// `INT32`.
    pub const INT32: u8 = 5;
    /// `UINT32`.
    pub const UINT32: u8 = 6;
    /// `FLOAT32`.
    pub const FLOAT32: u8 = 7;
    /// `FLOAT64`.
    pub const FLOAT64: u8 = 8;
}

/// `sensor_msgs/msg/PointCloud2`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PointCloud2 {
    /// Stamp and frame.
    pub header: Header,
    /// Rows (1 for unordered clouds).
    pub height: u32,
    /// Points per row.
    pub width: u32,
    /// Layout of one point.
    pub fields: Vec<PointField>,
    /// Byte order of `data`.
    pub is_bigendian: bool,
    /// Bytes per point.
    pub point_step: u32,
    /// Bytes per row.
    pub row_step: u32,
    /// The points.
    #[serde(with = "serde_fields::bytes")]
    pub data: Vec<u8>,
    /// True when no point is invalid.
    pub is_dense: bool,
}
ros_message!(PointCloud2, "sensor_msgs", "PointCloud2");
