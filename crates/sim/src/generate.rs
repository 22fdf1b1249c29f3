//! Seeded procedural buildings: rooms along a corridor with doors, open
//! halls with columns, L/T/U and cross-shaped churches, hotel-like rows of identical rooms,
//! and near-symmetric layouts (the structural and symmetric ambiguities of SceneAligner
//! Sec. 5 / method.md §1.7). Same kind and seed, same world.

use super::builder::Builder;
use super::world::World;
use nalgebra::{Point2, Vector2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fpl_core::named_enum! {
    /// Which procedural building.
    pub enum WorldKind ("world") {
        /// Offices along a corridor, one door each.
        Rooms = "rooms",
        /// An open hall with a grid of columns and side rooms.
        Hall = "hall",
        /// An L, T, U or cross-shaped church with nave columns.
        Church = "church",
        /// A corridor with identical rooms on both sides.
        Hotel = "hotel",
        /// A mirror-symmetric hall with one small asymmetry.
        Symmetric = "symmetric",
    }
}

/// The building of `kind` for `seed`.
pub fn generate_world(kind: WorldKind, seed: u64) -> World {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5157_4f52_4c44);
    match kind {
        WorldKind::Rooms => rooms(&mut rng),
        WorldKind::Hall => hall(&mut rng),
        WorldKind::Church => church(&mut rng),
        WorldKind::Hotel => hotel(&mut rng),
        WorldKind::Symmetric => symmetric(&mut rng),
    }
}

/// Random widths of at least `min_m` summing to `total_m`.
fn split(rng: &mut ChaCha8Rng, total_m: f64, min_m: f64, max_m: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut left = total_m;
    while left > max_m {
        let w = rng.random_range(min_m..max_m).min(left - min_m);
        out.push(w);
        left -= w;
    }
    out.push(left);
    out
}

/// A row of rooms between `y_wall` (the corridor wall, with the doors) and `y_outer`,
/// dividers at the given widths from `x0`.
fn room_row(
    b: &mut Builder,
    rng: &mut ChaCha8Rng,
    x0: f64,
    widths: &[f64],
    y_wall: f64,
    y_outer: f64,
    name: &str,
) {
    let mut x = x0;
    let mut doors = Vec::new();
    for (i, w) in widths.iter().enumerate() {
        let door = x + rng.random_range(0.7..(w - 0.7).max(0.71)) - x0;
        doors.push(door);
        let (ya, yb) = (y_wall.min(y_outer), y_wall.max(y_outer));
        b.furnish(rng, x, ya, x + w, yb);
        b.label(
            Point2::new(x + w / 2.0, (ya + yb) / 2.0),
            &format!("{name}{}", i + 1),
        );
        x += w;
        if i + 1 < widths.len() {
            b.wall(Point2::new(x, y_outer), Point2::new(x, y_wall), &[], true);
        }
    }
    let end = x;
    b.wall(
        Point2::new(x0, y_wall),
        Point2::new(end, y_wall),
        &doors,
        y_outer > y_wall,
    );
}

fn rooms(rng: &mut ChaCha8Rng) -> World {
    let mut b = Builder::new("rooms", rng.random_range(2.5..3.0));
    let w = rng.random_range(14.0..22.0);
    let depth = rng.random_range(4.0..5.5);
    let corridor = rng.random_range(1.8..2.6);
    let d = 2.0 * depth + corridor;
    b.rectangle(0.0, 0.0, w, d);
    let south = split(rng, w, 3.0, 5.0);
    room_row(&mut b, rng, 0.0, &south, depth, 0.0, "S");
    let north = split(rng, w, 3.0, 5.0);
    room_row(&mut b, rng, 0.0, &north, depth + corridor, d, "N");
    b.finish()
}

fn hall(rng: &mut ChaCha8Rng) -> World {
    let mut b = Builder::new("hall", rng.random_range(3.0..4.5));
    let w = rng.random_range(16.0..26.0);
    let d = rng.random_range(12.0..18.0);
    b.rectangle(0.0, 0.0, w, d);
    let side = rng.random_range(3.5..4.5);
    let widths = split(rng, w, 3.5, 6.0);
    room_row(&mut b, rng, 0.0, &widths, d - side, d, "R");
    let spacing = rng.random_range(3.5..5.0);
    let side_m = rng.random_range(0.35..0.6);
    let (nx, ny) = (
        ((w - 2.0) / spacing) as usize,
        ((d - side - 2.0) / spacing) as usize,
    );
    let (ox, oy) = (
        (w - (nx as f64 - 1.0) * spacing) / 2.0,
        (d - side - (ny as f64 - 1.0) * spacing) / 2.0,
    );
    for i in 0..nx {
        for j in 0..ny {
            b.column(
                Point2::new(ox + i as f64 * spacing, oy + j as f64 * spacing),
                side_m,
            );
        }
    }
    b.label(Point2::new(w / 2.0, (d - side) / 2.0), "HALL");
    b.finish()
}

/// The church outlines on a cell grid, `(name, mask)`.
fn church_mask(shape: usize) -> (&'static str, Vec<Vec<bool>>) {
    let grid = |rows: usize, cols: usize, f: &dyn Fn(usize, usize) -> bool| -> Vec<Vec<bool>> {
        (0..rows)
            .map(|r| (0..cols).map(|c| f(r, c)).collect())
            .collect()
    };
    match shape % 4 {
        0 => (
            "church-cross",
            grid(11, 7, &|r, c| (2..5).contains(&c) || (6..9).contains(&r)),
        ),
        1 => ("church-l", grid(10, 8, &|r, c| c < 3 || r < 3)),
        2 => (
            "church-t",
            grid(10, 9, &|r, c| r >= 7 || (3..6).contains(&c)),
        ),
        _ => (
            "church-u",
            grid(9, 9, &|r, c| !(3..6).contains(&c) || r < 3),
        ),
    }
}

fn church(rng: &mut ChaCha8Rng) -> World {
    let (name, mask) = church_mask(rng.random_range(0..4));
    let cell = rng.random_range(2.6..3.4);
    let mut b = Builder::new(name, rng.random_range(5.0..8.0));
    b.shell(&mask, cell);
    let side_m = rng.random_range(0.5..0.8);
    // Columns on the inner cell corners whose four neighbouring cells are all inside.
    let inside = |r: usize, c: usize| {
        mask.get(r)
            .and_then(|row| row.get(c))
            .copied()
            .unwrap_or(false)
    };
    for r in 1..mask.len() {
        for c in 1..mask.first().map_or(0, Vec::len) {
            let all = inside(r, c) && inside(r - 1, c) && inside(r, c - 1) && inside(r - 1, c - 1);
            if all && (r + c) % 2 == 0 {
                b.column(Point2::new(c as f64 * cell, r as f64 * cell), side_m);
            }
        }
    }
    // An altar and a few pews.
    b.clutter(
        Point2::new(3.5 * cell, 0.8 * cell),
        Vector2::new(2.0, 1.0),
        1.0,
    );
    b.label(Point2::new(3.5 * cell, 1.5 * cell), "ALTAR");
    b.finish()
}

fn hotel(rng: &mut ChaCha8Rng) -> World {
    let mut b = Builder::new("hotel", rng.random_range(2.5..2.8));
    let n = rng.random_range(6..9);
    let room_w = rng.random_range(3.2..4.0);
    let depth = rng.random_range(4.5..5.5);
    let corridor = rng.random_range(1.6..2.2);
    let w = n as f64 * room_w;
    let d = 2.0 * depth + corridor;
    b.rectangle(0.0, 0.0, w, d);
    let door_at = rng.random_range(0.7..room_w - 0.7);
    let bed = Vector2::new(1.6, 2.0);
    for (y_wall, y_outer, tag) in [(depth, 0.0, "1"), (depth + corridor, d, "2")] {
        let mut doors = Vec::new();
        for i in 0..n {
            let x = i as f64 * room_w;
            doors.push(x + door_at);
            if i + 1 < n {
                b.wall(
                    Point2::new(x + room_w, y_outer),
                    Point2::new(x + room_w, y_wall),
                    &[],
                    true,
                );
            }
            let yb = if y_outer > y_wall {
                y_outer - 1.2
            } else {
                y_outer + 1.2
            };
            b.clutter(Point2::new(x + room_w / 2.0, yb), bed, 0.6);
            b.label(
                Point2::new(x + room_w / 2.0, (y_wall + y_outer) / 2.0),
                &format!("{tag}{:02}", i + 1),
            );
        }
        b.wall(
            Point2::new(0.0, y_wall),
            Point2::new(w, y_wall),
            &doors,
            y_outer > y_wall,
        );
    }
    b.finish()
}

fn symmetric(rng: &mut ChaCha8Rng) -> World {
    let mut b = Builder::new("symmetric", rng.random_range(3.0..4.0));
    let w = rng.random_range(18.0..24.0);
    let d = rng.random_range(12.0..16.0);
    b.rectangle(0.0, 0.0, w, d);
    let room = rng.random_range(3.5..4.5);
    // Rooms in all four corners, mirror images of each other.
    let door_at = rng.random_range(0.8..room - 0.8);
    for (x_wall, x_outer) in [(room, 0.0), (w - room, w)] {
        for (ya, yb) in [(0.0, room), (d - room, d)] {
            let y_inner = if ya == 0.0 { yb } else { ya };
            let y_outer = if ya == 0.0 { ya } else { yb };
            let off = if ya == 0.0 { door_at } else { room - door_at };
            let (xa, xb) = (x_wall.min(x_outer), x_wall.max(x_outer));
            b.wall(
                Point2::new(x_wall, y_outer),
                Point2::new(x_wall, y_inner),
                &[off],
                true,
            );
            b.wall(
                Point2::new(xa, y_inner),
                Point2::new(xb, y_inner),
                &[],
                true,
            );
        }
    }
    let spacing = (w - 2.0 * room) / 3.0;
    for i in 1..3 {
        for y in [d / 3.0, 2.0 * d / 3.0] {
            b.column(Point2::new(room + i as f64 * spacing, y), 0.5);
        }
    }
    // The one asymmetry: a cabinet against the south wall, left of the centre.
    b.clutter(
        Point2::new(w / 2.0 - rng.random_range(1.0..3.0), 0.6),
        Vector2::new(1.2, 0.5),
        1.8,
    );
    b.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::BlockKind;

    #[test]
    fn every_kind_is_reproducible_and_has_walls_and_floor() {
        for &kind in WorldKind::ALL {
            let a = generate_world(kind, 7);
            assert_eq!(a, generate_world(kind, 7), "{kind}");
            assert_ne!(a, generate_world(kind, 8), "{kind}");
            assert!(a.count(BlockKind::Wall) >= 4, "{kind}");
            assert!(!a.interior.is_empty());
        }
    }

    #[test]
    fn rooms_have_doors_and_halls_have_columns() {
        assert!(generate_world(WorldKind::Rooms, 1).doors.len() >= 4);
        assert!(generate_world(WorldKind::Hotel, 1).doors.len() >= 12);
        assert!(generate_world(WorldKind::Hall, 1).count(BlockKind::Column) >= 4);
        assert!(generate_world(WorldKind::Church, 1).count(BlockKind::Column) >= 2);
    }

    #[test]
    fn names_parse() {
        for &kind in WorldKind::ALL {
            assert_eq!(kind.as_str().parse::<WorldKind>().unwrap(), kind);
        }
        assert!("castle".parse::<WorldKind>().is_err());
    }
}
