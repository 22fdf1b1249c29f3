//! The Sim(2) estimator on correspondences: 2-point minimal solver, Umeyama refit, and a
//! fixed-scale variant for metric reconstructions with a known plan resolution
//! (method.md §1.6 and 3.3 `alignment.known_scale`; the reference is OpenCV's
//! `estimateAffinePartial2D`).

use super::RansacError;
use super::estimator::Estimator;
use super::umeyama::{negligible, umeyama_sim2};
use crate::correspondence::Correspondence;
use crate::frames::Sim2;
use nalgebra::Vector2;

/// Whether the estimator solves for the scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ScaleMode {
    /// Scale, rotation and translation (4 DoF), as `estimateAffinePartial2D`.
    Free,
    /// Rotation and translation only (3 DoF); the scale is known.
    Fixed {
        /// The known scale (target pixels per source pixel), finite and > 0.
        scale: f64,
    },
}

/// How the least-squares refit weighs the inliers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RefitWeighting {
    /// Every inlier counts the same (OpenCV's refinement).
    #[default]
    Uniform,
    /// Each inlier weighs its matcher confidence (non-finite or negative confidences weigh 0).
    Confidence,
}

/// Estimates `target_from_source` from [`Correspondence`]s; residuals are target pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sim2Estimator {
    scale_mode: ScaleMode,
    weighting: RefitWeighting,
}

impl Default for Sim2Estimator {
    fn default() -> Self {
        Self::free()
    }
}

impl Sim2Estimator {
    /// An estimator of the full similarity (free scale, uniform refit).
    pub fn free() -> Self {
        Self {
            scale_mode: ScaleMode::Free,
            weighting: RefitWeighting::Uniform,
        }
    }

    /// An estimator with the scale fixed to `scale` (uniform refit).
    pub fn fixed_scale(scale: f64) -> Result<Self, RansacError> {
        Self::new(ScaleMode::Fixed { scale }, RefitWeighting::Uniform)
    }

    /// An estimator with the given scale mode and refit weighting; checks a fixed scale.
    pub fn new(scale_mode: ScaleMode, weighting: RefitWeighting) -> Result<Self, RansacError> {
        if let ScaleMode::Fixed { scale } = scale_mode {
            if !(scale.is_finite() && scale > 0.0) {
                return Err(RansacError::InvalidFixedScale { scale });
            }
        }
        Ok(Self {
            scale_mode,
            weighting,
        })
    }

    /// The same estimator with another refit weighting.
    pub fn with_weighting(self, weighting: RefitWeighting) -> Self {
        Self { weighting, ..self }
    }

    /// Whether the scale is solved for.
    pub fn scale_mode(&self) -> ScaleMode {
        self.scale_mode
    }

    /// How the refit weighs inliers.
    pub fn weighting(&self) -> RefitWeighting {
        self.weighting
    }
}

/// The Sim(2) through two correspondences (exact for a free scale; for a fixed scale the
/// rotation aligns the two difference vectors and the midpoints coincide, which is the
/// least-squares solution for two points). `None` if either pair of points coincides or a
/// value is not finite.
pub fn two_point_sim2(
    a: &Correspondence,
    b: &Correspondence,
    scale_mode: ScaleMode,
) -> Option<Sim2> {
    let ds = b.source - a.source;
    let dt = b.target - a.target;
    let source_mid = (a.source.coords + b.source.coords) * 0.5;
    let target_mid = (a.target.coords + b.target.coords) * 0.5;
    if negligible(ds.norm_squared(), source_mid.norm_squared())
        || negligible(dt.norm_squared(), target_mid.norm_squared())
    {
        return None;
    }
    // dt / ds as complex numbers: scale * exp(i * rotation).
    let ds_sq = ds.norm_squared();
    let re = (dt.x * ds.x + dt.y * ds.y) / ds_sq;
    let im = (ds.x * dt.y - ds.y * dt.x) / ds_sq;
    let scale = match scale_mode {
        ScaleMode::Free => re.hypot(im),
        ScaleMode::Fixed { scale } => scale,
    };
    let rotation_rad = im.atan2(re);
    let linear_only = Sim2::new(scale, rotation_rad, Vector2::zeros());
    let model = Sim2::new(
        scale,
        rotation_rad,
        target_mid - linear_only.apply_vector(&source_mid),
    );
    model.is_valid().then_some(model)
}

impl Estimator for Sim2Estimator {
    type Datum = Correspondence;
    type Model = Sim2;

    fn min_sample_size(&self) -> usize {
        2
    }

    fn fit(&self, sample: &[Correspondence]) -> Option<Sim2> {
        match sample {
            [a, b] => two_point_sim2(a, b, self.scale_mode),
            _ => None,
        }
    }

    fn residual(&self, model: &Sim2, datum: &Correspondence) -> f64 {
        (model.apply(&datum.source) - datum.target).norm()
    }

    fn refit(&self, inliers: &[Correspondence]) -> Option<Sim2> {
        umeyama_sim2(inliers, self.weighting, self.scale_mode)
    }

    fn squared_residuals(&self, model: &Sim2, data: &[Correspondence], out: &mut [f64]) {
        let (sin, cos) = model.rotation_rad.sin_cos();
        let (a, b) = (model.scale * cos, model.scale * sin);
        let (tx, ty) = (model.translation.x, model.translation.y);
        for (r, c) in out.iter_mut().zip(data) {
            let dx = a * c.source.x - b * c.source.y + tx - c.target.x;
            let dy = b * c.source.x + a * c.source.y + ty - c.target.y;
            *r = dx * dx + dy * dy;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frames::sim2::wrap_angle;
    use approx::assert_relative_eq;
    use nalgebra::Point2;

    fn through(truth: &Sim2, sx: f64, sy: f64) -> Correspondence {
        let source = Point2::new(sx, sy);
        Correspondence {
            source,
            target: truth.apply(&source),
            confidence: 1.0,
        }
    }

    #[test]
    fn two_points_recover_exact_transform() {
        let truth = Sim2::new(7.3, 2.9, Vector2::new(-120.0, 44.0));
        let (a, b) = (through(&truth, 10.0, 400.0), through(&truth, 300.0, 20.0));
        let fit = Sim2Estimator::free().fit(&[a, b]).unwrap();
        assert_relative_eq!(fit.scale, truth.scale, epsilon = 1e-12);
        assert_relative_eq!(
            wrap_angle(fit.rotation_rad - truth.rotation_rad),
            0.0,
            epsilon = 1e-12
        );
        assert_relative_eq!(fit.translation, truth.translation, epsilon = 1e-9);
    }

    #[test]
    fn fixed_scale_two_points_keep_scale_and_recover_pose() {
        let truth = Sim2::new(0.25, -1.2, Vector2::new(5.0, 9.0));
        let (a, b) = (through(&truth, 0.0, 0.0), through(&truth, 100.0, 50.0));
        let estimator = Sim2Estimator::fixed_scale(0.25).unwrap();
        let fit = estimator.fit(&[a, b]).unwrap();
        assert_eq!(fit.scale, 0.25);
        assert_relative_eq!(fit.rotation_rad, -1.2, epsilon = 1e-12);
        assert_relative_eq!(fit.translation, truth.translation, epsilon = 1e-9);
        // A wrong known scale still aligns directions and midpoints.
        let wrong = Sim2Estimator::fixed_scale(0.5)
            .unwrap()
            .fit(&[a, b])
            .unwrap();
        assert_relative_eq!(wrong.rotation_rad, -1.2, epsilon = 1e-12);
        let mid = Point2::new(50.0, 25.0);
        assert_relative_eq!(wrong.apply(&mid), truth.apply(&mid), epsilon = 1e-9);
    }

    #[test]
    fn residuals_agree_with_apply() {
        let model = Sim2::new(1.7, 0.8, Vector2::new(3.0, -4.0));
        let data: Vec<_> = (0..20)
            .map(|i| Correspondence {
                source: Point2::new(f64::from(i) * 3.0, f64::from(i % 7)),
                target: Point2::new(f64::from(i), -f64::from(i) * 2.0),
                confidence: 1.0,
            })
            .collect();
        let estimator = Sim2Estimator::free();
        let mut out = vec![0.0; data.len()];
        estimator.squared_residuals(&model, &data, &mut out);
        for (c, r_sq) in data.iter().zip(&out) {
            let r = estimator.residual(&model, c);
            assert_relative_eq!(r * r, *r_sq, max_relative = 1e-12);
        }
    }

    #[test]
    fn degenerate_samples_give_none() {
        let truth = Sim2::new(2.0, 0.3, Vector2::new(1.0, 1.0));
        let estimator = Sim2Estimator::free();
        let a = through(&truth, 5.0, 5.0);
        assert!(estimator.fit(&[a]).is_none());
        assert!(estimator.fit(&[]).is_none());
        assert!(estimator.fit(&[a, a, a]).is_none());
        assert!(estimator.fit(&[a, a]).is_none(), "coincident sources");
        let mut collapsed = through(&truth, 50.0, 5.0);
        collapsed.target = a.target;
        assert!(estimator.fit(&[a, collapsed]).is_none(), "zero scale");
        let mut nan = through(&truth, 50.0, 5.0);
        nan.source.y = f64::NAN;
        assert!(estimator.fit(&[a, nan]).is_none());
        let mut inf = through(&truth, 50.0, 5.0);
        inf.target.x = f64::INFINITY;
        assert!(estimator.fit(&[a, inf]).is_none());
        assert!(estimator.residual(&truth, &nan).is_nan());
    }

    #[test]
    fn rejects_invalid_fixed_scale() {
        for scale in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                Sim2Estimator::fixed_scale(scale),
                Err(RansacError::InvalidFixedScale { .. })
            ));
        }
        let weighted = Sim2Estimator::free().with_weighting(RefitWeighting::Confidence);
        assert_eq!(weighted.weighting(), RefitWeighting::Confidence);
        assert_eq!(weighted.scale_mode(), ScaleMode::Free);
    }
}
