//! The named suites (version [`SUITE_VERSION`]: change it whenever a recipe changes, so
//! tables of different versions are never compared). Each has >= 20 scenes, seeded by the
//! suite and the scene index.
//!
//! - `indoor`: rooms, halls, churches; robot and handheld; 10-view chunks; known scale.
//! - `unknown-scale`: the same kinds with `alignment.known_scale: false`.
//! - `single-view`: one view per chunk (the hardest case of SPEC 1.7).
//! - `exterior`: loops around buildings, no ceiling, far background.
//! - `real-drawings`: the MLStructFP plans (real drawings, walls extruded).
//! - `ambiguous`: hotel rows of identical rooms and near-symmetric halls.

use super::SuiteError;
use crate::sim::recipe::{Recipe, WorldChoice, default_data_dir};
use crate::sim::{STYLE_NAMES, SceneOptions, TrajectoryKind, WorldKind};
use std::path::Path;

/// The catalog's version.
pub const SUITE_VERSION: u32 = 2;

/// The suite names.
pub const SUITE_NAMES: [&str; 6] = [
    "indoor",
    "unknown-scale",
    "single-view",
    "exterior",
    "real-drawings",
    "ambiguous",
];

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
    let data_dir = data_dir.map_or_else(default_data_dir, Path::to_path_buf);
    let suite_index =
        SUITE_NAMES
            .iter()
            .position(|n| *n == name)
            .ok_or_else(|| SuiteError::UnknownSuite {
                name: name.into(),
                choices: SUITE_NAMES.join(", "),
            })?;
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
        });
    }
    Ok(scenes)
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
}
