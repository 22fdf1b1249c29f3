//! `map` (`publish.map`): the drawing as nav_msgs/OccupancyGrid, what map_server would serve
//! for it, so RViz shows the robot on the drawing and nav2's planners can use it. One cell
//! per wall-mask pixel ([`WallMask`]: the drawing's own pixel when its long side is at most
//! 1024 px, else a block of them), walls 100, the building's inside 0, outside -1
//! ([`fpl_core::floorplan::occupancy`]), placed by `floorplan.resolution` and
//! `floorplan.origin`.

use fpl_core::floorplan::occupancy::{DOOR_CLOSE_M, occupancy};
use fpl_core::floorplan::walls::WallMask;
use fpl_engine::convert::{header, quaternion_msg};
use fpl_engine::floorplan_store::StoredFloorplan;
use fpl_msgs::builtin_interfaces::Time;
use fpl_msgs::geometry_msgs::{Point, Pose};
use fpl_msgs::nav_msgs::{MapMetaData, OccupancyGrid};
use nalgebra::{UnitQuaternion, Vector3};

/// The unresolved name of the map topic (map_server's).
pub const MAP_TOPIC: &str = "map";

/// The occupancy grid of `plan`; `None` when its resolution is unknown or it has no wall.
pub fn map_grid(plan: &StoredFloorplan, stamp_ns: i64, frame: &str) -> Option<OccupancyGrid> {
    map_grid_of(plan, &WallMask::from_image(&plan.image)?, stamp_ns, frame)
}

/// The occupancy grid of `plan` from its wall mask `mask` (read from `plan.image`); `None`
/// when the resolution is unknown.
pub fn map_grid_of(
    plan: &StoredFloorplan,
    mask: &WallMask,
    stamp_ns: i64,
    frame: &str,
) -> Option<OccupancyGrid> {
    let resolution = plan.geometry.resolution_m_per_px;
    if !(resolution.is_finite() && resolution > 0.0) {
        return None;
    }
    let cell_m = resolution * mask.original_per_px;
    let close_px = (DOOR_CLOSE_M / cell_m).round().max(1.0) as usize;
    let cells = occupancy(mask, close_px);
    // Grid row 0 is the bottom of the drawing: the mask's rows reversed.
    let data: Vec<i8> = cells
        .chunks(mask.width.max(1))
        .rev()
        .flatten()
        .copied()
        .collect();
    // The mask's last row may reach below the drawing's bottom edge (a partial block): the
    // grid's origin is that row's corner, `overhang` drawing pixels below the drawing's.
    let overhang = mask.height as f64 * mask.original_per_px - f64::from(plan.image.height());
    let [x0, y0, yaw] = plan.geometry.origin;
    let down = overhang * resolution;
    let (sin, cos) = yaw.sin_cos();
    let origin = Pose {
        position: Point {
            x: x0 + down * sin,
            y: y0 - down * cos,
            z: 0.0,
        },
        orientation: quaternion_msg(&UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)),
    };
    Some(OccupancyGrid {
        header: header(stamp_ns, frame),
        info: MapMetaData {
            map_load_time: Time::from_nanos(stamp_ns),
            resolution: cell_m as f32,
            width: u32::try_from(mask.width).ok()?,
            height: u32::try_from(mask.height).ok()?,
            origin,
        },
        data,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use fpl_core::floorplan::occupancy::{FREE, OCCUPIED, UNKNOWN};
    use fpl_core::poses::MapGeometry;
    use image::{Rgb, RgbImage};

    /// A white 200 x 120 drawing with a black 3-px room outline from (20, 10) to (179, 109).
    fn plan(resolution: f64, origin: [f64; 3]) -> StoredFloorplan {
        let mut image = RgbImage::from_pixel(200, 120, Rgb([255, 255, 255]));
        for x in 20..180 {
            for y in 10..110 {
                let edge = !(23..177).contains(&x) || !(13..107).contains(&y);
                if edge {
                    image.put_pixel(x, y, Rgb([0, 0, 0]));
                }
            }
        }
        StoredFloorplan {
            geometry: MapGeometry {
                width_px: 200,
                height_px: 120,
                resolution_m_per_px: resolution,
                origin,
            },
            image,
            source: "test".into(),
        }
    }

    #[test]
    fn every_cell_is_its_drawing_pixel_flipped_to_rows_from_the_bottom() {
        let p = plan(0.05, [-3.0, 2.0, 0.0]);
        let grid = map_grid(&p, 5, "map").unwrap();
        assert_eq!((grid.info.width, grid.info.height), (200, 120));
        assert!((f64::from(grid.info.resolution) - 0.05).abs() < 1e-9);
        assert_eq!(grid.info.origin.position.x, -3.0);
        assert_eq!(grid.info.origin.position.y, 2.0);
        assert_eq!(grid.header.frame_id, "map");
        for y in 0..120u32 {
            for x in 0..200u32 {
                let cell = grid.data[((119 - y) * 200 + x) as usize];
                let black = p.image.get_pixel(x, y).0 == [0, 0, 0];
                assert_eq!(cell == OCCUPIED, black, "pixel ({x}, {y})");
            }
        }
        let at = |x: u32, y: u32| grid.data[((119 - y) * 200 + x) as usize];
        assert_eq!(at(100, 60), FREE);
        assert_eq!(at(5, 5), UNKNOWN);
        assert_eq!(at(190, 115), UNKNOWN);
    }

    #[test]
    fn no_resolution_no_map_and_a_rotated_origin_is_kept() {
        assert!(map_grid(&plan(0.0, [0.0; 3]), 0, "map").is_none());
        let grid = map_grid(&plan(0.1, [1.0, 1.0, 0.5]), 0, "map").unwrap();
        let q = grid.info.origin.orientation;
        assert!((2.0 * q.z.atan2(q.w) - 0.5).abs() < 1e-12);
        assert_eq!(grid.info.origin.position.x, 1.0);
    }
}
