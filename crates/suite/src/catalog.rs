//! The named suites (version [`SUITE_VERSION`]: change it whenever a recipe changes, so
//! tables of different versions are never compared). Each has >= 20 scenes, seeded by the
//! suite and the scene index.
//!
//! - `indoor`: rooms, halls, churches; robot and handheld; 10-view chunks; known scale.
//! - `unknown-scale`: the same kinds with `alignment.known_scale: false`.
//! - `single-view`: one view per chunk (the hardest case of method.md §1.7).
//! - `exterior`: loops around buildings, no ceiling, far background.
//! - `real-drawings`: the MLStructFP plans (real drawings, walls extruded).
//! - `ambiguous`: hotel rows of identical rooms and near-symmetric halls.
//!
//! Localization over time (robot tours, [`TrajectoryKind::Tour`], with drifting odometry;
//! scenes alternate between [`Split::Train`] and [`Split::HeldOut`], whose building, style,
//! camera and seed come from [`super::split`]; views per chunk and depth noise vary):
//! - `tracking`: tours of 100-150 views, 10-view chunks, known scale.
//! - `kidnap`: tours of 120-150 views, carried to another room half way.
//! - `wrong-floorplan`: tours of 60-80 views over a building whose drawing is another's.
//!
//! [`GATE_SUITE`] (`tours-ci`, not in `all`): the first scenes of `tracking` (both sides, cut to
//! [`GATE_TOUR_VIEWS`] views) and of `wrong-floorplan`, small enough for the test command.

use super::SuiteError;
use super::split::{HELD_OUT_REAL_FLOORS, HELD_OUT_WORLDS, Split, TRAIN_WORLDS};
use fpl_sim::recipe::{Recipe, WorldChoice, default_data_dir};
use fpl_sim::sensor::DepthNoise;
use fpl_sim::{OdometryNoise, OtherBuilding, STYLE_NAMES, SceneOptions, TrajectoryKind, WorldKind};
use std::path::Path;

/// The catalog's version.
pub const SUITE_VERSION: u32 = 3;

/// The suite names.
pub const SUITE_NAMES: [&str; 9] = [
    "indoor",
    "unknown-scale",
    "single-view",
    "exterior",
    "real-drawings",
    "ambiguous",
    "tracking",
    "kidnap",
    "wrong-floorplan",
];

/// The suites of localization over time (tours on the train / held-out split).
pub const TOUR_SUITES: [&str; 3] = ["tracking", "kidnap", "wrong-floorplan"];

/// The tour suite CI runs (`tests/tour_gate.rs`): a few scenes of the tour suites.
pub const GATE_SUITE: &str = "tours-ci";
/// Tracking tours of the gate: the first this many scenes of `tracking` ...
pub const GATE_TRACKING_TOURS: usize = 4;
/// ... cut to this many views.
pub const GATE_TOUR_VIEWS: usize = 80;
/// Wrong-floorplan tours of the gate: the first this many scenes of `wrong-floorplan`.
pub const GATE_WRONG_FLOORPLAN_TOURS: usize = 2;

/// Depth images at least this wide are read every [`WIDE_DEPTH_STRIDE_PX`] pixels.
const WIDE_CAMERA_PX: u32 = 640;
/// `reconstruction.depth_stride_px` of the wide cameras.
const WIDE_DEPTH_STRIDE_PX: u32 = 4;

/// The MLStructFP floors of `real-drawings` (fp.json ids).
pub const REAL_FLOORS: [i64; 7] = [302, 748, 848, 966, 1058, 1059, 1060];

/// Scenes per suite.
pub const SCENES_PER_SUITE: usize = 20;

/// One scene of a suite.
#[derive(Debug, Clone, PartialEq)]
pub struct SuiteScene {
    /// `<suite>-<index>-<world>`.
    pub name: String,
    /// What to simulate.
    pub recipe: Recipe,
    /// Its side of the train / held-out split (`None`: the suite predates the split).
    pub split: Option<Split>,
}

fn base(
    seed: u64,
    world: WorldChoice,
    style: &str,
    trajectory: TrajectoryKind,
    data_dir: &Path,
) -> Recipe {
    Recipe {
        world,
        style: style.into(),
        options: SceneOptions {
            trajectory,
            views: 20,
            max_views: 10,
            known_scale: true,
            seed,
            ..SceneOptions::default()
        },
        data_dir: data_dir.to_path_buf(),
    }
}

/// The scenes of suite `name` (`data_dir`: the MLStructFP folder; `None` = default).
pub fn suite_scenes(name: &str, data_dir: Option<&Path>) -> Result<Vec<SuiteScene>, SuiteError> {
    if name == GATE_SUITE {
        let mut scenes: Vec<SuiteScene> = suite_scenes("tracking", data_dir)?
            .into_iter()
            .take(GATE_TRACKING_TOURS)
            .collect();
        for s in &mut scenes {
            s.recipe.options.views = s.recipe.options.views.min(GATE_TOUR_VIEWS);
        }
        scenes.extend(
            suite_scenes("wrong-floorplan", data_dir)?
                .into_iter()
                .take(GATE_WRONG_FLOORPLAN_TOURS),
        );
        for s in &mut scenes {
            s.name = format!("{GATE_SUITE}-{}", s.name);
        }
        return Ok(scenes);
    }
    let data_dir = data_dir.map_or_else(default_data_dir, Path::to_path_buf);
    let suite_index =
        SUITE_NAMES
            .iter()
            .position(|n| *n == name)
            .ok_or_else(|| SuiteError::UnknownSuite {
                name: name.into(),
                choices: SUITE_NAMES.join(", "),
            })?;
    if TOUR_SUITES.contains(&name) {
        return Ok((0..SCENES_PER_SUITE)
            .map(|i| tour_scene(name, suite_index as u64 + 1, i, &data_dir))
            .collect());
    }
    let indoor = [WorldKind::Rooms, WorldKind::Hall, WorldKind::Church];
    let ambiguous = [WorldKind::Hotel, WorldKind::Symmetric];
    let walks = [TrajectoryKind::Robot, TrajectoryKind::Handheld];
    let n = if name == "real-drawings" {
        3 * REAL_FLOORS.len()
    } else {
        SCENES_PER_SUITE
    };
    let mut scenes = Vec::with_capacity(n);
    for i in 0..n {
        let seed = (suite_index as u64 + 1) * 1000 + i as u64;
        let style = STYLE_NAMES[i % STYLE_NAMES.len()];
        let walk = walks[i % 2];
        let pick = |kinds: &[WorldKind]| WorldChoice::Generated(kinds[i % kinds.len()]);
        let mut recipe = match name {
            "indoor" | "unknown-scale" | "single-view" => {
                base(seed, pick(&indoor), style, walk, &data_dir)
            }
            "exterior" => base(
                seed,
                pick(&[
                    WorldKind::Rooms,
                    WorldKind::Hall,
                    WorldKind::Church,
                    WorldKind::Symmetric,
                ]),
                style,
                TrajectoryKind::Exterior,
                &data_dir,
            ),
            "real-drawings" => base(
                seed,
                WorldChoice::Real {
                    floor_id: REAL_FLOORS[i % REAL_FLOORS.len()],
                },
                "plain",
                TrajectoryKind::Robot,
                &data_dir,
            ),
            _ => base(seed, pick(&ambiguous), style, walk, &data_dir),
        };
        // These suites measure one chunk at a time (the tour suites measure the robot mode).
        recipe
            .options
            .extra_params
            .push(("tracker.enabled".into(), "false".into()));
        match name {
            "unknown-scale" => recipe.options.known_scale = false,
            "single-view" => {
                recipe.options.max_views = 1;
                recipe.options.views = 10;
            }
            _ => {}
        }
        let world = recipe.world.to_string().replace(':', "-");
        scenes.push(SuiteScene {
            name: format!("{name}-{i:02}-{world}"),
            recipe,
            split: None,
        });
    }
    Ok(scenes)
}

/// The drifting odometry of tour scene `j`: 1-3 % scale error, 0.005-0.02 rad/m yaw bias
/// (opposite signs), random yaw and translation noise, 1 % turn error.
pub fn tour_odometry(j: usize) -> OdometryNoise {
    let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
    OdometryNoise {
        scale_error: sign * [0.01, 0.02, 0.03][j % 3],
        yaw_bias_rad_per_m: -sign * [0.005, 0.01, 0.02][(j / 3) % 3],
        yaw_bias_jitter: 0.3,
        yaw_sigma_rad_per_sqrt_m: 0.005,
        translation_sigma_m_per_sqrt_m: 0.01,
        turn_scale_error: sign * 0.01,
    }
}

/// Another building of the same side of the split for scene `j`: the next real floor for a
/// real one, else the next generated kind of the side with another seed.
pub fn other_building(split: Split, suite: u64, j: usize) -> OtherBuilding {
    let seed = split.seed(suite, j + 5_000);
    let world = match split.world(j) {
        WorldChoice::Real { floor_id } => {
            let k = HELD_OUT_REAL_FLOORS
                .iter()
                .position(|&f| f == floor_id)
                .unwrap_or(0);
            WorldChoice::Real {
                floor_id: HELD_OUT_REAL_FLOORS[(k + 1) % HELD_OUT_REAL_FLOORS.len()],
            }
        }
        WorldChoice::Generated(kind) => {
            let kinds: &[WorldKind] = match split {
                Split::Train => &TRAIN_WORLDS,
                Split::HeldOut => &HELD_OUT_WORLDS,
            };
            let k = kinds.iter().position(|&w| w == kind).unwrap_or(0);
            WorldChoice::Generated(kinds[(k + 1) % kinds.len()])
        }
    };
    OtherBuilding { world, seed }
}

/// Scene `i` of a tour suite: even scenes train, odd ones held out (`j = i / 2` on the side).
fn tour_scene(name: &str, suite: u64, i: usize, data_dir: &Path) -> SuiteScene {
    let split = if i % 2 == 0 {
        Split::Train
    } else {
        Split::HeldOut
    };
    let j = i / 2;
    let world = split.world(j);
    let camera = split.camera(j);
    let mut options = SceneOptions {
        trajectory: TrajectoryKind::Tour,
        views: 100 + 10 * (j % 6),
        max_views: 10,
        known_scale: true,
        camera,
        noise: DepthNoise {
            relative_sigma: [0.005, 0.01][j % 2],
            dropout: [0.02, 0.05][(j / 2) % 2],
            ..DepthNoise::default()
        },
        odometry: tour_odometry(j),
        seed: split.seed(suite, j),
        ..SceneOptions::default()
    };
    if camera.width_px >= WIDE_CAMERA_PX {
        options.extra_params.push((
            "reconstruction.depth_stride_px".into(),
            WIDE_DEPTH_STRIDE_PX.to_string(),
        ));
    }
    match name {
        "kidnap" => {
            options.views = 120 + 10 * (j % 4);
            options.max_views = [8, 10, 12][j % 3];
            options.kidnap_at_view = Some(options.views / 2);
        }
        "wrong-floorplan" => {
            options.views = 60 + 10 * (j % 3);
            options.max_views = [8, 10, 12][j % 3];
            options.wrong_floorplan = Some(other_building(split, suite, j));
        }
        _ => {}
    }
    let label = world.to_string().replace(':', "-");
    SuiteScene {
        name: format!("{name}-{i:02}-{split}-{label}"),
        recipe: Recipe {
            world,
            style: split.style(j).into(),
            options,
            data_dir: data_dir.to_path_buf(),
        },
        split: Some(split),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_suite_has_at_least_20_distinct_scenes() {
        for name in SUITE_NAMES {
            let scenes = suite_scenes(name, None).unwrap();
            assert!(scenes.len() >= 20, "{name}");
            let mut names: Vec<_> = scenes.iter().map(|s| s.name.clone()).collect();
            names.dedup();
            assert_eq!(names.len(), scenes.len());
        }
        assert!(suite_scenes("nope", None).is_err());
        let single = suite_scenes("single-view", None).unwrap();
        assert!(single.iter().all(|s| s.recipe.options.max_views == 1));
        let unknown = suite_scenes("unknown-scale", None).unwrap();
        assert!(unknown.iter().all(|s| !s.recipe.options.known_scale));
    }

    #[test]
    fn tour_suites_split_half_and_half_with_the_split_s_choices() {
        for name in TOUR_SUITES {
            let scenes = suite_scenes(name, None).unwrap();
            assert!(scenes.len() >= 20);
            let train = scenes
                .iter()
                .filter(|s| s.split == Some(Split::Train))
                .count();
            assert_eq!(2 * train, scenes.len(), "{name}");
            for s in &scenes {
                let split = s.split.unwrap();
                let o = &s.recipe.options;
                assert_eq!(o.trajectory, TrajectoryKind::Tour);
                assert!(!o.odometry.is_exact() && o.known_scale);
                // Each side's world, style, camera and seed are its own.
                let j = (0..100)
                    .find(|&j| {
                        split.seed(
                            SUITE_NAMES.iter().position(|n| *n == name).unwrap() as u64 + 1,
                            j,
                        ) == o.seed
                    })
                    .unwrap();
                assert_eq!(s.recipe.world, split.world(j), "{}", s.name);
                assert_eq!(s.recipe.style, split.style(j));
                assert_eq!(o.camera, split.camera(j));
                match name {
                    "tracking" => {
                        assert!((100..=150).contains(&o.views) && o.max_views == 10)
                    }
                    "kidnap" => assert_eq!(o.kidnap_at_view, Some(o.views / 2)),
                    _ => {
                        let other = o.wrong_floorplan.as_ref().unwrap();
                        assert_ne!(other.world, s.recipe.world);
                        // The other building is from the same side.
                        let side = |w: &WorldChoice| (0..60).any(|k| split.world(k) == *w);
                        assert!(side(&other.world), "{}: {}", s.name, other.world);
                    }
                }
            }
            let cameras: std::collections::BTreeSet<u32> = scenes
                .iter()
                .map(|s| s.recipe.options.camera.width_px)
                .collect();
            assert!(cameras.len() >= 3, "{name}: {cameras:?}");
        }
    }

    #[test]
    fn the_gate_suite_is_the_first_tours_of_both_sides_cut_short() {
        let gate = suite_scenes(GATE_SUITE, None).unwrap();
        let tracking = suite_scenes("tracking", None).unwrap();
        assert_eq!(gate.len(), GATE_TRACKING_TOURS + GATE_WRONG_FLOORPLAN_TOURS);
        for (g, t) in gate.iter().zip(&tracking).take(GATE_TRACKING_TOURS) {
            assert_eq!(g.recipe.world, t.recipe.world);
            assert_eq!(g.recipe.options.seed, t.recipe.options.seed);
            assert_eq!(g.recipe.options.views, GATE_TOUR_VIEWS);
        }
        let sides: std::collections::HashSet<_> = gate.iter().map(|s| s.split).collect();
        assert_eq!(sides.len(), 2);
        assert_eq!(
            gate.iter()
                .filter(|s| s.recipe.options.wrong_floorplan.is_some())
                .count(),
            GATE_WRONG_FLOORPLAN_TOURS
        );
    }

    #[test]
    fn the_older_suites_keep_their_scenes() {
        let indoor = suite_scenes("indoor", None).unwrap();
        assert_eq!(indoor[0].name, "indoor-00-rooms");
        assert_eq!(indoor[0].recipe.options.seed, 1000);
        assert!(indoor.iter().all(|s| s.split.is_none()
            && s.recipe.options.odometry.is_exact()
            && s.recipe.options.trajectory != TrajectoryKind::Tour));
    }
}
