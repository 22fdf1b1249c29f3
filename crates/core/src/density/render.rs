//! Rendering the filtered ground points into the gray density image (method.md §1.3).
//!
//! `u, v` in f64, rounded to f32, truncated toward zero (so -0.5 lands in pixel 0); points
//! whose pixel is outside `[0, size - 1]` are dropped; counts per pixel; then in f32
//! `d = count ^ gamma`, `d = d / max(d) * 255`, `255 - d`, clipped and truncated to 8 bits
//! (dark = dense). numpy evaluates `x ** 0.5` with `sqrt` (and `** 1`, `** 2` exactly), so
//! those exponents are special-cased here too.

use super::DensityError;
use super::projection::Projection;

/// The rendered image and how many points landed inside it.
#[derive(Debug, Clone, PartialEq)]
pub struct Rendered {
    /// Row-major 8-bit gray pixels, `size_px * size_px` of them.
    pub pixels: Vec<u8>,
    /// Number of points counted into some pixel.
    pub rendered: usize,
}

/// The pixel index of one coordinate: f64 -> f32 -> truncation toward zero, or `None` outside
/// (the rule [`pixel_slot`] implements without branches, kept as its test reference).
#[cfg(test)]
fn pixel_index(coord: f64, size: usize) -> Option<usize> {
    // `as i64` truncates toward zero and saturates; an f32 never exceeds i64's range badly.
    let i = (coord as f32) as i64;
    if i >= 0 && (i as u64) < size as u64 {
        Some(i as usize)
    } else {
        None
    }
}

/// Counts the points `(x[i], z[i])` per pixel.
pub fn count_pixels(x: &[f64], z: &[f64], projection: &Projection) -> (Vec<u32>, usize) {
    let mut counts = Vec::new();
    let rendered = count_pixels_into(&mut counts, x, z, projection);
    (counts, rendered)
}

/// [`count_pixels`] into a reusable buffer (resized and zeroed); returns the points counted.
pub fn count_pixels_into(
    counts: &mut Vec<u32>,
    x: &[f64],
    z: &[f64],
    projection: &Projection,
) -> usize {
    let size = projection.size_px as usize;
    counts.clear();
    counts.resize(size * size, 0);
    let last = f64::from(projection.size_px) - 1.0;
    let (scale, min_x, min_z) = (projection.scale, projection.min_x, projection.min_z);
    let (cx, cz) = (projection.cx, projection.cz);
    let side = i32::try_from(projection.size_px).unwrap_or(i32::MAX);
    let mut rendered = 0usize;
    // Pixel indices are computed a block at a time (a vectorisable loop without stores to
    // the grid), then counted: interleaving the float work with the scattered increments
    // stalls every increment behind its index computation.
    let mut block = [OUTSIDE; RENDER_BLOCK];
    for (xs, zs) in x.chunks(RENDER_BLOCK).zip(z.chunks(RENDER_BLOCK)) {
        for ((slot, &px), &pz) in block.iter_mut().zip(xs).zip(zs) {
            let u = (px - min_x) * scale + cx;
            let v = last - ((pz - min_z) * scale + cz);
            *slot = pixel_slot(u, v, side);
        }
        let n = xs.len().min(zs.len());
        for &slot in block.get(..n).unwrap_or_default() {
            if let Some(c) = counts.get_mut(slot as usize) {
                *c = c.saturating_add(1);
                rendered += 1;
            }
        }
    }
    rendered
}

/// Points whose pixel index is computed per block by [`count_pixels_into`].
const RENDER_BLOCK: usize = 512;
/// Slot of a point outside the image (beyond any grid).
pub(super) const OUTSIDE: u32 = u32::MAX;

/// The row-major slot of continuous pixel `(u, v)` in a `side x side` grid, or [`OUTSIDE`]:
/// the same rule as [`pixel_index`] (f64 -> f32 -> truncation toward zero), written without
/// branches. The i32 cast saturates, and every saturated value is outside `[0, side)`.
#[inline(always)]
pub(super) fn pixel_slot(u: f64, v: f64, side: i32) -> u32 {
    let iu = (u as f32) as i32;
    let iv = (v as f32) as i32;
    let inside = (iu >= 0) & (iu < side) & (iv >= 0) & (iv < side);
    let slot = (iv as u32)
        .wrapping_mul(side as u32)
        .wrapping_add(iu as u32);
    if inside { slot } else { OUTSIDE }
}

/// `count ^ gamma` in f32, with numpy's exact fast paths for gamma 0.5, 1 and 2.
#[inline]
fn power(count: f32, gamma: f32) -> f32 {
    if gamma == 0.5 {
        count.sqrt()
    } else if gamma == 1.0 {
        count
    } else if gamma == 2.0 {
        count * count
    } else {
        count.powf(gamma)
    }
}

/// Turns per-pixel counts into the gray image.
pub fn shade(counts: &[u32], gamma: f64) -> Result<Vec<u8>, DensityError> {
    let gamma = gamma as f32;
    let max_count = counts.iter().copied().max().unwrap_or(0);
    if max_count == 0 {
        return Err(DensityError::NothingRendered);
    }
    let max_d = power(max_count as f32, gamma);
    // The exponent is dispatched once, so each loop is a plain vectorisable map.
    Ok(if gamma == 0.5 {
        shade_with(counts, max_d, f32::sqrt)
    } else if gamma == 1.0 {
        shade_with(counts, max_d, |c| c)
    } else if gamma == 2.0 {
        shade_with(counts, max_d, |c| c * c)
    } else {
        shade_with(counts, max_d, |c| c.powf(gamma))
    })
}

/// `255 - power(count) / max_d * 255`, clipped and truncated, per pixel.
#[inline(always)]
fn shade_with(counts: &[u32], max_d: f32, power: impl Fn(f32) -> f32) -> Vec<u8> {
    counts
        .iter()
        .map(|&c| {
            let d = power(c as f32) / max_d * 255.0;
            (255.0 - d).clamp(0.0, 255.0) as u8
        })
        .collect()
}

/// Counts and shades in one go.
pub fn render(
    x: &[f64],
    z: &[f64],
    projection: &Projection,
    gamma: f64,
) -> Result<Rendered, DensityError> {
    let (counts, rendered) = count_pixels(x, z, projection);
    Ok(Rendered {
        pixels: shade(&counts, gamma)?,
        rendered,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_projection(size_px: u32) -> Projection {
        Projection {
            scale: 1.0,
            min_x: 0.0,
            min_z: 0.0,
            cx: 0.0,
            cz: 0.0,
            size_px,
        }
    }

    #[test]
    fn truncates_toward_zero_and_drops_outside() {
        assert_eq!(pixel_index(-0.5, 4), Some(0));
        assert_eq!(pixel_index(-1.0, 4), None);
        assert_eq!(pixel_index(3.999, 4), Some(3));
        assert_eq!(pixel_index(4.0, 4), None);
        // 3.99999999 rounds to 4.0 in f32 and is dropped.
        assert_eq!(pixel_index(3.999_999_99, 4), None);
        for (u, v) in [
            (-0.5, 0.0),
            (-1.0, 2.0),
            (3.999, 3.999),
            (4.0, 1.0),
            (3.999_999_99, 1.0),
        ] {
            let want = match (pixel_index(u, 4), pixel_index(v, 4)) {
                (Some(iu), Some(iv)) => (iv * 4 + iu) as u32,
                _ => OUTSIDE,
            };
            assert_eq!(pixel_slot(u, v, 4), want, "({u}, {v})");
        }
        assert_eq!(pixel_slot(f64::NAN, 1e300, 4), OUTSIDE);
        assert_eq!(pixel_slot(f64::NAN, 0.5, 4), 0);
    }

    #[test]
    fn densest_pixel_is_black_and_empty_is_white() {
        let p = unit_projection(4);
        // v = 3 - z: z = 0.5 -> v = 2.5 -> row 2.
        let x = [0.5, 0.5, 0.5, 0.5, 2.5, 10.0];
        let z = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5];
        let r = render(&x, &z, &p, 0.5).unwrap();
        assert_eq!(r.rendered, 5);
        assert_eq!(r.pixels[2 * 4], 0);
        // sqrt(1) / sqrt(4) * 255 = 127.5 -> 255 - 127.5 = 127.5 -> 127.
        assert_eq!(r.pixels[2 * 4 + 2], 127);
        assert_eq!(r.pixels.iter().filter(|&&g| g == 255).count(), 14);
    }

    #[test]
    fn nothing_inside_is_an_error() {
        let p = unit_projection(4);
        assert_eq!(
            render(&[-5.0], &[0.5], &p, 0.5),
            Err(DensityError::NothingRendered)
        );
    }
}
