//! The manifest beside every exported model (`X.onnx.manifest.json`, docs/models.md): where
//! the weights came from and how the model was exported, with sha256 digests the loader checks.

use super::runtime::OnnxError;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::io::Read;
use std::path::{Path, PathBuf};

/// The `format` value this version reads.
pub const MANIFEST_FORMAT: &str = "floorplan_localizer-model/1";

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

/// Hex sha256 of a file, streamed.
pub fn sha256_file(path: &Path) -> std::io::Result<String> {
    let mut file = std::fs::File::open(path)?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = file.read(&mut buf)?;
        if n == 0 {
            break;
        }
        hasher.update(buf.get(..n).unwrap_or_default());
    }
    Ok(hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

impl Manifest {
    /// Reads the manifest of `model` if there is one; checks its format, kind and digests.
    pub fn load_and_check(model: &Path, kind: ModelKind) -> Result<Option<Self>, OnnxError> {
        let path = manifest_path(model);
        let fail = |reason: String| OnnxError::Manifest {
            path: path.clone(),
            reason,
        };
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(fail(e.to_string())),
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
        check_digest(model, &manifest.sha256).map_err(&fail)?;
        let dir = model.parent().unwrap_or(Path::new("."));
        for data in &manifest.external_data {
            check_digest(&dir.join(&data.file), &data.sha256).map_err(&fail)?;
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
}
