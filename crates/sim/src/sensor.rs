//! The simulated depth camera: pinhole rays from the camera optical frame (x right, y down,
//! z forward; pixel `(u, v)` looks along `((u - cx) / f, (v - cy) / f, 1)`, as the depth
//! backend back-projects it), ray cast into the world, then the imperfections of a real
//! sensor: multiplicative depth noise, dropouts (0 = no return), a few outliers, and for
//! rays that escape (open sky) an optional far background (trees, other buildings).
//! [`render_view`] also keeps the surface each ray hit, for the RGB views ([`super::rgb`]).

use super::raycast::{Hit, blocks_near, cast_hit};
use super::world::World;
use fpl_core::frames::rigid::Rigid3;
use nalgebra::{Point3, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// A pinhole depth camera (principal point at the image centre).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinholeCamera {
    /// Columns.
    pub width_px: u32,
    /// Rows.
    pub height_px: u32,
    /// Focal length, pixels.
    pub focal_px: f64,
}

impl PinholeCamera {
    /// 160 x 120, about 77 degrees wide: small bags, enough structure.
    pub const DEFAULT: PinholeCamera = PinholeCamera {
        width_px: 160,
        height_px: 120,
        focal_px: 100.0,
    };

    /// The principal point `(cx, cy)`.
    pub fn centre(&self) -> (f64, f64) {
        (
            f64::from(self.width_px) / 2.0,
            f64::from(self.height_px) / 2.0,
        )
    }
}

/// Depth imperfections.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthNoise {
    /// Standard deviation of the depth noise as a fraction of the depth.
    pub relative_sigma: f64,
    /// Fraction of pixels without a return.
    pub dropout: f64,
    /// Fraction of pixels with a random depth.
    pub outliers: f64,
    /// Escaped rays get a far background return with this probability.
    pub background: f64,
    /// Range of the far background, metres.
    pub background_m: (f64, f64),
    /// Returns beyond this are dropped (the sensor's range), metres.
    pub max_range_m: f64,
}

impl Default for DepthNoise {
    fn default() -> Self {
        Self {
            relative_sigma: 0.005,
            dropout: 0.02,
            outliers: 0.002,
            background: 0.0,
            background_m: (12.0, 19.0),
            max_range_m: 19.5,
        }
    }
}

impl DepthNoise {
    /// No imperfections at all (exact depths, for tests).
    pub fn none() -> Self {
        Self {
            relative_sigma: 0.0,
            dropout: 0.0,
            outliers: 0.0,
            background: 0.0,
            ..Self::default()
        }
    }
}

/// A standard normal sample (Box-Muller).
pub fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::EPSILON..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// One rendered view, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderedView {
    /// The depth image (metres, 0 = no return), with the sensor's imperfections.
    pub depth: Vec<f32>,
    /// The surface each pixel's ray hit before any imperfection (`None`: it escaped).
    pub hits: Vec<Option<Hit>>,
}

/// The depth image (row-major, metres, 0 = no return) of the camera at `map_from_camera`.
pub fn render_depth(
    world: &World,
    camera: &PinholeCamera,
    map_from_camera: &Rigid3,
    noise: &DepthNoise,
    rng: &mut ChaCha8Rng,
) -> Vec<f32> {
    render_view(world, camera, map_from_camera, noise, rng).depth
}

/// [`render_depth`] with the surface of every pixel; the depths and the draws from `rng`
/// are the same.
pub fn render_view(
    world: &World,
    camera: &PinholeCamera,
    map_from_camera: &Rigid3,
    noise: &DepthNoise,
    rng: &mut ChaCha8Rng,
) -> RenderedView {
    let (cx, cy) = camera.centre();
    let origin = Point3::from(map_from_camera.translation.vector);
    let blocks = blocks_near(world, &origin, noise.max_range_m);
    let pixels = (camera.width_px * camera.height_px) as usize;
    let mut depth = Vec::with_capacity(pixels);
    let mut hits = Vec::with_capacity(pixels);
    for v in 0..camera.height_px {
        for u in 0..camera.width_px {
            let ray_camera = Vector3::new(
                (f64::from(u) - cx) / camera.focal_px,
                (f64::from(v) - cy) / camera.focal_px,
                1.0,
            );
            let ray_map = map_from_camera.rotation * ray_camera;
            let hit = cast_hit(&blocks, world.ceiling_m, &origin, &ray_map);
            depth.push(imperfect(hit.map(|h| h.t), noise, rng) as f32);
            hits.push(hit);
        }
    }
    RenderedView { depth, hits }
}

fn imperfect(hit: Option<f64>, noise: &DepthNoise, rng: &mut ChaCha8Rng) -> f64 {
    let d = match hit {
        Some(d) => d,
        None if noise.background > 0.0 && rng.random_bool(noise.background) => {
            rng.random_range(noise.background_m.0..noise.background_m.1)
        }
        None => return 0.0,
    };
    if noise.dropout > 0.0 && rng.random_bool(noise.dropout) {
        return 0.0;
    }
    if noise.outliers > 0.0 && rng.random_bool(noise.outliers) {
        return rng.random_range(0.3..noise.max_range_m);
    }
    let d = d * (1.0 + noise.relative_sigma * gaussian(rng));
    if d > noise.max_range_m || d <= 0.0 {
        0.0
    } else {
        d
    }
}
