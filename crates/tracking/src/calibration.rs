//! The matcher's score as a probability that a candidate is right: a logistic model per
//! candidate rank, `p = 1 / (1 + exp(-(intercept + slope * score)))`, fitted on the training
//! split of simulated chunks (a candidate is right when its implied `map <- odom` is within
//! [`RIGHT_WITHIN_M`] and [`RIGHT_WITHIN_DEG`] of the truth).
//!
//! Two groups: the fitted best (rank 0, scored by the matcher's confidence) and the matcher's
//! alternatives (ranks >= 1, scored by their fit quality). The constants between the marker
//! comments are written by `scripts/fit_calibration.py` from `data/calibration/train.csv.gz`
//! (made by `floorplan_localizer calibration-data --split train`) by maximum likelihood;
//! docs/calibration.md has the commands and the held-out evaluation (log-loss, Brier score,
//! calibration error, reliability, published precision against the threshold).

/// A candidate counts as right within this distance of the true pose, metres.
pub const RIGHT_WITHIN_M: f64 = fpl_core::metrics::WRONG_BEYOND_M;
/// ... and this yaw, degrees.
pub const RIGHT_WITHIN_DEG: f64 = fpl_core::metrics::WRONG_BEYOND_DEG;

/// `p = 1 / (1 + exp(-(intercept + slope * score)))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Logistic {
    /// Intercept.
    pub intercept: f64,
    /// Slope per unit of score.
    pub slope: f64,
}

impl Logistic {
    /// The probability at `score` (0 for a non-finite score).
    pub fn probability(&self, score: f64) -> f64 {
        if !score.is_finite() {
            return 0.0;
        }
        let z = self.intercept + self.slope * score;
        1.0 / (1.0 + (-z).exp())
    }
}

// BEGIN FITTED CONSTANTS (scripts/fit_calibration.py writes this block)
/// The matcher's best hypothesis, fitted by RANSAC (its score is the matcher's confidence): fitted on 411 training candidates, 213 right.
pub const BEST: Logistic = Logistic {
    intercept: -3.618305115854123,
    slope: 6.356504302352225,
};
/// The matcher's alternatives (their score is the fit quality): fitted on 1233 training candidates, 77 right.
pub const ALTERNATIVE: Logistic = Logistic {
    intercept: -6.004344666284541,
    slope: 3.393593206749021,
};
// END FITTED CONSTANTS

/// The probability that a candidate of `rank` (0 = the fitted best) with `score` is right.
pub fn probability(rank: usize, score: f64) -> f64 {
    if rank == 0 {
        BEST.probability(score)
    } else {
        ALTERNATIVE.probability(score)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn probabilities_rise_with_the_score_and_stay_in_range() {
        for rank in [0, 1, 3] {
            let mut last = -1.0;
            for i in 0..=20 {
                let p = probability(rank, f64::from(i) / 20.0);
                assert!((0.0..=1.0).contains(&p));
                assert!(p > last, "rank {rank}: not increasing at {i}");
                last = p;
            }
        }
        assert_eq!(probability(0, f64::NAN), 0.0);
    }
}
