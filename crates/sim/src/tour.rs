//! Robot tours: a ground robot that visits several rooms or areas of a building. The free
//! space is a grid of [`CELL_M`] cells whose centres keep [`PLAN_CLEARANCE_M`] from every
//! block inside the building, 8-connected where the straight move between two cells is free.
//! The robot starts at a random roomy cell of the largest connected free region, then
//! repeatedly picks a waypoint a few metres of path away and far from every place it has been
//! (so it enters the rooms it passes rather than following a corridor), drives there along the shortest grid path (Dijkstra, through the doors)
//! shortened by line-of-sight smoothing, and at some waypoints spins 360 degrees in place.
//! A view is taken every [`STEP_M`] of travel or [`TURN_RAD`] of turning. Every choice comes
//! from the rng, so the same seed gives the same tour.

use super::SimError;
use super::sensor::gaussian;
use super::world::World;
use fpl_core::frames::rigid::Rigid3;
use nalgebra::{Point2, Translation3, UnitQuaternion};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::cmp::Ordering;
use std::collections::{BinaryHeap, VecDeque};
use std::f64::consts::{PI, TAU};

/// Distance a touring robot keeps from every block, metres (a 0.6 m wide base: doors of the
/// generated buildings, 0.9 m, let it through).
pub const TOUR_CLEARANCE_M: f64 = 0.3;
/// The clearance the planner keeps: a margin over [`TOUR_CLEARANCE_M`] so that any piece of a
/// planned segment, sampled anew, is still clear.
pub const PLAN_CLEARANCE_M: f64 = TOUR_CLEARANCE_M + 0.03;
/// Grid cell side, metres.
pub const CELL_M: f64 = 0.2;
/// Travel between consecutive views, metres (at most).
pub const STEP_M: f64 = 0.35;
/// Turn between consecutive views, radians (at most; 15 degrees).
pub const TURN_RAD: f64 = PI / 12.0;
/// Waypoints and spins keep this much more room than a path.
const ROOMY_EXTRA_M: f64 = 0.3;
/// Spots this much clearer than a path are preferred waypoints: room centres rather than
/// corridors (a 2.6 m corridor's centre is less clear).
const SPACIOUS_EXTRA_M: f64 = 1.0;
/// Shortest leg to a waypoint when a longer one exists, metres of path.
const MIN_LEG_M: f64 = 3.0;
/// Longest leg to a waypoint when a shorter one exists, metres of path (so a tour visits the
/// rooms on its way rather than crossing the building at once).
const MAX_LEG_M: f64 = 10.0;
/// Smallest free region a tour is made in, square metres.
const MIN_FREE_AREA_M2: f64 = 2.0;
/// Probability of a spin at a waypoint (the start included).
const SPIN_PROBABILITY: f64 = 0.4;
/// Scale of the random roll and pitch, radians (as a wheeled robot's).
const TILT_RAD: f64 = 0.03;
/// A waypoint candidate this far from every place the robot has been is new.
const NOVEL_M: f64 = 2.5;
/// Without new candidates, the waypoint is drawn among the most novel: this fraction.
const NOVEL_FRACTION: f64 = 0.1;

/// The free-space grid of a world.
#[derive(Debug, Clone)]
pub struct FreeGrid {
    origin: Point2<f64>,
    nx: usize,
    ny: usize,
    free: Vec<bool>,
    roomy: Vec<bool>,
    spacious: Vec<bool>,
    /// Per cell, bit `k` set when the move to neighbour `k` of [`NEIGHBOURS`] is free.
    edges: Vec<u8>,
}

/// The 8 neighbour offsets `(dx, dy)`.
const NEIGHBOURS: [(i64, i64); 8] = [
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
    (-1, 0),
    (-1, -1),
    (0, -1),
    (1, -1),
];

impl FreeGrid {
    /// The grid over `world`'s bounds; `None` when the world has no blocks.
    pub fn new(world: &World) -> Option<Self> {
        let b = world.bounds()?;
        let nx = ((b.max.x - b.min.x) / CELL_M).ceil() as usize + 1;
        let ny = ((b.max.y - b.min.y) / CELL_M).ceil() as usize + 1;
        let origin = b.min;
        let mut grid = Self {
            origin,
            nx,
            ny,
            free: vec![false; nx * ny],
            roomy: vec![false; nx * ny],
            spacious: vec![false; nx * ny],
            edges: vec![0; nx * ny],
        };
        // A cell this clear has every move to a neighbour (at most 0.29 m long) clear too:
        // every point of the move is within half a diagonal of one end.
        let mut wide = vec![false; nx * ny];
        for (i, wide_i) in wide.iter_mut().enumerate() {
            let p = grid.centre(i);
            if world.is_free_inside(&p, PLAN_CLEARANCE_M) {
                grid.free[i] = true;
                grid.roomy[i] = world.is_clear(&p, PLAN_CLEARANCE_M + ROOMY_EXTRA_M);
                grid.spacious[i] =
                    grid.roomy[i] && world.is_clear(&p, PLAN_CLEARANCE_M + SPACIOUS_EXTRA_M);
                *wide_i = world.is_clear(&p, PLAN_CLEARANCE_M + 0.15);
            }
        }
        for i in 0..nx * ny {
            if !grid.free[i] {
                continue;
            }
            for k in 0..4 {
                let Some(j) = grid.neighbour(i, k) else {
                    continue;
                };
                if !grid.free[j] {
                    continue;
                }
                let ok = (wide[i] && wide[j] && world.is_free_inside(&mid(&grid, i, j), 0.0))
                    || world.segment_free(&grid.centre(i), &grid.centre(j), PLAN_CLEARANCE_M, true);
                if ok {
                    grid.edges[i] |= 1 << k;
                    grid.edges[j] |= 1 << (k + 4);
                }
            }
        }
        Some(grid)
    }

    /// The centre of cell `i`.
    pub fn centre(&self, i: usize) -> Point2<f64> {
        let (x, y) = (i % self.nx, i / self.nx);
        Point2::new(
            self.origin.x + x as f64 * CELL_M,
            self.origin.y + y as f64 * CELL_M,
        )
    }

    /// Neighbour `k` of cell `i`, when on the grid.
    fn neighbour(&self, i: usize, k: usize) -> Option<usize> {
        let (dx, dy) = NEIGHBOURS[k];
        let x = (i % self.nx) as i64 + dx;
        let y = (i / self.nx) as i64 + dy;
        (x >= 0 && y >= 0 && (x as usize) < self.nx && (y as usize) < self.ny)
            .then(|| y as usize * self.nx + x as usize)
    }

    /// The free moves out of cell `i`: `(neighbour, length)`.
    fn moves(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        (0..8).filter_map(move |k| {
            if self.edges[i] & (1 << k) == 0 {
                return None;
            }
            let len = if k % 2 == 0 {
                CELL_M
            } else {
                CELL_M * std::f64::consts::SQRT_2
            };
            self.neighbour(i, k).map(|j| (j, len))
        })
    }

    /// The cells of the largest 8-connected free region (ties: the one found first).
    pub fn largest_region(&self) -> Vec<usize> {
        let mut seen = vec![false; self.free.len()];
        let mut best: Vec<usize> = Vec::new();
        for s in 0..self.free.len() {
            if !self.free[s] || seen[s] {
                continue;
            }
            let mut region = vec![s];
            seen[s] = true;
            let mut queue = VecDeque::from([s]);
            while let Some(i) = queue.pop_front() {
                for (j, _) in self.moves(i) {
                    if !seen[j] {
                        seen[j] = true;
                        region.push(j);
                        queue.push_back(j);
                    }
                }
            }
            if region.len() > best.len() {
                best = region;
            }
        }
        best.sort_unstable();
        best
    }

    /// Path lengths from `from` to every cell (infinite where unreachable) and each cell's
    /// predecessor on its shortest path.
    pub fn shortest_paths(&self, from: usize) -> (Vec<f64>, Vec<usize>) {
        let n = self.free.len();
        let mut dist = vec![f64::INFINITY; n];
        let mut parent: Vec<usize> = (0..n).collect();
        let mut heap = BinaryHeap::new();
        dist[from] = 0.0;
        heap.push(Entry(0.0, from));
        while let Some(Entry(d, i)) = heap.pop() {
            if d > dist[i] {
                continue;
            }
            for (j, len) in self.moves(i) {
                let nd = d + len;
                if nd < dist[j] {
                    dist[j] = nd;
                    parent[j] = i;
                    heap.push(Entry(nd, j));
                }
            }
        }
        (dist, parent)
    }
}

fn mid(grid: &FreeGrid, i: usize, j: usize) -> Point2<f64> {
    nalgebra::center(&grid.centre(i), &grid.centre(j))
}

/// A min-heap entry: distance, cell.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry(f64, usize);

impl Eq for Entry {}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .0
            .total_cmp(&self.0)
            .then_with(|| other.1.cmp(&self.1))
    }
}

/// The cells from `from` to `to` along `parent` (both included).
fn backtrack(parent: &[usize], from: usize, to: usize) -> Vec<usize> {
    let mut path = vec![to];
    let mut i = to;
    while i != from && parent[i] != i {
        i = parent[i];
        path.push(i);
    }
    path.reverse();
    path
}

/// Line-of-sight smoothing: from each kept point, the farthest later point reachable in a
/// straight free segment.
fn smooth(world: &World, points: &[Point2<f64>]) -> Vec<Point2<f64>> {
    let Some(&first) = points.first() else {
        return Vec::new();
    };
    let mut out = vec![first];
    let mut i = 0;
    while i + 1 < points.len() {
        let mut j = i + 1;
        while j + 1 < points.len()
            && world.segment_free(&points[i], &points[j + 1], PLAN_CLEARANCE_M, true)
        {
            j += 1;
        }
        out.push(points[j]);
        i = j;
    }
    out
}

/// The signed smallest angle from `a` to `b`, in (-pi, pi].
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (b - a).rem_euclid(TAU);
    if d > PI { d - TAU } else { d }
}

/// The tour being laid out: the base poses so far, stopping at `views`.
struct Layout<'r> {
    views: usize,
    position: Point2<f64>,
    heading: f64,
    poses: Vec<Rigid3>,
    rng: &'r mut ChaCha8Rng,
}

impl Layout<'_> {
    fn full(&self) -> bool {
        self.poses.len() >= self.views
    }

    fn emit(&mut self) {
        if self.full() {
            return;
        }
        let roll = 0.3 * TILT_RAD * gaussian(self.rng);
        let pitch = 0.3 * TILT_RAD * gaussian(self.rng);
        self.poses.push(Rigid3::from_parts(
            Translation3::new(self.position.x, self.position.y, 0.0),
            UnitQuaternion::from_euler_angles(roll, pitch, self.heading),
        ));
    }

    /// Turns in place by `angle`, a view every [`TURN_RAD`] at most.
    fn turn(&mut self, angle: f64) {
        let n = (angle.abs() / TURN_RAD - 1e-9).ceil().max(0.0) as usize;
        let start = self.heading;
        for k in 1..=n {
            self.heading = start + angle * k as f64 / n as f64;
            self.emit();
        }
        self.heading = (start + angle).rem_euclid(TAU);
    }

    /// Turns to face `to` (in place when by more than [`TURN_RAD`]), then drives there, a
    /// view every [`STEP_M`] at most.
    fn drive(&mut self, to: Point2<f64>) {
        let d = to - self.position;
        let len = d.norm();
        if len < 1e-9 {
            return;
        }
        let turn = angle_diff(self.heading, d.y.atan2(d.x));
        if turn.abs() > TURN_RAD {
            self.turn(turn);
        } else {
            // A small turn is made while driving the first step.
            self.heading = (self.heading + turn).rem_euclid(TAU);
        }
        let n = (len / STEP_M - 1e-9).ceil().max(1.0) as usize;
        let from = self.position;
        for k in 1..=n {
            self.position = from + d * (k as f64 / n as f64);
            self.emit();
        }
        self.position = to;
    }
}

/// A tour of `views` base poses through `world`. With `away_from`, it starts far from that
/// point and out of its sight where the building allows (a kidnapped robot's new place).
pub fn tour(
    world: &World,
    views: usize,
    rng: &mut ChaCha8Rng,
    away_from: Option<Point2<f64>>,
) -> Result<Vec<Rigid3>, SimError> {
    let grid = FreeGrid::new(world).ok_or(SimError::NoFreeSpace)?;
    let region = grid.largest_region();
    let area = region.len() as f64 * CELL_M * CELL_M;
    if area < MIN_FREE_AREA_M2 {
        return Err(SimError::NoTour {
            world: world.name.clone(),
            reason: format!(
                "the largest free region is {area:.1} m2 (a tour needs {MIN_FREE_AREA_M2} m2)"
            ),
        });
    }
    let roomy: Vec<usize> = region.iter().copied().filter(|&i| grid.roomy[i]).collect();
    let spots = if roomy.is_empty() { &region } else { &roomy };
    let start = start_cell(world, &grid, spots, rng, away_from);
    let mut layout = Layout {
        views,
        position: grid.centre(start),
        heading: rng.random_range(-PI..PI),
        poses: Vec::with_capacity(views),
        rng,
    };
    layout.emit();
    let mut here = start;
    if layout.rng.random_bool(SPIN_PROBABILITY) {
        layout.turn(TAU);
    }
    while !layout.full() {
        let (dist, parent) = grid.shortest_paths(here);
        let been: Vec<Point2<f64>> = layout
            .poses
            .iter()
            .map(|p| Point2::from(p.translation.vector.xy()))
            .collect();
        let Some(next) = next_waypoint(&grid, spots, &dist, &been, layout.rng) else {
            // Nowhere else to go: look around where it stands.
            layout.turn(TAU);
            continue;
        };
        let cells = backtrack(&parent, here, next);
        let points: Vec<Point2<f64>> = cells.iter().map(|&i| grid.centre(i)).collect();
        for p in smooth(world, &points).into_iter().skip(1) {
            layout.drive(p);
        }
        here = next;
        if layout.rng.random_bool(SPIN_PROBABILITY) {
            let spin = if layout.rng.random_bool(0.5) {
                TAU
            } else {
                -TAU
            };
            layout.turn(spin);
        }
    }
    Ok(layout.poses)
}

/// A random spot; with `away_from`, one at least 4 m away and out of its sight when one
/// exists, else the farthest spot.
fn start_cell(
    world: &World,
    grid: &FreeGrid,
    spots: &[usize],
    rng: &mut ChaCha8Rng,
    away_from: Option<Point2<f64>>,
) -> usize {
    let pick = |cands: &[usize], rng: &mut ChaCha8Rng| cands[rng.random_range(0..cands.len())];
    let Some(a) = away_from else {
        return pick(spots, rng);
    };
    let far: Vec<usize> = spots
        .iter()
        .copied()
        .filter(|&i| (grid.centre(i) - a).norm() >= 4.0)
        .collect();
    let hidden: Vec<usize> = far
        .iter()
        .copied()
        .filter(|&i| !world.segment_free(&a, &grid.centre(i), 0.0, true))
        .collect();
    if !hidden.is_empty() {
        return pick(&hidden, rng);
    }
    if !far.is_empty() {
        return pick(&far, rng);
    }
    spots
        .iter()
        .copied()
        .max_by(|&i, &j| {
            (grid.centre(i) - a)
                .norm()
                .total_cmp(&(grid.centre(j) - a).norm())
        })
        .unwrap_or(spots[0])
}

/// The next waypoint: among reachable spots [`MIN_LEG_M`] to [`MAX_LEG_M`] of path away
/// (else those beyond [`MIN_LEG_M`], else any reachable spot), one at random among those at
/// least [`NOVEL_M`] from every place in `visited` (the spacious ones when there are), else
/// among the [`NOVEL_FRACTION`] farthest from them. `None` when no other spot is reachable.
fn next_waypoint(
    grid: &FreeGrid,
    spots: &[usize],
    dist: &[f64],
    visited: &[Point2<f64>],
    rng: &mut ChaCha8Rng,
) -> Option<usize> {
    let reachable: Vec<usize> = spots
        .iter()
        .copied()
        .filter(|&i| dist[i].is_finite() && dist[i] > CELL_M)
        .collect();
    let long: Vec<usize> = reachable
        .iter()
        .copied()
        .filter(|&i| dist[i] >= MIN_LEG_M)
        .collect();
    let near: Vec<usize> = long
        .iter()
        .copied()
        .filter(|&i| dist[i] <= MAX_LEG_M)
        .collect();
    let cands = if !near.is_empty() {
        near
    } else if !long.is_empty() {
        long
    } else {
        reachable
    };
    if cands.is_empty() {
        return None;
    }
    let novelty = |i: usize| {
        visited
            .iter()
            .map(|v| (grid.centre(i) - v).norm())
            .fold(f64::INFINITY, f64::min)
    };
    let mut scored: Vec<(f64, usize)> = cands.iter().map(|&i| (novelty(i), i)).collect();
    let new: Vec<usize> = scored
        .iter()
        .filter(|(n, _)| *n >= NOVEL_M)
        .map(|(_, i)| *i)
        .collect();
    let spacious: Vec<usize> = new.iter().copied().filter(|&i| grid.spacious[i]).collect();
    for pool in [&spacious, &new] {
        if !pool.is_empty() {
            return Some(pool[rng.random_range(0..pool.len())]);
        }
    }
    scored.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let keep = ((scored.len() as f64 * NOVEL_FRACTION).ceil() as usize).clamp(1, scored.len());
    Some(scored[rng.random_range(0..keep)].1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{WorldKind, generate_world};
    use crate::world::{Block, BlockKind, Polygon};
    use rand::SeedableRng;

    fn xy(p: &Rigid3) -> Point2<f64> {
        Point2::from(p.translation.vector.xy())
    }

    fn yaw(p: &Rigid3) -> f64 {
        p.rotation.euler_angles().2
    }

    /// Door openings crossed by the tour's steps.
    fn door_crossings(world: &World, poses: &[Rigid3]) -> usize {
        let cross = |a: Point2<f64>, b: Point2<f64>, c: Point2<f64>, d: Point2<f64>| {
            let o = |p: Point2<f64>, q: Point2<f64>, r: Point2<f64>| {
                (q - p).x * (r - p).y - (q - p).y * (r - p).x
            };
            o(a, b, c) * o(a, b, d) < 0.0 && o(c, d, a) * o(c, d, b) < 0.0
        };
        poses
            .windows(2)
            .map(|w| {
                world
                    .doors
                    .iter()
                    .filter(|door| {
                        let end = door.hinge + door.along * door.width_m;
                        cross(xy(&w[0]), xy(&w[1]), door.hinge, end)
                    })
                    .count()
            })
            .sum()
    }

    #[test]
    fn tours_stay_free_step_small_and_pass_doors() {
        for &kind in WorldKind::ALL {
            let world = generate_world(kind, 5);
            let mut rng = ChaCha8Rng::seed_from_u64(2);
            let poses = tour(&world, 120, &mut rng, None).unwrap();
            assert_eq!(poses.len(), 120, "{kind}");
            for w in poses.windows(2) {
                let (a, b) = (xy(&w[0]), xy(&w[1]));
                assert!((b - a).norm() <= STEP_M + 1e-9, "{kind}: step {a} -> {b}");
                assert!(
                    angle_diff(yaw(&w[0]), yaw(&w[1])).abs() <= TURN_RAD + 1e-9,
                    "{kind}: turn too large"
                );
                assert!(
                    world.segment_free(&a, &b, TOUR_CLEARANCE_M - 1e-6, true),
                    "{kind}: step {a} -> {b} leaves free space"
                );
            }
            if matches!(kind, WorldKind::Rooms | WorldKind::Hotel) {
                assert!(
                    door_crossings(&world, &poses) >= 2,
                    "{kind}: the tour passes fewer than 2 doors"
                );
            }
        }
    }

    #[test]
    fn tours_visit_distant_waypoints_and_spin() {
        let world = generate_world(WorldKind::Rooms, 3);
        let mut spins = 0;
        for seed in 0..6 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let poses = tour(&world, 150, &mut rng, None).unwrap();
            let b = world.bounds().unwrap();
            let xs: Vec<f64> = poses.iter().map(|p| xy(p).x).collect();
            let span = xs.iter().cloned().fold(f64::MIN, f64::max)
                - xs.iter().cloned().fold(f64::MAX, f64::min);
            assert!(
                span > 0.3 * (b.max.x - b.min.x),
                "seed {seed}: the tour spans {span:.1} m only"
            );
            // A spin: 24 consecutive 15-degree turns in place.
            let mut run = 0;
            for w in poses.windows(2) {
                let still = (xy(&w[1]) - xy(&w[0])).norm() < 1e-9;
                let turned = (angle_diff(yaw(&w[0]), yaw(&w[1])).abs() - TURN_RAD).abs() < 1e-6;
                run = if still && turned { run + 1 } else { 0 };
                if run == 24 {
                    spins += 1;
                }
            }
        }
        assert!(spins >= 2, "{spins} spins in 6 tours");
    }

    #[test]
    fn same_seed_same_tour_and_kidnap_starts_elsewhere() {
        let world = generate_world(WorldKind::Hotel, 1);
        let run = |seed| tour(&world, 60, &mut ChaCha8Rng::seed_from_u64(seed), None).unwrap();
        assert_eq!(run(4), run(4));
        assert_ne!(run(4), run(5));
        let a = Point2::new(2.0, 2.5);
        for seed in 0..5 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let poses = tour(&world, 10, &mut rng, Some(a)).unwrap();
            let s = xy(&poses[0]);
            assert!((s - a).norm() >= 4.0, "{s}");
            assert!(!world.segment_free(&a, &s, 0.0, true), "{s} is in sight");
        }
    }

    #[test]
    fn tours_run_on_every_real_floor() {
        let dir = crate::recipe::default_data_dir();
        let text = std::fs::read_to_string(dir.join("fp.json")).unwrap();
        for id in crate::mlstructfp::floor_ids(&text).unwrap() {
            let floor = crate::mlstructfp::real_floor(&text, id).unwrap();
            let world = floor.world;
            let mut rng = ChaCha8Rng::seed_from_u64(id as u64);
            let poses = tour(&world, 150, &mut rng, None).unwrap();
            assert_eq!(poses.len(), 150);
            for w in poses.windows(2) {
                let (a, b) = (xy(&w[0]), xy(&w[1]));
                assert!(
                    world.segment_free(&a, &b, TOUR_CLEARANCE_M - 1e-6, true),
                    "{id}"
                );
            }
            let moved: f64 = poses
                .windows(2)
                .map(|w| (xy(&w[1]) - xy(&w[0])).norm())
                .sum();
            assert!(moved > 12.0, "floor {id}: {moved:.1} m travelled");
        }
    }

    #[test]
    fn too_little_space_is_an_error() {
        let tiny = World {
            name: "closet".into(),
            blocks: vec![
                Block::axis_aligned(0.0, 0.0, 1.2, 0.1, 2.5, BlockKind::Wall),
                Block::axis_aligned(0.0, 1.1, 1.2, 1.2, 2.5, BlockKind::Wall),
                Block::axis_aligned(0.0, 0.0, 0.1, 1.2, 2.5, BlockKind::Wall),
                Block::axis_aligned(1.1, 0.0, 1.2, 1.2, 2.5, BlockKind::Wall),
            ],
            interior: vec![Polygon::rect(0.0, 0.0, 1.2, 1.2)],
            ceiling_m: Some(2.5),
            doors: vec![],
            labels: vec![],
        };
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        assert!(matches!(
            tour(&tiny, 10, &mut rng, None),
            Err(SimError::NoTour { .. })
        ));
        let empty = World {
            blocks: vec![],
            ..tiny
        };
        assert!(matches!(
            tour(&empty, 10, &mut rng, None),
            Err(SimError::NoFreeSpace)
        ));
    }
}
