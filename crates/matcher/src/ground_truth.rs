//! `ground_truth`: a TEST INSTRUMENT that fabricates correspondences from the known answer.
//!
//! It is not a localization method: it needs the true `map_from_ground` of the chunk, from
//! its own [`TruthSource`]: ground-truth camera poses fitted to the chunk's views
//! ([`TruthPoses`]), or a fixed similarity
//! and returns what a perfect matcher with controlled noise and outliers would. It exists so
//! that the engine, the Sim(2) RANSAC, the pose chain, the replay and the reports can be tested
//! end to end before (and independently of) the learned matcher of method.md §1.5.
//!
//! Procedure, all draws from one `ChaCha8Rng` seeded with [`MatchInput::seed`]:
//! 1. density pixels are drawn with replacement in proportion to their darkness `255 - gray`,
//!    weights below `min_weight` set to 0 (the learned matcher's query sampling, method.md §1.5);
//! 2. each pixel centre `(col + 0.5, row + 0.5)` goes density px -> ground `(x, z)`
//!    ([`Projection::ground_from_pixel`](fpl_core::density::Projection::ground_from_pixel))
//!    -> map (the truth) -> original floorplan px ([`MapGeometry::map_to_plan_px`](fpl_core::poses::MapGeometry::map_to_plan_px)), plus
//!    isotropic Gaussian noise of `noise_px` per axis on the target;
//! 3. `round(outlier_fraction * n)` of them get instead a target drawn uniformly in the
//!    floorplan image; the list is shuffled so outliers are not at the end.
//!
//! Targets of inliers may fall outside the floorplan image where the scene extends beyond the
//! drawing; they are kept, as the truth puts them there. The score is `1 - outlier_fraction`.

use super::truth::TruthPoses;
use super::{Hypothesis, MatchInput, MatchResult, Matcher, MatcherError};
use fpl_core::correspondence::Correspondence;
use fpl_core::correspondence::DarknessSampler;
use fpl_core::density::DensityMap;
use fpl_core::frames::Sim2;
use nalgebra::{Point2, Vector2};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The backend name of [`GroundTruthMatcher`].
pub const GROUND_TRUTH_BACKEND: &str = "ground_truth";

/// Noise and outliers of the ground-truth test instrument.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GroundTruthParams {
    /// Correspondences to produce (>= 1).
    pub num_correspondences: usize,
    /// Standard deviation of the Gaussian noise on each target coordinate, floorplan px (>= 0).
    pub noise_px: f64,
    /// Fraction of correspondences whose target is uniform in the floorplan image, in [0, 1].
    pub outlier_fraction: f64,
    /// Density pixels with darkness `255 - gray` below this are never sampled (method.md §1.5: 20).
    pub min_weight: u8,
}

impl Default for GroundTruthParams {
    /// 500 correspondences, 1 px noise, 20 % outliers, darkness >= 20.
    fn default() -> Self {
        Self {
            num_correspondences: 500,
            noise_px: 1.0,
            outlier_fraction: 0.2,
            min_weight: 20,
        }
    }
}

impl GroundTruthParams {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), MatcherError> {
        if self.num_correspondences == 0 {
            return Err(MatcherError::InvalidParam {
                name: "num_correspondences",
                value: 0.0,
                expected: ">= 1",
            });
        }
        if !(self.noise_px.is_finite() && self.noise_px >= 0.0) {
            return Err(MatcherError::InvalidParam {
                name: "noise_px",
                value: self.noise_px,
                expected: "finite and >= 0",
            });
        }
        if !(0.0..=1.0).contains(&self.outlier_fraction) {
            return Err(MatcherError::InvalidParam {
                name: "outlier_fraction",
                value: self.outlier_fraction,
                expected: "in [0, 1]",
            });
        }
        if self.min_weight == 0 {
            return Err(MatcherError::InvalidParam {
                name: "min_weight",
                value: 0.0,
                expected: "in [1, 255] (empty pixels have weight 0)",
            });
        }
        Ok(())
    }

    /// Number of outliers among `num_correspondences`.
    pub fn num_outliers(&self) -> usize {
        let n = self.num_correspondences as f64;
        ((n * self.outlier_fraction).round() as usize).min(self.num_correspondences)
    }
}

/// Where the ground-truth instrument gets the truth from.
#[derive(Debug, Clone)]
pub enum TruthSource {
    /// Ground-truth camera poses by stamp: the chunk's true `map_from_ground` is fitted to
    /// its views ([`TruthPoses::map_from_ground`]).
    Poses(TruthPoses),
    /// One known `map_from_ground` for every chunk (unit tests and benchmarks).
    Fixed(Sim2),
}

/// Rotation spread of the instrument's score volume, radians.
pub const TRUTH_VOLUME_SIGMA_RAD: f64 = 0.1;

/// TEST INSTRUMENT: correspondences made from the true `map_from_ground` (module doc).
#[derive(Debug, Clone)]
pub struct GroundTruthMatcher {
    params: GroundTruthParams,
    truth: TruthSource,
}

impl GroundTruthMatcher {
    /// A matcher with checked parameters that reads the truth from `truth`.
    pub fn new(params: GroundTruthParams, truth: TruthSource) -> Result<Self, MatcherError> {
        params.validate()?;
        Ok(Self { params, truth })
    }

    /// The true `map_from_ground` of the chunk of `input`, if known.
    fn truth_of(&self, input: &MatchInput) -> Option<Sim2> {
        match &self.truth {
            TruthSource::Fixed(sim2) => Some(*sim2),
            TruthSource::Poses(poses) => {
                let metric_scale =
                    (input.metric && input.geometry.has_metric_scale()).then_some(1.0);
                poses.map_from_ground(
                    input.view_stamps_ns,
                    input.ground_from_cameras,
                    metric_scale,
                )
            }
        }
    }

    /// The parameters.
    pub fn params(&self) -> &GroundTruthParams {
        &self.params
    }
}

impl Matcher for GroundTruthMatcher {
    fn name(&self) -> &'static str {
        GROUND_TRUTH_BACKEND
    }

    fn find(&self, input: &MatchInput) -> Result<MatchResult, MatcherError> {
        let truth = checked_truth(self.truth_of(input), input)?;
        check_floorplan(input)?;
        let sampler = darkness_sampler(input.density, self.params.min_weight)?;
        let mut rng = ChaCha8Rng::seed_from_u64(input.seed);
        let n = self.params.num_correspondences;
        let outliers = self.params.num_outliers();
        let mut correspondences = Vec::with_capacity(n);
        for i in 0..n {
            let source = draw_pixel_centre(&sampler, &mut rng);
            let target = if i < n - outliers {
                let plan = plan_px_of(input, &truth, &source);
                plan + gaussian_pair(&mut rng) * self.params.noise_px
            } else {
                uniform_in_floorplan(input, &mut rng)
            };
            correspondences.push(Correspondence {
                source,
                target,
                confidence: 1.0,
            });
        }
        correspondences.shuffle(&mut rng);
        Ok(MatchResult {
            correspondences,
            score: 1.0 - self.params.outlier_fraction,
            alternatives: Vec::new(),
            backend: GROUND_TRUTH_BACKEND,
        })
    }

    /// The truth itself: the instrument refines any pose to the true alignment.
    fn refine(
        &self,
        input: &MatchInput,
        initial: &fpl_core::frames::Sim2,
    ) -> Result<Option<Hypothesis>, MatcherError> {
        let truth = checked_truth(self.truth_of(input), input)?;
        let a = Point2::new(0.0, 0.0);
        let b = Point2::new(1.0, 0.0);
        let (pa, pb) = (plan_px_of(input, &truth, &a), plan_px_of(input, &truth, &b));
        let rotation = (pb.y - pa.y).atan2(pb.x - pa.x);
        let scale = (pb - pa).norm();
        let _ = initial;
        Ok(Some(Hypothesis {
            plan_from_density: Sim2::new(scale, rotation, pa.coords),
            score: 1.0,
        }))
    }

    /// The truth as a volume: `exp(-d^2 / 2)` of the distance `d` (cells) from the anchor's true
    /// cell times `exp(-a^2 / 2 s^2)` of the rotation error `a` (`s` = [`TRUTH_VOLUME_SIGMA_RAD`]).
    fn score_volume(
        &self,
        input: &MatchInput,
        request: &crate::VolumeRequest,
    ) -> Result<crate::ScoreVolume, MatcherError> {
        let truth = checked_truth(self.truth_of(input), input)?;
        let a = request.anchor_density_px;
        let at = plan_px_of(input, &truth, &a);
        let ahead = plan_px_of(input, &truth, &Point2::new(a.x + 1.0, a.y));
        let true_rotation = (ahead.y - at.y).atan2(ahead.x - at.x);
        let (ci, cj) = (at.x / request.cell_px - 0.5, at.y / request.cell_px - 0.5);
        let (w, h) = (request.width, request.height);
        let mut scores = Vec::with_capacity(w * h * request.rotations_rad.len());
        for &r in &request.rotations_rad {
            let e = (r - true_rotation).sin().atan2((r - true_rotation).cos());
            let yaw_term = (-0.5 * (e / TRUTH_VOLUME_SIGMA_RAD).powi(2)).exp();
            for j in 0..h {
                for i in 0..w {
                    let d2 = (i as f64 - ci).powi(2) + (j as f64 - cj).powi(2);
                    scores.push(((-0.5 * d2).exp() * yaw_term) as f32);
                }
            }
        }
        Ok(crate::ScoreVolume {
            width: w,
            height: h,
            rotations: request.rotations_rad.len(),
            scores,
        })
    }
}

/// The truth, which must be present and valid.
fn checked_truth(truth: Option<Sim2>, input: &MatchInput) -> Result<Sim2, MatcherError> {
    let truth = truth.ok_or(MatcherError::MissingTruth {
        backend: GROUND_TRUTH_BACKEND,
    })?;
    if !truth.is_valid() {
        return Err(MatcherError::InvalidTruth {
            scale: truth.scale,
            rotation_rad: truth.rotation_rad,
        });
    }
    let scale = input.density.projection.scale;
    if !(scale.is_finite() && scale > 0.0) {
        return Err(MatcherError::InvalidProjection { scale });
    }
    Ok(truth)
}

/// The floorplan must be non-empty and match its geometry.
fn check_floorplan(input: &MatchInput) -> Result<(), MatcherError> {
    let (width, height) = input.floorplan.dimensions();
    if width == 0 || height == 0 {
        return Err(MatcherError::EmptyFloorplan { width, height });
    }
    input.geometry.validate()?;
    let g = input.geometry;
    if (g.width_px, g.height_px) != (width, height) {
        return Err(MatcherError::GeometryMismatch {
            image_width: width,
            image_height: height,
            geometry_width: g.width_px,
            geometry_height: g.height_px,
        });
    }
    Ok(())
}

/// The darkness sampler of the density map (method.md §1.5's query distribution, see the module
/// doc); errors when the buffer has the wrong size or no pixel carries weight.
fn darkness_sampler(density: &DensityMap, min_weight: u8) -> Result<DarknessSampler, MatcherError> {
    let side = density.size_px as usize;
    if side == 0 || density.pixels.len() != side * side {
        return Err(MatcherError::DensitySize {
            pixels: density.pixels.len(),
            size_px: density.size_px,
        });
    }
    DarknessSampler::new(&density.pixels, side, min_weight)
        .ok_or(MatcherError::NoDarkPixels { min_weight })
}

/// Draws a pixel in proportion to its weight; returns its centre `(col + 0.5, row + 0.5)`.
fn draw_pixel_centre(sampler: &DarknessSampler, rng: &mut ChaCha8Rng) -> Point2<f64> {
    let (col, row) = sampler.draw(rng);
    Point2::new(col as f64 + 0.5, row as f64 + 0.5)
}

/// Density pixel -> ground `(x, z)` -> map -> original floorplan pixel.
fn plan_px_of(input: &MatchInput, truth: &Sim2, density_px: &Point2<f64>) -> Point2<f64> {
    let ground = input.density.projection.ground_from_pixel(density_px);
    input.geometry.map_to_plan_px(&truth.apply(&ground))
}

/// Two independent standard normal values (Box-Muller).
fn gaussian_pair(rng: &mut ChaCha8Rng) -> Vector2<f64> {
    // 1 - [0, 1) is in (0, 1]: the logarithm is finite.
    let radius = (-2.0 * (1.0 - rng.random::<f64>()).ln()).sqrt();
    let angle = std::f64::consts::TAU * rng.random::<f64>();
    Vector2::new(radius * angle.cos(), radius * angle.sin())
}

/// A point uniform in the floorplan image `[0, W) x [0, H)`.
fn uniform_in_floorplan(input: &MatchInput, rng: &mut ChaCha8Rng) -> Point2<f64> {
    let (width, height) = input.floorplan.dimensions();
    Point2::new(
        rng.random::<f64>() * f64::from(width),
        rng.random::<f64>() * f64::from(height),
    )
}

#[cfg(test)]
mod tests;
