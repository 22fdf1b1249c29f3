//! The three point filters of method.md §1.3, in the authors' order, each a numpy-exact percentile
//! threshold on the survivors of the previous one:
//! 1. confidence: keep `conf > p(conf, 45)` (skipped when the cloud has no confidences);
//! 2. height: keep `p(y, 5) <= y <= p(y, 80)` in the ground frame (+Y down);
//! 3. horizontal: keep `p(x, 2.5) <= x <= p(x, 97.5)` and the same for z.
//!
//! Non-finite points are dropped first (and counted). The passes are written for speed on
//! millions of points: branch-free compaction into structure-of-arrays buffers, compacted in
//! place by each later filter, the last one also computing the extent.

use super::params::DensityParams;
use super::projection::Extent;
use super::{DensityError, FilterStage};
use crate::cloud::PointCloud;
use crate::ground_frame::GroundFrame;
use crate::stats;
use serde::{Deserialize, Serialize};

/// How many points each stage kept.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct FilterCounts {
    /// Points in the input cloud.
    pub input: usize,
    /// Points dropped first because a coordinate or the confidence was not finite.
    pub non_finite: usize,
    /// Points kept by the confidence filter (all finite points when there are no confidences).
    pub confidence: usize,
    /// Points kept by the height filter.
    pub height: usize,
    /// Points kept by the horizontal filter.
    pub horizontal: usize,
}

/// The thresholds the filters used.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FilterThresholds {
    /// Confidence threshold (kept: strictly above), `None` without confidences.
    pub confidence: Option<f32>,
    /// Kept height band of ground y, metres: `[low, high]` (+Y down, so `low` is near the ceiling).
    pub height_band: HeightBand,
    /// The horizontal percentile box (kept: inside, inclusive).
    pub horizontal: Extent,
}

/// The band of ground y kept by the height filter, metres (+Y down).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HeightBand {
    /// Lower percentile of y (towards the ceiling).
    pub low_m: f64,
    /// Upper percentile of y (towards the floor).
    pub high_m: f64,
}

/// The horizontal ground coordinates of the points that survived all filters.
#[derive(Debug, Clone, PartialEq)]
pub struct FilteredPoints {
    /// Ground x of each kept point.
    pub x: Vec<f64>,
    /// Ground z of each kept point.
    pub z: Vec<f64>,
    /// Bounding box of the kept points.
    pub extent: Extent,
    /// Points kept per stage.
    pub counts: FilterCounts,
    /// Thresholds used.
    pub thresholds: FilterThresholds,
}

/// Running min and max, updated without branches.
#[derive(Clone, Copy)]
struct MinMax {
    min: f64,
    max: f64,
}

impl MinMax {
    fn new() -> Self {
        Self {
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }

    #[inline(always)]
    fn add_if(&mut self, v: f64, keep: bool) {
        self.min = if keep && v < self.min { v } else { self.min };
        self.max = if keep && v > self.max { v } else { self.max };
    }
}

/// Reusable ground-coordinate buffers (structure of arrays), compacted in place by each
/// filter. Keeping one across calls (a node processing chunk after chunk) avoids faulting in
/// fresh memory pages for every map.
#[derive(Debug, Clone, Default)]
pub struct FilterBuffers {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    len: usize,
}

impl FilterBuffers {
    /// Ground x of the points kept by the last run.
    pub fn kept_x(&self) -> &[f64] {
        self.x.get(..self.len).unwrap_or_default()
    }

    /// Ground z of the points kept by the last run.
    pub fn kept_z(&self) -> &[f64] {
        self.z.get(..self.len).unwrap_or_default()
    }

    /// Makes room for `n` points without clearing (every slot is written before it is read).
    fn reserve_points(&mut self, n: usize) {
        for v in [&mut self.x, &mut self.y, &mut self.z] {
            if v.len() < n {
                v.resize(n, 0.0);
            }
        }
        self.len = 0;
    }

    /// True when `n` points fit without growing the buffers.
    fn fits(&self, n: usize) -> bool {
        self.x.len() >= n && self.y.len() >= n && self.z.len() >= n
    }
}

/// What the filters found, besides the kept points themselves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterSummary {
    /// Bounding box of the kept points.
    pub extent: Extent,
    /// Points kept per stage.
    pub counts: FilterCounts,
    /// Thresholds used.
    pub thresholds: FilterThresholds,
}

type GroundPoints = FilterBuffers;

fn stats_error(stage: FilterStage) -> impl Fn(stats::StatsError) -> DensityError {
    move |source| DensityError::Percentile { stage, source }
}

/// Runs the three filters on `cloud` (reference frame) after rotating it into `ground`.
pub fn filter_points(
    cloud: &PointCloud,
    ground: &GroundFrame,
    params: &DensityParams,
) -> Result<FilteredPoints, DensityError> {
    let mut buffers = FilterBuffers::default();
    let summary = filter_points_in(&mut buffers, cloud, ground, params)?;
    buffers.x.truncate(buffers.len);
    buffers.z.truncate(buffers.len);
    Ok(FilteredPoints {
        x: buffers.x,
        z: buffers.z,
        extent: summary.extent,
        counts: summary.counts,
        thresholds: summary.thresholds,
    })
}

/// [`filter_points`] into reusable buffers: the kept points are `buffers.kept_x()` and
/// `buffers.kept_z()`.
pub fn filter_points_in(
    buffers: &mut FilterBuffers,
    cloud: &PointCloud,
    ground: &GroundFrame,
    params: &DensityParams,
) -> Result<FilterSummary, DensityError> {
    crate::params::ParamGroup::validate(params)?;
    cloud.check()?;
    match filter_finite(buffers, cloud, ground, params)? {
        Some(summary) => Ok(summary),
        None => {
            // Slow path: some point or confidence is not finite. Drop those and start again.
            let finite = cloud.without_non_finite()?;
            let mut summary = filter_finite(buffers, &finite.cloud, ground, params)?.ok_or(
                DensityError::EmptyAfter {
                    stage: FilterStage::NonFinite,
                },
            )?;
            summary.counts.input = cloud.len();
            summary.counts.non_finite = finite.dropped;
            Ok(summary)
        }
    }
}

/// The filters, assuming every value is finite; `Ok(None)` when that turns out to be false.
fn filter_finite(
    pts: &mut GroundPoints,
    cloud: &PointCloud,
    ground: &GroundFrame,
    params: &DensityParams,
) -> Result<Option<FilterSummary>, DensityError> {
    if cloud.is_empty() {
        return Err(DensityError::EmptyAfter {
            stage: FilterStage::NonFinite,
        });
    }
    let threshold = match &cloud.confidence {
        // A NaN confidence makes this value meaningless, but the rotation pass then reports
        // a non-finite confidence and the filters restart without it.
        Some(conf) => stats::percentiles_without_nan(conf, &[params.confidence_percentile])
            .map_err(stats_error(FilterStage::Confidence))?
            .first()
            .copied(),
        None => None,
    };
    if !rotate_confident(pts, cloud, ground, threshold) {
        return Ok(None);
    }
    let mut counts = FilterCounts {
        input: cloud.len(),
        confidence: pts.len,
        ..Default::default()
    };
    if pts.len == 0 {
        return Err(DensityError::EmptyAfter {
            stage: FilterStage::Confidence,
        });
    }
    let y = pts.y.get(..pts.len).unwrap_or_default();
    let band = stats::percentiles_without_nan(
        y,
        &[params.height_percentile_min, params.height_percentile_max],
    )
    .map_err(stats_error(FilterStage::Height))?;
    let height_band = match band.as_slice() {
        [low_m, high_m] => HeightBand {
            low_m: *low_m,
            high_m: *high_m,
        },
        _ => {
            return Err(DensityError::EmptyAfter {
                stage: FilterStage::Height,
            });
        }
    };
    keep_height_band(pts, height_band);
    counts.height = pts.len;
    if pts.len == 0 {
        return Err(DensityError::EmptyAfter {
            stage: FilterStage::Height,
        });
    }
    let q = params.horizontal_percentile;
    let bounds = horizontal_bounds(pts, q)?;
    let extent = keep_inside(pts, &bounds);
    counts.horizontal = pts.len;
    if pts.len == 0 {
        return Err(DensityError::EmptyAfter {
            stage: FilterStage::Horizontal,
        });
    }
    Ok(Some(FilterSummary {
        extent,
        counts,
        thresholds: FilterThresholds {
            confidence: threshold,
            height_band,
            horizontal: bounds,
        },
    }))
}

/// Rotates the points with `conf > threshold` (all points without a threshold) into the
/// ground frame. `false` if a point or a confidence is not finite.
fn rotate_confident(
    pts: &mut GroundPoints,
    cloud: &PointCloud,
    ground: &GroundFrame,
    threshold: Option<f32>,
) -> bool {
    // Fresh buffers get the exact output size (fewer new pages to fault in than sizing for
    // every point); buffers already large enough for every point are reused as they are.
    let (n, mut finite) = match (threshold, &cloud.confidence) {
        (Some(t), Some(conf)) => {
            let (above, finite) = count_above(conf, t);
            (
                if pts.fits(cloud.len()) {
                    cloud.len()
                } else {
                    above
                },
                finite,
            )
        }
        _ => (cloud.len(), true),
    };
    pts.reserve_points(n);
    let (xs, ys, zs) = (
        pts.x.get_mut(..n).unwrap_or_default(),
        pts.y.get_mut(..n).unwrap_or_default(),
        pts.z.get_mut(..n).unwrap_or_default(),
    );
    let mut k = 0usize;
    let mut push = |p: &nalgebra::Point3<f64>, keep: bool| {
        finite &= p.x.is_finite() & p.y.is_finite() & p.z.is_finite();
        let g = ground.apply(p);
        // Unconditional writes (branch-free compaction); only the write after the last kept
        // point can fall outside, and `get_mut` skips it.
        if let (Some(xo), Some(yo), Some(zo)) = (xs.get_mut(k), ys.get_mut(k), zs.get_mut(k)) {
            *xo = g.x;
            *yo = g.y;
            *zo = g.z;
        }
        k += usize::from(keep);
    };
    match (threshold, &cloud.confidence) {
        (Some(t), Some(conf)) => {
            for (p, &c) in cloud.points.iter().zip(conf) {
                push(p, c > t);
            }
        }
        _ => cloud.points.iter().for_each(|p| push(p, true)),
    }
    pts.len = k;
    finite
}

/// How many confidences are above `t`, and whether all are finite (vectorised block folds).
fn count_above(conf: &[f32], t: f32) -> (usize, bool) {
    let mut above = 0usize;
    let mut finite = true;
    for block in conf.chunks(1024) {
        above += block.iter().fold(0usize, |n, &c| n + usize::from(c > t));
        finite &= block.iter().fold(true, |f, &c| f & c.is_finite());
    }
    (above, finite)
}

/// Keeps the points inside the height band (compacting x and z in place).
fn keep_height_band(pts: &mut GroundPoints, band: HeightBand) {
    let mut k = 0usize;
    let len = pts.len.min(pts.x.len()).min(pts.y.len()).min(pts.z.len());
    for i in 0..len {
        let (xi, yi, zi) = (pts.x[i], pts.y[i], pts.z[i]);
        let keep = band.low_m <= yi && yi <= band.high_m;
        // k <= i < len: in bounds.
        pts.x[k] = xi;
        pts.z[k] = zi;
        k += usize::from(keep);
    }
    pts.len = k;
}

/// The percentile box `[p(q), p(100 - q)]` of x and z.
fn horizontal_bounds(pts: &GroundPoints, q: f64) -> Result<Extent, DensityError> {
    let err = stats_error(FilterStage::Horizontal);
    let x = pts.x.get(..pts.len).unwrap_or_default();
    let z = pts.z.get(..pts.len).unwrap_or_default();
    let px = stats::percentiles_without_nan(x, &[q, 100.0 - q]).map_err(&err)?;
    let pz = stats::percentiles_without_nan(z, &[q, 100.0 - q]).map_err(&err)?;
    match (px.as_slice(), pz.as_slice()) {
        ([min_x, max_x], [min_z, max_z]) => Ok(Extent {
            min_x: *min_x,
            max_x: *max_x,
            min_z: *min_z,
            max_z: *max_z,
        }),
        _ => Err(DensityError::EmptyAfter {
            stage: FilterStage::Horizontal,
        }),
    }
}

/// Keeps the points inside the box; returns the bounding box of the kept points.
fn keep_inside(pts: &mut GroundPoints, b: &Extent) -> Extent {
    let mut k = 0usize;
    let (mut xr, mut zr) = (MinMax::new(), MinMax::new());
    let len = pts.len.min(pts.x.len()).min(pts.z.len());
    for i in 0..len {
        let (xi, zi) = (pts.x[i], pts.z[i]);
        let keep = b.min_x <= xi && xi <= b.max_x && b.min_z <= zi && zi <= b.max_z;
        pts.x[k] = xi;
        pts.z[k] = zi;
        xr.add_if(xi, keep);
        zr.add_if(zi, keep);
        k += usize::from(keep);
    }
    pts.len = k;
    Extent {
        min_x: xr.min,
        max_x: xr.max,
        min_z: zr.min,
        max_z: zr.max,
    }
}
