//! The evaluation metrics of SceneAligner, after the authors' protocol (paper Sec. 4.1-4.2;
//! method.md §4), which follows C3Po for photos and LASER / F3Loc / UnLoc for metric recall.
//!
//! Per view: the angular error is the angle between the predicted and true viewing directions
//! on the floorplan plane, degrees in [0, 180]; the positional error is the distance between the
//! predicted and true camera centres divided by the diagonal of the square letterboxed plan,
//! `max(W, H) sqrt(2)` (original plan pixels; times the resolution for positions in metres).
//! Per scene: recalls (the fraction of views whose error is `<=` a threshold), coverage, and PCK
//! and RMSE of correspondences normalised by 512 px. Overall: the mean over scenes of the scene
//! values.
//!
//! Conventions this module fixes (mirrored by `tests/python/metrics_reference.py`):
//! - a threshold is met when the error is `<=` it (C3Po's `<` and `<=` differ only on a
//!   measure-zero set; `<=` makes an exact hit count, e.g. a perfect pose at threshold 0);
//! - a view without a predicted pose counts as a miss in every recall, and `coverage` reports
//!   the fraction of views that received one, so a method cannot raise its recall by abstaining;
//! - metric recalls exist only for scenes with a known resolution, PCK and RMSE only for scenes
//!   with correspondences; the overall value averages over the scenes that have one (`None`
//!   when none has).

mod error;
mod evaluate;
mod input;
mod params;
mod per_view;
mod summary;
pub mod wall_mask;

pub use error::MetricsError;

/// A pose counts as correct within this heading error, degrees (online recall; F3Loc's and
/// UnLoc's indoor protocol uses the same 0.5 m).
pub const CORRECT_DEG: f64 = 10.0;
/// ... and this position error, metres.
pub const CORRECT_M: f64 = 0.5;
/// A pose counts as wrong beyond this heading error, degrees (online precision, the
/// calibration's "right" label).
pub const WRONG_BEYOND_DEG: f64 = 20.0;
/// ... or beyond this position error, metres.
pub const WRONG_BEYOND_M: f64 = 1.0;
pub use evaluate::{Metrics, SceneMetrics, evaluate, evaluate_scene};
pub use input::{MatchedPoint, MetricsInput, PlanPose, PositionUnits, SceneInput, ViewEstimate};
pub use params::MetricParams;
pub use per_view::{ViewErrors, angle_between_deg};
pub use summary::{MetricSummary, RecallAt};
pub use wall_mask::{WallMaskScore, score_wall_mask};
