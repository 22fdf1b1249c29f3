//! Local refinement: coarse-to-fine pattern search of the fit over the pyramid.
//!
//! A coarse candidate is good to about one coarse pixel and the rotation step. Its pose is
//! refined level by level, from the level it was found at down to the finest, by maximizing the
//! mean score-map value of the density mass (the same objective as the coarse search, with
//! bilinear interpolation) with a compass / pattern search over translation, rotation and (for an
//! unknown scale) log-scale (Hooke & Jeeves 1961; Kolda, Lewis & Torczon 2003): try +/- one
//! step per coordinate, keep improvements, halve the steps when none helps. Steps start at two
//! level pixels of motion at the footprint's radius, so each level's basin (sigma of about
//! 1.5 level px) contains the previous level's error. A deterministic stride subset of the
//! points keeps each evaluation cheap.

use super::density_points::WallPoint;
use super::plan_features::WallLevel;
use super::search::Candidate;
use fpl_core::frames::Sim2;
use nalgebra::{Point2, Vector2};

/// Points used per evaluation during refinement (at most).
const REFINE_POINTS: usize = 800;

/// The most a level may change the scale (ratio); more would let the search shrink the density
/// map onto a single wall, a degenerate perfect fit.
const MAX_SCALE_CHANGE: f64 = 1.15;

/// Pattern-search iterations per level (at most).
const MAX_ITERATIONS: usize = 40;

/// A level's score map, ready for bilinear sampling.
#[derive(Debug, Clone)]
pub struct ScoreMap {
    width: usize,
    height: usize,
    original_per_level: f64,
    values: Vec<f32>,
    outside: f32,
}

impl ScoreMap {
    /// The score map of `level`.
    pub fn new(level: &WallLevel, sigma_px: f64, exterior_penalty: f64) -> Self {
        Self {
            width: level.width,
            height: level.height,
            original_per_level: level.original_per_level,
            values: level.score_map(sigma_px, exterior_penalty),
            outside: -exterior_penalty as f32,
        }
    }

    /// Bilinear value at an original-plan-px position.
    pub fn at_original(&self, p: &Point2<f64>) -> f64 {
        let x = p.x / self.original_per_level - 0.5;
        let y = p.y / self.original_per_level - 0.5;
        let (c0, r0) = (x.floor(), y.floor());
        let (fx, fy) = (x - c0, y - r0);
        let get = |c: f64, r: f64| -> f64 {
            if c < 0.0 || r < 0.0 || c >= self.width as f64 || r >= self.height as f64 {
                return f64::from(self.outside);
            }
            f64::from(
                self.values
                    .get(r as usize * self.width + c as usize)
                    .copied()
                    .unwrap_or(self.outside),
            )
        };
        let top = get(c0, r0) * (1.0 - fx) + get(c0 + 1.0, r0) * fx;
        let bottom = get(c0, r0 + 1.0) * (1.0 - fx) + get(c0 + 1.0, r0 + 1.0) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// Mean value of the points' weight under `pose` (density px -> original px).
    pub fn fit(&self, pose: &Sim2, points: &[WallPoint]) -> f64 {
        let (mut sum, mut total) = (0.0, 0.0);
        for p in points {
            sum += p.weight * self.at_original(&pose.apply(&p.position));
            total += p.weight;
        }
        if total > 0.0 { sum / total } else { f64::MIN }
    }
}

/// A deterministic subset of at most `n` points (every k-th).
pub fn stride_subset(points: &[WallPoint], n: usize) -> Vec<WallPoint> {
    let k = points.len().div_ceil(n.max(1)).max(1);
    points.iter().step_by(k).copied().collect()
}

/// Refines `start` on `maps` (coarsest first); `fixed_scale` keeps the scale.
/// `pivot` is the density points' centroid, `radius_density_px` their spread.
pub fn refine(
    start: &Candidate,
    maps: &[&ScoreMap],
    points: &[WallPoint],
    pivot: &Point2<f64>,
    radius_density_px: f64,
    fixed_scale: bool,
) -> Candidate {
    let subset = stride_subset(points, REFINE_POINTS);
    let mut pose = start.plan_from_density;
    let mut fit = f64::MIN;
    for map in maps {
        (pose, fit) = pattern_search(map, pose, &subset, pivot, radius_density_px, fixed_scale);
    }
    Candidate {
        plan_from_density: pose,
        fit,
        level: start.level,
    }
}

/// Compass search on one level.
fn pattern_search(
    map: &ScoreMap,
    start: Sim2,
    points: &[WallPoint],
    pivot: &Point2<f64>,
    radius: f64,
    fixed_scale: bool,
) -> (Sim2, f64) {
    let unit_t = map.original_per_level;
    let radius_orig = (radius * start.scale).max(unit_t);
    let mut steps = [
        2.0 * unit_t,
        2.0 * unit_t,
        2.0 * unit_t / radius_orig,
        2.0 * unit_t / radius_orig,
    ];
    let floors = steps.map(|s| s / 16.0);
    let mut pose = start;
    let mut best = map.fit(&pose, points);
    for _ in 0..MAX_ITERATIONS {
        let mut improved = false;
        for (axis, step) in steps.iter().enumerate() {
            if axis == 3 && fixed_scale {
                continue;
            }
            for sign in [1.0, -1.0] {
                let trial = moved(&pose, axis, sign * step, pivot);
                let ratio = trial.scale / start.scale;
                if !(1.0 / MAX_SCALE_CHANGE..=MAX_SCALE_CHANGE).contains(&ratio) {
                    continue;
                }
                let f = map.fit(&trial, points);
                if f > best {
                    (pose, best, improved) = (trial, f, true);
                    break;
                }
            }
        }
        if !improved {
            for s in &mut steps {
                *s /= 2.0;
            }
            if steps.iter().zip(&floors).all(|(s, f)| s < f) {
                break;
            }
        }
    }
    (pose, best)
}

/// `pose` moved along one axis: 0/1 translation (original px), 2 rotation (rad), 3 log scale.
/// Rotation and scale turn about the mapped `pivot` so they do not shift it.
fn moved(pose: &Sim2, axis: usize, delta: f64, pivot: &Point2<f64>) -> Sim2 {
    let mut p = *pose;
    match axis {
        0 => p.translation.x += delta,
        1 => p.translation.y += delta,
        2 => p.rotation_rad += delta,
        _ => p.scale *= delta.exp(),
    }
    if axis >= 2 {
        let before = pose.apply(pivot);
        let after = p.apply(pivot);
        p.translation += Vector2::new(before.x - after.x, before.y - after.y);
    }
    p
}
