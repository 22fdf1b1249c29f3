//! `floorplan_localizer walls --floorplan PLAN --out DIR`: the wall mask the matcher and the
//! belief read from a drawing, so a user sees what the localizer sees before driving:
//! `DIR/walls.png` (the mask, white walls on black, at the mask's own size),
//! `DIR/overlay.png` (the drawing reduced to that size, dimmed, with the walls in red) and
//! `DIR/walls.json` (sizes, background, ink range, wall fraction, warnings). A DXF or SVG
//! drawing is first drawn as `floorplan.path` draws it (`--resolution`, `--wall-layers`); its
//! raster is `DIR/plan.png`.

use anyhow::{Context, Result, bail};
use fpl_core::floorplan::walls::{
    WallColours, WallMask, apply_wall_colours, choose_wall_layers, hex, ink_colours,
    parse_wall_colours,
};
use image::{GrayImage, Luma, Rgb, RgbImage};
use serde::Serialize;
use std::path::PathBuf;

/// A mask covering more of the drawing than this reads clutter (text, furniture, hatching)
/// as walls.
const CLUTTER_FRACTION: f64 = 0.25;

/// A mask covering less of the drawing than this is too sparse to localize on.
const SPARSE_FRACTION: f64 = 0.002;

/// Arguments of the subcommand.
#[derive(Debug, clap::Args)]
pub struct WallsArgs {
    /// The drawing (PNG, JPEG or GIF) or its map_server YAML, as `floorplan.path` takes it.
    #[arg(long, value_name = "PLAN")]
    pub floorplan: PathBuf,
    /// Output folder (created): walls.png, overlay.png, walls.json.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// DXF: metres per pixel of the raster (`floorplan.resolution`; 0 = 0.05). SVG: metres per
    /// user unit (0 = unknown, one pixel per unit).
    #[arg(long, default_value_t = 0.0)]
    pub resolution: f64,
    /// DXF and SVG: the layers (SVG: group or element ids) that hold walls, comma separated
    /// (`floorplan.wall_layers`; empty = every layer).
    #[arg(long, default_value = "")]
    pub wall_layers: String,
    /// Raster drawings: keep only these colour layers as walls (`floorplan.wall_colours`,
    /// `#rrggbb` comma separated; the summary lists the drawing's layers to choose from), or
    /// `auto`: the layers whose strokes span the building, when there are several; empty: all ink.
    #[arg(long, default_value = "")]
    pub wall_colours: String,
}

/// One colour layer of the drawing and its share of the ink.
#[derive(Debug, Serialize)]
struct ColourLayer {
    colour: String,
    share: f64,
}

/// Colour layers listed in the summary.
const LISTED_LAYERS: usize = 8;

/// What `walls.json` holds.
#[derive(Debug, Serialize)]
struct Summary {
    floorplan: String,
    drawing_px: [u32; 2],
    mask_px: [usize; 2],
    drawing_px_per_mask_px: f64,
    background_rgb: [u8; 3],
    ink_range: [f32; 2],
    colour_layers: Vec<ColourLayer>,
    wall_colours: String,
    /// What `wall_colours` kept (the named layers, the layers read as walls, or why every ink).
    wall_layers: Option<String>,
    /// With the default (every ink) on a drawing of several colour layers: what
    /// `--wall-colours auto` would keep, as a suggestion.
    #[serde(skip_serializing_if = "Option::is_none")]
    auto_would: Option<String>,
    wall_fraction: f64,
    /// DXF and SVG: entities drawn per layer, and those not drawn per reason.
    #[serde(skip_serializing_if = "Option::is_none")]
    vector: Option<fpl_io::drawing::VectorContents>,
    warnings: Vec<String>,
}

/// Writes the mask, the overlay and the summary, and prints the summary.
pub fn run(args: &WallsArgs) -> Result<()> {
    let vector = fpl_io::vector::VectorOptions::from_params(args.resolution, &args.wall_layers);
    let (file, contents) = fpl_io::drawing::load_drawing(&args.floorplan, &vector)?;
    let setting = parse_wall_colours(&args.wall_colours)
        .map_err(|reason| anyhow::anyhow!("--wall-colours: {reason}"))?;
    let layers: Vec<ColourLayer> = ink_colours(&file.image, LISTED_LAYERS)
        .into_iter()
        .map(|(c, share)| ColourLayer {
            colour: hex(c),
            share,
        })
        .collect();
    let mut image = file.image.clone();
    let auto_would = (setting == WallColours::All && layers.len() > 1)
        .then(|| choose_wall_layers(&image))
        .filter(|c| c.kept.is_some())
        .map(|c| c.describe());
    let wall_layers = apply_wall_colours(&mut image, &setting);
    let plan = &image;
    let Some(mask) = WallMask::from_image(plan) else {
        bail!(
            "{}: no walls found ({} x {} px): every pixel is within the background's colour, \
             or every mark is too small to be a wall (text, symbols)",
            args.floorplan.display(),
            plan.width(),
            plan.height()
        );
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let (w, h) = (mask.width as u32, mask.height as u32);
    let mut walls = GrayImage::new(w, h);
    for (i, &b) in mask.wall.iter().enumerate() {
        if b {
            walls.put_pixel(i as u32 % w, i as u32 / w, Luma([255]));
        }
    }
    let overlay = overlay(plan, &mask);
    if file.source.contains("(DXF") || file.source.contains("(SVG") {
        let plan_png = args.out.join("plan.png");
        plan.save(&plan_png)
            .with_context(|| format!("cannot write {}", plan_png.display()))?;
        println!("{}", file.source);
        println!("wrote {}", plan_png.display());
    }
    let walls_png = args.out.join("walls.png");
    let overlay_png = args.out.join("overlay.png");
    walls
        .save(&walls_png)
        .with_context(|| format!("cannot write {}", walls_png.display()))?;
    overlay
        .save(&overlay_png)
        .with_context(|| format!("cannot write {}", overlay_png.display()))?;
    let fraction = mask.wall_fraction();
    let mut warnings = Vec::new();
    if fraction > CLUTTER_FRACTION {
        warnings.push(format!(
            "walls cover {:.0} % of the drawing: text, furniture or hatching are probably read \
             as walls (see overlay.png; keep only the walls' colour layer with --wall-colours / \
             floorplan.wall_colours)",
            100.0 * fraction
        ));
    }
    if fraction < SPARSE_FRACTION {
        warnings.push(format!(
            "walls cover only {:.2} % of the drawing: too sparse for chunks to fit",
            100.0 * fraction
        ));
    }
    let summary = Summary {
        floorplan: args.floorplan.display().to_string(),
        drawing_px: [plan.width(), plan.height()],
        mask_px: [mask.width, mask.height],
        drawing_px_per_mask_px: mask.original_per_px,
        background_rgb: mask.background,
        ink_range: [mask.ink_range.0, mask.ink_range.1],
        colour_layers: layers,
        wall_colours: args.wall_colours.clone(),
        wall_layers: wall_layers.clone(),
        auto_would: auto_would.clone(),
        wall_fraction: fraction,
        vector: contents,
        warnings,
    };
    let json = args.out.join("walls.json");
    std::fs::write(&json, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("cannot write {}", json.display()))?;
    println!(
        "{}: {} x {} px drawing, background rgb({}, {}, {}), walls on a {} x {} px mask ({:.1} \
         drawing px each): {:.2} % wall",
        args.floorplan.display(),
        plan.width(),
        plan.height(),
        mask.background[0],
        mask.background[1],
        mask.background[2],
        mask.width,
        mask.height,
        mask.original_per_px,
        100.0 * fraction
    );
    let listed: Vec<String> = summary
        .colour_layers
        .iter()
        .map(|l| format!("{} {:.0} %", l.colour, 100.0 * l.share))
        .collect();
    println!("colour layers (share of the ink): {}", listed.join(", "));
    if let Some(line) = &wall_layers {
        println!("{line}");
    }
    if let Some(line) = &auto_would {
        println!("--wall-colours auto would keep: {line}");
    }
    for warning in &summary.warnings {
        eprintln!("warning: {warning}");
    }
    println!("wrote {}", walls_png.display());
    println!("wrote {}", overlay_png.display());
    println!("wrote {}", json.display());
    Ok(())
}

/// The drawing area-reduced to the mask's size, dimmed to grey, with the walls in red.
fn overlay(plan: &RgbImage, mask: &WallMask) -> RgbImage {
    let (w, h) = (mask.width as u32, mask.height as u32);
    let k = (mask.original_per_px.round() as u32).max(1);
    let mut out = RgbImage::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let (mut sum, mut n) = (0f64, 0f64);
            for yy in y * k..((y + 1) * k).min(plan.height()) {
                for xx in x * k..((x + 1) * k).min(plan.width()) {
                    let p = plan.get_pixel(xx, yy).0;
                    sum +=
                        0.299 * f64::from(p[0]) + 0.587 * f64::from(p[1]) + 0.114 * f64::from(p[2]);
                    n += 1.0;
                }
            }
            let grey = (64.0 + 0.5 * sum / n.max(1.0)) as u8;
            let wall = mask
                .wall
                .get((y * w + x) as usize)
                .copied()
                .unwrap_or(false);
            out.put_pixel(
                x,
                y,
                if wall {
                    Rgb([255, 0, 0])
                } else {
                    Rgb([grey; 3])
                },
            );
        }
    }
    out
}
