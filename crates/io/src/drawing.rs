//! Loading `floorplan.path` (method.md §3.3): a PNG/JPG/GIF drawing, a DXF vector drawing
//! ([`crate::vector`]), or a map_server YAML
//! (`image`, `resolution`, `origin`, `negate`; nav2 map_server's format) whose image path is
//! relative to the YAML file. The YAML's resolution and origin override the parameters. This
//! is the file I/O the engine does not do; the engine is fed the result as a
//! [`FloorplanFile`].

use crate::vector::{VectorOptions, VectorPlan, load_dxf};
use fpl_core::floorplan::FloorplanFile;
use fpl_core::floorplan::decode_floorplan;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why `floorplan.path` could not be loaded.
#[derive(Debug, Error)]
#[error("floorplan.path {}: {reason}", path.display())]
pub struct FloorplanFileError {
    /// The file.
    pub path: PathBuf,
    /// What went wrong.
    pub reason: String,
}

/// The fields of a map_server YAML this loader reads (others, such as the thresholds of an
/// occupancy map, are accepted and ignored).
#[derive(Debug, Deserialize)]
struct MapServerYaml {
    image: String,
    resolution: f64,
    #[serde(default)]
    origin: Option<Vec<f64>>,
    #[serde(default)]
    negate: Option<i64>,
}

/// Loads the floorplan at `path` (a `.dxf` with every layer drawn at the default resolution).
pub fn load_floorplan(path: &Path) -> Result<FloorplanFile, FloorplanFileError> {
    load_floorplan_with(path, &VectorOptions::default())
}

/// Loads the floorplan at `path`: a raster drawing, a map_server YAML, a `.dxf` drawn by
/// `vector` (its resolution and origin then come from the file's coordinates), or a `.svg`
/// whose wall layers `vector` names.
pub fn load_floorplan_with(
    path: &Path,
    vector: &VectorOptions,
) -> Result<FloorplanFile, FloorplanFileError> {
    load_drawing(path, vector).map(|(file, _)| file)
}

/// What was drawn of a DXF or SVG file, and what was not.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct VectorContents {
    /// Entities (shapes) drawn, per layer.
    pub drawn: BTreeMap<String, usize>,
    /// Entities not drawn, per reason ([`VectorPlan::skipped`]).
    pub skipped: BTreeMap<String, usize>,
}

/// [`load_floorplan_with`], and for a DXF or SVG file what was drawn of it and what was not.
pub fn load_drawing(
    path: &Path,
    vector: &VectorOptions,
) -> Result<(FloorplanFile, Option<VectorContents>), FloorplanFileError> {
    let error = |reason: String| FloorplanFileError {
        path: path.to_path_buf(),
        reason,
    };
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let vector_plan = match extension.as_deref() {
        Some("dxf") => Some(load_dxf(path, vector)),
        Some("svg") => Some(crate::svg::load_svg(path, vector)),
        _ => None,
    };
    if let Some(plan) = vector_plan {
        let VectorPlan {
            file,
            drawn,
            skipped,
        } = plan.map_err(error)?;
        return Ok((file, Some(VectorContents { drawn, skipped })));
    }
    load_raster_or_yaml(path, extension.as_deref()).map(|file| (file, None))
}

/// A raster drawing, or the image a map_server YAML names.
fn load_raster_or_yaml(
    path: &Path,
    extension: Option<&str>,
) -> Result<FloorplanFile, FloorplanFileError> {
    let error = |reason: String| FloorplanFileError {
        path: path.to_path_buf(),
        reason,
    };
    let is_yaml = matches!(extension, Some("yaml" | "yml"));
    if !is_yaml {
        let image = read_image(path).map_err(error)?;
        return Ok(FloorplanFile {
            image,
            resolution_m_per_px: None,
            origin: None,
            source: path.display().to_string(),
        });
    }
    let text = std::fs::read_to_string(path).map_err(|e| error(e.to_string()))?;
    let yaml: MapServerYaml = crate::yaml::from_str_bounded(&text).map_err(|e| {
        error(format!(
            "not a map_server YAML: {}",
            first_line(&e.to_string())
        ))
    })?;
    if !(yaml.resolution.is_finite() && yaml.resolution > 0.0) {
        return Err(error(format!("resolution {} must be > 0", yaml.resolution)));
    }
    let origin = match yaml.origin.as_deref() {
        None => None,
        Some([x, y, yaw]) => Some([*x, *y, *yaw]),
        Some(other) => return Err(error(format!("origin must be [x, y, yaw], got {other:?}"))),
    };
    let image_path = path
        .parent()
        .map_or_else(|| PathBuf::from(&yaml.image), |dir| dir.join(&yaml.image));
    let mut image = read_image(&image_path)
        .map_err(|reason| error(format!("image {}: {reason}", image_path.display())))?;
    if yaml.negate == Some(1) {
        image::imageops::invert(&mut image);
    }
    Ok(FloorplanFile {
        image,
        resolution_m_per_px: Some(yaml.resolution),
        origin,
        source: path.display().to_string(),
    })
}

fn read_image(path: &Path) -> Result<image::RgbImage, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    decode_floorplan(&bytes).map_err(|e| e.to_string())
}

fn first_line(text: &str) -> String {
    text.lines().next().unwrap_or_default().to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::{Rgb, RgbImage};

    fn write_png(path: &Path) {
        let mut img = RgbImage::from_pixel(4, 3, Rgb([255, 255, 255]));
        img.put_pixel(1, 1, Rgb([0, 0, 0]));
        img.save(path).unwrap();
    }

    #[test]
    fn loads_png_and_map_server_yaml() {
        let dir = tempfile::tempdir().unwrap();
        let png = dir.path().join("room.png");
        write_png(&png);
        let plain = load_floorplan(&png).unwrap();
        assert_eq!(plain.image.dimensions(), (4, 3));
        assert_eq!(plain.resolution_m_per_px, None);
        let yaml = dir.path().join("room.yaml");
        std::fs::write(
            &yaml,
            "image: room.png\nresolution: 0.05\norigin: [-1.0, 2.0, 0.0]\nnegate: 1\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
        )
        .unwrap();
        let map = load_floorplan(&yaml).unwrap();
        assert_eq!(map.resolution_m_per_px, Some(0.05));
        assert_eq!(map.origin, Some([-1.0, 2.0, 0.0]));
        assert_eq!(map.image.get_pixel(1, 1).0, [255, 255, 255]);
    }

    #[test]
    fn errors_name_the_file_and_reason() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("none.png");
        let err = load_floorplan(&missing).unwrap_err();
        assert!(err.to_string().contains("none.png"));
        let yaml = dir.path().join("bad.yaml");
        std::fs::write(&yaml, "image: x.png\nresolution: 0.0\n").unwrap();
        assert!(
            load_floorplan(&yaml)
                .unwrap_err()
                .reason
                .contains("resolution")
        );
        std::fs::write(&yaml, "image: x.png\nresolution: 0.1\norigin: [1.0]\n").unwrap();
        assert!(load_floorplan(&yaml).unwrap_err().reason.contains("origin"));
        std::fs::write(&yaml, "image: x.png\nresolution: 0.1\n").unwrap();
        assert!(load_floorplan(&yaml).unwrap_err().reason.contains("x.png"));
    }
}
