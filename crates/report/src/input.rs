//! What a replay hands to the report: the floorplan, its geometry, per-view true and
//! estimated camera poses, and one record per processed chunk (method.md §3.1-3.2).

use fpl_core::frames::Rigid3;
use fpl_core::poses::MapGeometry;
use image::RgbImage;
use serde::{Deserialize, Serialize};

/// Everything the report is made from: one scene (one floorplan) of a replay.
#[derive(Debug, Clone)]
pub struct ReportInput {
    /// Label of the scene (the bag's name).
    pub scene_name: String,
    /// The original floorplan drawing, drawn under the trajectories; `None` gives a white
    /// canvas fitted to them.
    pub floorplan: Option<RgbImage>,
    /// How the floorplan sits in the map frame (size, resolution, origin; method.md §3.3).
    pub geometry: MapGeometry,
    /// The views, one per image stamp (see [`super::pair_by_stamp`]).
    pub views: Vec<ReportView>,
    /// One record per processed chunk, rejected ones included (`~/alignment`).
    pub chunks: Vec<ReportChunk>,
    /// Free lines on how the run was made (bag, params file, overrides, seed), copied into
    /// `report.json` and `report.md`.
    pub notes: Vec<String>,
}

/// One view: its image stamp and the true and estimated camera poses in the map frame
/// (camera optical frame, OpenCV axes).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReportView {
    /// The image stamp, nanoseconds.
    pub stamp_ns: i64,
    /// The chunk the view was aligned in, when known.
    pub chunk_id: Option<u32>,
    /// Ground truth (`ground_truth/camera_pose`); `None` when the bag has none for this stamp.
    pub truth_map_from_camera: Option<Rigid3>,
    /// The published pose (`ChunkAlignment.view_poses`); `None` when none was published.
    pub estimate_map_from_camera: Option<Rigid3>,
}

/// One processed chunk, as `ChunkAlignment` reports it (method.md §3.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReportChunk {
    /// The chunk's id.
    pub chunk_id: u32,
    /// Stamp of its newest view, nanoseconds.
    pub stamp_ns: i64,
    /// Number of views in the chunk.
    pub num_views: u32,
    /// `"ok"` or the reason it was rejected.
    pub status: String,
    /// The alignment score.
    pub score: f64,
    /// Number of RANSAC inliers.
    pub num_inliers: u32,
}

impl ReportChunk {
    /// True when the chunk was aligned (status `"ok"`).
    pub fn is_ok(&self) -> bool {
        self.status.trim() == fpl_msgs::floorplan_localizer::STATUS_OK
    }

    /// The rejection reason grouped for counting: the status up to its first `:` (so
    /// `"too few inliers: 3 < 10"` counts as `"too few inliers"`); `None` for an ok chunk.
    pub fn rejection_reason(&self) -> Option<String> {
        if self.is_ok() {
            return None;
        }
        let head = self.status.split(':').next().unwrap_or_default().trim();
        Some(if head.is_empty() {
            "(no reason given)".to_string()
        } else {
            head.to_string()
        })
    }
}
