//! The alignment stage: a scene in the ground frame + a floorplan + the alignment settings +
//! a matcher -> an [`Alignment`] or a [`ChunkRejection`] (method.md §1.3 - 1.6). The engine, the
//! `align` command, the suites and the tests all run this one function, so a chunk is judged
//! the same way everywhere.
//!
//! Choices made here, each a reading of method.md §1.6 / 3.3:
//! - `ransac.threshold_px` is in pixels of the 512 px letterboxed floorplan (`0.04 * 512`);
//!   the matcher's targets are pixels of the ORIGINAL drawing, so the threshold is scaled by
//!   [`MapGeometry::original_per_canvas_px`].
//! - With `alignment.known_scale`, the scale of `plan_from_density` is fixed to
//!   [`MapGeometry::known_plan_from_density_scale`] (plan px per metre over density px per
//!   metre).
//! - The floor of `map_from_ground` (map Z = 0) is the 99th percentile of the ground-frame
//!   heights (+Y down), not the density map's height band, whose upper edge sits above the
//!   floor when floor points are under 20 % of the cloud.
//! - The published score is the matcher's confidence (`matcher.min_confidence` bounds it);
//!   the RANSAC inlier fraction is checked against `alignment.min_score`.
//! - Seeds derive from `random_seed` and the chunk id ([`super::seeds`]).

use super::rejection::ChunkRejection;
use super::seeds::{SeedStream, chunk_seed};
use crate::params::Params;
use fpl_core::cloud::PointCloud;
use fpl_core::correspondence::Correspondence;
use fpl_core::density::{DensityMap, DensityParams, density_map};
use fpl_core::frames::Sim2;
use fpl_core::frames::rigid::Rigid3;
use fpl_core::ground_frame::GroundFrame;
use fpl_core::poses::{MapFromGround, MapGeometry};
use fpl_core::ransac::{Ransac, RansacConfig, Sim2Estimator};
use fpl_matcher::{Hypothesis, MatchInput, Matcher};
pub use fpl_tracking::SceneCandidate;
use image::RgbImage;
use nalgebra::{Point2, Translation3, UnitQuaternion, Vector2};

/// The floorplan a scene is matched against.
#[derive(Debug, Clone, Copy)]
pub struct PlanRef<'a> {
    /// The original drawing.
    pub image: &'a RgbImage,
    /// Its place in the map.
    pub geometry: &'a MapGeometry,
}

/// A scene in the gravity-aligned ground frame: its density map and where its cameras stood.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundScene {
    /// The density map (with its ground <-> pixel projection).
    pub density: DensityMap,
    /// The views' cameras in the ground frame (empty for a bare point cloud).
    pub ground_from_cameras: Vec<Rigid3>,
    /// The views' image stamps, in the order of `ground_from_cameras`.
    pub view_stamps_ns: Vec<i64>,
    /// Whether the scene is in metres.
    pub metric: bool,
    /// Ground-frame y of the floor (+Y down), see [`floor_y`].
    pub floor_y: f64,
}

/// Percentile of the ground-frame heights (+Y down) taken as the floor: the floor is the
/// lowest large surface, and the top 1 % absorbs depth noise and stray points below it.
const FLOOR_PERCENTILE: f64 = 99.0;

/// The floor height of a cloud in the ground frame: the [`FLOOR_PERCENTILE`] of the finite
/// points' y. The density map's height band is not the floor: its upper edge (the 80th
/// percentile) sits above the floor whenever floor points are under 20 % of the cloud.
pub fn floor_y(cloud: &PointCloud, ground: &GroundFrame) -> Option<f64> {
    let row = ground.ground_from_reference().matrix().row(1).transpose();
    let heights: Vec<f64> = cloud
        .points
        .iter()
        .map(|p| row.dot(&p.coords))
        .filter(|y| y.is_finite())
        .collect();
    fpl_core::stats::percentile(&heights, FLOOR_PERCENTILE).ok()
}

impl GroundScene {
    /// The scene of a cloud in its reference frame, given the ground frame, with the views'
    /// cameras (`reference_from_cameras`, stamped by `view_stamps_ns`; both may be empty).
    pub fn from_cloud(
        cloud: &PointCloud,
        ground: &GroundFrame,
        density_params: &DensityParams,
        reference_from_cameras: &[Rigid3],
        view_stamps_ns: &[i64],
        metric: bool,
    ) -> Result<Self, ChunkRejection> {
        let density = density_map(cloud, ground, density_params)?;
        let floor_y = floor_y(cloud, ground).unwrap_or(density.thresholds.height_band.high_m);
        let ground_from_reference = Rigid3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_rotation_matrix(&ground.ground_from_reference()),
        );
        let ground_from_cameras = reference_from_cameras
            .iter()
            .map(|c| ground_from_reference * c)
            .collect();
        Ok(Self {
            density,
            ground_from_cameras,
            view_stamps_ns: view_stamps_ns.to_vec(),
            metric,
            floor_y,
        })
    }

    /// Where the cameras stood, in density pixels.
    pub fn view_positions_px(&self) -> Vec<Point2<f64>> {
        self.ground_from_cameras
            .iter()
            .map(|c| {
                let t = c.translation.vector;
                self.density
                    .projection
                    .pixel_from_ground(&Point2::new(t.x, t.z))
            })
            .collect()
    }
}

/// The settings of the alignment stage, from `matcher.*`, `alignment.*`, `ransac.*` and
/// `random_seed`.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignConfig {
    /// Fix the Sim(2) scale from a metric scene and a metric floorplan.
    pub known_scale: bool,
    /// Reject below this matcher confidence.
    pub min_confidence: f64,
    /// Reject below this RANSAC inlier fraction.
    pub min_score: f64,
    /// Reject with fewer RANSAC inliers.
    pub min_inliers: usize,
    /// RANSAC, threshold in pixels of the 512 px canvas (the seed is set per chunk).
    pub ransac: RansacConfig,
    /// The seed every chunk's seeds derive from.
    pub random_seed: u64,
}

impl From<&Params> for AlignConfig {
    fn from(p: &Params) -> Self {
        Self {
            known_scale: p.alignment.known_scale,
            min_confidence: p.matcher.min_confidence,
            min_score: p.alignment.min_score,
            min_inliers: p.alignment.min_inliers,
            ransac: RansacConfig::from(&p.ransac),
            random_seed: p.random_seed,
        }
    }
}

/// The alignment of an accepted scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Alignment {
    /// Ground `(x, z)` -> map similarity, with the floor height.
    pub map_from_ground: MapFromGround,
    /// Each view's camera (optical frame) in the map.
    pub map_from_cameras: Vec<Rigid3>,
    /// Density px -> original floorplan px.
    pub plan_from_density: Sim2,
    /// Inlier correspondences' residuals in map units (metres when the resolution is known).
    pub inlier_residuals_map: Vec<Vector2<f64>>,
    /// Inlier targets in map units (for the rotation's uncertainty).
    pub inlier_targets_map: Vec<Point2<f64>>,
}

/// RANSAC's numbers, present once correspondences exist.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FitStats {
    /// Correspondences from the matcher.
    pub correspondences: usize,
    /// RANSAC inliers.
    pub inliers: usize,
    /// Inlier fraction.
    pub score: f64,
    /// The matcher's own score.
    pub matcher_score: f64,
    /// RANSAC iterations.
    pub iterations: usize,
}

/// What the alignment stage made of a scene.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignOutcome {
    /// RANSAC's and the matcher's numbers.
    pub fit: FitStats,
    /// The alternatives the matcher considered (empty when it did not run).
    pub alternatives: Vec<Hypothesis>,
    /// The fitted alignment (if any) and the alternatives as candidates, best first.
    pub candidates: Vec<SceneCandidate>,
    /// The alignment, or why there is none.
    pub result: Result<Alignment, ChunkRejection>,
}

/// Matches `scene` to `plan` and fits the Sim(2), with the checks of `config`. `chunk_id`
/// picks the chunk's seeds.
pub fn align_scene(
    scene: &GroundScene,
    plan: PlanRef<'_>,
    config: &AlignConfig,
    matcher: &dyn Matcher,
    chunk_id: u32,
) -> AlignOutcome {
    let mut fit = FitStats::default();
    let mut alternatives = Vec::new();
    let result = align_checked(
        scene,
        plan,
        config,
        matcher,
        chunk_id,
        &mut fit,
        &mut alternatives,
    );
    let mut candidates = Vec::with_capacity(alternatives.len() + 1);
    if let Ok(a) = &result {
        candidates.push(SceneCandidate {
            rank: 0,
            score: fit.matcher_score,
            plan_from_density: a.plan_from_density,
            map_from_cameras: a.map_from_cameras.clone(),
        });
    }
    for (i, h) in alternatives.iter().enumerate() {
        if let Some(map_from_cameras) = cameras_under(scene, plan, &h.plan_from_density) {
            candidates.push(SceneCandidate {
                rank: i + 1,
                score: h.score,
                plan_from_density: h.plan_from_density,
                map_from_cameras,
            });
        }
    }
    AlignOutcome {
        fit,
        alternatives,
        candidates,
        result,
    }
}

/// `map <- ground` under `plan_from_density`, and the views' cameras in the map.
fn chain_under(
    scene: &GroundScene,
    geometry: &MapGeometry,
    plan_from_density: &Sim2,
) -> Result<(MapFromGround, Vec<Rigid3>), fpl_core::poses::PoseError> {
    let map_from_ground = MapFromGround::from_chain(
        &scene.density.projection.density_from_ground_flipped(),
        plan_from_density,
        geometry,
        scene.floor_y,
    )?;
    let map_from_cameras = scene
        .ground_from_cameras
        .iter()
        .map(|c| map_from_ground.map_from_camera(c))
        .collect();
    Ok((map_from_ground, map_from_cameras))
}

/// The views' cameras in the map under `plan_from_density`; `None` when the chain is
/// degenerate.
pub fn cameras_under(
    scene: &GroundScene,
    plan: PlanRef<'_>,
    plan_from_density: &Sim2,
) -> Option<Vec<Rigid3>> {
    chain_under(scene, plan.geometry, plan_from_density)
        .ok()
        .map(|(_, cameras)| cameras)
}

/// The scene aligned by a `plan_from_density` that did not come from correspondences (a
/// place localization over time published): no residuals; `None` when the chain is
/// degenerate.
pub fn placed(
    scene: &GroundScene,
    geometry: &MapGeometry,
    plan_from_density: Sim2,
) -> Option<Alignment> {
    let (map_from_ground, map_from_cameras) =
        chain_under(scene, geometry, &plan_from_density).ok()?;
    Some(Alignment {
        map_from_ground,
        map_from_cameras,
        plan_from_density,
        inlier_residuals_map: Vec::new(),
        inlier_targets_map: Vec::new(),
    })
}

fn align_checked(
    scene: &GroundScene,
    plan: PlanRef<'_>,
    config: &AlignConfig,
    matcher: &dyn Matcher,
    chunk_id: u32,
    fit: &mut FitStats,
    alternatives: &mut Vec<Hypothesis>,
) -> Result<Alignment, ChunkRejection> {
    let density = &scene.density;
    let view_positions_px = scene.view_positions_px();
    let matched = matcher.find(&MatchInput {
        density,
        view_positions_px: &view_positions_px,
        view_stamps_ns: &scene.view_stamps_ns,
        ground_from_cameras: &scene.ground_from_cameras,
        metric: scene.metric,
        floorplan: plan.image,
        geometry: plan.geometry,
        seed: chunk_seed(config.random_seed, chunk_id, SeedStream::Matcher),
    })?;
    fit.correspondences = matched.correspondences.len();
    fit.matcher_score = matched.score;
    alternatives.clone_from(&matched.alternatives);
    if matched.score < config.min_confidence {
        return Err(ChunkRejection::LowConfidence {
            confidence: matched.score,
            min_confidence: config.min_confidence,
        });
    }
    let (plan_from_density, inliers) =
        fit_sim2(&matched.correspondences, scene, plan, config, chunk_id, fit)?;
    let (map_from_ground, map_from_cameras) =
        chain_under(scene, plan.geometry, &plan_from_density)?;
    let (inlier_residuals_map, inlier_targets_map) = inliers
        .iter()
        .filter_map(|&i| matched.correspondences.get(i))
        .map(|c| in_map_units(c, &plan_from_density, plan.geometry))
        .unzip();
    Ok(Alignment {
        map_from_ground,
        map_from_cameras,
        plan_from_density,
        inlier_residuals_map,
        inlier_targets_map,
    })
}

/// RANSAC over the correspondences, with the checks of `config`; the model and the inlier
/// indices.
fn fit_sim2(
    correspondences: &[Correspondence],
    scene: &GroundScene,
    plan: PlanRef<'_>,
    config: &AlignConfig,
    chunk_id: u32,
    fit: &mut FitStats,
) -> Result<(Sim2, Vec<usize>), ChunkRejection> {
    let geometry = plan.geometry;
    let ransac_config = RansacConfig {
        threshold_px: config.ransac.threshold_px * geometry.original_per_canvas_px(),
        seed: chunk_seed(config.random_seed, chunk_id, SeedStream::Ransac),
        ..config.ransac.clone()
    };
    let ransac = Ransac::new(ransac_config).map_err(ChunkRejection::RansacConfig)?;
    let known = if config.known_scale && scene.metric {
        geometry.known_plan_from_density_scale(scene.density.projection.scale)
    } else {
        None
    };
    let estimator = match known {
        Some(scale) => Sim2Estimator::fixed_scale(scale).map_err(ChunkRejection::RansacConfig)?,
        None => Sim2Estimator::free(),
    };
    let result = ransac.run(&estimator, correspondences);
    let inliers = result.inlier_count();
    fit.inliers = inliers;
    fit.iterations = result.iterations;
    fit.score = if correspondences.is_empty() {
        0.0
    } else {
        inliers as f64 / correspondences.len() as f64
    };
    let Some(model) = result.model else {
        return Err(ChunkRejection::NoModel {
            correspondences: correspondences.len(),
        });
    };
    if inliers < config.min_inliers {
        return Err(ChunkRejection::TooFewInliers {
            got: inliers,
            required: config.min_inliers,
        });
    }
    if fit.score < config.min_score {
        return Err(ChunkRejection::LowScore {
            score: fit.score,
            min_score: config.min_score,
        });
    }
    Ok((model, result.inlier_indices()))
}

/// A correspondence's residual under the model and its target, in map units (plan px times
/// the effective resolution; the rotation of the origin does not change lengths).
fn in_map_units(
    c: &Correspondence,
    plan_from_density: &Sim2,
    geometry: &MapGeometry,
) -> (Vector2<f64>, Point2<f64>) {
    let r = geometry.effective_resolution_m_per_px();
    let residual = plan_from_density.apply(&c.source) - c.target;
    (
        residual * r,
        geometry.plan_px_to_map(c.target.x, c.target.y),
    )
}
