//! The map from ground coordinates `(x, z)` to density-map pixels (method.md §1.3):
//! `scale = size * (1 - 2 * margin) / max(width_m, height_m)`,
//! `cx = (size - width_m * scale) / 2`, `cz = (size - height_m * scale) / 2`,
//! `u = (x - min_x) * scale + cx`, `v = (size - 1) - ((z - min_z) * scale + cz)`.
//! The formulas are evaluated in this order so that pixels match the reference bit for bit.
//! `(u, v)` are continuous pixel coordinates: a point lands in pixel `(trunc u, trunc v)`,
//! whose centre is at `+0.5` (the convention of [`crate`]).

use super::DensityError;
use crate::frames::Sim2;
use nalgebra::{Point2, Vector2};
use serde::{Deserialize, Serialize};

/// The horizontal bounding box of a set of ground points, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Extent {
    /// Smallest x.
    pub min_x: f64,
    /// Largest x.
    pub max_x: f64,
    /// Smallest z.
    pub min_z: f64,
    /// Largest z.
    pub max_z: f64,
}

impl Extent {
    /// `max_x - min_x`.
    pub fn width_m(&self) -> f64 {
        self.max_x - self.min_x
    }

    /// `max_z - min_z`.
    pub fn height_m(&self) -> f64 {
        self.max_z - self.min_z
    }
}

/// Ground `(x, z)` to density pixel `(u, v)`: the parameters of method.md §1.3.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Projection {
    /// Pixels per metre.
    pub scale: f64,
    /// Smallest x of the filtered points, metres.
    pub min_x: f64,
    /// Smallest z of the filtered points, metres.
    pub min_z: f64,
    /// Horizontal offset in pixels that centres the extent.
    pub cx: f64,
    /// Vertical offset in pixels that centres the extent.
    pub cz: f64,
    /// Side of the map in pixels.
    pub size_px: u32,
}

impl Projection {
    /// Fits the extent into a `size_px` square with `margin` on each side of the longer axis.
    pub fn from_extent(extent: &Extent, size_px: u32, margin: f64) -> Result<Self, DensityError> {
        let (width_m, height_m) = (extent.width_m(), extent.height_m());
        let longest = width_m.max(height_m);
        if !(longest > 0.0 && longest.is_finite()) {
            return Err(DensityError::DegenerateExtent { width_m, height_m });
        }
        let size = f64::from(size_px);
        let scale = size * (1.0 - 2.0 * margin) / longest;
        Ok(Self {
            scale,
            min_x: extent.min_x,
            min_z: extent.min_z,
            cx: (size - width_m * scale) / 2.0,
            cz: (size - height_m * scale) / 2.0,
            size_px,
        })
    }

    /// The continuous pixel `(u, v)` of the ground point `(x, z)`.
    #[inline]
    pub fn pixel_from_ground(&self, ground_xz: &Point2<f64>) -> Point2<f64> {
        let u = (ground_xz.x - self.min_x) * self.scale + self.cx;
        let v = self.last_px() - ((ground_xz.y - self.min_z) * self.scale + self.cz);
        Point2::new(u, v)
    }

    /// The ground point `(x, z)` of the continuous pixel `(u, v)`.
    pub fn ground_from_pixel(&self, pixel_uv: &Point2<f64>) -> Point2<f64> {
        let x = (pixel_uv.x - self.cx) / self.scale + self.min_x;
        let z = (self.last_px() - pixel_uv.y - self.cz) / self.scale + self.min_z;
        Point2::new(x, z)
    }

    /// `size - 1` as f64: the v of the map's bottom edge in the formula of method.md §1.3.
    fn last_px(&self) -> f64 {
        f64::from(self.size_px) - 1.0
    }

    /// The Sim(2) taking `flip_y((x, z)) = (x, -z)` to `(u, v)`: scale `scale`, no rotation.
    pub fn density_from_ground_flipped(&self) -> Sim2 {
        let tx = self.cx - self.scale * self.min_x;
        let ty = self.last_px() - self.cz + self.scale * self.min_z;
        Sim2::new(self.scale, 0.0, Vector2::new(tx, ty))
    }

    /// The affine map `(x, z) -> (u, v)` as a 2 x 3 row-major matrix (OpenCV layout).
    pub fn density_from_ground_affine(&self) -> [[f64; 3]; 2] {
        let t = self.density_from_ground_flipped().translation;
        [[self.scale, 0.0, t.x], [0.0, -self.scale, t.y]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flip_y;
    use proptest::prelude::*;

    fn example() -> Projection {
        let extent = Extent {
            min_x: -2.0,
            max_x: 3.0,
            min_z: 1.0,
            max_z: 3.0,
        };
        Projection::from_extent(&extent, 512, 0.1).unwrap()
    }

    #[test]
    fn fits_longer_axis_with_margin_and_centres() {
        let p = example();
        assert_eq!(p.scale, 409.6 / 5.0);
        // x spans [51.2, 460.8]; z is centred vertically.
        let lo = p.pixel_from_ground(&Point2::new(-2.0, 1.0));
        let hi = p.pixel_from_ground(&Point2::new(3.0, 3.0));
        assert!((lo.x - 51.2).abs() < 1e-9 && (hi.x - 460.8).abs() < 1e-9);
        assert!(((lo.y + hi.y) / 2.0 - 255.0).abs() < 1e-9, "{lo} {hi}");
        assert!(lo.y > hi.y, "larger z is higher up in the image");
    }

    #[test]
    fn degenerate_extent_is_an_error() {
        let e = Extent {
            min_x: 1.0,
            max_x: 1.0,
            min_z: 2.0,
            max_z: 2.0,
        };
        assert!(matches!(
            Projection::from_extent(&e, 512, 0.1),
            Err(DensityError::DegenerateExtent { .. })
        ));
    }

    proptest! {
        #[test]
        fn sim2_affine_and_inverse_agree(x in -10.0f64..10.0, z in -10.0f64..10.0) {
            let p = example();
            let g = Point2::new(x, z);
            let uv = p.pixel_from_ground(&g);
            let via_sim = p.density_from_ground_flipped().apply(&flip_y(&g));
            prop_assert!((uv - via_sim).norm() < 1e-9);
            let a = p.density_from_ground_affine();
            let u = a[0][0] * x + a[0][1] * z + a[0][2];
            let v = a[1][0] * x + a[1][1] * z + a[1][2];
            prop_assert!((uv - Point2::new(u, v)).norm() < 1e-9);
            prop_assert!((p.ground_from_pixel(&uv) - g).norm() < 1e-9);
        }
    }
}
