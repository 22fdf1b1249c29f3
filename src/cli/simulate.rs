//! `floorplan_localizer simulate --world ... --style ... --trajectory ... --seed N --out DIR`
//! (SPEC 3.4): writes a synthetic rosbag2 (`DIR/bag`) with ground truth, the params
//! file `DIR/params.yaml` that `replay` needs, and the drawing `DIR/floorplan.png`.

use anyhow::{Context, Result};
use floorplan_localizer::sim::recipe::default_data_dir;
use floorplan_localizer::sim::sensor::{DepthNoise, PinholeCamera};
use floorplan_localizer::sim::{
    Recipe, SceneOptions, TrajectoryKind, WorldChoice, make_scene, write_scene,
};
use std::path::PathBuf;

/// Arguments of the subcommand.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// Building: rooms, hall, church, hotel, symmetric, or mlstructfp:<floor id> (a real drawing).
    #[arg(long, default_value = "rooms")]
    pub world: String,
    /// Drawing style: plain, thin, hatched, cad-dark, architect, scanned, rotated, coarse.
    #[arg(long, default_value = "plain")]
    pub style: String,
    /// Camera motion: robot, handheld, exterior or tour (a robot visiting several rooms).
    #[arg(long, default_value = "robot")]
    pub trajectory: String,
    /// Seed of every random choice (same seed, same bag).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Number of depth images.
    #[arg(long, default_value_t = 20)]
    pub views: usize,
    /// `chunk.max_views` written to the params file.
    #[arg(long, default_value_t = 10)]
    pub max_views: usize,
    /// Write `alignment.known_scale: false` (estimate the Sim(2) scale).
    #[arg(long)]
    pub unknown_scale: bool,
    /// Depth image size, WIDTHxHEIGHT (focal length scales with the width: ~77 deg wide).
    #[arg(long, default_value = "160x120")]
    pub camera: String,
    /// Odometry yaw drift, radians per metre travelled.
    #[arg(long, default_value_t = 0.0)]
    pub drift: f64,
    /// Exact depths (no noise, dropouts, outliers or background).
    #[arg(long)]
    pub exact_depth: bool,
    /// The MLStructFP folder (fp.json and PNGs) for `--world mlstructfp:<id>`.
    #[arg(long)]
    pub data_dir: Option<PathBuf>,
    /// Output folder (gets bag/, params.yaml, floorplan.png).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Parses `WIDTHxHEIGHT` into a camera with focal length `0.625 * width`.
pub fn parse_camera(text: &str) -> Result<PinholeCamera> {
    let (w, h) = text
        .split_once('x')
        .with_context(|| format!("--camera '{text}': expected WIDTHxHEIGHT, e.g. 160x120"))?;
    let width_px: u32 = w.parse().with_context(|| format!("--camera width '{w}'"))?;
    let height_px: u32 = h
        .parse()
        .with_context(|| format!("--camera height '{h}'"))?;
    Ok(PinholeCamera {
        width_px,
        height_px,
        focal_px: 0.625 * f64::from(width_px),
    })
}

impl SimulateArgs {
    /// The recipe these arguments describe.
    pub fn recipe(&self) -> Result<Recipe> {
        let world: WorldChoice = self.world.parse()?;
        let trajectory: TrajectoryKind = self.trajectory.parse()?;
        Ok(Recipe {
            world,
            style: self.style.clone(),
            options: SceneOptions {
                trajectory,
                views: self.views,
                camera: parse_camera(&self.camera)?,
                noise: if self.exact_depth {
                    DepthNoise::none()
                } else {
                    DepthNoise::default()
                },
                drift_rad_per_m: self.drift,
                known_scale: !self.unknown_scale,
                max_views: self.max_views,
                seed: self.seed,
                ..SceneOptions::default()
            },
            data_dir: self.data_dir.clone().unwrap_or_else(default_data_dir),
        })
    }
}

/// Simulates and writes the scene.
pub fn run(args: &SimulateArgs) -> Result<()> {
    let recipe = args.recipe()?;
    let scene = make_scene(&recipe)?;
    let written = write_scene(&scene, &args.out)?;
    let g = &scene.plan.geometry;
    println!(
        "simulate: world {} ({} blocks), style {}, trajectory {}, {} views, floorplan {}x{} px at {} m/px",
        scene.world.name,
        scene.world.blocks.len(),
        recipe.style,
        scene.options.trajectory,
        scene.options.views,
        g.width_px,
        g.height_px,
        g.resolution_m_per_px
    );
    println!("bag: {}", written.bag.display());
    println!("params: {}", written.params.display());
    println!(
        "replay: floorplan_localizer replay {} --params {} --output OUT --report REPORT",
        written.bag.display(),
        written.params.display()
    );
    Ok(())
}
