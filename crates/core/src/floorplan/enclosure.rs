//! Where a drawing's building is: the pixels its walls enclose, or, for a drawing whose walls
//! enclose little of their extent, the convex hull of the walls.
//!
//! Architectural plans draw the building's envelope, so "walls on all four sides along the
//! pixel's row and column" finds the inside, concave wings and courtyards included. Structural
//! plans (columns, cores and a few load-bearing walls over an open floor, as several MLStructFP
//! floors are) draw no envelope: that test then calls most of the floor outside. When the
//! enclosed pixels are less than [`MIN_ENCLOSED_SHARE`] of the walls' convex hull, the hull
//! is the inside instead. Building plans enclose most of their hull (0.7 - 1.0 on the
//! project's drawings), open structural plans little of it (0.1 - 0.2), so the rule does not
//! sit near either.

/// Below this share of the walls' convex hull, the enclosed pixels are not the building.
pub const MIN_ENCLOSED_SHARE: f64 = 0.5;

/// Pixels with walls on all four sides along their row and column.
pub fn enclosed(wall: &[bool], w: usize, h: usize) -> Vec<bool> {
    if wall.len() != w * h {
        return Vec::new();
    }
    // A pixel is enclosed when a wall lies at or before it in each direction: along a row that
    // is between the row's first and last wall pixel, along a column likewise.
    let mut col_first = vec![usize::MAX; w];
    let mut col_last = vec![0usize; w];
    let mut row_span = vec![None; h];
    for y in 0..h {
        let row = &wall[y * w..(y + 1) * w];
        let first = row.iter().position(|&b| b);
        let last = row.iter().rposition(|&b| b);
        if let (Some(a), Some(b)) = (first, last) {
            row_span[y] = Some((a, b));
        }
        for (x, _) in row.iter().enumerate().filter(|(_, b)| **b) {
            col_first[x] = col_first[x].min(y);
            col_last[x] = col_last[x].max(y);
        }
    }
    let mut out = vec![false; w * h];
    for (y, span) in row_span.iter().enumerate() {
        let Some((a, b)) = *span else { continue };
        for x in a..=b {
            out[y * w + x] = col_first[x] <= y && y <= col_last[x];
        }
    }
    out
}

/// The convex hull of the wall pixels' centres, filled (pixel centres inside or on it).
pub fn convex_hull(wall: &[bool], w: usize, h: usize) -> Vec<bool> {
    let mut out = vec![false; w * h];
    if wall.len() != w * h {
        return out;
    }
    // Only each row's outermost wall pixels can be hull vertices.
    let mut points: Vec<(i64, i64)> = Vec::new();
    for y in 0..h {
        let row = &wall[y * w..(y + 1) * w];
        if let (Some(a), Some(b)) = (row.iter().position(|&v| v), row.iter().rposition(|&v| v)) {
            points.push((a as i64, y as i64));
            if b != a {
                points.push((b as i64, y as i64));
            }
        }
    }
    let hull = monotone_chain(points);
    match hull.len() {
        0 => return out,
        1 | 2 => {
            for &(x, y) in &hull {
                out[y as usize * w + x as usize] = true;
            }
            if let [p, q] = hull[..] {
                draw_segment(&mut out, w, p, q);
            }
            return out;
        }
        _ => {}
    }
    let (ymin, ymax) = hull
        .iter()
        .fold((i64::MAX, i64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    for y in ymin..=ymax {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (i, &p) in hull.iter().enumerate() {
            let q = hull[(i + 1) % hull.len()];
            let (y0, y1) = (p.1.min(q.1), p.1.max(q.1));
            if y < y0 || y > y1 {
                continue;
            }
            if p.1 == q.1 {
                lo = lo.min(p.0.min(q.0) as f64);
                hi = hi.max(p.0.max(q.0) as f64);
            } else {
                let t = (y - p.1) as f64 / (q.1 - p.1) as f64;
                let x = p.0 as f64 + t * (q.0 - p.0) as f64;
                lo = lo.min(x);
                hi = hi.max(x);
            }
        }
        if lo > hi {
            continue;
        }
        let a = (lo - 1e-9).ceil().max(0.0) as usize;
        let b = ((hi + 1e-9).floor() as usize).min(w - 1);
        for x in a..=b {
            out[y as usize * w + x] = true;
        }
    }
    out
}

/// Marks the pixels on the segment from `p` to `q`.
fn draw_segment(out: &mut [bool], w: usize, p: (i64, i64), q: (i64, i64)) {
    let n = (q.0 - p.0).abs().max((q.1 - p.1).abs()).max(1);
    for s in 0..=n {
        let x = p.0 + ((q.0 - p.0) * s + n / 2) / n;
        let y = p.1 + ((q.1 - p.1) * s + n / 2) / n;
        out[y as usize * w + x as usize] = true;
    }
}

/// Andrew's monotone chain: the hull's vertices counter-clockwise, collinear ones dropped.
fn monotone_chain(mut pts: Vec<(i64, i64)>) -> Vec<(i64, i64)> {
    pts.sort_unstable();
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: (i64, i64), a: (i64, i64), b: (i64, i64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(i64, i64)> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(i64, i64)>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// The building's inside (module doc): the enclosed pixels, or the walls' convex hull when
/// those are less than [`MIN_ENCLOSED_SHARE`] of it.
pub fn building_inside(wall: &[bool], w: usize, h: usize) -> Vec<bool> {
    let inside = enclosed(wall, w, h);
    or_hull_when_open(inside, wall, w, h)
}

/// `inside` (a building's inside found some way from `wall`), or the walls' convex hull when
/// `inside` is less than [`MIN_ENCLOSED_SHARE`] of it (a drawing with no envelope).
pub fn or_hull_when_open(inside: Vec<bool>, wall: &[bool], w: usize, h: usize) -> Vec<bool> {
    let hull = convex_hull(wall, w, h);
    let hull_n = hull.iter().filter(|&&b| b).count();
    let inside_n = inside.iter().filter(|&&b| b).count();
    if hull_n > 0 && (inside_n as f64) < MIN_ENCLOSED_SHARE * hull_n as f64 {
        hull
    } else {
        inside
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(rows: &[&str]) -> (Vec<bool>, usize, usize) {
        let h = rows.len();
        let w = rows[0].len();
        let wall = rows
            .iter()
            .flat_map(|r| r.chars().map(|c| c == '#'))
            .collect();
        (wall, w, h)
    }

    fn count(v: &[bool]) -> usize {
        v.iter().filter(|&&b| b).count()
    }

    #[test]
    fn a_closed_room_is_its_own_inside() {
        let (wall, w, h) = grid(&[
            "..........",
            ".######...",
            ".#....#...",
            ".#....#...",
            ".######...",
            "..........",
        ]);
        let inside = building_inside(&wall, w, h);
        assert_eq!(inside, enclosed(&wall, w, h));
        assert!(inside[2 * w + 3] && inside[3 * w + 5]);
        assert!(!inside[2 * w + 8] && !inside[0]);
        assert_eq!(count(&inside), 24);
    }

    #[test]
    fn an_l_shaped_building_keeps_its_notch_outside() {
        let (wall, w, h) = grid(&[
            "#####.....",
            "#...#.....",
            "#...######",
            "#........#",
            "##########",
        ]);
        let inside = building_inside(&wall, w, h);
        // The notch (top right) is inside the hull but outside the building.
        assert!(convex_hull(&wall, w, h)[w + 6]);
        assert!(!inside[w + 6]);
        assert!(inside[3 * w + 6] && inside[w + 2]);
    }

    #[test]
    fn scattered_structural_walls_give_their_hull() {
        let (wall, w, h) = grid(&[
            "#.........",
            "#.....##..",
            "..........",
            "...#......",
            "...#.....#",
        ]);
        // Only the walls themselves are enclosed.
        let enclosed = enclosed(&wall, w, h);
        assert!(enclosed.iter().zip(&wall).all(|(&e, &b)| !e || b));
        let inside = building_inside(&wall, w, h);
        // Between the walls, inside; beyond the hull, outside.
        assert!(inside[2 * w + 4] && inside[3 * w + 6]);
        assert!(!inside[9] && !inside[4 * w]);
        assert_eq!(inside, convex_hull(&wall, w, h));
    }

    #[test]
    fn degenerate_walls() {
        let (wall, w, h) = grid(&["..#..", "..#..", "..#.."]);
        let hull = convex_hull(&wall, w, h);
        assert_eq!(hull, wall);
        let (none, w, h) = grid(&["....", "...."]);
        assert_eq!(count(&building_inside(&none, w, h)), 0);
        assert!(enclosed(&[true], 2, 2).is_empty());
    }

    #[test]
    fn the_hull_is_filled_row_by_row() {
        // A diamond's tips: the hull is the diamond.
        let (wall, w, h) = grid(&["..#..", ".....", "#...#", ".....", "..#.."]);
        let hull = convex_hull(&wall, w, h);
        let expect = grid(&["..#..", ".###.", "#####", ".###.", "..#.."]).0;
        assert_eq!(hull, expect);
    }
}
