//! The model-specific half of RANSAC (COLMAP's `Estimator` concept, kornia-rs `ransac/`).

/// Fits, scores and refits one kind of model from data.
///
/// Implementations must not panic on any input: a degenerate sample or inlier set (too few,
/// coincident or non-finite data) gives `None`.
pub trait Estimator {
    /// One observation (e.g. a correspondence).
    type Datum: Clone;
    /// The estimated model.
    type Model: Clone;

    /// Number of data in a minimal sample.
    fn min_sample_size(&self) -> usize;

    /// Fits a model to a minimal sample; `None` when the sample is degenerate.
    fn fit(&self, sample: &[Self::Datum]) -> Option<Self::Model>;

    /// Residual of one datum under a model, in the units of the inlier threshold.
    /// Non-finite data give a non-finite residual (never an inlier).
    fn residual(&self, model: &Self::Model, datum: &Self::Datum) -> f64;

    /// Least-squares fit to an inlier set (weighted as the estimator is configured);
    /// `None` when the set is degenerate.
    fn refit(&self, inliers: &[Self::Datum]) -> Option<Self::Model>;

    /// Squared residuals of all data, written to `out` (same length as `data`).
    ///
    /// The driver calls this once per hypothesis; override it to hoist per-model work
    /// (e.g. trigonometry) out of the loop.
    fn squared_residuals(&self, model: &Self::Model, data: &[Self::Datum], out: &mut [f64]) {
        for (r, datum) in out.iter_mut().zip(data) {
            let e = self.residual(model, datum);
            *r = e * e;
        }
    }
}
