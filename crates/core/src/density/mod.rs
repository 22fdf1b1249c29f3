//! The top-down density map of SceneAligner (paper Sec. 3.1; method.md §1.3).
//!
//! A reconstructed point cloud, expressed in the reconstruction's reference frame, is rotated
//! into the gravity-aligned [`GroundFrame`], filtered (confidence, height band, horizontal
//! percentile box), fitted into a square image and rendered as `255 - count^gamma` (dark =
//! dense). The result matches the authors' numpy pipeline pixel for pixel; the parity tests in
//! `tests/python/test_density_parity.py` check this against an independent numpy version.
//!
//! - [`params`]: the constants ([`DensityParams`]).
//! - [`filter`]: the three filters and their counts.
//! - [`projection`]: ground `(x, z)` <-> density pixel `(u, v)`, and the Sim(2) over `(x, -z)`.
//! - [`render`]: counting and shading.
//! - `fast`: the same map in four streaming passes, the path [`density_map`] takes (it hands
//!   over to the plain filters whenever one of its assumptions fails).

mod fast;
pub mod filter;
pub mod params;
pub mod projection;
pub mod render;

pub use filter::{
    FilterBuffers, FilterCounts, FilterSummary, FilterThresholds, FilteredPoints, HeightBand,
    filter_points, filter_points_in,
};
pub use params::DensityParams;
pub use projection::{Extent, Projection};

use crate::cloud::{CloudError, PointCloud};
use crate::ground_frame::GroundFrame;
use crate::stats::StatsError;
use serde::{Deserialize, Serialize};
use std::fmt;
use thiserror::Error;

/// A stage of the density pipeline, named in errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FilterStage {
    /// Dropping points with a non-finite coordinate or confidence.
    NonFinite,
    /// The confidence percentile filter.
    Confidence,
    /// The height-band filter.
    Height,
    /// The horizontal percentile box.
    Horizontal,
}

impl fmt::Display for FilterStage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::NonFinite => "non-finite removal",
            Self::Confidence => "confidence filter",
            Self::Height => "height filter",
            Self::Horizontal => "horizontal filter",
        })
    }
}

/// Why a density map could not be made.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DensityError {
    /// A parameter is out of range.
    #[error("density parameter {0}")]
    InvalidParam(#[from] crate::params::ParamError),
    /// The cloud's confidences do not match its points.
    #[error(transparent)]
    Cloud(#[from] CloudError),
    /// A stage left no points.
    #[error("no points left after the {stage}")]
    EmptyAfter {
        /// The stage that removed the last point.
        stage: FilterStage,
    },
    /// A percentile failed (should not happen on finite inputs).
    #[error("percentile in the {stage} failed: {source}")]
    Percentile {
        /// The stage.
        stage: FilterStage,
        /// What went wrong.
        source: StatsError,
    },
    /// All filtered points share one x and one z: there is nothing to scale.
    #[error("filtered points have no horizontal extent ({width_m} m x {height_m} m)")]
    DegenerateExtent {
        /// Extent along x, metres.
        width_m: f64,
        /// Extent along z, metres.
        height_m: f64,
    },
    /// No filtered point fell inside the image.
    #[error("no point fell inside the density map")]
    NothingRendered,
}

/// A rendered density map and everything needed to map it back to the ground frame.
#[derive(Debug, Clone, PartialEq)]
pub struct DensityMap {
    /// Side in pixels.
    pub size_px: u32,
    /// Row-major 8-bit gray pixels (255 = empty, 0 = densest).
    pub pixels: Vec<u8>,
    /// Ground `(x, z)` <-> pixel `(u, v)`.
    pub projection: Projection,
    /// Points kept by each stage.
    pub counts: FilterCounts,
    /// Thresholds used by the filters (including the height band).
    pub thresholds: FilterThresholds,
    /// Number of filtered points that landed inside the image.
    pub rendered: usize,
}

/// Makes the density map of `cloud` (reference frame) seen from above in `ground`.
///
/// Without confidences the confidence filter is skipped (every finite point passes it).
/// Non-finite points are dropped first and counted in [`FilterCounts::non_finite`].
pub fn density_map(
    cloud: &PointCloud,
    ground: &GroundFrame,
    params: &DensityParams,
) -> Result<DensityMap, DensityError> {
    density_map_in(&mut DensityWorkspace::default(), cloud, ground, params)
}

/// Buffers reused across [`density_map_in`] calls (same results as [`density_map`], without
/// faulting in tens of megabytes of fresh memory per map on large clouds), and the number of
/// threads the passes use.
#[derive(Debug, Clone)]
pub struct DensityWorkspace {
    filter: FilterBuffers,
    counts: Vec<u32>,
    fast: fast::FastBuffers,
    threads: usize,
}

impl Default for DensityWorkspace {
    /// [`Self::default_threads`] threads.
    fn default() -> Self {
        Self::with_threads(Self::default_threads())
    }
}

impl DensityWorkspace {
    /// A workspace whose passes run on `threads` threads (clamped to `1..=8`). The map does
    /// not depend on the number of threads.
    pub fn with_threads(threads: usize) -> Self {
        Self {
            filter: FilterBuffers::default(),
            counts: Vec::new(),
            fast: fast::FastBuffers::default(),
            threads: threads.clamp(1, fast::MAX_THREADS),
        }
    }

    /// The default thread count: 2, or 1 on a machine with a single hardware thread (the
    /// passes are bound by memory bandwidth, which more threads rarely add to).
    pub fn default_threads() -> usize {
        std::thread::available_parallelism().map_or(1, |n| n.get().min(2))
    }

    /// The number of threads the passes use.
    pub fn threads(&self) -> usize {
        self.threads
    }
}

/// [`density_map`] with reusable buffers.
pub fn density_map_in(
    workspace: &mut DensityWorkspace,
    cloud: &PointCloud,
    ground: &GroundFrame,
    params: &DensityParams,
) -> Result<DensityMap, DensityError> {
    crate::params::ParamGroup::validate(params)?;
    cloud.check()?;
    let threads = workspace.threads;
    match fast::density_map_fast(&mut workspace.fast, threads, cloud, ground, params)? {
        Some(map) => Ok(map),
        None => density_map_plain(workspace, cloud, ground, params),
    }
}

/// The map by the plain filters ([`filter_points_in`]) and [`render`]: the reference of the
/// streaming passes, and the path for clouds with non-finite values.
fn density_map_plain(
    workspace: &mut DensityWorkspace,
    cloud: &PointCloud,
    ground: &GroundFrame,
    params: &DensityParams,
) -> Result<DensityMap, DensityError> {
    let summary = filter_points_in(&mut workspace.filter, cloud, ground, params)?;
    let projection =
        Projection::from_extent(&summary.extent, params.size_px, params.margin_fraction)?;
    let (x, z) = (workspace.filter.kept_x(), workspace.filter.kept_z());
    let rendered = render::count_pixels_into(&mut workspace.counts, x, z, &projection);
    let pixels = render::shade(&workspace.counts, params.gamma)?;
    Ok(DensityMap {
        size_px: params.size_px,
        pixels,
        projection,
        counts: summary.counts,
        thresholds: summary.thresholds,
        rendered,
    })
}

#[cfg(test)]
mod tests;
