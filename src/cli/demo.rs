//! `floorplan_localizer demo [--out DIR] [--seed N] [-p name:=value]...`: simulates a
//! building, replays it with the default pipeline (`Params::default()` + the scene's params
//! file + overrides; no model files), and writes the floorplan with true and estimated
//! trajectories, per-chunk density maps and overlays, and the metrics report into DIR.

use anyhow::Result;
use fpl_sim::recipe::{Recipe, WorldChoice, default_data_dir};
use fpl_sim::sensor::DepthNoise;
use fpl_sim::{SceneOptions, TrajectoryKind};
use fpl_suite::{run_scene, write_chunk_images};
use std::path::PathBuf;

/// Arguments of the subcommand.
#[derive(Debug, clap::Args)]
pub struct DemoArgs {
    /// Output folder (its scene/, output/, report/ and chunks/ are replaced).
    #[arg(long, value_name = "DIR", default_value = "demo_out")]
    pub out: PathBuf,
    /// Seed of the building, the drawing and the walk.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Override a parameter after the scene's params file, e.g. `-p chunk.max_views:=5`.
    #[arg(short = 'p', long = "param", value_name = "NAME:=VALUE")]
    pub overrides: Vec<String>,
    /// Building: rooms, hall, church, hotel, symmetric.
    #[arg(long, default_value = "rooms")]
    pub world: String,
    /// Drawing style.
    #[arg(long, default_value = "architect")]
    pub style: String,
    /// Number of depth images (10 per chunk: the belief needs a few chunks before it publishes).
    #[arg(long, default_value_t = 80)]
    pub views: usize,
    /// Depth image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "160x120")]
    pub camera: String,
}

/// Runs the demo and prints a short summary.
pub fn run(args: &DemoArgs) -> Result<()> {
    let recipe = Recipe {
        world: args.world.parse::<WorldChoice>()?,
        style: args.style.clone(),
        options: SceneOptions {
            trajectory: TrajectoryKind::Robot,
            views: args.views,
            camera: super::simulate::parse_camera(&args.camera)?,
            noise: DepthNoise::default(),
            seed: args.seed,
            ..SceneOptions::default()
        },
        data_dir: default_data_dir(),
    };
    let run = run_scene(&recipe, &args.out, &args.overrides, true)?;
    let images = write_chunk_images(&run, &args.out)?;
    let r = &run.report;
    let m = &r.metrics.overall;
    let median = |d: Option<fpl_report::Distribution>| {
        d.map_or_else(|| "-".to_string(), |d| format!("{:.2}", d.median))
    };
    let ms: Vec<String> = run
        .detail
        .chunk_timings
        .iter()
        .map(|t| format!("{:.0}", t.processing_ms))
        .collect();
    println!(
        "demo: {} ({} blocks), style {}, {} views in {} chunks ({} ok, {} rejected)",
        run.scene.world.name,
        run.scene.world.blocks.len(),
        recipe.style,
        r.counts.total,
        r.chunks.num_chunks,
        r.chunks.num_ok,
        r.chunks.num_rejected
    );
    println!(
        "demo: coverage {:.1} %, combined (30 deg, 20 %) {:.1} %, median errors {} deg / {} m, ms per chunk [{}]",
        100.0 * m.coverage,
        100.0 * m.combined_recall,
        median(r.errors.angular_error_deg),
        median(r.errors.position_error_m),
        ms.join(", ")
    );
    // What a robot got, chunk by chunk: the state, the leading place's mass, and how far that
    // place is from the truth (the simulator knows it).
    let beliefs = fpl_suite::belief_eval::belief_records(&run.detail, 1.0);
    for a in &run.detail.alignments {
        let b = beliefs.iter().find(|b| b.chunk_id == a.chunk_id);
        println!(
            "demo: chunk {:>2}  {:<18} {}{}",
            a.chunk_id,
            a.state,
            if a.status == fpl_msgs::floorplan_localizer::STATUS_OK {
                "published".to_string()
            } else {
                a.status.clone()
            },
            b.map_or_else(String::new, |b| format!(
                "  [leader {:.2}{}{}; none {:.2}; chunk LLR at the leader {}]",
                b.leader_mass,
                b.leader_error.map_or_else(String::new, |(m, deg)| format!(
                    ", {m:.2} m / {deg:.1} deg from the truth"
                )),
                b.second.map_or_else(String::new, |(mass, m, deg)| format!(
                    "; runner-up {mass:.2}, {m:.2} m / {deg:.1} deg"
                )),
                b.null,
                b.chunk_llr
                    .map_or_else(|| "-".into(), |l| format!("{l:.1}"))
            )),
        );
    }
    println!(
        "demo: trajectory    {}",
        run.report_dir.join("trajectory.png").display()
    );
    println!(
        "demo: timeline      {}",
        run.report_dir.join("timeline.png").display()
    );
    println!(
        "demo: report        {}",
        run.report_dir.join("report.md").display()
    );
    println!(
        "demo: density maps and overlays ({} files) in {}",
        images.len(),
        args.out.join("chunks").display()
    );
    println!(
        "demo: bag and params in {}",
        run.written
            .bag
            .parent()
            .map_or_else(|| args.out.clone(), PathBuf::from)
            .display()
    );
    println!("demo: wrote everything to {}", args.out.display());
    Ok(())
}
