//! The one setup the live node and `replay` share: parameters from params files and `-p`
//! overrides in order, path parameters resolved, the floorplan file and the models loaded, and
//! the engine built, with one error type.
//!
//! Relative paths (`floorplan.path`, `reconstruction.model_path`, `gravity.model_path`,
//! `matcher.model_path`, `onnx.runtime_path`) resolve against the folder of the params file
//! that set them, and against the working directory when a `-p` override set them. So one
//! params file names the same drawing in the node and in `replay`, wherever either starts.

use fpl_core::floorplan::FloorplanFile;
use fpl_engine::params::{Params, ParamsError};
use fpl_engine::{Engine, EngineError};
use fpl_io::drawing::{FloorplanFileError, load_floorplan_with};
use fpl_io::vector::VectorOptions;
use fpl_onnx::OnnxError;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The parameters whose values are file paths, resolved by [`load_params`].
pub const PATH_PARAMETERS: &[&str] = &[
    "floorplan.path",
    "reconstruction.model_path",
    "gravity.model_path",
    "matcher.model_path",
    "onnx.runtime_path",
];

/// One source of parameter values, applied in order (later wins).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ParamSource {
    /// A ROS 2 params file.
    File(PathBuf),
    /// `name:=value`, as `-p` takes it (already filtered for this node).
    Override(String),
}

/// Why the node or `replay` could not start.
#[derive(Debug, Error)]
pub enum SetupError {
    /// A params file could not be read.
    #[error("cannot read params file {}: {message}", path.display())]
    ReadParams {
        /// The file.
        path: PathBuf,
        /// The OS error.
        message: String,
    },
    /// The parameters did not load or validate.
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// `floorplan.path` could not be loaded.
    #[error(transparent)]
    Floorplan(#[from] FloorplanFileError),
    /// A model or ONNX Runtime could not be loaded.
    #[error(transparent)]
    Models(#[from] OnnxError),
    /// The engine refused the parameters.
    #[error(transparent)]
    Engine(#[from] EngineError),
}

/// The parameters of `sources` for the node `node_name` (`/floorplan_localizer`,
/// `/robot1/floorplan_localizer`), path parameters resolved, validated.
pub fn load_params(sources: &[ParamSource], node_name: &str) -> Result<Params, SetupError> {
    let mut params = Params::default();
    let mut base_dirs: BTreeMap<String, Option<PathBuf>> = BTreeMap::new();
    let mut files: BTreeMap<String, String> = BTreeMap::new();
    for source in sources {
        match source {
            ParamSource::File(path) => {
                let text = std::fs::read_to_string(path).map_err(|err| SetupError::ReadParams {
                    path: path.clone(),
                    message: err.to_string(),
                })?;
                let origin = path.display().to_string();
                let dir = path.parent().map(Path::to_path_buf);
                for name in params.apply_yaml_str(&text, node_name, &origin)? {
                    base_dirs.insert(name.clone(), dir.clone());
                    files.insert(name, origin.clone());
                }
            }
            ParamSource::Override(text) => {
                let name = params.apply_override(text)?;
                base_dirs.insert(name.clone(), None);
                files.remove(&name);
            }
        }
    }
    resolve_paths(&mut params, &base_dirs)?;
    params.validate().map_err(|err| match &err {
        // A value a file gave is named with its file.
        ParamsError::Invalid { name, .. } if files.contains_key(name) => ParamsError::InFile {
            origin: files[name].clone(),
            error: Box::new(err),
        },
        _ => err,
    })?;
    Ok(params)
}

/// The parameters of one params file and its overrides (what `replay` takes).
pub fn load_params_file(file: &Path, overrides: &[String]) -> Result<Params, SetupError> {
    let mut sources = vec![ParamSource::File(file.to_path_buf())];
    sources.extend(overrides.iter().cloned().map(ParamSource::Override));
    load_params(&sources, fpl_engine::params::DEFAULT_NODE_NAME)
}

/// Rewrites each relative path parameter against the folder it was set from.
fn resolve_paths(
    params: &mut Params,
    base_dirs: &BTreeMap<String, Option<PathBuf>>,
) -> Result<(), ParamsError> {
    for name in PATH_PARAMETERS {
        let Some(Some(dir)) = base_dirs.get(*name) else {
            continue;
        };
        let value = params.get(name)?;
        let fpl_engine::params::ParamValue::String(path) = value else {
            continue;
        };
        if path.is_empty() || Path::new(&path).is_absolute() {
            continue;
        }
        let resolved = dir.join(&path).display().to_string();
        params.set(name, &fpl_engine::params::ParamValue::String(resolved))?;
    }
    Ok(())
}

/// What the node and `replay` start from.
pub struct Setup {
    /// The engine, with the models the parameters ask for.
    pub engine: Engine,
    /// `floorplan.path` loaded, to feed before any message (`None`: the topic brings it).
    pub floorplan: Option<FloorplanFile>,
    /// One log line per loaded model.
    pub notes: Vec<String>,
}

/// Loads the floorplan file and the models of `params` and builds the engine.
pub fn build(params: Params) -> Result<Setup, SetupError> {
    let floorplan = match params.floorplan.path.as_str() {
        "" => None,
        path => Some(load_floorplan_with(
            Path::new(path),
            &VectorOptions::from_params(params.floorplan.resolution, &params.floorplan.wall_layers),
        )?),
    };
    let (engine, notes) = fpl_onnx::engine_with_models(params)?;
    Ok(Setup {
        engine,
        floorplan,
        notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const FILE: &str = "floorplan_localizer:\n  ros__parameters:\n    floorplan:\n      path: plans/office.png\n    chunk:\n      max_views: 4\n";

    fn write_file(dir: &Path) -> PathBuf {
        let file = dir.join("conf").join("p.yaml");
        std::fs::create_dir_all(file.parent().unwrap()).unwrap();
        std::fs::write(&file, FILE).unwrap();
        file
    }

    #[test]
    fn a_relative_path_resolves_against_the_file_that_set_it() {
        let dir = tempfile::tempdir().unwrap();
        let file = write_file(dir.path());
        let p = load_params_file(&file, &[]).unwrap();
        assert_eq!(
            p.floorplan.path,
            dir.path()
                .join("conf/plans/office.png")
                .display()
                .to_string()
        );
        let p = load_params_file(&file, &["floorplan.path:=here.png".into()]).unwrap();
        assert_eq!(
            p.floorplan.path, "here.png",
            "an override is relative to the cwd"
        );
        let p = load_params_file(&file, &["floorplan.path:=/abs/plan.png".into()]).unwrap();
        assert_eq!(p.floorplan.path, "/abs/plan.png");
    }

    #[test]
    fn sources_apply_in_order_and_are_validated() {
        let dir = tempfile::tempdir().unwrap();
        let file = write_file(dir.path());
        let sources = [
            ParamSource::Override("chunk.max_views:=7".into()),
            ParamSource::File(file.clone()),
            ParamSource::Override("random_seed:=9".into()),
        ];
        let p = load_params(&sources, "/floorplan_localizer").unwrap();
        assert_eq!(p.chunk.max_views, 4, "the file comes later and wins");
        assert_eq!(p.random_seed, 9);
        let bad = [ParamSource::Override("chunk.max_views:=0".into())];
        assert!(matches!(
            load_params(&bad, "/floorplan_localizer"),
            Err(SetupError::Params(ParamsError::Invalid { .. }))
        ));
        let missing = [ParamSource::File(dir.path().join("nonexistent.yaml"))];
        let err = load_params(&missing, "/floorplan_localizer").unwrap_err();
        assert!(matches!(err, SetupError::ReadParams { .. }), "{err}");
        assert!(err.to_string().contains("nonexistent.yaml"), "{err}");
    }

    #[test]
    fn a_missing_floorplan_file_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let file = write_file(dir.path());
        let p = load_params_file(&file, &[]).unwrap();
        let err = build(p).err().unwrap();
        assert!(matches!(err, SetupError::Floorplan(_)), "{err}");
        assert!(err.to_string().contains("conf/plans/office.png"), "{err}");
    }
}
