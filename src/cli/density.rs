//! `floorplan_localizer density`: a PLY point cloud to the SceneAligner density map (method.md §1.3),
//! written as an 8-bit gray PNG plus a JSON file with everything needed to map pixels back to
//! the ground frame.

use super::timing::{Timing, time_repeats};
use anyhow::{Context, Result};
use fpl_core::density::{self, DensityMap, DensityParams};
use fpl_core::frames::Sim2;
use fpl_core::ground_frame::GroundFrame;
use fpl_io::ply;
use nalgebra::Vector3;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Arguments of the subcommand.
#[derive(Debug, clap::Args)]
pub struct DensityArgs {
    /// Point cloud in the reconstruction's reference frame (PLY: ascii or binary_little_endian,
    /// vertex x y z and optional confidence).
    #[arg(long, value_name = "CLOUD.ply")]
    pub points: PathBuf,
    /// Gravity direction (pointing down) in the cloud's frame, e.g. 0,1,0 for camera axes.
    #[arg(long, value_name = "GX,GY,GZ", allow_hyphen_values = true, value_parser = parse_gravity)]
    pub gravity: Gravity,
    /// Output density map (8-bit gray PNG).
    #[arg(long, value_name = "DENSITY.png")]
    pub out: PathBuf,
    /// Output metadata (JSON): ground frame, projection, filter counts, pixel mapping.
    #[arg(long, value_name = "META.json")]
    pub meta: Option<PathBuf>,
    /// Side of the square density map in pixels (`density.size_px`).
    #[arg(long = "size-px", alias = "size", default_value_t = DensityParams::default().size_px)]
    pub size_px: u32,
    /// Empty margin on each side of the longer extent, as a fraction of the side
    /// (`density.margin_fraction`).
    #[arg(long, alias = "margin", allow_negative_numbers = true, default_value_t = DensityParams::default().margin_fraction)]
    pub margin_fraction: f64,
    /// Keep points whose confidence is above this percentile (ignored without confidences).
    #[arg(long, allow_negative_numbers = true, default_value_t = DensityParams::default().confidence_percentile)]
    pub confidence_percentile: f64,
    /// Lower percentile of the kept height band (ground +Y is down: drops the ceiling).
    #[arg(long, alias = "height-low-percentile", allow_negative_numbers = true, default_value_t = DensityParams::default().height_percentile_min)]
    pub height_percentile_min: f64,
    /// Upper percentile of the kept height band (drops the floor).
    #[arg(long, alias = "height-high-percentile", allow_negative_numbers = true, default_value_t = DensityParams::default().height_percentile_max)]
    pub height_percentile_max: f64,
    /// Keep x and z between this percentile and 100 minus it.
    #[arg(long, allow_negative_numbers = true, default_value_t = DensityParams::default().horizontal_percentile)]
    pub horizontal_percentile: f64,
    /// Exponent applied to the per-pixel point counts.
    #[arg(long, allow_negative_numbers = true, default_value_t = DensityParams::default().gamma)]
    pub gamma: f64,
    /// Also time the in-memory computation (ground frame through rendering) this many times,
    /// single-threaded, and write `timing_ms` into the metadata.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub bench_repeat: usize,
}

/// A gravity vector given on the command line.
#[derive(Debug, Clone, Copy)]
pub struct Gravity(pub [f64; 3]);

fn parse_gravity(text: &str) -> Result<Gravity, String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let values: Vec<f64> = parts
        .iter()
        .map(|p| {
            p.parse::<f64>()
                .map_err(|_| format!("'{p}' is not a number"))
        })
        .collect::<Result<_, _>>()?;
    match values.as_slice() {
        [x, y, z] => Ok(Gravity([*x, *y, *z])),
        _ => Err(format!(
            "expected three comma-separated numbers, got {}",
            values.len()
        )),
    }
}

impl DensityArgs {
    fn params(&self) -> DensityParams {
        DensityParams {
            size_px: self.size_px,
            margin_fraction: self.margin_fraction,
            confidence_percentile: self.confidence_percentile,
            height_percentile_min: self.height_percentile_min,
            height_percentile_max: self.height_percentile_max,
            horizontal_percentile: self.horizontal_percentile,
            gamma: self.gamma,
        }
    }
}

/// The metadata file.
#[derive(Debug, Serialize)]
struct Meta<'a> {
    points_file: String,
    gravity: [f64; 3],
    gravity_unit: [f64; 3],
    ground_from_reference: [[f64; 3]; 3],
    params: &'a DensityParams,
    projection: &'a density::Projection,
    counts: Counts,
    thresholds: &'a density::FilterThresholds,
    height_band: &'a density::HeightBand,
    density_from_ground_xz: [[f64; 3]; 2],
    density_from_ground_flipped: Sim2,
    #[serde(skip_serializing_if = "Option::is_none")]
    timing_ms: Option<Timing>,
}

#[derive(Debug, Serialize)]
struct Counts {
    #[serde(flatten)]
    stages: density::FilterCounts,
    rendered: usize,
}

/// Runs the subcommand.
pub fn run(args: &DensityArgs) -> Result<()> {
    let params = args.params();
    params.validate()?;
    let Gravity(g) = args.gravity;
    let ground = GroundFrame::from_gravity(Vector3::from(g)).context("--gravity")?;
    let cloud = ply::read_ply(&args.points)?;
    let map = density::density_map(&cloud, &ground, &params)
        .with_context(|| format!("{}", args.points.display()))?;
    // Repeated runs reuse their buffers, as the node does from one chunk to the next.
    let mut workspace = density::DensityWorkspace::default();
    let timing = (args.bench_repeat > 0)
        .then(|| {
            time_repeats(args.bench_repeat, || {
                let ground = GroundFrame::from_gravity(Vector3::from(g))?;
                Ok(density::density_map_in(
                    &mut workspace,
                    &cloud,
                    &ground,
                    &params,
                )?)
            })
            .map(|(_, timing)| timing)
        })
        .transpose()?;
    write_png(&args.out, &map)?;
    if let Some(meta_path) = &args.meta {
        let meta = build_meta(args, &ground, &params, &map, timing);
        let text = serde_json::to_string_pretty(&meta)?;
        create_parent(meta_path)?;
        std::fs::write(meta_path, text + "\n")
            .with_context(|| format!("cannot write {}", meta_path.display()))?;
    }
    eprintln!("{}", summary(args, &map));
    Ok(())
}

fn build_meta<'a>(
    args: &DensityArgs,
    ground: &GroundFrame,
    params: &'a DensityParams,
    map: &'a DensityMap,
    timing_ms: Option<Timing>,
) -> Meta<'a> {
    let unit = ground.gravity_down();
    Meta {
        points_file: args.points.display().to_string(),
        gravity: args.gravity.0,
        gravity_unit: [unit.x, unit.y, unit.z],
        ground_from_reference: ground.rows(),
        params,
        projection: &map.projection,
        counts: Counts {
            stages: map.counts,
            rendered: map.rendered,
        },
        thresholds: &map.thresholds,
        height_band: &map.thresholds.height_band,
        density_from_ground_xz: map.projection.density_from_ground_affine(),
        density_from_ground_flipped: map.projection.density_from_ground_flipped(),
        timing_ms,
    }
}

fn create_parent(path: &Path) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    Ok(())
}

fn write_png(path: &Path, map: &DensityMap) -> Result<()> {
    let image = image::GrayImage::from_raw(map.size_px, map.size_px, map.pixels.clone())
        .context("density map has the wrong number of pixels")?;
    create_parent(path)?;
    image
        .save_with_format(path, image::ImageFormat::Png)
        .with_context(|| format!("cannot write {}", path.display()))
}

fn summary(args: &DensityArgs, map: &DensityMap) -> String {
    let c = &map.counts;
    let p = &map.projection;
    format!(
        "density: {} points ({} non-finite) -> confidence {} -> height {} -> horizontal {}; \
         {:.3} px/m; wrote {}",
        c.input,
        c.non_finite,
        c.confidence,
        c.height,
        c.horizontal,
        p.scale,
        args.out.display()
    )
}
