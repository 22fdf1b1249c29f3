//! The wall-mask benchmark (`suite --name walls`): the mask the matcher and the belief read
//! from a drawing ([`WallMask`]) scored against the true walls (method.md §4: wall pixel
//! precision and recall within [`TOLERANCE_PX`]), on the real MLStructFP floors (walls from
//! their `fp.json`) at every drawing size a user may hand in, and on every simulated drawing
//! style (walls from the simulator's blocks). Floors and styles keep their side of the split
//! ([`crate::split`]): the held-out ones are never tuned on.

use super::SuiteError;
use super::split::{HELD_OUT_REAL_FLOORS, HELD_OUT_STYLES, HELD_OUT_WORLDS, Split};
use fpl_core::floorplan::walls::{WallColours, WallMask, apply_wall_colours, hex, keep_colours};
use fpl_core::metrics::{WallMaskScore, score_wall_mask};
use fpl_sim::drawing::wall_truth;
use fpl_sim::mlstructfp::{floor_ids, real_floor};
use fpl_sim::{Plan, STYLE_NAMES, WorldKind, generate_world, load_real_floor, render_plan, style};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Tolerance of the scores, mask pixels.
pub const TOLERANCE_PX: usize = 2;

/// Long sides (pixels) the real drawings are reduced to before the mask is read: the
/// original (about 9600), and what a user who scales a drawing down would hand in.
pub const REAL_SIDES_PX: [u32; 4] = [u32::MAX, 4096, 2048, 1024];

/// Real floors scored a second time with `floorplan.wall_colours`: the colour of the walls'
/// layer, as a user reads it off the layers `walls` lists (floor 302 is a CAD export whose
/// walls are its green layer).
pub const WALL_COLOUR_FLOORS: [(i64, [u8; 3]); 1] = [(302, [0, 255, 0])];

/// The name tag of a row read with `floorplan.wall_colours: auto` (the drawings with colour
/// layers: the CAD-style simulated styles and the CAD export 302).
const AUTO: &str = "wall_colours auto";

/// Generated buildings every simulated style is drawn of (seed 1 each).
pub const STYLE_WORLDS: [WorldKind; 5] = [
    WorldKind::Rooms,
    WorldKind::Hall,
    WorldKind::Hotel,
    WorldKind::Church,
    WorldKind::Symmetric,
];

/// One drawing's score.
#[derive(Debug, Clone, PartialEq)]
pub struct WallRow {
    /// `mlstructfp-<floor>` or `<style>/<world>`.
    pub drawing: String,
    /// The drawing's size as handed to the mask, pixels.
    pub drawing_px: (u32, u32),
    /// The mask's size, pixels.
    pub mask_px: (usize, usize),
    /// Train or held-out.
    pub split: Split,
    /// The scores; `None` when no wall was found at all.
    pub score: Option<WallMaskScore>,
}

/// Scores the mask of `plan` against the walls of `world`.
pub fn score_plan(
    world: &fpl_sim::world::World,
    plan: &Plan,
) -> (Option<WallMaskScore>, (usize, usize)) {
    match WallMask::from_image(&plan.image) {
        None => (None, (0, 0)),
        Some(mask) => {
            let truth = wall_truth(
                world,
                &plan.geometry,
                mask.width,
                mask.height,
                mask.original_per_px,
            );
            (
                score_wall_mask(&mask.wall, &truth, mask.width, mask.height, TOLERANCE_PX),
                (mask.width, mask.height),
            )
        }
    }
}

/// `plan` as `floorplan.wall_colours: auto` reads it.
fn auto_layers(plan: &Plan) -> Plan {
    let mut auto = plan.clone();
    apply_wall_colours(&mut auto.image, &WallColours::Auto);
    auto
}

/// Every row of the benchmark: real floors at each size, then every style of every world.
pub fn wall_rows(
    data_dir: &Path,
    mut progress: impl FnMut(&str),
) -> Result<Vec<WallRow>, SuiteError> {
    let json_path = data_dir.join("fp.json");
    let text = std::fs::read_to_string(&json_path).map_err(|source| SuiteError::Io {
        path: json_path.clone(),
        source,
    })?;
    let mut rows = Vec::new();
    let mut add = |drawing: String, world: &fpl_sim::world::World, plan: &Plan, split: Split| {
        let (score, mask_px) = score_plan(world, plan);
        let row = WallRow {
            drawing,
            drawing_px: plan.image.dimensions(),
            mask_px,
            split,
            score,
        };
        progress(&describe(&row));
        rows.push(row);
    };
    // A floor that shares its drawing with a held-out floor is held out too (1060 is 1059's).
    let ids = floor_ids(&text)?;
    let held_out_images: Vec<String> = HELD_OUT_REAL_FLOORS
        .iter()
        .map(|&id| real_floor(&text, id).map(|f| f.floor.image))
        .collect::<Result<_, _>>()?;
    for id in ids {
        let image = real_floor(&text, id)?.floor.image;
        let split = if held_out_images.contains(&image) {
            Split::HeldOut
        } else {
            Split::Train
        };
        for side in REAL_SIDES_PX {
            let (floor, plan) = load_real_floor(data_dir, id, side)?;
            add(format!("mlstructfp-{id}"), &floor.world, &plan, split);
            for (_, colour) in WALL_COLOUR_FLOORS.iter().filter(|(f, _)| *f == id) {
                let mut layered = plan.clone();
                keep_colours(&mut layered.image, &[*colour]);
                let name = format!("mlstructfp-{id} (wall_colours {})", hex(*colour));
                add(name, &floor.world, &layered, split);
                let name = format!("mlstructfp-{id} ({AUTO})");
                add(name, &floor.world, &auto_layers(&plan), split);
            }
        }
    }
    for name in STYLE_NAMES {
        let st = style(name)?;
        for kind in STYLE_WORLDS {
            let world = generate_world(kind, 1);
            let plan = render_plan(&world, &st)?;
            let split = if HELD_OUT_STYLES.contains(&name) || HELD_OUT_WORLDS.contains(&kind) {
                Split::HeldOut
            } else {
                Split::Train
            };
            add(format!("{name}/{kind}"), &world, &plan, split);
            if st.colour_layers {
                add(
                    format!("{name}/{kind} ({AUTO})"),
                    &world,
                    &auto_layers(&plan),
                    split,
                );
            }
        }
    }
    Ok(rows)
}

fn describe(row: &WallRow) -> String {
    match row.score {
        Some(s) => format!(
            "{} {}x{} -> {}x{} ({}): precision {:.3} recall {:.3} F1 {:.3}",
            row.drawing,
            row.drawing_px.0,
            row.drawing_px.1,
            row.mask_px.0,
            row.mask_px.1,
            row.split,
            s.precision,
            s.recall,
            s.f1
        ),
        None => format!("{} ({}): no wall found", row.drawing, row.split),
    }
}

/// The rows as CSV (`drawing,width,height,mask_width,mask_height,split,precision,recall,f1`;
/// empty scores when no wall was found).
pub fn csv(rows: &[WallRow]) -> String {
    let mut out =
        String::from("drawing,width,height,mask_width,mask_height,split,precision,recall,f1\n");
    for r in rows {
        let (p, rc, f) = r
            .score
            .map_or((String::new(), String::new(), String::new()), |s| {
                (
                    format!("{:.4}", s.precision),
                    format!("{:.4}", s.recall),
                    format!("{:.4}", s.f1),
                )
            });
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{p},{rc},{f}",
            r.drawing, r.drawing_px.0, r.drawing_px.1, r.mask_px.0, r.mask_px.1, r.split
        );
    }
    out
}

/// How a row's drawing was read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Variant {
    /// The defaults.
    Default,
    /// `floorplan.wall_colours` named.
    Given,
    /// `floorplan.wall_colours: auto`.
    Auto,
}

fn variant_of(drawing: &str) -> Variant {
    if drawing.contains(AUTO) {
        Variant::Auto
    } else if drawing.contains("wall_colours") {
        Variant::Given
    } else {
        Variant::Default
    }
}

fn f1_of(r: &WallRow) -> f64 {
    r.score.map_or(0.0, |s| s.f1)
}

/// The page: a summary per split (minimum and mean F1), then every row.
pub fn markdown(rows: &[WallRow]) -> String {
    let mut out = String::from("# Suite walls: the drawing's wall mask against the true walls\n\n");
    let _ = writeln!(
        out,
        "Wall pixel precision (mask pixels within {TOLERANCE_PX} px of a true wall) and recall \
         (true wall outline pixels within {TOLERANCE_PX} px of the mask), on the mask's own \
         raster (long side <= 1024 px, what the matcher and the belief read). Real floors: walls \
         from `fp.json`, the drawing given at full size and reduced; simulated styles: walls \
         from the simulator's blocks. A drawing with no wall found scores F1 0.\n"
    );
    out.push_str("| split | drawings | min F1 | mean F1 | worst |\n|---|---|---|---|---|\n");
    for split in [Split::Train, Split::HeldOut] {
        for (what, real, variant) in [
            ("real floors", true, Variant::Default),
            ("real floors, wall_colours given", true, Variant::Given),
            ("real floors, wall_colours auto", true, Variant::Auto),
            ("simulated styles", false, Variant::Default),
            ("simulated styles, wall_colours auto", false, Variant::Auto),
        ] {
            let side: Vec<&WallRow> = rows
                .iter()
                .filter(|r| {
                    r.split == split
                        && r.drawing.starts_with("mlstructfp") == real
                        && variant_of(&r.drawing) == variant
                })
                .collect();
            if side.is_empty() {
                continue;
            }
            let worst = side
                .iter()
                .min_by(|a, b| f1_of(a).total_cmp(&f1_of(b)))
                .map(|r| format!("{} at {} px", r.drawing, r.drawing_px.0.max(r.drawing_px.1)))
                .unwrap_or_default();
            let min = side.iter().map(|r| f1_of(r)).fold(f64::INFINITY, f64::min);
            let mean = side.iter().map(|r| f1_of(r)).sum::<f64>() / side.len() as f64;
            let _ = writeln!(
                out,
                "| {split} {what} | {} | {min:.3} | {mean:.3} | {worst} |",
                side.len()
            );
        }
    }
    out.push_str("\n| drawing | split | drawing px | mask px | precision | recall | F1 |\n|---|---|---|---|---|---|---|\n");
    for r in rows {
        let cells = r
            .score
            .map_or("- | - | 0 (no wall found)".to_string(), |s| {
                format!("{:.3} | {:.3} | {:.3}", s.precision, s.recall, s.f1)
            });
        let _ = writeln!(
            out,
            "| {} | {} | {} x {} | {} x {} | {cells} |",
            r.drawing, r.split, r.drawing_px.0, r.drawing_px.1, r.mask_px.0, r.mask_px.1
        );
    }
    out
}

/// Runs the benchmark into `out/walls.md` and `out/walls_scenes.csv`; returns their paths.
pub fn run_walls_suite(
    data_dir: &Path,
    out: &Path,
    progress: impl FnMut(&str),
) -> Result<(PathBuf, PathBuf), SuiteError> {
    let rows = wall_rows(data_dir, progress)?;
    let md = out.join("walls.md");
    let scenes = out.join("walls_scenes.csv");
    for (path, text) in [(&md, markdown(&rows)), (&scenes, csv(&rows))] {
        std::fs::write(path, text).map_err(|source| SuiteError::Io {
            path: path.clone(),
            source,
        })?;
    }
    Ok((md, scenes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plain_drawing_of_rooms_scores_its_walls_and_another_buildings_walls_do_not() {
        let world = generate_world(WorldKind::Rooms, 1);
        let plan = render_plan(&world, &style("plain").unwrap()).unwrap();
        let (score, _) = score_plan(&world, &plan);
        let s = score.unwrap();
        assert!(s.f1 > 0.9, "{s:?}");
        let other = generate_world(WorldKind::Church, 2);
        let (score, _) = score_plan(&other, &plan);
        assert!(score.unwrap().f1 < 0.5);
    }
}
