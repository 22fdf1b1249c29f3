//! Named, versioned benchmark suites over simulated scenes: each suite is a fixed
//! list of scene recipes ([`catalog`]) that one call generates, replays through the engine
//! and scores ([`runner`]) into one table per suite plus a CSV row per chunk ([`table`]):
//! method.md §4 metrics averaged over scenes, coverage, published-pose precision, rejection rate,
//! a precision/recall curve of the chunk score, wall time per chunk (measured in the
//! replay layer, [`fpl_app::replay::ChunkTiming`]), and localization over time per side of the
//! train / held-out split ([`split`], [`fpl_report::online`]). [`run`] also serves `demo`;
//! [`calibration_data`] makes the per-candidate data the score calibration is fitted on.
#![deny(missing_docs)]

pub mod belief_eval;
pub mod calibration_data;
pub mod catalog;
pub mod run;
pub mod runner;
pub mod split;
pub mod table;
pub mod volume_calibration;
pub mod walls;

pub use catalog::{GATE_SUITE, SUITE_NAMES, SUITE_VERSION, SuiteScene, suite_scenes};
pub use run::{SceneRun, run_scene, write_chunk_images};
pub use runner::{SuiteOptions, SuiteResult, run_suite};
pub use table::{ChunkRecord, OnlineAggregate, SceneGroup, SceneRecord, SuiteTable};

use fpl_sim::SimError;
use thiserror::Error;

/// Why a suite or a scene run failed.
#[derive(Debug, Error)]
pub enum SuiteError {
    /// The suite name is unknown.
    #[error("unknown suite '{name}' (choices: {choices})")]
    UnknownSuite {
        /// The name given.
        name: String,
        /// The valid names.
        choices: String,
    },
    /// The simulation failed.
    #[error("simulate: {0}")]
    Sim(#[from] SimError),
    /// The replay failed.
    #[error("replay: {0}")]
    Replay(#[from] fpl_app::replay::ReplayError),
    /// A scene's parameters are invalid.
    #[error("params: {0}")]
    Params(#[from] fpl_engine::params::ParamsError),
    /// The engine could not be made.
    #[error("engine: {0}")]
    Engine(#[from] fpl_engine::EngineError),
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// What went wrong.
        #[source]
        source: std::io::Error,
    },
    /// An image could not be written.
    #[error("{}: {source}", path.display())]
    Image {
        /// The file.
        path: std::path::PathBuf,
        /// What went wrong.
        #[source]
        source: image::ImageError,
    },
    /// A report file could not be parsed.
    #[error("{}: {source}", path.display())]
    Report {
        /// The file.
        path: std::path::PathBuf,
        /// What went wrong.
        #[source]
        source: serde_json::Error,
    },
}
