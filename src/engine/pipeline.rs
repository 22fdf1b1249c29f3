//! One closed chunk through the method, end to end (SceneAligner Sec. 3; SPEC 1):
//! views -> `reconstruct_depth` -> gravity -> [`GroundFrame`] -> `density_map` -> matcher ->
//! Sim(2) RANSAC -> [`MapFromGround::from_chain`] -> per-view `map_from_camera`.
//!
//! Choices made here, each a reading of SPEC 1.6 / 3.3:
//! - `ransac.threshold_px` is in pixels of the 512 px letterboxed floorplan (`0.04 * 512`);
//!   the matcher's targets are pixels of the ORIGINAL drawing, so the threshold is scaled by
//!   `max(W, H) / 512`, the letterbox's original-per-canvas factor.
//! - With `alignment.known_scale`, the scale of `plan_from_density` is fixed to
//!   `(1 / floorplan.resolution) / projection.scale` (plan px per metre over density px per
//!   metre).
//! - The floor of `map_from_ground` (map Z = 0) is the 99th percentile of the ground-frame
//!   heights (+Y down), not the density map's height band, whose upper edge sits above the
//!   floor when floor points are under 20 % of the cloud.
//! - The published score is the matcher's confidence (`matcher.min_confidence` bounds it);
//!   the RANSAC inlier fraction is still checked against `alignment.min_score`.
//! - Seeds derive from `random_seed` and the chunk id ([`super::seeds`]).

use super::Chunk;
use super::gravity_step::{GravityInput, ImuSample, chunk_gravity};
use super::rejection::ChunkRejection;
use super::seeds::{SeedStream, chunk_seed};
use super::stamped_buffer::StampedBuffer;
use super::tf_buffer::TfBuffer;
use super::view_intake::ViewPayload;
use crate::core::correspondence::Correspondence;
use crate::core::density::{DensityMap, DensityParams as CoreDensityParams, density_map};
use crate::core::frames::Sim2;
use crate::core::frames::rigid::Rigid3;
use crate::core::ground_frame::GroundFrame;
use crate::core::poses::{MapFromGround, MapGeometry};
use crate::core::ransac::{Ransac, RansacConfig, Sim2Estimator};
use crate::matcher::{MatchInput, Matcher, truth_map_from_ground};
use crate::params::{DensityParams, Params};
use crate::reconstruction::{DepthParams, DepthView, reconstruct_depth};
use image::RgbImage;
use nalgebra::{Translation3, UnitQuaternion};

/// The letterbox canvas side the RANSAC threshold is expressed in (SPEC 1.4, 1.6).
pub const CANVAS_PX: f64 = 512.0;

/// A ground-truth pose this close to a view's stamp belongs to it.
pub const TRUTH_TOLERANCE_NS: i64 = 1_000_000;

/// The floorplan a chunk is matched against.
#[derive(Debug, Clone, Copy)]
pub struct PlanRef<'a> {
    /// The original drawing.
    pub image: &'a RgbImage,
    /// Its place in the map.
    pub geometry: &'a MapGeometry,
}

/// Everything a chunk needs besides its views.
pub struct ChunkContext<'a> {
    /// The node's parameters.
    pub params: &'a Params,
    /// The floorplan, if one has arrived.
    pub floorplan: Option<PlanRef<'a>>,
    /// The TF buffer (IMU gravity).
    pub tf: &'a TfBuffer,
    /// IMU samples by stamp.
    pub imu: &'a StampedBuffer<ImuSample>,
    /// Ground truth `map_from_camera` by image stamp.
    pub truth: &'a StampedBuffer<Rigid3>,
    /// The matcher.
    pub matcher: &'a dyn Matcher,
}

/// What a chunk's views are, whatever becomes of the alignment.
#[derive(Debug, Clone, PartialEq)]
pub struct ChunkViews {
    /// The chunk id.
    pub chunk_id: u32,
    /// Image stamps, in view order.
    pub stamps_ns: Vec<i64>,
    /// Cameras in odom.
    pub odom_from_cameras: Vec<Rigid3>,
    /// Camera frame of each view.
    pub camera_frames: Vec<String>,
}

impl ChunkViews {
    /// The newest view's index, stamp, pose and frame.
    pub fn newest(&self) -> Option<(usize, i64, &Rigid3, &str)> {
        let i = self.stamps_ns.len().checked_sub(1)?;
        Some((
            i,
            *self.stamps_ns.get(i)?,
            self.odom_from_cameras.get(i)?,
            self.camera_frames.get(i)?.as_str(),
        ))
    }
}

/// The alignment of an accepted chunk.
#[derive(Debug, Clone, PartialEq)]
pub struct Alignment {
    /// Ground `(x, z)` -> map similarity, with the floor height.
    pub map_from_ground: MapFromGround,
    /// Each view's camera (optical frame) in the map.
    pub map_from_cameras: Vec<Rigid3>,
    /// Density px -> original floorplan px.
    pub plan_from_density: Sim2,
    /// Inlier correspondences' residuals in map units (metres when the resolution is known).
    pub inlier_residuals_map: Vec<nalgebra::Vector2<f64>>,
    /// Inlier targets in map units (for the rotation's uncertainty).
    pub inlier_targets_map: Vec<nalgebra::Point2<f64>>,
}

/// RANSAC's numbers, present once correspondences exist.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FitStats {
    /// Correspondences from the matcher.
    pub correspondences: usize,
    /// RANSAC inliers.
    pub inliers: usize,
    /// Inlier fraction (the score).
    pub score: f64,
    /// The matcher's own score.
    pub matcher_score: f64,
    /// RANSAC iterations.
    pub iterations: usize,
}

/// What became of a chunk.
#[derive(Debug, Clone, PartialEq)]
pub struct ChunkOutcome {
    /// The views.
    pub views: ChunkViews,
    /// The density map, when it was made.
    pub density: Option<DensityMap>,
    /// RANSAC's numbers.
    pub fit: FitStats,
    /// The alignment, or why there is none.
    pub result: Result<Alignment, ChunkRejection>,
}

/// The core crate's density parameters of the `density.*` group.
pub fn core_density_params(p: &DensityParams) -> CoreDensityParams {
    CoreDensityParams {
        size_px: u32::try_from(p.size_px).unwrap_or(u32::MAX),
        margin: p.margin_fraction,
        confidence_percentile: p.confidence_percentile,
        height_low_percentile: p.height_percentile_min,
        height_high_percentile: p.height_percentile_max,
        horizontal_percentile: p.horizontal_percentile,
        gamma: p.gamma,
    }
}

/// The depth backend's parameters of the `reconstruction.*` group.
pub fn depth_params(params: &Params) -> DepthParams {
    let r = &params.reconstruction;
    DepthParams {
        stride_px: u32::try_from(r.depth_stride_px).unwrap_or(u32::MAX),
        min_depth_m: r.min_depth_m,
        max_depth_m: r.max_depth_m,
    }
}

/// Runs a closed chunk through the method.
pub fn run_chunk(chunk: Chunk<ViewPayload>, ctx: &ChunkContext<'_>) -> ChunkOutcome {
    let mut depth_views = Vec::with_capacity(chunk.views.len());
    let mut views = ChunkViews {
        chunk_id: chunk.id,
        stamps_ns: Vec::with_capacity(chunk.views.len()),
        odom_from_cameras: Vec::with_capacity(chunk.views.len()),
        camera_frames: Vec::with_capacity(chunk.views.len()),
    };
    for view in chunk.views {
        views.stamps_ns.push(view.stamp_ns);
        views.odom_from_cameras.push(view.odom_from_camera);
        views.camera_frames.push(view.payload.camera_frame);
        depth_views.push(DepthView {
            stamp_ns: view.stamp_ns,
            depth: view.payload.depth,
            intrinsics: view.payload.intrinsics,
            odom_from_camera: view.odom_from_camera,
        });
    }
    let mut fit = FitStats::default();
    let mut density = None;
    let result = align(&depth_views, &views, ctx, &mut fit, &mut density);
    ChunkOutcome {
        views,
        density,
        fit,
        result,
    }
}

/// A chunk's scene in the ground frame.
struct GroundScene {
    density: DensityMap,
    ground_from_cameras: Vec<Rigid3>,
    metric: bool,
    /// Ground-frame y of the floor (+Y down), see [`floor_y`].
    floor_y: f64,
}

/// Percentile of the ground-frame heights (+Y down) taken as the floor: the floor is the
/// lowest large surface, and the top 1 % absorbs depth noise and stray points below it.
const FLOOR_PERCENTILE: f64 = 99.0;

/// The floor height of a reconstruction in the ground frame: the [`FLOOR_PERCENTILE`] of the
/// finite points' y. The density map's height band is not the floor: its upper edge (the
/// 80th percentile) sits above the floor whenever floor points are under 20 % of the cloud.
fn floor_y(cloud: &crate::core::cloud::PointCloud, ground: &GroundFrame) -> Option<f64> {
    let row = ground.ground_from_reference().matrix().row(1).transpose();
    let heights: Vec<f64> = cloud
        .points
        .iter()
        .map(|p| row.dot(&p.coords))
        .filter(|y| y.is_finite())
        .collect();
    crate::core::stats::percentile(&heights, FLOOR_PERCENTILE).ok()
}

/// Reconstruction, gravity, ground frame and density map.
fn ground_scene(
    depth_views: &[DepthView],
    views: &ChunkViews,
    ctx: &ChunkContext<'_>,
) -> Result<GroundScene, ChunkRejection> {
    let params = ctx.params;
    let reconstruction = reconstruct_depth(depth_views, &depth_params(params))?;
    let window = (
        views.stamps_ns.first().copied().unwrap_or(0),
        views.stamps_ns.last().copied().unwrap_or(0),
    );
    let gravity = chunk_gravity(
        &GravityInput {
            source: params.gravity.source,
            odom_from_cameras: &views.odom_from_cameras,
            reference_from_cameras: &reconstruction.reference_from_cameras,
            window_ns: window,
            odom_frame: &params.frames.odom,
        },
        ctx.imu,
        ctx.tf,
    )
    .map_err(ChunkRejection::Gravity)?;
    let ground = GroundFrame::from_gravity(gravity.into_inner())?;
    let density = density_map(
        &reconstruction.cloud,
        &ground,
        &core_density_params(&params.density),
    )?;
    let floor_y =
        floor_y(&reconstruction.cloud, &ground).unwrap_or(density.thresholds.height_band.high_m);
    let ground_from_reference = Rigid3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_rotation_matrix(&ground.ground_from_reference()),
    );
    let ground_from_cameras = reconstruction
        .reference_from_cameras
        .iter()
        .map(|c| ground_from_reference * c)
        .collect();
    Ok(GroundScene {
        density,
        ground_from_cameras,
        metric: reconstruction.metric,
        floor_y,
    })
}

/// The chain from views to the alignment; leaves the density map and fit numbers behind.
fn align(
    depth_views: &[DepthView],
    views: &ChunkViews,
    ctx: &ChunkContext<'_>,
    fit: &mut FitStats,
    density_out: &mut Option<DensityMap>,
) -> Result<Alignment, ChunkRejection> {
    let scene = ground_scene(depth_views, views, ctx)?;
    let result = match ctx.floorplan {
        Some(plan) => align_scene(&scene, views, plan, ctx, fit),
        None => Err(ChunkRejection::NoFloorplan),
    };
    *density_out = Some(scene.density);
    result
}

/// Matcher, RANSAC and the pose chain for a scene.
fn align_scene(
    scene: &GroundScene,
    views: &ChunkViews,
    plan: PlanRef<'_>,
    ctx: &ChunkContext<'_>,
    fit: &mut FitStats,
) -> Result<Alignment, ChunkRejection> {
    let params = ctx.params;
    let density = &scene.density;
    let truth = truth_for(views, &scene.ground_from_cameras, ctx, scene.metric, plan);
    let view_positions_px: Vec<nalgebra::Point2<f64>> = scene
        .ground_from_cameras
        .iter()
        .map(|c| {
            let t = c.translation.vector;
            density
                .projection
                .pixel_from_ground(&nalgebra::Point2::new(t.x, t.z))
        })
        .collect();
    let matched = ctx.matcher.find(&MatchInput {
        density,
        view_positions_px: &view_positions_px,
        floorplan: plan.image,
        geometry: plan.geometry,
        seed: chunk_seed(params.random_seed, views.chunk_id, SeedStream::Matcher),
        truth_map_from_ground: truth,
    })?;
    fit.correspondences = matched.correspondences.len();
    fit.matcher_score = matched.score;
    if matched.score < params.matcher.min_confidence {
        return Err(ChunkRejection::LowConfidence {
            confidence: matched.score,
            min_confidence: params.matcher.min_confidence,
        });
    }
    let (plan_from_density, inliers) = fit_sim2(
        &matched.correspondences,
        density,
        plan,
        ctx,
        views.chunk_id,
        fit,
    )?;
    let map_from_ground = MapFromGround::from_chain(
        &density.projection.density_from_ground_flipped(),
        &plan_from_density,
        plan.geometry,
        scene.floor_y,
    )?;
    let map_from_cameras = scene
        .ground_from_cameras
        .iter()
        .map(|c| map_from_ground.map_from_camera(c))
        .collect();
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

/// The true `map_from_ground` from the ground-truth poses of the chunk's views, if known.
fn truth_for(
    views: &ChunkViews,
    ground_from_cameras: &[Rigid3],
    ctx: &ChunkContext<'_>,
    metric: bool,
    plan: PlanRef<'_>,
) -> Option<Sim2> {
    let mut ground = Vec::new();
    let mut map = Vec::new();
    for (stamp, g) in views.stamps_ns.iter().zip(ground_from_cameras) {
        if let Some((_, m)) = ctx.truth.nearest(*stamp, TRUTH_TOLERANCE_NS) {
            ground.push(*g);
            map.push(*m);
        }
    }
    let metric_scale = (metric && plan.geometry.has_metric_scale()).then_some(1.0);
    truth_map_from_ground(&ground, &map, metric_scale)
}

/// RANSAC over the correspondences, with the checks of `alignment.*`; the model and the
/// inlier indices.
fn fit_sim2(
    correspondences: &[Correspondence],
    density: &DensityMap,
    plan: PlanRef<'_>,
    ctx: &ChunkContext<'_>,
    chunk_id: u32,
    fit: &mut FitStats,
) -> Result<(Sim2, Vec<usize>), ChunkRejection> {
    let params = ctx.params;
    let geometry = plan.geometry;
    let original_per_canvas = f64::from(geometry.width_px.max(geometry.height_px)) / CANVAS_PX;
    let config = RansacConfig {
        threshold_px: params.ransac.threshold_px * original_per_canvas,
        confidence: params.ransac.confidence,
        max_iterations: params.ransac.max_iterations,
        seed: chunk_seed(params.random_seed, chunk_id, SeedStream::Ransac),
        ..RansacConfig::default()
    };
    let ransac = Ransac::new(config).map_err(ChunkRejection::RansacConfig)?;
    let estimator = if params.alignment.known_scale && geometry.has_metric_scale() {
        let scale = (1.0 / geometry.resolution_m_per_px) / density.projection.scale;
        Sim2Estimator::fixed_scale(scale).map_err(ChunkRejection::RansacConfig)?
    } else {
        Sim2Estimator::free()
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
    if inliers < params.alignment.min_inliers {
        return Err(ChunkRejection::TooFewInliers {
            got: inliers,
            required: params.alignment.min_inliers,
        });
    }
    if fit.score < params.alignment.min_score {
        return Err(ChunkRejection::LowScore {
            score: fit.score,
            min_score: params.alignment.min_score,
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
) -> (nalgebra::Vector2<f64>, nalgebra::Point2<f64>) {
    let r = geometry.effective_resolution_m_per_px();
    let residual = plan_from_density.apply(&c.source) - c.target;
    (
        residual * r,
        geometry.plan_px_to_map(c.target.x, c.target.y),
    )
}
