//! Closed-form weighted least-squares Sim(2) between point sets (Umeyama 1991, in 2D).
//!
//! Umeyama's method minimises `sum_i w_i |t_i - (s R s_i + tr)|^2` over scale, rotation and
//! translation. In 2D the linear part `s R = [[a, -b], [b, a]]` is linear in `(a, b)`, so the
//! problem is an ordinary linear least-squares problem with the unique solution
//! `a = sum w x.y / sum w |x|^2`, `b = sum w (x cross y) / sum w |x|^2` on centred points
//! `x`, `y`; Umeyama's SVD reduces to this `atan2`, and no reflection can arise. OpenCV's
//! `estimateAffinePartial2D` refines the same objective with Levenberg-Marquardt from the
//! RANSAC model: on this convex quadratic it converges to this very optimum, which we reach
//! exactly in one pass instead. With the scale fixed, the optimum rotation is the same angle
//! (`atan2(b, a)`, the 2D Kabsch solution) and the translation follows from the centroids.

use super::sim2_estimator::{RefitWeighting, ScaleMode};
use crate::correspondence::Correspondence;
use crate::frames::Sim2;
use nalgebra::Vector2;

/// Relative size (squared) below which a spread or a difference vector counts as zero.
const NEGLIGIBLE_SQ: f64 = 1e-20;

/// True when `len_sq` is negligible next to `reference_sq` (both squared lengths).
pub fn negligible(len_sq: f64, reference_sq: f64) -> bool {
    let significant = len_sq > NEGLIGIBLE_SQ * reference_sq.max(1.0);
    !significant
}

/// Weight of one correspondence under `weighting`: non-finite or negative confidences weigh 0.
fn weight(c: &Correspondence, weighting: RefitWeighting) -> f64 {
    match weighting {
        RefitWeighting::Uniform => 1.0,
        RefitWeighting::Confidence if c.confidence.is_finite() => c.confidence.max(0.0),
        RefitWeighting::Confidence => 0.0,
    }
}

/// Weighted centroids of sources and targets and the total weight.
struct Centroids {
    source: Vector2<f64>,
    target: Vector2<f64>,
    total_weight: f64,
}

fn centroids(pairs: &[Correspondence], weighting: RefitWeighting) -> Option<Centroids> {
    let mut source = Vector2::zeros();
    let mut target = Vector2::zeros();
    let mut total_weight = 0.0;
    for c in pairs {
        let w = weight(c, weighting);
        source += c.source.coords * w;
        target += c.target.coords * w;
        total_weight += w;
    }
    let finite = source.iter().chain(target.iter()).all(|v| v.is_finite());
    (finite && total_weight > 0.0).then(|| Centroids {
        source: source / total_weight,
        target: target / total_weight,
        total_weight,
    })
}

/// Weighted second moments of the centred point sets.
struct Moments {
    source_var: f64,
    target_var: f64,
    dot: f64,
    cross: f64,
}

fn moments(pairs: &[Correspondence], weighting: RefitWeighting, mean: &Centroids) -> Moments {
    let mut m = Moments {
        source_var: 0.0,
        target_var: 0.0,
        dot: 0.0,
        cross: 0.0,
    };
    for c in pairs {
        let w = weight(c, weighting);
        let x = c.source.coords - mean.source;
        let y = c.target.coords - mean.target;
        m.source_var += w * x.norm_squared();
        m.target_var += w * y.norm_squared();
        m.dot += w * x.dot(&y);
        m.cross += w * (x.x * y.y - x.y * y.x);
    }
    let n = mean.total_weight;
    m.source_var /= n;
    m.target_var /= n;
    m.dot /= n;
    m.cross /= n;
    m
}

/// The least-squares Sim(2) `target_from_source` of weighted correspondences.
///
/// `None` when fewer than two points carry weight, the sources or the targets all coincide,
/// the rotation is undetermined, or any weighted value is not finite.
pub fn umeyama_sim2(
    pairs: &[Correspondence],
    weighting: RefitWeighting,
    scale_mode: ScaleMode,
) -> Option<Sim2> {
    let mean = centroids(pairs, weighting)?;
    let m = moments(pairs, weighting, &mean);
    if negligible(m.source_var, mean.source.norm_squared())
        || negligible(m.target_var, mean.target.norm_squared())
    {
        return None;
    }
    let correlation = m.dot.hypot(m.cross);
    // Rotation undetermined (targets uncorrelated with sources).
    if negligible(correlation * correlation, m.source_var * m.target_var) {
        return None;
    }
    let scale = match scale_mode {
        ScaleMode::Free => correlation / m.source_var,
        ScaleMode::Fixed { scale } => scale,
    };
    let rotation_rad = m.cross.atan2(m.dot);
    let linear_only = Sim2::new(scale, rotation_rad, Vector2::zeros());
    let translation = mean.target - linear_only.apply_vector(&mean.source);
    let model = Sim2::new(scale, rotation_rad, translation);
    model.is_valid().then_some(model)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frames::sim2::wrap_angle;
    use approx::assert_relative_eq;
    use nalgebra::Point2;

    fn pair(sx: f64, sy: f64, truth: &Sim2, confidence: f64) -> Correspondence {
        let source = Point2::new(sx, sy);
        Correspondence {
            source,
            target: truth.apply(&source),
            confidence,
        }
    }

    #[test]
    fn recovers_exact_transform() {
        let truth = Sim2::new(2.5, -2.0, Vector2::new(30.0, -7.0));
        let pairs: Vec<_> = [(0.0, 0.0), (10.0, 3.0), (-4.0, 8.0), (100.0, 50.0)]
            .iter()
            .map(|&(x, y)| pair(x, y, &truth, 1.0))
            .collect();
        let fit = umeyama_sim2(&pairs, RefitWeighting::Uniform, ScaleMode::Free).unwrap();
        assert_relative_eq!(fit.scale, 2.5, epsilon = 1e-12);
        assert_relative_eq!(wrap_angle(fit.rotation_rad + 2.0), 0.0, epsilon = 1e-12);
        assert_relative_eq!(fit.translation, truth.translation, epsilon = 1e-9);
    }

    #[test]
    fn is_the_linear_least_squares_optimum() {
        // Perturbing the optimum in any parameter must not lower the cost.
        let truth = Sim2::new(0.7, 0.4, Vector2::new(3.0, 1.0));
        let mut pairs: Vec<_> = (0..12)
            .map(|i| pair(f64::from(i) * 7.0, f64::from(i * i % 5) * 9.0, &truth, 1.0))
            .collect();
        for (i, p) in pairs.iter_mut().enumerate() {
            p.target.x += if i % 2 == 0 { 1.5 } else { -0.8 };
            p.target.y += if i % 3 == 0 { -1.1 } else { 0.6 };
        }
        let fit = umeyama_sim2(&pairs, RefitWeighting::Uniform, ScaleMode::Free).unwrap();
        let cost = |m: &Sim2| -> f64 {
            pairs
                .iter()
                .map(|p| (m.apply(&p.source) - p.target).norm_squared())
                .sum()
        };
        let best = cost(&fit);
        for d in [1e-4, -1e-4] {
            let moved = [
                Sim2::new(fit.scale * (1.0 + d), fit.rotation_rad, fit.translation),
                Sim2::new(fit.scale, fit.rotation_rad + d, fit.translation),
                Sim2::new(
                    fit.scale,
                    fit.rotation_rad,
                    fit.translation + Vector2::new(d, 0.0),
                ),
                Sim2::new(
                    fit.scale,
                    fit.rotation_rad,
                    fit.translation + Vector2::new(0.0, d),
                ),
            ];
            for m in &moved {
                assert!(cost(m) > best, "{} <= {best}", cost(m));
            }
        }
    }

    #[test]
    fn confidence_weights_pull_the_fit() {
        let truth = Sim2::new(1.0, 0.0, Vector2::zeros());
        let mut pairs: Vec<_> = (0..10)
            .map(|i| pair(f64::from(i) * 10.0, f64::from(i % 3) * 10.0, &truth, 1.0))
            .collect();
        // A shifted, nearly weightless pair.
        pairs.push(Correspondence {
            source: Point2::new(50.0, 50.0),
            target: Point2::new(80.0, 50.0),
            confidence: 1e-9,
        });
        let weighted = umeyama_sim2(&pairs, RefitWeighting::Confidence, ScaleMode::Free).unwrap();
        let uniform = umeyama_sim2(&pairs, RefitWeighting::Uniform, ScaleMode::Free).unwrap();
        assert!(weighted.translation.norm() < 1e-6);
        assert!(uniform.translation.norm() > 0.5);
    }

    #[test]
    fn fixed_scale_keeps_scale() {
        let truth = Sim2::new(3.0, 1.0, Vector2::new(5.0, 5.0));
        let pairs: Vec<_> = [(0.0, 0.0), (10.0, 0.0), (0.0, 10.0)]
            .iter()
            .map(|&(x, y)| pair(x, y, &truth, 1.0))
            .collect();
        let fit = umeyama_sim2(
            &pairs,
            RefitWeighting::Uniform,
            ScaleMode::Fixed { scale: 3.0 },
        )
        .unwrap();
        assert_eq!(fit.scale, 3.0);
        assert_relative_eq!(fit.rotation_rad, 1.0, epsilon = 1e-12);
        assert_relative_eq!(fit.translation, truth.translation, epsilon = 1e-9);
    }

    #[test]
    fn degenerate_sets_give_none() {
        let truth = Sim2::identity();
        let one = [pair(1.0, 2.0, &truth, 1.0)];
        assert!(umeyama_sim2(&one, RefitWeighting::Uniform, ScaleMode::Free).is_none());
        let coincident = [pair(1.0, 2.0, &truth, 1.0), pair(1.0, 2.0, &truth, 1.0)];
        assert!(umeyama_sim2(&coincident, RefitWeighting::Uniform, ScaleMode::Free).is_none());
        let mut nan = vec![pair(1.0, 2.0, &truth, 1.0), pair(5.0, 2.0, &truth, 1.0)];
        nan[1].target.x = f64::NAN;
        assert!(umeyama_sim2(&nan, RefitWeighting::Uniform, ScaleMode::Free).is_none());
        let weightless = [pair(1.0, 2.0, &truth, 0.0), pair(5.0, 2.0, &truth, 0.0)];
        assert!(umeyama_sim2(&weightless, RefitWeighting::Confidence, ScaleMode::Free).is_none());
        assert!(umeyama_sim2(&[], RefitWeighting::Uniform, ScaleMode::Free).is_none());
        // Collapsing targets: zero scale.
        let collapsed = [
            Correspondence {
                source: Point2::new(0.0, 0.0),
                target: Point2::new(4.0, 4.0),
                confidence: 1.0,
            },
            Correspondence {
                source: Point2::new(9.0, 0.0),
                target: Point2::new(4.0, 4.0),
                confidence: 1.0,
            },
        ];
        assert!(umeyama_sim2(&collapsed, RefitWeighting::Uniform, ScaleMode::Free).is_none());
    }
}
