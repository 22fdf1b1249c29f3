//! The report's own types: what `report.json` holds.

use super::ReportChunk;
use fpl_core::metrics::{Metrics, PositionUnits};
use fpl_core::poses::MapGeometry;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The evaluation of one replay: method.md §4 metrics, chunk statistics and per-view errors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// What made the report (`floorplan_localizer <version>`).
    pub generator: String,
    /// The scene's label.
    pub scene_name: String,
    /// The floorplan geometry the poses were evaluated on.
    pub geometry: MapGeometry,
    /// Unit of the positions given to the metrics: `map_m` with a known resolution, else
    /// `plan_px` (map-frame coordinates in plan pixels, see [`super::build_report`]).
    pub position_units: PositionUnits,
    /// How the run was made (from the input) and what the report could not compute.
    pub notes: Vec<String>,
    /// How many views there were, and of what kind.
    pub counts: ViewCounts,
    /// method.md §4 metrics of the evaluated views (one scene). Its per-view errors
    /// (`scenes[0].views`) are left empty: they are in [`Report::views`].
    pub metrics: Metrics,
    /// Distributions of the per-view errors over the posed evaluated views.
    pub errors: ErrorStatistics,
    /// Chunk status counts and score distributions.
    pub chunks: ChunkStatistics,
    /// Each input view, in input order.
    pub views: Vec<ViewReport>,
}

/// Counts of views by what they carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ViewCounts {
    /// Every view given.
    pub total: usize,
    /// Views with a ground-truth pose.
    pub with_truth: usize,
    /// Views with a published pose.
    pub with_estimate: usize,
    /// Views with a published pose but no ground truth (not evaluated).
    pub estimate_without_truth: usize,
    /// Views with ground truth that went into the metrics.
    pub evaluated: usize,
    /// Views with ground truth left out (see each view's `reason`).
    pub excluded: usize,
    /// Evaluated views that received a pose.
    pub evaluated_posed: usize,
}

/// What happened to one view in the evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ViewOutcome {
    /// In the metrics (posed or a miss).
    Evaluated,
    /// No ground truth: not in the metrics.
    WithoutTruth,
    /// Has ground truth but a pose is unusable (non-finite, vertical optical axis).
    Excluded,
}

/// One view's errors (all `None` unless evaluated and posed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewReport {
    /// The image stamp, nanoseconds.
    pub stamp_ns: i64,
    /// The chunk the view was aligned in, when known.
    pub chunk_id: Option<u32>,
    /// Whether the view went into the metrics.
    pub outcome: ViewOutcome,
    /// True when a pose was published for the view.
    pub posed: bool,
    /// Angle between the true and estimated viewing directions on the plan, degrees.
    pub angular_error_deg: Option<f64>,
    /// Centre distance over the letterboxed plan diagonal (method.md §4).
    pub positional_error: Option<f64>,
    /// Centre distance in metres, when the resolution is known.
    pub position_error_m: Option<f64>,
    /// Why the view was excluded.
    pub reason: Option<String>,
}

/// Summary statistics of a set of values (numpy "linear" percentiles, `core::stats`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Distribution {
    /// Number of values.
    pub count: usize,
    /// Smallest value.
    pub min: f64,
    /// 25th percentile.
    pub p25: f64,
    /// Median.
    pub median: f64,
    /// 75th percentile.
    pub p75: f64,
    /// 90th percentile.
    pub p90: f64,
    /// Largest value.
    pub max: f64,
    /// Arithmetic mean.
    pub mean: f64,
}

/// Distributions of the errors of the posed evaluated views (misses are not in them: the
/// recalls and coverage account for those).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ErrorStatistics {
    /// Angular errors, degrees.
    pub angular_error_deg: Option<Distribution>,
    /// Positional errors, fractions of the letterboxed plan diagonal.
    pub positional_error: Option<Distribution>,
    /// Position errors, metres (known resolution only).
    pub position_error_m: Option<Distribution>,
}

/// Statistics of the processed chunks (`~/alignment`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChunkStatistics {
    /// Number of chunks.
    pub num_chunks: usize,
    /// Chunks with status `"ok"`.
    pub num_ok: usize,
    /// Chunks rejected.
    pub num_rejected: usize,
    /// Rejected chunks counted by reason (the status up to its first `:`).
    pub rejection_reasons: BTreeMap<String, usize>,
    /// Sum of the chunks' view counts.
    pub num_views: u64,
    /// Scores of the ok chunks (finite scores only).
    pub score_ok: Option<Distribution>,
    /// Scores of the rejected chunks (finite scores only).
    pub score_rejected: Option<Distribution>,
    /// Inlier counts of the ok chunks.
    pub inliers_ok: Option<Distribution>,
    /// Each chunk with the errors of its evaluated views.
    pub rows: Vec<ChunkRow>,
}

/// One chunk and the errors of its evaluated, posed views.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChunkRow {
    /// The chunk as reported.
    pub chunk: ReportChunk,
    /// Its evaluated views (those whose `chunk_id` is this chunk's).
    pub num_evaluated_views: usize,
    /// Median angular error of its posed evaluated views, degrees.
    pub median_angular_error_deg: Option<f64>,
    /// Median positional error of its posed evaluated views (fraction of the diagonal).
    pub median_positional_error: Option<f64>,
}
