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
            .map_err(|e: crate::named_enum::UnknownName| SimError::UnknownName {
                what: e.what,
                name: e.name,
                choices: format!("{}, mlstructfp:<floor id>", e.choices),
            })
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
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join("mlstructfp")
}

/// Makes the scene of `recipe`.
pub fn make_scene(recipe: &Recipe) -> Result<Scene, SimError> {
    let (world, plan) = match recipe.world {
        WorldChoice::Generated(kind) => {
            let world = generate_world(kind, recipe.options.seed);
            let plan = render_plan(&world, &style(&recipe.style)?)?;
            (world, plan)
        }
        WorldChoice::Real { floor_id } => {
            let (floor, plan) = load_real_floor(&recipe.data_dir, floor_id, REAL_PLAN_MAX_SIDE_PX)?;
            (floor.world, plan)
        }
    };
    build_scene(world, plan, &recipe.options)
}
