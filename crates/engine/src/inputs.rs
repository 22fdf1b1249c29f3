//! What the engine is fed: one typed message per call, already decoded (STYLE: "parse at the
//! edge"; method.md §3.1 lists the topics). The live node and the bag replayer build the same
//! [`Input`]s, so both run the same code from here on.

pub use fpl_core::floorplan::FloorplanFile;
use fpl_msgs::geometry_msgs::{PoseStamped, PoseWithCovarianceStamped};
use fpl_msgs::nav_msgs::OccupancyGrid;
use fpl_msgs::rosgraph_msgs::Clock;
use fpl_msgs::sensor_msgs::{CameraInfo, CompressedImage, Image, Imu};
use fpl_msgs::tf2_msgs::TFMessage;

/// One input message.
#[derive(Debug, Clone, PartialEq)]
pub enum Input {
    /// Colour image (`topics.image`): a view of the learned backends (pi3, vggt); kept (latest
    /// only) and unused by the depth backend.
    Image(Image),
    /// Compressed colour image (`topics.image` ending in `/compressed`), as `Image`.
    CompressedImage(CompressedImage),
    /// Depth image (`topics.depth`): 32FC1 metres or 16UC1 millimetres; one view each.
    Depth(Image),
    /// Camera intrinsics (`topics.camera_info`); the latest is used.
    CameraInfo(CameraInfo),
    /// `/tf`.
    Tf(TFMessage),
    /// `/tf_static`.
    TfStatic(TFMessage),
    /// IMU (`topics.imu`), for `gravity.source: imu`.
    Imu(Imu),
    /// Floorplan image on `topics.floorplan` (rgb8, bgr8, rgba8, bgra8, mono8).
    Floorplan(Image),
    /// Floorplan occupancy grid on `topics.floorplan`: free = white, occupied = black,
    /// unknown = grey; its resolution and origin override the parameters.
    FloorplanGrid(OccupancyGrid),
    /// A floorplan file loaded by the caller from `floorplan.path`.
    FloorplanFile(FloorplanFile),
    /// `/clock` (with `use_sim_time`).
    Clock(Clock),
    /// Ground truth (`topics.ground_truth`): the camera optical frame in the map, stamped
    /// with the image stamp. Used only by `matcher.backend: ground_truth` and reports.
    GroundTruth(PoseStamped),
    /// A pose prior (`topics.initial_pose`, RViz "2D Pose Estimate"): `frames.base` in
    /// `frames.map`; the tracker's hypotheses are reweighted towards it.
    InitialPose(PoseWithCovarianceStamped),
}

impl Input {
    /// A short name of the input kind, for logs.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Image(_) => "image",
            Self::CompressedImage(_) => "compressed_image",
            Self::Depth(_) => "depth",
            Self::CameraInfo(_) => "camera_info",
            Self::Tf(_) => "tf",
            Self::TfStatic(_) => "tf_static",
            Self::Imu(_) => "imu",
            Self::Floorplan(_) => "floorplan",
            Self::FloorplanGrid(_) => "floorplan_grid",
            Self::FloorplanFile(_) => "floorplan_file",
            Self::Clock(_) => "clock",
            Self::GroundTruth(_) => "ground_truth",
            Self::InitialPose(_) => "initial_pose",
        }
    }
}
