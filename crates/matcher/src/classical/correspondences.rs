//! Correspondences under the refined pose: density wall pixels -> their nearest plan wall pixel.
//!
//! The downstream Sim(2) RANSAC (method.md §1.6) and its inlier statistics need matches, not a pose.
//! Density pixels are drawn in proportion to their darkness (the method.md §1.5 query sampler,
//! [`DarknessSampler`]), mapped to the plan by the refined pose, and paired with the nearest wall
//! pixel of the finest level within [`SEARCH_RADIUS_PX`] (an ICP-style closest-point pairing,
//! Besl & McKay 1992). The target is that pixel's centre in ORIGINAL plan pixels; pixels with no
//! wall nearby give no correspondence. RANSAC then recovers about the same Sim(2), and its
//! inliers are the density mass that lies on drawn walls.

use super::plan_features::WallLevel;
use fpl_core::correspondence::{Correspondence, DarknessSampler};
use fpl_core::density::DensityMap;
use fpl_core::frames::Sim2;
use nalgebra::Point2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Search radius for the nearest wall pixel, finest-level px.
pub const SEARCH_RADIUS_PX: i64 = 5;

/// `n` correspondences of `density` under `plan_from_density` (density px -> original px).
pub fn correspondences(
    density: &DensityMap,
    level: &WallLevel,
    plan_from_density: &Sim2,
    n: usize,
    min_weight: u8,
    seed: u64,
) -> Vec<Correspondence> {
    let size = density.size_px as usize;
    let Some(sampler) = DarknessSampler::new(&density.pixels, size, min_weight) else {
        return Vec::new();
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(n);
    // Speckle far from any wall gives nothing: draw up to 4 n pixels for n correspondences.
    for _ in 0..4 * n {
        if out.len() >= n {
            break;
        }
        let (col, row) = sampler.draw(&mut rng);
        let source = Point2::new(col as f64 + 0.5, row as f64 + 0.5);
        let mapped = plan_from_density.apply(&source);
        if let Some((target, d2)) = nearest_wall(level, &mapped) {
            let r = SEARCH_RADIUS_PX as f64;
            out.push(Correspondence {
                source,
                target,
                confidence: (-d2 / (0.5 * r * r)).exp(),
            });
        }
    }
    out
}

/// The nearest wall pixel centre (original px) to `p` (original px) and its squared distance
/// in level px.
fn nearest_wall(level: &WallLevel, p: &Point2<f64>) -> Option<(Point2<f64>, f64)> {
    let f = level.original_per_level;
    let (x, y) = (p.x / f, p.y / f);
    if !(x.is_finite() && y.is_finite()) {
        return None;
    }
    let (c0, r0) = (x.floor() as i64, y.floor() as i64);
    let mut best: Option<(i64, i64, f64)> = None;
    for r in r0 - SEARCH_RADIUS_PX..=r0 + SEARCH_RADIUS_PX {
        for c in c0 - SEARCH_RADIUS_PX..=c0 + SEARCH_RADIUS_PX {
            if r < 0 || c < 0 || r >= level.height as i64 || c >= level.width as i64 {
                continue;
            }
            if !level
                .wall
                .get(r as usize * level.width + c as usize)
                .copied()
                .unwrap_or(false)
            {
                continue;
            }
            let d2 = (c as f64 + 0.5 - x).powi(2) + (r as f64 + 0.5 - y).powi(2);
            if best.is_none_or(|b| d2 < b.2) {
                best = Some((c, r, d2));
            }
        }
    }
    let (c, r, d2) = best?;
    let limit = (SEARCH_RADIUS_PX as f64).powi(2);
    (d2 <= limit).then(|| (Point2::new((c as f64 + 0.5) * f, (r as f64 + 0.5) * f), d2))
}
