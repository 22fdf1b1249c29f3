//! Decoding floorplan drawings from bytes to RGB8 (method.md §1.4).
//!
//! Follows what the authors' PIL code does with a drawing: the EXIF orientation of a JPEG is
//! *not* applied, an animated GIF contributes its middle frame (index `n_frames // 2`, as
//! `Image.seek(n_frames // 2)`), and the result is converted to RGB with any alpha composited
//! on white: `out = a * c + (1 - a) * 255` with `a` the alpha in [0, 1]. PNG covers gray,
//! gray + alpha, RGB, RGBA, 16-bit channels and palettes with a `tRNS` transparency chunk (the
//! decoder expands the palette to RGBA).

use super::FloorplanError;
use image::codecs::gif::GifDecoder;
use image::{
    AnimationDecoder, DynamicImage, ImageDecoder, ImageFormat, Limits, RgbImage, RgbaImage,
};
use std::io::Cursor;

/// Decodes a PNG, JPEG or GIF floorplan to RGB8, alpha composited on white.
pub fn decode_floorplan(bytes: &[u8]) -> Result<RgbImage, FloorplanError> {
    let format = image::guess_format(bytes).map_err(|_| FloorplanError::UnknownFormat)?;
    let rgb = match format {
        ImageFormat::Png => composite_on_white(&decode_still(bytes, "PNG")?),
        ImageFormat::Jpeg => composite_on_white(&decode_still(bytes, "JPEG")?),
        ImageFormat::Gif => composite_rgba_on_white(&decode_gif_middle_frame(bytes)?),
        _ => return Err(FloorplanError::UnknownFormat),
    };
    if rgb.width() == 0 || rgb.height() == 0 {
        return Err(FloorplanError::Empty {
            width: rgb.width(),
            height: rgb.height(),
        });
    }
    Ok(rgb)
}

/// Most bytes one decoded image may take (the `image` crate's default allocation limit).
pub const MAX_DECODED_BYTES: u64 = 512 * 1024 * 1024;
/// Longest side of an image decoded from outside, pixels.
pub const MAX_SIDE_PX: u32 = 32_768;

/// The limits every image from outside is decoded under: drawings and camera photos alike.
pub fn image_limits() -> Limits {
    let mut limits = Limits::default();
    limits.max_image_width = Some(MAX_SIDE_PX);
    limits.max_image_height = Some(MAX_SIDE_PX);
    limits.max_alloc = Some(MAX_DECODED_BYTES);
    limits
}

/// Decodes a PNG or JPEG (any format the `image` crate was built with) under
/// [`image_limits`]: the size the file claims is checked before any pixel buffer is
/// allocated, so a small file that claims 65500 x 65500 pixels is refused at once. With
/// `orient`, the EXIF orientation is applied (camera photos; drawings keep theirs).
pub fn decode_bounded(bytes: &[u8], orient: bool) -> Result<DynamicImage, image::ImageError> {
    let reader = image::ImageReader::new(Cursor::new(bytes)).with_guessed_format()?;
    let mut decoder = reader.into_decoder()?;
    let limits = image_limits();
    decoder.set_limits(limits.clone())?;
    let (width, height) = decoder.dimensions();
    limits.check_dimensions(width, height)?;
    if decoder.total_bytes() > MAX_DECODED_BYTES {
        return Err(image::ImageError::Limits(
            image::error::LimitError::from_kind(image::error::LimitErrorKind::InsufficientMemory),
        ));
    }
    let orientation = if orient {
        Some(decoder.orientation()?)
    } else {
        None
    };
    let mut decoded = DynamicImage::from_decoder(decoder)?;
    if let Some(orientation) = orientation {
        decoded.apply_orientation(orientation);
    }
    Ok(decoded)
}

/// Decodes a single-image format under [`image_limits`]. The JPEG decoder leaves EXIF
/// orientation alone unless asked, as wanted here.
fn decode_still(bytes: &[u8], name: &'static str) -> Result<DynamicImage, FloorplanError> {
    decode_bounded(bytes, false).map_err(|source| FloorplanError::Decode {
        format: name,
        source,
    })
}

/// The composited frame `n_frames // 2` of a GIF. Two passes (count, then decode up to the
/// middle) keep at most one full frame in memory. The canvas size in the file is checked
/// against the same limits as the still formats before any frame is allocated
/// (the GIF decoder alone has none).
fn decode_gif_middle_frame(bytes: &[u8]) -> Result<RgbaImage, FloorplanError> {
    let gif_error = |source| FloorplanError::Decode {
        format: "GIF",
        source,
    };
    let frames = || -> Result<image::Frames<'_>, FloorplanError> {
        let mut decoder = GifDecoder::new(Cursor::new(bytes)).map_err(gif_error)?;
        decoder.set_limits(image_limits()).map_err(gif_error)?;
        Ok(decoder.into_frames())
    };
    let mut n_frames = 0usize;
    for frame in frames()? {
        frame.map_err(gif_error)?;
        n_frames += 1;
    }
    if n_frames == 0 {
        return Err(FloorplanError::NoFrames);
    }
    let middle = frames()?
        .nth(n_frames / 2)
        .ok_or(FloorplanError::NoFrames)?
        .map_err(gif_error)?;
    Ok(middle.into_buffer())
}

/// Converts any decoded image to RGB8, compositing alpha (if any) on white.
///
/// 8-bit images are composited exactly in integers (`round((a c + (255 - a) 255) / 255)`);
/// 16-bit images are composited at 16 bits and then rounded to 8 bits (`/ 257`).
pub fn composite_on_white(image: &DynamicImage) -> RgbImage {
    match image {
        DynamicImage::ImageRgba8(rgba) => composite_rgba_on_white(rgba),
        img if !img.color().has_alpha() => img.to_rgb8(),
        img if img.color().bytes_per_pixel() / img.color().channel_count() > 1 => {
            composite_rgba16_on_white(&img.to_rgba16())
        }
        img => composite_rgba_on_white(&img.to_rgba8()),
    }
}

/// Composites an RGBA8 image on white (a tight loop over the raw bytes: this runs on
/// drawings of 65 Mpx).
fn composite_rgba_on_white(rgba: &RgbaImage) -> RgbImage {
    let mut out = vec![0u8; rgba.as_raw().len() / 4 * 3];
    for (dst, src) in out.chunks_exact_mut(3).zip(rgba.as_raw().chunks_exact(4)) {
        if let ([r, g, b], [sr, sg, sb, sa]) = (dst, src) {
            let a = u32::from(*sa);
            // (x + 127) / 255 rounds x / 255 to nearest: the quotient is never exactly n + 0.5.
            let blend = |c: u8| ((a * u32::from(c) + (255 - a) * 255 + 127) / 255) as u8;
            (*r, *g, *b) = (blend(*sr), blend(*sg), blend(*sb));
        }
    }
    RgbImage::from_raw(rgba.width(), rgba.height(), out).unwrap_or_default()
}

/// Composites an RGBA16 image on white and rounds to 8 bits.
fn composite_rgba16_on_white(rgba: &image::ImageBuffer<image::Rgba<u16>, Vec<u16>>) -> RgbImage {
    let mut out = RgbImage::new(rgba.width(), rgba.height());
    for (dst, src) in out.pixels_mut().zip(rgba.pixels()) {
        let a = f64::from(src.0[3]) / 65535.0;
        for (d, &c) in dst.0.iter_mut().zip(&src.0[..3]) {
            let v16 = a * f64::from(c) + (1.0 - a) * 65535.0;
            *d = (v16 / 257.0).round().clamp(0.0, 255.0) as u8;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::floorplan::test_png::palette_png;
    use image::codecs::gif::GifEncoder;
    use image::codecs::jpeg::JpegEncoder;
    use image::codecs::png::PngEncoder;
    use image::{ExtendedColorType, Frame, ImageEncoder, Rgba};

    fn encode_png(data: &[u8], w: u32, h: u32, color: ExtendedColorType) -> Vec<u8> {
        let mut bytes = Vec::new();
        PngEncoder::new(&mut bytes)
            .write_image(data, w, h, color)
            .unwrap();
        bytes
    }

    #[test]
    fn gray_png_replicates_channels() {
        let bytes = encode_png(&[0, 100, 200, 255], 2, 2, ExtendedColorType::L8);
        let rgb = decode_floorplan(&bytes).unwrap();
        assert_eq!(rgb.dimensions(), (2, 2));
        assert_eq!(rgb.get_pixel(1, 0).0, [100, 100, 100]);
        assert_eq!(rgb.get_pixel(0, 1).0, [200, 200, 200]);
    }

    #[test]
    fn gray_alpha_png_composites_on_white() {
        // gray 0 with alpha 0, 255, 128; gray 100 with alpha 51.
        let data = [0, 0, 0, 255, 0, 128, 100, 51];
        let bytes = encode_png(&data, 4, 1, ExtendedColorType::La8);
        let rgb = decode_floorplan(&bytes).unwrap();
        assert_eq!(rgb.get_pixel(0, 0).0, [255; 3]);
        assert_eq!(rgb.get_pixel(1, 0).0, [0; 3]);
        // 128 * 0 + 127 * 255 = 32385; / 255 = 127.
        assert_eq!(rgb.get_pixel(2, 0).0, [127; 3]);
        // 51 * 100 + 204 * 255 = 57120; / 255 = 224.0
        assert_eq!(rgb.get_pixel(3, 0).0, [224; 3]);
    }

    #[test]
    fn rgba_png_transparent_areas_become_white() {
        let mut img = RgbaImage::from_pixel(4, 3, Rgba([10, 20, 30, 255]));
        img.put_pixel(0, 0, Rgba([10, 20, 30, 0]));
        img.put_pixel(3, 2, Rgba([200, 0, 50, 0]));
        img.put_pixel(1, 1, Rgba([0, 0, 0, 102])); // 40% black -> 153
        let bytes = encode_png(img.as_raw(), 4, 3, ExtendedColorType::Rgba8);
        let rgb = decode_floorplan(&bytes).unwrap();
        assert_eq!(rgb.get_pixel(0, 0).0, [255; 3]);
        assert_eq!(rgb.get_pixel(3, 2).0, [255; 3]);
        assert_eq!(rgb.get_pixel(2, 0).0, [10, 20, 30]);
        assert_eq!(rgb.get_pixel(1, 1).0, [153; 3]);
    }

    #[test]
    fn rgb_png_is_unchanged() {
        let data: Vec<u8> = (0..18).map(|i| (i * 13) as u8).collect();
        let bytes = encode_png(&data, 3, 2, ExtendedColorType::Rgb8);
        assert_eq!(decode_floorplan(&bytes).unwrap().into_raw(), data);
    }

    #[test]
    fn sixteen_bit_png_rounds_to_eight_bits() {
        // Rgb16: values 0, 257 * 100, 65535 -> 0, 100, 255.
        let words: [u16; 3] = [0, 257 * 100, 65535];
        let data: Vec<u8> = words.iter().flat_map(|w| w.to_ne_bytes()).collect();
        let bytes = encode_png(&data, 1, 1, ExtendedColorType::Rgb16);
        assert_eq!(
            decode_floorplan(&bytes).unwrap().get_pixel(0, 0).0,
            [0, 100, 255]
        );
        // Rgba16 black at half alpha -> about 128.
        let words: [u16; 4] = [0, 0, 0, 32768];
        let data: Vec<u8> = words.iter().flat_map(|w| w.to_ne_bytes()).collect();
        let bytes = encode_png(&data, 1, 1, ExtendedColorType::Rgba16);
        assert_eq!(
            decode_floorplan(&bytes).unwrap().get_pixel(0, 0).0,
            [127; 3]
        );
    }

    #[test]
    fn palette_png_with_trns_composites_transparent_entries() {
        // Palette: 0 = red (transparent), 1 = blue (opaque), 2 = black (alpha 51).
        let palette = [[255, 0, 0], [0, 0, 255], [0, 0, 0]];
        let trns = [0, 255, 51];
        let indices = [0, 1, 2, 1, 0, 0];
        let bytes = palette_png(3, 2, &palette, &trns, &indices);
        let rgb = decode_floorplan(&bytes).unwrap();
        assert_eq!(rgb.dimensions(), (3, 2));
        assert_eq!(rgb.get_pixel(0, 0).0, [255, 255, 255]);
        assert_eq!(rgb.get_pixel(1, 0).0, [0, 0, 255]);
        assert_eq!(rgb.get_pixel(2, 0).0, [204, 204, 204]);
        assert_eq!(rgb.get_pixel(0, 1).0, [0, 0, 255]);
        assert_eq!(rgb.get_pixel(2, 1).0, [255, 255, 255]);
    }

    #[test]
    fn jpeg_decodes_to_rgb() {
        let img = image::RgbImage::from_fn(16, 8, |x, _| {
            if x < 8 {
                image::Rgb([20, 20, 20])
            } else {
                image::Rgb([230, 230, 230])
            }
        });
        let mut bytes = Vec::new();
        JpegEncoder::new_with_quality(&mut bytes, 95)
            .write_image(img.as_raw(), 16, 8, ExtendedColorType::Rgb8)
            .unwrap();
        let rgb = decode_floorplan(&bytes).unwrap();
        assert_eq!(rgb.dimensions(), (16, 8));
        assert!(rgb.get_pixel(2, 4).0.iter().all(|&c| c < 40));
        assert!(rgb.get_pixel(13, 4).0.iter().all(|&c| c > 210));
    }

    fn three_frame_gif(colours: &[[u8; 3]]) -> Vec<u8> {
        let mut bytes = Vec::new();
        {
            let mut enc = GifEncoder::new(&mut bytes);
            let frames = colours
                .iter()
                .map(|c| Frame::new(RgbaImage::from_pixel(6, 4, Rgba([c[0], c[1], c[2], 255]))));
            enc.encode_frames(frames).unwrap();
        }
        bytes
    }

    #[test]
    fn gif_uses_middle_frame() {
        let colours = [[255, 0, 0], [0, 200, 0], [0, 0, 255]];
        let rgb = decode_floorplan(&three_frame_gif(&colours)).unwrap();
        assert_eq!(rgb.dimensions(), (6, 4));
        let p = rgb.get_pixel(3, 2).0;
        assert!(
            p[0] < 20 && p[1] > 180 && p[2] < 20,
            "middle frame colour {p:?}"
        );
        // Two frames: index 2 // 2 = 1, the second frame.
        let rgb = decode_floorplan(&three_frame_gif(&colours[..2])).unwrap();
        assert!(rgb.get_pixel(0, 0).0[1] > 180);
        // One frame: index 0.
        let rgb = decode_floorplan(&three_frame_gif(&colours[2..])).unwrap();
        assert!(rgb.get_pixel(0, 0).0[2] > 230);
    }

    /// A clean decode error that names the memory limit.
    fn assert_limit_error(result: Result<RgbImage, FloorplanError>, format: &str) {
        match result {
            Err(FloorplanError::Decode { format: f, source }) => {
                assert_eq!(f, format);
                assert!(
                    matches!(source, image::ImageError::Limits(_)),
                    "{format}: {source}"
                );
            }
            other => panic!("{format}: expected a limits error, got {other:?}"),
        }
    }

    #[test]
    fn dimension_bombs_are_refused_before_allocating() {
        // A PNG whose header claims 100000 x 100000 px (40 GB as RGBA) with one row of data.
        let png = palette_png(100_000, 100_000, &[[0, 0, 0]], &[255], &[0]);
        assert_limit_error(decode_floorplan(&png), "PNG");
        // A GIF whose canvas claims 65535 x 65535 px (17 GB as RGBA) around a 1 x 1 frame.
        let mut gif = three_frame_gif(&[[1, 2, 3]]);
        gif[6..10].copy_from_slice(&[0xff; 4]);
        assert_limit_error(decode_floorplan(&gif), "GIF");
    }

    #[test]
    fn garbage_and_truncated_bytes_are_errors() {
        assert!(matches!(
            decode_floorplan(b"not an image at all"),
            Err(FloorplanError::UnknownFormat)
        ));
        assert!(matches!(
            decode_floorplan(&[]),
            Err(FloorplanError::UnknownFormat)
        ));
        let bytes = encode_png(&[0u8; 48], 4, 4, ExtendedColorType::Rgb8);
        let truncated = &bytes[..bytes.len() / 2];
        assert!(matches!(
            decode_floorplan(truncated),
            Err(FloorplanError::Decode { format: "PNG", .. })
        ));
    }
}
