//! Finding and loading the ONNX Runtime shared library (`ort`'s `load-dynamic`).
//!
//! Order: the `onnx.runtime_path` parameter, then `ORT_DYLIB_PATH`, then
//! `.onnxruntime/libonnxruntime.so` under the working directory and under each ancestor of the
//! executable's directory (a source checkout's `target/release/..`, an ament prefix's
//! `lib/floorplan_localizer/..`). The library is loaded once per process.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use thiserror::Error;

/// The folder `scripts/setup_onnxruntime.sh` fills.
pub const RUNTIME_DIR: &str = ".onnxruntime";
/// The script that downloads the runtime from PyPI.
pub const SETUP_SCRIPT: &str = "scripts/setup_onnxruntime.sh";
/// The library's file name.
const LIBRARY: &str = "libonnxruntime.so";

/// Why a model could not be loaded or run.
#[derive(Debug, Error)]
pub enum OnnxError {
    /// No runtime library was found.
    #[error(
        "ONNX Runtime not found (looked at: {looked}). Run {SETUP_SCRIPT} (it fills {RUNTIME_DIR}/ \
         from the PyPI onnxruntime wheel), or set onnx.runtime_path or ORT_DYLIB_PATH to \
         libonnxruntime.so"
    )]
    RuntimeMissing {
        /// The places searched.
        looked: String,
    },
    /// The library exists but could not be loaded.
    #[error("ONNX Runtime {path} could not be loaded: {message}")]
    RuntimeLoad {
        /// The library.
        path: PathBuf,
        /// What the loader said.
        message: String,
    },
    /// The model file is missing or unreadable.
    #[error("{parameter}: cannot read {path}: {source}")]
    ModelFile {
        /// The parameter naming it.
        parameter: &'static str,
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The manifest is unreadable or disagrees with the model.
    #[error("{path}: {reason}")]
    Manifest {
        /// The manifest file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The model's inputs or outputs differ from its contract.
    #[error("{parameter}: {path} does not follow the {kind} contract of docs/models.md: {reason}")]
    Contract {
        /// The parameter naming the model.
        parameter: &'static str,
        /// The file.
        path: PathBuf,
        /// The contract.
        kind: &'static str,
        /// What differs.
        reason: String,
    },
    /// ONNX Runtime refused the model or the session options.
    #[error("{parameter}: {path}: {message}")]
    Session {
        /// The parameter naming the model.
        parameter: &'static str,
        /// The file.
        path: PathBuf,
        /// ONNX Runtime's message.
        message: String,
    },
    /// The requested execution provider is not available.
    #[error("onnx.device {device}: {reason}")]
    Device {
        /// The device asked for.
        device: String,
        /// What is missing.
        reason: String,
    },
    /// The engine refused its models.
    #[error(transparent)]
    Engine(#[from] fpl_engine::EngineError),
}

/// Where the runtime library is, following the documented order.
pub fn find_runtime_library(parameter: &str) -> Result<PathBuf, OnnxError> {
    let mut dirs: Vec<PathBuf> = std::env::current_dir().into_iter().collect();
    if let Ok(exe) = std::env::current_exe() {
        dirs.extend(exe.ancestors().skip(1).map(Path::to_path_buf));
    }
    search(parameter, std::env::var_os("ORT_DYLIB_PATH"), &dirs)
}

/// The first existing library among the parameter, the environment value and `dirs`.
fn search(
    parameter: &str,
    env: Option<std::ffi::OsString>,
    dirs: &[PathBuf],
) -> Result<PathBuf, OnnxError> {
    let mut looked = Vec::new();
    if !parameter.is_empty() {
        let p = PathBuf::from(parameter);
        if p.is_file() {
            return Ok(p);
        }
        looked.push(format!("onnx.runtime_path={}", p.display()));
    }
    if let Some(env) = env {
        let p = PathBuf::from(env);
        if p.is_file() {
            return Ok(p);
        }
        looked.push(format!("ORT_DYLIB_PATH={}", p.display()));
    }
    for dir in dirs {
        let p = dir.join(RUNTIME_DIR).join(LIBRARY);
        if p.is_file() {
            return Ok(p);
        }
        looked.push(p.display().to_string());
    }
    Err(OnnxError::RuntimeMissing {
        looked: looked.join(", "),
    })
}

static RUNTIME: OnceLock<Result<ort::environment::Environment, String>> = OnceLock::new();

/// Loads the runtime (once per process) and returns its environment; later calls return the
/// first one whatever `parameter` says.
pub fn init_runtime(parameter: &str) -> Result<&'static ort::environment::Environment, OnnxError> {
    if let Some(Ok(environment)) = RUNTIME.get() {
        return Ok(environment);
    }
    let library = find_runtime_library(parameter)?;
    let runtime = RUNTIME.get_or_init(|| {
        ort::init_from(&library)
            .map_err(|e| e.to_string())?
            .with_name("floorplan_localizer")
            .build()
            .map_err(|e| e.to_string())
    });
    runtime.as_ref().map_err(|message| OnnxError::RuntimeLoad {
        path: library,
        message: message.clone(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_search_order_is_parameter_environment_folders() {
        let tmp = tempfile::tempdir().unwrap();
        let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
        for d in [&a, &b] {
            std::fs::create_dir_all(d.join(RUNTIME_DIR)).unwrap();
            std::fs::write(d.join(RUNTIME_DIR).join(LIBRARY), b"").unwrap();
        }
        let lib_b = b.join(RUNTIME_DIR).join(LIBRARY);
        let dirs = [tmp.path().join("none"), a.clone(), b.clone()];
        assert_eq!(
            search("", None, &dirs).unwrap(),
            a.join(RUNTIME_DIR).join(LIBRARY)
        );
        assert_eq!(
            search("", Some(lib_b.clone().into()), &dirs).unwrap(),
            lib_b
        );
        assert_eq!(
            search(lib_b.to_str().unwrap(), Some("/x".into()), &dirs[..1]).unwrap(),
            lib_b
        );
        let err = search("/nonexistent/lib.so", Some("/also/not".into()), &dirs[..1]).unwrap_err();
        let text = err.to_string();
        assert!(text.contains(SETUP_SCRIPT), "{text}");
        assert!(
            text.contains("onnx.runtime_path=/nonexistent/lib.so"),
            "{text}"
        );
        assert!(text.contains("ORT_DYLIB_PATH=/also/not"), "{text}");
        assert!(
            text.contains("none/.onnxruntime/libonnxruntime.so"),
            "{text}"
        );
    }
}
