//! Vector floorplans (`floorplan.path` ending in `.dxf`): the entities on the wall layers
//! (`floorplan.wall_layers`, every layer when empty) rasterised at `floorplan.resolution`
//! (black on white, [`LINE_WIDTH_PX`] wide), placed in the map frame by the drawing's own
//! coordinates: DXF x / y (in the file's `$INSUNITS`, metres when unitless) are map x / y, so
//! the raster's origin is the drawing's lower-left corner less [`MARGIN_M`].
//!
//! Drawn: LINE, LWPOLYLINE and POLYLINE (straight segments, and arcs where a vertex has a bulge),
//! ARC, CIRCLE, ELLIPSE (and its arcs), SPLINE (the NURBS curve its knots, control points and weights define), SOLID and
//! TRACE outlines, and block references (INSERT: the block's entities placed by the insert's
//! point, scales, rotation and column / row array, nested up to [`MAX_BLOCK_DEPTH`] deep; an
//! entity on layer `0` inside a block takes the layer of the insert, as in CAD programs). Not
//! drawn: text, hatches and dimensions; [`VectorPlan::skipped`] counts them.

use crate::hatch::{Hatch, read_hatches};
use fpl_core::floorplan::{FloorplanFile, MAX_SIDE_PX};
use image::{Rgb, RgbImage};
use std::collections::BTreeMap;
use std::path::Path;

/// Width of a drawn line, pixels (two, so a wall line survives the matcher's area averaging
/// at any resolution).
pub const LINE_WIDTH_PX: u32 = 2;

/// Empty margin around the drawing's extent, metres.
pub const MARGIN_M: f64 = 1.0;

/// Raster resolution when `floorplan.resolution` is 0 (unknown), metres per pixel.
pub const DEFAULT_RESOLUTION_M_PER_PX: f64 = 0.05;

/// Chord error allowed when arcs and circles are drawn as segments, pixels.
const ARC_TOLERANCE_PX: f64 = 0.25;

/// Block references inside blocks are followed this deep (a block that inserts itself stops
/// here).
pub const MAX_BLOCK_DEPTH: usize = 16;

/// Segments one file may produce (a block array of arrays cannot exhaust memory).
pub const MAX_SEGMENTS: usize = 20_000_000;

/// Block placements one file may make (INSERT arrays and nesting multiply them).
pub const MAX_PLACEMENTS: usize = 1_000_000;

/// Points a spline is drawn with per knot span.
const SPLINE_SAMPLES_PER_SPAN: usize = 16;

/// How a vector drawing becomes a raster.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VectorOptions {
    /// Metres per pixel; 0 = [`DEFAULT_RESOLUTION_M_PER_PX`].
    pub resolution_m_per_px: f64,
    /// Layers that hold walls (compared without case); empty = every layer.
    pub wall_layers: Vec<String>,
}

impl VectorOptions {
    /// Options from `floorplan.resolution` and `floorplan.wall_layers` (comma separated).
    pub fn from_params(resolution_m_per_px: f64, wall_layers: &str) -> Self {
        Self {
            resolution_m_per_px,
            wall_layers: wall_layers
                .split(',')
                .map(str::trim)
                .filter(|s| !s.is_empty())
                .map(str::to_string)
                .collect(),
        }
    }
}

/// A rasterised vector drawing and what was drawn of it.
#[derive(Debug, Clone, PartialEq)]
pub struct VectorPlan {
    /// The floorplan, with the resolution and origin its coordinates give.
    pub file: FloorplanFile,
    /// Entities drawn, per layer.
    pub drawn: BTreeMap<String, usize>,
    /// Entities not drawn (other layers, or kinds that are not drawn), per kind.
    pub skipped: BTreeMap<String, usize>,
}

impl VectorPlan {
    /// What was left out, most first: `"not drawn: 12 TEXT, 3 HATCH, 40 on layer FURNITURE"`;
    /// empty when every entity was drawn.
    pub fn skipped_summary(&self) -> String {
        skipped_summary(&self.skipped)
    }
}

/// [`VectorPlan::skipped_summary`] of a count per reason.
pub fn skipped_summary(skipped: &BTreeMap<String, usize>) -> String {
    if skipped.is_empty() {
        return String::new();
    }
    let mut items: Vec<(&String, &usize)> = skipped.iter().collect();
    items.sort_by(|a, b| b.1.cmp(a.1).then(a.0.cmp(b.0)));
    let listed: Vec<String> = items
        .iter()
        .map(|(why, n)| match why.strip_prefix("layer ") {
            Some(layer) => format!("{n} on layer {layer}"),
            None => format!("{n} {why}"),
        })
        .collect();
    format!("not drawn: {}", listed.join(", "))
}

/// `"; not drawn: ..."` for a raster's source line (empty when everything was drawn).
pub(crate) fn skipped_suffix(skipped: &BTreeMap<String, usize>) -> String {
    match skipped_summary(skipped) {
        s if s.is_empty() => s,
        s => format!("; {s}"),
    }
}

/// A segment in metres.
type Segment = ([f64; 2], [f64; 2]);

/// Metres per drawing unit of `$INSUNITS` (`None` for units a floor is never drawn in).
fn metres_per_unit(units: dxf::enums::Units) -> Option<f64> {
    use dxf::enums::Units;
    Some(match units {
        Units::Unitless | Units::Meters => 1.0,
        Units::Millimeters => 1e-3,
        Units::Centimeters => 1e-2,
        Units::Decimeters => 0.1,
        Units::Inches => 0.0254,
        Units::Feet => 0.3048,
        Units::USSurveyFeet => 1200.0 / 3937.0,
        Units::Yards => 0.9144,
        Units::USSurveyInch => 100.0 / 3937.0,
        _ => return None,
    })
}

/// Loads the DXF file at `path` and rasterises its wall layers.
pub fn load_dxf(path: &Path, options: &VectorOptions) -> Result<VectorPlan, String> {
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err("not a regular file".into());
    }
    let drawing = dxf::Drawing::load_file(path).map_err(|e| format!("not a DXF file: {e}"))?;
    let units = drawing.header.default_drawing_units;
    let scale = metres_per_unit(units)
        .ok_or_else(|| format!("$INSUNITS {units:?} is not a unit a floor is drawn in"))?;
    let wanted: Vec<String> = options
        .wall_layers
        .iter()
        .map(|l| l.to_ascii_lowercase())
        .collect();
    let mut segments: Vec<Segment> = Vec::new();
    let mut drawn = BTreeMap::new();
    let mut skipped = BTreeMap::new();
    let mut layers_seen = BTreeMap::new();
    let resolution = if options.resolution_m_per_px > 0.0 {
        options.resolution_m_per_px
    } else {
        DEFAULT_RESOLUTION_M_PER_PX
    };
    if !resolution.is_finite() {
        return Err(format!("resolution {resolution} must be finite"));
    }
    let arc_tol_m = ARC_TOLERANCE_PX * resolution;
    let blocks: BTreeMap<String, &dxf::Block> = drawing
        .blocks()
        .map(|b| (b.name.to_ascii_lowercase(), b))
        .collect();
    let mline_styles: BTreeMap<String, Vec<f64>> = drawing
        .objects()
        .filter_map(|o| match &o.specific {
            // dxf 0.6 leaves a read style's offsets in `__element_offsets` (its `elements` are
            // filled only for styles built in code).
            dxf::objects::ObjectType::MLineStyle(style) => {
                let offsets: Vec<f64> = if style.elements.is_empty() {
                    style.__element_offsets.clone()
                } else {
                    style.elements.iter().map(|e| e.offset).collect()
                };
                let usable = !offsets.is_empty() && offsets.iter().all(|o| o.is_finite());
                usable.then(|| (style.style_name.to_ascii_lowercase(), offsets))
            }
            _ => None,
        })
        .collect();
    // The dxf crate skips HATCH entities: they are read from the file's text.
    let text = std::fs::read(path).map_err(|e| e.to_string())?;
    let hatches = read_hatches(&String::from_utf8_lossy(&text));
    drop(text);
    for (layer, n) in &hatches.unreadable {
        *skipped
            .entry(format!(
                "HATCH with an unreadable boundary on layer {layer}"
            ))
            .or_insert(0) += n;
    }
    let mut walk = Walk {
        blocks: &blocks,
        mline_styles: &mline_styles,
        block_hatches: &hatches.blocks,
        wanted: &wanted,
        arc_tol_m,
        segments: &mut segments,
        drawn: &mut drawn,
        skipped: &mut skipped,
        placements: 0,
    };
    let top = Affine::scale(scale);
    for entity in drawing.entities() {
        let layer = entity.common.layer.clone();
        *layers_seen.entry(layer.clone()).or_insert(0usize) += 1;
        walk.entity(entity, &layer, &top, 0)?;
    }
    for h in &hatches.model {
        *layers_seen.entry(h.layer.clone()).or_insert(0usize) += 1;
        walk.hatch(h, &h.layer, &top)?;
    }
    segments.retain(|(a, b)| a.iter().chain(b).all(|v| v.is_finite()));
    if segments.is_empty() {
        let layers: Vec<String> = layers_seen
            .iter()
            .map(|(l, n)| format!("{l} ({n})"))
            .collect();
        return Err(if wanted.is_empty() {
            format!(
                "no line, polyline, arc or circle to draw (entities per layer: {})",
                layers.join(", ")
            )
        } else {
            format!(
                "nothing to draw on floorplan.wall_layers {:?}; the file's layers (entities): {}",
                options.wall_layers,
                layers.join(", ")
            )
        });
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for (a, b) in &segments {
        for p in [a, b] {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
    }
    let origin = [lo[0] - MARGIN_M, lo[1] - MARGIN_M];
    // Rounding noise of the division must not add a column (11.35 m / 0.05 m is 227 px).
    let side = |k: usize| ((hi[k] - lo[k] + 2.0 * MARGIN_M) / resolution - 1e-6).ceil();
    let (w, h) = (side(0), side(1));
    if !(w >= 1.0 && h >= 1.0 && w <= f64::from(MAX_SIDE_PX) && h <= f64::from(MAX_SIDE_PX)) {
        return Err(format!(
            "the drawing spans {:.1} x {:.1} m: at {resolution} m/px that is {w} x {h} px, over \
             the {MAX_SIDE_PX} px limit (raise floorplan.resolution, or check $INSUNITS: {units:?})",
            hi[0] - lo[0],
            hi[1] - lo[1],
        ));
    }
    let (w, h) = (w as u32, h as u32);
    let mut image = RgbImage::from_pixel(w, h, Rgb([255, 255, 255]));
    // Map (x, y) -> pixel (u, v): u = (x - ox) / r, v = h - (y - oy) / r (row 0 at the top).
    let to_px = |p: &[f64; 2]| {
        [
            (p[0] - origin[0]) / resolution,
            f64::from(h) - (p[1] - origin[1]) / resolution,
        ]
    };
    for (a, b) in &segments {
        draw_segment(&mut image, to_px(a), to_px(b));
    }
    let summary: Vec<String> = drawn.iter().map(|(l, n)| format!("{l}: {n}")).collect();
    let left_out = skipped_suffix(&skipped);
    Ok(VectorPlan {
        file: FloorplanFile {
            image,
            resolution_m_per_px: Some(resolution),
            origin: Some([origin[0], origin[1], 0.0]),
            source: format!(
                "{} (DXF, {units:?}; drawn per layer: {}{left_out})",
                path.display(),
                summary.join(", ")
            ),
        },
        drawn,
        skipped,
    })
}

/// A 2-D affine map `p -> m p + t` (drawing units to metres).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Affine {
    m: [[f64; 2]; 2],
    t: [f64; 2],
}

impl Affine {
    fn scale(s: f64) -> Self {
        Self {
            m: [[s, 0.0], [0.0, s]],
            t: [0.0, 0.0],
        }
    }

    fn apply(&self, p: [f64; 2]) -> [f64; 2] {
        [
            self.m[0][0] * p[0] + self.m[0][1] * p[1] + self.t[0],
            self.m[1][0] * p[0] + self.m[1][1] * p[1] + self.t[1],
        ]
    }

    /// `self` after `inner`: `p -> self(inner(p))`.
    fn then(&self, inner: &Affine) -> Self {
        let a = &self.m;
        let b = &inner.m;
        let m = [
            [
                a[0][0] * b[0][0] + a[0][1] * b[1][0],
                a[0][0] * b[0][1] + a[0][1] * b[1][1],
            ],
            [
                a[1][0] * b[0][0] + a[1][1] * b[1][0],
                a[1][0] * b[0][1] + a[1][1] * b[1][1],
            ],
        ];
        let t = self.apply(inner.t);
        Self { m, t }
    }

    /// The largest stretch of a unit length (the larger column norm, enough for tolerances).
    fn stretch(&self) -> f64 {
        let c0 = self.m[0][0].hypot(self.m[1][0]);
        let c1 = self.m[0][1].hypot(self.m[1][1]);
        c0.max(c1)
    }

    /// An INSERT's placement of its block's point `q`:
    /// `location + R(rotation) (S (q - base) + (column, row) spacing)`.
    fn insert(ins: &dxf::entities::Insert, base: &dxf::Point, column: i32, row: i32) -> Self {
        let (s, c) = ins.rotation.to_radians().sin_cos();
        let (sx, sy) = (ins.x_scale_factor, ins.y_scale_factor);
        let r = [[c, -s], [s, c]];
        let m = [[r[0][0] * sx, r[0][1] * sy], [r[1][0] * sx, r[1][1] * sy]];
        let off = [
            f64::from(column) * ins.column_spacing,
            f64::from(row) * ins.row_spacing,
        ];
        let inner = [-sx * base.x + off[0], -sy * base.y + off[1]];
        let t = [
            ins.location.x + r[0][0] * inner[0] + r[0][1] * inner[1],
            ins.location.y + r[1][0] * inner[0] + r[1][1] * inner[1],
        ];
        Self { m, t }
    }
}

/// What [`Walk::draw`] draws: an entity, or a hatch's boundary.
enum Shape<'e> {
    Entity(&'e dxf::entities::EntityType),
    Hatch(&'e [dxf::entities::EntityType]),
}

/// The walk over a drawing's entities, into the blocks they insert.
struct Walk<'a> {
    blocks: &'a BTreeMap<String, &'a dxf::Block>,
    /// Element offsets of each MLINESTYLE, by lowercase name.
    mline_styles: &'a BTreeMap<String, Vec<f64>>,
    /// The hatches inside each block, by lowercase block name.
    block_hatches: &'a BTreeMap<String, Vec<Hatch>>,
    wanted: &'a [String],
    arc_tol_m: f64,
    segments: &'a mut Vec<Segment>,
    drawn: &'a mut BTreeMap<String, usize>,
    skipped: &'a mut BTreeMap<String, usize>,
    placements: usize,
}

impl Walk<'_> {
    /// Counts one entity not drawn, under `why`.
    fn skip(&mut self, why: String) {
        *self.skipped.entry(why).or_insert(0) += 1;
    }

    /// Draws `entity` (whose layer, `0` resolved, is `layer`) through `to_m`.
    fn entity(
        &mut self,
        entity: &dxf::entities::Entity,
        layer: &str,
        to_m: &Affine,
        depth: usize,
    ) -> Result<(), String> {
        if let dxf::entities::EntityType::Insert(ins) = &entity.specific {
            return self.insert(ins, layer, to_m, depth);
        }
        self.draw(Shape::Entity(&entity.specific), layer, to_m)
    }

    /// Draws the boundary of `hatch` (on `layer`, `0` resolved) through `to_m`.
    fn hatch(&mut self, hatch: &Hatch, layer: &str, to_m: &Affine) -> Result<(), String> {
        self.draw(Shape::Hatch(&hatch.boundary), layer, to_m)
    }

    /// Draws one shape on `layer` through `to_m`, or counts why not.
    fn draw(&mut self, shape: Shape<'_>, layer: &str, to_m: &Affine) -> Result<(), String> {
        if !self.wanted.is_empty() && !self.wanted.contains(&layer.to_ascii_lowercase()) {
            self.skip(format!("layer {layer}"));
            return Ok(());
        }
        let stretch = to_m.stretch();
        if !(stretch.is_finite() && stretch > 0.0) {
            self.skip("degenerate INSERT scale".into());
            return Ok(());
        }
        let mut local = Vec::new();
        let tol = self.arc_tol_m / stretch;
        let drawn = match shape {
            Shape::Entity(dxf::entities::EntityType::MLine(ml)) => {
                let offsets = self
                    .mline_styles
                    .get(&ml.style_name.to_ascii_lowercase())
                    .filter(|o| !o.is_empty())
                    .map_or(STANDARD_MLINE_OFFSETS.as_slice(), Vec::as_slice);
                mline_segments(ml, offsets, &mut local);
                Ok(())
            }
            Shape::Entity(other) => entity_segments(other, 1.0, tol, &mut local),
            Shape::Hatch(boundary) => boundary
                .iter()
                .try_for_each(|e| entity_segments(e, 1.0, tol, &mut local))
                .map_err(|kind| format!("HATCH with a {kind} edge")),
        };
        if let Err(kind) = drawn {
            self.skip(kind);
            return Ok(());
        }
        if local.is_empty() {
            return Ok(());
        }
        if self.segments.len() + local.len() > MAX_SEGMENTS {
            return Err(format!(
                "the drawing expands to more than {MAX_SEGMENTS} segments (block arrays?)"
            ));
        }
        self.segments
            .extend(local.iter().map(|(a, b)| (to_m.apply(*a), to_m.apply(*b))));
        *self.drawn.entry(layer.to_string()).or_insert(0) += 1;
        Ok(())
    }

    /// The block an INSERT names, placed at every cell of its array.
    fn insert(
        &mut self,
        ins: &dxf::entities::Insert,
        layer: &str,
        to_m: &Affine,
        depth: usize,
    ) -> Result<(), String> {
        let Some(block) = self.blocks.get(&ins.name.to_ascii_lowercase()).copied() else {
            self.skip(format!("INSERT of missing block {}", ins.name));
            return Ok(());
        };
        if depth >= MAX_BLOCK_DEPTH {
            self.skip("INSERT nested too deep".into());
            return Ok(());
        }
        let (columns, rows) = (
            i32::from(ins.column_count.max(1)),
            i32::from(ins.row_count.max(1)),
        );
        for row in 0..rows {
            for column in 0..columns {
                self.placements += 1;
                if self.placements > MAX_PLACEMENTS {
                    return Err(format!(
                        "the drawing places blocks more than {MAX_PLACEMENTS} times (INSERT arrays \
                         or nesting)"
                    ));
                }
                let placed = to_m.then(&Affine::insert(ins, &block.base_point, column, row));
                // Layer 0 inside a block means "the layer of the insert".
                let of = |own: &'_ str| {
                    if own == "0" {
                        layer.to_string()
                    } else {
                        own.to_string()
                    }
                };
                for e in &block.entities {
                    self.entity(e, &of(&e.common.layer), &placed, depth + 1)?;
                }
                let hatches = self.block_hatches;
                for h in hatches
                    .get(&ins.name.to_ascii_lowercase())
                    .into_iter()
                    .flatten()
                {
                    self.hatch(h, &of(&h.layer), &placed)?;
                }
            }
        }
        Ok(())
    }
}

/// Element offsets of the STANDARD multiline style (AutoCAD's default): two lines one unit
/// apart, used when an MLINE names a style the file does not define.
const STANDARD_MLINE_OFFSETS: [f64; 2] = [0.5, -0.5];

/// Smallest sine between a multiline's segment and its miter: sharper corners are drawn as if
/// at this angle instead of running off to infinity.
const MIN_MITER_SINE: f64 = 0.2;

/// An MLINE's element lines (drawing units): each element of its style runs parallel to the
/// vertex chain, `offset * scale_factor` from the justification's reference line (the top
/// element for Top, the bottom one for Bottom, offset 0 for Middle), each vertex moved along
/// its miter by that distance over the sine between the miter and the segment.
fn mline_segments(ml: &dxf::entities::MLine, offsets: &[f64], out: &mut Vec<Segment>) {
    use dxf::enums::Justification;
    let reference = match ml.justification {
        Justification::Top => offsets.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        Justification::Bottom => offsets.iter().copied().fold(f64::INFINITY, f64::min),
        Justification::Middle => 0.0,
    };
    let n = ml.vertices.len();
    if n < 2 {
        return;
    }
    let unit = |x: f64, y: f64| {
        let len = x.hypot(y);
        (len > 0.0 && len.is_finite()).then(|| [x / len, y / len])
    };
    let closed = ml.flags & 2 != 0;
    for &offset in offsets {
        let d = (offset - reference) * ml.scale_factor;
        let points: Vec<[f64; 2]> = (0..n)
            .map(|k| {
                let v = &ml.vertices[k];
                let miter = ml.miter_directions.get(k).and_then(|m| unit(m.x, m.y));
                let along = ml.segment_directions.get(k).and_then(|s| unit(s.x, s.y));
                match (miter, along) {
                    (Some(m), Some(a)) => {
                        let sine = (a[0] * m[1] - a[1] * m[0]).abs().max(MIN_MITER_SINE);
                        [v.x + m[0] * d / sine, v.y + m[1] * d / sine]
                    }
                    _ => [v.x, v.y],
                }
            })
            .collect();
        for w in points.windows(2) {
            out.push((w[0], w[1]));
        }
        if closed {
            out.push((points[n - 1], points[0]));
        }
    }
}

/// The segments (metres) of one entity; `Err(kind)` for kinds that are not drawn.
fn entity_segments(
    entity: &dxf::entities::EntityType,
    scale: f64,
    arc_tol_m: f64,
    out: &mut Vec<Segment>,
) -> Result<(), String> {
    use dxf::entities::EntityType as E;
    let p = |x: f64, y: f64| [x * scale, y * scale];
    // SOLID and TRACE list their corners in Z order: 1, 2, 4, 3 goes round.
    let quad = |corners: [&dxf::Point; 4], out: &mut Vec<Segment>| {
        let [a, b, c, d] = corners.map(|c| (p(c.x, c.y), 0.0));
        bulged_chain(&[a, b, d, c], true, arc_tol_m, out);
    };
    match entity {
        E::Line(l) => out.push((p(l.p1.x, l.p1.y), p(l.p2.x, l.p2.y))),
        E::LwPolyline(l) => bulged_chain(
            &l.vertices
                .iter()
                .map(|v| (p(v.x, v.y), v.bulge))
                .collect::<Vec<_>>(),
            l.is_closed(),
            arc_tol_m,
            out,
        ),
        E::Polyline(l) => bulged_chain(
            &l.vertices()
                .map(|v| (p(v.location.x, v.location.y), v.bulge))
                .collect::<Vec<_>>(),
            l.is_closed(),
            arc_tol_m,
            out,
        ),
        E::Circle(c) => arc(
            p(c.center.x, c.center.y),
            c.radius * scale,
            0.0,
            360.0,
            arc_tol_m,
            out,
        ),
        E::Arc(a) => arc(
            p(a.center.x, a.center.y),
            a.radius * scale,
            a.start_angle,
            a.end_angle,
            arc_tol_m,
            out,
        ),
        E::Spline(sp) => spline(sp, scale, out),
        E::Ellipse(e) => ellipse(e, scale, arc_tol_m, out),
        E::Solid(s) => quad(
            [
                &s.first_corner,
                &s.second_corner,
                &s.third_corner,
                &s.fourth_corner,
            ],
            out,
        ),
        E::Trace(s) => quad(
            [
                &s.first_corner,
                &s.second_corner,
                &s.third_corner,
                &s.fourth_corner,
            ],
            out,
        ),
        other => {
            let kind = format!("{other:?}");
            // The DXF spelling of the kind: TEXT, MTEXT, ...
            let name = kind.split(['(', ' ', '{']).next().unwrap_or("entity");
            return Err(name.to_ascii_uppercase());
        }
    }
    Ok(())
}

/// An ELLIPSE (or an elliptical arc from its start to its end parameter, counter-clockwise about
/// its normal) as chords within `tol_m` of the curve.
fn ellipse(e: &dxf::entities::Ellipse, scale: f64, tol_m: f64, out: &mut Vec<Segment>) {
    let c = [e.center.x * scale, e.center.y * scale];
    let major = [e.major_axis.x * scale, e.major_axis.y * scale];
    let r = major[0].hypot(major[1]);
    let ratio = e.minor_axis_ratio;
    if !(r.is_finite() && r > 0.0 && ratio.is_finite() && ratio > 0.0) {
        return;
    }
    // The minor axis is the major one turned a quarter about the normal.
    let turn = if e.normal.z < 0.0 { -1.0 } else { 1.0 };
    let minor = [-turn * ratio * major[1], turn * ratio * major[0]];
    let (start, mut end) = (e.start_parameter, e.end_parameter);
    if !(start.is_finite() && end.is_finite()) {
        return;
    }
    while end <= start {
        end += std::f64::consts::TAU;
    }
    let sweep = (end - start).min(std::f64::consts::TAU);
    let step = 2.0 * (1.0 - (tol_m / r).min(1.0)).acos().max(1e-3);
    let n = ((sweep / step).ceil() as usize).clamp(4, 4096);
    let at = |k: usize| {
        let t = start + sweep * k as f64 / n as f64;
        let (s, co) = t.sin_cos();
        [
            c[0] + co * major[0] + s * minor[0],
            c[1] + co * major[1] + s * minor[1],
        ]
    };
    for k in 0..n {
        out.push((at(k), at(k + 1)));
    }
}

/// A SPLINE as chords: the NURBS curve of its degree, knots, control points and weights
/// (unit weights when none are given), sampled [`SPLINE_SAMPLES_PER_SPAN`] times per knot span;
/// a spline given only by fit points is drawn through them.
fn spline(sp: &dxf::entities::Spline, scale: f64, out: &mut Vec<Segment>) {
    let p = |pt: &dxf::Point| [pt.x * scale, pt.y * scale];
    let cps: Vec<[f64; 2]> = sp.control_points.iter().map(p).collect();
    let degree = usize::try_from(sp.degree_of_curve).unwrap_or(0);
    let knots = &sp.knot_values;
    let n = cps.len();
    if degree == 0 || n <= degree || knots.len() != n + degree + 1 {
        let fit: Vec<[f64; 2]> = sp.fit_points.iter().map(p).collect();
        out.extend(fit.windows(2).map(|w| (w[0], w[1])));
        return;
    }
    let weights: Vec<f64> = if sp.weight_values.len() == n {
        sp.weight_values.clone()
    } else {
        vec![1.0; n]
    };
    let (lo, hi) = (knots[degree], knots[n]);
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return;
    }
    let samples = (SPLINE_SAMPLES_PER_SPAN * (n - degree)).min(65_536);
    let mut last: Option<[f64; 2]> = None;
    for s in 0..=samples {
        let u = lo + (hi - lo) * s as f64 / samples as f64;
        if let Some(q) = de_boor(degree, knots, &cps, &weights, u) {
            if let Some(a) = last {
                out.push((a, q));
            }
            last = Some(q);
        }
    }
}

/// The point of a NURBS curve at `u` (de Boor on homogeneous coordinates).
fn de_boor(
    degree: usize,
    knots: &[f64],
    cps: &[[f64; 2]],
    weights: &[f64],
    u: f64,
) -> Option<[f64; 2]> {
    let n = cps.len();
    // The span k with knots[k] <= u < knots[k + 1], the last one for u at the end.
    let k = (degree..n)
        .rev()
        .find(|&k| knots[k] <= u && (u < knots[k + 1] || k == n - 1))?;
    let mut d: Vec<[f64; 3]> = (0..=degree)
        .map(|j| {
            let i = k + j - degree;
            let w = weights[i];
            [cps[i][0] * w, cps[i][1] * w, w]
        })
        .collect();
    for r in 1..=degree {
        for j in (r..=degree).rev() {
            let i = k + j - degree;
            let den = knots[i + degree + 1 - r] - knots[i];
            let a = if den.abs() > 0.0 {
                (u - knots[i]) / den
            } else {
                0.0
            };
            let prev = d[j - 1];
            for (v, p) in d[j].iter_mut().zip(prev) {
                *v = (1.0 - a) * p + a * *v;
            }
        }
    }
    let [x, y, w] = d[degree];
    (w.abs() > 0.0 && w.is_finite()).then(|| [x / w, y / w])
}

/// A polyline whose vertices carry DXF bulges: the segment from a vertex to the next is
/// straight for bulge 0, else an arc whose included angle is `4 atan(bulge)`, counter-clockwise
/// for a positive bulge.
fn bulged_chain(vertices: &[([f64; 2], f64)], closed: bool, tol_m: f64, out: &mut Vec<Segment>) {
    let n = vertices.len();
    let edges = if closed && n > 2 {
        n
    } else {
        n.saturating_sub(1)
    };
    for k in 0..edges {
        let (a, bulge) = vertices[k];
        let (b, _) = vertices[(k + 1) % n];
        bulge_segment(a, b, bulge, tol_m, out);
    }
}

/// One polyline segment from `a` to `b` with `bulge`.
fn bulge_segment(a: [f64; 2], b: [f64; 2], bulge: f64, tol_m: f64, out: &mut Vec<Segment>) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let d = dx.hypot(dy);
    if !(bulge.is_finite() && bulge.abs() > 1e-9 && d > 0.0) {
        out.push((a, b));
        return;
    }
    // The centre lies on the chord's perpendicular bisector, (d / 2)(1 - b^2) / (2 b) to the
    // left of the direction a -> b.
    let offset = 0.5 * d * (1.0 - bulge * bulge) / (2.0 * bulge);
    let (nx, ny) = (-dy / d, dx / d);
    let c = [
        0.5 * (a[0] + b[0]) + offset * nx,
        0.5 * (a[1] + b[1]) + offset * ny,
    ];
    let r = (a[0] - c[0]).hypot(a[1] - c[1]);
    let angle = |p: [f64; 2]| (p[1] - c[1]).atan2(p[0] - c[0]).to_degrees();
    let (from, to) = if bulge > 0.0 { (a, b) } else { (b, a) };
    arc(c, r, angle(from), angle(to), tol_m, out);
}

/// An arc (degrees, counter-clockwise from `start` to `end`) as chords within `tol_m`.
fn arc(c: [f64; 2], r: f64, start: f64, end: f64, tol_m: f64, out: &mut Vec<Segment>) {
    if !(r.is_finite() && r > 0.0) {
        return;
    }
    let mut sweep = (end - start).rem_euclid(360.0);
    if sweep == 0.0 {
        sweep = 360.0;
    }
    let step = 2.0 * (1.0 - (tol_m / r).min(1.0)).acos().max(1e-3);
    let n = ((sweep.to_radians() / step).ceil() as usize).clamp(4, 4096);
    let at = |k: usize| {
        let a = (start + sweep * k as f64 / n as f64).to_radians();
        [c[0] + r * a.cos(), c[1] + r * a.sin()]
    };
    for k in 0..n {
        out.push((at(k), at(k + 1)));
    }
}

/// Draws a [`LINE_WIDTH_PX`]-wide black segment between pixel positions.
pub(crate) fn draw_segment(img: &mut RgbImage, a: [f64; 2], b: [f64; 2]) {
    let (w, h) = (i64::from(img.width()), i64::from(img.height()));
    let len = ((b[0] - a[0]).hypot(b[1] - a[1])).ceil().max(1.0);
    let n = (2.0 * len) as usize;
    let half = f64::from(LINE_WIDTH_PX) / 2.0;
    for k in 0..=n {
        let t = k as f64 / n as f64;
        let (x, y) = (a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t);
        let (x0, y0) = ((x - half).round() as i64, (y - half).round() as i64);
        for dy in 0..i64::from(LINE_WIDTH_PX) {
            for dx in 0..i64::from(LINE_WIDTH_PX) {
                let (u, v) = (x0 + dx, y0 + dy);
                if u >= 0 && v >= 0 && u < w && v < h {
                    img.put_pixel(u as u32, v as u32, Rgb([0, 0, 0]));
                }
            }
        }
    }
}

/// Draws the segment `a`-`b` (pixels) `width` pixels wide: every pixel whose centre is
/// within `width / 2` of it, round caps included.
pub(crate) fn draw_wide_segment(img: &mut RgbImage, a: [f64; 2], b: [f64; 2], width: f64) {
    let (w, h) = (f64::from(img.width()), f64::from(img.height()));
    let r = width / 2.0;
    let lo = |k: usize, n: f64| (a[k].min(b[k]) - r).floor().clamp(0.0, n) as u32;
    let hi = |k: usize, n: f64| (a[k].max(b[k]) + r).ceil().clamp(0.0, n) as u32;
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    for v in lo(1, h)..hi(1, h) {
        for u in lo(0, w)..hi(0, w) {
            let p = [f64::from(u) + 0.5 - a[0], f64::from(v) + 0.5 - a[1]];
            let t = if len2 > 0.0 {
                ((p[0] * d[0] + p[1] * d[1]) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (ex, ey) = (p[0] - t * d[0], p[1] - t * d[1]);
            if ex * ex + ey * ey <= r * r {
                img.put_pixel(u, v, Rgb([0, 0, 0]));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dxf::LwPolylineVertex;

    /// An MLINE from (0, 0) to (10, 0) to (10, 5), style offsets `offsets`, as a writer stores
    /// it: per vertex the direction of its segment and the miter (the bisector at the corner).
    fn mline(offsets_scale: f64, justification: dxf::enums::Justification) -> dxf::entities::MLine {
        use dxf::{Point, Vector};
        let h = std::f64::consts::FRAC_1_SQRT_2;
        dxf::entities::MLine {
            scale_factor: offsets_scale,
            justification,
            vertices: vec![
                Point::new(0.0, 0.0, 0.0),
                Point::new(10.0, 0.0, 0.0),
                Point::new(10.0, 5.0, 0.0),
            ],
            segment_directions: vec![
                Vector::new(1.0, 0.0, 0.0),
                Vector::new(0.0, 1.0, 0.0),
                Vector::new(0.0, 1.0, 0.0),
            ],
            miter_directions: vec![
                Vector::new(0.0, 1.0, 0.0),
                Vector::new(-h, h, 0.0),
                Vector::new(-1.0, 0.0, 0.0),
            ],
            ..Default::default()
        }
    }

    #[test]
    fn a_multiline_is_drawn_as_its_element_lines() {
        use dxf::enums::Justification;
        let near = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]) < 1e-9;
        // Middle: the two faces of a 0.3 wall, 0.15 either side of the vertex chain; at the
        // corner each face meets its neighbour (miter 45 deg: 0.15 / sin 45 along it).
        let mut out = Vec::new();
        mline_segments(&mline(1.0, Justification::Middle), &[0.15, -0.15], &mut out);
        assert_eq!(out.len(), 4, "{out:?}");
        assert!(
            near(out[0].0, [0.0, 0.15]) && near(out[0].1, [9.85, 0.15]),
            "{out:?}"
        );
        assert!(
            near(out[1].0, [9.85, 0.15]) && near(out[1].1, [9.85, 5.0]),
            "{out:?}"
        );
        assert!(
            near(out[2].0, [0.0, -0.15]) && near(out[2].1, [10.15, -0.15]),
            "{out:?}"
        );
        assert!(near(out[3].1, [10.15, 5.0]), "{out:?}");
        // Top: the top element is the reference line through the vertices; scale_factor
        // multiplies the style's offsets.
        let mut top = Vec::new();
        mline_segments(&mline(2.0, Justification::Top), &[0.15, -0.15], &mut top);
        assert!(
            near(top[0].0, [0.0, 0.0]) && near(top[2].0, [0.0, -0.6]),
            "{top:?}"
        );
        // Bottom: the bottom element is the reference.
        let mut bottom = Vec::new();
        mline_segments(
            &mline(1.0, Justification::Bottom),
            &[0.15, -0.15],
            &mut bottom,
        );
        assert!(
            near(bottom[0].0, [0.0, 0.3]) && near(bottom[2].0, [0.0, 0.0]),
            "{bottom:?}"
        );
        // A closed multiline joins its last vertex to the first; one vertex draws nothing.
        let mut closed = mline(1.0, Justification::Middle);
        closed.flags = 2;
        let mut ring = Vec::new();
        mline_segments(&closed, &[0.0], &mut ring);
        assert_eq!(ring.len(), 3);
        assert!(
            near(ring[2].0, [10.0, 5.0]) && near(ring[2].1, [0.0, 0.0]),
            "{ring:?}"
        );
        closed.vertices.truncate(1);
        let mut none = Vec::new();
        mline_segments(&closed, &[0.15, -0.15], &mut none);
        assert!(none.is_empty());
    }

    #[test]
    fn the_skipped_summary_lists_the_most_left_out_first() {
        let counts: BTreeMap<String, usize> = [("TEXT", 3), ("layer A-FURN", 40), ("HATCH", 3)]
            .into_iter()
            .map(|(k, n)| (k.to_string(), n))
            .collect();
        assert_eq!(
            skipped_summary(&counts),
            "not drawn: 40 on layer A-FURN, 3 HATCH, 3 TEXT"
        );
        assert_eq!(skipped_summary(&BTreeMap::new()), "");
    }
    use dxf::entities::{Circle, Entity, EntityType, Line, LwPolyline};
    use dxf::{Drawing, Point};

    fn on_layer(specific: EntityType, layer: &str) -> Entity {
        let mut e = Entity::new(specific);
        e.common.layer = layer.into();
        e
    }

    /// A 10 x 6 m room (closed polyline) on WALLS, a chair (circle) on FURNITURE, a 4 m
    /// partition (line) on WALLS; in `units`, `per_m` drawing units per metre.
    fn room(dir: &Path, units: dxf::enums::Units, per_m: f64) -> std::path::PathBuf {
        let mut d = Drawing::new();
        // LWPOLYLINE and $INSUNITS need a version after R12.
        d.header.version = dxf::enums::AcadVersion::R2013;
        d.header.default_drawing_units = units;
        let mut poly = LwPolyline::default();
        for (x, y) in [(0.0, 0.0), (10.0, 0.0), (10.0, 6.0), (0.0, 6.0)] {
            poly.vertices.push(LwPolylineVertex {
                x: x * per_m,
                y: y * per_m,
                ..Default::default()
            });
        }
        poly.set_is_closed(true);
        d.add_entity(on_layer(EntityType::LwPolyline(poly), "WALLS"));
        d.add_entity(on_layer(
            EntityType::Line(Line::new(
                Point::new(5.0 * per_m, 0.0, 0.0),
                Point::new(5.0 * per_m, 4.0 * per_m, 0.0),
            )),
            "WALLS",
        ));
        d.add_entity(on_layer(
            EntityType::Circle(Circle::new(
                Point::new(2.0 * per_m, 3.0 * per_m, 0.0),
                0.4 * per_m,
            )),
            "FURNITURE",
        ));
        let path = dir.join("room.dxf");
        d.save_file(&path).unwrap();
        path
    }

    fn dark(img: &RgbImage, x_m: f64, y_m: f64, plan: &FloorplanFile) -> bool {
        let r = plan.resolution_m_per_px.unwrap();
        let o = plan.origin.unwrap();
        let (u, v) = ((x_m - o[0]) / r, f64::from(img.height()) - (y_m - o[1]) / r);
        (-1i64..=1).any(|du| {
            (-1i64..=1).any(|dv| {
                img.get_pixel_checked((u as i64 + du) as u32, (v as i64 + dv) as u32)
                    .is_some_and(|p| p.0[0] == 0)
            })
        })
    }

    #[test]
    fn wall_layers_are_drawn_in_map_metres_and_other_layers_are_not() {
        let dir = tempfile::tempdir().unwrap();
        let path = room(dir.path(), dxf::enums::Units::Millimeters, 1000.0);
        let options = VectorOptions::from_params(0.05, " walls ,");
        let plan = load_dxf(&path, &options).unwrap();
        let f = &plan.file;
        assert_eq!(f.resolution_m_per_px, Some(0.05));
        assert_eq!(f.origin, Some([-MARGIN_M, -MARGIN_M, 0.0]));
        // 12 x 8 m with the margins.
        assert_eq!(f.image.dimensions(), (240, 160));
        for (x, y) in [(0.0, 3.0), (10.0, 3.0), (3.0, 0.0), (3.0, 6.0), (5.0, 2.0)] {
            assert!(dark(&f.image, x, y, f), "wall at ({x}, {y})");
        }
        assert!(!dark(&f.image, 5.0, 5.0, f), "the partition ends at 4 m");
        assert!(
            !dark(&f.image, 2.4, 3.0, f),
            "the chair is on another layer"
        );
        assert_eq!(plan.drawn.get("WALLS"), Some(&2));
        assert_eq!(plan.skipped.get("layer FURNITURE"), Some(&1));
        assert_eq!(plan.skipped_summary(), "not drawn: 1 on layer FURNITURE");
        assert!(
            f.source
                .ends_with("drawn per layer: WALLS: 2; not drawn: 1 on layer FURNITURE)"),
            "{}",
            f.source
        );
        let every = load_dxf(&path, &VectorOptions::from_params(0.05, "")).unwrap();
        assert!(dark(&every.file.image, 2.4, 3.0, &every.file));
    }

    #[test]
    fn a_block_that_inserts_itself_or_a_huge_array_is_bounded() {
        let dir = tempfile::tempdir().unwrap();
        let mut d = Drawing::new();
        d.header.version = dxf::enums::AcadVersion::R2013;
        let mut block = dxf::Block {
            name: "LOOP".into(),
            ..Default::default()
        };
        block.entities.push(on_layer(
            EntityType::Line(Line::new(
                Point::new(0.0, 0.0, 0.0),
                Point::new(1.0, 0.0, 0.0),
            )),
            "0",
        ));
        let mut again = dxf::entities::Insert {
            name: "LOOP".into(),
            ..Default::default()
        };
        again.location = Point::new(0.0, 0.5, 0.0);
        block
            .entities
            .push(on_layer(EntityType::Insert(again.clone()), "0"));
        d.add_block(block);
        again.location = Point::origin();
        d.add_entity(on_layer(EntityType::Insert(again.clone()), "WALLS"));
        let path = dir.path().join("loop.dxf");
        d.save_file(&path).unwrap();
        let plan = load_dxf(&path, &VectorOptions::from_params(0.05, "walls")).unwrap();
        // One line per level: the insert on WALLS gives its layer to the block's layer-0 line.
        assert_eq!(plan.drawn.get("WALLS"), Some(&MAX_BLOCK_DEPTH));
        assert_eq!(plan.skipped.get("INSERT nested too deep"), Some(&1));
        assert_eq!(
            plan.skipped_summary(),
            "not drawn: 1 INSERT nested too deep"
        );
        // An array of 32767 x 32767 cells is refused, not expanded.
        again.column_count = i16::MAX;
        again.row_count = i16::MAX;
        again.column_spacing = 1.0;
        again.row_spacing = 1.0;
        let mut d2 = Drawing::new();
        d2.header.version = dxf::enums::AcadVersion::R2013;
        d2.add_block(dxf::Block {
            name: "LOOP".into(),
            ..Default::default()
        });
        d2.add_entity(on_layer(EntityType::Insert(again), "WALLS"));
        let path = dir.path().join("array.dxf");
        d2.save_file(&path).unwrap();
        let err = load_dxf(&path, &VectorOptions::default()).unwrap_err();
        assert!(err.contains("more than 1000000 times"), "{err}");
    }

    #[test]
    fn splines_pass_where_their_curves_do() {
        let spline = |degree: i32, cps: &[(f64, f64)], knots: &[f64], weights: &[f64]| {
            let mut sp = dxf::entities::Spline {
                degree_of_curve: degree,
                knot_values: knots.to_vec(),
                weight_values: weights.to_vec(),
                ..Default::default()
            };
            sp.control_points = cps.iter().map(|&(x, y)| Point::new(x, y, 0.0)).collect();
            let mut out = Vec::new();
            spline(&sp, 1.0, &mut out);
            out
        };
        // A clamped quadratic Bezier: B(1/2) = (P0 + 2 P1 + P2) / 4 = (1, 1).
        let out = spline(
            2,
            &[(0.0, 0.0), (1.0, 2.0), (2.0, 0.0)],
            &[0., 0., 0., 1., 1., 1.],
            &[],
        );
        assert_eq!(out.first().unwrap().0, [0.0, 0.0]);
        assert!((out.last().unwrap().1[0] - 2.0).abs() < 1e-12);
        assert!(
            out.iter()
                .any(|(a, _)| (a[0] - 1.0).abs() < 1e-9 && (a[1] - 1.0).abs() < 1e-9)
        );
        // Rational: the quarter circle as a quadratic with the middle weight 1/sqrt(2).
        let w = std::f64::consts::FRAC_1_SQRT_2;
        let out = spline(
            2,
            &[(1.0, 0.0), (1.0, 1.0), (0.0, 1.0)],
            &[0., 0., 0., 1., 1., 1.],
            &[1.0, w, 1.0],
        );
        assert!(out.len() >= 16);
        for (a, _) in &out {
            assert!((a[0].hypot(a[1]) - 1.0).abs() < 1e-9, "{a:?}");
        }
        // Bad knots: drawn through the fit points (none here), not evaluated.
        assert!(spline(3, &[(0.0, 0.0), (1.0, 1.0)], &[0.0], &[]).is_empty());
    }

    #[test]
    fn bulges_are_drawn_as_their_arcs() {
        // (0, 0) -> (2, 0) with bulge 1: a half circle of radius 1 about (1, 0), counter-
        // clockwise, so through (1, -1); with bulge -1 through (1, 1).
        for (bulge, y) in [(1.0, -1.0), (-1.0, 1.0)] {
            let mut out = Vec::new();
            bulged_chain(
                &[([0.0, 0.0], bulge), ([2.0, 0.0], 0.0)],
                false,
                1e-3,
                &mut out,
            );
            assert!(out.len() > 8, "{}", out.len());
            for (a, _) in &out {
                assert!(((a[0] - 1.0).hypot(a[1]) - 1.0).abs() < 1e-9, "{a:?}");
                assert!(a[1] * y >= -1e-9, "{bulge}: {a:?} on the wrong side");
            }
            let deepest = out.iter().map(|(a, _)| a[1] * y).fold(0.0, f64::max);
            assert!((deepest - 1.0).abs() < 1e-3, "{deepest}");
        }
        // A quarter arc: bulge tan(22.5 deg) from (1, 0) to (0, 1) about the origin.
        let mut out = Vec::new();
        let b = 22.5_f64.to_radians().tan();
        bulged_chain(&[([1.0, 0.0], b), ([0.0, 1.0], 0.0)], false, 1e-3, &mut out);
        for (a, c) in &out {
            assert!((a[0].hypot(a[1]) - 1.0).abs() < 1e-9 && a[0] >= -1e-9 && c[1] >= -1e-9);
        }
        // Closed, no bulge: the square's four edges.
        let mut out = Vec::new();
        let square = [
            ([0.0, 0.0], 0.0),
            ([1.0, 0.0], 0.0),
            ([1.0, 1.0], 0.0),
            ([0.0, 1.0], 0.0),
        ];
        bulged_chain(&square, true, 1e-3, &mut out);
        assert_eq!(out.len(), 4);
        assert_eq!(out[3], ([0.0, 1.0], [0.0, 0.0]));
    }

    #[test]
    fn a_missing_layer_is_refused_with_the_files_layers() {
        let dir = tempfile::tempdir().unwrap();
        let path = room(dir.path(), dxf::enums::Units::Meters, 1.0);
        let err = load_dxf(&path, &VectorOptions::from_params(0.05, "A-WALL")).unwrap_err();
        assert!(err.contains("A-WALL") && err.contains("WALLS (2)"), "{err}");
        assert!(err.contains("FURNITURE (1)"), "{err}");
    }

    #[test]
    fn a_drawing_too_large_for_the_resolution_is_refused_with_the_fix() {
        let dir = tempfile::tempdir().unwrap();
        // Metres read as millimetres would be tiny; millimetres read as metres are huge.
        let path = room(dir.path(), dxf::enums::Units::Meters, 1000.0);
        let err = load_dxf(&path, &VectorOptions::from_params(0.05, "")).unwrap_err();
        assert!(
            err.contains("floorplan.resolution") && err.contains("INSUNITS"),
            "{err}"
        );
    }

    #[test]
    fn a_file_that_is_not_dxf_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.dxf");
        std::fs::write(&path, b"\x89PNG not a dxf").unwrap();
        assert!(load_dxf(&path, &VectorOptions::default()).is_err());
        assert!(load_dxf(dir.path(), &VectorOptions::default()).is_err());
    }
}
