//! Floorplan -> wall-likelihood pyramid: what "wall" means in a drawing of any style.
//!
//! The base level is the drawing's wall mask ([`WallMask`], one owner for what a wall is in a
//! drawing, shared with the belief's volume). Coarser levels halve the side
//! with a max-pool, so thin walls survive. Each level carries the exact Euclidean distance to the
//! nearest wall pixel (Felzenszwalb & Huttenlocher 2012, "Distance transforms of sampled
//! functions") and an interior mask (the building's inside:
//! [`fpl_core::floorplan::enclosure`]), from which [`WallLevel::score_map`] builds the map the
//! density is correlated with.

use fpl_core::floorplan::enclosure::building_inside;
pub use fpl_core::floorplan::walls::BASE_LONG_SIDE_PX;
use fpl_core::floorplan::walls::WallMask;
use image::RgbImage;

/// Coarser levels stop below this long side, pixels.
const MIN_LEVEL_LONG_SIDE_PX: usize = 48;

/// One level of the wall pyramid.
#[derive(Debug, Clone, PartialEq)]
pub struct WallLevel {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Original plan pixels per level pixel.
    pub original_per_level: f64,
    /// Wall pixels, row-major.
    pub wall: Vec<bool>,
    /// Distance to the nearest wall pixel, level pixels.
    pub distance_px: Vec<f32>,
    /// The building's inside ([`building_inside`]).
    pub interior: Vec<bool>,
}

/// The wall pyramid of one floorplan, finest level first.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanFeatures {
    /// Original columns.
    pub original_width: u32,
    /// Original rows.
    pub original_height: u32,
    /// The background colour found.
    pub background: [u8; 3],
    /// Levels, finest (long side <= 1024) first, each half the previous.
    pub levels: Vec<WallLevel>,
}

impl PlanFeatures {
    /// Builds the pyramid; `None` when the image is empty or has no wall at all.
    pub fn from_image(plan: &RgbImage) -> Option<Self> {
        let (w, h) = plan.dimensions();
        let mask = WallMask::from_image(plan)?;
        let background = mask.background;
        let mut levels = vec![WallLevel::new(
            mask.width,
            mask.height,
            mask.original_per_px,
            mask.wall,
        )];
        while let Some(last) = levels.last() {
            if last.width.max(last.height) / 2 < MIN_LEVEL_LONG_SIDE_PX {
                break;
            }
            let next = last.halved();
            levels.push(next);
        }
        Some(Self {
            original_width: w,
            original_height: h,
            background,
            levels,
        })
    }
}

impl WallLevel {
    /// A level from its wall mask (computes distances and the interior).
    pub fn new(width: usize, height: usize, original_per_level: f64, wall: Vec<bool>) -> Self {
        let distance_px = distance_transform(&wall, width, height);
        let interior = building_inside(&wall, width, height);
        Self {
            width,
            height,
            original_per_level,
            wall,
            distance_px,
            interior,
        }
    }

    /// The next coarser level (2 x 2 max-pool).
    fn halved(&self) -> Self {
        let (w, h) = (self.width.div_ceil(2), self.height.div_ceil(2));
        let mut wall = vec![false; w * h];
        for r in 0..self.height {
            for c in 0..self.width {
                if self.wall[r * self.width + c] {
                    wall[(r / 2) * w + c / 2] = true;
                }
            }
        }
        Self::new(w, h, self.original_per_level * 2.0, wall)
    }

    /// The map the density is scored on: `exp(-d^2 / 2 sigma^2)` near walls (d < 3 sigma),
    /// minus `exterior_penalty` outside the building farther than 2 sigma from any wall.
    pub fn score_map(&self, sigma_px: f64, exterior_penalty: f64) -> Vec<f32> {
        let s2 = (2.0 * sigma_px * sigma_px) as f32;
        let (near, far) = ((3.0 * sigma_px) as f32, (2.0 * sigma_px) as f32);
        self.distance_px
            .iter()
            .zip(&self.interior)
            .map(|(&d, &inside)| {
                let mut v = if d < near { (-d * d / s2).exp() } else { 0.0 };
                if !inside && d > far {
                    v -= exterior_penalty as f32;
                }
                v
            })
            .collect()
    }
}

/// Exact Euclidean distance to the nearest `true` pixel (Felzenszwalb-Huttenlocher).
pub fn distance_transform(wall: &[bool], w: usize, h: usize) -> Vec<f32> {
    const INF: f64 = 1e20;
    let mut grid: Vec<f64> = wall.iter().map(|&b| if b { 0.0 } else { INF }).collect();
    let n = w.max(h);
    let (mut f, mut d) = (vec![0f64; n], vec![0f64; n]);
    let (mut v, mut z) = (vec![0usize; n], vec![0f64; n + 1]);
    for c in 0..w {
        for r in 0..h {
            f[r] = grid[r * w + c];
        }
        edt_1d(&f[..h], &mut d[..h], &mut v, &mut z);
        for r in 0..h {
            grid[r * w + c] = d[r];
        }
    }
    for r in 0..h {
        f[..w].copy_from_slice(&grid[r * w..(r + 1) * w]);
        edt_1d(&f[..w], &mut d[..w], &mut v, &mut z);
        grid[r * w..(r + 1) * w].copy_from_slice(&d[..w]);
    }
    grid.iter().map(|&s| s.min(1e12).sqrt() as f32).collect()
}

/// The 1D squared distance transform of `f` into `d` (lower envelope of parabolas).
fn edt_1d(f: &[f64], d: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    let inter = |q: usize, p: usize| {
        let (qf, pf) = (q as f64, p as f64);
        ((f[q] + qf * qf) - (f[p] + pf * pf)) / (2.0 * (qf - pf))
    };
    for q in 1..n {
        let mut s = inter(q, v[k]);
        while s <= z[k] {
            k -= 1;
            s = inter(q, v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f64::INFINITY;
    }
    k = 0;
    for (q, dq) in d.iter_mut().enumerate().take(n) {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let dx = q as f64 - v[k] as f64;
        *dq = dx * dx + f[v[k]];
    }
}

/// Pixels with a wall somewhere to their left, right, above and below.
#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    fn plan_with(bg: [u8; 3], ink: [u8; 3]) -> RgbImage {
        let mut img = RgbImage::from_pixel(200, 120, Rgb(bg));
        for x in 20..180 {
            img.put_pixel(x, 20, Rgb(ink));
            img.put_pixel(x, 100, Rgb(ink));
        }
        for y in 20..=100 {
            img.put_pixel(20, y, Rgb(ink));
            img.put_pixel(179, y, Rgb(ink));
        }
        // A "text" blob.
        for x in 60..63 {
            for y in 50..53 {
                img.put_pixel(x, y, Rgb(ink));
            }
        }
        img
    }

    #[test]
    fn walls_are_found_in_either_polarity_and_text_is_dropped() {
        for (bg, ink) in [
            ([255; 3], [0; 3]),
            ([0; 3], [255; 3]),
            ([250, 250, 240], [200, 30, 30]),
        ] {
            let f = PlanFeatures::from_image(&plan_with(bg, ink)).unwrap();
            let base = &f.levels[0];
            assert_eq!((base.width, base.height), (200, 120));
            assert!(base.wall[20 * 200 + 100] && base.wall[60 * 200 + 20]);
            assert!(!base.wall[51 * 200 + 61], "text blob kept");
            assert!(base.interior[60 * 200 + 100] && !base.interior[5 * 200 + 5]);
            assert!((base.distance_px[60 * 200 + 100] - 40.0).abs() < 1e-3);
            assert!(f.levels.len() >= 2 && f.levels[1].original_per_level == 2.0);
        }
        assert!(PlanFeatures::from_image(&RgbImage::from_pixel(50, 50, Rgb([255; 3]))).is_none());
    }

    #[test]
    fn large_plans_are_averaged_down_keeping_thin_lines() {
        let mut img = RgbImage::from_pixel(3000, 1500, Rgb([255; 3]));
        for x in 100..2900 {
            img.put_pixel(x, 700, Rgb([0; 3]));
        }
        let f = PlanFeatures::from_image(&img).unwrap();
        let base = &f.levels[0];
        assert_eq!(base.original_per_level, 3.0);
        assert_eq!((base.width, base.height), (1000, 500));
        assert!(base.wall[233 * 1000 + 500]);
    }
}
