//! `floorplan_localizer/msg/ChunkAlignment`, field for field as `msg/ChunkAlignment.msg`
//! (method.md §3.2 `~/alignment`): one per processed chunk, rejected ones included.

use super::geometry_msgs::PoseStamped;
use super::ros_message;
use super::std_msgs::Header;
use serde::{Deserialize, Serialize};

/// `status` of a chunk whose `view_poses` are published as the localization (method.md §3.2).
pub const STATUS_OK: &str = "ok";
/// `state` after a chunk: no hypothesis is sure enough yet.
pub const STATE_NOT_LOCALIZED: &str = "NOT_LOCALIZED";
/// `state`: two or more places are about as likely.
pub const STATE_AMBIGUOUS: &str = "AMBIGUOUS";
/// `state`: one place leads; poses and map -> odom are published.
pub const STATE_LOCALIZED: &str = "LOCALIZED";
/// `state`: the evidence contradicts the place the robot was localized at.
pub const STATE_LOST: &str = "LOST";
/// `state`: the views match no place of the floorplan.
pub const STATE_FLOORPLAN_MISMATCH: &str = "FLOORPLAN_MISMATCH";
/// `state` without the tracker (each chunk judged on its own).
pub const STATE_PER_CHUNK: &str = "per_chunk";

/// `floorplan_localizer/msg/ChunkAlignment`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ChunkAlignment {
    /// stamp = newest view of the chunk; frame_id = `frames.map`.
    pub header: Header,
    /// Counts up from 0 per node run.
    pub chunk_id: u32,
    /// Views in the chunk.
    pub num_views: u32,
    /// `"ok"` or the reason the chunk was rejected.
    pub status: String,
    /// Sim(2) `map_from_ground` scale: `p_map = scale * R(yaw) * p + t`.
    pub scale: f64,
    /// Sim(2) rotation (rad).
    pub yaw: f64,
    /// Sim(2) translation x (m, or floorplan pixels when the resolution is unknown).
    pub tx: f64,
    /// Sim(2) translation y.
    pub ty: f64,
    /// Matcher confidence of the chosen hypothesis.
    pub score: f64,
    /// RANSAC inliers of the chosen hypothesis.
    pub num_inliers: u32,
    /// Correspondences given to RANSAC.
    pub num_correspondences: u32,
    /// Matcher backend (`classical` | `learned`).
    pub matcher: String,
    /// Gravity source (`odom` | `imu` | `geocalib` | `upright`).
    pub gravity_source: String,
    /// Per view: camera optical frame in `frames.map`, stamp = image stamp.
    pub view_poses: Vec<PoseStamped>,
    /// The tracker's state after this chunk (`NOT_LOCALIZED`, `AMBIGUOUS`, `LOCALIZED`,
    /// `LOST`, `FLOORPLAN_MISMATCH`), or `per_chunk` without the tracker.
    pub state: String,
    /// The leading hypothesis' probability (per chunk: the chunk's calibrated probability).
    pub probability: f64,
    /// Hypotheses the tracker holds after this chunk.
    pub num_hypotheses: u32,
}
ros_message!(ChunkAlignment, "floorplan_localizer", "ChunkAlignment");
