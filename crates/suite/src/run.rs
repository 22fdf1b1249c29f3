//! One scene end to end: simulate into a folder, replay it through the engine with the
//! scene's params file (plus overrides) and a report, and read the report back. Shared by
//! `demo` and the suites.

use super::SuiteError;
use fpl_app::replay::{ReplayDetail, ReplayOptions, run_detailed};
use fpl_engine::BeliefTop;
use fpl_report::overlay::cameras_plan_px;
use fpl_report::{REPORT_JSON, Report, draw_overlay_with_cameras};
use fpl_sim::{Recipe, Scene, WrittenScene, make_scene, write_scene};
use image::GrayImage;
use std::path::{Path, PathBuf};

/// Sub-folders of a scene run.
pub const SCENE_DIR: &str = "scene";
/// The replay's output bag.
pub const OUTPUT_DIR: &str = "output";
/// The report.
pub const REPORT_DIR: &str = "report";
/// Density maps and overlays per chunk.
pub const CHUNKS_DIR: &str = "chunks";

/// What one scene run produced.
#[derive(Debug, Clone)]
pub struct SceneRun {
    /// The simulated scene.
    pub scene: Scene,
    /// Its files.
    pub written: WrittenScene,
    /// The replay report.
    pub report: Report,
    /// Per-chunk timings (and details when kept).
    pub detail: ReplayDetail,
    /// The report folder.
    pub report_dir: PathBuf,
}

fn io_err(path: &Path, source: std::io::Error) -> SuiteError {
    SuiteError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn image_err(path: &Path, source: image::ImageError) -> SuiteError {
    SuiteError::Image {
        path: path.to_path_buf(),
        source,
    }
}

/// Removes the run's own sub-folders of `dir` (a previous run's), nothing else.
pub fn clear_run_dirs(dir: &Path) -> Result<(), SuiteError> {
    for sub in [SCENE_DIR, OUTPUT_DIR, REPORT_DIR, CHUNKS_DIR] {
        let p = dir.join(sub);
        if p.exists() {
            std::fs::remove_dir_all(&p).map_err(|e| io_err(&p, e))?;
        }
    }
    Ok(())
}

/// Simulates `recipe` into `dir` and replays it with `overrides`.
pub fn run_scene(
    recipe: &Recipe,
    dir: &Path,
    overrides: &[String],
    keep_details: bool,
) -> Result<SceneRun, SuiteError> {
    clear_run_dirs(dir)?;
    let scene = make_scene(recipe)?;
    let written = write_scene(&scene, &dir.join(SCENE_DIR))?;
    let report_dir = dir.join(REPORT_DIR);
    let options = ReplayOptions {
        bag: written.bag.clone(),
        params_file: written.params.clone(),
        overrides: overrides.to_vec(),
        output: dir.join(OUTPUT_DIR),
        report: Some(report_dir.clone()),
        progress: false,
        echo_logs: false,
    };
    let (_, detail) = run_detailed(&options, keep_details)?;
    let json_path = report_dir.join(REPORT_JSON);
    let text = std::fs::read_to_string(&json_path).map_err(|e| io_err(&json_path, e))?;
    let report: Report = serde_json::from_str(&text).map_err(|source| SuiteError::Report {
        path: json_path.clone(),
        source,
    })?;
    Ok(SceneRun {
        scene,
        written,
        report,
        detail,
        report_dir,
    })
}

/// The belief over the drawing: the drawing in grey, the robot's probable positions in red
/// (the top view's value as the opacity).
pub fn belief_over_plan(plan: &image::RgbImage, top: &BeliefTop) -> image::RgbImage {
    let (w, h) = plan.dimensions();
    image::RgbImage::from_fn(w, h, |x, y| {
        let p = plan.get_pixel(x, y).0;
        let grey = (u16::from(p[0]) + u16::from(p[1]) + u16::from(p[2])) / 3;
        let grey = f64::from(grey) * 0.8 + 51.0;
        let i = (f64::from(x) / top.cell_px) as usize;
        let j = (f64::from(y) / top.cell_px) as usize;
        let v = if i < top.width && j < top.height {
            f64::from(top.pixels[j * top.width + i]) / 255.0
        } else {
            0.0
        };
        let a = 0.85 * v;
        let mix = |c: f64| (grey * (1.0 - a) + c * a).round().clamp(0.0, 255.0) as u8;
        image::Rgb([mix(230.0), mix(20.0), mix(20.0)])
    })
}

/// Writes each kept chunk's density map (`chunk_NNN_density.png`), for aligned chunks its
/// overlay on the floorplan (`chunk_NNN_overlay.png`), and in robot mode the belief after it
/// over the drawing (`chunk_NNN_belief.png`, [`belief_over_plan`]) into `dir/chunks`; returns
/// the files.
pub fn write_chunk_images(run: &SceneRun, dir: &Path) -> Result<Vec<PathBuf>, SuiteError> {
    let out = dir.join(CHUNKS_DIR);
    std::fs::create_dir_all(&out).map_err(|e| io_err(&out, e))?;
    let mut files = Vec::new();
    for d in &run.detail.chunk_details {
        if let Some(top) = &d.belief_top {
            let p = out.join(format!("chunk_{:03}_belief.png", d.chunk_id));
            belief_over_plan(&run.scene.plan.image, top)
                .save(&p)
                .map_err(|e| image_err(&p, e))?;
            files.push(p);
        }
        let Some(density) = &d.density else { continue };
        let Some(gray) =
            GrayImage::from_raw(density.size_px, density.size_px, density.pixels.clone())
        else {
            continue;
        };
        let p = out.join(format!("chunk_{:03}_density.png", d.chunk_id));
        gray.save(&p).map_err(|e| image_err(&p, e))?;
        files.push(p);
        if let Some(plan_from_density) = &d.plan_from_density {
            let cameras = cameras_plan_px(&run.scene.plan.geometry, &d.map_from_cameras());
            let overlay = draw_overlay_with_cameras(
                &run.scene.plan.image,
                &gray,
                plan_from_density,
                &cameras,
            );
            let p = out.join(format!("chunk_{:03}_overlay.png", d.chunk_id));
            overlay.save(&p).map_err(|e| image_err(&p, e))?;
            files.push(p);
        }
    }
    Ok(files)
}
