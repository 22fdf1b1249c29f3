//! `floorplan_localizer align`: a point cloud + gravity + floorplan -> the density map, its
//! alignment to the floorplan with the `classical` matcher (issue 5) and an overlay.
//!
//! The chain is the engine's (SPEC 1.3 - 1.6): ground frame, density map, matcher, Sim(2)
//! RANSAC over the matcher's correspondences (threshold `0.04 * 512` letterbox px scaled to
//! the original drawing, fixed scale with `--known-scale`). Writes `density.png`,
//! `alignment.json` and `overlay.png` (the density drawn where the alignment puts it).

use anyhow::{Context, Result, bail};
use floorplan_localizer::core::density::{self, DensityParams, Projection};
use floorplan_localizer::core::floorplan::decode_floorplan;
use floorplan_localizer::core::frames::Sim2;
use floorplan_localizer::core::ground_frame::GroundFrame;
use floorplan_localizer::core::poses::MapGeometry;
use floorplan_localizer::core::ransac::{Ransac, RansacConfig, Sim2Estimator};
use floorplan_localizer::io::ply;
use floorplan_localizer::matcher::{ClassicalMatcher, ClassicalParams, Hypothesis, MatchInput};
use floorplan_localizer::report::draw_overlay;
use nalgebra::Vector3;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The RANSAC threshold in 512 px letterbox pixels (SPEC 1.6: 0.04 * 512).
const THRESHOLD_CANVAS_PX: f64 = 20.48;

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
    /// Seed of the correspondence sampling and RANSAC.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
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
    /// Density px -> original plan px: the RANSAC fit (the matcher's pose when RANSAC fails).
    plan_from_density: Sim2,
    /// The matcher's own refined pose.
    matcher_plan_from_density: Sim2,
    /// The matcher's confidence in [0, 1].
    score: f64,
    /// The matcher's fit (wall mass minus its chance level).
    fit: f64,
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

/// Runs the subcommand.
pub fn run(args: &AlignArgs) -> Result<()> {
    if !(args.resolution.is_finite() && args.resolution >= 0.0) {
        bail!(
            "--resolution must be >= 0 (metres per pixel), got {}",
            args.resolution
        );
    }
    if args.known_scale && args.resolution <= 0.0 {
        bail!("--known-scale needs --resolution > 0 (metres per floorplan pixel)");
    }
    let ground = GroundFrame::from_gravity(Vector3::from(args.gravity)).context("--gravity")?;
    let cloud = ply::read_ply(&args.points)?;
    let map = density::density_map(&cloud, &ground, &DensityParams::default())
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
    let matcher = ClassicalMatcher::new(ClassicalParams {
        known_scale: args.known_scale,
        ..ClassicalParams::default()
    })?;
    let input = MatchInput {
        view_positions_px: &[],
        density: &map,
        floorplan: &plan,
        geometry: &geometry,
        seed: args.seed,
        truth_map_from_ground: None,
    };
    let found = matcher.align(&input).context("matching")?;
    let original_per_canvas = f64::from(plan.width().max(plan.height())) / 512.0;
    let ransac = Ransac::new(RansacConfig {
        threshold_px: THRESHOLD_CANVAS_PX * original_per_canvas,
        seed: args.seed,
        ..RansacConfig::default()
    })?;
    let estimator = if args.known_scale {
        Sim2Estimator::fixed_scale(found.best.plan_from_density.scale)?
    } else {
        Sim2Estimator::free()
    };
    let fit = ransac.run(&estimator, &found.correspondences);
    let inliers = fit.inlier_count();
    let plan_from_density = fit.model.unwrap_or(found.best.plan_from_density);
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let density_png = image::GrayImage::from_raw(map.size_px, map.size_px, map.pixels.clone())
        .context("density map has the wrong number of pixels")?;
    save(&args.out.join("density.png"), |p| density_png.save(p))?;
    let overlay = draw_overlay(&plan, &density_png, &plan_from_density);
    save(&args.out.join("overlay.png"), |p| overlay.save(p))?;
    let file = AlignmentFile {
        plan_from_density,
        matcher_plan_from_density: found.best.plan_from_density,
        score: found.best.score,
        fit: found.fit,
        alternatives: &found.alternatives,
        correspondences: found.correspondences.len(),
        inliers,
        inlier_fraction: if found.correspondences.is_empty() {
            0.0
        } else {
            inliers as f64 / found.correspondences.len() as f64
        },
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
    eprintln!(
        "aligned: score {:.3}, scale {:.4}, rotation {:.2} deg, {inliers}/{} inliers -> {}",
        found.best.score,
        plan_from_density.scale,
        plan_from_density.rotation_rad.to_degrees(),
        found.correspondences.len(),
        args.out.display()
    );
    Ok(())
}

fn save(path: &Path, write: impl FnOnce(&Path) -> image::ImageResult<()>) -> Result<()> {
    write(path).with_context(|| format!("cannot write {}", path.display()))
}
