//! The manifest beside every exported model (`X.onnx.manifest.json`, docs/models.md): where
//! the weights came from and how the model was exported, with sha256 digests the loader checks.
//!
//! A manifest comes from outside, so what it names is bounded: external-data files are
//! relative paths inside the model's folder (no `..`, no absolute path), each a regular file
//! (not a device such as `/dev/zero`, not a folder) of at most [`MAX_MODEL_FILE_BYTES`];
//! hashing reads no more than the size the file had when it was checked; the manifest itself
//! is at most [`MAX_MANIFEST_BYTES`]; `input_size` sides are at most [`MAX_INPUT_SIDE_PX`].

use super::runtime::OnnxError;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::io::Read;
use std::path::{Path, PathBuf};

/// The `format` value this version reads.
pub const MANIFEST_FORMAT: &str = "floorplan_localizer-model/1";
/// Largest manifest file read, bytes.
pub const MAX_MANIFEST_BYTES: u64 = 1 << 20;
/// Largest model or external-data file hashed, bytes (64 GiB: a ViT-g export is ~4 GiB).
pub const MAX_MODEL_FILE_BYTES: u64 = 64 << 30;
/// Largest model input side a manifest may declare, pixels.
pub const MAX_INPUT_SIDE_PX: u32 = 4096;

/// Which contract a model follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// The matcher's patch encoder.
    Encoder,
    /// pi3.
    Pi3,
    /// VGGT.
    Vggt,
    /// GeoCalib's network.
    Geocalib,
}

impl ModelKind {
    /// The name the manifest uses.
    pub fn name(self) -> &'static str {
        match self {
            Self::Encoder => "encoder",
            Self::Pi3 => "pi3",
            Self::Vggt => "vggt",
            Self::Geocalib => "geocalib",
        }
    }
}

/// An external-data file and its digest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExternalData {
    /// File name, relative to the model's folder.
    pub file: String,
    /// Hex sha256.
    pub sha256: String,
}

/// A model's manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`MANIFEST_FORMAT`].
    pub format: String,
    /// The contract.
    pub kind: ModelKind,
    /// Where the weights came from.
    #[serde(default)]
    pub source: String,
    /// Commit of the model code used for the export.
    #[serde(default)]
    pub commit: String,
    /// ONNX opset.
    #[serde(default)]
    pub opset: u32,
    /// `imagenet`, `inside` or `none`.
    #[serde(default = "default_normalization")]
    pub normalization: String,
    /// Model input height and width, pixels.
    #[serde(default)]
    pub input_size: Option<[u32; 2]>,
    /// Hex sha256 of the `.onnx` file.
    pub sha256: String,
    /// External data files.
    #[serde(default)]
    pub external_data: Vec<ExternalData>,
    /// A test fixture, not a trained network.
    #[serde(default)]
    pub fixture: bool,
    /// Free text.
    #[serde(default)]
    pub notes: String,
}

fn default_normalization() -> String {
    "imagenet".to_string()
}

/// `X.onnx` -> `X.onnx.manifest.json`.
pub fn manifest_path(model: &Path) -> PathBuf {
    let mut name = model.as_os_str().to_owned();
    name.push(".manifest.json");
    PathBuf::from(name)
}

/// The size of `path` if it is a regular file of at most [`MAX_MODEL_FILE_BYTES`] (symbolic
/// links are followed to what they name).
pub fn regular_file_size(path: &Path) -> std::io::Result<u64> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(std::io::Error::other(
            "not a regular file (a device, a folder or a pipe cannot be a model)",
        ));
    }
    if meta.len() > MAX_MODEL_FILE_BYTES {
        return Err(std::io::Error::other(format!(
            "{} bytes, more than the {MAX_MODEL_FILE_BYTES} a model file may have",
            meta.len()
        )));
    }
    Ok(meta.len())
}

/// Hex sha256 of a regular file, streamed; reads at most the size it had when checked (a
/// file that grows while it is read is refused).
pub fn sha256_file(path: &Path) -> std::io::Result<String> {
    let size = regular_file_size(path)?;
    let file = std::fs::File::open(path)?;
    let mut limited = file.take(size + 1);
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    let mut read = 0u64;
    loop {
        let n = limited.read(&mut buf)?;
        if n == 0 {
            break;
        }
        read += n as u64;
        if read > size {
            return Err(std::io::Error::other("the file grew while it was hashed"));
        }
        hasher.update(buf.get(..n).unwrap_or_default());
    }
    Ok(hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

/// `file` of the manifest as a path inside `dir`: relative, without `..` or a root.
fn inside(dir: &Path, file: &str) -> Result<PathBuf, String> {
    let relative = Path::new(file);
    let plain = relative
        .components()
        .all(|c| matches!(c, std::path::Component::Normal(_)));
    if file.is_empty() || !plain {
        return Err(format!(
            "external_data `{file}` must be a relative path inside the model's folder (no `..`, no absolute path)"
        ));
    }
    Ok(dir.join(relative))
}

/// The text of a manifest, at most [`MAX_MANIFEST_BYTES`]; `None` when there is none.
fn read_manifest(path: &Path) -> Result<Option<String>, String> {
    let meta = match std::fs::metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e.to_string()),
    };
    if !meta.is_file() || meta.len() > MAX_MANIFEST_BYTES {
        return Err(format!(
            "a manifest is a regular file of at most {MAX_MANIFEST_BYTES} bytes"
        ));
    }
    let mut text = String::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_MANIFEST_BYTES).read_to_string(&mut text))
        .map_err(|e| e.to_string())?;
    Ok(Some(text))
}

impl Manifest {
    /// Reads the manifest of `model` if there is one; checks its format, kind and digests.
    pub fn load_and_check(model: &Path, kind: ModelKind) -> Result<Option<Self>, OnnxError> {
        let path = manifest_path(model);
        let fail = |reason: String| OnnxError::Manifest {
            path: path.clone(),
            reason,
        };
        let Some(text) = read_manifest(&path).map_err(&fail)? else {
            return Ok(None);
        };
        let manifest: Self =
            serde_json::from_str(&text).map_err(|e| fail(format!("not a model manifest: {e}")))?;
        if manifest.format != MANIFEST_FORMAT {
            return Err(fail(format!(
                "format `{}`, this version reads `{MANIFEST_FORMAT}`",
                manifest.format
            )));
        }
        if manifest.kind != kind {
            return Err(fail(format!(
                "the manifest says a {} model, the parameter wants a {} model",
                manifest.kind.name(),
                kind.name()
            )));
        }
        if !["imagenet", "inside", "none"].contains(&manifest.normalization.as_str()) {
            return Err(fail(format!(
                "normalization `{}` (expected imagenet, inside or none)",
                manifest.normalization
            )));
        }
        if let Some([h, w]) = manifest.input_size {
            if h == 0 || w == 0 || h > MAX_INPUT_SIDE_PX || w > MAX_INPUT_SIDE_PX {
                return Err(fail(format!(
                    "input_size [{h}, {w}]: each side must be in 1..={MAX_INPUT_SIDE_PX} px"
                )));
            }
        }
        let dir = model.parent().unwrap_or(Path::new("."));
        let external: Vec<PathBuf> = manifest
            .external_data
            .iter()
            .map(|data| inside(dir, &data.file))
            .collect::<Result<_, _>>()
            .map_err(&fail)?;
        check_digest(model, &manifest.sha256).map_err(&fail)?;
        for (path, data) in external.iter().zip(&manifest.external_data) {
            check_digest(path, &data.sha256).map_err(&fail)?;
        }
        Ok(Some(manifest))
    }
}

fn check_digest(file: &Path, expected: &str) -> Result<(), String> {
    let got = sha256_file(file).map_err(|e| format!("{}: {e}", file.display()))?;
    if got.eq_ignore_ascii_case(expected.trim()) {
        Ok(())
    } else {
        Err(format!(
            "sha256 of {} is {got}, the manifest says {expected}: the file changed since its export",
            file.display()
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, kind: &str, sha: &str) -> PathBuf {
        let model = dir.join("m.onnx");
        std::fs::write(&model, b"model bytes").unwrap();
        let manifest = format!(
            r#"{{"format": "{MANIFEST_FORMAT}", "kind": "{kind}", "sha256": "{sha}", "opset": 17}}"#
        );
        std::fs::write(manifest_path(&model), manifest).unwrap();
        model
    }

    #[test]
    fn manifests_are_checked() {
        let tmp = tempfile::tempdir().unwrap();
        let model = tmp.path().join("m.onnx");
        std::fs::write(&model, b"model bytes").unwrap();
        assert!(
            Manifest::load_and_check(&model, ModelKind::Pi3)
                .unwrap()
                .is_none()
        );
        let sha = sha256_file(&model).unwrap();
        assert_eq!(sha.len(), 64);
        let model = write(tmp.path(), "pi3", &sha);
        let m = Manifest::load_and_check(&model, ModelKind::Pi3)
            .unwrap()
            .unwrap();
        assert_eq!((m.opset, m.normalization.as_str()), (17, "imagenet"));
        let err = Manifest::load_and_check(&model, ModelKind::Encoder).unwrap_err();
        assert!(err.to_string().contains("wants a encoder model"), "{err}");
        let model = write(tmp.path(), "pi3", &"0".repeat(64));
        let err = Manifest::load_and_check(&model, ModelKind::Pi3).unwrap_err();
        assert!(err.to_string().contains("the file changed"), "{err}");
        std::fs::write(manifest_path(&model), "{").unwrap();
        assert!(Manifest::load_and_check(&model, ModelKind::Pi3).is_err());
    }

    fn with_manifest(dir: &Path, extra: &str) -> (PathBuf, Result<Option<Manifest>, OnnxError>) {
        let model = dir.join("m.onnx");
        std::fs::write(&model, b"model bytes").unwrap();
        let sha = sha256_file(&model).unwrap();
        let manifest = format!(
            r#"{{"format": "{MANIFEST_FORMAT}", "kind": "pi3", "sha256": "{sha}"{extra}}}"#
        );
        std::fs::write(manifest_path(&model), manifest).unwrap();
        let result = Manifest::load_and_check(&model, ModelKind::Pi3);
        (model, result)
    }

    #[test]
    fn external_data_stays_in_the_model_folder_and_is_a_regular_file() {
        let tmp = tempfile::tempdir().unwrap();
        for file in ["/dev/zero", "../m.onnx", "/etc/passwd", "a/../../b", ""] {
            let extra = format!(r#", "external_data": [{{"file": "{file}", "sha256": "00"}}]"#);
            let (_, result) = with_manifest(tmp.path(), &extra);
            let err = result.unwrap_err().to_string();
            assert!(err.contains("inside the model's folder"), "{file}: {err}");
        }
        std::fs::create_dir_all(tmp.path().join("weights.d")).unwrap();
        let extra = r#", "external_data": [{"file": "weights.d", "sha256": "00"}]"#;
        let err = with_manifest(tmp.path(), extra).1.unwrap_err().to_string();
        assert!(err.contains("not a regular file"), "{err}");
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink("/dev/zero", tmp.path().join("zero.bin")).unwrap();
            let extra = r#", "external_data": [{"file": "zero.bin", "sha256": "00"}]"#;
            let err = with_manifest(tmp.path(), extra).1.unwrap_err().to_string();
            assert!(err.contains("not a regular file"), "{err}");
        }
        assert!(sha256_file(Path::new("/dev/zero")).is_err());
    }

    #[test]
    fn input_sizes_and_manifest_sizes_are_bounded() {
        let tmp = tempfile::tempdir().unwrap();
        let (_, result) = with_manifest(tmp.path(), r#", "input_size": [14000, 14000]"#);
        let err = result.unwrap_err().to_string();
        assert!(err.contains("input_size [14000, 14000]"), "{err}");
        let (_, result) = with_manifest(tmp.path(), r#", "input_size": [518, 518]"#);
        assert_eq!(result.unwrap().unwrap().input_size, Some([518, 518]));
        let model = tmp.path().join("m.onnx");
        let big = vec![b' '; (MAX_MANIFEST_BYTES + 1) as usize];
        std::fs::write(manifest_path(&model), big).unwrap();
        let err = Manifest::load_and_check(&model, ModelKind::Pi3).unwrap_err();
        assert!(err.to_string().contains("at most"), "{err}");
    }
}
