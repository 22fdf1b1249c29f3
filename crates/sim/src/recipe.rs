//! A scene by names (`--world`, `--style`, `--trajectory`, seed): what `simulate`, `demo` and
//! the suites share. `--world mlstructfp:<floor>` takes a real MLStructFP drawing (loaded by
//! [`super::writer::load_real_floor`]); the others are generated ([`super::generate`]).

use super::generate::{WorldKind, generate_world};
use super::scene::{Scene, SceneOptions, build_scene};
use super::style::style;
use super::writer::load_real_floor;
use super::{SimError, render_plan};
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// Long side of the real drawings put in the bag, pixels.
pub const REAL_PLAN_MAX_SIDE_PX: u32 = 2000;

/// Which building.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WorldChoice {
    /// A procedural building.
    Generated(WorldKind),
    /// An MLStructFP floor.
    Real {
        /// Its `fp.json` floor id.
        floor_id: i64,
    },
}

impl fmt::Display for WorldChoice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Generated(k) => write!(f, "{k}"),
            Self::Real { floor_id } => write!(f, "mlstructfp:{floor_id}"),
        }
    }
}

impl FromStr for WorldChoice {
    type Err = SimError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if let Some(id) = s.strip_prefix("mlstructfp:") {
            let floor_id = id.parse().map_err(|_| SimError::UnknownName {
                what: "mlstructfp floor",
                name: id.into(),
                choices: "an fp.json floor id, e.g. 302".into(),
            })?;
            return Ok(Self::Real { floor_id });
        }
        s.parse()
            .map(Self::Generated)
            .map_err(
                |e: fpl_core::named_enum::UnknownName| SimError::UnknownName {
                    what: e.what,
                    name: e.name,
                    choices: format!("{}, mlstructfp:<floor id>", e.choices),
                },
            )
    }
}

/// A scene by names.
#[derive(Debug, Clone, PartialEq)]
pub struct Recipe {
    /// The building.
    pub world: WorldChoice,
    /// The drawing style (ignored for real drawings: their own image is the floorplan).
    pub style: String,
    /// Trajectory, camera, noise, seed, params.
    pub options: SceneOptions,
    /// The MLStructFP folder (`fp.json` and the PNGs).
    pub data_dir: PathBuf,
}

/// The default MLStructFP folder: `data/mlstructfp` of the working directory when it has
/// one, else the copy shipped in this repository (its path at build time).
pub fn default_data_dir() -> PathBuf {
    let local = Path::new("data").join("mlstructfp");
    if local.join("fp.json").is_file() {
        return local;
    }
    // This crate lives at crates/sim of the repository.
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join("data")
        .join("mlstructfp")
}

/// The building of `choice` (generated with `seed`) and its drawing in `style_name`.
fn world_and_plan(
    choice: WorldChoice,
    seed: u64,
    style_name: &str,
    data_dir: &Path,
) -> Result<(super::world::World, super::Plan), SimError> {
    match choice {
        WorldChoice::Generated(kind) => {
            let world = generate_world(kind, seed);
            let plan = render_plan(&world, &style(style_name)?)?;
            Ok((world, plan))
        }
        WorldChoice::Real { floor_id } => {
            let (floor, plan) = load_real_floor(data_dir, floor_id, REAL_PLAN_MAX_SIDE_PX)?;
            Ok((floor.world, plan))
        }
    }
}

/// Makes the scene of `recipe`; with `options.wrong_floorplan`, the drawing (and its
/// geometry in the params) is that other building's, in the same style.
pub fn make_scene(recipe: &Recipe) -> Result<Scene, SimError> {
    let (world, mut plan) = world_and_plan(
        recipe.world,
        recipe.options.seed,
        &recipe.style,
        &recipe.data_dir,
    )?;
    if let Some(other) = &recipe.options.wrong_floorplan {
        if other.world == recipe.world && other.seed == recipe.options.seed {
            return Err(SimError::InvalidSetting {
                name: "wrong_floorplan",
                reason: format!(
                    "{} with seed {} is the true building",
                    other.world, other.seed
                ),
            });
        }
        plan = world_and_plan(other.world, other.seed, &recipe.style, &recipe.data_dir)?.1;
    }
    build_scene(world, plan, &recipe.options)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::WorldKind;
    use crate::scene::OtherBuilding;

    #[test]
    fn a_wrong_floorplan_shows_the_other_building_over_the_true_world() {
        let recipe = Recipe {
            world: WorldChoice::Generated(WorldKind::Rooms),
            style: "thin".into(),
            options: SceneOptions {
                views: 3,
                seed: 4,
                ..SceneOptions::default()
            },
            data_dir: default_data_dir(),
        };
        let truth = make_scene(&recipe).unwrap();
        let mut wrong = recipe.clone();
        let other = OtherBuilding {
            world: WorldChoice::Generated(WorldKind::Hall),
            seed: 9,
        };
        wrong.options.wrong_floorplan = Some(other.clone());
        let s = make_scene(&wrong).unwrap();
        assert_eq!(s.world, truth.world);
        assert_eq!(s.trajectory, truth.trajectory);
        let hall = world_and_plan(other.world, other.seed, "thin", &recipe.data_dir).unwrap();
        assert_eq!(s.plan.image, hall.1.image);
        assert_ne!(s.plan.image, truth.plan.image);
        assert_eq!(
            s.plan.geometry.resolution_m_per_px,
            truth.plan.geometry.resolution_m_per_px
        );
        assert!(s.params_yaml().contains("another building: hall (seed 9)"));
        wrong.options.wrong_floorplan = Some(OtherBuilding {
            world: recipe.world,
            seed: 4,
        });
        assert!(make_scene(&wrong).is_err());
    }
}
