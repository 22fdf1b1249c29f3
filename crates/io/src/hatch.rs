//! The HATCH entities of an ASCII DXF file, which the `dxf` crate does not read (it swallows
//! them): each hatch's boundary loops as the entities that draw them (lines, arcs, elliptical
//! arcs, splines and bulged polylines, in drawing units), grouped by the block that holds them
//! or the model space. Walls are often drawn as hatched polygons (solid poché or a pattern):
//! their boundary is the wall's outline.
//!
//! The file is read as its group-code pairs; a hatch's boundary is parsed in the order the
//! DXF reference lists its codes (loop count 91; per loop its type 92, then either a polyline,
//! 72 / 73 / 93 and its vertices 10 / 20 / 42, or 93 edges each typed by 72; then its 97 source
//! objects). A hatch whose boundary does not follow that order is counted, not guessed at.

use dxf::entities::{Arc, Ellipse, EntityType, Line, LwPolyline, Spline};
use dxf::{LwPolylineVertex, Point, Vector};
use std::collections::BTreeMap;

/// A hatch: its layer and the entities of its boundary.
#[derive(Debug, Clone, PartialEq)]
pub struct Hatch {
    /// The layer it is on.
    pub layer: String,
    /// Its boundary, loop after loop.
    pub boundary: Vec<EntityType>,
}

/// The hatches of a file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Hatches {
    /// Those of the model space (the ENTITIES section).
    pub model: Vec<Hatch>,
    /// Those inside each block, by lowercase block name.
    pub blocks: BTreeMap<String, Vec<Hatch>>,
    /// Hatches whose boundary could not be read, by layer.
    pub unreadable: BTreeMap<String, usize>,
}

/// The group-code pairs of an ASCII DXF text, one at a time (`None` at the end or at a broken
/// pair: what follows is not read).
struct Pairs<'a> {
    lines: std::str::Lines<'a>,
}

impl<'a> Iterator for Pairs<'a> {
    type Item = (i32, &'a str);

    fn next(&mut self) -> Option<Self::Item> {
        let code = loop {
            let line = self.lines.next()?.trim();
            if !line.is_empty() {
                break line;
            }
        };
        let code: i32 = code.parse().ok()?;
        Some((code, self.lines.next()?.trim()))
    }
}

/// Every HATCH of the file `text` (an empty set for a binary DXF). The pairs are streamed:
/// only a hatch's own pairs are held at a time.
pub fn read_hatches(text: &str) -> Hatches {
    let mut hatches = Hatches::default();
    if text.starts_with("AutoCAD Binary DXF") {
        return hatches;
    }
    let mut pairs = Pairs {
        lines: text.lines(),
    }
    .peekable();
    let mut section = String::new();
    let mut block: Option<String> = None;
    while let Some((code, value)) = pairs.next() {
        if code != 0 {
            continue;
        }
        let kind = value;
        // The entity's own pairs run to the next code 0; only a hatch keeps them.
        let keep = kind == "HATCH";
        let mut body = Vec::new();
        let mut name: Option<&str> = None;
        while let Some(&(c, v)) = pairs.peek() {
            if c == 0 {
                break;
            }
            pairs.next();
            if c == 2 && name.is_none() {
                name = Some(v);
            }
            if keep {
                body.push((c, v));
            }
        }
        match kind {
            "SECTION" => section = name.unwrap_or_default().to_string(),
            "ENDSEC" => section.clear(),
            "BLOCK" if section == "BLOCKS" => block = name.map(str::to_ascii_lowercase),
            "ENDBLK" => block = None,
            "HATCH" if section == "ENTITIES" || (section == "BLOCKS" && block.is_some()) => {
                let layer = body.iter().find(|p| p.0 == 8).map_or("0", |p| p.1);
                match boundary(&body) {
                    Some(boundary) => {
                        let h = Hatch {
                            layer: layer.to_string(),
                            boundary,
                        };
                        match &block {
                            Some(name) => hatches.blocks.entry(name.clone()).or_default().push(h),
                            None => hatches.model.push(h),
                        }
                    }
                    None => *hatches.unreadable.entry(layer.to_string()).or_insert(0) += 1,
                }
            }
            _ => {}
        }
    }
    hatches
}

/// Reads a hatch body's pairs in order.
struct Cursor<'a> {
    pairs: &'a [(i32, &'a str)],
    at: usize,
}

impl Cursor<'_> {
    /// The next pair's value if its code is `code`.
    fn take(&mut self, code: i32) -> Option<&str> {
        let (c, v) = *self.pairs.get(self.at)?;
        (c == code).then(|| {
            self.at += 1;
            v
        })
    }

    fn float(&mut self, code: i32) -> Option<f64> {
        self.take(code)?
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
    }

    fn int(&mut self, code: i32) -> Option<i64> {
        self.take(code)?.parse().ok()
    }

    /// A count (at most `max`).
    fn count(&mut self, code: i32, max: usize) -> Option<usize> {
        usize::try_from(self.int(code)?).ok().filter(|&n| n <= max)
    }

    fn point(&mut self, x: i32, y: i32) -> Option<Point> {
        Some(Point::new(self.float(x)?, self.float(y)?, 0.0))
    }
}

/// Most loops, edges or vertices read from one count (a corrupt count must not allocate).
const MAX_COUNT: usize = 1_000_000;

/// The boundary of a hatch body (`None` when it does not follow the reference's order).
fn boundary(body: &[(i32, &str)]) -> Option<Vec<EntityType>> {
    // The loop count is the first 91 after the subclass marker AcDbHatch.
    let start = body.iter().position(|p| p.0 == 100 && p.1 == "AcDbHatch")?;
    let at = start + body[start..].iter().position(|p| p.0 == 91)?;
    let mut c = Cursor { pairs: body, at };
    let loops = c.count(91, MAX_COUNT)?;
    let mut out = Vec::new();
    for _ in 0..loops {
        let flags = c.int(92)?;
        if flags & 2 != 0 {
            let bulged = c.int(72)? != 0;
            let closed = c.int(73)? != 0;
            let n = c.count(93, MAX_COUNT)?;
            let mut poly = LwPolyline::default();
            for _ in 0..n {
                let p = c.point(10, 20)?;
                let bulge = if bulged {
                    c.float(42).unwrap_or(0.0)
                } else {
                    0.0
                };
                poly.vertices.push(LwPolylineVertex {
                    x: p.x,
                    y: p.y,
                    bulge,
                    ..Default::default()
                });
            }
            poly.set_is_closed(closed);
            out.push(EntityType::LwPolyline(poly));
        } else {
            let edges = c.count(93, MAX_COUNT)?;
            for _ in 0..edges {
                out.push(edge(&mut c)?);
            }
        }
        // The loop's source objects.
        if let Some(n) = c.count(97, MAX_COUNT) {
            for _ in 0..n {
                c.take(330)?;
            }
        }
    }
    Some(out)
}

/// An arc's start and end angles, degrees counter-clockwise: a clockwise edge (73 = 0) stores
/// its angles mirrored.
fn ccw_angles(start: f64, end: f64, ccw: bool) -> (f64, f64) {
    if ccw { (start, end) } else { (-end, -start) }
}

/// One edge of an edge loop.
fn edge(c: &mut Cursor<'_>) -> Option<EntityType> {
    Some(match c.int(72)? {
        1 => EntityType::Line(Line::new(c.point(10, 20)?, c.point(11, 21)?)),
        2 => {
            let center = c.point(10, 20)?;
            let radius = c.float(40)?;
            let (start, end) = (c.float(50)?, c.float(51)?);
            let (start, end) = ccw_angles(start, end, c.int(73)? != 0);
            EntityType::Arc(Arc::new(center, radius, start, end))
        }
        3 => {
            let center = c.point(10, 20)?;
            let major = c.point(11, 21)?;
            let ratio = c.float(40)?;
            let (start, end) = (c.float(50)?, c.float(51)?);
            let (start, end) = ccw_angles(start, end, c.int(73)? != 0);
            EntityType::Ellipse(Ellipse {
                center,
                major_axis: Vector::new(major.x, major.y, 0.0),
                minor_axis_ratio: ratio,
                start_parameter: start.to_radians(),
                end_parameter: end.to_radians(),
                ..Default::default()
            })
        }
        4 => {
            let degree = c.int(94)?;
            let rational = c.int(73)? != 0;
            c.int(74)?; // periodic
            let knots = c.count(95, MAX_COUNT)?;
            let controls = c.count(96, MAX_COUNT)?;
            let mut sp = Spline {
                degree_of_curve: i32::try_from(degree).ok()?,
                ..Default::default()
            };
            for _ in 0..knots {
                sp.knot_values.push(c.float(40)?);
            }
            for _ in 0..controls {
                sp.control_points.push(c.point(10, 20)?);
                if rational {
                    sp.weight_values.push(c.float(42).unwrap_or(1.0));
                }
            }
            // Fit data and end tangents (newer versions) are not needed to draw it.
            if let Some(n) = c.count(97, MAX_COUNT) {
                for _ in 0..n {
                    c.point(11, 21)?;
                }
            }
            for code in [12, 22, 13, 23] {
                c.take(code);
            }
            EntityType::Spline(sp)
        }
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dxf(entities: &str, blocks: &str) -> String {
        format!(
            "0\nSECTION\n2\nBLOCKS\n{blocks}0\nENDSEC\n0\nSECTION\n2\nENTITIES\n{entities}0\nENDSEC\n0\nEOF\n"
        )
    }

    const POLY: &str = "0\nHATCH\n5\n2A\n8\nA-WALL\n100\nAcDbEntity\n100\nAcDbHatch\n10\n0.0\n20\n0.0\n30\n0.0\n2\nSOLID\n70\n1\n71\n0\n91\n1\n92\n7\n72\n1\n73\n1\n93\n3\n10\n0.0\n20\n0.0\n10\n4.0\n20\n0.0\n42\n1.0\n10\n4.0\n20\n0.3\n97\n0\n75\n0\n76\n1\n98\n0\n";

    #[test]
    fn a_polyline_boundary_is_read_with_its_bulges() {
        let h = read_hatches(&dxf(POLY, ""));
        assert_eq!(h.model.len(), 1, "{h:?}");
        assert_eq!(h.model[0].layer, "A-WALL");
        let EntityType::LwPolyline(p) = &h.model[0].boundary[0] else {
            panic!("{h:?}");
        };
        assert!(p.is_closed());
        assert_eq!(p.vertices.len(), 3);
        assert_eq!((p.vertices[1].x, p.vertices[1].bulge), (4.0, 1.0));
        assert!(h.unreadable.is_empty());
    }

    #[test]
    fn edge_loops_and_block_hatches_are_read_and_a_broken_one_is_counted() {
        let edges = "0\nHATCH\n8\nWALLS\n100\nAcDbHatch\n10\n0\n20\n0\n91\n1\n92\n1\n93\n2\n72\n1\n10\n0\n20\n0\n11\n5\n21\n0\n72\n2\n10\n5\n20\n1\n40\n1\n50\n270\n51\n90\n73\n0\n97\n1\n330\n1F\n75\n0\n";
        let broken = "0\nHATCH\n8\nWALLS\n100\nAcDbHatch\n91\n1\n92\n1\n93\n1\n72\n9\n";
        let block = format!("0\nBLOCK\n8\n0\n2\nColumn\n10\n0\n20\n0\n{edges}0\nENDBLK\n");
        let h = read_hatches(&dxf(broken, &block));
        assert!(h.model.is_empty());
        assert_eq!(h.unreadable.get("WALLS"), Some(&1));
        let inside = &h.blocks["column"];
        assert_eq!(inside.len(), 1);
        let b = &inside[0].boundary;
        assert!(matches!(&b[0], EntityType::Line(l) if l.p2.x == 5.0));
        // Clockwise from 270 to 90 stored: counter-clockwise from -90 to -270.
        let EntityType::Arc(a) = &b[1] else {
            panic!("{b:?}");
        };
        assert_eq!((a.start_angle, a.end_angle, a.radius), (-90.0, -270.0, 1.0));
        assert_eq!(
            read_hatches("AutoCAD Binary DXF\r\n\u{1a}\0"),
            Hatches::default()
        );
    }
}
