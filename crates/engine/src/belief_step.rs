//! One chunk's evidence on the belief of localization over time ([`fpl_tracking::localization`]):
//! the belief asks for cells and yaw bins of `map <- odom`, the matcher scores alignments of the
//! chunk's density map, and this module translates between the two.
//!
//! A chunk's scene is tied to odom through its first camera: `map <- odom` and the density map's
//! `plan_from_density` (known scale: metric depth on a metric drawing) determine each other
//! through the chain density -> ground -> camera 0 -> odom ([`SceneFrame`]). For fixed scale the
//! yaw of `map <- odom` is the rotation of `plan_from_density` up to sign and offset, and the
//! anchor (a point fixed in odom) has one density pixel, so a yaw bin is one rotation and a cell
//! is one placement of that pixel: the matcher's [`VolumeRequest`].

use super::alignment::GroundScene;
use fpl_core::frames::rigid::Rigid3;
use fpl_core::frames::{Sim2, yaw_of};
use fpl_core::poses::{MapFromGround, MapGeometry};
use fpl_matcher::{ScoreVolume, VolumeRequest, VolumeWindow};
use fpl_tracking::Pose2;
use fpl_tracking::evidence::{LlrVolume, ScoreCalibration};
use fpl_tracking::localization::EvidenceQuery;
use nalgebra::{Point2, Point3, Vector2};

/// A chunk's scene placed in odom (module doc).
#[derive(Debug, Clone, Copy)]
pub struct SceneFrame<'a> {
    /// The chunk's scene.
    pub scene: &'a GroundScene,
    /// The chunk's first camera in odom (the scene's reference).
    pub odom_from_camera0: &'a Rigid3,
    /// The drawing.
    pub geometry: &'a MapGeometry,
    /// `plan_from_density`'s scale (floorplan px per density px).
    pub scale: f64,
}

/// Wraps an angle to (-pi, pi].
fn wrap(a: f64) -> f64 {
    a.sin().atan2(a.cos())
}

impl SceneFrame<'_> {
    /// The `map <- odom` a `plan_from_density` implies.
    pub fn map_from_odom_of(&self, plan_from_density: &Sim2) -> Option<Pose2> {
        let ground_from_camera0 = self.scene.ground_from_cameras.first()?;
        let map_from_ground = MapFromGround::from_chain(
            &self.scene.density.projection.density_from_ground_flipped(),
            plan_from_density,
            self.geometry,
            self.scene.floor_y,
        )
        .ok()?;
        let map_from_camera0 = map_from_ground.map_from_camera(ground_from_camera0);
        let m = map_from_camera0 * self.odom_from_camera0.inverse();
        let t = m.translation.vector;
        let pose = Pose2::new(t.x, t.y, yaw_of(&m.rotation));
        pose.is_finite().then_some(pose)
    }

    /// `(offset, sign)` with `yaw(map <- odom) = offset + sign * rotation(plan_from_density)`.
    pub fn yaw_relation(&self) -> Option<(f64, f64)> {
        let y0 = self
            .map_from_odom_of(&Sim2::new(self.scale, 0.0, Vector2::zeros()))?
            .yaw;
        let y1 = self
            .map_from_odom_of(&Sim2::new(self.scale, 0.5, Vector2::zeros()))?
            .yaw;
        let sign = if wrap(y1 - y0) >= 0.0 { 1.0 } else { -1.0 };
        Some((y0, sign))
    }

    /// The density pixel of the odom point `(x, y)` (at camera 0's height).
    pub fn density_px_of(&self, odom_xy: &Vector2<f64>) -> Option<Point2<f64>> {
        let ground_from_camera0 = self.scene.ground_from_cameras.first()?;
        let z = self.odom_from_camera0.translation.vector.z;
        let p = Point3::new(odom_xy.x, odom_xy.y, z);
        let g = ground_from_camera0 * self.odom_from_camera0.inverse() * p;
        let px = self
            .scene
            .density
            .projection
            .pixel_from_ground(&Point2::new(g.x, g.z));
        px.iter().all(|v| v.is_finite()).then_some(px)
    }

    /// The `plan_from_density` that implies `map_from_odom` (the anchor-free inverse of
    /// [`Self::map_from_odom_of`]: yaw through [`Self::yaw_relation`], translation through the
    /// odom origin's density pixel).
    pub fn plan_from_density_of(&self, map_from_odom: &Pose2) -> Option<Sim2> {
        let (offset, sign) = self.yaw_relation()?;
        let rotation = sign * wrap(map_from_odom.yaw - offset);
        let probe = Vector2::zeros();
        let d = self.density_px_of(&probe)?;
        let m = map_from_odom.apply(&probe);
        let plan = self.geometry.map_to_plan_px(&Point2::new(m.x, m.y));
        let rotated = Sim2::new(self.scale, rotation, Vector2::zeros()).apply(&d);
        Some(Sim2::new(
            self.scale,
            rotation,
            Vector2::new(plan.x - rotated.x, plan.y - rotated.y),
        ))
    }

    /// The matcher's request for a belief query.
    pub fn volume_request(&self, query: &EvidenceQuery) -> Option<VolumeRequest> {
        let (offset, sign) = self.yaw_relation()?;
        let anchor = self.density_px_of(&query.anchor_odom)?;
        Some(VolumeRequest {
            scale: self.scale,
            rotations_rad: query
                .bins
                .iter()
                .map(|&(_, yaw)| sign * wrap(yaw - offset))
                .collect(),
            anchor_density_px: anchor,
            cell_px: query.grid.cell_px,
            width: query.grid.width,
            height: query.grid.height,
            window: query.window.map(|(centre, radius_cells)| VolumeWindow {
                centre,
                radius_cells,
            }),
        })
    }
}

/// The log-likelihood ratios of a volume scored for `query`: bins the query left out, and cells
/// outside its window, carry none (0).
pub fn evidence_of(
    query: &EvidenceQuery,
    volume: &ScoreVolume,
    calibration: &ScoreCalibration,
    weight: f32,
) -> Option<LlrVolume> {
    let g = query.grid;
    if (volume.width, volume.height, volume.rotations) != (g.width, g.height, query.bins.len()) {
        return None;
    }
    let mut llr = vec![0.0f32; g.len()];
    let slice = g.slice_len();
    for (r, &(bin, _)) in query.bins.iter().enumerate() {
        let src = volume.scores.get(r * slice..(r + 1) * slice)?;
        let dst = llr.get_mut(bin * slice..(bin + 1) * slice)?;
        for (d, &s) in dst.iter_mut().zip(src) {
            *d = if s.is_nan() {
                0.0
            } else {
                weight * calibration.llr_of(s)
            };
        }
    }
    Some(LlrVolume {
        width: g.width,
        height: g.height,
        yaw_bins: g.yaw_bins,
        llr,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use fpl_core::cloud::PointCloud;
    use fpl_core::density::DensityParams;
    use fpl_core::ground_frame::GroundFrame;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    /// A scene of a box room seen from camera 0 level with the floor, gravity down its y.
    fn scene() -> GroundScene {
        let mut points = Vec::new();
        for i in 0..400 {
            let t = f64::from(i) / 400.0;
            for (x, z) in [
                (-3.0 + 6.0 * t, 5.0),
                (-3.0, 1.0 + 4.0 * t),
                (3.0, 1.0 + 4.0 * t),
            ] {
                for y in [-1.0, 0.0, 1.0] {
                    points.push(Point3::new(x, y, z));
                }
            }
        }
        let cloud = PointCloud {
            points,
            confidence: None,
        };
        let ground = GroundFrame::from_gravity(Vector3::new(0.0, 1.0, 0.0)).unwrap();
        GroundScene::from_cloud(
            &cloud,
            &ground,
            &DensityParams::default(),
            &[Rigid3::identity()],
            &[0],
            true,
        )
        .unwrap()
    }

    /// Camera 0 of a ground robot at odom (2, 1), looking along odom yaw 0.4.
    fn odom_from_camera0() -> Rigid3 {
        let optical = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix(
            &nalgebra::Matrix3::new(0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0),
        ));
        Rigid3::from_parts(
            Translation3::new(2.0, 1.0, 1.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.4) * optical,
        )
    }

    #[test]
    fn plan_from_density_and_map_from_odom_invert_each_other() {
        let scene = scene();
        let camera = odom_from_camera0();
        let geometry = MapGeometry {
            width_px: 800,
            height_px: 600,
            resolution_m_per_px: 0.05,
            origin: [-3.0, 2.0, 0.3],
        };
        let scale = geometry
            .known_plan_from_density_scale(scene.density.projection.scale)
            .unwrap();
        let frame = SceneFrame {
            scene: &scene,
            odom_from_camera0: &camera,
            geometry: &geometry,
            scale,
        };
        let (offset, sign) = frame.yaw_relation().unwrap();
        assert_eq!(sign.abs(), 1.0);
        for truth in [Pose2::new(10.0, 7.0, 0.6), Pose2::new(4.0, 20.0, -2.5)] {
            let p = frame.plan_from_density_of(&truth).unwrap();
            let back = frame.map_from_odom_of(&p).unwrap();
            assert!(back.minus(&truth).norm() < 1e-9, "{truth:?} -> {back:?}");
            assert!((wrap(offset + sign * p.rotation_rad - truth.yaw)).abs() < 1e-9);
            // The anchor's density pixel lands on the plan pixel of its map position.
            let a = Vector2::new(3.5, -1.0);
            let d = frame.density_px_of(&a).unwrap();
            let m = truth.apply(&a);
            let plan = geometry.map_to_plan_px(&Point2::new(m.x, m.y));
            let got = p.apply(&d);
            assert!((got - plan).norm() < 1e-6, "{got} {plan}");
        }
    }

    #[test]
    fn left_out_bins_and_cells_carry_no_evidence() {
        let grid = fpl_tracking::belief::BeliefGrid::new(20, 10, 2.0, 4).unwrap();
        let query = EvidenceQuery {
            grid,
            anchor_odom: Vector2::zeros(),
            bins: vec![(2, 3.0)],
            window: None,
        };
        let mut scores = vec![1.0f32; grid.slice_len()];
        scores[3] = f32::NAN;
        let volume = ScoreVolume {
            width: grid.width,
            height: grid.height,
            rotations: 1,
            scores,
        };
        let cal = ScoreCalibration {
            lo: 0.0,
            hi: 1.0,
            llr: vec![-2.0, 4.0],
        };
        let e = evidence_of(&query, &volume, &cal, 0.5).unwrap();
        assert_eq!(e.at(2, 0, 0), 2.0);
        assert_eq!(e.at(2, 3, 0), 0.0, "NaN: outside the window");
        assert_eq!(e.at(1, 0, 0), 0.0, "a bin not scored");
        let bad = ScoreVolume {
            rotations: 2,
            ..volume
        };
        assert!(evidence_of(&query, &bad, &cal, 1.0).is_none());
    }
}
