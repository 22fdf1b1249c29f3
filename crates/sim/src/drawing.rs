//! Floorplan drawings rendered from the world's blocks in a [`Style`], with exact geometry:
//! the raster's [`MapGeometry`] (resolution, origin with the sheet's yaw; method.md §3.3) is chosen
//! first, then every pixel centre is mapped to the map frame and tested against the blocks,
//! so a wall's corner lands on the pixel `MapGeometry::map_to_plan_px` names.

use super::SimError;
use super::style::{Style, WallFill};
use super::world::{Block, BlockKind, World};
use fpl_core::poses::MapGeometry;
use image::{GrayImage, Rgb, RgbImage};
use nalgebra::{Point2, Rotation2, Vector2};

/// A drawing and where it sits in the map.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The drawing.
    pub image: RgbImage,
    /// Its geometry.
    pub geometry: MapGeometry,
}

/// Largest drawing side, pixels.
pub const MAX_PLAN_SIDE_PX: u32 = 4000;

struct Palette {
    background: Rgb<u8>,
    wall: Rgb<u8>,
    column: Rgb<u8>,
    door: Rgb<u8>,
    furniture: Rgb<u8>,
    text: Rgb<u8>,
}

fn palette(style: &Style) -> Palette {
    match (style.dark, style.colour_layers) {
        (false, false) => Palette {
            background: Rgb([255, 255, 255]),
            wall: Rgb([0, 0, 0]),
            column: Rgb([0, 0, 0]),
            door: Rgb([90, 90, 90]),
            furniture: Rgb([120, 120, 120]),
            text: Rgb([40, 40, 40]),
        },
        (false, true) => Palette {
            background: Rgb([255, 255, 250]),
            wall: Rgb([180, 20, 20]),
            column: Rgb([20, 40, 170]),
            door: Rgb([20, 140, 40]),
            furniture: Rgb([170, 40, 170]),
            text: Rgb([30, 30, 30]),
        },
        (true, _) => Palette {
            background: Rgb([18, 18, 28]),
            wall: Rgb([235, 235, 235]),
            column: Rgb([240, 200, 40]),
            door: Rgb([60, 200, 220]),
            furniture: Rgb([200, 90, 200]),
            text: Rgb([120, 230, 120]),
        },
    }
}

/// The geometry of a sheet covering `world` in `style` (rotation, margin, title block).
pub fn plan_geometry(world: &World, style: &Style) -> Result<MapGeometry, SimError> {
    let bounds = world.bounds().ok_or(SimError::EmptyWorld)?;
    let r = style.resolution_m_per_px;
    if !(r.is_finite() && r > 0.0) {
        return Err(SimError::InvalidSetting {
            name: "resolution_m_per_px",
            reason: format!("{r} must be positive"),
        });
    }
    let yaw = style.rotation_deg.to_radians();
    let to_sheet = Rotation2::new(-yaw);
    let corners = [
        bounds.min,
        Point2::new(bounds.max.x, bounds.min.y),
        bounds.max,
        Point2::new(bounds.min.x, bounds.max.y),
    ];
    let sheet: Vec<Point2<f64>> = corners.iter().map(|p| to_sheet * p).collect();
    let lo = sheet.iter().fold(Point2::new(f64::MAX, f64::MAX), |a, p| {
        Point2::new(a.x.min(p.x), a.y.min(p.y))
    });
    let hi = sheet.iter().fold(Point2::new(f64::MIN, f64::MIN), |a, p| {
        Point2::new(a.x.max(p.x), a.y.max(p.y))
    });
    let m = style.margin_m;
    let width = ((hi.x - lo.x + 2.0 * m) / r).ceil() as u32 + style.title_block_px;
    let height = ((hi.y - lo.y + 2.0 * m) / r).ceil() as u32;
    if width.max(height) > MAX_PLAN_SIDE_PX {
        return Err(SimError::InvalidSetting {
            name: "resolution_m_per_px",
            reason: format!(
                "{r} m/px makes a {width} x {height} px drawing (max {MAX_PLAN_SIDE_PX})"
            ),
        });
    }
    let origin = Rotation2::new(yaw) * Vector2::new(lo.x - m, lo.y - m);
    Ok(MapGeometry {
        width_px: width,
        height_px: height,
        resolution_m_per_px: r,
        origin: [origin.x, origin.y, yaw],
    })
}

/// The drawing of `world` in `style`.
pub fn render_plan(world: &World, style: &Style) -> Result<Plan, SimError> {
    let geometry = plan_geometry(world, style)?;
    let pal = palette(style);
    let mut img = RgbImage::from_pixel(geometry.width_px, geometry.height_px, pal.background);
    let line_m = 1.5 * style.resolution_m_per_px;
    for block in &world.blocks {
        match block.kind {
            BlockKind::Wall => {
                fill_block(&mut img, &geometry, block, style.walls, line_m, pal.wall)
            }
            BlockKind::Column => fill_block(
                &mut img,
                &geometry,
                block,
                WallFill::Filled,
                line_m,
                pal.column,
            ),
            BlockKind::Clutter if style.furniture => {
                fill_block(
                    &mut img,
                    &geometry,
                    block,
                    WallFill::Outline,
                    line_m * 0.7,
                    pal.furniture,
                );
                let c = block.corners();
                line(&mut img, &geometry, c[0], c[2], pal.furniture);
                line(&mut img, &geometry, c[1], c[3], pal.furniture);
            }
            BlockKind::Clutter => {}
        }
    }
    if style.door_arcs {
        for door in &world.doors {
            let tip = door.hinge + door.swing * door.width_m;
            line(&mut img, &geometry, door.hinge, tip, pal.door);
            let n = 24;
            for k in 0..n {
                let (a0, a1) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
                let at = |t: f64| {
                    let a = t * std::f64::consts::FRAC_PI_2;
                    door.hinge + (door.along * a.cos() + door.swing * a.sin()) * door.width_m
                };
                line(&mut img, &geometry, at(a0), at(a1), pal.door);
            }
        }
    }
    if style.labels {
        for label in &world.labels {
            let p = geometry.map_to_plan_px(&label.at);
            text_marks(&mut img, p.x as i64, p.y as i64, &label.text, pal.text);
        }
    }
    if style.title_block_px > 0 {
        title_block(&mut img, style.title_block_px, pal.text);
    }
    let image = match style.jpeg_quality {
        Some(q) => jpeg(&img, q)?,
        None => img,
    };
    Ok(Plan { image, geometry })
}

/// Colours the pixels whose centres are in `block` (outline: within `line_m` of its edge;
/// hatched: the outline and every third diagonal).
fn fill_block(
    img: &mut RgbImage,
    g: &MapGeometry,
    block: &Block,
    fill: WallFill,
    line_m: f64,
    colour: Rgb<u8>,
) {
    let px: Vec<Point2<f64>> = block
        .corners()
        .iter()
        .map(|c| g.map_to_plan_px(c))
        .collect();
    let (u0, u1) = px
        .iter()
        .fold((f64::MAX, f64::MIN), |a, p| (a.0.min(p.x), a.1.max(p.x)));
    let (v0, v1) = px
        .iter()
        .fold((f64::MAX, f64::MIN), |a, p| (a.0.min(p.y), a.1.max(p.y)));
    let (w, h) = (i64::from(img.width()), i64::from(img.height()));
    let (u0, u1) = (
        (u0.floor() as i64 - 1).max(0),
        (u1.ceil() as i64 + 1).min(w - 1),
    );
    let (v0, v1) = (
        (v0.floor() as i64 - 1).max(0),
        (v1.ceil() as i64 + 1).min(h - 1),
    );
    for v in v0..=v1 {
        for u in u0..=u1 {
            let p = g.plan_px_to_map(u as f64 + 0.5, v as f64 + 0.5);
            let l = block.to_local(&p);
            if l.x.abs() > block.half_m.x || l.y.abs() > block.half_m.y {
                continue;
            }
            let edge = l.x.abs() > block.half_m.x - line_m || l.y.abs() > block.half_m.y - line_m;
            let draw = match fill {
                WallFill::Filled => true,
                WallFill::Outline => edge,
                WallFill::Hatched => edge || (u + v).rem_euclid(5) < 2,
            };
            if draw {
                img.put_pixel(u as u32, v as u32, colour);
            }
        }
    }
}

fn put(img: &mut RgbImage, u: i64, v: i64, colour: Rgb<u8>) {
    if u >= 0 && v >= 0 && u < i64::from(img.width()) && v < i64::from(img.height()) {
        img.put_pixel(u as u32, v as u32, colour);
    }
}

/// A one-pixel line between two map points.
fn line(img: &mut RgbImage, g: &MapGeometry, a: Point2<f64>, b: Point2<f64>, colour: Rgb<u8>) {
    let (pa, pb) = (g.map_to_plan_px(&a), g.map_to_plan_px(&b));
    let n = (pb - pa).norm().ceil().max(1.0) as usize;
    for k in 0..=n {
        let p = pa + (pb - pa) * (k as f64 / n as f64);
        put(img, p.x.floor() as i64, p.y.floor() as i64, colour);
    }
}

/// Text-like marks: one 4 x 6 px pseudo-glyph per character (bits from the character code),
/// centred on `(u, v)`.
fn text_marks(img: &mut RgbImage, u: i64, v: i64, text: &str, colour: Rgb<u8>) {
    let n = text.chars().count() as i64;
    let x0 = u - n * 5 / 2;
    for (i, ch) in text.chars().enumerate() {
        let bits = (ch as u32).wrapping_mul(2_654_435_761) | 0x0009_0009;
        for k in 0..24 {
            if bits >> (k % 32) & 1 == 1 {
                put(img, x0 + i as i64 * 5 + k % 4, v - 3 + k / 4, colour);
            }
        }
    }
}

/// A framed title block in the rightmost `width_px` columns with text-like rows.
fn title_block(img: &mut RgbImage, width_px: u32, colour: Rgb<u8>) {
    let (w, h) = (i64::from(img.width()), i64::from(img.height()));
    let x0 = w - i64::from(width_px) + 4;
    for v in 2..h - 2 {
        put(img, x0, v, colour);
        put(img, w - 3, v, colour);
    }
    for u in x0..w - 2 {
        put(img, u, 2, colour);
        put(img, u, h - 3, colour);
        put(img, u, h - 60, colour);
    }
    for (row, t) in ["FLOOR PLAN", "SCALE 1:50", "SHEET A-101"]
        .iter()
        .enumerate()
    {
        text_marks(
            img,
            x0 + i64::from(width_px) / 2,
            h - 48 + row as i64 * 14,
            t,
            colour,
        );
    }
}

/// JPEG round trip at `quality` (compression artefacts).
fn jpeg(img: &RgbImage, quality: u8) -> Result<RgbImage, SimError> {
    let mut bytes = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, quality)
        .encode_image(img)
        .map_err(|e| SimError::Image(e.to_string()))?;
    Ok(image::load_from_memory(&bytes)
        .map_err(|e| SimError::Image(e.to_string()))?
        .to_rgb8())
}

/// Area-averaged downscale by the integer `factor` (the last partial rows and columns are
/// dropped, so pixel `(u, v)` of the result covers `[u f, (u + 1) f)` of the source exactly).
pub fn downscale_area(img: &RgbImage, factor: u32) -> RgbImage {
    let f = factor.max(1);
    let (w, h) = ((img.width() / f).max(1), (img.height() / f).max(1));
    let mut out = RgbImage::new(w, h);
    let n = f64::from(f * f);
    for v in 0..h {
        for u in 0..w {
            let mut sum = [0.0f64; 3];
            for dy in 0..f {
                for dx in 0..f {
                    if let Some(p) = img.get_pixel_checked(u * f + dx, v * f + dy) {
                        for (s, c) in sum.iter_mut().zip(p.0) {
                            *s += f64::from(c);
                        }
                    }
                }
            }
            out.put_pixel(u, v, Rgb(sum.map(|s| (s / n).round() as u8)));
        }
    }
    out
}

/// The geometry of an MLStructFP drawing downscaled by `factor` (source `u = x * scale`,
/// `v = -y * scale`): resolution `factor / scale`, origin `(0, -H r, 0)`.
pub fn mlstructfp_geometry(
    width_px: u32,
    height_px: u32,
    scale_px_per_m: f64,
    factor: u32,
) -> MapGeometry {
    let r = f64::from(factor.max(1)) / scale_px_per_m;
    MapGeometry {
        width_px,
        height_px,
        resolution_m_per_px: r,
        origin: [0.0, -f64::from(height_px) * r, 0.0],
    }
}

/// A grayscale copy (the density overlay's helper and tests).
pub fn luminance(img: &RgbImage) -> GrayImage {
    image::DynamicImage::ImageRgb8(img.clone()).to_luma8()
}

/// The true walls (wall and column blocks) of `world` on a raster of `width x height` pixels
/// that each cover `original_per_px` pixels of the drawing whose geometry is `geometry`:
/// pixel `(c, r)` is wall when its centre, `((c + 0.5) k, (r + 0.5) k)` in drawing pixels, is
/// inside a wall or column grown by half a pixel (so a wall thinner than a pixel still marks
/// the pixels it crosses). Row-major. The wall-mask benchmark scores masks against it.
pub fn wall_truth(
    world: &World,
    geometry: &MapGeometry,
    width: usize,
    height: usize,
    original_per_px: f64,
) -> Vec<bool> {
    let mut out = vec![false; width * height];
    let k = original_per_px.max(f64::MIN_POSITIVE);
    let grow_m = 0.5 * k * geometry.effective_resolution_m_per_px();
    for block in world
        .blocks
        .iter()
        .filter(|b| matches!(b.kind, BlockKind::Wall | BlockKind::Column))
    {
        let px: Vec<Point2<f64>> = block
            .corners()
            .iter()
            .map(|c| geometry.map_to_plan_px(c) / k)
            .collect();
        let (u0, u1) = px
            .iter()
            .fold((f64::MAX, f64::MIN), |a, p| (a.0.min(p.x), a.1.max(p.x)));
        let (v0, v1) = px
            .iter()
            .fold((f64::MAX, f64::MIN), |a, p| (a.0.min(p.y), a.1.max(p.y)));
        let clamp = |x: f64, n: usize| (x.max(0.0) as usize).min(n.saturating_sub(1));
        let (c0, c1) = (
            clamp(u0.floor() - 1.0, width),
            clamp(u1.ceil() + 1.0, width),
        );
        let (r0, r1) = (
            clamp(v0.floor() - 1.0, height),
            clamp(v1.ceil() + 1.0, height),
        );
        for r in r0..=r1 {
            for c in c0..=c1 {
                let p = geometry.plan_px_to_map((c as f64 + 0.5) * k, (r as f64 + 0.5) * k);
                let l = block.to_local(&p);
                if l.x.abs() <= block.half_m.x + grow_m && l.y.abs() <= block.half_m.y + grow_m {
                    if let Some(o) = out.get_mut(r * width + c) {
                        *o = true;
                    }
                }
            }
        }
    }
    out
}
