//! Confidence: fit quality times distinctiveness, and non-maximum suppression in pose space.
//!
//! A right alignment puts most density mass on drawn walls and none outside the building; a
//! wrong one scatters it. The fit `f` (mean score-map value of the mass on the finest level
//! minus its chance level, see `corrected_fit`) measures the first. It does not say whether another, distinct alignment
//! fits as well (a symmetric building, a row of identical rooms), so the confidence also takes
//! the relative margin over the best DISTINCT alternative (the ratio test of Lowe 2004, here on
//! whole alignments): `confidence = q(f) * (1 - AMBIGUITY_WEIGHT * (1 - m))` with
//! `q(f) = clamp((f - FIT_FLOOR) / (FIT_GOOD - FIT_FLOOR), 0, 1)` and
//! `m = clamp((f - f_alt) / (MARGIN_FULL * f), 0, 1)`.
//! Alternatives are distinct when they differ by more than [`DISTINCT_ROTATION_RAD`] in rotation,
//! [`DISTINCT_SCALE_RATIO`] in scale, or a tenth of the footprint in where they put the density
//! map's centroid.

use super::search::Candidate;
use fpl_core::frames::{Sim2, wrap_angle};
use nalgebra::Point2;

/// Fits at or below this get confidence 0.
pub const FIT_FLOOR: f64 = 0.08;
/// Fits at or above this get full fit quality.
pub const FIT_GOOD: f64 = 0.4;
/// A relative margin of this much over the best alternative counts as unambiguous.
pub const MARGIN_FULL: f64 = 0.25;
/// How much a perfect tie takes off the confidence.
pub const AMBIGUITY_WEIGHT: f64 = 0.6;
/// Rotations further apart than this are distinct alignments.
pub const DISTINCT_ROTATION_RAD: f64 = 0.14;
/// Scales further apart than this ratio are distinct alignments.
pub const DISTINCT_SCALE_RATIO: f64 = 1.12;

/// Whether two alignments are the same up to the search's resolution.
pub fn same_alignment(
    a: &Sim2,
    b: &Sim2,
    centroid: &Point2<f64>,
    footprint_density_px: f64,
) -> bool {
    let rotation = wrap_angle(a.rotation_rad - b.rotation_rad).abs();
    let ratio = (a.scale / b.scale).max(b.scale / a.scale);
    let shift = (a.apply(centroid) - b.apply(centroid)).norm();
    let tolerance = 0.1 * footprint_density_px * a.scale.max(b.scale);
    rotation < DISTINCT_ROTATION_RAD && ratio < DISTINCT_SCALE_RATIO && shift < tolerance
}

/// Sorts by fit and drops candidates that repeat a better one.
pub fn suppress(
    mut candidates: Vec<Candidate>,
    centroid: &Point2<f64>,
    footprint: f64,
) -> Vec<Candidate> {
    candidates.sort_by(|a, b| b.fit.total_cmp(&a.fit));
    let mut kept: Vec<Candidate> = Vec::new();
    for c in candidates {
        if kept.iter().all(|k| {
            !same_alignment(
                &k.plan_from_density,
                &c.plan_from_density,
                centroid,
                footprint,
            )
        }) {
            kept.push(c);
        }
    }
    kept
}

/// The fit quality `q(f)` in [0, 1].
pub fn fit_quality(fit: f64) -> f64 {
    ((fit - FIT_FLOOR) / (FIT_GOOD - FIT_FLOOR)).clamp(0.0, 1.0)
}

/// The confidence of the best fit given the best distinct alternative's fit (if any).
pub fn confidence(best_fit: f64, alternative_fit: Option<f64>) -> f64 {
    let margin = match alternative_fit {
        Some(alt) if best_fit > 0.0 => {
            ((best_fit - alt.max(0.0)) / (MARGIN_FULL * best_fit)).clamp(0.0, 1.0)
        }
        Some(_) => 0.0,
        None => 1.0,
    };
    fit_quality(best_fit) * (1.0 - AMBIGUITY_WEIGHT * (1.0 - margin))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn confidence_grows_with_fit_and_margin() {
        assert_eq!(confidence(0.05, None), 0.0);
        assert_eq!(confidence(0.8, None), 1.0);
        assert!(confidence(0.6, Some(0.59)) < 0.45);
        assert!(confidence(0.45, Some(0.2)) > 0.99);
    }

    #[test]
    fn suppression_keeps_distinct_poses() {
        let c = |r: f64, x: f64, fit: f64| Candidate {
            plan_from_density: Sim2::new(1.0, r, Vector2::new(x, 0.0)),
            fit,
            level: 0,
        };
        let centroid = Point2::new(100.0, 100.0);
        let kept = suppress(
            vec![c(0.0, 0.0, 0.5), c(0.01, 2.0, 0.6), c(3.0, 0.0, 0.4)],
            &centroid,
            200.0,
        );
        assert_eq!(kept.len(), 2);
        assert_eq!(kept[0].fit, 0.6);
        assert_eq!(kept[1].fit, 0.4);
    }
}
