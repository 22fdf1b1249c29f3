//! Calibration data: simulated scenes of one side of the [`Split`], run through the engine
//! with `matcher.min_confidence: 0` (every chunk the matcher sees is fitted), and one
//! [`CandidateRow`] per candidate of every chunk with its truth, the data that
//! `scripts/fit_calibration.py` fits [`fpl_tracking::calibration`] on (train) and
//! evaluates it on (held-out).
//!
//! Scene `index` of a side takes that side's world, drawing style, depth camera and seed
//! ([`Split::world`], [`Split::style`], [`Split::camera`], [`Split::seed`] with suite
//! number [`CALIBRATION_SUITE`]), a robot or handheld walk ([`walk`]) of
//! [`views`] (20 to 40) views, 10-view chunks and a known scale. A candidate's truth compares
//! its implied `map <- odom` ([`implied_map_from_odom`] of its cameras and the chunk's
//! odometry) with the same of the views' true cameras, and its views with the true views by
//! the method.md §4 per-view errors (medians over the chunk's views). It is right within
//! [`RIGHT_WITHIN_M`] and [`RIGHT_WITHIN_DEG`].

use super::SuiteError;
use super::split::Split;
use fpl_core::frames::Rigid3;
use fpl_core::metrics::{
    MetricParams, PlanPose, PositionUnits, SceneInput, ViewEstimate, evaluate_scene,
};
use fpl_core::poses::MapGeometry;
use fpl_engine::params::Params;
use fpl_engine::{ChunkDetail, Engine, Input};
use fpl_sim::recipe::{Recipe, WorldChoice, default_data_dir};
use fpl_sim::{Scene, SceneOptions, TrajectoryKind, make_scene, recording};
use fpl_tracking::calibration::{RIGHT_WITHIN_DEG, RIGHT_WITHIN_M};
use fpl_tracking::{Pose2, implied_map_from_odom};
use std::fmt::Write as _;
use std::path::PathBuf;

/// The suite number of the calibration scenes' seeds ([`Split::seed`]).
pub const CALIBRATION_SUITE: u64 = 7;
/// Views per chunk (`chunk.max_views`).
pub const CHUNK_VIEWS: usize = 10;
/// Fewest views of a scene.
pub const MIN_VIEWS: usize = 20;
/// Most views of a scene.
pub const MAX_VIEWS: usize = 40;
/// The override that makes the engine fit every chunk.
pub const FIT_EVERY_CHUNK: &str = "matcher.min_confidence:=0";
/// Each chunk aligned on its own, as photo collections are: in robot mode a chunk is only
/// scored on the belief, and no candidates are left to calibrate.
pub const EACH_CHUNK_ALONE: &str = "tracker.enabled:=false";

/// What to generate.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationOptions {
    /// The side of the split.
    pub split: Split,
    /// Number of scenes.
    pub scenes: usize,
    /// Index of the first scene (scenes `seed_offset .. seed_offset + scenes`).
    pub seed_offset: usize,
    /// The MLStructFP folder (`None`: [`default_data_dir`]).
    pub data_dir: Option<PathBuf>,
}

/// One candidate of one chunk, with its truth.
#[derive(Debug, Clone, PartialEq)]
pub struct CandidateRow {
    /// The side of the split.
    pub split: Split,
    /// The scene index.
    pub scene: usize,
    /// The building (`mlstructfp:<id>` for a real drawing).
    pub world: String,
    /// The drawing style (`real` for a real drawing, which keeps its own look).
    pub style: String,
    /// The depth camera, `WIDTHxHEIGHTfFOCAL`.
    pub camera: String,
    /// The walk (`robot` or `handheld`).
    pub walk: TrajectoryKind,
    /// The chunk id.
    pub chunk_id: u32,
    /// The chunk's number of views.
    pub chunk_views: usize,
    /// The candidate's rank (0 = the fitted best).
    pub rank: usize,
    /// The candidate's score.
    pub score: f64,
    /// The matcher's score of the chunk's best hypothesis.
    pub best_score: f64,
    /// The chunk's number of candidates.
    pub num_candidates: usize,
    /// Distance of the candidate's implied `map <- odom` to the true one, map units (m).
    pub position_error_m: f64,
    /// Yaw difference of the same, degrees in [0, 180].
    pub yaw_error_deg: f64,
    /// Median over the chunk's views of the method.md §4 angular error, degrees.
    pub median_angular_error_deg: f64,
    /// Median over the chunk's views of the method.md §4 positional error (fraction of the
    /// letterboxed plan diagonal).
    pub median_positional_error: f64,
    /// Within [`RIGHT_WITHIN_M`] and [`RIGHT_WITHIN_DEG`].
    pub right: bool,
}

/// The CSV header of [`CandidateRow::csv_line`].
pub const CSV_HEADER: &str = "split,scene,world,style,camera,walk,chunk_id,chunk_views,rank,\
    score,best_score,num_candidates,position_error_m,yaw_error_deg,median_angular_error_deg,\
    median_positional_error,right";

impl CandidateRow {
    /// The row as CSV (the columns of [`CSV_HEADER`]; scores in full precision, non-finite
    /// errors as `NaN`).
    pub fn csv_line(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{:.6},{:.6},{:.6},{:.6},{}",
            self.split,
            self.scene,
            self.world,
            self.style,
            self.camera,
            self.walk,
            self.chunk_id,
            self.chunk_views,
            self.rank,
            self.score,
            self.best_score,
            self.num_candidates,
            self.position_error_m,
            self.yaw_error_deg,
            self.median_angular_error_deg,
            self.median_positional_error,
            u8::from(self.right)
        )
    }
}

/// The CSV of `rows` (header first).
pub fn csv(rows: &[CandidateRow]) -> String {
    csv_of(CSV_HEADER, rows.iter().map(CandidateRow::csv_line))
}

/// A CSV: `header`, then one line per row.
pub fn csv_of(header: &str, lines: impl ExactSizeIterator<Item = String>) -> String {
    let mut s = String::with_capacity(128 * (lines.len() + 1));
    s.push_str(header);
    s.push('\n');
    for line in lines {
        let _ = writeln!(s, "{line}");
    }
    s
}

/// The walk of scene `index`: robot for indices 0-3 of every 8, handheld for 4-7 (so the
/// walk does not follow the style, which cycles over 4).
pub fn walk(index: usize) -> TrajectoryKind {
    if (index / 4) % 2 == 0 {
        TrajectoryKind::Robot
    } else {
        TrajectoryKind::Handheld
    }
}

/// The number of views of scene `index`, in [`MIN_VIEWS`]..=[`MAX_VIEWS`]: every length once
/// in any 21 consecutive indices (8 is prime to 21), so the last chunk's size varies too.
pub fn views(index: usize) -> usize {
    MIN_VIEWS + (index * 8) % (MAX_VIEWS - MIN_VIEWS + 1)
}

/// The recipe of scene `index` of `split`.
pub fn calibration_recipe(split: Split, index: usize, data_dir: Option<PathBuf>) -> Recipe {
    Recipe {
        world: split.world(index),
        style: split.style(index).to_string(),
        options: SceneOptions {
            trajectory: walk(index),
            views: views(index),
            max_views: CHUNK_VIEWS,
            known_scale: true,
            camera: split.camera(index),
            seed: split.seed(CALIBRATION_SUITE, index),
            ..SceneOptions::default()
        },
        data_dir: data_dir.unwrap_or_else(default_data_dir),
    }
}

/// Runs `scene` through the engine with its params file, [`FIT_EVERY_CHUNK`] and
/// [`EACH_CHUNK_ALONE`], its recording fed in log-time order as a replay feeds a bag; every
/// chunk's detail.
pub fn run_through_engine(scene: &Scene) -> Result<Vec<ChunkDetail>, SuiteError> {
    let mut params = Params::from_yaml_str(&scene.params_yaml(), "/floorplan_localizer")?;
    params.apply_override(FIT_EVERY_CHUNK)?;
    params.apply_override(EACH_CHUNK_ALONE)?;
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

/// Yaw difference wrapped to [0, pi].
fn yaw_difference(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * std::f64::consts::PI);
    d.min(2.0 * std::f64::consts::PI - d)
}

fn median(values: &[f64]) -> f64 {
    fpl_core::stats::percentile(values, 50.0).unwrap_or(f64::NAN)
}

/// The method.md §4 medians (angular degrees, positional fraction) of `cameras` against `truth`.
fn median_view_errors(geometry: &MapGeometry, cameras: &[Rigid3], truth: &[Rigid3]) -> (f64, f64) {
    let views: Option<Vec<ViewEstimate>> = cameras
        .iter()
        .zip(truth)
        .map(|(c, t)| {
            Some(ViewEstimate {
                name: String::new(),
                truth: PlanPose::from_map_camera(t).ok()?,
                predicted: Some(PlanPose::from_map_camera(c).ok()?),
            })
        })
        .collect();
    let Some(views) = views.filter(|v| !v.is_empty()) else {
        return (f64::NAN, f64::NAN);
    };
    let metric = geometry.has_metric_scale();
    let input = SceneInput {
        name: String::new(),
        plan_width_px: geometry.width_px,
        plan_height_px: geometry.height_px,
        resolution_m_per_px: metric.then_some(geometry.resolution_m_per_px),
        position_units: if metric {
            PositionUnits::MapM
        } else {
            PositionUnits::PlanPx
        },
        views,
        correspondences: vec![],
    };
    let Ok(m) = evaluate_scene(&input, 0, &MetricParams::default()) else {
        return (f64::NAN, f64::NAN);
    };
    let angular: Vec<f64> = m.views.iter().filter_map(|v| v.angular_error_deg).collect();
    let positional: Vec<f64> = m.views.iter().filter_map(|v| v.positional_error).collect();
    (median(&angular), median(&positional))
}

/// The true cameras of a chunk's views (by stamp); `None` when a stamp is not the scene's.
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

/// Where a scene's rows come from.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneLabel {
    /// The side.
    pub split: Split,
    /// The scene index.
    pub scene: usize,
    /// The recipe.
    pub recipe: Recipe,
}

/// The rows of one scene's chunk details; chunks whose views have no truth are left out.
pub fn scene_rows(label: &SceneLabel, scene: &Scene, details: &[ChunkDetail]) -> Vec<CandidateRow> {
    let recipe = &label.recipe;
    let cam = recipe.options.camera;
    let camera = format!("{}x{}f{}", cam.width_px, cam.height_px, cam.focal_px);
    let style = match recipe.world {
        WorldChoice::Real { .. } => "real".to_string(),
        WorldChoice::Generated(_) => recipe.style.clone(),
    };
    let mut rows = Vec::new();
    for d in details {
        let Some(truth) = true_cameras(scene, &d.stamps_ns) else {
            continue;
        };
        let true_pose = implied_map_from_odom(&truth, &d.odom_from_cameras);
        for c in &d.candidates {
            let pose = implied_map_from_odom(&c.map_from_cameras, &d.odom_from_cameras);
            let (position_error_m, yaw_error_deg) = match (pose, true_pose) {
                (Some(p), Some(t)) => pose_errors(&p, &t),
                _ => (f64::NAN, f64::NAN),
            };
            let (median_angular_error_deg, median_positional_error) =
                if c.map_from_cameras.len() == truth.len() {
                    median_view_errors(&scene.plan.geometry, &c.map_from_cameras, &truth)
                } else {
                    (f64::NAN, f64::NAN)
                };
            rows.push(CandidateRow {
                split: label.split,
                scene: label.scene,
                world: recipe.world.to_string(),
                style: style.clone(),
                camera: camera.clone(),
                walk: recipe.options.trajectory,
                chunk_id: d.chunk_id,
                chunk_views: d.num_views,
                rank: c.rank,
                score: c.score,
                best_score: d.score,
                num_candidates: d.candidates.len(),
                position_error_m,
                yaw_error_deg,
                median_angular_error_deg,
                median_positional_error,
                right: is_right(position_error_m, yaw_error_deg),
            });
        }
    }
    rows
}

/// Position (map units) and yaw (degrees) differences of two planar poses.
fn pose_errors(a: &Pose2, b: &Pose2) -> (f64, f64) {
    (
        (a.x - b.x).hypot(a.y - b.y),
        yaw_difference(a.yaw, b.yaw).to_degrees(),
    )
}

/// Right within [`RIGHT_WITHIN_M`] and [`RIGHT_WITHIN_DEG`] (never for a NaN error).
pub fn is_right(position_error_m: f64, yaw_error_deg: f64) -> bool {
    position_error_m <= RIGHT_WITHIN_M && yaw_error_deg <= RIGHT_WITHIN_DEG
}

/// Generates the scenes of `options` and returns every candidate row; `progress` gets one
/// line per finished scene.
pub fn calibration_rows(
    options: &CalibrationOptions,
    mut progress: impl FnMut(&str),
) -> Result<Vec<CandidateRow>, SuiteError> {
    let mut rows = Vec::new();
    for index in options.seed_offset..options.seed_offset + options.scenes {
        let label = SceneLabel {
            split: options.split,
            scene: index,
            recipe: calibration_recipe(options.split, index, options.data_dir.clone()),
        };
        let scene = make_scene(&label.recipe)?;
        let details = run_through_engine(&scene)?;
        let mine = scene_rows(&label, &scene, &details);
        let fitted = mine.iter().filter(|r| r.rank == 0).count();
        let right = mine.iter().filter(|r| r.rank == 0 && r.right).count();
        progress(&format!(
            "{} scene {index} ({}, {}, {}): {} chunks, {fitted} fitted, {right} right, {} candidates",
            options.split,
            label.recipe.world,
            label.recipe.style,
            label.recipe.options.trajectory,
            details.len(),
            mine.len()
        ));
        rows.extend(mine);
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recipes_follow_the_split_and_vary_walks_and_lengths() {
        let mut walks = std::collections::BTreeSet::new();
        for i in 0..16 {
            let r = calibration_recipe(Split::Train, i, None);
            assert_eq!(r.world, Split::Train.world(i));
            assert_eq!(r.options.camera, Split::Train.camera(i));
            assert_eq!(r.options.seed, Split::Train.seed(CALIBRATION_SUITE, i));
            assert!((MIN_VIEWS..=MAX_VIEWS).contains(&r.options.views));
            assert_eq!(r.options.max_views, CHUNK_VIEWS);
            walks.insert(r.options.trajectory.to_string());
        }
        assert_eq!(walks.len(), 2);
        let lengths: std::collections::BTreeSet<usize> = (0..21).map(views).collect();
        assert_eq!(lengths.len(), 21);
    }

    #[test]
    fn yaw_difference_wraps() {
        let d = yaw_difference(3.1, -3.1).to_degrees();
        assert!((d - (2.0 * std::f64::consts::PI - 6.2).to_degrees()).abs() < 1e-9);
        assert!(yaw_difference(0.5, 0.5).abs() < 1e-15);
        assert!(!is_right(f64::NAN, 0.0));
        assert!(is_right(RIGHT_WITHIN_M, RIGHT_WITHIN_DEG));
    }
}
