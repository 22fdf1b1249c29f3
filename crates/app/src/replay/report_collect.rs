//! What `--report DIR` needs from a replay: the bag's ground-truth camera poses and what the
//! engine published for each view and chunk (`~/alignment`), handed to [`fpl_report`].
//! Ground truth is matched to published view poses by stamp (the GroundTruth stamp is the
//! image stamp, method.md §3.1) within [`PAIRING_TOLERANCE_NS`].

use fpl_core::frames::rigid::Rigid3;
use fpl_core::poses::MapGeometry;
use fpl_engine::convert::rigid_from_pose;
use fpl_engine::{Input, Output};
use fpl_msgs::floorplan_localizer::ChunkAlignment;
use fpl_report::{ReportChunk, ReportInput, pair_by_stamp};
use image::RgbImage;
use std::collections::BTreeMap;

/// Truth and estimate stamps this close are one view.
pub const PAIRING_TOLERANCE_NS: u64 = 1_000_000;

/// Collects poses during a replay.
#[derive(Debug, Clone, Default)]
pub struct ReportCollector {
    truth: Vec<(i64, Rigid3)>,
    estimates: Vec<(i64, Rigid3)>,
    chunk_of_stamp: BTreeMap<i64, u32>,
    chunks: Vec<ReportChunk>,
}

impl ReportCollector {
    /// Notes a ground-truth input (other inputs are ignored).
    pub fn observe_input(&mut self, input: &Input) {
        if let Input::GroundTruth(pose) = input {
            if let Ok(map_from_camera) = rigid_from_pose(&pose.pose) {
                self.truth
                    .push((pose.header.stamp.as_nanos(), map_from_camera));
            }
        }
    }

    /// Notes a published alignment (other outputs are ignored).
    pub fn observe_output(&mut self, output: &Output) {
        if let Output::Alignment(a) = output {
            self.observe_alignment(a);
        }
    }

    fn observe_alignment(&mut self, a: &ChunkAlignment) {
        for pose in &a.view_poses {
            if let Ok(map_from_camera) = rigid_from_pose(&pose.pose) {
                let stamp = pose.header.stamp.as_nanos();
                self.estimates.push((stamp, map_from_camera));
                self.chunk_of_stamp.insert(stamp, a.chunk_id);
            }
        }
        self.chunks.push(ReportChunk {
            chunk_id: a.chunk_id,
            stamp_ns: a.header.stamp.as_nanos(),
            num_views: a.num_views,
            status: a.status.clone(),
            score: a.score,
            num_inliers: a.num_inliers,
        });
    }

    /// Ground-truth poses seen.
    pub fn truth_count(&self) -> usize {
        self.truth.len()
    }

    /// The report's input for a floorplan.
    pub fn into_input(
        self,
        scene_name: String,
        floorplan: Option<RgbImage>,
        geometry: MapGeometry,
        notes: Vec<String>,
    ) -> ReportInput {
        let mut views = pair_by_stamp(&self.truth, &self.estimates, PAIRING_TOLERANCE_NS);
        for view in &mut views {
            view.chunk_id = self.chunk_of_stamp.get(&view.stamp_ns).copied();
        }
        ReportInput {
            scene_name,
            floorplan,
            geometry,
            views,
            chunks: self.chunks,
            notes,
        }
    }
}
