//! The RANSAC loop: sample, fit, score, locally optimise, stop adaptively, refine.
//!
//! It follows OpenCV's `RANSACPointSetRegistrator` (used by `estimateAffinePartial2D`, the
//! reference of method.md §1.6) in its sampling, threshold test (`residual <= threshold_px`) and
//! adaptive stopping rule, and departs from it where that buys accuracy:
//!
//! - **Scoring: MSAC** (Torr & Zisserman 2000) instead of a plain inlier count. The score is
//!   `sum over inliers of (1 - (r / t)^2)`, i.e. the truncated quadratic cost
//!   `sum min(r^2, t^2)` rescaled to a soft inlier count. SceneAligner's threshold (20.48 px)
//!   is many times the matcher's noise, so many hypotheses reach the same inlier count while
//!   lying pixels apart; a count breaks those ties by sampling order, MSAC by closeness of fit.
//! - **Local optimisation** (LO-RANSAC, Chum et al. 2003): a new best hypothesis is refined at
//!   once (below) when its inlier ratio would shorten the search, so the adaptive stop reflects
//!   the refined model and later samples must beat the refined score. The gate skips the
//!   chance "bests" of the first samples (a handful of inliers), where refinement is wasted.
//! - **Early bail-out**: scoring a hypothesis stops as soon as it cannot beat the best one.
//!   It is exact (no decision changes) and halves the work on losing samples.
//! - **Refinement**: least-squares refit on the inliers (`Estimator::refit`), re-selection of
//!   the inliers under the refit, repeated until the inlier set no longer changes or
//!   `refine_iterations` rounds ran. OpenCV refits once on the RANSAC inliers. For an unweighted
//!   least-squares refit every round lowers (or keeps) the truncated cost: the refit minimises
//!   the squared residuals of the old inliers, and re-selection can only truncate more.

use super::RansacError;
use super::config::RansacConfig;
use super::estimator::Estimator;
use super::result::RansacResult;
use super::sampler::{Sampler, UniformSampler};

/// Number of iterations needed to draw, with probability `confidence`, at least one sample of
/// `sample_size` inliers when a fraction `inlier_ratio` of the data are inliers:
/// `log(1 - p) / log(1 - w^m)`, rounded, capped at `max_iterations` (OpenCV's
/// `RANSACUpdateNumIters`). Returns 0 when every datum is an inlier.
pub fn adaptive_iterations(
    confidence: f64,
    inlier_ratio: f64,
    sample_size: usize,
    max_iterations: usize,
) -> usize {
    let w = if inlier_ratio.is_finite() {
        inlier_ratio.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let exponent = i32::try_from(sample_size).unwrap_or(i32::MAX);
    let num = (1.0 - confidence).max(f64::MIN_POSITIVE).ln();
    let denom_linear = 1.0 - w.powi(exponent);
    if denom_linear < f64::MIN_POSITIVE {
        return 0;
    }
    let denom = denom_linear.ln();
    // Usize-to-float conversion of an iteration count is exact far beyond any sane value.
    let max_f = max_iterations as f64;
    let shrinking = denom < 0.0;
    if !shrinking || -num >= max_f * -denom {
        return max_iterations;
    }
    // In [0, max_iterations) here, so the cast cannot truncate.
    (num / denom).round().max(0.0) as usize
}

/// Data scored between two bail-out checks of [`Ransac::evaluate`].
const EVALUATION_BLOCK: usize = 512;

/// Lanes of independent accumulators in [`msac_score`]: one running sum would serialise the
/// loop on the floating-point add latency (it cannot be reassociated); eight let it vectorise.
const SCORE_LANES: usize = 8;

/// MSAC score of squared residuals under threshold `threshold_px`.
fn msac_score(residuals_sq: &[f64], threshold_px: f64) -> Score {
    let t_sq = threshold_px * threshold_px;
    let inv_t_sq = 1.0 / t_sq;
    let term = |r_sq: f64| {
        if r_sq <= t_sq {
            1.0 - r_sq * inv_t_sq
        } else {
            0.0
        }
    };
    let mut lanes = [0.0; SCORE_LANES];
    let chunks = residuals_sq.chunks_exact(SCORE_LANES);
    let tail: f64 = chunks.remainder().iter().map(|&r_sq| term(r_sq)).sum();
    for chunk in chunks {
        for (lane, &r_sq) in lanes.iter_mut().zip(chunk) {
            *lane += term(r_sq);
        }
    }
    let count = residuals_sq.iter().filter(|&&r_sq| r_sq <= t_sq).count();
    Score {
        value: lanes.iter().sum::<f64>() + tail,
        count,
    }
}

/// The MSAC score of one hypothesis.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Score {
    /// Soft inlier count `sum (1 - r^2 / t^2)` over inliers.
    value: f64,
    /// Number of inliers (`r <= t`).
    count: usize,
}

/// A scored model with its inlier mask.
#[derive(Debug, Clone)]
struct Hypothesis<M> {
    model: M,
    mask: Vec<bool>,
    score: Score,
    /// Whether [`Ransac::polish`] has refined it.
    polished: bool,
}

/// Reused buffers: one allocation per run, not per hypothesis.
struct Workspace<D> {
    residuals_sq: Vec<f64>,
    sample_indices: Vec<usize>,
    sample: Vec<D>,
    inliers: Vec<D>,
}

/// A validated RANSAC driver.
#[derive(Debug, Clone, PartialEq)]
pub struct Ransac {
    config: RansacConfig,
}

impl Ransac {
    /// A driver for `config`, which must validate.
    pub fn new(config: RansacConfig) -> Result<Self, RansacError> {
        config.validate()?;
        Ok(Self { config })
    }

    /// The configuration.
    pub fn config(&self) -> &RansacConfig {
        &self.config
    }

    /// Runs RANSAC with a [`UniformSampler`] seeded by `config.seed`.
    pub fn run<E: Estimator>(&self, estimator: &E, data: &[E::Datum]) -> RansacResult<E::Model> {
        let mut sampler = UniformSampler::new(self.config.seed);
        self.run_with(estimator, data, &mut sampler)
    }

    /// Runs RANSAC with the given sampler. Degenerate input (fewer data than a minimal
    /// sample, no non-degenerate sample, no model with a minimal sample of inliers) gives a
    /// result without a model.
    pub fn run_with<E: Estimator, S: Sampler>(
        &self,
        estimator: &E,
        data: &[E::Datum],
        sampler: &mut S,
    ) -> RansacResult<E::Model> {
        let n = data.len();
        let m = estimator.min_sample_size();
        if m == 0 || n < m {
            return RansacResult::empty(n, 0);
        }
        let mut ws = Workspace {
            residuals_sq: vec![0.0; n],
            sample_indices: Vec::with_capacity(m),
            sample: Vec::with_capacity(m),
            inliers: Vec::with_capacity(n),
        };
        let mut best: Option<Hypothesis<E::Model>> = None;
        let mut limit = self.config.max_iterations;
        let mut iterations = 0;
        while iterations < limit {
            iterations += 1;
            let Some(candidate) =
                self.try_sample(estimator, data, sampler, &mut ws, best.as_ref(), limit)
            else {
                continue;
            };
            if best
                .as_ref()
                .is_none_or(|b| candidate.score.value > b.score.value)
            {
                // usize -> f64 of a data count is exact for any realistic size.
                let ratio = candidate.score.count as f64 / n as f64;
                let needed = adaptive_iterations(self.config.confidence, ratio, m, limit);
                limit = limit.min(needed);
                best = Some(candidate);
            }
        }
        let Some(mut best) = best else {
            return RansacResult::empty(n, iterations);
        };
        if !best.polished {
            best = self.polish(estimator, data, &mut ws, best);
        }
        RansacResult {
            model: Some(best.model),
            inliers: best.mask,
            iterations,
            score: best.score.value,
        }
    }

    /// Draws one sample, fits and scores it; returns it (locally optimised when configured)
    /// only if it beats `best`.
    fn try_sample<E: Estimator, S: Sampler>(
        &self,
        estimator: &E,
        data: &[E::Datum],
        sampler: &mut S,
        ws: &mut Workspace<E::Datum>,
        best: Option<&Hypothesis<E::Model>>,
        limit: usize,
    ) -> Option<Hypothesis<E::Model>> {
        let m = estimator.min_sample_size();
        if !sampler.sample(data.len(), m, &mut ws.sample_indices) {
            return None;
        }
        ws.sample.clear();
        ws.sample.extend(
            ws.sample_indices
                .iter()
                .filter_map(|&i| data.get(i).cloned()),
        );
        let model = estimator.fit(&ws.sample)?;
        let best_value = best.map(|b| b.score.value);
        let score = self.evaluate(estimator, &model, data, ws, best_value)?;
        if score.count < m || best_value.is_some_and(|b| score.value <= b) {
            return None;
        }
        let candidate = Hypothesis {
            mask: self.mask(&ws.residuals_sq),
            model,
            score,
            polished: false,
        };
        // Local optimisation only for a hypothesis good enough to shorten the search: it
        // skips the many chance "bests" of the first samples, which have a few inliers.
        let ratio = score.count as f64 / data.len() as f64;
        let promising = adaptive_iterations(self.config.confidence, ratio, m, limit) < limit;
        Some(if self.config.local_optimization && promising {
            self.polish(estimator, data, ws, candidate)
        } else {
            candidate
        })
    }

    /// Squared residuals of `model` into the workspace and their MSAC score.
    ///
    /// With `to_beat`, evaluation stops early (`None`) once the score can no longer exceed
    /// it even if every remaining datum were a perfect inlier (each adds at most 1). This
    /// bail-out is exact: it changes no decision, only skips work on losing hypotheses.
    fn evaluate<E: Estimator>(
        &self,
        estimator: &E,
        model: &E::Model,
        data: &[E::Datum],
        ws: &mut Workspace<E::Datum>,
        to_beat: Option<f64>,
    ) -> Option<Score> {
        let mut total = Score {
            value: 0.0,
            count: 0,
        };
        let mut remaining = data.len();
        let blocks = data
            .chunks(EVALUATION_BLOCK)
            .zip(ws.residuals_sq.chunks_mut(EVALUATION_BLOCK));
        for (block, residuals_sq) in blocks {
            estimator.squared_residuals(model, block, residuals_sq);
            let score = msac_score(residuals_sq, self.config.threshold_px);
            total.value += score.value;
            total.count += score.count;
            remaining -= block.len();
            // usize -> f64 of a data count is exact for any realistic size.
            if to_beat.is_some_and(|b| total.value + remaining as f64 <= b) {
                return None;
            }
        }
        Some(total)
    }

    /// Inlier mask of the residuals in the workspace.
    fn mask(&self, residuals_sq: &[f64]) -> Vec<bool> {
        let t_sq = self.config.threshold_px * self.config.threshold_px;
        residuals_sq.iter().map(|&r_sq| r_sq <= t_sq).collect()
    }

    /// Refit on the inliers and re-select them, until the set is stable or the round limit.
    /// A refit that fails or keeps fewer than a minimal sample of inliers ends the rounds
    /// and the last good hypothesis stands.
    fn polish<E: Estimator>(
        &self,
        estimator: &E,
        data: &[E::Datum],
        ws: &mut Workspace<E::Datum>,
        mut current: Hypothesis<E::Model>,
    ) -> Hypothesis<E::Model> {
        current.polished = true;
        let m = estimator.min_sample_size();
        for _ in 0..self.config.refine_iterations {
            ws.inliers.clear();
            ws.inliers.extend(
                data.iter()
                    .zip(&current.mask)
                    .filter(|(_, inlier)| **inlier)
                    .map(|(d, _)| d.clone()),
            );
            let Some(model) = estimator.refit(&ws.inliers) else {
                break;
            };
            let Some(score) = self.evaluate(estimator, &model, data, ws, None) else {
                break;
            };
            if score.count < m {
                break;
            }
            let mask = self.mask(&ws.residuals_sq);
            let stable = mask == current.mask;
            current = Hypothesis {
                model,
                mask,
                score,
                polished: true,
            };
            if stable {
                break;
            }
        }
        current
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::correspondence::Correspondence;
    use crate::frames::Sim2;
    use crate::ransac::sim2_estimator::{RefitWeighting, Sim2Estimator};
    use crate::ransac::synthetic::{SceneSpec, grid_rms_error, recall_precision, scene};
    use nalgebra::{Point2, Vector2};
    use proptest::prelude::*;

    fn default_ransac() -> Ransac {
        Ransac::new(RansacConfig::default()).unwrap()
    }

    #[test]
    fn adaptive_iterations_matches_formula() {
        // log(0.01) / log(1 - 0.25) = 16.008
        assert_eq!(adaptive_iterations(0.99, 0.5, 2, 2000), 16);
        // log(0.01) / log(1 - 0.09) = 48.8
        assert_eq!(adaptive_iterations(0.99, 0.3, 2, 2000), 49);
        assert_eq!(adaptive_iterations(0.99, 1.0, 2, 2000), 0);
        assert_eq!(adaptive_iterations(0.99, 0.0, 2, 2000), 2000);
        assert_eq!(adaptive_iterations(0.99, 0.01, 2, 2000), 2000);
        assert_eq!(adaptive_iterations(0.99, f64::NAN, 2, 2000), 2000);
    }

    #[test]
    fn finds_truth_among_outliers_with_high_recall_and_precision() {
        let spec = SceneSpec {
            truth: Sim2::new(1.8, 2.1, Vector2::new(-300.0, 700.0)),
            count: 400,
            outlier_ratio: 0.6,
            noise_px: 2.0,
        };
        let s = scene(&spec, 5);
        let result = default_ransac().run(&Sim2Estimator::free(), &s.data);
        let model = result.model.unwrap();
        assert!((model.scale / 1.8 - 1.0).abs() < 0.01, "{model:?}");
        assert!(grid_rms_error(&model, &spec.truth) < 1.0, "{model:?}");
        let (recall, precision) = recall_precision(&result.inliers, &s.is_inlier);
        assert!(recall >= 0.99 && precision >= 0.98, "{recall} {precision}");
        assert_eq!(result.inliers.len(), 400);
        assert!(result.iterations >= 1 && result.iterations <= 2000);
        assert!(result.score > 0.0 && result.score <= result.inlier_count() as f64);
    }

    #[test]
    fn exact_data_give_exact_model_and_stop_at_once() {
        let spec = SceneSpec {
            truth: Sim2::new(0.37, -0.9, Vector2::new(10.0, 20.0)),
            count: 50,
            outlier_ratio: 0.0,
            noise_px: 0.0,
        };
        let s = scene(&spec, 1);
        let result = default_ransac().run(&Sim2Estimator::free(), &s.data);
        let model = result.model.unwrap();
        assert!(grid_rms_error(&model, &spec.truth) < 1e-9);
        assert_eq!(result.inlier_count(), 50);
        assert_eq!(result.iterations, 1);
        assert!((result.score - 50.0).abs() < 1e-9);
    }

    #[test]
    fn fixed_scale_recovers_pose_and_keeps_scale() {
        let spec = SceneSpec {
            truth: Sim2::new(4.0, 0.5, Vector2::new(100.0, -50.0)),
            count: 300,
            outlier_ratio: 0.5,
            noise_px: 3.0,
        };
        let s = scene(&spec, 9);
        let estimator = Sim2Estimator::fixed_scale(4.0).unwrap();
        let result = default_ransac().run(&estimator, &s.data);
        let model = result.model.unwrap();
        assert_eq!(model.scale, 4.0);
        assert!(grid_rms_error(&model, &spec.truth) < 1.0, "{model:?}");
        let (recall, precision) = recall_precision(&result.inliers, &s.is_inlier);
        assert!(recall >= 0.99 && precision >= 0.98, "{recall} {precision}");
    }

    #[test]
    fn degenerate_inputs_give_no_model() {
        let ransac = default_ransac();
        let estimator = Sim2Estimator::free();
        let p = |x: f64, y: f64| Correspondence {
            source: Point2::new(x, y),
            target: Point2::new(y, x),
            confidence: 1.0,
        };
        let empty = ransac.run(&estimator, &[]);
        assert!(empty.model.is_none() && empty.iterations == 0);
        assert!(ransac.run(&estimator, &[p(1.0, 2.0)]).model.is_none());
        let coincident = ransac.run(&estimator, &[p(1.0, 2.0), p(1.0, 2.0)]);
        assert!(coincident.model.is_none());
        assert_eq!(coincident.inliers, vec![false, false]);
        let nan = vec![p(f64::NAN, 2.0); 10];
        assert!(ransac.run(&estimator, &nan).model.is_none());
        let fixed = Sim2Estimator::fixed_scale(2.0).unwrap();
        assert!(ransac.run(&fixed, &[p(3.0, 3.0); 5]).model.is_none());
    }

    #[test]
    fn collinear_sources_are_fine_for_sim2() {
        let truth = Sim2::new(2.0, 1.0, Vector2::new(5.0, 5.0));
        let data: Vec<_> = (0..20)
            .map(|i| {
                let source = Point2::new(f64::from(i) * 10.0, f64::from(i) * 5.0);
                Correspondence {
                    source,
                    target: truth.apply(&source),
                    confidence: 1.0,
                }
            })
            .collect();
        let result = default_ransac().run(&Sim2Estimator::free(), &data);
        assert!(grid_rms_error(&result.model.unwrap(), &truth) < 1e-9);
    }

    #[test]
    fn nan_rows_are_never_inliers() {
        let spec = SceneSpec {
            truth: Sim2::new(1.0, 0.2, Vector2::new(3.0, 4.0)),
            count: 60,
            outlier_ratio: 0.2,
            noise_px: 1.0,
        };
        let mut s = scene(&spec, 4);
        s.data[0].target.x = f64::NAN;
        s.data[1].source.y = f64::INFINITY;
        let result = default_ransac().run(&Sim2Estimator::free(), &s.data);
        assert!(result.model.unwrap().is_valid());
        assert!(!result.inliers[0] && !result.inliers[1]);
    }

    #[test]
    fn same_seed_same_result_and_seeds_matter() {
        let spec = SceneSpec {
            truth: Sim2::new(0.5, -2.5, Vector2::new(40.0, 40.0)),
            count: 500,
            outlier_ratio: 0.7,
            noise_px: 2.0,
        };
        let s = scene(&spec, 21);
        let run = |seed, refine_iterations| {
            let config = RansacConfig {
                seed,
                refine_iterations,
                ..RansacConfig::default()
            };
            Ransac::new(config)
                .unwrap()
                .run(&Sim2Estimator::free(), &s.data)
        };
        assert_eq!(run(3, 10), run(3, 10));
        // Unrefined minimal-sample models reveal the sample drawn.
        let differ = (4..10).any(|seed| run(seed, 0).model != run(3, 0).model);
        assert!(differ, "the seed must drive the sampler");
    }

    #[test]
    fn refinement_improves_score_and_accuracy() {
        let spec = SceneSpec {
            truth: Sim2::new(1.2, 0.7, Vector2::new(-20.0, 60.0)),
            count: 600,
            outlier_ratio: 0.5,
            noise_px: 4.0,
        };
        let mut refined_wins = 0;
        for seed in 0..10 {
            let s = scene(&spec, seed);
            let run = |refine_iterations, local_optimization| {
                let config = RansacConfig {
                    refine_iterations,
                    local_optimization,
                    seed,
                    ..RansacConfig::default()
                };
                Ransac::new(config)
                    .unwrap()
                    .run(&Sim2Estimator::free(), &s.data)
            };
            let raw = run(0, false);
            let refined = run(10, false);
            // Same samples, then monotone refinement.
            assert!(
                refined.score >= raw.score - 1e-9,
                "{} < {}",
                refined.score,
                raw.score
            );
            let raw_err = grid_rms_error(&raw.model.unwrap(), &spec.truth);
            let refined_err = grid_rms_error(&refined.model.unwrap(), &spec.truth);
            refined_wins += usize::from(refined_err < raw_err);
        }
        assert!(refined_wins >= 9, "refinement won {refined_wins} of 10");
    }

    #[test]
    fn confidence_weighting_downweights_noisy_matches() {
        let spec = SceneSpec {
            truth: Sim2::new(1.0, 0.3, Vector2::new(5.0, 5.0)),
            count: 400,
            outlier_ratio: 0.0,
            noise_px: 0.5,
        };
        let mut s = scene(&spec, 8);
        // Every other match gets 12 px of extra error and a low confidence.
        for (i, c) in s.data.iter_mut().enumerate().filter(|(i, _)| i % 2 == 0) {
            let angle = i as f64;
            c.target += Vector2::new(angle.cos(), angle.sin()) * 12.0;
            c.confidence = 0.01;
        }
        let ransac = default_ransac();
        let uniform = ransac.run(&Sim2Estimator::free(), &s.data);
        let weighted_estimator = Sim2Estimator::free().with_weighting(RefitWeighting::Confidence);
        let weighted = ransac.run(&weighted_estimator, &s.data);
        let uniform_err = grid_rms_error(&uniform.model.unwrap(), &spec.truth);
        let weighted_err = grid_rms_error(&weighted.model.unwrap(), &spec.truth);
        assert!(
            weighted_err < 0.5 * uniform_err,
            "{weighted_err} vs {uniform_err}"
        );
    }

    /// A 1-D location model: the driver is generic, and the default `squared_residuals` works.
    struct Location;

    impl Estimator for Location {
        type Datum = f64;
        type Model = f64;
        fn min_sample_size(&self) -> usize {
            1
        }
        fn fit(&self, sample: &[f64]) -> Option<f64> {
            sample.first().copied().filter(|x| x.is_finite())
        }
        fn residual(&self, model: &f64, datum: &f64) -> f64 {
            (datum - model).abs()
        }
        fn refit(&self, inliers: &[f64]) -> Option<f64> {
            (!inliers.is_empty()).then(|| inliers.iter().sum::<f64>() / inliers.len() as f64)
        }
    }

    #[test]
    fn driver_is_generic_over_estimators() {
        let mut data: Vec<f64> = (0..40).map(|i| 100.0 + f64::from(i % 5) - 2.0).collect();
        data.extend((0..30).map(|i| f64::from(i) * 1000.0));
        let config = RansacConfig {
            threshold_px: 5.0,
            ..RansacConfig::default()
        };
        let result = Ransac::new(config).unwrap().run(&Location, &data);
        assert!((result.model.unwrap() - 100.0).abs() < 1e-12);
        assert_eq!(result.inlier_count(), 40);
    }

    /// Replays fixed samples, to drive the loop deterministically.
    struct Scripted(Vec<[usize; 2]>);

    impl Sampler for Scripted {
        fn sample(&mut self, _n: usize, _k: usize, out: &mut Vec<usize>) -> bool {
            out.clear();
            match self.0.pop() {
                Some(pair) => {
                    out.extend(pair);
                    true
                }
                None => false,
            }
        }
    }

    #[test]
    fn custom_sampler_and_degenerate_samples() {
        let spec = SceneSpec {
            truth: Sim2::new(2.0, 1.0, Vector2::new(0.0, 0.0)),
            count: 100,
            outlier_ratio: 0.5,
            noise_px: 0.0,
        };
        let mut s = scene(&spec, 2);
        s.data[99] = s.data[98];
        // Popped last first: a duplicate (degenerate), then two inliers.
        let mut sampler = Scripted(vec![[60, 70], [98, 99]]);
        let result = default_ransac().run_with(&Sim2Estimator::free(), &s.data, &mut sampler);
        assert!(grid_rms_error(&result.model.unwrap(), &spec.truth) < 1e-9);
        assert_eq!(result.inliers[..50], [false; 50]);
        assert_eq!(result.inlier_count(), 50);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        #[test]
        fn any_similarity_is_recovered(
            log_scale in (0.1f64).ln()..(10.0f64).ln(),
            rotation in -std::f64::consts::PI..std::f64::consts::PI,
            seed in 0u64..1000,
        ) {
            let spec = SceneSpec {
                truth: Sim2::new(log_scale.exp(), rotation, Vector2::new(256.0, 256.0)),
                count: 200,
                outlier_ratio: 0.4,
                noise_px: 2.0,
            };
            let s = scene(&spec, seed);
            let result = default_ransac().run(&Sim2Estimator::free(), &s.data);
            let model = result.model.ok_or_else(|| TestCaseError::fail("no model"))?;
            prop_assert!(grid_rms_error(&model, &spec.truth) < 2.0, "{:?}", model);
        }
    }
}
