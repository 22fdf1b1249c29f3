//! The replay report: method.md §4 metrics of a replayed run as JSON and Markdown, with PNG plots.
//!
//! `floorplan_localizer replay BAG ... --report DIR` (method.md §3.4) evaluates what the node
//! published against the bag's ground truth (`ground_truth/camera_pose`, one per image
//! stamp, method.md §3.1). This module is an adapter, not part of the method: it pairs the poses
//! by stamp ([`pair_by_stamp`]), converts them to the inputs of
//! [`core::metrics`](fpl_core::metrics) (which implements the authors' protocol, paper
//! Sec. 4; method.md §4) and adds what a replay can tell that a benchmark table cannot: coverage,
//! chunk statuses and scores, per-view errors and the worst views ([`build_report`]). It
//! then writes `report.json`, `report.md` and plots drawn with the `image` crate
//! ([`write_report`]): the recall curves (error CDFs) and the trajectories on the floorplan.
#![deny(missing_docs)]

mod build;
mod chunks;
mod distribution;
mod error;
mod input;
mod markdown;
mod model;
pub mod online;
pub mod overlay;
mod pairing;
mod plot;
mod write;

pub use build::{build_report, build_report_with};
pub use error::ReportError;
pub use input::{ReportChunk, ReportInput, ReportView};
pub use model::{
    ChunkRow, ChunkStatistics, Distribution, ErrorStatistics, Report, ViewCounts, ViewOutcome,
    ViewReport,
};
pub use online::{OnlineChunk, OnlineInput, OnlineMetrics, online_metrics};
pub use overlay::{draw_overlay, draw_overlay_with_cameras};
pub use pairing::pair_by_stamp;
pub use write::{
    ANGULAR_CDF_PNG, METRIC_CDF_PNG, POSITION_CDF_PNG, REPORT_JSON, REPORT_MD, TIMELINE_PNG,
    TRAJECTORY_PNG, write_report, write_timeline,
};
