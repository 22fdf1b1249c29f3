//! Synthetic Sim(2) scenes with known truth, for the tests of this module.

use crate::correspondence::Correspondence;
use crate::frames::Sim2;
use nalgebra::{Point2, Vector2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Side of the square source frame (the density map), in pixels.
pub const FRAME_PX: f64 = 512.0;

/// What to generate.
pub struct SceneSpec {
    /// `target_from_source` ground truth.
    pub truth: Sim2,
    /// Number of correspondences.
    pub count: usize,
    /// Fraction of outliers, in [0, 1].
    pub outlier_ratio: f64,
    /// Standard deviation of the inliers' gaussian target noise, per axis.
    pub noise_px: f64,
}

/// A generated scene.
pub struct Scene {
    /// The correspondences; outliers first.
    pub data: Vec<Correspondence>,
    /// True for the correspondences generated as inliers.
    pub is_inlier: Vec<bool>,
}

fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u: f64 = 1.0 - rng.random::<f64>();
    let v: f64 = rng.random::<f64>();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// Sources uniform in the 512 px frame; inlier targets are the truth plus noise; outlier
/// targets are uniform over the truth-mapped frame's bounding box, widened to >= 512 px.
pub fn scene(spec: &SceneSpec, seed: u64) -> Scene {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let corners = [
        (0.0, 0.0),
        (FRAME_PX, 0.0),
        (0.0, FRAME_PX),
        (FRAME_PX, FRAME_PX),
    ]
    .map(|(x, y)| spec.truth.apply(&Point2::new(x, y)));
    let lo = corners
        .iter()
        .fold(Vector2::repeat(f64::MAX), |a, c| a.inf(&c.coords));
    let hi = corners
        .iter()
        .fold(Vector2::repeat(f64::MIN), |a, c| a.sup(&c.coords));
    let centre = (lo + hi) * 0.5;
    let half = (hi - lo).map(|s| s.max(FRAME_PX)) * 0.5;
    let outliers = (spec.count as f64 * spec.outlier_ratio).round() as usize;
    let mut data = Vec::with_capacity(spec.count);
    let mut is_inlier = Vec::with_capacity(spec.count);
    for i in 0..spec.count {
        let source = Point2::new(
            rng.random::<f64>() * FRAME_PX,
            rng.random::<f64>() * FRAME_PX,
        );
        let inlier = i >= outliers;
        let target = if inlier {
            let noise = Vector2::new(gaussian(&mut rng), gaussian(&mut rng)) * spec.noise_px;
            spec.truth.apply(&source) + noise
        } else {
            let u = Vector2::new(rng.random::<f64>(), rng.random::<f64>()) * 2.0;
            Point2::from(centre + (u - Vector2::repeat(1.0)).component_mul(&half))
        };
        data.push(Correspondence {
            source,
            target,
            confidence: 1.0,
        });
        is_inlier.push(inlier);
    }
    Scene { data, is_inlier }
}

/// RMS distance between the two transforms' images of a 17 x 17 grid over the source frame.
pub fn grid_rms_error(estimate: &Sim2, truth: &Sim2) -> f64 {
    let steps = 16;
    let mut sum_sq = 0.0;
    for i in 0..=steps {
        for j in 0..=steps {
            let p = Point2::new(f64::from(i), f64::from(j)) * (FRAME_PX / f64::from(steps));
            sum_sq += (estimate.apply(&p) - truth.apply(&p)).norm_squared();
        }
    }
    (sum_sq / f64::from((steps + 1) * (steps + 1))).sqrt()
}

/// Recall and precision of an estimated inlier mask against the generated one.
pub fn recall_precision(estimated: &[bool], truth: &[bool]) -> (f64, f64) {
    let both = estimated
        .iter()
        .zip(truth)
        .filter(|(e, t)| **e && **t)
        .count() as f64;
    let true_count = truth.iter().filter(|t| **t).count() as f64;
    let est_count = estimated.iter().filter(|e| **e).count() as f64;
    (both / true_count.max(1.0), both / est_count.max(1.0))
}
