//! SVG floorplans (`floorplan.path` ending in `.svg`): the paths, lines, polylines, rects,
//! circles and ellipses on the wall layers (`floorplan.wall_layers`: the ids of the groups
//! or elements that hold walls, compared without case; every element when empty), drawn
//! [`crate::vector::LINE_WIDTH_PX`] wide, or as wide as their stroke where that is wider (a wall
//! drawn as one thick stroke keeps its thickness, up to [`MAX_STROKE_PX`]), black on white.
//! Text and images are not drawn (usvg is built without fonts); [`VectorPlan::skipped`] counts
//! them, with the shapes outside the wall layers and the invisible ones.
//!
//! One SVG user unit is `floorplan.resolution` metres: the drawing is rasterised at
//! [`DEFAULT_RESOLUTION_M_PER_PX`] then, and at one pixel per user unit when the resolution is
//! 0 (unknown). The raster's bottom-left corner is the SVG canvas's bottom-left corner
//! (`floorplan.origin` places it in the map frame, as for an image).

use crate::vector::{
    DEFAULT_RESOLUTION_M_PER_PX, LINE_WIDTH_PX, VectorOptions, VectorPlan, draw_segment,
    draw_wide_segment, skipped_suffix,
};
use fpl_core::floorplan::{FloorplanFile, MAX_SIDE_PX};
use image::{Rgb, RgbImage};
use std::collections::BTreeMap;
use std::path::Path;
use usvg::tiny_skia_path::{PathSegment, Point};

/// Largest SVG file read, bytes.
pub const MAX_SVG_BYTES: u64 = 64 << 20;

/// Curves are drawn as chords of at most this many pixels.
const CURVE_STEP_PX: f64 = 2.0;

/// Strokes wider than this many pixels are drawn this wide (no wall is metres thick; a bad
/// width cannot make one shape cost the whole raster per segment).
pub const MAX_STROKE_PX: f64 = 64.0;

/// Loads the SVG file at `path` and rasterises its wall layers.
pub fn load_svg(path: &Path, options: &VectorOptions) -> Result<VectorPlan, String> {
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err("not a regular file".into());
    }
    if meta.len() > MAX_SVG_BYTES {
        return Err(format!(
            "{} bytes: over the {MAX_SVG_BYTES}-byte limit for an SVG drawing",
            meta.len()
        ));
    }
    let data = std::fs::read(path).map_err(|e| e.to_string())?;
    let tree = usvg::Tree::from_data(&data, &usvg::Options::default())
        .map_err(|e| format!("not an SVG file: {e}"))?;
    let resolution = options.resolution_m_per_px;
    if !(resolution.is_finite() && resolution >= 0.0) {
        return Err(format!("resolution {resolution} must be finite and >= 0"));
    }
    // Pixels per user unit.
    let scale = if resolution > 0.0 {
        resolution / DEFAULT_RESOLUTION_M_PER_PX
    } else {
        1.0
    };
    let size = tree.size();
    let (w, h) = (
        (f64::from(size.width()) * scale).ceil(),
        (f64::from(size.height()) * scale).ceil(),
    );
    if !(w >= 1.0 && h >= 1.0 && w <= f64::from(MAX_SIDE_PX) && h <= f64::from(MAX_SIDE_PX)) {
        return Err(format!(
            "the canvas is {} x {} user units: {w} x {h} px at {scale} px per unit, outside \
             1..{MAX_SIDE_PX} px (check floorplan.resolution: metres per SVG user unit)",
            size.width(),
            size.height()
        ));
    }
    let wanted: Vec<String> = options
        .wall_layers
        .iter()
        .map(|l| l.to_ascii_lowercase())
        .collect();
    let mut walk = Walk {
        wanted: &wanted,
        scale,
        segments: Vec::new(),
        drawn: BTreeMap::new(),
        skipped: BTreeMap::new(),
        ids: BTreeMap::new(),
    };
    walk.group(
        tree.root(),
        wanted.is_empty().then(|| "(all)".to_string()),
        "",
    );
    // usvg drops text when built without fonts: count it from the document itself.
    let texts = std::str::from_utf8(&data)
        .ok()
        .and_then(|t| usvg::roxmltree::Document::parse(t).ok())
        .map_or(0, |doc| {
            doc.descendants()
                .filter(|n| n.tag_name().name() == "text")
                .count()
        });
    if texts > 0 {
        *walk.skipped.entry("text".into()).or_insert(0) += texts;
    }
    if walk.segments.is_empty() {
        let ids: Vec<String> = walk.ids.iter().map(|(l, n)| format!("{l} ({n})")).collect();
        return Err(if wanted.is_empty() {
            "no path, line or shape to draw".to_string()
        } else {
            format!(
                "nothing to draw on floorplan.wall_layers {:?}; the file's group ids (shapes): {}",
                options.wall_layers,
                if ids.is_empty() {
                    "none".to_string()
                } else {
                    ids.join(", ")
                }
            )
        });
    }
    let mut image = RgbImage::from_pixel(w as u32, h as u32, Rgb([255, 255, 255]));
    for &(a, b, width) in &walk.segments {
        if width > f64::from(LINE_WIDTH_PX) {
            draw_wide_segment(&mut image, a, b, width);
        } else {
            draw_segment(&mut image, a, b);
        }
    }
    let summary: Vec<String> = walk
        .drawn
        .iter()
        .map(|(l, n)| format!("{l}: {n}"))
        .collect();
    let left_out = skipped_suffix(&walk.skipped);
    Ok(VectorPlan {
        file: FloorplanFile {
            image,
            resolution_m_per_px: (resolution > 0.0).then_some(DEFAULT_RESOLUTION_M_PER_PX),
            origin: None,
            source: format!(
                "{} (SVG; drawn per layer: {}{left_out})",
                path.display(),
                summary.join(", ")
            ),
        },
        drawn: walk.drawn,
        skipped: walk.skipped,
    })
}

/// The tree walk: which shapes are walls, and their segments in pixels.
struct Walk<'a> {
    wanted: &'a [String],
    scale: f64,
    /// Segments in pixels, each with the width it is drawn.
    segments: Vec<([f64; 2], [f64; 2], f64)>,
    /// Shapes drawn, per layer.
    drawn: BTreeMap<String, usize>,
    /// Shapes and nodes not drawn, per reason.
    skipped: BTreeMap<String, usize>,
    /// Shapes under each group id (for the error that lists them).
    ids: BTreeMap<String, usize>,
}

impl Walk<'_> {
    fn matches(&self, id: &str) -> bool {
        !id.is_empty() && self.wanted.contains(&id.to_ascii_lowercase())
    }

    fn skip(&mut self, why: String) {
        *self.skipped.entry(why).or_insert(0) += 1;
    }

    /// The nodes of `group`; `layer` is the wall layer an ancestor belongs to, `nearest` the
    /// closest ancestor's id (what a shape outside the wall layers is counted under).
    fn group(&mut self, group: &usvg::Group, layer: Option<String>, nearest: &str) {
        let layer = if self.matches(group.id()) {
            Some(group.id().to_string())
        } else {
            layer
        };
        let nearest = if group.id().is_empty() {
            nearest
        } else {
            group.id()
        };
        for node in group.children() {
            match node {
                usvg::Node::Group(g) => {
                    self.count(g.id(), g);
                    self.group(g, layer.clone(), nearest);
                }
                usvg::Node::Path(p) => {
                    let own = self.matches(p.id()).then(|| p.id().to_string());
                    match own.or_else(|| layer.clone()) {
                        Some(l) if p.is_visible() => {
                            self.path(p, self.stroke_px(p));
                            *self.drawn.entry(l).or_insert(0) += 1;
                        }
                        Some(_) => self.skip("invisible shape".into()),
                        None if nearest.is_empty() => self.skip("layer (none)".into()),
                        None => self.skip(format!("layer {nearest}")),
                    }
                }
                // Text is counted from the document (usvg drops it without fonts).
                usvg::Node::Text(_) => {}
                usvg::Node::Image(_) => self.skip("image".into()),
            }
        }
    }

    /// The width `path` is drawn, pixels: its stroke's, transformed, when wider than a line
    /// (at most [`MAX_STROKE_PX`]); a line's otherwise (a filled shape is drawn as its
    /// outline).
    fn stroke_px(&self, path: &usvg::Path) -> f64 {
        let line = f64::from(LINE_WIDTH_PX);
        let Some(stroke) = path.stroke() else {
            return line;
        };
        let t = path.abs_transform();
        // A length's mean stretch under the transform.
        let stretch = f64::from((t.sx * t.sy - t.kx * t.ky).abs()).sqrt();
        let w = f64::from(stroke.width().get()) * stretch * self.scale;
        if w.is_finite() {
            w.clamp(line, MAX_STROKE_PX)
        } else {
            line
        }
    }

    fn count(&mut self, id: &str, g: &usvg::Group) {
        if !id.is_empty() {
            let shapes = g
                .children()
                .iter()
                .filter(|n| matches!(n, usvg::Node::Path(_)))
                .count();
            *self.ids.entry(id.to_string()).or_insert(0) += shapes;
        }
    }

    /// The segments of one path, in canvas pixels (its transforms applied), each to be drawn
    /// `width_px` wide.
    fn path(&mut self, path: &usvg::Path, width_px: f64) {
        let t = path.abs_transform();
        let s = self.scale;
        let px = |p: Point| {
            let mut q = p;
            t.map_point(&mut q);
            [f64::from(q.x) * s, f64::from(q.y) * s]
        };
        let (mut start, mut at) = ([0.0; 2], [0.0; 2]);
        for seg in path.data().segments() {
            match seg {
                PathSegment::MoveTo(p) => {
                    at = px(p);
                    start = at;
                }
                PathSegment::LineTo(p) => {
                    let to = px(p);
                    self.segments.push((at, to, width_px));
                    at = to;
                }
                PathSegment::QuadTo(c, p) => {
                    let (c, to) = (px(c), px(p));
                    at = self.curve(at, |u| quad(at, c, to, u), chord(&[at, c, to]), width_px);
                }
                PathSegment::CubicTo(c1, c2, p) => {
                    let (c1, c2, to) = (px(c1), px(c2), px(p));
                    at = self.curve(
                        at,
                        |u| cubic(at, c1, c2, to, u),
                        chord(&[at, c1, c2, to]),
                        width_px,
                    );
                }
                PathSegment::Close => {
                    self.segments.push((at, start, width_px));
                    at = start;
                }
            }
        }
    }

    /// A curve from `from` as chords no longer than [`CURVE_STEP_PX`]; its end point.
    fn curve(
        &mut self,
        from: [f64; 2],
        point: impl Fn(f64) -> [f64; 2],
        length: f64,
        width_px: f64,
    ) -> [f64; 2] {
        let n = ((length / CURVE_STEP_PX).ceil() as usize).clamp(1, 256);
        let mut prev = from;
        for k in 1..=n {
            let next = point(k as f64 / n as f64);
            self.segments.push((prev, next, width_px));
            prev = next;
        }
        prev
    }
}

/// Length of the control polygon (an upper bound of the curve's).
fn chord(points: &[[f64; 2]]) -> f64 {
    points
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}

fn quad(a: [f64; 2], c: [f64; 2], b: [f64; 2], u: f64) -> [f64; 2] {
    let v = 1.0 - u;
    [
        v * v * a[0] + 2.0 * v * u * c[0] + u * u * b[0],
        v * v * a[1] + 2.0 * v * u * c[1] + u * u * b[1],
    ]
}

fn cubic(a: [f64; 2], c1: [f64; 2], c2: [f64; 2], b: [f64; 2], u: f64) -> [f64; 2] {
    let v = 1.0 - u;
    let (w0, w1, w2, w3) = (v * v * v, 3.0 * v * v * u, 3.0 * v * u * u, u * u * u);
    [
        w0 * a[0] + w1 * c1[0] + w2 * c2[0] + w3 * b[0],
        w0 * a[1] + w1 * c1[1] + w2 * c2[1] + w3 * b[1],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, text: &str) -> std::path::PathBuf {
        let p = dir.join("plan.svg");
        std::fs::write(&p, text).unwrap();
        p
    }

    const PLAN: &str = r#"<svg xmlns="http://www.w3.org/2000/svg" width="200" height="100">
  <g id="Walls" transform="translate(10, 5)">
    <rect x="0" y="0" width="100" height="60" fill="none" stroke="black"/>
    <line x1="50" y1="0" x2="50" y2="60" stroke="black"/>
  </g>
  <g id="furniture"><circle cx="150" cy="50" r="10" stroke="black" fill="none"/></g>
  <text x="5" y="95">Room 1</text>
</svg>"#;

    fn black(img: &RgbImage, x: u32, y: u32) -> bool {
        img.get_pixel(x, y).0 == [0, 0, 0]
    }

    #[test]
    fn the_wall_layer_is_drawn_with_its_transform_and_the_rest_is_left_out() {
        let dir = tempfile::tempdir().unwrap();
        let path = write(dir.path(), PLAN);
        let walls = VectorOptions::from_params(0.0, "walls");
        let plan = load_svg(&path, &walls).unwrap();
        let img = &plan.file.image;
        assert_eq!(img.dimensions(), (200, 100));
        assert_eq!(plan.file.resolution_m_per_px, None);
        assert_eq!(plan.drawn.get("Walls"), Some(&2));
        // The rect's corners (10, 5) and (110, 65), the line at x = 60.
        assert!(black(img, 10, 30) && black(img, 110, 30) && black(img, 60, 30));
        assert!(black(img, 40, 5) && black(img, 40, 65));
        assert!(!black(img, 30, 30), "inside the room");
        assert!(!black(img, 140, 50), "the furniture layer");
        assert_eq!(
            plan.skipped.get("layer furniture"),
            Some(&1),
            "{:?}",
            plan.skipped
        );
        assert_eq!(plan.skipped.get("text"), Some(&1), "{:?}", plan.skipped);
        assert!(
            plan.file.source.contains("not drawn: 1 on layer furniture"),
            "{}",
            plan.file.source
        );
        // Every layer: the circle too.
        let all = load_svg(&path, &VectorOptions::default()).unwrap();
        assert!(black(&all.file.image, 140, 50) || black(&all.file.image, 139, 50));
    }

    #[test]
    fn a_wall_drawn_as_a_thick_stroke_keeps_its_thickness() {
        let dir = tempfile::tempdir().unwrap();
        // A wall 12 units thick, scaled by 0.5 (6 px), and a hairline partition.
        let path = write(
            dir.path(),
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="200" height="100">
  <g id="walls">
    <line x1="20" y1="100" x2="180" y2="100" stroke="black" stroke-width="12" transform="scale(0.5)"/>
    <line x1="50" y1="60" x2="50" y2="90" stroke="black" stroke-width="0.3"/>
    <line x1="150" y1="50" x2="190" y2="50" stroke="black" stroke-width="1e9"/>
  </g>
</svg>"#,
        );
        let plan = load_svg(&path, &VectorOptions::from_params(0.0, "walls")).unwrap();
        let img = &plan.file.image;
        let column = |x: u32| (0..100).filter(|&y| black(img, x, y)).collect::<Vec<_>>();
        // Rows 47..53 are within 3 px of y = 50; a round cap reaches x = 7.
        assert_eq!(column(40), (47..53).collect::<Vec<_>>());
        assert!(black(img, 8, 50) && !black(img, 5, 50));
        // The hairline is drawn as a line is.
        let hair = (0..110).filter(|&x| black(img, x, 75)).count();
        assert_eq!(hair as u32, LINE_WIDTH_PX);
        // An absurd width is held to the limit.
        let wide = column(170).len() as f64;
        assert!((50.0..=MAX_STROKE_PX + 1.0).contains(&wide), "{wide}");
    }

    #[test]
    fn a_known_resolution_rasterises_at_five_centimetres() {
        let dir = tempfile::tempdir().unwrap();
        let path = write(dir.path(), PLAN);
        // One user unit = 0.1 m: 200 x 100 units = 20 x 10 m = 400 x 200 px.
        let plan = load_svg(&path, &VectorOptions::from_params(0.1, "walls")).unwrap();
        assert_eq!(plan.file.image.dimensions(), (400, 200));
        assert_eq!(plan.file.resolution_m_per_px, Some(0.05));
        assert!(black(&plan.file.image, 120, 60));
    }

    #[test]
    fn bad_files_and_layers_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let path = write(dir.path(), PLAN);
        let err = load_svg(&path, &VectorOptions::from_params(0.0, "nope")).unwrap_err();
        assert!(
            err.contains("Walls (2)") && err.contains("furniture (1)"),
            "{err}"
        );
        let bad = write(dir.path(), "<svg><g");
        assert!(
            load_svg(&bad, &VectorOptions::default())
                .unwrap_err()
                .contains("not an SVG")
        );
        let huge = write(
            dir.path(),
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="100000" height="10"><line x1="0" y1="0" x2="5" y2="5" stroke="black"/></svg>"#,
        );
        let err = load_svg(&huge, &VectorOptions::default()).unwrap_err();
        assert!(err.contains("floorplan.resolution"), "{err}");
        assert!(load_svg(dir.path(), &VectorOptions::default()).is_err());
    }
}
