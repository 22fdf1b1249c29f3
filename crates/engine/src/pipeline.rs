//! One closed chunk through the method, end to end (SceneAligner Sec. 3; method.md §1):
//! views -> `reconstruct_depth` -> gravity -> [`GroundFrame`] -> [`GroundScene`] (density
//! map) -> the alignment stage ([`align_scene`]: matcher, Sim(2) RANSAC, pose chain) ->
//! per-view `map_from_camera`.

use super::Chunk;
use super::alignment::{AlignConfig, align_scene};
pub use super::alignment::{Alignment, FitStats, GroundScene, PlanRef, SceneCandidate};
use super::gravity_step::{GravityInput, ImuSample, chunk_gravity};
use super::models::GravityNet;
use super::rejection::ChunkRejection;
use super::stamped_buffer::StampedBuffer;
use super::submap::SubmapChunk;
use super::tf_buffer::TfBuffer;
use super::view_intake::{ViewData, ViewPayload};
use crate::params::Params;
use fpl_core::density::DensityMap;
use fpl_core::frames::rigid::Rigid3;
use fpl_core::ground_frame::GroundFrame;
use fpl_matcher::Matcher;
use fpl_reconstruction::learned::{ViewModel, reconstruct_photos};
use fpl_reconstruction::{DepthView, Reconstruction, reconstruct_depth};
use image::RgbImage;
use std::sync::Mutex;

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
    /// The matcher.
    pub matcher: &'a dyn Matcher,
    /// The reconstruction network of `reconstruction.backend: pi3 | vggt`.
    pub view_model: Option<&'a Mutex<Box<dyn ViewModel>>>,
    /// GeoCalib's network (`gravity.source: geocalib`).
    pub gravity_net: Option<&'a Mutex<Box<dyn GravityNet>>>,
    /// Judge candidates over time instead of one chunk alone: the matcher's confidence does not
    /// reject the chunk here (the tracker weighs it), RANSAC's checks still apply.
    pub tracking: bool,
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
    /// Whether every view's pose came from odometry (false for photos without TF: their
    /// `odom_from_cameras` are identities and map -> odom means nothing).
    pub odometry: bool,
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

/// What became of a chunk.
#[derive(Debug, Clone, PartialEq)]
pub struct ChunkOutcome {
    /// The views.
    pub views: ChunkViews,
    /// The density map, when it was made.
    pub density: Option<DensityMap>,
    /// The chunk's scene (density map, cameras in the ground frame), when it was made.
    pub scene: Option<GroundScene>,
    /// RANSAC's numbers.
    pub fit: FitStats,
    /// The fitted alignment (if any) and the matcher's alternatives, best first.
    pub candidates: Vec<SceneCandidate>,
    /// The chunk's points in odom for the submap (robot mode only).
    pub submap_chunk: Option<SubmapChunk>,
    /// The alignment, or why there is none.
    pub result: Result<Alignment, ChunkRejection>,
}

/// Runs a closed chunk through the method.
pub fn run_chunk(chunk: Chunk<ViewPayload>, ctx: &ChunkContext<'_>) -> ChunkOutcome {
    let mut depth_views = Vec::with_capacity(chunk.views.len());
    let mut photos = Vec::new();
    let mut views = ChunkViews {
        chunk_id: chunk.id,
        stamps_ns: Vec::with_capacity(chunk.views.len()),
        odom_from_cameras: Vec::with_capacity(chunk.views.len()),
        camera_frames: Vec::with_capacity(chunk.views.len()),
        odometry: true,
    };
    for view in chunk.views {
        views.stamps_ns.push(view.stamp_ns);
        views.odom_from_cameras.push(view.odom_from_camera);
        views.camera_frames.push(view.payload.camera_frame);
        views.odometry &= view.payload.odometry;
        match view.payload.data {
            ViewData::Depth { depth, intrinsics } => depth_views.push(DepthView {
                stamp_ns: view.stamp_ns,
                depth,
                intrinsics,
                odom_from_camera: view.odom_from_camera,
            }),
            ViewData::Photo(photo) => photos.push(photo),
        }
    }
    let inputs = ChunkInputs {
        depth: depth_views,
        photos,
    };
    let mut fit = FitStats::default();
    let mut scene = None;
    let mut candidates = Vec::new();
    let mut submap_chunk = None;
    let result = align(
        &inputs,
        &views,
        ctx,
        &mut fit,
        &mut scene,
        &mut candidates,
        &mut submap_chunk,
    );
    ChunkOutcome {
        views,
        density: scene.as_ref().map(|s| s.density.clone()),
        scene,
        fit,
        candidates,
        submap_chunk,
        result,
    }
}

/// A chunk's images: depth views, or photos.
struct ChunkInputs {
    depth: Vec<DepthView>,
    photos: Vec<RgbImage>,
}

/// The chunk's 3D scene from the backend its images call for.
fn reconstruct(
    inputs: &ChunkInputs,
    ctx: &ChunkContext<'_>,
) -> Result<Reconstruction, ChunkRejection> {
    let params = ctx.params;
    if inputs.photos.is_empty() {
        return Ok(reconstruct_depth(&inputs.depth, &params.reconstruction)?);
    }
    let model = ctx.view_model.ok_or(ChunkRejection::Reconstruction(
        fpl_reconstruction::ReconstructionError::Photo {
            reason: "photos arrived but no reconstruction model is loaded (reconstruction.backend: pi3 | vggt)".into(),
        },
    ))?;
    let mut model = model
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let photos: Vec<&RgbImage> = inputs.photos.iter().collect();
    let stride = u32::try_from(params.reconstruction.point_stride_px).unwrap_or(u32::MAX);
    Ok(reconstruct_photos(model.as_mut(), &photos, stride)?)
}

/// Reconstruction, gravity, ground frame and density map.
fn ground_scene(
    inputs: &ChunkInputs,
    views: &ChunkViews,
    ctx: &ChunkContext<'_>,
    submap_chunk: &mut Option<SubmapChunk>,
) -> Result<GroundScene, ChunkRejection> {
    let params = ctx.params;
    let reconstruction = reconstruct(inputs, ctx)?;
    if ctx.tracking {
        *submap_chunk = SubmapChunk::from_reconstruction(
            &reconstruction,
            &views.odom_from_cameras,
            &views.stamps_ns,
        );
    }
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
            photos: &inputs.photos,
            gravity_net: ctx.gravity_net,
            seed: super::seeds::chunk_seed(
                params.random_seed,
                views.chunk_id,
                super::seeds::SeedStream::Gravity,
            ),
        },
        ctx.imu,
        ctx.tf,
    )
    .map_err(ChunkRejection::Gravity)?;
    let ground = GroundFrame::from_gravity(gravity.into_inner())?;
    GroundScene::from_cloud(
        &reconstruction.cloud,
        &ground,
        &params.density,
        &reconstruction.reference_from_cameras,
        &views.stamps_ns,
        reconstruction.metric,
    )
}

/// The chain from views to the alignment; leaves the scene and fit numbers behind.
fn align(
    inputs: &ChunkInputs,
    views: &ChunkViews,
    ctx: &ChunkContext<'_>,
    fit: &mut FitStats,
    scene_out: &mut Option<GroundScene>,
    candidates: &mut Vec<SceneCandidate>,
    submap_chunk: &mut Option<SubmapChunk>,
) -> Result<Alignment, ChunkRejection> {
    let scene = ground_scene(inputs, views, ctx, submap_chunk)?;
    let result = match ctx.floorplan {
        // Localization over time scores the chunk's volume on the belief and publishes the
        // belief's poses: aligning the chunk on its own as well would be a second search whose
        // result nothing reads.
        Some(_) if ctx.tracking => Err(ChunkRejection::ScoredForBelief),
        Some(plan) => {
            let config = AlignConfig::from(ctx.params);
            let outcome = align_scene(&scene, plan, &config, ctx.matcher, views.chunk_id);
            *fit = outcome.fit;
            *candidates = outcome.candidates;
            outcome.result
        }
        None => Err(ChunkRejection::NoFloorplan),
    };
    *scene_out = Some(scene);
    result
}
