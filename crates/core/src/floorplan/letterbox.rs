//! Letterboxing a floorplan to the matcher's square input, and the mapping back (method.md §1.4).
//!
//! The authors resize the drawing with PIL's BICUBIC filter so that `max(w, h) = 512`
//! (`w' = round(w * 512 / max(w, h))`, Python's round-half-to-even), then paste it on a white
//! 512 x 512 canvas at `((512 - w') // 2, (512 - h') // 2)`. The `image` crate's `CatmullRom`
//! filter is the same cubic kernel (a = -0.5), widened by the scale factor when shrinking as
//! PIL does.
//!
//! Both resamplers map pixel edges to pixel edges, so in continuous pixel coordinates (pixel
//! centres at +0.5) the letterbox is `p_box = scale * p_orig + (off_x, off_y)` with
//! `scale = 512 / max(w, h)`, exact along the long side. Along the short side the resampler's
//! own scale is `h' / h`, which differs by the rounding of `h'`: at most 0.5 px at the far edge.

use super::FloorplanError;
use crate::frames::Sim2;
use image::imageops::{self, FilterType};
use image::{Rgb, RgbImage};
use nalgebra::{Point2, Vector2};

pub use crate::CANVAS_PX;

/// Letterbox parameters; `Default` is method.md §1.4.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LetterboxParams {
    /// Side of the square canvas in pixels (512).
    pub size_px: u32,
}

impl Default for LetterboxParams {
    fn default() -> Self {
        Self { size_px: CANVAS_PX }
    }
}

impl LetterboxParams {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), FloorplanError> {
        if self.size_px == 0 || self.size_px > 16384 {
            return Err(FloorplanError::InvalidParams {
                reason: format!("size_px = {} is outside 1..=16384", self.size_px),
            });
        }
        Ok(())
    }
}

/// Where an original drawing lies in its letterboxed square.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Letterbox {
    /// Side of the square canvas in pixels.
    pub size_px: u32,
    /// Letterboxed pixels per original pixel, `size_px / max(w, h)`.
    pub scale: f64,
    /// Column of the canvas where the resized drawing starts.
    pub off_x: u32,
    /// Row of the canvas where the resized drawing starts.
    pub off_y: u32,
    /// Width of the resized drawing on the canvas.
    pub resized_width: u32,
    /// Height of the resized drawing on the canvas.
    pub resized_height: u32,
    /// Width of the original drawing.
    pub original_width: u32,
    /// Height of the original drawing.
    pub original_height: u32,
}

/// A letterboxed floorplan and its mapping to the original.
#[derive(Debug, Clone)]
pub struct LetterboxedFloorplan {
    /// The `size_px` x `size_px` RGB canvas.
    pub image: RgbImage,
    /// Placement of the drawing on the canvas.
    pub letterbox: Letterbox,
}

impl Letterbox {
    /// The placement of a `width` x `height` drawing on a `size_px` square.
    pub fn new(width: u32, height: u32, size_px: u32) -> Result<Self, FloorplanError> {
        LetterboxParams { size_px }.validate()?;
        if width == 0 || height == 0 {
            return Err(FloorplanError::Empty { width, height });
        }
        let long = width.max(height);
        let resized = |side: u32| -> u32 {
            let exact = f64::from(side) * f64::from(size_px) / f64::from(long);
            (exact.round_ties_even() as u32).clamp(1, size_px)
        };
        let (resized_width, resized_height) = (resized(width), resized(height));
        Ok(Self {
            size_px,
            scale: f64::from(size_px) / f64::from(long),
            off_x: (size_px - resized_width) / 2,
            off_y: (size_px - resized_height) / 2,
            resized_width,
            resized_height,
            original_width: width,
            original_height: height,
        })
    }

    /// `p_box = scale * p_orig + (off_x, off_y)`, continuous pixel coordinates.
    pub fn letterboxed_from_original(&self) -> Sim2 {
        Sim2::new(
            self.scale,
            0.0,
            Vector2::new(f64::from(self.off_x), f64::from(self.off_y)),
        )
    }

    /// `p_orig = (p_box - (off_x, off_y)) / scale`, the inverse of
    /// [`Self::letterboxed_from_original`].
    pub fn original_from_letterboxed(&self) -> Sim2 {
        let inv = 1.0 / self.scale;
        Sim2::new(
            inv,
            0.0,
            Vector2::new(-f64::from(self.off_x) * inv, -f64::from(self.off_y) * inv),
        )
    }

    /// Maps an original pixel coordinate into the letterboxed canvas.
    pub fn to_letterboxed(&self, original: &Point2<f64>) -> Point2<f64> {
        self.letterboxed_from_original().apply(original)
    }

    /// Maps a letterboxed pixel coordinate back to the original drawing.
    pub fn to_original(&self, letterboxed: &Point2<f64>) -> Point2<f64> {
        self.original_from_letterboxed().apply(letterboxed)
    }

    /// True when a letterboxed coordinate falls on the drawing rather than the padding.
    pub fn contains_letterboxed(&self, p: &Point2<f64>) -> bool {
        let (x0, y0) = (f64::from(self.off_x), f64::from(self.off_y));
        (x0..x0 + f64::from(self.resized_width)).contains(&p.x)
            && (y0..y0 + f64::from(self.resized_height)).contains(&p.y)
    }
}

/// Resizes a drawing bicubically so its long side is `size_px` and pastes it centred on a
/// white square canvas (method.md §1.4).
pub fn letterbox(
    image: &RgbImage,
    params: &LetterboxParams,
) -> Result<LetterboxedFloorplan, FloorplanError> {
    params.validate()?;
    let placement = Letterbox::new(image.width(), image.height(), params.size_px)?;
    let mut canvas = RgbImage::from_pixel(params.size_px, params.size_px, Rgb([255; 3]));
    if image.dimensions() == (placement.resized_width, placement.resized_height) {
        imageops::replace(
            &mut canvas,
            image,
            placement.off_x.into(),
            placement.off_y.into(),
        );
    } else {
        let resized = imageops::resize(
            image,
            placement.resized_width,
            placement.resized_height,
            FilterType::CatmullRom,
        );
        imageops::replace(
            &mut canvas,
            &resized,
            placement.off_x.into(),
            placement.off_y.into(),
        );
    }
    Ok(LetterboxedFloorplan {
        image: canvas,
        letterbox: placement,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn landscape_placement_matches_spec() {
        // 9600 x 6784: h' = round(6784 * 512 / 9600) = round(361.81) = 362, off_y = 75.
        let b = Letterbox::new(9600, 6784, 512).unwrap();
        assert_eq!((b.resized_width, b.resized_height), (512, 362));
        assert_eq!((b.off_x, b.off_y), (0, 75));
        assert!((b.scale - 512.0 / 9600.0).abs() < 1e-15);
        // Portrait, odd padding: 100 x 301 -> w' = round(170.08) = 170, off_x = 171.
        let b = Letterbox::new(100, 301, 512).unwrap();
        assert_eq!(
            (b.resized_width, b.resized_height, b.off_x, b.off_y),
            (170, 512, 171, 0)
        );
    }

    #[test]
    fn rounding_is_half_to_even_and_never_zero() {
        // 3 * 512 / 1024 = 1.5 -> 2; 5 * 512 / 1024 = 2.5 -> 2 (Python round).
        assert_eq!(Letterbox::new(1024, 3, 512).unwrap().resized_height, 2);
        assert_eq!(Letterbox::new(1024, 5, 512).unwrap().resized_height, 2);
        assert_eq!(Letterbox::new(100_000, 1, 512).unwrap().resized_height, 1);
    }

    #[test]
    fn degenerate_inputs_are_errors() {
        assert!(matches!(
            Letterbox::new(0, 5, 512),
            Err(FloorplanError::Empty { .. })
        ));
        assert!(matches!(
            LetterboxParams { size_px: 0 }.validate(),
            Err(FloorplanError::InvalidParams { .. })
        ));
        let img = RgbImage::new(4, 4);
        assert!(letterbox(&img, &LetterboxParams { size_px: 0 }).is_err());
    }

    #[test]
    fn pads_white_and_keeps_content() {
        // A black 64 x 32 image -> 512 x 256 black band at rows 128..384.
        let img = RgbImage::from_pixel(64, 32, Rgb([0; 3]));
        let out = letterbox(&img, &LetterboxParams::default()).unwrap();
        assert_eq!(out.image.dimensions(), (512, 512));
        assert_eq!(out.letterbox.off_y, 128);
        assert_eq!(out.image.get_pixel(10, 127).0, [255; 3]);
        assert_eq!(out.image.get_pixel(10, 384).0, [255; 3]);
        assert_eq!(out.image.get_pixel(10, 128).0, [0; 3]);
        assert_eq!(out.image.get_pixel(300, 383).0, [0; 3]);
    }

    #[test]
    fn a_marked_pixel_lands_where_the_mapping_says() {
        // White 200 x 100 with a black 10 x 10 square centred at (150, 30) (continuous).
        let mut img = RgbImage::from_pixel(200, 100, Rgb([255; 3]));
        for y in 25..35 {
            for x in 145..155 {
                img.put_pixel(x, y, Rgb([0; 3]));
            }
        }
        let out = letterbox(&img, &LetterboxParams::default()).unwrap();
        let centre = out.letterbox.to_letterboxed(&Point2::new(150.0, 30.0));
        // scale 2.56, off_y = (512 - 256) / 2 = 128: centre at (384, 204.8).
        assert!((centre.x - 384.0).abs() < 1e-9 && (centre.y - 204.8).abs() < 1e-9);
        let px = out.image.get_pixel(centre.x as u32, centre.y as u32).0;
        assert!(px.iter().all(|&c| c < 10), "{px:?}");
        assert!(out.letterbox.contains_letterboxed(&centre));
        assert!(!out.letterbox.contains_letterboxed(&Point2::new(10.0, 10.0)));
    }

    #[test]
    fn same_size_skips_the_resize() {
        let img = RgbImage::from_fn(512, 300, |x, y| Rgb([(x % 256) as u8, (y % 256) as u8, 7]));
        let out = letterbox(&img, &LetterboxParams::default()).unwrap();
        assert_eq!(out.letterbox.off_y, 106);
        assert_eq!(out.image.get_pixel(300, 106 + 200).0, [44, 200, 7]);
    }

    proptest! {
        #[test]
        fn mappings_are_inverse(w in 1u32..20_000, h in 1u32..20_000, x in -1e4f64..1e4, y in -1e4f64..1e4) {
            let b = Letterbox::new(w, h, 512).unwrap();
            let p = Point2::new(x, y);
            let back = b.to_original(&b.to_letterboxed(&p));
            prop_assert!((back - p).norm() < 1e-9 * (1.0 + p.coords.norm()));
            let s = b.original_from_letterboxed() * b.letterboxed_from_original();
            prop_assert!((s.scale - 1.0).abs() < 1e-12 && s.translation.norm() < 1e-9);
            // The drawing's corners land on the canvas, within half a pixel of its edges.
            let far = b.to_letterboxed(&Point2::new(f64::from(w), f64::from(h)));
            prop_assert!(far.x <= 512.0 + 1e-9 && far.y <= 512.0 + 1e-9);
            let edge_x = f64::from(b.off_x + b.resized_width);
            let edge_y = f64::from(b.off_y + b.resized_height);
            // (A side that rounds to 0 px is widened to 1 px.)
            let tol = |side: u32| if side == 1 { 1.0 } else { 0.5 + 1e-9 };
            prop_assert!((far.x - edge_x).abs() <= tol(b.resized_width));
            prop_assert!((far.y - edge_y).abs() <= tol(b.resized_height));
        }
    }
}
