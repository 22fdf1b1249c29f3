//! Ray casting against the world: oriented boxes (slab test in the box frame), the floor
//! (Z = 0) and the ceiling. Returns the distance along the (not necessarily unit) ray
//! direction, so a camera ray with optical-z component 1 gives the depth directly, and with
//! [`cast_hit`] the surface that was hit (its outward normal and kind, for shading).

use super::world::{Block, BlockKind, World};
use nalgebra::{Point3, Vector3};

/// What a ray hit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Surface {
    /// The floor (Z = 0).
    Floor,
    /// The ceiling.
    Ceiling,
    /// A face of a block of this kind.
    Block(BlockKind),
}

/// The first hit of a ray: its parameter, the outward unit normal of the face (map frame)
/// and the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Ray parameter (the depth for a camera ray with optical-z component 1).
    pub t: f64,
    /// Outward unit normal of the face hit, map frame.
    pub normal: Vector3<f64>,
    /// What was hit.
    pub surface: Surface,
}

/// Ray parameter of the first hit of `origin + t * dir` (t > 0) with `block`.
pub fn hit_block(block: &Block, origin: &Point3<f64>, dir: &Vector3<f64>) -> Option<f64> {
    hit_block_face(block, origin, dir).map(|(t, _)| t)
}

/// [`hit_block`] with the outward unit normal (map frame) of the face entered.
pub fn hit_block_face(
    block: &Block,
    origin: &Point3<f64>,
    dir: &Vector3<f64>,
) -> Option<(f64, Vector3<f64>)> {
    let (s, c) = block.yaw_rad.sin_cos();
    let d = origin.xy() - block.centre;
    let o = [c * d.x + s * d.y, -s * d.x + c * d.y, origin.z];
    let v = [c * dir.x + s * dir.y, -s * dir.x + c * dir.y, dir.z];
    let lo = [-block.half_m.x, -block.half_m.y, block.z_min_m];
    let hi = [block.half_m.x, block.half_m.y, block.z_max_m];
    let (mut t_in, mut t_out) = (f64::NEG_INFINITY, f64::INFINITY);
    // The slab whose entry is `t_in`, and the sign of the ray along that axis.
    let mut entry = (2, 1.0);
    for k in 0..3 {
        if v[k].abs() < 1e-12 {
            if o[k] < lo[k] || o[k] > hi[k] {
                return None;
            }
            continue;
        }
        let (a, b) = ((lo[k] - o[k]) / v[k], (hi[k] - o[k]) / v[k]);
        let near = a.min(b);
        if near > t_in {
            entry = (k, v[k].signum());
        }
        t_in = t_in.max(near);
        t_out = t_out.min(a.max(b));
    }
    if !(t_in <= t_out && t_in > 1e-9) {
        return None;
    }
    // The entered face faces against the ray; block axes x, y are (c, s) and (-s, c).
    let (k, sign) = entry;
    let normal = match k {
        0 => Vector3::new(-sign * c, -sign * s, 0.0),
        1 => Vector3::new(sign * s, -sign * c, 0.0),
        _ => Vector3::new(0.0, 0.0, -sign),
    };
    Some((t_in, normal))
}

/// The blocks a ray from near `origin` can hit within `range_m` (a per-view cull).
pub fn blocks_near<'w>(world: &'w World, origin: &Point3<f64>, range_m: f64) -> Vec<&'w Block> {
    world
        .blocks
        .iter()
        .filter(|b| (b.centre - origin.xy()).norm() - b.radius_m() <= range_m)
        .collect()
}

/// First hit among `blocks`, the floor and the ceiling (`None`: the ray escapes).
pub fn cast(
    blocks: &[&Block],
    ceiling_m: Option<f64>,
    origin: &Point3<f64>,
    dir: &Vector3<f64>,
) -> Option<f64> {
    cast_hit(blocks, ceiling_m, origin, dir).map(|h| h.t)
}

/// [`cast`] with the surface hit. Of equally near surfaces the first in the order floor,
/// ceiling, `blocks` is reported.
pub fn cast_hit(
    blocks: &[&Block],
    ceiling_m: Option<f64>,
    origin: &Point3<f64>,
    dir: &Vector3<f64>,
) -> Option<Hit> {
    let mut best = Hit {
        t: f64::INFINITY,
        normal: Vector3::z(),
        surface: Surface::Floor,
    };
    if dir.z < -1e-12 {
        best.t = -origin.z / dir.z;
    }
    if let Some(h) = ceiling_m {
        if dir.z > 1e-12 {
            let t = (h - origin.z) / dir.z;
            if t < best.t {
                best = Hit {
                    t,
                    normal: -Vector3::z(),
                    surface: Surface::Ceiling,
                };
            }
        }
    }
    for b in blocks {
        if let Some((t, normal)) = hit_block_face(b, origin, dir) {
            if t < best.t {
                best = Hit {
                    t,
                    normal,
                    surface: Surface::Block(b.kind),
                };
            }
        }
    }
    (best.t.is_finite() && best.t > 0.0).then_some(best)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_of_a_known_wall() {
        // A wall whose near face is at x = 4 m.
        let wall = Block::axis_aligned(4.0, -5.0, 4.2, 5.0, 3.0, BlockKind::Wall);
        let o = Point3::new(1.0, 0.0, 1.0);
        let t = hit_block(&wall, &o, &Vector3::new(1.0, 0.0, 0.0)).unwrap();
        assert!((t - 3.0).abs() < 1e-12);
        // A slanted ray with x component 1: t is still the x distance.
        let t = hit_block(&wall, &o, &Vector3::new(1.0, 0.5, 0.1)).unwrap();
        assert!((t - 3.0).abs() < 1e-12);
        assert!(hit_block(&wall, &o, &Vector3::new(-1.0, 0.0, 0.0)).is_none());
        // Over the wall: the ceiling at 2.5 m is hit first.
        let up = Vector3::new(1.0, 0.0, 1.0);
        assert!((cast(&[&wall], Some(2.5), &o, &up).unwrap() - 1.5).abs() < 1e-12);
        assert!(cast(&[], None, &o, &Vector3::new(1.0, 0.0, 0.2)).is_none());
        assert!((cast(&[], None, &o, &Vector3::new(1.0, 0.0, -0.5)).unwrap() - 2.0).abs() < 1e-12);
    }

    #[test]
    fn rotated_wall() {
        let wall = Block {
            yaw_rad: std::f64::consts::FRAC_PI_2,
            ..Block::axis_aligned(-1.0, -0.1, 1.0, 0.1, 3.0, BlockKind::Wall)
        };
        // Now it spans y in [-1, 1], x in [-0.1, 0.1].
        let t = hit_block(
            &wall,
            &Point3::new(-2.0, 0.5, 1.0),
            &Vector3::new(1.0, 0.0, 0.0),
        )
        .unwrap();
        assert!((t - 1.9).abs() < 1e-9);
    }
}
