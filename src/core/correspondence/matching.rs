//! The learned matcher end to end, from feature maps to pixel correspondences (SPEC 1.5).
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
