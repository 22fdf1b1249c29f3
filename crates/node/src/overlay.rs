//! `~/overlay` (`publish.overlay: true`): each aligned chunk's density map and cameras drawn
//! on the floorplan ([`fpl_report::overlay`], the picture `align` and the suites write), as
//! a sensor_msgs/Image rgb8 for RViz and Foxglove, stamped with the chunk's newest view.

use fpl_core::floorplan::walls::WallMask;
use fpl_engine::convert::header;
use fpl_engine::floorplan_store::StoredFloorplan;
use fpl_engine::outputs::ChunkDetail;
use fpl_msgs::sensor_msgs::Image;
use fpl_report::overlay::{cameras_plan_px, draw_overlay_with_cameras};
use image::GrayImage;

/// The unresolved name of the overlay topic.
pub const OVERLAY_TOPIC: &str = "~/overlay";
/// The unresolved name of the belief topic.
pub const BELIEF_TOPIC: &str = "~/belief";
/// The unresolved name of the wall-mask topic.
pub const WALLS_TOPIC: &str = "~/walls";

/// `~/walls` (`publish.walls: true`): the wall mask the matcher and the belief read from the
/// drawing ([`WallMask`]), mono8, 255 = wall, one pixel per `original_per_px` drawing pixels;
/// `None` when the drawing has no wall at all.
pub fn walls_image(plan: &StoredFloorplan, stamp_ns: i64, frame: &str) -> Option<Image> {
    Some(mask_image(
        &WallMask::from_image(&plan.image)?,
        stamp_ns,
        frame,
    ))
}

/// `~/walls` of a wall mask already read from the drawing.
pub fn mask_image(mask: &WallMask, stamp_ns: i64, frame: &str) -> Image {
    let data = mask.wall.iter().map(|&w| if w { 255 } else { 0 }).collect();
    mono8(stamp_ns, frame, mask.width, mask.height, data)
}

/// A mono8 image of `width x height` pixels, row-major, no padding.
fn mono8(stamp_ns: i64, frame: &str, width: usize, height: usize, data: Vec<u8>) -> Image {
    let width = u32::try_from(width).unwrap_or(u32::MAX);
    Image {
        header: header(stamp_ns, frame),
        height: u32::try_from(height).unwrap_or(u32::MAX),
        width,
        encoding: "mono8".into(),
        is_bigendian: 0,
        step: width,
        data,
    }
}

/// `~/belief` (`publish.belief: true`): the belief of localization over time seen from above,
/// mono8, one pixel per cell (the drawing's pixels divided by `tracker.cell_m`), 255 at the most
/// probable cell, square-root scaled.
pub fn belief_image(belief: &fpl_tracking::belief::Belief, stamp_ns: i64, frame: &str) -> Image {
    let g = belief.grid();
    mono8(stamp_ns, frame, g.width, g.height, belief.top_view())
}

/// The overlay of an aligned chunk (density and alignment known), `None` otherwise, with the
/// cameras where the chunk placed them ([`ChunkDetail::map_from_cameras`]).
pub fn overlay_image(detail: &ChunkDetail, plan: &StoredFloorplan) -> Option<Image> {
    let density = detail.density.as_ref()?;
    let plan_from_density = detail.plan_from_density.as_ref()?;
    let gray = GrayImage::from_raw(density.size_px, density.size_px, density.pixels.clone())?;
    let cameras = cameras_plan_px(&plan.geometry, &detail.map_from_cameras());
    let rgb = draw_overlay_with_cameras(&plan.image, &gray, plan_from_density, &cameras);
    let (width, height) = rgb.dimensions();
    let stamp_ns = detail.stamps_ns.last().copied().unwrap_or(0);
    Some(Image {
        header: header(stamp_ns, ""),
        height,
        width,
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: width * 3,
        data: rgb.into_raw(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use fpl_core::cloud::PointCloud;
    use fpl_core::density::{DensityMap, DensityParams, density_map};
    use fpl_core::frames::Sim2;
    use fpl_core::ground_frame::GroundFrame;
    use fpl_core::poses::MapGeometry;
    use image::{Rgb, RgbImage};
    use nalgebra::{Isometry3, Point2, Point3, Translation3, UnitQuaternion, Vector2, Vector3};

    /// A real density map (only its pixels and size matter to the overlay).
    fn small_density() -> DensityMap {
        let points: Vec<Point3<f64>> = (0..400)
            .map(|i| Point3::new(f64::from(i % 20) * 0.1, 0.5, f64::from(i / 20) * 0.1))
            .collect();
        let cloud = PointCloud::new(points, None).unwrap();
        let ground = GroundFrame::from_gravity(Vector3::y()).unwrap();
        density_map(&cloud, &ground, &DensityParams::default()).unwrap()
    }

    fn plan() -> StoredFloorplan {
        StoredFloorplan {
            image: RgbImage::from_pixel(200, 100, Rgb([255, 255, 255])),
            geometry: MapGeometry {
                width_px: 200,
                height_px: 100,
                resolution_m_per_px: 0.05,
                origin: [1.0, 2.0, 0.0],
            },
            source: "test".into(),
        }
    }

    #[test]
    fn the_walls_image_is_the_drawings_wall_mask_and_a_blank_drawing_has_none() {
        let mut plan = plan();
        assert!(walls_image(&plan, 3, "map").is_none());
        for x in 20..180 {
            plan.image.put_pixel(x, 50, Rgb([0, 0, 0]));
        }
        let msg = walls_image(&plan, 3, "map").unwrap();
        assert_eq!((msg.width, msg.height, msg.step), (200, 100, 200));
        assert_eq!(
            (msg.encoding.as_str(), msg.header.frame_id.as_str()),
            ("mono8", "map")
        );
        let row: Vec<u8> = msg.data[50 * 200..51 * 200].to_vec();
        assert!(row[20..180].iter().all(|&v| v == 255));
        assert_eq!(msg.data.iter().filter(|&&v| v == 255).count(), 160);
    }

    #[test]
    fn cameras_go_to_plan_pixels_by_the_map_geometry() {
        let plan = plan();
        // Map (3, 4) -> local (2, 2) m -> (40, 100 - 40) px.
        let camera =
            Isometry3::from_parts(Translation3::new(3.0, 4.0, 1.2), UnitQuaternion::identity());
        let px = cameras_plan_px(&plan.geometry, &[camera]);
        assert!((px[0] - Point2::new(40.0, 60.0)).norm() < 1e-9, "{px:?}");
    }

    #[test]
    fn an_aligned_chunk_gives_an_rgb8_image_of_the_plan_size() {
        let plan = plan();
        let mut density = small_density();
        density.size_px = 8;
        density.pixels = vec![0; 64];
        let mut detail = ChunkDetail {
            chunk_id: 4,
            num_views: 1,
            density: Some(density),
            plan_from_density: Some(Sim2::new(1.0, 0.0, Vector2::new(10.0, 10.0))),
            status: fpl_msgs::floorplan_localizer::STATUS_OK.into(),
            score: 1.0,
            stamps_ns: vec![5, 7_000_000_001],
            odom_from_cameras: vec![],
            candidates: vec![],
            volume: None,
            decision: None,
            belief_top: None,
            truth_evidence: None,
        };
        let msg = overlay_image(&detail, &plan).unwrap();
        assert_eq!((msg.width, msg.height, msg.step), (200, 100, 600));
        assert_eq!(msg.encoding, "rgb8");
        assert_eq!(msg.data.len(), 200 * 100 * 3);
        assert_eq!(msg.header.stamp.as_nanos(), 7_000_000_001);
        // The density (plan 10..18) is drawn in the overlay colour; far away the plan is white.
        let at = |x: usize, y: usize| &msg.data[(y * 200 + x) * 3..(y * 200 + x) * 3 + 3];
        assert_eq!(at(14, 14), fpl_report::overlay::DENSITY_RGB);
        assert_eq!(at(150, 80), [255, 255, 255]);
        // A rejected chunk (no alignment) has no overlay.
        detail.plan_from_density = None;
        assert!(overlay_image(&detail, &plan).is_none());
    }
}
