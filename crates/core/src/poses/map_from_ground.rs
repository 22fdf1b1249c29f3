//! `map_from_ground`: the chain ground -> density -> plan -> map as one similarity, in 2D and 3D.
//!
//! Chain (method.md §1.3, 1.6, 3.3), every step `target_from_source`:
//! `map = M_f(flip(P(D_f(flip(x, z)))))` with `D_f = density_from_ground_flipped`,
//! `P = plan_from_density` and `M_f = map_from_plan_flipped`. Since
//! `flip * S * flip = conjugate_by_flip(S)` is again a Sim(2) (rotation negated, translation's
//! second coordinate negated), `map_from_ground = M_f * conjugate_by_flip(P * D_f)`: a proper
//! similarity over the ground `(x, z)`.
//!
//! In 3D the ground frame has +Y down and the map Z up. The axis permutation
//! `P3: (x, y, z) -> (x, z, -y)` (determinant +1) takes the ground frame to a z-up frame whose
//! horizontal axes are the ground `(x, z)`; then `p_map = s Rz(yaw) P3 p + (t, s floor_y)`, so
//! the floor `y = floor_y` lands at Z = 0 and heights scale with the Sim(2) scale (method.md §1.6).

use super::{MapGeometry, PoseError};
use crate::frames::{Rigid3, Sim2};
use nalgebra::{
    Matrix3, Point2, Point3, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3,
};
use serde::{Deserialize, Serialize};

/// `flip * s * flip` as a Sim(2): negated rotation, translation `(tx, -ty)`, same scale.
pub fn conjugate_by_flip(s: &Sim2) -> Sim2 {
    Sim2::new(
        s.scale,
        -s.rotation_rad,
        Vector2::new(s.translation.x, -s.translation.y),
    )
}

/// The rotation part of the 3D ground -> map similarity: `Rz(yaw_rad) * P3`, where
/// `P3: (x, y, z) -> (x, z, -y)`.
pub fn ground_to_map_rotation(yaw_rad: f64) -> Rotation3<f64> {
    let permutation = Rotation3::from_matrix_unchecked(Matrix3::new(
        1.0, 0.0, 0.0, //
        0.0, 0.0, 1.0, //
        0.0, -1.0, 0.0,
    ));
    Rotation3::from_axis_angle(&Vector3::z_axis(), yaw_rad) * permutation
}

/// The similarity from the ground frame of a reconstruction to the map frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MapFromGround {
    /// Horizontal part over the ground `(x, z)`: `p_map = scale R(yaw) p + t`, the Sim(2)
    /// `ChunkAlignment` publishes (scale, yaw = rotation_rad, tx, ty).
    pub horizontal: Sim2,
    /// Ground-frame y of the floor (+Y is down), mapped to map Z = 0.
    pub floor_y: f64,
}

impl MapFromGround {
    /// Builds and checks the similarity from its horizontal Sim(2) and the floor height.
    pub fn new(horizontal: Sim2, floor_y: f64) -> Result<Self, PoseError> {
        check_sim2("map_from_ground", &horizontal)?;
        if !floor_y.is_finite() {
            return Err(PoseError::NonFiniteFloor { floor_y });
        }
        Ok(Self {
            horizontal,
            floor_y,
        })
    }

    /// Composes the chain ground -> density -> plan -> map (see the module doc).
    pub fn from_chain(
        density_from_ground_flipped: &Sim2,
        plan_from_density: &Sim2,
        geometry: &MapGeometry,
        floor_y: f64,
    ) -> Result<Self, PoseError> {
        check_sim2("density_from_ground_flipped", density_from_ground_flipped)?;
        check_sim2("plan_from_density", plan_from_density)?;
        geometry.validate()?;
        let plan_from_ground_flipped = plan_from_density.compose(density_from_ground_flipped);
        let horizontal = geometry
            .map_from_plan_flipped()
            .compose(&conjugate_by_flip(&plan_from_ground_flipped));
        Self::new(horizontal, floor_y)
    }

    /// The rotation part `Rz(yaw) * P3` (a proper rotation; the scale does not rotate).
    pub fn rotation(&self) -> Rotation3<f64> {
        ground_to_map_rotation(self.horizontal.rotation_rad)
    }

    /// Maps a ground-frame point to the map frame: horizontal part through the Sim(2), height
    /// `Z = scale (floor_y - y)`.
    pub fn apply_point(&self, p: &Point3<f64>) -> Point3<f64> {
        let xy = self.horizontal.apply(&Point2::new(p.x, p.z));
        Point3::new(xy.x, xy.y, self.horizontal.scale * (self.floor_y - p.y))
    }

    /// Maps a camera pose: the centre through the similarity, the orientation through the
    /// rotation part. Both frames are OpenCV camera axes.
    pub fn map_from_camera(&self, ground_from_camera: &Rigid3) -> Rigid3 {
        let centre = self.apply_point(&Point3::from(ground_from_camera.translation.vector));
        let rotation =
            UnitQuaternion::from_rotation_matrix(&self.rotation()) * ground_from_camera.rotation;
        Rigid3::from_parts(Translation3::from(centre.coords), rotation)
    }
}

fn check_sim2(name: &'static str, s: &Sim2) -> Result<(), PoseError> {
    if s.is_valid() {
        Ok(())
    } else {
        Err(PoseError::InvalidTransform {
            name,
            scale: s.scale,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flip_y;
    use crate::frames::wrap_angle;
    use approx::assert_relative_eq;
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_sim2(rng: &mut ChaCha8Rng) -> Sim2 {
        Sim2::new(
            rng.random_range(0.1..10.0),
            rng.random_range(-3.1..3.1),
            Vector2::new(
                rng.random_range(-100.0..100.0),
                rng.random_range(-100.0..100.0),
            ),
        )
    }

    /// Independent two-point Sim(2) solver (complex division), for building test chains.
    fn sim2_from_two(a0: Point2<f64>, a1: Point2<f64>, b0: Point2<f64>, b1: Point2<f64>) -> Sim2 {
        let (da, db) = (a1 - a0, b1 - b0);
        let den = da.norm_squared();
        let re = (db.x * da.x + db.y * da.y) / den;
        let im = (db.y * da.x - db.x * da.y) / den;
        let s = Sim2::new(re.hypot(im), im.atan2(re), Vector2::zeros());
        Sim2::new(
            s.scale,
            s.rotation_rad,
            b0.coords - s.apply_vector(&a0.coords),
        )
    }

    fn geometry(rng: &mut ChaCha8Rng) -> MapGeometry {
        MapGeometry {
            width_px: rng.random_range(100..3000),
            height_px: rng.random_range(100..3000),
            resolution_m_per_px: rng.random_range(0.01..0.2),
            origin: [
                rng.random_range(-20.0..20.0),
                rng.random_range(-20.0..20.0),
                rng.random_range(-3.1..3.1),
            ],
        }
    }

    #[test]
    fn chain_reproduces_a_known_map_from_ground() {
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        for _ in 0..20 {
            let truth = Sim2::new(
                rng.random_range(0.2..5.0),
                rng.random_range(-3.1..3.1),
                Vector2::new(rng.random_range(-30.0..30.0), rng.random_range(-30.0..30.0)),
            );
            let g = geometry(&mut rng);
            // Density projection as method.md §1.3 builds it: scale and offset of (x, -z).
            let d_f = Sim2::new(
                rng.random_range(5.0..50.0),
                0.0,
                Vector2::new(rng.random_range(0.0..500.0), rng.random_range(0.0..500.0)),
            );
            // The matcher's answer, found from two ground points seen in both pictures.
            let (p0, p1) = (Point2::new(0.0, 0.0), Point2::new(3.0, -2.0));
            let in_density = |p: Point2<f64>| d_f.apply(&flip_y(&p));
            let in_plan = |p: Point2<f64>| g.map_to_plan_px(&truth.apply(&p));
            let plan_from_density =
                sim2_from_two(in_density(p0), in_density(p1), in_plan(p0), in_plan(p1));
            let built = MapFromGround::from_chain(&d_f, &plan_from_density, &g, 1.5).unwrap();
            assert_relative_eq!(built.horizontal.scale, truth.scale, max_relative = 1e-9);
            assert!(wrap_angle(built.horizontal.rotation_rad - truth.rotation_rad).abs() < 1e-9);
            assert!((built.horizontal.translation - truth.translation).norm() < 1e-7);
        }
    }

    proptest! {
        #[test]
        fn chain_equals_stepwise_application(seed in 0u64..1000, x in -50.0f64..50.0, z in -50.0f64..50.0) {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let d_f = random_sim2(&mut rng);
            let p = random_sim2(&mut rng);
            let g = geometry(&mut rng);
            let built = MapFromGround::from_chain(&d_f, &p, &g, 0.0)
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            let density = d_f.apply(&flip_y(&Point2::new(x, z)));
            let plan = p.apply(&density);
            let expected = g.plan_px_to_map(plan.x, plan.y);
            let got = built.horizontal.apply(&Point2::new(x, z));
            prop_assert!((got - expected).norm() < 1e-7 * (1.0 + expected.coords.norm()));
        }
    }

    #[test]
    fn rotation_is_proper_and_heights_scale() {
        let m = MapFromGround::new(Sim2::new(2.0, 0.7, Vector2::new(1.0, 2.0)), 1.2).unwrap();
        let r = m.rotation();
        assert_relative_eq!(r.matrix().determinant(), 1.0, epsilon = 1e-12);
        assert_relative_eq!(
            r * Vector3::new(0.0, -1.0, 0.0),
            Vector3::z(),
            epsilon = 1e-12
        );
        // A point 0.5 above the floor (y smaller: +Y is down) at ground (x, z) = (1, 1).
        let q = m.apply_point(&Point3::new(1.0, 0.7, 1.0));
        let xy = m.horizontal.apply(&Point2::new(1.0, 1.0));
        assert_relative_eq!(q, Point3::new(xy.x, xy.y, 1.0), epsilon = 1e-12);
        // The 3D form is s * R * p + t with the rotation part.
        let p = Point3::new(0.3, -0.4, 2.0);
        let linear = r * p.coords * 2.0;
        let t = m.apply_point(&Point3::origin()).coords;
        assert_relative_eq!(m.apply_point(&p).coords, linear + t, epsilon = 1e-12);
    }

    #[test]
    fn point_in_front_of_camera_stays_in_front() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let m = MapFromGround::new(random_sim2(&mut rng), 1.4).unwrap();
        for _ in 0..10 {
            let ground_from_camera = Rigid3::new(
                Vector3::new(
                    rng.random_range(-5.0..5.0),
                    1.0,
                    rng.random_range(-5.0..5.0),
                ),
                Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-3.0..3.0),
                    0.2,
                ),
            );
            let in_camera = Point3::new(0.2, -0.1, 3.0);
            let in_map = m.apply_point(&(ground_from_camera * in_camera));
            let back = m.map_from_camera(&ground_from_camera).inverse() * in_map;
            assert!(back.z > 0.0);
            assert_relative_eq!(back, in_camera * m.horizontal.scale, epsilon = 1e-8);
        }
    }

    #[test]
    fn rejects_invalid_pieces() {
        let bad = Sim2::new(0.0, 0.0, Vector2::zeros());
        let g = MapGeometry::unscaled(10, 10);
        assert!(matches!(
            MapFromGround::from_chain(&bad, &Sim2::identity(), &g, 0.0),
            Err(PoseError::InvalidTransform {
                name: "density_from_ground_flipped",
                ..
            })
        ));
        assert!(matches!(
            MapFromGround::new(Sim2::identity(), f64::NAN),
            Err(PoseError::NonFiniteFloor { .. })
        ));
    }
}
