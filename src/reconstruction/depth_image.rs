//! Depth images from `sensor_msgs/Image` (REP-118): `16UC1` millimetres or `32FC1` metres.
//!
//! REP-118 defines the two depth encodings ROS drivers publish: 16-bit unsigned millimetres
//! with 0 meaning "no measurement", and 32-bit float metres with NaN (and, from some drivers,
//! +-inf or 0) meaning the same. Both become metres in single precision, with every invalid
//! measurement stored as NaN so the back-projection has one test. Rows may be padded
//! (`step` > `width * bytes_per_pixel`) and the byte order is given by `is_bigendian`.

use super::ReconstructionError;
use super::error::SUPPORTED_DEPTH_ENCODINGS;
use crate::messages::sensor_msgs::Image;

/// Millimetres per metre, for `16UC1`.
const MM_PER_M: f32 = 1000.0;

/// A depth image in metres, row-major; NaN marks pixels without a valid measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// `width * height` depths along the optical axis (z, not ray length), metres.
    pub depth_m: Vec<f32>,
}

impl DepthImage {
    /// Builds an image, checking that `depth_m` has `width * height` values.
    pub fn new(width: u32, height: u32, depth_m: Vec<f32>) -> Result<Self, ReconstructionError> {
        let image = Self {
            width,
            height,
            depth_m,
        };
        image.check()?;
        Ok(image)
    }

    /// Checks the invariant of [`DepthImage::new`] (the fields are public).
    pub fn check(&self) -> Result<(), ReconstructionError> {
        let expected = usize::try_from(u64::from(self.width) * u64::from(self.height)).ok();
        if expected == Some(self.depth_m.len()) {
            Ok(())
        } else {
            Err(ReconstructionError::DepthLengthMismatch {
                got: self.depth_m.len(),
                width: self.width,
                height: self.height,
            })
        }
    }

    /// The depth at column `u`, row `v`; `None` outside the image.
    pub fn get(&self, u: u32, v: u32) -> Option<f32> {
        if u >= self.width || v >= self.height {
            return None;
        }
        let index = usize::try_from(u64::from(v) * u64::from(self.width) + u64::from(u)).ok()?;
        self.depth_m.get(index).copied()
    }

    /// Number of pixels with a valid (finite) depth.
    pub fn valid_count(&self) -> usize {
        self.depth_m.iter().filter(|d| d.is_finite()).count()
    }
}

/// The two encodings and how to read one pixel of each.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum DepthEncoding {
    /// `16UC1`: u16 millimetres, 0 invalid.
    Millimetres16,
    /// `32FC1`: f32 metres; NaN, inf and <= 0 invalid.
    Metres32,
}

impl DepthEncoding {
    fn parse(encoding: &str) -> Result<Self, ReconstructionError> {
        match encoding {
            "16UC1" => Ok(Self::Millimetres16),
            "32FC1" => Ok(Self::Metres32),
            other => Err(ReconstructionError::UnsupportedEncoding {
                encoding: other.to_string(),
                supported: SUPPORTED_DEPTH_ENCODINGS,
            }),
        }
    }

    fn bytes_per_pixel(self) -> usize {
        match self {
            Self::Millimetres16 => 2,
            Self::Metres32 => 4,
        }
    }

    /// Decodes one pixel's bytes (of length `bytes_per_pixel`) to metres or NaN.
    fn decode(self, bytes: &[u8], big_endian: bool) -> f32 {
        match self {
            Self::Millimetres16 => {
                let raw = [bytes.first(), bytes.get(1)].map(|b| b.copied().unwrap_or(0));
                let mm = if big_endian {
                    u16::from_be_bytes(raw)
                } else {
                    u16::from_le_bytes(raw)
                };
                if mm == 0 {
                    f32::NAN
                } else {
                    f32::from(mm) / MM_PER_M
                }
            }
            Self::Metres32 => {
                let raw = [0, 1, 2, 3].map(|i| bytes.get(i).copied().unwrap_or(0));
                let m = if big_endian {
                    f32::from_be_bytes(raw)
                } else {
                    f32::from_le_bytes(raw)
                };
                if m.is_finite() && m > 0.0 {
                    m
                } else {
                    f32::NAN
                }
            }
        }
    }
}

/// Decodes a depth `Image` (`16UC1` or `32FC1`) to metres, NaN where invalid.
pub fn depth_from_image(image: &Image) -> Result<DepthImage, ReconstructionError> {
    let encoding = DepthEncoding::parse(&image.encoding)?;
    let (width, height) = (image.width, image.height);
    if width == 0 || height == 0 {
        return Err(ReconstructionError::EmptyImage {
            what: "depth image",
            width,
            height,
        });
    }
    let bytes_per_pixel = encoding.bytes_per_pixel();
    let row_bytes = width as usize * bytes_per_pixel;
    let step = image.step as usize;
    if step < row_bytes {
        return Err(ReconstructionError::StepTooSmall {
            step: image.step,
            width,
            bytes_per_pixel,
        });
    }
    // The last row need not carry its padding.
    let required = step
        .checked_mul(height as usize - 1)
        .and_then(|n| n.checked_add(row_bytes));
    if required.is_none_or(|r| image.data.len() < r) {
        return Err(ReconstructionError::ShortBuffer {
            got: image.data.len(),
            required: required.unwrap_or(usize::MAX),
            width,
            height,
            step: image.step,
        });
    }
    let big_endian = image.is_bigendian != 0;
    let mut depth_m = Vec::with_capacity(width as usize * height as usize);
    for row in image.data.chunks(step).take(height as usize) {
        let pixels = row.get(..row_bytes).unwrap_or(row);
        depth_m.extend(
            pixels
                .chunks_exact(bytes_per_pixel)
                .map(|px| encoding.decode(px, big_endian)),
        );
    }
    DepthImage::new(width, height, depth_m)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(encoding: &str, width: u32, height: u32, step: u32, data: Vec<u8>) -> Image {
        Image {
            encoding: encoding.into(),
            width,
            height,
            step,
            data,
            ..Image::default()
        }
    }

    /// Rows of u16 millimetres, each padded with `pad` bytes of 0xAB.
    fn mm_rows(rows: &[&[u16]], pad: usize, big_endian: bool) -> Vec<u8> {
        let mut out = Vec::new();
        for row in rows {
            for v in *row {
                out.extend(if big_endian {
                    v.to_be_bytes()
                } else {
                    v.to_le_bytes()
                });
            }
            out.extend(std::iter::repeat_n(0xAB, pad));
        }
        out
    }

    fn assert_depths(got: &DepthImage, expected: &[f32]) {
        assert_eq!(got.depth_m.len(), expected.len());
        for (g, e) in got.depth_m.iter().zip(expected) {
            if e.is_nan() {
                assert!(g.is_nan(), "{g} should be invalid");
            } else {
                assert_eq!(g, e);
            }
        }
    }

    #[test]
    fn decodes_16uc1_with_padding_and_invalid_pixels() {
        for big_endian in [false, true] {
            let data = mm_rows(&[&[1000, 0, 2500], &[65535, 1, 0]], 2, big_endian);
            let mut msg = image("16UC1", 3, 2, 8, data);
            msg.is_bigendian = u8::from(big_endian);
            let depth = depth_from_image(&msg).unwrap();
            assert_eq!((depth.width, depth.height), (3, 2));
            assert_depths(&depth, &[1.0, f32::NAN, 2.5, 65.535, 0.001, f32::NAN]);
            assert_eq!(depth.valid_count(), 4);
            assert_eq!(depth.get(0, 1), Some(65.535));
            assert_eq!(depth.get(3, 0), None);
        }
    }

    #[test]
    fn decodes_32fc1_with_padding_and_invalid_pixels() {
        let values = [
            1.25f32,
            f32::NAN,
            f32::INFINITY,
            0.0,
            -2.0,
            7.5,
            f32::NEG_INFINITY,
            0.5,
        ];
        for big_endian in [false, true] {
            let mut data = Vec::new();
            for row in values.chunks(4) {
                for v in row {
                    data.extend(if big_endian {
                        v.to_be_bytes()
                    } else {
                        v.to_le_bytes()
                    });
                }
                data.extend([0u8; 4]);
            }
            let mut msg = image("32FC1", 4, 2, 20, data);
            msg.is_bigendian = u8::from(big_endian);
            let depth = depth_from_image(&msg).unwrap();
            let nan = f32::NAN;
            assert_depths(&depth, &[1.25, nan, nan, nan, nan, 7.5, nan, 0.5]);
        }
    }

    #[test]
    fn last_row_may_omit_its_padding() {
        let mut data = mm_rows(&[&[1000, 2000], &[3000, 4000]], 4, false);
        data.truncate(data.len() - 4);
        let depth = depth_from_image(&image("16UC1", 2, 2, 8, data)).unwrap();
        assert_depths(&depth, &[1.0, 2.0, 3.0, 4.0]);
    }

    #[test]
    fn rejects_short_buffers_small_steps_empty_sizes_and_other_encodings() {
        let data = mm_rows(&[&[1000, 2000], &[3000, 4000]], 0, false);
        let short = image("16UC1", 2, 2, 4, data[..7].to_vec());
        assert_eq!(
            depth_from_image(&short),
            Err(ReconstructionError::ShortBuffer {
                got: 7,
                required: 8,
                width: 2,
                height: 2,
                step: 4
            })
        );
        // A header claiming 2^62 pixels over eight bytes: refused before any allocation.
        let huge = image("32FC1", u32::MAX / 4, u32::MAX, u32::MAX, data.clone());
        assert!(matches!(
            depth_from_image(&huge),
            Err(ReconstructionError::ShortBuffer { got: 8, .. })
        ));
        let narrow = image("16UC1", 2, 2, 3, data.clone());
        assert!(matches!(
            depth_from_image(&narrow),
            Err(ReconstructionError::StepTooSmall { step: 3, .. })
        ));
        let empty = image("32FC1", 0, 2, 0, Vec::new());
        assert!(matches!(
            depth_from_image(&empty),
            Err(ReconstructionError::EmptyImage { width: 0, .. })
        ));
        let rgb = image("rgb8", 2, 2, 6, vec![0; 12]);
        let err = depth_from_image(&rgb).unwrap_err();
        assert_eq!(
            err,
            ReconstructionError::UnsupportedEncoding {
                encoding: "rgb8".into(),
                supported: SUPPORTED_DEPTH_ENCODINGS
            }
        );
        let text = err.to_string();
        assert!(text.contains("rgb8") && text.contains("16UC1") && text.contains("32FC1"));
    }

    #[test]
    fn new_checks_the_length() {
        assert!(DepthImage::new(2, 2, vec![1.0; 4]).is_ok());
        assert_eq!(
            DepthImage::new(2, 2, vec![1.0; 3]),
            Err(ReconstructionError::DepthLengthMismatch {
                got: 3,
                width: 2,
                height: 2
            })
        );
    }
}
