//! Choosing reliable matches: top confidence AND mutual nearest neighbours, with a fallback
//! (SceneAligner Sec. 3.3 and Table "effect of correspondence filtering"; method.md §1.5).
//!
//! A query is confident when its confidence is at least the k-th largest confidence,
//! `k = floor(N * keep_fraction)` (at least 1), so ties at the threshold are all kept. The
//! reliable set is confident AND mutual; when it has fewer than `min_mutual` members the
//! confident set alone is used, so RANSAC always gets the top half.

use super::params::MatchingParams;
use super::similarity::SoftMatches;

/// The queries kept and the count at each stage.
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    /// Indices of the kept queries, increasing.
    pub kept: Vec<usize>,
    /// Queries that passed the confidence threshold.
    pub num_confident: usize,
    /// Queries that are mutual nearest neighbours.
    pub num_mutual: usize,
    /// Queries that are both.
    pub num_confident_mutual: usize,
    /// True when fewer than `min_mutual` were both and the confidence mask alone was used.
    pub used_confidence_fallback: bool,
    /// The confidence threshold (the k-th largest confidence).
    pub confidence_threshold: f32,
}

/// Selects the reliable queries of a soft matching.
pub fn select_reliable(matches: &SoftMatches, params: &MatchingParams) -> Selection {
    let n = matches.confidence.len();
    let threshold = kth_largest(&matches.confidence, keep_count(n, params.keep_fraction));
    let confident: Vec<bool> = matches.confidence.iter().map(|&c| c >= threshold).collect();
    let both: Vec<usize> = (0..n)
        .filter(|&i| confident.get(i) == Some(&true) && matches.mutual.get(i) == Some(&true))
        .collect();
    let num_confident = confident.iter().filter(|&&c| c).count();
    let num_confident_mutual = both.len();
    let used_confidence_fallback = num_confident_mutual < params.min_mutual;
    let kept = if used_confidence_fallback {
        (0..n)
            .filter(|&i| confident.get(i) == Some(&true))
            .collect()
    } else {
        both
    };
    Selection {
        kept,
        num_confident,
        num_mutual: matches.mutual.iter().filter(|&&m| m).count(),
        num_confident_mutual,
        used_confidence_fallback,
        confidence_threshold: threshold,
    }
}

/// `k = floor(n * fraction)`, clamped to [1, n] (n > 0).
fn keep_count(n: usize, fraction: f64) -> usize {
    ((n as f64 * fraction).floor() as usize).clamp(1, n.max(1))
}

/// The k-th largest value (1-based); +inf for an empty slice.
fn kth_largest(values: &[f32], k: usize) -> f32 {
    let mut sorted = values.to_vec();
    if sorted.is_empty() {
        return f32::INFINITY;
    }
    let index = k.clamp(1, sorted.len()) - 1;
    let (_, kth, _) = sorted.select_nth_unstable_by(index, |a, b| b.total_cmp(a));
    *kth
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point2;

    fn matches(confidence: Vec<f32>, mutual: Vec<bool>) -> SoftMatches {
        let n = confidence.len();
        SoftMatches {
            confidence,
            best_patch: vec![0; n],
            target_unit: vec![Point2::origin(); n],
            mutual,
        }
    }

    #[test]
    fn keeps_top_half_that_is_mutual() {
        // 40 queries, confidence i / 40; even ones mutual. Top 20 = 20..40; 10 of those even.
        let conf: Vec<f32> = (0..40).map(|i| i as f32 / 40.0).collect();
        let mutual: Vec<bool> = (0..40).map(|i| i % 2 == 0).collect();
        let s = select_reliable(&matches(conf, mutual), &MatchingParams::default());
        assert_eq!(s.num_confident, 20);
        assert_eq!(s.num_mutual, 20);
        assert_eq!(s.num_confident_mutual, 10);
        assert!(!s.used_confidence_fallback);
        assert_eq!(s.kept, (20..40).step_by(2).collect::<Vec<_>>());
        assert_eq!(s.confidence_threshold, 20.0 / 40.0);
    }

    #[test]
    fn falls_back_to_confidence_below_ten() {
        // Same, but only multiples of 4 are mutual: 5 survivors < 10.
        let conf: Vec<f32> = (0..40).map(|i| i as f32 / 40.0).collect();
        let mutual: Vec<bool> = (0..40).map(|i| i % 4 == 0).collect();
        let s = select_reliable(&matches(conf, mutual), &MatchingParams::default());
        assert_eq!(s.num_confident_mutual, 5);
        assert!(s.used_confidence_fallback);
        assert_eq!(s.kept, (20..40).collect::<Vec<_>>());
    }

    #[test]
    fn ties_at_threshold_are_kept_and_k_is_floored() {
        // 5 queries: k = floor(2.5) = 2; 2nd largest 0.5, tied by three queries.
        let s = select_reliable(
            &matches(vec![0.5, 0.9, 0.5, 0.1, 0.5], vec![true; 5]),
            &MatchingParams {
                min_mutual: 1,
                ..Default::default()
            },
        );
        assert_eq!(s.kept, vec![0, 1, 2, 4]);
        // A single query is kept (k clamped to 1).
        let s = select_reliable(&matches(vec![0.3], vec![false]), &MatchingParams::default());
        assert_eq!(s.kept, vec![0]);
        assert!(s.used_confidence_fallback);
    }
}
