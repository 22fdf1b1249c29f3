//! Free-space consistency: the space a camera saw through must not hold a drawn wall.
//!
//! The fit of [`super::corrected_fit`] only asks that the density map's walls lie on drawn
//! walls. A room seen from inside fits as well turned by 180 degrees, and a corridor fits a
//! row of rooms turned by 90 degrees, yet in those wrong alignments drawn walls cross the floor
//! the cameras looked across. Depth sensors carve free space (the ray from the camera to each
//! surface point is empty: Elfes 1989's occupancy grids; the free-space term of F3Loc and
//! LASER's ray features on floorplans), so when the views' positions are known, every
//! hypothesis is also charged for the drawn walls it puts on that carved space.
//!
//! Carving happens once per chunk in density pixels: each sampled wall point is joined to the
//! nearest view; the ray is kept only if the density map itself is empty along it (a wall in
//! between means the point was seen from elsewhere), and points along its inner part become
//! free-space samples, together with the view positions. The violation of a pose is the mean
//! wall proximity (a narrow score map with no exterior penalty) at the mapped samples.

use super::density_points::WallPoint;
use super::refine::{ScoreMap, stride_subset};
use fpl_core::frames::Sim2;
use nalgebra::Point2;

/// Wall points whose rays are carved (at most).
const RAYS: usize = 1500;
/// Free-space samples kept (at most).
const MAX_SAMPLES: usize = 4000;
/// Spacing of the samples along a ray, density px.
const SAMPLE_SPACING_PX: f64 = 4.0;
/// The ray stops this far before the surface point (density px): the wall's own thickness
/// and the map's blur.
const SURFACE_MARGIN_PX: f64 = 6.0;
/// Rays shorter than this carve nothing, density px.
const MIN_RAY_PX: f64 = 10.0;

/// Free-space samples of one chunk, in density px.
#[derive(Debug, Clone, Default)]
pub struct FreeSpace {
    /// The samples.
    pub samples: Vec<Point2<f64>>,
}

impl FreeSpace {
    /// Carves the rays from `views` to the wall `points` through the density `pixels`
    /// (row-major `size x size`, dark = dense); empty without views.
    pub fn carve(
        pixels: &[u8],
        size: usize,
        views: &[Point2<f64>],
        points: &[WallPoint],
        min_weight: u8,
    ) -> Self {
        if views.is_empty() {
            return Self::default();
        }
        let mut samples: Vec<Point2<f64>> = views.to_vec();
        for p in stride_subset(points, RAYS) {
            let Some(view) = nearest(views, &p.position) else {
                continue;
            };
            let ray = p.position - view;
            let length = ray.norm();
            if length < MIN_RAY_PX {
                continue;
            }
            let inner = length - SURFACE_MARGIN_PX;
            let dir = ray / length;
            let clear = (1..)
                .map(f64::from)
                .take_while(|&t| t < inner)
                .all(|t| darkness(pixels, size, &(view + dir * t)) < min_weight);
            if !clear {
                continue;
            }
            let n = (inner / SAMPLE_SPACING_PX).floor() as usize;
            samples.extend((1..=n).map(|i| view + dir * (i as f64 * SAMPLE_SPACING_PX)));
        }
        let k = samples.len().div_ceil(MAX_SAMPLES).max(1);
        Self {
            samples: samples.into_iter().step_by(k).collect(),
        }
    }

    /// Whether there is anything to check.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Mean wall proximity of the samples under `pose` (0 = all free, 1 = all on walls).
    pub fn violation(&self, map: &ScoreMap, pose: &Sim2) -> f64 {
        if self.samples.is_empty() {
            return 0.0;
        }
        let sum: f64 = self
            .samples
            .iter()
            .map(|s| map.at_original(&pose.apply(s)).max(0.0))
            .sum();
        sum / self.samples.len() as f64
    }
}

/// The view nearest to `p`.
fn nearest(views: &[Point2<f64>], p: &Point2<f64>) -> Option<Point2<f64>> {
    views
        .iter()
        .min_by(|a, b| (*a - p).norm_squared().total_cmp(&(*b - p).norm_squared()))
        .copied()
}

/// `255 - gray` of the pixel holding `p` (0 outside the map).
fn darkness(pixels: &[u8], size: usize, p: &Point2<f64>) -> u8 {
    if p.x < 0.0 || p.y < 0.0 {
        return 0;
    }
    let (c, r) = (p.x as usize, p.y as usize);
    if c >= size || r >= size {
        return 0;
    }
    pixels.get(r * size + c).map_or(0, |&g| 255 - g)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 64 px map with one dark vertical wall at column 40.
    fn wall_map() -> (Vec<u8>, Vec<WallPoint>) {
        let size = 64;
        let mut pixels = vec![255u8; size * size];
        let mut points = Vec::new();
        for r in 10..54 {
            pixels[r * size + 40] = 0;
            points.push(WallPoint {
                position: Point2::new(40.5, r as f64 + 0.5),
                weight: 1.0,
            });
        }
        (pixels, points)
    }

    #[test]
    fn carves_between_the_view_and_the_wall_only() {
        let (pixels, points) = wall_map();
        let view = Point2::new(10.0, 32.0);
        let free = FreeSpace::carve(&pixels, 64, &[view], &points, 20);
        assert!(free.samples.len() > 20);
        assert!(
            free.samples.iter().all(|s| s.x >= 10.0 && s.x < 40.5 - 2.0),
            "samples lie between the view and the wall, short of it"
        );
        assert!(FreeSpace::carve(&pixels, 64, &[], &points, 20).is_empty());
    }

    #[test]
    fn rays_through_another_wall_are_not_carved() {
        let (mut pixels, points) = wall_map();
        for r in 0..64 {
            pixels[r * 64 + 25] = 0; // a wall between the view and the points
        }
        let free = FreeSpace::carve(&pixels, 64, &[Point2::new(10.0, 32.0)], &points, 20);
        assert_eq!(free.samples.len(), 1, "only the view itself");
    }
}
