//! The floorplan the engine aligns to, and where it sits in the map frame (method.md §3.1, 3.3).
//!
//! Three sources, one result (an RGB8 drawing and its [`MapGeometry`]):
//! - a `sensor_msgs/Image` on `topics.floorplan`, read by
//!   [`floorplan_from_raw`](fpl_core::floorplan::floorplan_from_raw); resolution and origin
//!   come from `floorplan.resolution` / `floorplan.origin`;
//! - a `nav_msgs/OccupancyGrid`, drawn as map_server's `map_saver` draws it (free = white 254,
//!   occupied = black 0, unknown = grey 205, values between shaded linearly) with its rows
//!   flipped (the grid's row 0 is the bottom of the map, an image's is the top); its
//!   resolution and origin (the pose of cell (0, 0)'s corner, yaw only) override the params;
//! - a file the caller loaded from `floorplan.path` ([`FloorplanFile`]), whose map_server YAML
//!   values, when given, override the params.
//!
//! A newer floorplan replaces the older one (transient-local topics re-deliver it).

use super::convert::{ConvertError, rotation_from_msg, yaw_of};
use super::inputs::FloorplanFile;
use crate::params::FloorplanParams;
use fpl_core::floorplan::{FloorplanError, RawImage, floorplan_from_raw};
use fpl_core::poses::{MapGeometry, PoseError};
use fpl_msgs::nav_msgs::OccupancyGrid;
use fpl_msgs::sensor_msgs::Image;
use image::{Rgb, RgbImage};
use thiserror::Error;

/// Grey of an unknown cell (map_server's `map_saver`).
const UNKNOWN_GREY: u8 = 205;
/// Grey of a free cell (map_server's `map_saver`).
const FREE_GREY: u8 = 254;

/// Why a floorplan message or file was refused.
#[derive(Debug, Error)]
pub enum FloorplanStoreError {
    /// The image message could not be read.
    #[error("floorplan image: {0}")]
    Image(#[from] FloorplanError),
    /// The grid's data length is not width x height.
    #[error("occupancy grid has {got} cells, {width} x {height} = {required} required")]
    GridSize {
        /// Cells received.
        got: usize,
        /// Grid width.
        width: u32,
        /// Grid height.
        height: u32,
        /// Cells required.
        required: u64,
    },
    /// The grid's resolution is not a positive number.
    #[error("occupancy grid resolution {resolution} must be > 0")]
    GridResolution {
        /// The resolution given.
        resolution: f32,
    },
    /// The grid's origin orientation is not a rotation.
    #[error("occupancy grid origin: {0}")]
    GridOrigin(#[from] ConvertError),
    /// The resulting geometry is out of range (empty image, non-finite origin).
    #[error("floorplan geometry: {0}")]
    Geometry(#[from] PoseError),
}

/// A floorplan ready for matching.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredFloorplan {
    /// The original drawing, RGB8.
    pub image: RgbImage,
    /// Its place in the map frame.
    pub geometry: MapGeometry,
    /// Where it came from (`topic /floorplan`, a file name), for logs.
    pub source: String,
}

/// The geometry of a `width` x `height` drawing with the given resolution and origin.
fn geometry(
    image: &RgbImage,
    resolution_m_per_px: f64,
    origin: [f64; 3],
) -> Result<MapGeometry, PoseError> {
    let g = MapGeometry {
        width_px: image.width(),
        height_px: image.height(),
        resolution_m_per_px,
        origin,
    };
    g.validate()?;
    Ok(g)
}

/// A floorplan from a `sensor_msgs/Image`, placed by the params.
pub fn from_image(
    msg: &Image,
    params: &FloorplanParams,
    source: &str,
) -> Result<StoredFloorplan, FloorplanStoreError> {
    let raw = RawImage {
        width: msg.width,
        height: msg.height,
        encoding: &msg.encoding,
        step: msg.step as usize,
        data: &msg.data,
    };
    let image = floorplan_from_raw(&raw)?;
    let geometry = geometry(&image, params.resolution, params.origin)?;
    Ok(StoredFloorplan {
        image,
        geometry,
        source: source.to_string(),
    })
}

/// A floorplan loaded from `floorplan.path`; YAML values override the params.
pub fn from_file(
    file: &FloorplanFile,
    params: &FloorplanParams,
) -> Result<StoredFloorplan, FloorplanStoreError> {
    let resolution = file.resolution_m_per_px.unwrap_or(params.resolution);
    let origin = file.origin.unwrap_or(params.origin);
    let geometry = geometry(&file.image, resolution, origin)?;
    Ok(StoredFloorplan {
        image: file.image.clone(),
        geometry,
        source: file.source.clone(),
    })
}

/// The grey of one occupancy value (-1 unknown, 0 free ... 100 occupied).
fn cell_grey(value: i8) -> u8 {
    match value {
        v if !(0..=100).contains(&v) => UNKNOWN_GREY,
        v => {
            let occupied = f64::from(v) / 100.0;
            (f64::from(FREE_GREY) * (1.0 - occupied)).round() as u8
        }
    }
}

/// A floorplan drawn from an occupancy grid, placed by the grid's own metadata.
pub fn from_grid(
    grid: &OccupancyGrid,
    source: &str,
) -> Result<StoredFloorplan, FloorplanStoreError> {
    let (width, height) = (grid.info.width, grid.info.height);
    let required = u64::from(width) * u64::from(height);
    if grid.data.len() as u64 != required {
        return Err(FloorplanStoreError::GridSize {
            got: grid.data.len(),
            width,
            height,
            required,
        });
    }
    let resolution = grid.info.resolution;
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(FloorplanStoreError::GridResolution { resolution });
    }
    let mut image = RgbImage::new(width, height);
    for (row, cells) in grid.data.chunks(width.max(1) as usize).enumerate() {
        let y = height.saturating_sub(1).saturating_sub(row as u32);
        for (x, value) in cells.iter().enumerate() {
            let g = cell_grey(*value);
            image.put_pixel(x as u32, y, Rgb([g, g, g]));
        }
    }
    let origin_pose = &grid.info.origin;
    let yaw = yaw_of(&rotation_from_msg(&origin_pose.orientation)?);
    let origin = [origin_pose.position.x, origin_pose.position.y, yaw];
    let geometry = geometry(&image, f64::from(resolution), origin)?;
    Ok(StoredFloorplan {
        image,
        geometry,
        source: source.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use fpl_msgs::geometry_msgs::Pose;
    use fpl_msgs::nav_msgs::MapMetaData;

    fn grid() -> OccupancyGrid {
        let mut info = MapMetaData {
            resolution: 0.5,
            width: 3,
            height: 2,
            origin: Pose::default(),
            ..MapMetaData::default()
        };
        info.origin.position.x = -1.0;
        info.origin.position.y = 2.0;
        let (s, c) = (0.25f64).sin_cos();
        info.origin.orientation.z = s;
        info.origin.orientation.w = c;
        OccupancyGrid {
            info,
            // Row 0 (bottom): free, occupied, unknown; row 1 (top): 50, 0, 100.
            data: vec![0, 100, -1, 50, 0, 100],
            ..OccupancyGrid::default()
        }
    }

    #[test]
    fn grid_rows_flip_and_metadata_overrides() {
        let stored = from_grid(&grid(), "/floorplan").unwrap();
        let img = &stored.image;
        assert_eq!((img.width(), img.height()), (3, 2));
        // Bottom image row (y = 1) is the grid's row 0.
        assert_eq!(img.get_pixel(0, 1).0, [FREE_GREY; 3]);
        assert_eq!(img.get_pixel(1, 1).0, [0; 3]);
        assert_eq!(img.get_pixel(2, 1).0, [UNKNOWN_GREY; 3]);
        assert_eq!(img.get_pixel(0, 0).0, [127; 3]);
        assert_eq!(stored.geometry.resolution_m_per_px, 0.5);
        assert_eq!(stored.geometry.origin[0], -1.0);
        assert!((stored.geometry.origin[2] - 0.5).abs() < 1e-12);
    }

    #[test]
    fn grid_errors_are_typed() {
        let mut short = grid();
        short.data.pop();
        assert!(matches!(
            from_grid(&short, "x"),
            Err(FloorplanStoreError::GridSize { got: 5, .. })
        ));
        // Dimensions claiming 2^64 cells around six: refused before an image is made.
        let mut huge = grid();
        (huge.info.width, huge.info.height) = (u32::MAX, u32::MAX);
        assert!(matches!(
            from_grid(&huge, "x"),
            Err(FloorplanStoreError::GridSize { got: 6, required, .. })
                if required == u64::from(u32::MAX) * u64::from(u32::MAX)
        ));
        let mut empty = grid();
        (empty.info.width, empty.info.height) = (0, u32::MAX);
        empty.data.clear();
        assert!(matches!(
            from_grid(&empty, "x"),
            Err(FloorplanStoreError::Geometry(_))
        ));
        let mut zero = grid();
        zero.info.resolution = 0.0;
        assert!(matches!(
            from_grid(&zero, "x"),
            Err(FloorplanStoreError::GridResolution { .. })
        ));
    }

    #[test]
    fn image_message_uses_the_params() {
        let msg = Image {
            width: 2,
            height: 1,
            encoding: "mono8".into(),
            step: 2,
            data: vec![0, 255],
            ..Image::default()
        };
        let params = FloorplanParams {
            resolution: 0.05,
            ..FloorplanParams::default()
        };
        let stored = from_image(&msg, &params, "/floorplan").unwrap();
        assert_eq!(stored.geometry.width_px, 2);
        assert_eq!(stored.geometry.resolution_m_per_px, 0.05);
        let bad = Image {
            encoding: "32FC1".into(),
            ..msg
        };
        assert!(matches!(
            from_image(&bad, &params, "/floorplan"),
            Err(FloorplanStoreError::Image(_))
        ));
    }
}
