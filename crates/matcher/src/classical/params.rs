//! The classical matcher's parameters ([`ClassicalParams`]).

use crate::MatcherError;

/// Settings of the classical matcher; defaults are what the tests and benchmarks use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClassicalParams {
    /// Search only rotation and translation, with the scale from `floorplan.resolution` and the
    /// density projection, when the plan has a metric resolution (`alignment.known_scale`).
    pub known_scale: bool,
    /// Density pixels darker than this (`255 - gray`) are wall evidence (method.md §1.5: 20).
    pub min_weight: u8,
    /// Score-map sigma, density pixels (> 0); mapped to each level by the scale.
    pub sigma_density_px: f64,
    /// Score-map value subtracted outside the building, in [0, 1].
    pub exterior_penalty: f64,
    /// Unknown scale: smallest density footprint searched, fraction of the plan's long side.
    pub min_footprint_fraction: f64,
    /// Unknown scale: largest density footprint searched, fraction of the plan's long side.
    pub max_footprint_fraction: f64,
    /// Unknown scale: ratio between consecutive scales (> 1).
    pub scale_step: f64,
    /// Rotation step of the full-circle fallback when the walls show no dominant direction,
    /// degrees (> 0).
    pub fallback_rotation_step_deg: f64,
    /// Peakedness (peak / mean of the orientation histogram) below which the fallback runs.
    pub min_peakedness: f64,
    /// Coarse candidates refined (>= 1).
    pub refined_candidates: usize,
    /// Correspondences produced (>= 1).
    pub num_correspondences: usize,
    /// Distinct alternatives reported.
    pub max_alternatives: usize,
    /// Weight of the free-space violation (drawn walls on space the views saw through,
    /// [`super::free_space`]) subtracted from the fit, >= 0.
    pub free_space_weight: f64,
    /// Worker threads, 1 or 2.
    pub threads: usize,
}

impl Default for ClassicalParams {
    fn default() -> Self {
        Self {
            known_scale: false,
            min_weight: 20,
            sigma_density_px: 2.5,
            exterior_penalty: 0.5,
            min_footprint_fraction: 0.06,
            max_footprint_fraction: 1.0,
            scale_step: 1.12,
            fallback_rotation_step_deg: 10.0,
            min_peakedness: 1.6,
            refined_candidates: 12,
            num_correspondences: 500,
            max_alternatives: 3,
            free_space_weight: 3.0,
            threads: crate::params::DEFAULT_THREADS,
        }
    }
}

impl ClassicalParams {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), MatcherError> {
        let bad = |name, value: f64, expected| {
            Err(MatcherError::InvalidParam {
                name,
                value,
                expected,
            })
        };
        if !(self.free_space_weight.is_finite() && self.free_space_weight >= 0.0) {
            return bad(
                "free_space_weight",
                self.free_space_weight,
                "finite and >= 0",
            );
        }
        if self.min_weight == 0 {
            return bad("min_weight", 0.0, ">= 1");
        }
        if !(self.sigma_density_px.is_finite() && self.sigma_density_px > 0.0) {
            return bad("sigma_density_px", self.sigma_density_px, "finite and > 0");
        }
        if !(0.0..=1.0).contains(&self.exterior_penalty) {
            return bad("exterior_penalty", self.exterior_penalty, "in [0, 1]");
        }
        if !(self.min_footprint_fraction > 0.0
            && self.min_footprint_fraction < self.max_footprint_fraction
            && self.max_footprint_fraction.is_finite())
        {
            return bad(
                "min_footprint_fraction",
                self.min_footprint_fraction,
                "> 0 and < max_footprint_fraction",
            );
        }
        if !(self.scale_step.is_finite() && self.scale_step > 1.0) {
            return bad("scale_step", self.scale_step, "finite and > 1");
        }
        if !(self.fallback_rotation_step_deg > 0.0 && self.fallback_rotation_step_deg <= 90.0) {
            return bad(
                "fallback_rotation_step_deg",
                self.fallback_rotation_step_deg,
                "in (0, 90]",
            );
        }
        if !self.min_peakedness.is_finite() {
            return bad("min_peakedness", self.min_peakedness, "finite");
        }
        if self.refined_candidates == 0 {
            return bad("refined_candidates", 0.0, ">= 1");
        }
        if self.num_correspondences == 0 {
            return bad("num_correspondences", 0.0, ">= 1");
        }
        if !(1..=2).contains(&self.threads) {
            return bad("threads", self.threads as f64, "1 or 2");
        }
        Ok(())
    }
}
