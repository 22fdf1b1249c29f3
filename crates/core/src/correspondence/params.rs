//! Parameters of the learned-correspondence stage; `Default` holds the constants of the
//! authors' implementation (method.md §1.5).

use super::CorrespondenceError;
use serde::{Deserialize, Serialize};

/// Constants of query sampling, soft matching and match selection.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MatchingParams {
    /// Draws with replacement from the density map (10,000).
    pub num_queries: usize,
    /// Sampling weights `255 - gray` below this are set to 0 (20).
    pub min_weight: u8,
    /// Normalised query coordinates are rounded to this many decimals before duplicates are
    /// dropped (3).
    pub round_decimals: u32,
    /// Softmax temperature on cosine similarities (0.02).
    pub temperature: f32,
    /// Fraction of queries kept by confidence, `k = floor(N * keep_fraction)` (0.5).
    pub keep_fraction: f64,
    /// Below this many confident mutual matches, the confidence mask alone is used (10).
    pub min_mutual: usize,
    /// Side of the floorplan patch grid (32: 512 px / 16 px patches).
    pub patch_grid: usize,
    /// Side of the letterboxed floorplan in pixels, the scale of the targets (512).
    pub floorplan_size_px: f64,
}

impl Default for MatchingParams {
    fn default() -> Self {
        Self {
            num_queries: 10_000,
            min_weight: 20,
            round_decimals: 3,
            temperature: 0.02,
            keep_fraction: 0.5,
            min_mutual: 10,
            patch_grid: 32,
            floorplan_size_px: 512.0,
        }
    }
}

impl MatchingParams {
    /// Checks ranges.
    pub fn validate(&self) -> Result<(), CorrespondenceError> {
        let fail = |reason: String| Err(CorrespondenceError::InvalidParams { reason });
        if self.num_queries == 0 {
            return fail("num_queries must be positive".into());
        }
        if self.round_decimals > 9 {
            return fail(format!(
                "round_decimals = {} exceeds 9",
                self.round_decimals
            ));
        }
        if !(self.temperature.is_finite() && self.temperature > 0.0) {
            return fail(format!("temperature = {} must be > 0", self.temperature));
        }
        if !(self.keep_fraction > 0.0 && self.keep_fraction <= 1.0) {
            return fail(format!(
                "keep_fraction = {} is outside (0, 1]",
                self.keep_fraction
            ));
        }
        if self.patch_grid == 0 {
            return fail("patch_grid must be positive".into());
        }
        if !(self.floorplan_size_px.is_finite() && self.floorplan_size_px > 0.0) {
            return fail(format!(
                "floorplan_size_px = {} must be > 0",
                self.floorplan_size_px
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_spec_and_valid() {
        let p = MatchingParams::default();
        assert_eq!(
            (p.num_queries, p.min_weight, p.min_mutual, p.patch_grid),
            (10_000, 20, 10, 32)
        );
        assert_eq!(
            (p.temperature, p.keep_fraction, p.floorplan_size_px),
            (0.02, 0.5, 512.0)
        );
        assert!(p.validate().is_ok());
    }

    #[test]
    fn out_of_range_values_are_rejected() {
        let bad = [
            MatchingParams {
                num_queries: 0,
                ..Default::default()
            },
            MatchingParams {
                temperature: 0.0,
                ..Default::default()
            },
            MatchingParams {
                temperature: f32::NAN,
                ..Default::default()
            },
            MatchingParams {
                keep_fraction: 0.0,
                ..Default::default()
            },
            MatchingParams {
                keep_fraction: 1.5,
                ..Default::default()
            },
            MatchingParams {
                patch_grid: 0,
                ..Default::default()
            },
            MatchingParams {
                floorplan_size_px: -1.0,
                ..Default::default()
            },
            MatchingParams {
                round_decimals: 12,
                ..Default::default()
            },
        ];
        for p in bad {
            assert!(
                matches!(p.validate(), Err(CorrespondenceError::InvalidParams { .. })),
                "{p:?}"
            );
        }
    }

    #[test]
    fn serde_rejects_unknown_fields() {
        let json = serde_json::to_string(&MatchingParams::default()).unwrap();
        let back: MatchingParams = serde_json::from_str(&json).unwrap();
        assert_eq!(back, MatchingParams::default());
        let extra = json.replace('}', ",\"bogus\":1}");
        assert!(serde_json::from_str::<MatchingParams>(&extra).is_err());
    }
}
