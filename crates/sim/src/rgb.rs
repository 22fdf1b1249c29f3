//! The simulated camera's RGB views (docs/models.md, "Simulated RGB views"): beside every
//! depth image an `rgb8` image of the same size, stamp and frame whose red and green channels
//! carry that depth image's depth in millimetres (R = high byte, G = low byte of
//! `round(depth_m * 1000)`, ties to even as numpy rounds, 0 = no return, clamped at 65535) and whose blue channel is the
//! Lambertian shading of the surface the ray hit under a fixed light. Real networks would see
//! a shaded picture; the fixture models decode the depth back, so a test knows exactly which
//! geometry a correct adapter produces. Also the PNG form (`sensor_msgs/CompressedImage`,
//! format `png`) and its decoding.

use super::SimError;
use super::raycast::{Hit, Surface};
use super::world::BlockKind;
use fpl_msgs::sensor_msgs::{CompressedImage, Image};
use fpl_msgs::std_msgs::Header;
use nalgebra::Vector3;

fpl_core::named_enum! {
    /// Whether and how a recording carries the RGB views.
    pub enum RgbOutput ("rgb output") {
        /// No RGB views.
        None = "none",
        /// `sensor_msgs/Image` (rgb8) on `/camera/image_raw`.
        Raw = "raw",
        /// `sensor_msgs/CompressedImage` (format `png`) on `/camera/image_raw/compressed`.
        Compressed = "compressed",
    }
}

/// Unit vector towards the light, map frame (x east, y north, z up).
pub const LIGHT: [f64; 3] = [0.48, 0.36, 0.8];
/// Light every surface gets whatever its orientation, as a fraction of full light.
pub const AMBIENT: f64 = 0.3;
/// The blue value of a pixel whose ray escaped (open sky).
pub const SKY_BLUE: u8 = 255;
/// The format string of the PNG views.
pub const PNG_FORMAT: &str = "png";

/// The fraction of light a surface reflects.
pub fn albedo(surface: Surface) -> f64 {
    match surface {
        Surface::Floor => 0.45,
        Surface::Ceiling => 0.95,
        Surface::Block(BlockKind::Wall) => 0.85,
        Surface::Block(BlockKind::Column) => 0.75,
        Surface::Block(BlockKind::Clutter) => 0.6,
    }
}

/// The depth code of a depth in metres: `f64(depth_m) * 1000` rounded half to even (as
/// `numpy.round`; f32 depths such as 1.0625 m are ties) and clamped at 65535; 0 for no return
/// (0, negative or NaN).
pub fn depth_code(depth_m: f32) -> u16 {
    if depth_m.is_nan() || depth_m <= 0.0 {
        return 0;
    }
    (f64::from(depth_m) * 1000.0).round_ties_even().min(65535.0) as u16
}

/// The blue channel of a pixel: `round(255 * albedo * (AMBIENT + (1 - AMBIENT) *
/// max(0, normal . LIGHT)))`, [`SKY_BLUE`] when the ray escaped.
pub fn shade(hit: Option<&Hit>) -> u8 {
    let Some(hit) = hit else {
        return SKY_BLUE;
    };
    let light = Vector3::from(LIGHT);
    let lambert = hit.normal.dot(&light).max(0.0);
    let value = albedo(hit.surface) * (AMBIENT + (1.0 - AMBIENT) * lambert);
    (255.0 * value).round().clamp(0.0, 255.0) as u8
}

/// The rgb8 view of a rendered depth image: `depth` and `hits` row-major, `width` columns.
pub fn rgb_image(header: Header, width: u32, depth: &[f32], hits: &[Option<Hit>]) -> Image {
    let height = if width == 0 {
        0
    } else {
        (depth.len() / width as usize) as u32
    };
    let data = depth
        .iter()
        .zip(hits)
        .flat_map(|(d, hit)| {
            let [r, g] = depth_code(*d).to_be_bytes();
            [r, g, shade(hit.as_ref())]
        })
        .collect();
    Image {
        header,
        height,
        width,
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: width * 3,
        data,
    }
}

/// An rgb8 image as PNG (`sensor_msgs/CompressedImage`, format `png`, same header).
pub fn png_image(image: &Image) -> Result<CompressedImage, SimError> {
    use image::ImageEncoder;
    if image.encoding != "rgb8" || image.step != image.width * 3 {
        return Err(SimError::Image(format!(
            "PNG views are made of tight rgb8 images, not {} with step {}",
            image.encoding, image.step
        )));
    }
    let mut data = Vec::new();
    image::codecs::png::PngEncoder::new(&mut data)
        .write_image(
            &image.data,
            image.width,
            image.height,
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|e| SimError::Image(e.to_string()))?;
    Ok(CompressedImage {
        header: image.header.clone(),
        format: PNG_FORMAT.into(),
        data,
    })
}

/// The rgb8 image of a PNG view.
pub fn decode_png(compressed: &CompressedImage) -> Result<Image, SimError> {
    let decoded = image::load_from_memory_with_format(&compressed.data, image::ImageFormat::Png)
        .map_err(|e| SimError::Image(e.to_string()))?
        .to_rgb8();
    Ok(Image {
        header: compressed.header.clone(),
        height: decoded.height(),
        width: decoded.width(),
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: decoded.width() * 3,
        data: decoded.into_raw(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_codes_round_to_the_millimetre_and_clamp() {
        assert_eq!(depth_code(0.0), 0);
        assert_eq!(depth_code(-1.0), 0);
        assert_eq!(depth_code(f32::NAN), 0);
        assert_eq!(depth_code(1.2344), 1234);
        assert_eq!(depth_code(1.2346), 1235);
        assert_eq!(depth_code(1.0625), 1062);
        assert_eq!(depth_code(1.0635), 1064);
        assert_eq!(depth_code(19.5), 19500);
        assert_eq!(depth_code(70.0), 65535);
    }

    #[test]
    fn shading_sees_the_orientation() {
        let hit = |normal: Vector3<f64>, surface| Hit {
            t: 1.0,
            normal,
            surface,
        };
        let floor = shade(Some(&hit(Vector3::z(), Surface::Floor)));
        let ceiling = shade(Some(&hit(-Vector3::z(), Surface::Ceiling)));
        let wall = Surface::Block(BlockKind::Wall);
        let east = shade(Some(&hit(Vector3::x(), wall)));
        let west = shade(Some(&hit(-Vector3::x(), wall)));
        let north = shade(Some(&hit(Vector3::y(), wall)));
        let lit = [floor, ceiling, east, west, north];
        for (i, a) in lit.iter().enumerate() {
            for b in &lit[i + 1..] {
                assert_ne!(a, b, "{lit:?}");
            }
        }
        // Facing away from the light: ambient only.
        assert_eq!(west, (255.0 * 0.85 * AMBIENT).round() as u8);
        assert_eq!(shade(None), SKY_BLUE);
    }
}
