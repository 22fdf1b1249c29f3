//! A chunk's evidence on the belief: the matcher's score of every cell and yaw bin, turned into
//! the log-likelihood ratio of "this cell is the right place" against "a wrong place" by a
//! calibration fitted per matcher backend on the training split only (their raw scores mean
//! different things).
//!
//! A calibration is a table of log-likelihood ratios over evenly spaced raw scores,
//! interpolated linearly and held constant beyond its ends, so a chunk cannot claim more than
//! its most telling score ever did in training.

/// The calibration of the `ground_truth` instrument's volume (`exp(-d^2 / 2)` of the distance
/// to the true cell times the rotation term): by construction, not fitted. It measures
/// everything but the matcher.
pub fn instrument_calibration() -> ScoreCalibration {
    ScoreCalibration {
        lo: 0.0,
        hi: 1.0,
        // Far cells (score 0) barely argue against a place, as a calibrated ratio's wrong
        // cells must on average; the true cell argues strongly for it.
        llr: vec![-0.2, 0.5, 3.0, 7.0, 11.0],
    }
}

/// The classical matcher's calibration (the fitted table below).
pub fn classical_calibration() -> ScoreCalibration {
    ScoreCalibration {
        lo: CLASSICAL_LO,
        hi: CLASSICAL_HI,
        llr: CLASSICAL_LLR.to_vec(),
    }
}

/// The calibration of a matcher backend's raw volume scores (`None`: the backend computes no
/// volume). The fitted tables are written between the markers by
/// `scripts/fit_volume_calibration.py` from the training split only (docs/calibration.md).
pub fn calibration_for(backend: &str) -> Option<ScoreCalibration> {
    match backend {
        "ground_truth" => Some(instrument_calibration()),
        "classical" => Some(classical_calibration()),
        "learned" => Some(ScoreCalibration {
            lo: LEARNED_LO,
            hi: LEARNED_HI,
            llr: LEARNED_LLR.to_vec(),
        }),
        _ => None,
    }
}

// BEGIN FITTED VOLUME CALIBRATION
/// Raw score of the classical table's first entry.
pub const CLASSICAL_LO: f32 = -0.5;
/// Raw score of its last entry.
pub const CLASSICAL_HI: f32 = 1.0;
/// Log-likelihood ratios of the classical matcher's scores.
pub const CLASSICAL_LLR: [f32; 16] = [
    -6.0718, -4.6683, -3.9237, -3.1002, -2.9163, -2.5208, -0.6072, 1.5647, 3.1475, 4.7597, 6.0623,
    7.2332, 8.5738, 9.9144, 11.2551, 12.5957,
];
/// Raw score of the learned table's first entry.
pub const LEARNED_LO: f32 = 0.0;
/// Raw score of its last entry.
pub const LEARNED_HI: f32 = 1.0;
/// Log-likelihood ratios of the learned matcher's scores.
pub const LEARNED_LLR: [f32; 3] = [-2.0000, 0.0000, 4.0000];
// END FITTED VOLUME CALIBRATION

/// A score -> log-likelihood-ratio table.
#[derive(Debug, Clone, PartialEq)]
pub struct ScoreCalibration {
    /// The raw score of the first entry.
    pub lo: f32,
    /// The raw score of the last entry.
    pub hi: f32,
    /// Log-likelihood ratios at `lo, lo + step, ..., hi`.
    pub llr: Vec<f32>,
}

impl ScoreCalibration {
    /// The log-likelihood ratio of raw score `s` (NaN: the most negative entry).
    pub fn llr_of(&self, s: f32) -> f32 {
        let n = self.llr.len();
        let (Some(&first), Some(&last)) = (self.llr.first(), self.llr.last()) else {
            return 0.0;
        };
        if n == 1 || self.hi.is_nan() || self.lo.is_nan() || self.hi <= self.lo {
            return first;
        }
        if s.is_nan() {
            return self.llr.iter().copied().fold(f32::INFINITY, f32::min);
        }
        let x = (s - self.lo) / (self.hi - self.lo) * (n - 1) as f32;
        if x <= 0.0 {
            return first;
        }
        if x >= (n - 1) as f32 {
            return last;
        }
        let a = x.floor() as usize;
        let t = x - a as f32;
        self.llr[a] * (1.0 - t) + self.llr[a + 1] * t
    }
}

/// Log-likelihood ratios on a belief grid, `(k, j, i)` order as
/// [`crate::belief::BeliefGrid::index`].
#[derive(Debug, Clone, PartialEq)]
pub struct LlrVolume {
    /// Cells across.
    pub width: usize,
    /// Cells down.
    pub height: usize,
    /// Yaw bins.
    pub yaw_bins: usize,
    /// One ratio per cell and bin.
    pub llr: Vec<f32>,
}

impl LlrVolume {
    /// The ratios of `scores` (same layout) under `calibration`, scaled by `weight` (the
    /// evidence exponent: 1 trusts the calibration as it is).
    pub fn from_scores(
        width: usize,
        height: usize,
        yaw_bins: usize,
        scores: &[f32],
        calibration: &ScoreCalibration,
        weight: f32,
    ) -> Self {
        Self {
            width,
            height,
            yaw_bins,
            llr: scores
                .iter()
                .map(|&s| weight * calibration.llr_of(s))
                .collect(),
        }
    }

    /// The ratio at bin `k`, cell `(i, j)`.
    pub fn at(&self, k: usize, i: usize, j: usize) -> f32 {
        self.llr
            .get((k * self.height + j) * self.width + i)
            .copied()
            .unwrap_or(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_interpolates_and_saturates() {
        let c = ScoreCalibration {
            lo: 0.0,
            hi: 1.0,
            llr: vec![-4.0, 0.0, 6.0],
        };
        assert_eq!(c.llr_of(-1.0), -4.0);
        assert_eq!(c.llr_of(0.25), -2.0);
        assert_eq!(c.llr_of(0.75), 3.0);
        assert_eq!(c.llr_of(5.0), 6.0);
        assert_eq!(c.llr_of(f32::NAN), -4.0);
        let v = LlrVolume::from_scores(2, 1, 1, &[0.5, 1.0], &c, 0.5);
        assert_eq!(v.llr, vec![0.0, 3.0]);
        assert_eq!(v.at(0, 1, 0), 3.0);
    }
}
