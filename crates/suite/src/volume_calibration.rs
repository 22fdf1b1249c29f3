//! Volume calibration data: simulated robot tours of one side of the [`Split`] run through the
//! engine in robot mode with every chunk scored globally (every cell, every yaw bin), and rows
//! of (score, right or wrong) per chunk: the data `scripts/fit_volume_calibration.py` fits the
//! log-likelihood ratios of [`fpl_tracking::evidence`] on (train) and evaluates them on
//! (held-out).
//!
//! Scene `index` of a side: that side's world, drawing style, depth camera and seed
//! ([`Split::world`], [`Split::style`], [`Split::camera`], [`Split::seed`] with suite number
//! [`VOLUME_SUITE`]), a robot tour of [`TOUR_VIEWS`] views with drifting odometry
//! ([`tour_odometry`]), 10-view chunks, a known scale. For every chunk the true `map <- odom`
//! ([`implied_map_from_odom`] of the views' true cameras and their odometry) puts the belief's
//! anchor on one cell and yaw bin: its score is the chunk's *right* row. [`WRONG_PER_CHUNK`]
//! cells drawn uniformly (seeded) among those at least [`WRONG_BEYOND_M`] or
//! [`WRONG_BEYOND_DEG`] from the truth are its *wrong* rows.

use super::SuiteError;
use super::catalog::tour_odometry;
use super::split::Split;
use fpl_core::frames::Rigid3;
use fpl_engine::params::Params;
use fpl_engine::{ChunkDetail, ChunkVolume, Engine, Input};
use fpl_sim::recipe::{Recipe, WorldChoice, default_data_dir};
use fpl_sim::{Scene, SceneOptions, TrajectoryKind, make_scene, recording};
use fpl_tracking::{Pose2, implied_map_from_odom};
use nalgebra::Point2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;

/// The suite number of the volume calibration scenes' seeds.
pub const VOLUME_SUITE: u64 = 8;
/// Views of a tour.
pub const TOUR_VIEWS: usize = 60;
/// Wrong rows per chunk.
pub const WRONG_PER_CHUNK: usize = 100;
/// A cell is wrong this far from the truth (anchor position), metres ...
pub const WRONG_BEYOND_M: f64 = 2.0;
/// ... or this far in yaw, degrees.
pub const WRONG_BEYOND_DEG: f64 = 30.0;
/// The overrides that score every chunk globally.
pub const GLOBAL_QUERIES: [&str; 2] = ["tracker.window_m:=10000", "tracker.window_deg:=180"];

/// One scored cell with its truth.
#[derive(Debug, Clone, PartialEq)]
pub struct VolumeRow {
    /// The side of the split.
    pub split: Split,
    /// The scene index.
    pub scene: usize,
    /// The building.
    pub world: String,
    /// The drawing style.
    pub style: String,
    /// The chunk id.
    pub chunk_id: u32,
    /// The matcher's raw score of the cell.
    pub score: f32,
    /// Distance of the cell's anchor position from the truth's, metres.
    pub distance_m: f64,
    /// Yaw difference from the truth, degrees.
    pub yaw_error_deg: f64,
    /// The truth's cell (true) or a far one (false).
    pub right: bool,
}

/// The CSV header of [`VolumeRow::csv_line`].
pub const CSV_HEADER: &str =
    "split,scene,world,style,chunk_id,score,distance_m,yaw_error_deg,right";

impl VolumeRow {
    /// The row as CSV.
    pub fn csv_line(&self) -> String {
        format!(
            "{},{},{},{},{},{:.5},{:.3},{:.2},{}",
            self.split,
            self.scene,
            self.world,
            self.style,
            self.chunk_id,
            self.score,
            self.distance_m,
            self.yaw_error_deg,
            u8::from(self.right)
        )
    }
}

/// The CSV of `rows` (header first).
pub fn csv(rows: &[VolumeRow]) -> String {
    crate::calibration_data::csv_of(CSV_HEADER, rows.iter().map(VolumeRow::csv_line))
}

/// The recipe of scene `index` of `split`.
pub fn volume_recipe(split: Split, index: usize, data_dir: Option<PathBuf>) -> Recipe {
    Recipe {
        world: split.world(index),
        style: split.style(index).to_string(),
        options: SceneOptions {
            trajectory: TrajectoryKind::Tour,
            views: TOUR_VIEWS,
            max_views: 10,
            known_scale: true,
            camera: split.camera(index),
            odometry: tour_odometry(index),
            seed: split.seed(VOLUME_SUITE, index),
            ..SceneOptions::default()
        },
        data_dir: data_dir.unwrap_or_else(default_data_dir),
    }
}

/// Runs `scene` in robot mode with every chunk scored globally; every chunk's detail.
pub fn run_scored(scene: &Scene) -> Result<Vec<ChunkDetail>, SuiteError> {
    let mut params = Params::from_yaml_str(&scene.params_yaml(), "/floorplan_localizer")?;
    for o in GLOBAL_QUERIES {
        params.apply_override(o)?;
    }
    params.validate()?;
    let mut engine = Engine::new(params)?;
    engine.keep_chunk_details(true);
    let mut details = Vec::new();
    for stamped in recording(scene) {
        engine.feed(Input::from(stamped.message), stamped.log_time_ns);
        details.extend(engine.take_chunk_details());
    }
    engine.finish();
    details.extend(engine.take_chunk_details());
    Ok(details)
}

/// The true cameras of a chunk's views (by stamp).
fn true_cameras(scene: &Scene, stamps_ns: &[i64]) -> Option<Vec<Rigid3>> {
    let period = scene.options.period_ns;
    stamps_ns
        .iter()
        .map(|&t| {
            let offset = t - scene.stamp_ns(0);
            if offset < 0 || offset % period != 0 {
                return None;
            }
            scene
                .trajectory
                .map_from_camera(usize::try_from(offset / period).ok()?)
        })
        .collect()
}

/// Where a cell of a volume puts the anchor, map metres, and with which yaw.
fn cell_pose(scene: &Scene, v: &ChunkVolume, r: usize, i: usize, j: usize) -> (Point2<f64>, f64) {
    let g = v.query.grid;
    let (u, w) = g.centre_px(i, j);
    let at = scene.plan.geometry.plan_px_to_map(u, w);
    let yaw = v.query.bins.get(r).map_or(f64::NAN, |b| b.1);
    (at, yaw)
}

/// Distance (m) and yaw difference (deg) of a cell from the truth.
fn errors(at: &Point2<f64>, yaw: f64, truth_at: &Point2<f64>, truth: &Pose2) -> (f64, f64) {
    let d = yaw - truth.yaw;
    (
        (at - truth_at).norm(),
        d.sin().atan2(d.cos()).abs().to_degrees(),
    )
}

/// The rows of one chunk's volume.
pub fn chunk_rows(
    scene: &Scene,
    label: (Split, usize, &str, &str),
    detail: &ChunkDetail,
    rng: &mut ChaCha8Rng,
) -> Vec<VolumeRow> {
    let (split, index, world, style) = label;
    let Some(v) = &detail.volume else {
        return Vec::new();
    };
    let Some(truth) = true_cameras(scene, &detail.stamps_ns)
        .and_then(|t| implied_map_from_odom(&t, &detail.odom_from_cameras))
    else {
        return Vec::new();
    };
    let a = truth.apply(&v.query.anchor_odom);
    let truth_at = Point2::new(a.x, a.y);
    let g = v.query.grid;
    let (w, h) = (v.volume.width, v.volume.height);
    let row = |r: usize, i: usize, j: usize, right: bool| -> Option<VolumeRow> {
        let score = v.volume.at(r, i, j);
        if score.is_nan() {
            return None;
        }
        let (at, yaw) = cell_pose(scene, v, r, i, j);
        let (distance_m, yaw_error_deg) = errors(&at, yaw, &truth_at, &truth);
        Some(VolumeRow {
            split,
            scene: index,
            world: world.to_string(),
            style: style.to_string(),
            chunk_id: detail.chunk_id,
            score,
            distance_m,
            yaw_error_deg,
            right,
        })
    };
    let mut rows = Vec::new();
    // The truth's cell and nearest scored bin.
    let px = scene.plan.geometry.map_to_plan_px(&truth_at);
    let (ci, cj) = g.cell_of_px(px.x, px.y);
    let (ci, cj) = (ci.round(), cj.round());
    let best_bin = (0..v.query.bins.len()).min_by(|&x, &y| {
        let e = |r: usize| {
            let d = v.query.bins[r].1 - truth.yaw;
            d.sin().atan2(d.cos()).abs()
        };
        e(x).total_cmp(&e(y))
    });
    if let Some(r) = best_bin {
        if ci >= 0.0 && cj >= 0.0 && (ci as usize) < w && (cj as usize) < h {
            rows.extend(row(r, ci as usize, cj as usize, true));
        }
    }
    let mut tries = 0;
    let mut wrong = 0;
    while wrong < WRONG_PER_CHUNK && tries < 20 * WRONG_PER_CHUNK {
        tries += 1;
        let r = rng.random_range(0..v.query.bins.len().max(1));
        let (i, j) = (rng.random_range(0..w.max(1)), rng.random_range(0..h.max(1)));
        if let Some(x) = row(r, i, j, false) {
            if x.distance_m >= WRONG_BEYOND_M || x.yaw_error_deg >= WRONG_BEYOND_DEG {
                rows.push(x);
                wrong += 1;
            }
        }
    }
    rows
}

/// The rows of scenes `offset .. offset + scenes` of `split`.
pub fn volume_rows(
    split: Split,
    scenes: usize,
    offset: usize,
    data_dir: Option<PathBuf>,
) -> Result<Vec<VolumeRow>, SuiteError> {
    let mut rows = Vec::new();
    for index in offset..offset + scenes {
        let recipe = volume_recipe(split, index, data_dir.clone());
        let scene = make_scene(&recipe)?;
        let details = run_scored(&scene)?;
        let world = recipe.world.to_string();
        let style = match recipe.world {
            WorldChoice::Real { .. } => "real".to_string(),
            WorldChoice::Generated(_) => recipe.style.clone(),
        };
        let mut rng = ChaCha8Rng::seed_from_u64(split.seed(VOLUME_SUITE, index) ^ 0x5eed);
        for d in &details {
            rows.extend(chunk_rows(
                &scene,
                (split, index, &world, &style),
                d,
                &mut rng,
            ));
        }
    }
    Ok(rows)
}
