//! The learned matcher end to end, from feature maps to pixel correspondences (method.md §1.5).
//!
//! [`match_density_to_floorplan`] samples the query points with a seeded ChaCha8 stream and
//! calls [`match_queries`], which an outside reference can also drive with its own points.
//! Sources are query pixels of the density map, `(x + 1) / 2 * W` (the rounded normalised
//! coordinate, as the authors use it); targets are soft-argmax positions in the letterboxed
//! floorplan, `prob @ centres * 512`; each carries its confidence (max prob).

use super::CorrespondenceError;
use super::feature_map::FeatureMap;
use super::grid_sample::sample_descriptors;
use super::params::MatchingParams;
use super::sampling::{normalized_to_pixel, sample_query_points};
use super::selection::select_reliable;
use super::similarity::soft_match;
use super::types::Correspondence;
use image::GrayImage;
use nalgebra::Point2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// How many queries survived each stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct MatchCounts {
    /// Draws from the density map (with replacement).
    pub num_draws: usize,
    /// Unique query points matched.
    pub num_queries: usize,
    /// Queries at or above the confidence threshold.
    pub num_confident: usize,
    /// Queries that are mutual nearest neighbours.
    pub num_mutual: usize,
    /// Queries that are both.
    pub num_confident_mutual: usize,
    /// True when the confidence mask alone was used (too few confident mutual matches).
    pub used_confidence_fallback: bool,
    /// Correspondences returned.
    pub num_kept: usize,
}

/// Reliable correspondences and the counts behind them.
#[derive(Debug, Clone, PartialEq)]
pub struct MatchOutput {
    /// Density-map pixel -> letterboxed floorplan pixel, in query order.
    pub correspondences: Vec<Correspondence>,
    /// Survivors at each stage.
    pub counts: MatchCounts,
}

/// Matches a density map (gray, dark = dense) to a floorplan through their feature maps.
///
/// `density_features` is the encoder's grid for the density map, `floorplan_features` the
/// grid for the letterboxed floorplan (`patch_grid x patch_grid`); neither needs to be
/// normalised. Every random draw comes from `ChaCha8Rng::seed_from_u64(seed)`.
pub fn match_density_to_floorplan(
    density: &GrayImage,
    density_features: &FeatureMap,
    floorplan_features: &FeatureMap,
    params: &MatchingParams,
    seed: u64,
) -> Result<MatchOutput, CorrespondenceError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let queries = sample_query_points(density, params, &mut rng)?;
    let mut out = match_queries(
        &queries.points,
        density.dimensions(),
        density_features,
        floorplan_features,
        params,
    )?;
    out.counts.num_draws = queries.num_draws;
    Ok(out)
}

/// Matches given normalised query points of a `(width, height)` density map.
pub fn match_queries(
    queries: &[Point2<f64>],
    density_size: (u32, u32),
    density_features: &FeatureMap,
    floorplan_features: &FeatureMap,
    params: &MatchingParams,
) -> Result<MatchOutput, CorrespondenceError> {
    params.validate()?;
    density_features.validate()?;
    floorplan_features.validate()?;
    check_shapes(density_features, floorplan_features, params)?;
    if queries.is_empty() {
        return Err(CorrespondenceError::NoQueries);
    }
    let descriptors = sample_descriptors(density_features, queries);
    let soft = soft_match(&descriptors, &floorplan_features.l2_normalized(), params)?;
    let selection = select_reliable(&soft, params);
    let (width, height) = density_size;
    let correspondences: Vec<Correspondence> = selection
        .kept
        .iter()
        .filter_map(|&i| {
            let target = soft.target_unit.get(i)?;
            Some(Correspondence {
                source: normalized_to_pixel(queries.get(i)?, width, height),
                target: Point2::from(target.coords * params.floorplan_size_px),
                confidence: f64::from(*soft.confidence.get(i)?),
            })
        })
        .collect();
    let counts = MatchCounts {
        num_draws: queries.len(),
        num_queries: queries.len(),
        num_confident: selection.num_confident,
        num_mutual: selection.num_mutual,
        num_confident_mutual: selection.num_confident_mutual,
        used_confidence_fallback: selection.used_confidence_fallback,
        num_kept: correspondences.len(),
    };
    Ok(MatchOutput {
        correspondences,
        counts,
    })
}

fn check_shapes(
    density: &FeatureMap,
    floorplan: &FeatureMap,
    params: &MatchingParams,
) -> Result<(), CorrespondenceError> {
    if density.channels != floorplan.channels {
        return Err(CorrespondenceError::ChannelMismatch {
            density: density.channels,
            floorplan: floorplan.channels,
        });
    }
    if floorplan.rows != params.patch_grid || floorplan.cols != params.patch_grid {
        return Err(CorrespondenceError::GridMismatch {
            rows: floorplan.rows,
            cols: floorplan.cols,
            expected: params.patch_grid,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frames::Sim2;
    use image::Luma;
    use nalgebra::Vector2;
    use rand::Rng;

    /// Smooth positional features: `phi(u) . phi(v) = g(ux - vx) g(uy - vy)` exactly, with
    /// `g` a truncated Fourier series of a Gaussian of width `SIGMA_PX` (period 2048 px), so
    /// cosine similarity decays smoothly with distance and the soft-argmax can be sub-patch.
    const SIGMA_PX: f64 = 170.0;
    const TERMS: usize = 8;

    fn phi_1d(u: f64) -> Vec<f64> {
        let omega = std::f64::consts::TAU / 2048.0;
        let a: Vec<f64> = (0..TERMS)
            .map(|k| (-(k as f64 * omega * SIGMA_PX).powi(2) / 2.0).exp())
            .collect();
        let total: f64 = a.iter().sum();
        let mut out = vec![(a[0] / total).sqrt()];
        for (k, ak) in a.iter().enumerate().skip(1) {
            let (s, c) = (k as f64 * omega * u).sin_cos();
            out.extend([(ak / total).sqrt() * c, (ak / total).sqrt() * s]);
        }
        out
    }

    fn phi(p: &Point2<f64>) -> Vec<f32> {
        let (fx, fy) = (phi_1d(p.x), phi_1d(p.y));
        fy.iter()
            .flat_map(|b| fx.iter().map(move |a| (a * b) as f32))
            .collect()
    }

    /// A 32 x 32 grid whose cell centres (in 512 px) get `feature(centre)`.
    fn grid_features(mut feature: impl FnMut(&Point2<f64>) -> Vec<f32>) -> FeatureMap {
        let mut data = Vec::new();
        let mut channels = 0;
        for r in 0..32 {
            for c in 0..32 {
                let f = feature(&Point2::new(
                    (c as f64 + 0.5) * 16.0,
                    (r as f64 + 0.5) * 16.0,
                ));
                channels = f.len();
                data.extend(f);
            }
        }
        FeatureMap::new(32, 32, channels, data).unwrap()
    }

    /// Dark lines every 6 px inside [16, 496) x [16, 496): queries stay where bilinear sampling
    /// has four interior taps.
    fn interior_density() -> GrayImage {
        GrayImage::from_fn(512, 512, |x, y| {
            let inside = (16..496).contains(&x) && (16..496).contains(&y);
            Luma([if inside && (x % 6 == 0 || y % 6 == 0) {
                30
            } else {
                255
            }])
        })
    }

    fn params(n: usize) -> MatchingParams {
        MatchingParams {
            num_queries: n,
            ..Default::default()
        }
    }

    #[test]
    fn soft_argmax_recovers_a_known_similarity() {
        // plan_from_density: scale 0.6, 0.5 rad, density centre -> plan centre.
        let centre = Vector2::new(256.0, 256.0);
        let rot = Sim2::new(0.6, 0.5, Vector2::zeros());
        let plan_from_density = Sim2::new(0.6, 0.5, centre - rot.apply_vector(&centre));
        let plan = grid_features(phi);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let density = grid_features(|p| {
            let mut f = phi(&plan_from_density.apply(p));
            f.iter_mut()
                .for_each(|v| *v += 0.002 * (rng.random::<f32>() - 0.5));
            f
        });
        let out =
            match_density_to_floorplan(&interior_density(), &density, &plan, &params(1500), 11)
                .unwrap();
        let c = out.counts;
        assert_eq!(c.num_draws, 1500);
        assert!(c.num_queries > 1000 && c.num_queries <= 1500, "{c:?}");
        assert!(c.num_confident >= c.num_queries / 2 && c.num_confident <= c.num_queries / 2 + 5);
        assert!(
            !c.used_confidence_fallback && c.num_kept == c.num_confident_mutual,
            "{c:?}"
        );
        assert!(c.num_kept >= 30, "{c:?}");
        let mut errors: Vec<f64> = out
            .correspondences
            .iter()
            .map(|m| (m.target - plan_from_density.apply(&m.source)).norm())
            .collect();
        errors.sort_by(f64::total_cmp);
        let median = errors[errors.len() / 2];
        let worst = errors[errors.len() - 1];
        assert!(
            median < 0.5 && worst < 2.0,
            "median {median:.2} px, worst {worst:.2} px"
        );
        for m in &out.correspondences {
            assert!(m.confidence > 0.0 && m.confidence <= 1.0);
            assert!((16.0..496.0).contains(&m.source.x) && (16.0..496.0).contains(&m.source.y));
        }
        // Same seed, same output.
        let again =
            match_density_to_floorplan(&interior_density(), &density, &plan, &params(1500), 11)
                .unwrap();
        assert_eq!(again, out);
    }

    #[test]
    fn random_patch_features_land_on_the_true_patch() {
        // Random unit vectors per floorplan patch; density cell (r, c) carries the feature of
        // plan patch (c, 31 - r) plus noise: a quarter turn that maps cell centres to patch
        // centres. Each query's nearest patch is one of the (up to 4) patches its taps read.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let channels = 48;
        let plan_data: Vec<f32> = (0..1024 * channels)
            .map(|_| rng.random::<f32>() - 0.5)
            .collect();
        let plan = FeatureMap::new(32, 32, channels, plan_data)
            .unwrap()
            .l2_normalized();
        let mut density_data = Vec::new();
        for r in 0..32 {
            for c in 0..32 {
                let cell = plan.cell(c, 31 - r).unwrap();
                density_data.extend(cell.iter().map(|v| v + 0.01 * (rng.random::<f32>() - 0.5)));
            }
        }
        let density = FeatureMap::new(32, 32, channels, density_data).unwrap();
        // Cell (r, c) centre (16c + 8, 16r + 8) -> patch (row c, col 31 - r) centre.
        let plan_from_density =
            Sim2::new(1.0, std::f64::consts::FRAC_PI_2, Vector2::new(512.0, 0.0));
        let out =
            match_density_to_floorplan(&interior_density(), &density, &plan, &params(1000), 4)
                .unwrap();
        assert!(!out.counts.used_confidence_fallback, "{:?}", out.counts);
        for m in &out.correspondences {
            let truth = plan_from_density.apply(&m.source);
            // Within the 2 x 2 cell neighbourhood of the query's bilinear taps (<= 16 px per axis).
            assert!((m.target - truth).abs().max() <= 16.0, "{m:?} vs {truth}");
        }
    }

    #[test]
    fn too_few_mutual_matches_fall_back_to_confidence() {
        // Every density cell carries the same vector: all queries prefer the same patch, so a
        // single query can be mutual (< 10) and the confidence mask alone is kept.
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let channels = 16;
        let plan_data: Vec<f32> = (0..1024 * channels)
            .map(|_| rng.random::<f32>() - 0.5)
            .collect();
        let plan = FeatureMap::new(32, 32, channels, plan_data).unwrap();
        let same = plan.l2_normalized().cell(10, 20).unwrap().to_vec();
        let density = FeatureMap::new(32, 32, channels, same.repeat(1024)).unwrap();
        let out = match_density_to_floorplan(&interior_density(), &density, &plan, &params(400), 1)
            .unwrap();
        let c = out.counts;
        assert_eq!(c.num_mutual, 1, "{c:?}");
        assert!(c.num_confident_mutual <= 1);
        assert!(c.used_confidence_fallback);
        assert_eq!(c.num_kept, c.num_confident);
        assert!(c.num_kept >= c.num_queries / 2);
        // All targets at (or near) patch (10, 20)'s centre (328, 168).
        for m in &out.correspondences {
            assert!((m.target - Point2::new(328.0, 168.0)).norm() < 1.0, "{m:?}");
        }
    }

    #[test]
    fn given_queries_bypass_sampling() {
        let plan = grid_features(phi);
        let q = [Point2::new(0.0, 0.0), Point2::new(-0.5, 0.25)];
        let out = match_queries(&q, (512, 512), &plan, &plan, &MatchingParams::default()).unwrap();
        assert_eq!(out.counts.num_queries, 2);
        // k = 1: only the more confident query is kept (fallback: < 10 mutual).
        assert!(out.counts.used_confidence_fallback);
        assert!(out.counts.num_kept >= 1);
        let m = out.correspondences[0];
        assert!((m.target - m.source).norm() < 2.0, "{m:?}");
    }

    #[test]
    fn shape_errors_are_typed() {
        let plan = grid_features(phi);
        let small = FeatureMap::new(4, 4, plan.channels, vec![0.1; 16 * plan.channels]).unwrap();
        let q = [Point2::new(0.0, 0.0)];
        assert!(matches!(
            match_queries(&q, (512, 512), &plan, &small, &MatchingParams::default()),
            Err(CorrespondenceError::GridMismatch {
                rows: 4,
                cols: 4,
                expected: 32
            })
        ));
        let other = FeatureMap::new(4, 4, 3, vec![0.1; 48]).unwrap();
        assert!(matches!(
            match_queries(&q, (512, 512), &other, &plan, &MatchingParams::default()),
            Err(CorrespondenceError::ChannelMismatch { density: 3, .. })
        ));
        assert_eq!(
            match_queries(&[], (512, 512), &plan, &plan, &MatchingParams::default()),
            Err(CorrespondenceError::NoQueries)
        );
        let white = GrayImage::from_pixel(512, 512, Luma([255]));
        assert_eq!(
            match_density_to_floorplan(&white, &plan, &plan, &MatchingParams::default(), 0),
            Err(CorrespondenceError::NoDensity { min_weight: 20 })
        );
    }
}
