//! A scene's ground truth as one JSON document (`truth.json` beside the bag): the camera,
//! its intrinsics in the 518 x 518 model input of method.md §1.1, every view's pose in the map and
//! in odom, and the chunk-relative poses of the first group of views, which the fixture models
//! (`tools/make_fixture_models.py`) bake in. Matrices are 4 x 4, row-major, flattened.

use super::scene::{CAMERA_FRAME, Scene};
use super::sensor::PinholeCamera;
use super::trajectory::TrajectoryKind;
use fpl_core::frames::rigid::Rigid3;
use nalgebra::Vector3;
use serde::Serialize;

/// The `format` of the document.
pub const TRUTH_FORMAT: &str = "floorplan_localizer-sim-truth/1";
/// Side of the square model input of the learned reconstruction (method.md §1.1).
pub const MODEL_INPUT_PX: u32 = 518;

/// The truth of a scene.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Truth {
    /// [`TRUTH_FORMAT`].
    pub format: String,
    /// The building's name.
    pub world: String,
    /// The trajectory kind.
    pub trajectory: String,
    /// The scene's seed.
    pub seed: u64,
    /// The camera optical frame id of the images.
    pub frame_id: String,
    /// The camera (pixel `(u, v)` looks along `((u - cx) / fx, (v - cy) / fy, 1)`).
    pub camera: Intrinsics,
    /// The camera in the model input after method.md §1.1 preprocessing.
    pub model_input: ModelInput,
    /// Views per group: the spin's views per spot for `spins`, else `chunk.max_views`.
    pub group_views: usize,
    /// Every view.
    pub views: Vec<ViewTruth>,
    /// `inverse(map_from_camera[0]) * map_from_camera[i]` for the first `group_views` views
    /// (fewer when the scene has fewer).
    pub cam0_from_ci: Vec<[f64; 16]>,
}

/// Pinhole intrinsics, pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Intrinsics {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Focal length along x.
    pub fx: f64,
    /// Focal length along y.
    pub fy: f64,
    /// Principal point, column.
    pub cx: f64,
    /// Principal point, row.
    pub cy: f64,
    /// Vertical field of view `2 atan(height / 2 / fy)`, radians.
    pub vfov_rad: f64,
}

/// The camera in the 518 x 518 model input: the long side resized to 518 and the short side
/// to `round_half_even(short * 518 / long / 14) * 14` (per-axis scales `sx`, `sy`), then
/// centred on white padding. With pixel centres mapped as `(u + 0.5) * sx - 0.5`, the
/// intrinsics become `fx * sx`, `(cx + 0.5) * sx - 0.5 + pad_left` (and likewise in y).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ModelInput {
    /// Side of the square input.
    pub size: u32,
    /// Columns of the resized image.
    pub resized_width: u32,
    /// Rows of the resized image.
    pub resized_height: u32,
    /// White columns left of the image.
    pub pad_left: u32,
    /// White rows above the image.
    pub pad_top: u32,
    /// Focal length along x.
    pub fx: f64,
    /// Focal length along y.
    pub fy: f64,
    /// Principal point, column.
    pub cx: f64,
    /// Principal point, row.
    pub cy: f64,
}

/// One view's truth.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ViewTruth {
    /// Index in the recording.
    pub index: usize,
    /// Stamp of its images, ns.
    pub stamp_ns: i64,
    /// The camera optical frame in the map.
    pub map_from_camera: [f64; 16],
    /// The camera optical frame in odom (from the odometry the bag reports).
    pub odom_from_camera: [f64; 16],
    /// The map's up (+z) in the camera frame (OpenCV axes): GeoCalib's gravity vector
    /// `(-sin(roll) cos(pitch), -cos(roll) cos(pitch), sin(pitch))`.
    pub up_in_camera: [f64; 3],
    /// GeoCalib's roll of the view, `atan2(-up_x, -up_y)`, radians.
    pub roll_rad: f64,
    /// GeoCalib's pitch of the view, `asin(up_z)` (positive: looking up), radians.
    pub pitch_rad: f64,
}

/// `pose` as a row-major 4 x 4 matrix.
pub fn row_major(pose: &Rigid3) -> [f64; 16] {
    let m = pose.to_homogeneous();
    let mut out = [0.0; 16];
    for r in 0..4 {
        for c in 0..4 {
            out[4 * r + c] = m[(r, c)];
        }
    }
    out
}

/// The camera's intrinsics.
pub fn intrinsics(camera: &PinholeCamera) -> Intrinsics {
    let (cx, cy) = camera.centre();
    let f = camera.focal_px;
    Intrinsics {
        width: camera.width_px,
        height: camera.height_px,
        fx: f,
        fy: f,
        cx,
        cy,
        vfov_rad: 2.0 * (f64::from(camera.height_px) / 2.0 / f).atan(),
    }
}

/// The camera in the [`MODEL_INPUT_PX`] model input ([`ModelInput`]).
pub fn model_input(camera: &PinholeCamera) -> ModelInput {
    let size = MODEL_INPUT_PX;
    let (w, h) = (camera.width_px.max(1), camera.height_px.max(1));
    let (long, short) = (w.max(h), w.min(h));
    let short_px = ((f64::from(short) * f64::from(size) / f64::from(long) / 14.0)
        .round_ties_even()
        .max(1.0)
        * 14.0) as u32;
    let short_px = short_px.min(size);
    let (rw, rh) = if w >= h {
        (size, short_px)
    } else {
        (short_px, size)
    };
    let (sx, sy) = (f64::from(rw) / f64::from(w), f64::from(rh) / f64::from(h));
    let (pad_left, pad_top) = ((size - rw) / 2, (size - rh) / 2);
    let (cx, cy) = camera.centre();
    ModelInput {
        size,
        resized_width: rw,
        resized_height: rh,
        pad_left,
        pad_top,
        fx: camera.focal_px * sx,
        fy: camera.focal_px * sy,
        cx: (cx + 0.5) * sx - 0.5 + f64::from(pad_left),
        cy: (cy + 0.5) * sy - 0.5 + f64::from(pad_top),
    }
}

/// The truth of `scene`.
pub fn truth(scene: &Scene) -> Truth {
    let group_views = if scene.options.trajectory == TrajectoryKind::Spins {
        scene.options.spin_views
    } else {
        scene.options.max_views
    };
    let base_from_camera = scene.trajectory.base_from_camera;
    let views: Vec<ViewTruth> = (0..scene.odom_from_base.len())
        .filter_map(|i| {
            let map_from_camera = scene.trajectory.map_from_camera(i)?;
            let odom_from_camera = scene.odom_from_base.get(i)? * base_from_camera;
            let up = map_from_camera.rotation.inverse() * Vector3::z();
            Some(ViewTruth {
                index: i,
                stamp_ns: scene.stamp_ns(i),
                map_from_camera: row_major(&map_from_camera),
                odom_from_camera: row_major(&odom_from_camera),
                up_in_camera: [up.x, up.y, up.z],
                roll_rad: (-up.x).atan2(-up.y),
                pitch_rad: up.z.clamp(-1.0, 1.0).asin(),
            })
        })
        .collect();
    let cam0_from_ci = match scene.trajectory.map_from_camera(0) {
        Some(c0) => {
            let inv = c0.inverse();
            (0..group_views.min(views.len()))
                .filter_map(|i| scene.trajectory.map_from_camera(i))
                .map(|ci| row_major(&(inv * ci)))
                .collect()
        }
        None => Vec::new(),
    };
    Truth {
        format: TRUTH_FORMAT.into(),
        world: scene.world.name.clone(),
        trajectory: scene.options.trajectory.to_string(),
        seed: scene.options.seed,
        frame_id: CAMERA_FRAME.into(),
        camera: intrinsics(&scene.options.camera),
        model_input: model_input(&scene.options.camera),
        group_views,
        views,
        cam0_from_ci,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_518_by_392_camera_is_padded_not_resized() {
        let cam = PinholeCamera {
            width_px: 518,
            height_px: 392,
            focal_px: 300.0,
        };
        let m = model_input(&cam);
        assert_eq!((m.resized_width, m.resized_height), (518, 392));
        assert_eq!((m.pad_left, m.pad_top), (0, 63));
        assert_eq!((m.fx, m.fy, m.cx, m.cy), (300.0, 300.0, 259.0, 259.0));
        let i = intrinsics(&cam);
        assert!((i.vfov_rad - 2.0 * (196.0f64 / 300.0).atan()).abs() < 1e-15);
        // The default camera: 160 x 120 -> 518 x 392 (120 * 518 / 160 / 14 = 27.75 -> 28).
        let m = model_input(&PinholeCamera::DEFAULT);
        assert_eq!(
            (m.resized_width, m.resized_height, m.pad_top),
            (518, 392, 63)
        );
    }
}
