//! The overlay: an aligned density map drawn over its floorplan, for eyes.
//!
//! `align` and the benchmark suites show what a matcher found by drawing the density
//! map (SPEC 1.4: dark = dense) where `plan_from_density` puts it on the floorplan. The plan is
//! lightened so the density stands out; each output pixel is mapped back to the plan, then to
//! density pixels by the inverse Sim(2), and the density pixel found there (nearest) is blended
//! on top in a strong colour with alpha equal to its darkness `(255 - gray) / 255`. Pulling
//! (inverse mapping) rather than pushing leaves no holes when one density pixel covers many
//! plan pixels. The output is the plan's size, scaled down so the long side is at most
//! [`MAX_OVERLAY_SIDE_PX`].

use crate::core::frames::Sim2;
use image::{GrayImage, Rgb, RgbImage};
use nalgebra::Point2;

/// The longest side of an overlay image, pixels.
pub const MAX_OVERLAY_SIDE_PX: u32 = 2048;

/// The colour density is drawn in.
const DENSITY_RGB: [f64; 3] = [220.0, 20.0, 60.0];

/// How much of the plan's darkness survives the lightening, in [0, 1].
const PLAN_CONTRAST: f64 = 0.45;

/// Draws `density` over `plan` where `plan_from_density` (density px -> plan px) puts it.
///
/// The result is `plan`'s size times `min(1, 2048 / long side)`. A non-invertible transform
/// draws the lightened plan alone.
pub fn draw_overlay(plan: &RgbImage, density: &GrayImage, plan_from_density: &Sim2) -> RgbImage {
    let (plan_w, plan_h) = plan.dimensions();
    let long_side = plan_w.max(plan_h).max(1);
    let out_scale = (f64::from(MAX_OVERLAY_SIDE_PX) / f64::from(long_side)).min(1.0);
    let out_w = ((f64::from(plan_w) * out_scale).round() as u32).max(1);
    let out_h = ((f64::from(plan_h) * out_scale).round() as u32).max(1);
    let density_from_plan = plan_from_density.inverse().filter(Sim2::is_valid);
    let mut out = RgbImage::new(out_w.min(plan_w.max(1)), out_h.min(plan_h.max(1)));
    let (density_w, density_h) = density.dimensions();
    for (x, y, pixel) in out.enumerate_pixels_mut() {
        let plan_x = (f64::from(x) + 0.5) / out_scale;
        let plan_y = (f64::from(y) + 0.5) / out_scale;
        let base = sample_plan(plan, plan_x, plan_y);
        let alpha = density_from_plan.map_or(0.0, |t| {
            let d = t.apply(&Point2::new(plan_x, plan_y));
            if d.x < 0.0 || d.y < 0.0 {
                return 0.0;
            }
            let (col, row) = (d.x as u32, d.y as u32);
            if col >= density_w || row >= density_h {
                return 0.0;
            }
            f64::from(255 - density.get_pixel(col, row).0[0]) / 255.0
        });
        *pixel = blend(base, alpha);
    }
    out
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

/// `base` with the density colour over it at `alpha`.
fn blend(base: [f64; 3], alpha: f64) -> Rgb<u8> {
    let mut rgb = [0u8; 3];
    for ((out, b), c) in rgb.iter_mut().zip(base).zip(DENSITY_RGB) {
        *out = (b * (1.0 - alpha) + c * alpha).round().clamp(0.0, 255.0) as u8;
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
    fn large_plans_are_scaled_down_to_the_long_side_limit() {
        let plan = RgbImage::from_pixel(4096, 1024, Rgb([255, 255, 255]));
        let density = GrayImage::from_pixel(16, 16, Luma([0]));
        let t = Sim2::new(10.0, 0.0, Vector2::new(1000.0, 500.0));
        let out = draw_overlay(&plan, &density, &t);
        assert_eq!(out.dimensions(), (2048, 512));
        // Plan (1080, 580) -> out (540, 290): inside the density's footprint.
        assert!(is_density_colour(out.get_pixel(540, 290)));
        assert!(!is_density_colour(out.get_pixel(100, 100)));
    }

    #[test]
    fn degenerate_transform_draws_the_plan_alone() {
        let plan = RgbImage::from_pixel(10, 10, Rgb([0, 0, 0]));
        let density = GrayImage::from_pixel(16, 16, Luma([0]));
        let out = draw_overlay(&plan, &density, &Sim2::new(0.0, 0.0, Vector2::zeros()));
        assert!(out.pixels().all(|p| !is_density_colour(p)));
    }
}
