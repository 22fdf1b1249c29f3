//! Floorplans from raw pixels, as a ROS `sensor_msgs/Image` carries them (method.md §3.1).
//!
//! A `sensor_msgs/Image` has `width`, `height`, an `encoding` string, `step` (the row stride in
//! bytes, which may include padding) and `data`. This module reads the 8-bit encodings a
//! floorplan topic may use (`rgb8`, `bgr8`, `rgba8`, `bgra8`, `mono8`, names as in
//! `sensor_msgs/image_encodings.hpp`) into RGB8, compositing alpha on white exactly as
//! [`super::decode_floorplan`] does.

use super::FloorplanError;
use image::{Rgb, RgbImage};
use std::str::FromStr;

/// The pixel layouts a floorplan image message may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PixelEncoding {
    /// Red, green, blue, one byte each.
    Rgb8,
    /// Blue, green, red.
    Bgr8,
    /// Red, green, blue, alpha.
    Rgba8,
    /// Blue, green, red, alpha.
    Bgra8,
    /// One gray byte.
    Mono8,
}

impl PixelEncoding {
    /// Bytes per pixel.
    pub fn bytes_per_pixel(self) -> usize {
        match self {
            Self::Rgb8 | Self::Bgr8 => 3,
            Self::Rgba8 | Self::Bgra8 => 4,
            Self::Mono8 => 1,
        }
    }

    /// One pixel's bytes to RGB8 (alpha composited on white).
    fn to_rgb(self, px: &[u8]) -> Option<[u8; 3]> {
        let rgba = match self {
            Self::Rgb8 => [*px.first()?, *px.get(1)?, *px.get(2)?, 255],
            Self::Bgr8 => [*px.get(2)?, *px.get(1)?, *px.first()?, 255],
            Self::Rgba8 => [*px.first()?, *px.get(1)?, *px.get(2)?, *px.get(3)?],
            Self::Bgra8 => [*px.get(2)?, *px.get(1)?, *px.first()?, *px.get(3)?],
            Self::Mono8 => {
                let g = *px.first()?;
                [g, g, g, 255]
            }
        };
        let a = u32::from(rgba[3]);
        let blend = |c: u8| ((a * u32::from(c) + (255 - a) * 255 + 127) / 255) as u8;
        Some([blend(rgba[0]), blend(rgba[1]), blend(rgba[2])])
    }
}

impl FromStr for PixelEncoding {
    type Err = FloorplanError;

    fn from_str(encoding: &str) -> Result<Self, Self::Err> {
        match encoding {
            "rgb8" => Ok(Self::Rgb8),
            "bgr8" => Ok(Self::Bgr8),
            "rgba8" => Ok(Self::Rgba8),
            "bgra8" => Ok(Self::Bgra8),
            "mono8" => Ok(Self::Mono8),
            other => Err(FloorplanError::UnknownEncoding {
                encoding: other.to_owned(),
            }),
        }
    }
}

/// The fields of a `sensor_msgs/Image` that describe its pixels.
#[derive(Debug, Clone, Copy)]
pub struct RawImage<'a> {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The ROS encoding string (`rgb8`, `bgr8`, `rgba8`, `bgra8`, `mono8`).
    pub encoding: &'a str,
    /// Row stride in bytes (at least `width * bytes_per_pixel`).
    pub step: usize,
    /// Row-major pixel bytes, `step` bytes per row.
    pub data: &'a [u8],
}

/// Builds an RGB8 floorplan from raw message pixels.
///
/// The buffer must hold `(height - 1) * step + width * bytes_per_pixel` bytes: the padding
/// after the last row may be missing (ROS publishers send `step * height`).
pub fn floorplan_from_raw(raw: &RawImage<'_>) -> Result<RgbImage, FloorplanError> {
    let encoding: PixelEncoding = raw.encoding.parse()?;
    if raw.width == 0 || raw.height == 0 {
        return Err(FloorplanError::Empty {
            width: raw.width,
            height: raw.height,
        });
    }
    let bpp = encoding.bytes_per_pixel();
    let overflow = || FloorplanError::SizeOverflow {
        width: raw.width,
        height: raw.height,
        step: raw.step,
    };
    let row_bytes = (raw.width as usize).checked_mul(bpp).ok_or_else(overflow)?;
    if raw.step < row_bytes {
        return Err(FloorplanError::StepTooSmall {
            step: raw.step,
            required: row_bytes,
        });
    }
    let required = (raw.height as usize - 1)
        .checked_mul(raw.step)
        .and_then(|n| n.checked_add(row_bytes))
        .ok_or_else(overflow)?;
    if raw.data.len() < required {
        return Err(FloorplanError::BufferTooShort {
            got: raw.data.len(),
            required,
        });
    }
    let mut out = RgbImage::new(raw.width, raw.height);
    for (y, row_out) in out.rows_mut().enumerate() {
        let start = y * raw.step;
        let row_in = raw.data.get(start..start + row_bytes).unwrap_or_default();
        for (dst, px) in row_out.zip(row_in.chunks_exact(bpp)) {
            *dst = Rgb(encoding.to_rgb(px).unwrap_or([255; 3]));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn raw<'a>(w: u32, h: u32, enc: &'a str, step: usize, data: &'a [u8]) -> RawImage<'a> {
        RawImage {
            width: w,
            height: h,
            encoding: enc,
            step,
            data,
        }
    }

    #[test]
    fn every_encoding_gives_the_same_colour() {
        let cases: [(&str, Vec<u8>); 4] = [
            ("rgb8", vec![10, 20, 30]),
            ("bgr8", vec![30, 20, 10]),
            ("rgba8", vec![10, 20, 30, 255]),
            ("bgra8", vec![30, 20, 10, 255]),
        ];
        for (enc, px) in cases {
            let img = floorplan_from_raw(&raw(1, 1, enc, px.len(), &px)).unwrap();
            assert_eq!(img.get_pixel(0, 0).0, [10, 20, 30], "{enc}");
        }
        let img = floorplan_from_raw(&raw(2, 1, "mono8", 2, &[7, 250])).unwrap();
        assert_eq!(img.get_pixel(0, 0).0, [7; 3]);
        assert_eq!(img.get_pixel(1, 0).0, [250; 3]);
    }

    #[test]
    fn alpha_is_composited_on_white() {
        let px = [0, 0, 0, 0, 0, 0, 0, 102];
        let img = floorplan_from_raw(&raw(2, 1, "bgra8", 8, &px)).unwrap();
        assert_eq!(img.get_pixel(0, 0).0, [255; 3]);
        assert_eq!(img.get_pixel(1, 0).0, [153; 3]);
    }

    #[test]
    fn row_padding_is_skipped() {
        // 2 x 2 rgb8 with step 8 (2 bytes of padding per row, 0xEE), last row unpadded.
        let data = [1, 2, 3, 4, 5, 6, 0xEE, 0xEE, 7, 8, 9, 10, 11, 12];
        let img = floorplan_from_raw(&raw(2, 2, "rgb8", 8, &data)).unwrap();
        assert_eq!(img.get_pixel(1, 0).0, [4, 5, 6]);
        assert_eq!(img.get_pixel(0, 1).0, [7, 8, 9]);
        assert_eq!(img.get_pixel(1, 1).0, [10, 11, 12]);
    }

    #[test]
    fn bad_messages_are_typed_errors() {
        assert!(matches!(
            floorplan_from_raw(&raw(1, 1, "32FC1", 4, &[0; 4])),
            Err(FloorplanError::UnknownEncoding { encoding }) if encoding == "32FC1"
        ));
        assert!(matches!(
            floorplan_from_raw(&raw(4, 1, "rgb8", 6, &[0; 12])),
            Err(FloorplanError::StepTooSmall {
                step: 6,
                required: 12
            })
        ));
        assert!(matches!(
            floorplan_from_raw(&raw(2, 2, "rgb8", 6, &[0; 11])),
            Err(FloorplanError::BufferTooShort {
                got: 11,
                required: 12
            })
        ));
        // A 65535 x 65535 rgba8 header over 16 bytes: refused before the image is made.
        assert!(matches!(
            floorplan_from_raw(&raw(65_535, 65_535, "rgba8", 65_535 * 4, &[0; 16])),
            Err(FloorplanError::BufferTooShort { got: 16, required })
                if required == 65_534 * 65_535 * 4 + 65_535 * 4
        ));
        assert!(matches!(
            floorplan_from_raw(&raw(0, 2, "mono8", 0, &[])),
            Err(FloorplanError::Empty {
                width: 0,
                height: 2
            })
        ));
        assert!(matches!(
            floorplan_from_raw(&raw(2, u32::MAX, "rgb8", usize::MAX / 2, &[])),
            Err(FloorplanError::SizeOverflow { .. })
        ));
    }
}
