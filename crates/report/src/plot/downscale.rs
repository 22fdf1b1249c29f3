//! Downscaling a floorplan drawing for the trajectory plot without losing its lines.
//!
//! Real drawings are mostly background with lines one or two pixels wide (the MLSTRUCT-FP
//! plans are 9600 x 6784 px); averaging them down six times fades the lines to almost
//! nothing. Pooling each block to its darkest pixel (on a light background) or its lightest
//! (on a dark one) keeps every line, at the cost of thickening it to one output pixel.

use image::{Rgb, RgbImage};

/// Every this many pixels along each axis are sampled to tell the background's brightness.
const SAMPLE_STRIDE: usize = 7;

/// The downscaled drawing and its integer factor (each output pixel covers `factor` x
/// `factor` source pixels, the last row and column possibly fewer).
pub(crate) struct Downscaled {
    /// The pooled image, `ceil(w / factor)` x `ceil(h / factor)`.
    pub image: RgbImage,
    /// Source pixels per output pixel.
    pub factor: u32,
}

/// Downscales `plan` by the smallest integer factor that brings its longest side to at most
/// `max_side_px`, pooling towards the ink (see the module doc).
pub(crate) fn downscale_keeping_lines(plan: &RgbImage, max_side_px: u32) -> Downscaled {
    let (w, h) = plan.dimensions();
    let factor = w.max(h).div_ceil(max_side_px.max(1)).max(1);
    if factor == 1 {
        return Downscaled {
            image: plan.clone(),
            factor,
        };
    }
    let (ow, oh) = (w.div_ceil(factor), h.div_ceil(factor));
    let light = light_background(plan);
    let start = if light { [255u8; 3] } else { [0u8; 3] };
    let mut out = RgbImage::from_pixel(ow, oh, Rgb(start));
    if light {
        pool_into(plan, &mut out, factor, u8::min);
    } else {
        pool_into(plan, &mut out, factor, u8::max);
    }
    Downscaled { image: out, factor }
}

/// Folds each `factor` x `factor` block of `plan` into its pixel of `out` with `pool`, per
/// channel, row by row over the raw bytes.
fn pool_into(plan: &RgbImage, out: &mut RgbImage, factor: u32, pool: impl Fn(u8, u8) -> u8) {
    let (src_row, dst_row) = (plan.width() as usize * 3, out.width() as usize * 3);
    let block = factor as usize * 3;
    let dst = out.as_mut();
    for (y, row) in plan.as_raw().chunks_exact(src_row).enumerate() {
        let start = y / factor as usize * dst_row;
        let Some(dst) = dst.get_mut(start..start + dst_row) else {
            continue;
        };
        for (d, src) in dst.chunks_exact_mut(3).zip(row.chunks(block)) {
            let mut acc = [d[0], d[1], d[2]];
            for p in src.chunks_exact(3) {
                acc = [pool(acc[0], p[0]), pool(acc[1], p[1]), pool(acc[2], p[2])];
            }
            d.copy_from_slice(&acc);
        }
    }
}

/// True when the mean luminance of a regular sample of pixels is at least mid grey.
fn light_background(plan: &RgbImage) -> bool {
    let (sum, n) =
        plan.as_raw()
            .chunks_exact(3)
            .step_by(SAMPLE_STRIDE)
            .fold((0u64, 0u64), |(s, n), p| {
                let (r, g, b) = (u64::from(p[0]), u64::from(p[1]), u64::from(p[2]));
                (s + (299 * r + 587 * g + 114 * b) / 1000, n + 1)
            });
    n == 0 || sum >= 128 * n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thin_lines_survive_on_light_and_dark_backgrounds() {
        // A one-pixel black line on white, and a one-pixel white line on black.
        let light = RgbImage::from_fn(3000, 100, |x, _| Rgb([if x == 1001 { 0 } else { 255 }; 3]));
        let d = downscale_keeping_lines(&light, 1600);
        assert_eq!((d.factor, d.image.dimensions()), (2, (1500, 50)));
        assert_eq!(*d.image.get_pixel(500, 10), Rgb([0; 3]));
        assert_eq!(*d.image.get_pixel(499, 10), Rgb([255; 3]));
        let dark = RgbImage::from_fn(3000, 100, |x, _| Rgb([if x == 7 { 250 } else { 0 }; 3]));
        let d = downscale_keeping_lines(&dark, 1000);
        assert_eq!((d.factor, d.image.dimensions()), (3, (1000, 34)));
        assert_eq!(*d.image.get_pixel(2, 33), Rgb([250; 3]));
        assert_eq!(*d.image.get_pixel(3, 33), Rgb([0; 3]));
    }

    #[test]
    fn small_plans_are_kept() {
        let plan = RgbImage::from_pixel(1600, 20, Rgb([9, 8, 7]));
        let d = downscale_keeping_lines(&plan, 1600);
        assert_eq!(d.factor, 1);
        assert_eq!(d.image, plan);
    }
}
