//! Building blocks of the procedural generators: walls with door gaps, an outer shell from a
//! cell mask (any rectilinear outline: L, T, U, cross), columns, clutter and labels.

use super::world::{Block, BlockKind, Door, Label, Polygon, World};
use nalgebra::{Point2, Vector2};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Wall thickness of the generated buildings, metres.
pub const WALL_THICKNESS_M: f64 = 0.2;
/// Door width, metres.
pub const DOOR_WIDTH_M: f64 = 0.9;

/// A building under construction.
#[derive(Debug, Clone)]
pub struct Builder {
    /// Wall height (ceiling), metres.
    pub height_m: f64,
    world: World,
}

impl Builder {
    /// An empty building `name` with walls `height_m` high.
    pub fn new(name: &str, height_m: f64) -> Self {
        Self {
            height_m,
            world: World {
                name: name.into(),
                blocks: Vec::new(),
                interior: Vec::new(),
                ceiling_m: Some(height_m),
                doors: Vec::new(),
                labels: Vec::new(),
            },
        }
    }

    /// The finished world.
    pub fn finish(self) -> World {
        self.world
    }

    /// Adds a floor area.
    pub fn interior(&mut self, polygon: Polygon) {
        self.world.interior.push(polygon);
    }

    /// A straight wall `a -> b` with door openings centred at the given distances from `a`
    /// (each [`DOOR_WIDTH_M`] wide); the walls are extended by half a thickness at both ends
    /// so corners close. `swing_left`: door leaves swing to the left of `a -> b`.
    pub fn wall(&mut self, a: Point2<f64>, b: Point2<f64>, doors_at_m: &[f64], swing_left: bool) {
        let length = (b - a).norm();
        if length < 1e-9 {
            return;
        }
        let dir = (b - a) / length;
        let left = Vector2::new(-dir.y, dir.x);
        let half_t = WALL_THICKNESS_M / 2.0;
        let mut sorted: Vec<f64> = doors_at_m.to_vec();
        sorted.sort_by(f64::total_cmp);
        let mut start = -half_t;
        for &at in &sorted {
            let (d0, d1) = (at - DOOR_WIDTH_M / 2.0, at + DOOR_WIDTH_M / 2.0);
            if d0 <= start || d1 >= length {
                continue;
            }
            self.segment(a + dir * start, a + dir * d0);
            start = d1;
            self.world.doors.push(Door {
                hinge: a + dir * d0,
                along: dir,
                swing: if swing_left { left } else { -left },
                width_m: DOOR_WIDTH_M,
            });
        }
        self.segment(a + dir * start, a + dir * (length + half_t));
    }

    fn segment(&mut self, a: Point2<f64>, b: Point2<f64>) {
        if (b - a).norm() > 0.05 {
            self.world
                .blocks
                .push(Block::wall(a, b, WALL_THICKNESS_M, self.height_m));
        }
    }

    /// A square column of side `side_m` at `at`.
    pub fn column(&mut self, at: Point2<f64>, side_m: f64) {
        let h = side_m / 2.0;
        self.world.blocks.push(Block::axis_aligned(
            at.x - h,
            at.y - h,
            at.x + h,
            at.y + h,
            self.height_m,
            BlockKind::Column,
        ));
    }

    /// A piece of furniture: a box `size_m` (x, y) and `height_m` high centred at `at`.
    pub fn clutter(&mut self, at: Point2<f64>, size_m: Vector2<f64>, height_m: f64) {
        self.world.blocks.push(Block::axis_aligned(
            at.x - size_m.x / 2.0,
            at.y - size_m.y / 2.0,
            at.x + size_m.x / 2.0,
            at.y + size_m.y / 2.0,
            height_m,
            BlockKind::Clutter,
        ));
    }

    /// One or two random pieces of furniture inside the room `[x0, x1] x [y0, y1]`, kept
    /// `margin_m` from its walls.
    pub fn furnish(&mut self, rng: &mut ChaCha8Rng, x0: f64, y0: f64, x1: f64, y1: f64) {
        let margin = 0.9;
        if x1 - x0 < 2.0 * margin + 0.6 || y1 - y0 < 2.0 * margin + 0.6 {
            return;
        }
        for _ in 0..rng.random_range(1..=2) {
            let size = Vector2::new(rng.random_range(0.5..1.4), rng.random_range(0.5..1.0));
            let at = Point2::new(
                rng.random_range(x0 + margin..x1 - margin),
                rng.random_range(y0 + margin..y1 - margin),
            );
            self.clutter(at, size, rng.random_range(0.7..1.9));
        }
    }

    /// A label.
    pub fn label(&mut self, at: Point2<f64>, text: &str) {
        self.world.labels.push(Label {
            at,
            text: text.into(),
        });
    }

    /// A closed rectangle of walls `[x0, x1] x [y0, y1]` and its floor.
    pub fn rectangle(&mut self, x0: f64, y0: f64, x1: f64, y1: f64) {
        let c = [
            Point2::new(x0, y0),
            Point2::new(x1, y0),
            Point2::new(x1, y1),
            Point2::new(x0, y1),
        ];
        for i in 0..4 {
            self.wall(c[i], c[(i + 1) % 4], &[], true);
        }
        self.interior(Polygon::rect(x0, y0, x1, y1));
    }

    /// The outer shell of the cells `mask[row][col]` (row = y index), each `cell_m` square,
    /// lower-left at the origin: walls along every run of boundary edges, floor per cell.
    pub fn shell(&mut self, mask: &[Vec<bool>], cell_m: f64) {
        let inside = |r: i64, c: i64| -> bool {
            r >= 0
                && c >= 0
                && mask
                    .get(r as usize)
                    .and_then(|row| row.get(c as usize))
                    .copied()
                    .unwrap_or(false)
        };
        let rows = mask.len() as i64;
        let cols = mask.iter().map(Vec::len).max().unwrap_or(0) as i64;
        for r in 0..rows {
            for c in 0..cols {
                if inside(r, c) {
                    let (x, y) = (c as f64 * cell_m, r as f64 * cell_m);
                    self.interior(Polygon::rect(x, y, x + cell_m, y + cell_m));
                }
            }
        }
        // Horizontal boundary lines y = r (between rows r-1 and r).
        for r in 0..=rows {
            self.runs(
                cols,
                |c| inside(r, c) != inside(r - 1, c),
                |c0, c1| {
                    (
                        Point2::new(c0 as f64 * cell_m, r as f64 * cell_m),
                        Point2::new(c1 as f64 * cell_m, r as f64 * cell_m),
                    )
                },
            );
        }
        for c in 0..=cols {
            self.runs(
                rows,
                |r| inside(r, c) != inside(r, c - 1),
                |r0, r1| {
                    (
                        Point2::new(c as f64 * cell_m, r0 as f64 * cell_m),
                        Point2::new(c as f64 * cell_m, r1 as f64 * cell_m),
                    )
                },
            );
        }
    }

    /// Walls along the maximal runs of `edge(i)` for `i in 0..n`.
    fn runs(
        &mut self,
        n: i64,
        edge: impl Fn(i64) -> bool,
        ends: impl Fn(i64, i64) -> (Point2<f64>, Point2<f64>),
    ) {
        let mut i = 0;
        while i < n {
            if edge(i) {
                let start = i;
                while i < n && edge(i) {
                    i += 1;
                }
                let (a, b) = ends(start, i);
                self.wall(a, b, &[], true);
            } else {
                i += 1;
            }
        }
    }
}
