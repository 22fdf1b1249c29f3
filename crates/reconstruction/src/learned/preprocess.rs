//! Photos to the learned reconstruction's input tensor (method.md §1.1).
//!
//! Bicubic resize so the long side is the model side (518 px) and the short side
//! `round(short * side / long / 14) * 14`, then white padding (1.0) to a `side x side` square,
//! centred with `pad_left = (side - w) // 2`, `pad_top = (side - h) // 2`. The tensor is
//! `[1, N, 3, side, side]` RGB in [0, 1]. [`Placement`] keeps where each photo's content
//! lies, so the outputs of the padding are dropped and pixels map back to the photo.

use fpl_core::tensor::{ModelError, TensorF32, rgb_to_chw};
use image::imageops::{self, FilterType};
use image::{Rgb, RgbImage};

/// The patch size of pi3's and VGGT's ViT: input sides are multiples of it.
pub const PATCH_PX: u32 = 14;

/// Where a photo's content lies in the square model input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Placement {
    /// The photo's size.
    pub original: (u32, u32),
    /// The resized content's width and height.
    pub resized: (u32, u32),
    /// Columns of padding on the left.
    pub pad_left: u32,
    /// Rows of padding on top.
    pub pad_top: u32,
    /// The model input's side.
    pub side: u32,
}

impl Placement {
    /// The method.md §1.1 placement of a `width x height` photo in a `side x side` input.
    pub fn new(width: u32, height: u32, side: u32) -> Result<Self, String> {
        if width == 0 || height == 0 {
            return Err(format!("the image is {width} x {height} px"));
        }
        if side == 0 || side % PATCH_PX != 0 {
            return Err(format!(
                "the model side {side} px is not a multiple of {PATCH_PX}"
            ));
        }
        let (long, short) = (width.max(height), width.min(height));
        let scaled = f64::from(short) * f64::from(side) / f64::from(long) / f64::from(PATCH_PX);
        let short_px = ((scaled.round() as u32) * PATCH_PX).clamp(PATCH_PX, side);
        let resized = if width >= height {
            (side, short_px)
        } else {
            (short_px, side)
        };
        Ok(Self {
            original: (width, height),
            resized,
            pad_left: (side - resized.0) / 2,
            pad_top: (side - resized.1) / 2,
            side,
        })
    }

    /// True when model pixel `(u, v)` (column, row) shows the photo, not padding.
    pub fn contains(&self, u: u32, v: u32) -> bool {
        u >= self.pad_left
            && u < self.pad_left + self.resized.0
            && v >= self.pad_top
            && v < self.pad_top + self.resized.1
    }
}

/// The photos as one `[1, N, 3, side, side]` tensor, and each photo's placement.
pub fn photos_to_tensor(
    photos: &[&RgbImage],
    side: u32,
) -> Result<(TensorF32, Vec<Placement>), ModelError> {
    let mut data = Vec::with_capacity(photos.len() * 3 * (side as usize) * (side as usize));
    let mut placements = Vec::with_capacity(photos.len());
    for (index, photo) in photos.iter().enumerate() {
        let placement = Placement::new(photo.width(), photo.height(), side)
            .map_err(|reason| ModelError::BadImage { index, reason })?;
        let mut canvas = RgbImage::from_pixel(side, side, Rgb([255; 3]));
        let (x, y) = (i64::from(placement.pad_left), i64::from(placement.pad_top));
        if photo.dimensions() == placement.resized {
            imageops::replace(&mut canvas, *photo, x, y);
        } else {
            let resized = imageops::resize(
                *photo,
                placement.resized.0,
                placement.resized.1,
                FilterType::CatmullRom,
            );
            imageops::replace(&mut canvas, &resized, x, y);
        }
        data.extend(rgb_to_chw(&canvas).data);
        placements.push(placement);
    }
    let tensor = TensorF32::new(vec![1, photos.len(), 3, side as usize, side as usize], data)?;
    Ok((tensor, placements))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placement_follows_spec() {
        let p = Placement::new(640, 480, 518).unwrap();
        // round(480 * 518 / 640 / 14) * 14 = round(27.75) * 14 = 392.
        assert_eq!(p.resized, (518, 392));
        assert_eq!((p.pad_left, p.pad_top), (0, 63));
        let p = Placement::new(480, 640, 518).unwrap();
        assert_eq!(p.resized, (392, 518));
        assert_eq!((p.pad_left, p.pad_top), (63, 0));
        assert!(p.contains(63, 0) && !p.contains(62, 0) && !p.contains(455, 10));
        assert!(Placement::new(0, 10, 518).is_err());
        assert!(Placement::new(10, 10, 500).is_err());
    }

    #[test]
    fn a_photo_at_the_model_size_is_copied_exactly_and_padded_white() {
        let mut photo = RgbImage::from_pixel(518, 392, Rgb([0, 51, 255]));
        photo.put_pixel(5, 7, Rgb([255, 0, 0]));
        let (t, placements) = photos_to_tensor(&[&photo, &photo], 518).unwrap();
        assert_eq!(t.shape, vec![1, 2, 3, 518, 518]);
        assert_eq!(placements[1].pad_top, 63);
        let plane = 518 * 518;
        let at = |view: usize, c: usize, u: usize, v: usize| {
            t.data[view * 3 * plane + c * plane + v * 518 + u]
        };
        assert_eq!(at(0, 0, 0, 0), 1.0, "padding is white");
        assert_eq!(at(1, 1, 10, 63), 0.2);
        assert_eq!(at(1, 2, 10, 63 + 391), 1.0);
        assert_eq!(at(0, 0, 5, 70), 1.0);
        assert_eq!(at(0, 1, 5, 70), 0.0);
        assert_eq!(at(0, 2, 10, 454), 1.0, "below the content: padding");
        assert_eq!(at(0, 1, 10, 455), 1.0);
    }

    #[test]
    fn other_sizes_are_resized() {
        let photo = RgbImage::from_pixel(320, 240, Rgb([128, 128, 128]));
        let (t, placements) = photos_to_tensor(&[&photo], 518).unwrap();
        assert_eq!(placements[0].resized, (518, 392));
        let v = t.data[518 * 200 + 200];
        assert!((v - 128.0 / 255.0).abs() < 1e-6, "{v}");
    }
}
