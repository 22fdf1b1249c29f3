//! `floorplan_localizer align`: a point cloud + gravity + floorplan -> the density map, its
//! alignment to the floorplan and an overlay (classical matcher, or `--encoder` for the
//! learned one).
//!
//! It runs the engine's alignment stage ([`align_scene`]) with the node's defaults for every
//! setting it does not expose (matcher, `matcher.min_confidence`, RANSAC, `alignment.*`), so a
//! scene is accepted or rejected here exactly as a chunk would be. Writes `density.png` and
//! `alignment.json` (with `status`: `ok` or the reason for the rejection) and, when
//! accepted, `overlay.png` (the density drawn where the alignment puts it); a rejection
//! exits non-zero after writing them.

use anyhow::{Context, Result, bail};
use fpl_core::density::Projection;
use fpl_core::floorplan::decode_floorplan;
use fpl_core::frames::Sim2;
use fpl_core::ground_frame::GroundFrame;
use fpl_core::poses::MapGeometry;
use fpl_engine::alignment::{AlignConfig, GroundScene, PlanRef, align_scene};
use fpl_engine::engine::make_matcher;
use fpl_engine::params::Params;
use fpl_io::ply;
use fpl_matcher::Hypothesis;
use fpl_report::draw_overlay;
use nalgebra::Vector3;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Arguments of the subcommand.
#[derive(Debug, clap::Args)]
pub struct AlignArgs {
    /// Point cloud in the reconstruction's reference frame (PLY).
    #[arg(long, value_name = "CLOUD.ply")]
    pub points: PathBuf,
    /// Gravity direction (pointing down) in the cloud's frame, e.g. 0,1,0.
    #[arg(long, value_name = "GX,GY,GZ", allow_hyphen_values = true, value_parser = parse_vector)]
    pub gravity: [f64; 3],
    /// The floorplan drawing (PNG or JPEG), at its original size.
    #[arg(long, value_name = "PLAN.png")]
    pub floorplan: PathBuf,
    /// Output folder for density.png, alignment.json and overlay.png.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Metres per floorplan pixel (0 = unknown).
    #[arg(long, value_name = "M_PER_PX", default_value_t = 0.0)]
    pub resolution: f64,
    /// Search rotation and translation only, with the scale from --resolution (a metric cloud).
    #[arg(long)]
    pub known_scale: bool,
    /// Seed of the correspondence sampling and RANSAC (`random_seed`).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Reject an alignment whose matcher confidence is below this (default: the node's
    /// `matcher.min_confidence`).
    #[arg(long, value_name = "C")]
    pub min_confidence: Option<f64>,
    /// Use the learned matcher with this ONNX encoder (docs/models.md) instead of the classical one.
    #[arg(long, value_name = "ENCODER.onnx")]
    pub encoder: Option<PathBuf>,
    /// ONNX Runtime library (`onnx.runtime_path`; default: ORT_DYLIB_PATH, then .onnxruntime/).
    #[arg(long, value_name = "libonnxruntime.so")]
    pub onnx_runtime: Option<PathBuf>,
}

fn parse_vector(text: &str) -> Result<[f64; 3], String> {
    let values: Vec<f64> = text
        .split(',')
        .map(|p| {
            p.trim()
                .parse::<f64>()
                .map_err(|_| format!("'{}' is not a number", p.trim()))
        })
        .collect::<Result<_, _>>()?;
    <[f64; 3]>::try_from(values.as_slice()).map_err(|_| {
        format!(
            "expected three comma-separated numbers, got {}",
            values.len()
        )
    })
}

/// The file `alignment.json`.
#[derive(Debug, Serialize)]
struct AlignmentFile<'a> {
    /// `ok`, or why the alignment was rejected.
    status: String,
    /// Density px -> original plan px (the RANSAC fit); `null` when rejected.
    plan_from_density: Option<Sim2>,
    /// The matcher's confidence in [0, 1].
    score: f64,
    /// The `matcher.min_confidence` applied.
    min_confidence: f64,
    alternatives: &'a [Hypothesis],
    correspondences: usize,
    inliers: usize,
    inlier_fraction: f64,
    known_scale: bool,
    resolution_m_per_px: f64,
    floorplan_size_px: [u32; 2],
    ground_from_reference: [[f64; 3]; 3],
    projection: &'a Projection,
    density_from_ground_flipped: Sim2,
}

/// The node's parameters with the command's arguments applied.
fn params_of(args: &AlignArgs) -> Result<Params> {
    if !(args.resolution.is_finite() && args.resolution >= 0.0) {
        bail!(
            "--resolution must be >= 0 (metres per pixel), got {}",
            args.resolution
        );
    }
    if args.known_scale && args.resolution <= 0.0 {
        bail!("--known-scale needs --resolution > 0 (metres per floorplan pixel)");
    }
    let mut params = Params::default();
    params.alignment.known_scale = args.known_scale;
    params.floorplan.resolution = args.resolution;
    params.random_seed = args.seed;
    if let Some(c) = args.min_confidence {
        params.matcher.min_confidence = c;
    }
    if let Some(encoder) = &args.encoder {
        params.matcher.backend = fpl_engine::params::MatcherBackend::Learned;
        params.matcher.model_path = encoder.display().to_string();
    }
    if let Some(lib) = &args.onnx_runtime {
        params.onnx.runtime_path = lib.display().to_string();
    }
    params.validate().context("invalid arguments")?;
    Ok(params)
}

/// Runs the subcommand.
pub fn run(args: &AlignArgs) -> Result<()> {
    let params = params_of(args)?;
    let ground = GroundFrame::from_gravity(Vector3::from(args.gravity)).context("--gravity")?;
    let cloud = ply::read_ply(&args.points)?;
    let scene =
        GroundScene::from_cloud(&cloud, &ground, &params.density, &[], &[], args.known_scale)
            .with_context(|| format!("{}", args.points.display()))?;
    let bytes = std::fs::read(&args.floorplan)
        .with_context(|| format!("cannot read {}", args.floorplan.display()))?;
    let plan = decode_floorplan(&bytes).with_context(|| format!("{}", args.floorplan.display()))?;
    let geometry = MapGeometry {
        width_px: plan.width(),
        height_px: plan.height(),
        resolution_m_per_px: args.resolution,
        origin: [0.0, 0.0, 0.0],
    };
    let (mut models, notes) = fpl_onnx::load_models(&params)?;
    for note in notes {
        eprintln!("{note}");
    }
    let setup = make_matcher(&params, &mut models)?;
    let outcome = align_scene(
        &scene,
        PlanRef {
            image: &plan,
            geometry: &geometry,
        },
        &AlignConfig::from(&params),
        setup.matcher.as_ref(),
        0,
    );
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let map = &scene.density;
    let density_png = image::GrayImage::from_raw(map.size_px, map.size_px, map.pixels.clone())
        .context("density map has the wrong number of pixels")?;
    save(&args.out.join("density.png"), |p| density_png.save(p))?;
    let plan_from_density = outcome.result.as_ref().ok().map(|a| a.plan_from_density);
    if let Some(m) = &plan_from_density {
        let overlay = draw_overlay(&plan, &density_png, m);
        save(&args.out.join("overlay.png"), |p| overlay.save(p))?;
    }
    let fit = outcome.fit;
    let status = match &outcome.result {
        Ok(_) => "ok".to_string(),
        Err(reason) => reason.to_string(),
    };
    let file = AlignmentFile {
        status: status.clone(),
        plan_from_density,
        score: fit.matcher_score,
        min_confidence: params.matcher.min_confidence,
        alternatives: &outcome.alternatives,
        correspondences: fit.correspondences,
        inliers: fit.inliers,
        inlier_fraction: fit.score,
        known_scale: args.known_scale,
        resolution_m_per_px: args.resolution,
        floorplan_size_px: [plan.width(), plan.height()],
        ground_from_reference: ground.rows(),
        projection: &map.projection,
        density_from_ground_flipped: map.projection.density_from_ground_flipped(),
    };
    let path = args.out.join("alignment.json");
    std::fs::write(&path, serde_json::to_string_pretty(&file)? + "\n")
        .with_context(|| format!("cannot write {}", path.display()))?;
    let Some(m) = plan_from_density else {
        bail!(
            "rejected: {status} (score {:.3}; density.png and alignment.json in {})",
            fit.matcher_score,
            args.out.display()
        );
    };
    eprintln!(
        "aligned: score {:.3}, scale {:.4}, rotation {:.2} deg, {}/{} inliers -> {}",
        fit.matcher_score,
        m.scale,
        m.rotation_rad.to_degrees(),
        fit.inliers,
        fit.correspondences,
        args.out.display()
    );
    Ok(())
}

fn save(path: &Path, write: impl FnOnce(&Path) -> image::ImageResult<()>) -> Result<()> {
    write(path).with_context(|| format!("cannot write {}", path.display()))
}
