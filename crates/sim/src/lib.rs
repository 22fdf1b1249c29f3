//! The simulator: seeded buildings, their drawings and depth-camera recordings with
//! ground truth, written as ordinary rosbag2 files in the method.md §3.1 input contract, so
//! `replay` and the live node consume them unchanged and every accuracy claim has exact
//! ground truth (no public dataset can be downloaded here).
//!
//! - [`world`], [`builder`], [`generate`]: procedural buildings (rooms and corridors with
//!   doors, halls with columns, L/T/U/cross churches, hotel rows, near-symmetric halls);
//!   [`mlstructfp`]: the real MLStructFP drawings' walls extruded to 3D.
//! - [`style`], [`drawing`]: floorplan drawings in several styles with exact method.md §3.3 geometry.
//! - [`trajectory`], [`tour`], [`raycast`], [`sensor`]: camera motion in free space (robot
//!   tours through the rooms among them, photo spins) and pinhole depth by ray casting with
//!   noise, dropouts, outliers and far background; [`rgb`]: the RGB view beside each depth
//!   image (the depth code and shading the fixture models read); [`odometry`]: odometry that
//!   drifts.
//! - [`scene`]: one recording's contents and params file; [`recording`]: its messages in
//!   log-time order (what the engine, DDS or a bag gets); [`truth`]: the ground truth as
//!   JSON; [`writer`]: the bag and the truth file (the only file I/O).
//!
//! Conventions: optical frame x right, y down, z forward; odom -> base_link on `/tf`,
//! base_link -> optical on `/tf_static`.
#![deny(missing_docs)]

pub mod builder;
pub mod drawing;
pub mod generate;
pub mod mlstructfp;
pub mod odometry;
pub mod raycast;
pub mod recipe;
pub mod recording;
pub mod rgb;
pub mod scene;
pub mod sensor;
pub mod style;
pub mod tour;
pub mod trajectory;
pub mod truth;
pub mod world;
pub mod writer;

pub use drawing::{Plan, render_plan};
pub use generate::{WorldKind, generate_world};
pub use odometry::OdometryNoise;
pub use recipe::{Recipe, WorldChoice, make_scene};
pub use recording::{Recorded, RecordingOptions, Stamped, recording};
pub use rgb::RgbOutput;
pub use scene::{OtherBuilding, Scene, SceneOptions, build_scene, scripted_scene};
pub use style::{STYLE_NAMES, Style, style};
pub use trajectory::TrajectoryKind;
pub use writer::{WrittenScene, load_real_floor, write_scene, write_truth};

use thiserror::Error;

/// Why a simulation failed.
#[derive(Debug, Error)]
pub enum SimError {
    /// A world, style or trajectory name is unknown.
    #[error("unknown {what} '{name}' (choices: {choices})")]
    UnknownName {
        /// What kind of name.
        what: &'static str,
        /// The name given.
        name: String,
        /// The valid names.
        choices: String,
    },
    /// A setting is out of range.
    #[error("{name}: {reason}")]
    InvalidSetting {
        /// The setting.
        name: &'static str,
        /// Why.
        reason: String,
    },
    /// The world has no blocks.
    #[error("the world has no walls")]
    EmptyWorld,
    /// No free place for the camera was found.
    #[error("no free space for the camera in the world")]
    NoFreeSpace,
    /// The world has too little connected free space for a robot tour.
    #[error("no robot tour in {world}: {reason}")]
    NoTour {
        /// The world's name.
        world: String,
        /// Why.
        reason: String,
    },
    /// Input data could not be read or parsed.
    #[error("{what}: {reason}")]
    Data {
        /// Which data.
        what: String,
        /// Why.
        reason: String,
    },
    /// An image could not be encoded or decoded.
    #[error("image: {0}")]
    Image(String),
    /// The output could not be written.
    #[error("write: {0}")]
    Write(String),
}

impl From<fpl_core::named_enum::UnknownName> for SimError {
    fn from(e: fpl_core::named_enum::UnknownName) -> Self {
        Self::UnknownName {
            what: e.what,
            name: e.name,
            choices: e.choices,
        }
    }
}
