//! The simulated building: walls, columns and clutter as oriented boxes, the free space a
//! camera may stand in, and what a drawing needs beyond the walls (door swings, room labels).
//!
//! Everything is in the map frame (metres, +Z up, floor at Z = 0). A [`Block`] is a box
//! whose footprint is a rectangle of any yaw, so axis-aligned generated walls and the
//! rotated rectangles of MLStructFP (`fp.json` `rect`) share one ray-cast and one raster
//! routine.

use nalgebra::{Point2, Vector2};

/// What a block is, for the drawing styles (colour layers) and the sensors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BlockKind {
    /// A wall (drawn in every style).
    Wall,
    /// A column (drawn like a wall, on its own layer).
    Column,
    /// Furniture or clutter (a box lower than the ceiling; drawn only as a symbol).
    Clutter,
}

/// A box with a rectangular footprint of any yaw and a height range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Block {
    /// Footprint centre, map metres.
    pub centre: Point2<f64>,
    /// Half sizes along the block's own x and y axes, metres.
    pub half_m: Vector2<f64>,
    /// Yaw of the block's x axis in the map, radians.
    pub yaw_rad: f64,
    /// Bottom height, metres.
    pub z_min_m: f64,
    /// Top height, metres.
    pub z_max_m: f64,
    /// Its layer.
    pub kind: BlockKind,
}

impl Block {
    /// An axis-aligned block over `[x0, x1] x [y0, y1]` (any order) from the floor to `height_m`.
    pub fn axis_aligned(
        x0: f64,
        y0: f64,
        x1: f64,
        y1: f64,
        height_m: f64,
        kind: BlockKind,
    ) -> Self {
        Self {
            centre: Point2::new((x0 + x1) / 2.0, (y0 + y1) / 2.0),
            half_m: Vector2::new((x1 - x0).abs() / 2.0, (y1 - y0).abs() / 2.0),
            yaw_rad: 0.0,
            z_min_m: 0.0,
            z_max_m: height_m,
            kind,
        }
    }

    /// A wall of `thickness_m` along the segment `a -> b`.
    pub fn wall(a: Point2<f64>, b: Point2<f64>, thickness_m: f64, height_m: f64) -> Self {
        let d = b - a;
        Self {
            centre: Point2::from((a.coords + b.coords) / 2.0),
            half_m: Vector2::new(d.norm() / 2.0, thickness_m / 2.0),
            yaw_rad: d.y.atan2(d.x),
            z_min_m: 0.0,
            z_max_m: height_m,
            kind: BlockKind::Wall,
        }
    }

    /// A map point in the block's own frame (centre at 0, axes along the block).
    pub fn to_local(&self, p: &Point2<f64>) -> Vector2<f64> {
        let (s, c) = self.yaw_rad.sin_cos();
        let d = p - self.centre;
        Vector2::new(c * d.x + s * d.y, -s * d.x + c * d.y)
    }

    /// True when `p` is within `clearance_m` of the footprint (inside counts).
    pub fn near(&self, p: &Point2<f64>, clearance_m: f64) -> bool {
        let l = self.to_local(p);
        l.x.abs() <= self.half_m.x + clearance_m && l.y.abs() <= self.half_m.y + clearance_m
    }

    /// The footprint's four corners, counter-clockwise.
    pub fn corners(&self) -> [Point2<f64>; 4] {
        let (s, c) = self.yaw_rad.sin_cos();
        let ax = Vector2::new(c, s) * self.half_m.x;
        let ay = Vector2::new(-s, c) * self.half_m.y;
        [
            self.centre - ax - ay,
            self.centre + ax - ay,
            self.centre + ax + ay,
            self.centre - ax + ay,
        ]
    }

    /// Radius of the footprint's circumscribed circle.
    pub fn radius_m(&self) -> f64 {
        self.half_m.norm()
    }
}

/// A door opening, for the drawing's door swing (the gap itself is the missing wall).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Door {
    /// The hinge point, map metres.
    pub hinge: Point2<f64>,
    /// Direction from the hinge across the opening (unit).
    pub along: Vector2<f64>,
    /// Direction the leaf swings to (unit, perpendicular to `along`).
    pub swing: Vector2<f64>,
    /// Opening width, metres.
    pub width_m: f64,
}

/// A room name at a place (drawn as a text-like mark by the styles that have labels).
#[derive(Debug, Clone, PartialEq)]
pub struct Label {
    /// Where, map metres.
    pub at: Point2<f64>,
    /// The text.
    pub text: String,
}

/// A simple polygon (map metres, either orientation).
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    /// Its vertices in order.
    pub vertices: Vec<Point2<f64>>,
}

impl Polygon {
    /// An axis-aligned rectangle.
    pub fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Self {
        Self {
            vertices: vec![
                Point2::new(x0, y0),
                Point2::new(x1, y0),
                Point2::new(x1, y1),
                Point2::new(x0, y1),
            ],
        }
    }

    /// Even-odd point-in-polygon test.
    pub fn contains(&self, p: &Point2<f64>) -> bool {
        let n = self.vertices.len();
        let mut inside = false;
        for i in 0..n {
            let a = self.vertices[i];
            let b = self.vertices[(i + 1) % n];
            if (a.y > p.y) != (b.y > p.y) {
                let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
                if p.x < x {
                    inside = !inside;
                }
            }
        }
        inside
    }
}

/// The axis-aligned bounds of a set of points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Lower-left corner, metres.
    pub min: Point2<f64>,
    /// Upper-right corner, metres.
    pub max: Point2<f64>,
}

impl Bounds {
    /// The bounds of `points`; `None` when there are none.
    pub fn of(points: impl IntoIterator<Item = Point2<f64>>) -> Option<Self> {
        let mut it = points.into_iter();
        let first = it.next()?;
        let mut b = Self {
            min: first,
            max: first,
        };
        for p in it {
            b.min = Point2::new(b.min.x.min(p.x), b.min.y.min(p.y));
            b.max = Point2::new(b.max.x.max(p.x), b.max.y.max(p.y));
        }
        Some(b)
    }

    /// The centre.
    pub fn centre(&self) -> Point2<f64> {
        nalgebra::center(&self.min, &self.max)
    }
}

/// A building to look at.
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    /// A short name (`rooms`, `hall`, ..., `mlstructfp-302`).
    pub name: String,
    /// Walls, columns and clutter.
    pub blocks: Vec<Block>,
    /// Where the building's floor is (a camera inside stands in one of these).
    pub interior: Vec<Polygon>,
    /// Ceiling height, metres (`None`: open sky, e.g. seen from outside).
    pub ceiling_m: Option<f64>,
    /// Door swings.
    pub doors: Vec<Door>,
    /// Room labels.
    pub labels: Vec<Label>,
}

impl World {
    /// The bounds of every block's footprint.
    pub fn bounds(&self) -> Option<Bounds> {
        Bounds::of(self.blocks.iter().flat_map(|b| b.corners()))
    }

    /// True when `p` is inside the building and at least `clearance_m` from every block.
    pub fn is_free_inside(&self, p: &Point2<f64>, clearance_m: f64) -> bool {
        self.interior.iter().any(|poly| poly.contains(p)) && self.is_clear(p, clearance_m)
    }

    /// True when `p` is at least `clearance_m` from every block.
    pub fn is_clear(&self, p: &Point2<f64>, clearance_m: f64) -> bool {
        !self.blocks.iter().any(|b| b.near(p, clearance_m))
    }

    /// True when every point of the segment `a -> b` (sampled every 5 cm) is clear and, if
    /// `inside`, inside the building.
    pub fn segment_free(
        &self,
        a: &Point2<f64>,
        b: &Point2<f64>,
        clearance_m: f64,
        inside: bool,
    ) -> bool {
        let steps = ((b - a).norm() / 0.05).ceil().max(1.0) as usize;
        (0..=steps).all(|i| {
            let p = a + (b - a) * (i as f64 / steps as f64);
            if inside {
                self.is_free_inside(&p, clearance_m)
            } else {
                self.is_clear(&p, clearance_m)
                    && !self.interior.iter().any(|poly| poly.contains(&p))
            }
        })
    }

    /// Counts of blocks by kind.
    pub fn count(&self, kind: BlockKind) -> usize {
        self.blocks.iter().filter(|b| b.kind == kind).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotated_block_contains_its_centre_and_not_beyond_its_corners() {
        let b = Block::wall(Point2::new(0.0, 0.0), Point2::new(3.0, 3.0), 0.2, 2.5);
        assert!(b.near(&Point2::new(1.5, 1.5), 0.0));
        assert!(!b.near(&Point2::new(3.0, 0.0), 0.0));
        for c in b.corners() {
            assert!(b.near(&c, 1e-9));
        }
    }

    #[test]
    fn polygon_contains() {
        let p = Polygon::rect(0.0, 0.0, 2.0, 1.0);
        assert!(p.contains(&Point2::new(1.0, 0.5)));
        assert!(!p.contains(&Point2::new(2.5, 0.5)));
    }
}
