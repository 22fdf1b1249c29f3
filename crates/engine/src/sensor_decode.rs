//! Sensor messages decoded at the engine's edge into the reconstruction's typed inputs:
//! depth images (REP-118) into [`DepthImage`] in metres, `CameraInfo` (REP-104) into
//! [`PinholeIntrinsics`], and the two with a pose into a [`DepthView`].
//!
//! REP-118 defines the two depth encodings ROS drivers publish: 16-bit unsigned millimetres
//! with 0 meaning "no measurement", and 32-bit float metres with NaN (and, from some drivers,
//! +-inf or 0) meaning the same. Both become metres in single precision, with every invalid
//! measurement stored as NaN so the back-projection has one test. Rows may be padded
//! (`step` > `width * bytes_per_pixel`) and the byte order is given by `is_bigendian`.
//! Only the camera matrix `K` of a `CameraInfo` is read (see
//! [`fpl_reconstruction::intrinsics`]). Camera images become RGB photos for the learned
//! backends: raw `rgb8`, `bgr8`, `rgba8`, `bgra8`, `mono8`, or compressed PNG / JPEG with the
//! EXIF orientation applied and alpha composited on white (method.md §1.1).

use fpl_core::floorplan::{RawImage, composite_on_white, decode_bounded, floorplan_from_raw};
use fpl_core::frames::Rigid3;
use fpl_msgs::sensor_msgs::{CameraInfo, CompressedImage, Image};
use fpl_reconstruction::{
    DepthImage, DepthView, PinholeIntrinsics, ReconstructionError, SUPPORTED_DEPTH_ENCODINGS,
};
use image::RgbImage;

/// Millimetres per metre, for `16UC1`.
const MM_PER_M: f32 = 1000.0;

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

/// Reads and checks the intrinsics of a `CameraInfo` (K row-major; distortion ignored, see
/// the module doc).
pub fn intrinsics_from_camera_info(
    info: &CameraInfo,
) -> Result<PinholeIntrinsics, ReconstructionError> {
    let [fx, _, cx, _, fy, cy, _, _, _] = info.k;
    let intrinsics = PinholeIntrinsics {
        width: info.width,
        height: info.height,
        fx,
        fy,
        cx,
        cy,
    };
    intrinsics.validate()?;
    Ok(intrinsics)
}

/// Decodes a depth `Image` with its `CameraInfo` into a view stamped with the image's
/// header; the two must have the same size.
pub fn view_from_messages(
    image: &Image,
    info: &CameraInfo,
    odom_from_camera: Rigid3,
) -> Result<DepthView, ReconstructionError> {
    let intrinsics = intrinsics_from_camera_info(info)?;
    let depth = depth_from_image(image)?;
    let view = DepthView {
        stamp_ns: image.header.stamp.as_nanos(),
        depth,
        intrinsics,
        odom_from_camera,
    };
    view.check(0)?;
    Ok(view)
}

/// An RGB photo from a raw camera image (`rgb8`, `bgr8`, `rgba8`, `bgra8`, `mono8`).
pub fn photo_from_image(image: &Image) -> Result<RgbImage, ReconstructionError> {
    let step = usize::try_from(image.step).unwrap_or(usize::MAX);
    floorplan_from_raw(&RawImage {
        width: image.width,
        height: image.height,
        encoding: &image.encoding,
        step,
        data: &image.data,
    })
    .map_err(|e| ReconstructionError::Photo {
        reason: e.to_string(),
    })
}

/// An RGB photo from a compressed camera image (PNG or JPEG), EXIF orientation applied.
pub fn photo_from_compressed(image: &CompressedImage) -> Result<RgbImage, ReconstructionError> {
    let fail = |reason: String| ReconstructionError::Photo { reason };
    let decoded = decode_bounded(&image.data, true)
        .map_err(|e| fail(format!("format {:?}: {e}", image.format)))?;
    let rgb = composite_on_white(&decoded);
    if rgb.width() == 0 || rgb.height() == 0 {
        return Err(fail("the image is empty".into()));
    }
    Ok(rgb)
}

#[cfg(test)]
mod depth_tests {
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

#[cfg(test)]
mod intrinsics_tests {
    use super::*;

    fn info(k: [f64; 9], width: u32, height: u32) -> CameraInfo {
        CameraInfo {
            width,
            height,
            k,
            distortion_model: "plumb_bob".into(),
            d: vec![0.1, -0.2, 0.0, 0.0, 0.0],
            ..CameraInfo::default()
        }
    }

    const K: [f64; 9] = [525.0, 0.0, 319.5, 0.0, 520.0, 239.5, 0.0, 0.0, 1.0];

    #[test]
    fn reads_k_row_major() {
        let got = intrinsics_from_camera_info(&info(K, 640, 480)).unwrap();
        assert_eq!(
            got,
            PinholeIntrinsics {
                width: 640,
                height: 480,
                fx: 525.0,
                fy: 520.0,
                cx: 319.5,
                cy: 239.5,
            }
        );
    }

    #[test]
    fn rejects_bad_focal_lengths_principal_points_and_sizes() {
        let with = |i: usize, v: f64| {
            let mut k = K;
            k[i] = v;
            intrinsics_from_camera_info(&info(k, 640, 480))
        };
        assert_eq!(
            with(0, 0.0),
            Err(ReconstructionError::InvalidFocalLength {
                name: "fx",
                value: 0.0
            })
        );
        assert!(matches!(
            with(4, f64::NAN),
            Err(ReconstructionError::InvalidFocalLength { name: "fy", .. })
        ));
        assert!(matches!(
            with(0, -3.0),
            Err(ReconstructionError::InvalidFocalLength { name: "fx", .. })
        ));
        assert!(matches!(
            with(5, f64::INFINITY),
            Err(ReconstructionError::InvalidPrincipalPoint { name: "cy", .. })
        ));
        assert_eq!(
            intrinsics_from_camera_info(&info(K, 0, 480)),
            Err(ReconstructionError::EmptyImage {
                what: "camera info",
                width: 0,
                height: 480
            })
        );
        assert!(intrinsics_from_camera_info(&CameraInfo::default()).is_err());
    }
}

#[cfg(test)]
mod view_tests {
    use super::*;

    use fpl_msgs::builtin_interfaces::Time;

    fn messages(depth_width: u32) -> (Image, CameraInfo) {
        let mut image = Image {
            encoding: "16UC1".into(),
            width: depth_width,
            height: 2,
            step: depth_width * 2,
            data: vec![0x10; depth_width as usize * 4],
            ..Image::default()
        };
        image.header.stamp = Time {
            sec: 12,
            nanosec: 345,
        };
        let info = CameraInfo {
            width: 3,
            height: 2,
            k: [100.0, 0.0, 1.0, 0.0, 100.0, 0.5, 0.0, 0.0, 1.0],
            ..CameraInfo::default()
        };
        (image, info)
    }

    #[test]
    fn builds_a_view_stamped_with_the_image() {
        let (image, info) = messages(3);
        let view = view_from_messages(&image, &info, Rigid3::identity()).unwrap();
        assert_eq!(view.stamp_ns, 12_000_000_345);
        assert_eq!(view.depth.valid_count(), 6);
        assert_eq!(view.intrinsics.fx, 100.0);
    }

    #[test]
    fn rejects_a_size_mismatch_and_a_non_finite_pose() {
        let (image, info) = messages(4);
        assert_eq!(
            view_from_messages(&image, &info, Rigid3::identity()),
            Err(ReconstructionError::SizeMismatch {
                view: 0,
                depth_width: 4,
                depth_height: 2,
                info_width: 3,
                info_height: 2
            })
        );
        let (image, info) = messages(3);
        let mut pose = Rigid3::identity();
        pose.translation.vector.x = f64::NAN;
        assert_eq!(
            view_from_messages(&image, &info, pose),
            Err(ReconstructionError::NonFinitePose { view: 0 })
        );
    }
}
