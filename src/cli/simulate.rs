//! `floorplan_localizer simulate --world ... --style ... --trajectory ... --seed N --out DIR`
//! (method.md §3.4): writes a synthetic rosbag2 (`DIR/bag`) with ground truth, the params
//! file `DIR/params.yaml` that `replay` needs, and the drawing `DIR/floorplan.png`; with
//! `--rgb raw|compressed` the bag also carries the RGB views, with `--truth` the ground truth
//! goes to `DIR/truth.json` too.

use anyhow::{Context, Result};
use fpl_sim::recipe::default_data_dir;
use fpl_sim::sensor::{DepthNoise, PinholeCamera};
use fpl_sim::{
    Recipe, RecordingOptions, RgbOutput, SceneOptions, TrajectoryKind, WorldChoice, make_scene,
    write_scene, write_truth,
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
    /// Camera motion: robot, handheld, exterior, tour (a robot visiting several rooms) or
    /// spins (views turning in place at a few open spots, --spin-views per spot).
    #[arg(long, default_value = "robot")]
    pub trajectory: String,
    /// Views per spot of `--trajectory spins` (yaw step 360 / N degrees; --views a multiple).
    #[arg(long, default_value_t = 10)]
    pub spin_views: usize,
    /// Seed of every random choice (same seed, same bag).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Number of depth images.
    #[arg(long, default_value_t = 20)]
    pub views: usize,
    /// `chunk.max_views` written to the params file (default 10; --spin-views for spins).
    #[arg(long)]
    pub max_views: Option<usize>,
    /// Write `alignment.known_scale: false` (estimate the Sim(2) scale).
    #[arg(long)]
    pub unknown_scale: bool,
    /// Depth image size, WIDTHxHEIGHT (focal length scales with the width: ~77 deg wide).
    #[arg(long, default_value = "160x120")]
    pub camera: String,
    /// Focal length in pixels, instead of 0.625 * width (principal point at the centre).
    #[arg(long)]
    pub focal: Option<f64>,
    /// RGB views beside the depth images: none, raw (rgb8 on /camera/image_raw) or
    /// compressed (PNG on /camera/image_raw/compressed).
    #[arg(long, default_value = "none")]
    pub rgb: String,
    /// Also write the ground truth to DIR/truth.json.
    #[arg(long)]
    pub truth: bool,
    /// An extra line `NAME: VALUE` for the params file (dotted NAME, e.g.
    /// reconstruction.backend=pi3); repeatable.
    #[arg(long = "param", value_name = "NAME=VALUE")]
    pub params: Vec<String>,
    /// Odometry yaw drift, radians per metre travelled.
    #[arg(long, default_value_t = 0.0)]
    pub drift: f64,
    /// Exact depths (no noise, dropouts, outliers or background).
    #[arg(long)]
    pub exact_depth: bool,
    /// The MLStructFP folder (fp.json and PNGs) for `--world mlstructfp:<id>`.
    #[arg(long)]
    pub data_dir: Option<PathBuf>,
    /// Output folder (gets bag/, params.yaml, floorplan.png, and truth.json with --truth).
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
        let rgb: RgbOutput = self.rgb.parse()?;
        let mut camera = parse_camera(&self.camera)?;
        if let Some(f) = self.focal {
            camera.focal_px = f;
        }
        let max_views = self
            .max_views
            .unwrap_or(if trajectory == TrajectoryKind::Spins {
                self.spin_views
            } else {
                10
            });
        let extra_params = self
            .params
            .iter()
            .map(|p| {
                p.split_once('=')
                    .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
                    .with_context(|| format!("--param '{p}': expected NAME=VALUE"))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Recipe {
            world,
            style: self.style.clone(),
            options: SceneOptions {
                trajectory,
                views: self.views,
                spin_views: self.spin_views,
                camera,
                noise: if self.exact_depth {
                    DepthNoise::none()
                } else {
                    DepthNoise::default()
                },
                drift_rad_per_m: self.drift,
                known_scale: !self.unknown_scale,
                max_views,
                extra_params,
                seed: self.seed,
                recording: RecordingOptions {
                    rgb,
                    ..RecordingOptions::default()
                },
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
    let truth = if args.truth {
        Some(write_truth(&scene, &args.out)?)
    } else {
        None
    };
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
    if let Some(truth) = truth {
        println!("truth: {}", truth.display());
    }
    println!(
        "replay: floorplan_localizer replay {} --params {} --output OUT --report REPORT",
        written.bag.display(),
        written.params.display()
    );
    Ok(())
}
