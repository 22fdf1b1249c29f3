//! Camera trajectories in free space: a ground robot (camera at a fixed height, small roll
//! and pitch), a handheld walk (head height, looking around, more tilt), an exterior
//! loop around the building looking at its facade, and photo spins (views turning in place at
//! a few open spots, the same turns at every spot). Steps never cross a wall: every step's
//! segment is checked against the blocks with a clearance.

use super::SimError;
use super::sensor::gaussian;
use super::tour::tour;
use super::world::World;
use fpl_core::frames::rigid::Rigid3;
use nalgebra::{Matrix3, Point2, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Distance kept from every block, metres.
pub const CLEARANCE_M: f64 = 0.45;

fpl_core::named_enum! {
    /// How the camera moves.
    pub enum TrajectoryKind ("trajectory") {
        /// A ground robot: camera 1 m up, roll/pitch under 2 degrees, 0.35 m per view.
        Robot = "robot",
        /// A person walking: camera about 1.5 m up, looking around, tilt up to 8 degrees.
        Handheld = "handheld",
        /// A loop around the outside of the building, looking at it.
        Exterior = "exterior",
        /// A ground robot (mounted like `robot`) touring several rooms through the doors,
        /// spinning in place at some waypoints; a view every 0.35 m or 15 degrees
        /// ([`super::tour`]).
        Tour = "tour",
        /// Photo spins: at each of a few spots at least [`SPIN_CLEARANCE_M`] from every
        /// block, a group of views turning in place about gravity by a constant yaw step of
        /// 360 degrees / views per spot (the robot mount, no roll; the views of a group have
        /// the same relative poses at every spot). [`spins`].
        Spins = "spins",
    }
}

/// Views per spot of a `spins` trajectory, unless told otherwise.
pub const DEFAULT_SPIN_VIEWS: usize = 10;
/// Distance from every block of a spin's spot, metres (where the building has such spots;
/// else [`CLEARANCE_M`] + 0.2).
pub const SPIN_CLEARANCE_M: f64 = 1.0;

/// A trajectory: `map_from_base` per view and the fixed camera mount.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// The base (robot or walker, on the floor under the camera) in the map, per view.
    pub map_from_base: Vec<Rigid3>,
    /// The camera optical frame in the base.
    pub base_from_camera: Rigid3,
}

impl Trajectory {
    /// The camera in the map at view `i`.
    pub fn map_from_camera(&self, i: usize) -> Option<Rigid3> {
        self.map_from_base.get(i).map(|b| b * self.base_from_camera)
    }
}

/// The optical frame (z forward, x right, y down) on a base looking along base x, at
/// `height_m`, pitched down by `pitch_down_rad`.
pub fn camera_mount(height_m: f64, pitch_down_rad: f64) -> Rigid3 {
    let optical = Rotation3::from_matrix_unchecked(Matrix3::new(
        0.0, 0.0, 1.0, //
        -1.0, 0.0, 0.0, //
        0.0, -1.0, 0.0,
    ));
    let pitch = Rotation3::from_axis_angle(&Vector3::y_axis(), pitch_down_rad);
    Rigid3::from_parts(
        Translation3::new(0.1, 0.0, height_m),
        UnitQuaternion::from_rotation_matrix(&(pitch * optical)),
    )
}

fn base_pose(p: Point2<f64>, yaw: f64, roll: f64, pitch: f64) -> Rigid3 {
    Rigid3::from_parts(
        Translation3::new(p.x, p.y, 0.0),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    )
}

/// A trajectory of `views` views of `kind` through `world`.
pub fn make_trajectory(
    world: &World,
    kind: TrajectoryKind,
    views: usize,
    rng: &mut ChaCha8Rng,
) -> Result<Trajectory, SimError> {
    match kind {
        TrajectoryKind::Robot => walk(world, views, rng, ROBOT, camera_mount(1.0, 0.05)),
        TrajectoryKind::Handheld => walk(world, views, rng, HANDHELD, camera_mount(1.5, 0.15)),
        TrajectoryKind::Exterior => exterior(world, views, rng),
        TrajectoryKind::Tour => Ok(Trajectory {
            map_from_base: tour(world, views, rng, None)?,
            base_from_camera: camera_mount(1.0, 0.05),
        }),
        TrajectoryKind::Spins => spins(world, views, DEFAULT_SPIN_VIEWS, rng),
    }
}

/// A `spins` trajectory: `views / per_spot` spots (`views` must be a multiple of
/// `per_spot`), each the farthest from the spots before it among 32 random open places;
/// at each spot `per_spot` views with yaw `yaw_0 + k * 360 / per_spot` degrees,
/// `k = 0 .. per_spot - 1` (`yaw_0` random per spot), no roll or pitch of the base, the
/// camera on the robot mount (1 m up, pitched 0.05 rad down).
pub fn spins(
    world: &World,
    views: usize,
    per_spot: usize,
    rng: &mut ChaCha8Rng,
) -> Result<Trajectory, SimError> {
    if per_spot == 0 || views % per_spot != 0 {
        return Err(SimError::InvalidSetting {
            name: "spin_views",
            reason: format!("{views} views are not whole spins of {per_spot} views"),
        });
    }
    let mut spots: Vec<(Point2<f64>, f64)> = Vec::new();
    for _ in 0..views / per_spot {
        let taken: Vec<Point2<f64>> = spots.iter().map(|(p, _)| *p).collect();
        let spot = open_spot(world, rng, &taken)?;
        let yaw0: f64 = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        spots.push((spot, yaw0));
    }
    Ok(spins_at(&spots, per_spot))
}

/// Photo spins at given `(spot, first yaw)` pairs: `per_spot` views per spot, yaw step
/// `360 / per_spot` degrees, no roll or pitch of the base, the robot mount (as [`spins`]).
pub fn spins_at(spots: &[(Point2<f64>, f64)], per_spot: usize) -> Trajectory {
    let step = std::f64::consts::TAU / per_spot.max(1) as f64;
    let map_from_base = spots
        .iter()
        .flat_map(|&(spot, yaw0)| {
            (0..per_spot).map(move |k| base_pose(spot, yaw0 + step * k as f64, 0.0, 0.0))
        })
        .collect();
    Trajectory {
        map_from_base,
        base_from_camera: camera_mount(1.0, 0.05),
    }
}

/// Among 32 random places inside the building [`SPIN_CLEARANCE_M`] from every block (else
/// [`CLEARANCE_M`] + 0.2), the farthest from `taken`.
fn open_spot(
    world: &World,
    rng: &mut ChaCha8Rng,
    taken: &[Point2<f64>],
) -> Result<Point2<f64>, SimError> {
    let b = world.bounds().ok_or(SimError::NoFreeSpace)?;
    for clearance in [SPIN_CLEARANCE_M, CLEARANCE_M + 0.2] {
        let mut best: Option<(f64, Point2<f64>)> = None;
        let mut found = 0;
        for _ in 0..20_000 {
            let p = Point2::new(
                rng.random_range(b.min.x..b.max.x.max(b.min.x + 1e-6)),
                rng.random_range(b.min.y..b.max.y.max(b.min.y + 1e-6)),
            );
            if !world.is_free_inside(&p, clearance) {
                continue;
            }
            let d = taken
                .iter()
                .map(|q| (p - q).norm())
                .fold(f64::INFINITY, f64::min);
            if best.is_none_or(|(bd, _)| d > bd) {
                best = Some((d, p));
            }
            found += 1;
            if found == 32 {
                break;
            }
        }
        if let Some((_, p)) = best {
            return Ok(p);
        }
    }
    Err(SimError::NoFreeSpace)
}

/// Where a kidnapped robot goes on: `views` more views of `kind`, starting at least 4 m from
/// `away_from` and, where the building allows, out of its sight (another room). Walks retry
/// their random start; exterior loops cannot be kidnapped.
pub fn trajectory_away_from(
    world: &World,
    kind: TrajectoryKind,
    views: usize,
    rng: &mut ChaCha8Rng,
    away_from: Point2<f64>,
) -> Result<Trajectory, SimError> {
    match kind {
        TrajectoryKind::Tour => Ok(Trajectory {
            map_from_base: tour(world, views, rng, Some(away_from))?,
            base_from_camera: camera_mount(1.0, 0.05),
        }),
        TrajectoryKind::Exterior => Err(SimError::InvalidSetting {
            name: "kidnap_at_view",
            reason: "an exterior loop cannot be kidnapped".into(),
        }),
        TrajectoryKind::Spins => Err(SimError::InvalidSetting {
            name: "kidnap_at_view",
            reason: "photo spins cannot be kidnapped".into(),
        }),
        TrajectoryKind::Robot | TrajectoryKind::Handheld => {
            let mut best: Option<(f64, Trajectory)> = None;
            for _ in 0..50 {
                let t = make_trajectory(world, kind, views, rng)?;
                let Some(first) = t.map_from_base.first() else {
                    return Ok(t);
                };
                let s = Point2::from(first.translation.vector.xy());
                let far = (s - away_from).norm();
                if far >= 4.0 && !world.segment_free(&away_from, &s, 0.0, true) {
                    return Ok(t);
                }
                if best.as_ref().is_none_or(|(d, _)| far > *d) {
                    best = Some((far, t));
                }
            }
            best.map(|(_, t)| t).ok_or(SimError::NoFreeSpace)
        }
    }
}

fn start_point(world: &World, rng: &mut ChaCha8Rng) -> Result<Point2<f64>, SimError> {
    let b = world.bounds().ok_or(SimError::NoFreeSpace)?;
    for _ in 0..5000 {
        let p = Point2::new(
            rng.random_range(b.min.x..b.max.x.max(b.min.x + 1e-6)),
            rng.random_range(b.min.y..b.max.y.max(b.min.y + 1e-6)),
        );
        if world.is_free_inside(&p, CLEARANCE_M + 0.2) {
            return Ok(p);
        }
    }
    Err(SimError::NoFreeSpace)
}

/// How a walk moves between views.
#[derive(Debug, Clone, Copy)]
struct Gait {
    /// Travel between consecutive views, m.
    step_m: f64,
    /// Scale of the random roll and pitch, rad.
    tilt_rad: f64,
    /// Amplitude of the look-around (the camera pans left and right of the heading), rad.
    look_rad: f64,
}

/// A ground robot keyframing every 0.6 m and panning +/- 60 degrees as it explores (suite
/// version 2; version 1 stepped 0.35 m with +/- 41 degrees, so a 10-view chunk often saw one
/// room corner only).
const ROBOT: Gait = Gait {
    step_m: 0.6,
    tilt_rad: 0.03,
    look_rad: 1.05,
};
/// A person walking with a phone, looking around more and tilting more.
const HANDHELD: Gait = Gait {
    step_m: 0.6,
    tilt_rad: 0.12,
    look_rad: 1.2,
};

/// A random walk inside the building.
fn walk(
    world: &World,
    views: usize,
    rng: &mut ChaCha8Rng,
    gait: Gait,
    base_from_camera: Rigid3,
) -> Result<Trajectory, SimError> {
    let Gait {
        step_m,
        tilt_rad,
        look_rad,
    } = gait;
    let mut p = start_point(world, rng)?;
    let mut heading: f64 = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
    let mut out = Vec::with_capacity(views);
    for i in 0..views {
        let look = look_rad * (0.9 * i as f64).sin();
        let roll = 0.3 * tilt_rad * gaussian(rng);
        let pitch = 0.3 * tilt_rad * gaussian(rng);
        out.push(base_pose(p, heading + look, roll, pitch));
        heading += 0.25 * gaussian(rng);
        for attempt in 0..40 {
            let dir = Vector2::new(heading.cos(), heading.sin());
            let q = p + dir * step_m;
            if world.segment_free(&p, &q, CLEARANCE_M, true) {
                p = q;
                break;
            }
            heading += rng.random_range(0.4..std::f64::consts::PI)
                * if attempt % 2 == 0 { 1.0 } else { -1.0 };
        }
    }
    Ok(Trajectory {
        map_from_base: out,
        base_from_camera,
    })
}

/// A loop around the building's bounds, 3-5 m out, looking at its centre.
fn exterior(world: &World, views: usize, rng: &mut ChaCha8Rng) -> Result<Trajectory, SimError> {
    let b = world.bounds().ok_or(SimError::NoFreeSpace)?;
    let c = b.centre();
    let gap = rng.random_range(3.0..5.0);
    let (rx, ry) = (
        (b.max.x - b.min.x) / 2.0 + gap,
        (b.max.y - b.min.y) / 2.0 + gap,
    );
    let perimeter = std::f64::consts::PI * (rx + ry);
    let step = 0.6 / perimeter * std::f64::consts::TAU;
    let theta0: f64 = rng.random_range(0.0..std::f64::consts::TAU);
    let mut out = Vec::with_capacity(views);
    for i in 0..views {
        let t = theta0 + step * i as f64;
        let mut p = Point2::new(c.x + rx * t.cos(), c.y + ry * t.sin());
        // Out of any block (an exterior world has none out here, but be safe).
        let mut k = 0;
        while !world.is_clear(&p, CLEARANCE_M) && k < 50 {
            p += (p - c).normalize() * 0.2;
            k += 1;
        }
        let to_centre = c - p;
        let yaw = to_centre.y.atan2(to_centre.x) + 0.35 * gaussian(rng);
        out.push(base_pose(
            p,
            yaw,
            0.01 * gaussian(rng),
            0.01 * gaussian(rng),
        ));
    }
    Ok(Trajectory {
        map_from_base: out,
        base_from_camera: camera_mount(1.5, 0.0),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{WorldKind, generate_world};
    use rand::SeedableRng;

    #[test]
    fn walks_stay_in_free_space() {
        for &kind in WorldKind::ALL {
            let world = generate_world(kind, 3);
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            let t = make_trajectory(&world, TrajectoryKind::Robot, 30, &mut rng).unwrap();
            assert_eq!(t.map_from_base.len(), 30);
            for (a, b) in t.map_from_base.iter().zip(t.map_from_base.iter().skip(1)) {
                let (pa, pb) = (a.translation.vector.xy(), b.translation.vector.xy());
                assert!(
                    world.segment_free(
                        &Point2::from(pa),
                        &Point2::from(pb),
                        CLEARANCE_M - 1e-6,
                        true
                    ),
                    "{kind}: step {pa:?} -> {pb:?} leaves free space"
                );
            }
        }
    }

    #[test]
    fn exterior_stays_outside() {
        let world = generate_world(WorldKind::Hall, 2);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let t = make_trajectory(&world, TrajectoryKind::Exterior, 20, &mut rng).unwrap();
        for pose in &t.map_from_base {
            let p = Point2::from(pose.translation.vector.xy());
            assert!(!world.interior.iter().any(|poly| poly.contains(&p)));
        }
    }

    #[test]
    fn spins_turn_alike_at_every_spot_in_open_space() {
        for &kind in WorldKind::ALL {
            let world = generate_world(kind, 4);
            let mut rng = ChaCha8Rng::seed_from_u64(7);
            let n = 10;
            let t = make_trajectory(&world, TrajectoryKind::Spins, 3 * n, &mut rng).unwrap();
            assert_eq!(t.map_from_base.len(), 3 * n);
            let cams: Vec<Rigid3> = (0..3 * n).map(|i| t.map_from_camera(i).unwrap()).collect();
            let group0: Vec<Rigid3> = (0..n).map(|i| cams[0].inverse() * cams[i]).collect();
            for spot in 0..3 {
                let base = &t.map_from_base[spot * n];
                let p = Point2::from(base.translation.vector.xy());
                assert!(world.is_free_inside(&p, CLEARANCE_M + 0.2), "{kind}: {p}");
                let c0 = cams[spot * n];
                for (k, want) in group0.iter().enumerate() {
                    let b = &t.map_from_base[spot * n + k];
                    assert!((b.translation.vector - base.translation.vector).norm() < 1e-12);
                    let rel = c0.inverse() * cams[spot * n + k];
                    assert!(
                        (rel.translation.vector - want.translation.vector).norm() < 1e-9,
                        "{kind}: spot {spot} view {k}"
                    );
                    assert!(rel.rotation.angle_to(&want.rotation) < 1e-9);
                    // Each step turns by 36 degrees about gravity: no roll or pitch.
                    let (roll, pitch, _) = b.rotation.euler_angles();
                    assert!(roll.abs() < 1e-12 && pitch.abs() < 1e-12);
                }
                let step = t.map_from_base[spot * n].rotation.inverse()
                    * t.map_from_base[spot * n + 1].rotation;
                assert!((step.angle() - 36f64.to_radians()).abs() < 1e-9);
            }
            // The spots are apart.
            let spot = |i: usize| t.map_from_base[i * n].translation.vector.xy();
            assert!((spot(0) - spot(1)).norm() > 0.5, "{kind}");
        }
        let world = generate_world(WorldKind::Rooms, 4);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        assert!(matches!(
            spins(&world, 25, 10, &mut rng),
            Err(SimError::InvalidSetting { .. })
        ));
    }
}
