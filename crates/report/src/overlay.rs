//! The overlay: an aligned density map drawn over its floorplan, for eyes.
//!
//! `align`, the benchmark suites and the node's `~/overlay` show what a matcher found by
//! drawing the density map (method.md §1.4: dark = dense) where `plan_from_density` puts it on the
//! floorplan, and the chunk's cameras on top. The plan is lightened so the overlay stands out;
//! each output pixel is mapped back to the plan, then to density pixels by the inverse Sim(2),
//! and the density pixel found there (nearest) gives its darkness `(255 - gray) / 255`.
//! Pulling (inverse mapping) rather than pushing leaves no holes when one density pixel covers
//! many plan pixels. The darkness is then dilated by [`dilation_radius_px`] (a max filter:
//! one-pixel walls stay visible at any scale) and blended in a saturated colour with alpha
//! `DENSITY_ALPHA_MIN + (1 - DENSITY_ALPHA_MIN) * darkness` wherever it is above
//! [`DENSITY_MIN_DARKNESS`]. Camera positions (plan pixels) are drawn as a trajectory: a line
//! through them in order, a dot per camera, the newest larger. The output is the plan's size,
//! scaled down so the long side is at most [`MAX_OVERLAY_SIDE_PX`].

use fpl_core::frames::{Rigid3, Sim2};
use fpl_core::poses::MapGeometry;
use image::{GrayImage, Rgb, RgbImage};
use nalgebra::Point2;

/// The longest side of an overlay image, pixels.
pub const MAX_OVERLAY_SIDE_PX: u32 = 2048;

/// The colour density is drawn in (saturated crimson).
pub const DENSITY_RGB: [u8; 3] = [230, 0, 50];

/// The colour of the camera trajectory and dots (saturated blue).
pub const CAMERA_RGB: [u8; 3] = [0, 90, 255];

/// Density darker than this (in [0, 1]) is drawn; lighter is the map's background noise.
pub const DENSITY_MIN_DARKNESS: f64 = 0.04;

/// The alpha of the faintest density drawn; the densest is opaque.
const DENSITY_ALPHA_MIN: f64 = 0.55;

/// How much of the plan's darkness survives the lightening, in [0, 1].
const PLAN_CONTRAST: f64 = 0.45;

/// The dilation radius of the density (and half the line width of the trajectory) for an
/// output whose long side is `long_side_px`: about 0.2 % of it, at least 1 pixel.
pub fn dilation_radius_px(long_side_px: u32) -> u32 {
    (f64::from(long_side_px) * 0.002).round().max(1.0) as u32
}

/// The positions of `map_from_cameras` (cameras in the map frame) in pixels of the plan
/// whose geometry is `geometry`: the trajectory [`draw_overlay_with_cameras`] draws.
pub fn cameras_plan_px(geometry: &MapGeometry, map_from_cameras: &[Rigid3]) -> Vec<Point2<f64>> {
    map_from_cameras
        .iter()
        .map(|m| {
            let t = m.translation.vector;
            geometry.map_to_plan_px(&Point2::new(t.x, t.y))
        })
        .collect()
}

/// Draws `density` over `plan` where `plan_from_density` (density px -> plan px) puts it.
///
/// The result is `plan`'s size times `min(1, 2048 / long side)`. A non-invertible transform
/// draws the lightened plan alone.
pub fn draw_overlay(plan: &RgbImage, density: &GrayImage, plan_from_density: &Sim2) -> RgbImage {
    draw_overlay_with_cameras(plan, density, plan_from_density, &[])
}

/// [`draw_overlay`] with the cameras at `cameras_plan_px` (plan pixels, oldest first) drawn
/// on top as a trajectory.
pub fn draw_overlay_with_cameras(
    plan: &RgbImage,
    density: &GrayImage,
    plan_from_density: &Sim2,
    cameras_plan_px: &[Point2<f64>],
) -> RgbImage {
    let (plan_w, plan_h) = plan.dimensions();
    let long_side = plan_w.max(plan_h).max(1);
    let out_scale = (f64::from(MAX_OVERLAY_SIDE_PX) / f64::from(long_side)).min(1.0);
    let out_w = ((f64::from(plan_w) * out_scale).round() as u32).clamp(1, plan_w.max(1));
    let out_h = ((f64::from(plan_h) * out_scale).round() as u32).clamp(1, plan_h.max(1));
    let density_from_plan = plan_from_density.inverse().filter(Sim2::is_valid);
    let (density_w, density_h) = density.dimensions();
    let mut darkness = vec![0.0f64; (out_w as usize) * (out_h as usize)];
    if let Some(t) = density_from_plan {
        for y in 0..out_h {
            for x in 0..out_w {
                let plan_x = (f64::from(x) + 0.5) / out_scale;
                let plan_y = (f64::from(y) + 0.5) / out_scale;
                let d = t.apply(&Point2::new(plan_x, plan_y));
                if d.x < 0.0 || d.y < 0.0 {
                    continue;
                }
                let (col, row) = (d.x as u32, d.y as u32);
                if col < density_w && row < density_h {
                    let dark = f64::from(255 - density.get_pixel(col, row).0[0]) / 255.0;
                    darkness[(y as usize) * (out_w as usize) + x as usize] = dark;
                }
            }
        }
    }
    let radius = dilation_radius_px(out_w.max(out_h));
    let darkness = dilate(&darkness, out_w as usize, out_h as usize, radius as usize);
    let mut out = RgbImage::new(out_w, out_h);
    for (x, y, pixel) in out.enumerate_pixels_mut() {
        let plan_x = (f64::from(x) + 0.5) / out_scale;
        let plan_y = (f64::from(y) + 0.5) / out_scale;
        let base = sample_plan(plan, plan_x, plan_y);
        let dark = darkness[(y as usize) * (out_w as usize) + x as usize];
        let alpha = if dark > DENSITY_MIN_DARKNESS {
            DENSITY_ALPHA_MIN + (1.0 - DENSITY_ALPHA_MIN) * dark
        } else {
            0.0
        };
        *pixel = blend(base, DENSITY_RGB, alpha);
    }
    let cameras: Vec<Point2<f64>> = cameras_plan_px
        .iter()
        .filter(|p| p.x.is_finite() && p.y.is_finite())
        .map(|p| Point2::new(p.x * out_scale, p.y * out_scale))
        .collect();
    draw_trajectory(&mut out, &cameras, radius.max(1));
    out
}

/// Max filter of `values` (`w` x `h`, row-major) over a square of side `2 r + 1`, done as a
/// row pass and a column pass.
fn dilate(values: &[f64], w: usize, h: usize, r: usize) -> Vec<f64> {
    if r == 0 || values.is_empty() {
        return values.to_vec();
    }
    let mut rows = vec![0.0f64; values.len()];
    for y in 0..h {
        let row = &values[y * w..(y + 1) * w];
        for x in 0..w {
            let (a, b) = (x.saturating_sub(r), (x + r).min(w - 1));
            rows[y * w + x] = row[a..=b].iter().copied().fold(0.0, f64::max);
        }
    }
    let mut out = vec![0.0f64; values.len()];
    for x in 0..w {
        for y in 0..h {
            let (a, b) = (y.saturating_sub(r), (y + r).min(h - 1));
            out[y * w + x] = (a..=b).map(|yy| rows[yy * w + x]).fold(0.0, f64::max);
        }
    }
    out
}

/// A line of half-width `r` through `cameras` (output pixels) in order, a dot of radius `3 r`
/// per camera with a white rim, the newest of radius `5 r`.
fn draw_trajectory(out: &mut RgbImage, cameras: &[Point2<f64>], r: u32) {
    let r = f64::from(r);
    for pair in cameras.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let length = (b - a).norm();
        let steps = (length / (r * 0.5).max(0.5)).ceil().max(1.0) as usize;
        for k in 0..=steps {
            let t = k as f64 / steps as f64;
            fill_disc(out, a + (b - a) * t, r, CAMERA_RGB);
        }
    }
    for (k, c) in cameras.iter().enumerate() {
        let dot = if k + 1 == cameras.len() {
            5.0 * r
        } else {
            3.0 * r
        };
        fill_disc(out, *c, dot + r.max(1.0), [255, 255, 255]);
        fill_disc(out, *c, dot, CAMERA_RGB);
    }
}

/// Paints the pixels whose centres lie within `radius` of `centre`.
fn fill_disc(out: &mut RgbImage, centre: Point2<f64>, radius: f64, rgb: [u8; 3]) {
    let (w, h) = out.dimensions();
    let x0 = (centre.x - radius).floor().max(0.0);
    let y0 = (centre.y - radius).floor().max(0.0);
    let x1 = (centre.x + radius).ceil().min(f64::from(w) - 1.0);
    let y1 = (centre.y + radius).ceil().min(f64::from(h) - 1.0);
    if x1 < x0 || y1 < y0 {
        return;
    }
    for y in (y0 as u32)..=(y1 as u32) {
        for x in (x0 as u32)..=(x1 as u32) {
            let dx = f64::from(x) + 0.5 - centre.x;
            let dy = f64::from(y) + 0.5 - centre.y;
            if dx * dx + dy * dy <= radius * radius {
                out.put_pixel(x, y, Rgb(rgb));
            }
        }
    }
}

/// The lightened plan colour at continuous plan coordinates (nearest pixel; white outside).
fn sample_plan(plan: &RgbImage, x: f64, y: f64) -> [f64; 3] {
    let (w, h) = plan.dimensions();
    if x < 0.0 || y < 0.0 || x >= f64::from(w) || y >= f64::from(h) {
        return [255.0; 3];
    }
    let Rgb(rgb) = *plan.get_pixel(x as u32, y as u32);
    rgb.map(|c| 255.0 - (255.0 - f64::from(c)) * PLAN_CONTRAST)
}

/// `base` with `colour` over it at `alpha`.
fn blend(base: [f64; 3], colour: [u8; 3], alpha: f64) -> Rgb<u8> {
    let mut rgb = [0u8; 3];
    for ((out, b), c) in rgb.iter_mut().zip(base).zip(colour) {
        *out = (b * (1.0 - alpha) + f64::from(c) * alpha)
            .round()
            .clamp(0.0, 255.0) as u8;
    }
    Rgb(rgb)
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Luma;
    use nalgebra::Vector2;

    fn is_density_colour(p: &Rgb<u8>) -> bool {
        p.0[0] > 150 && p.0[1] < 80 && p.0[2] < 110
    }

    fn is_camera_colour(p: &Rgb<u8>) -> bool {
        p.0 == CAMERA_RGB
    }

    #[test]
    fn dark_density_pixels_land_where_the_transform_puts_them() {
        let plan = RgbImage::from_pixel(300, 200, Rgb([0, 0, 0]));
        let mut density = GrayImage::from_pixel(64, 64, Luma([255]));
        for c in 10..20 {
            for r in 30..34 {
                density.put_pixel(c, r, Luma([0]));
            }
        }
        // Scale 2, rotation 90 deg: density (c, r) -> (-2 r, 2 c) + (150, 10).
        let t = Sim2::new(2.0, std::f64::consts::FRAC_PI_2, Vector2::new(150.0, 10.0));
        let out = draw_overlay(&plan, &density, &t);
        assert_eq!(out.dimensions(), (300, 200));
        // Density (15, 32) -> plan (150 - 64, 10 + 30) = (86, 40).
        assert!(is_density_colour(out.get_pixel(86, 40)));
        // The untouched plan is lightened black, not density-coloured.
        let bg = out.get_pixel(5, 190);
        assert!(!is_density_colour(bg));
        assert!(bg.0[0] > 100 && bg.0[0] == bg.0[1], "lightened: {bg:?}");
        // White density pixels draw nothing.
        assert!(!is_density_colour(out.get_pixel(150 - 2 * 5, 10 + 2 * 5)));
    }

    #[test]
    fn faint_density_is_drawn_bold_and_dilated() {
        // One faint density pixel (darkness 0.2) on a white plan, drawn 1:1 at (500, 300).
        let plan = RgbImage::from_pixel(1000, 600, Rgb([255, 255, 255]));
        let mut density = GrayImage::from_pixel(16, 16, Luma([255]));
        density.put_pixel(5, 5, Luma([204]));
        let t = Sim2::new(1.0, 0.0, Vector2::new(495.0, 295.0));
        let out = draw_overlay(&plan, &density, &t);
        let r = dilation_radius_px(1000);
        assert_eq!(r, 2);
        let centre = out.get_pixel(500, 300);
        // Alpha 0.55 + 0.45 * 0.2 = 0.64 of the crimson: clearly red, not a faint pink.
        assert!(
            centre.0[0] > 230 && centre.0[1] < 100 && centre.0[2] < 130,
            "{centre:?}"
        );
        // The dilation carries it r pixels out, and no further.
        assert_eq!(out.get_pixel(500 + r, 300 - r), centre);
        assert_eq!(out.get_pixel(500 + r + 1, 300).0, [255, 255, 255]);
        // Background noise below the threshold draws nothing.
        let mut noise = GrayImage::from_pixel(16, 16, Luma([255]));
        noise.put_pixel(5, 5, Luma([250]));
        let quiet = draw_overlay(&plan, &noise, &t);
        assert_eq!(quiet.get_pixel(500, 300).0, [255, 255, 255]);
    }

    #[test]
    fn cameras_are_drawn_as_a_trajectory() {
        let plan = RgbImage::from_pixel(400, 300, Rgb([255, 255, 255]));
        let density = GrayImage::from_pixel(8, 8, Luma([255]));
        let t = Sim2::new(1.0, 0.0, Vector2::zeros());
        let cameras = [
            Point2::new(50.0, 50.0),
            Point2::new(250.0, 50.0),
            Point2::new(250.0, 250.0),
        ];
        let out = draw_overlay_with_cameras(&plan, &density, &t, &cameras);
        for c in &cameras {
            assert!(is_camera_colour(out.get_pixel(c.x as u32, c.y as u32)));
        }
        // On the line between the first two cameras, away from their dots.
        assert!(is_camera_colour(out.get_pixel(150, 50)));
        assert!(is_camera_colour(out.get_pixel(250, 150)));
        // Off the line.
        assert_eq!(out.get_pixel(150, 150).0, [255, 255, 255]);
        // The newest camera's dot is larger than the others.
        let r = dilation_radius_px(400);
        let off = 4 * r;
        assert!(is_camera_colour(out.get_pixel(250 - off, 250)));
        assert!(!is_camera_colour(out.get_pixel(50 - off, 50)));
    }

    #[test]
    fn large_plans_are_scaled_down_to_the_long_side_limit() {
        let plan = RgbImage::from_pixel(4096, 1024, Rgb([255, 255, 255]));
        let density = GrayImage::from_pixel(16, 16, Luma([0]));
        let t = Sim2::new(10.0, 0.0, Vector2::new(1000.0, 500.0));
        let out = draw_overlay_with_cameras(&plan, &density, &t, &[Point2::new(3000.0, 800.0)]);
        assert_eq!(out.dimensions(), (2048, 512));
        // Plan (1080, 580) -> out (540, 290): inside the density's footprint.
        assert!(is_density_colour(out.get_pixel(540, 290)));
        assert!(!is_density_colour(out.get_pixel(100, 100)));
        // The camera at plan (3000, 800) is at out (1500, 400).
        assert!(is_camera_colour(out.get_pixel(1500, 400)));
    }

    #[test]
    fn degenerate_transform_draws_the_plan_alone() {
        let plan = RgbImage::from_pixel(10, 10, Rgb([0, 0, 0]));
        let density = GrayImage::from_pixel(16, 16, Luma([0]));
        let out = draw_overlay(&plan, &density, &Sim2::new(0.0, 0.0, Vector2::zeros()));
        assert!(out.pixels().all(|p| !is_density_colour(p)));
    }
}
