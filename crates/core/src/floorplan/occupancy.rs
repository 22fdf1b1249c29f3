//! The drawing as an occupancy map (what nav2's planners and RViz read from `map`): the wall
//! mask's walls occupied, the building's inside free, the outside unknown.
//!
//! The outside is what a flood from the raster's border reaches without crossing a wall. Door
//! openings in the outer walls would let that flood into the building, so it first runs on the
//! walls grown by `close_px` (openings up to `2 * close_px` wide are shut), then grows back by
//! `close_px` through wall-free pixels to reach the outer walls' faces again. A drawing whose
//! walls enclose little of their extent (no envelope: [`super::enclosure`]) has the walls'
//! convex hull as its inside instead.

use super::walls::WallMask;
use std::collections::VecDeque;

/// Occupancy of a wall pixel (nav_msgs/OccupancyGrid: 100 = occupied).
pub const OCCUPIED: i8 = 100;
/// Occupancy of a pixel inside the building.
pub const FREE: i8 = 0;
/// Occupancy of a pixel outside the building (unknown).
pub const UNKNOWN: i8 = -1;

/// Door openings up to twice this wide, metres, are closed when the outside is found.
pub const DOOR_CLOSE_M: f64 = 0.6;

/// The occupancy of every mask pixel, row-major in the mask's own order (row 0 at the top):
/// [`OCCUPIED`] for walls, [`UNKNOWN`] outside the building, [`FREE`] inside.
pub fn occupancy(mask: &WallMask, close_px: usize) -> Vec<i8> {
    let (w, h) = (mask.width, mask.height);
    let n = w * h;
    if mask.wall.len() != n || n == 0 {
        return Vec::new();
    }
    let near_wall = chessboard_distance(&mask.wall, w, h);
    let blocked: Vec<bool> = near_wall.iter().map(|&d| d <= close_px).collect();
    // Flood from every unblocked border pixel.
    let mut dist = vec![usize::MAX; n];
    let mut queue = VecDeque::new();
    for y in 0..h {
        for x in 0..w {
            let border = x == 0 || y == 0 || x + 1 == w || y + 1 == h;
            let i = y * w + x;
            if border && !blocked[i] {
                dist[i] = 0;
                queue.push_back(i);
            }
        }
    }
    flood(&mut dist, &mut queue, w, h, |i, _| !blocked[i]);
    // Grow back to the walls' faces through wall-free pixels, at most close_px steps.
    for d in dist.iter_mut().filter(|d| **d != usize::MAX) {
        *d = 0;
    }
    let mut queue: VecDeque<usize> = (0..n).filter(|&i| dist[i] == 0).collect();
    flood(&mut dist, &mut queue, w, h, |i, d| {
        !mask.wall[i] && d <= close_px
    });
    let inside: Vec<bool> = dist.iter().map(|&d| d == usize::MAX).collect();
    let inside = super::enclosure::or_hull_when_open(inside, &mask.wall, w, h);
    (0..n)
        .map(|i| {
            if mask.wall[i] {
                OCCUPIED
            } else if inside[i] {
                FREE
            } else {
                UNKNOWN
            }
        })
        .collect()
}

/// Breadth-first, 4-connected: a neighbour `j` is entered at distance `d` when `enter(j, d)`.
fn flood(
    dist: &mut [usize],
    queue: &mut VecDeque<usize>,
    w: usize,
    h: usize,
    enter: impl Fn(usize, usize) -> bool,
) {
    while let Some(i) = queue.pop_front() {
        let (x, y) = (i % w, i / w);
        let d = dist[i].saturating_add(1);
        let mut visit = |j: usize| {
            if dist[j] == usize::MAX && enter(j, d) {
                dist[j] = d;
                queue.push_back(j);
            }
        };
        if x > 0 {
            visit(i - 1);
        }
        if x + 1 < w {
            visit(i + 1);
        }
        if y > 0 {
            visit(i - w);
        }
        if y + 1 < h {
            visit(i + w);
        }
    }
}

/// Chessboard (L-infinity) distance of every pixel to the nearest `true` one, two passes.
fn chessboard_distance(set: &[bool], w: usize, h: usize) -> Vec<usize> {
    let far = w + h;
    let mut d: Vec<usize> = set.iter().map(|&s| if s { 0 } else { far }).collect();
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let mut best = d[i];
            if x > 0 {
                best = best.min(d[i - 1] + 1);
            }
            if y > 0 {
                best = best.min(d[i - w] + 1);
                if x > 0 {
                    best = best.min(d[i - w - 1] + 1);
                }
                if x + 1 < w {
                    best = best.min(d[i - w + 1] + 1);
                }
            }
            d[i] = best;
        }
    }
    for y in (0..h).rev() {
        for x in (0..w).rev() {
            let i = y * w + x;
            let mut best = d[i];
            if x + 1 < w {
                best = best.min(d[i + 1] + 1);
            }
            if y + 1 < h {
                best = best.min(d[i + w] + 1);
                if x + 1 < w {
                    best = best.min(d[i + w + 1] + 1);
                }
                if x > 0 {
                    best = best.min(d[i + w - 1] + 1);
                }
            }
            d[i] = best;
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 40 x 30 mask: a 2-px outer wall from (5, 5) to (34, 24) with a 4-px door in its
    /// bottom side, and an inner wall.
    fn building() -> WallMask {
        let (w, h) = (40, 30);
        let mut wall = vec![false; w * h];
        let mut set = |x: usize, y: usize| wall[y * w + x] = true;
        for x in 5..35 {
            for t in 0..2 {
                set(x, 5 + t);
                if !(18..22).contains(&x) {
                    set(x, 23 + t);
                }
            }
        }
        for y in 5..25 {
            for t in 0..2 {
                set(5 + t, y);
                set(33 + t, y);
                set(20 + t, y.min(15));
            }
        }
        mask_of(w, h, wall)
    }

    fn mask_of(width: usize, height: usize, wall: Vec<bool>) -> WallMask {
        WallMask {
            width,
            height,
            original_per_px: 1.0,
            wall,
            background: [255; 3],
            ink_range: (40.0, 110.0),
        }
    }

    #[test]
    fn walls_are_occupied_the_inside_free_and_the_outside_unknown_door_or_not() {
        let mask = building();
        let grid = occupancy(&mask, 3);
        let at = |x: usize, y: usize| grid[y * mask.width + x];
        for (i, &wall) in mask.wall.iter().enumerate() {
            assert_eq!(grid[i] == OCCUPIED, wall, "pixel {i}");
        }
        // Corners and margins outside, both rooms inside, the door's own pixels inside.
        for (x, y) in [(0, 0), (39, 29), (2, 15), (37, 15), (15, 2), (19, 27)] {
            assert_eq!(at(x, y), UNKNOWN, "({x}, {y})");
        }
        for (x, y) in [(8, 8), (30, 20), (12, 21), (19, 21), (8, 22), (32, 22)] {
            assert_eq!(at(x, y), FREE, "({x}, {y})");
        }
        // Without closing, the flood runs in through the door and leaves nothing enclosed: the
        // walls' hull is the inside then, so the rooms stay free and the margin unknown.
        let open = occupancy(&mask, 0);
        assert_eq!(open[8 * mask.width + 8], FREE);
        assert_eq!(open[2 * mask.width + 2], UNKNOWN);
        assert_eq!(open[27 * mask.width + 19], UNKNOWN);
    }

    #[test]
    fn a_drawing_without_an_envelope_is_free_within_its_walls_hull() {
        // Two parallel walls 20 px apart and a column: no envelope.
        let (w, h) = (40, 30);
        let mut wall = vec![false; w * h];
        for x in 5..35 {
            wall[5 * w + x] = true;
            wall[25 * w + x] = true;
        }
        wall[15 * w + 20] = true;
        let mask = mask_of(w, h, wall);
        let grid = occupancy(&mask, 3);
        let at = |x: usize, y: usize| grid[y * w + x];
        assert_eq!(at(10, 10), FREE);
        assert_eq!(at(30, 20), FREE);
        assert_eq!(at(2, 15), UNKNOWN);
        assert_eq!(at(20, 28), UNKNOWN);
        assert_eq!(at(20, 15), OCCUPIED);
    }

    #[test]
    fn a_mask_of_the_wrong_size_gives_nothing() {
        let mut mask = building();
        mask.wall.pop();
        assert!(occupancy(&mask, 3).is_empty());
    }
}
