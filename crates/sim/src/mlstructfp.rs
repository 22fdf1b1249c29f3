//! Real drawings with known walls: the MLStructFP test floors (`data/mlstructfp/fp.json`,
//! see its README): each wall `rect` (four corners in metres) becomes a [`Block`], each
//! floor `slab` polygon the interior. Image pixel `u = x * scale`, `v = -y * scale`.

use super::SimError;
use super::world::{Block, BlockKind, Polygon, World};
use nalgebra::{Point2, Vector2};
use serde::Deserialize;
use std::collections::BTreeMap;

/// Wall height of the extruded drawings, metres.
pub const MLSTRUCTFP_HEIGHT_M: f64 = 2.7;

#[derive(Debug, Deserialize)]
struct FpFile {
    floor: BTreeMap<String, FpFloor>,
    rect: BTreeMap<String, FpRect>,
    slab: BTreeMap<String, FpSlab>,
}

/// One floor of `fp.json`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
pub struct FpFloor {
    /// The image file name.
    pub image: String,
    /// Pixels per metre.
    pub scale: f64,
}

#[derive(Debug, Deserialize)]
struct FpRect {
    #[serde(rename = "floorID")]
    floor_id: i64,
    x: Vec<f64>,
    y: Vec<f64>,
}

#[derive(Debug, Deserialize)]
struct FpSlab {
    #[serde(rename = "floorID")]
    floor_id: i64,
    x: Vec<f64>,
    y: Vec<f64>,
}

/// A floor's world and its drawing's name and scale.
#[derive(Debug, Clone, PartialEq)]
pub struct RealFloor {
    /// The floor id.
    pub floor_id: i64,
    /// The drawing (`image`, `scale` px/m).
    pub floor: FpFloor,
    /// The extruded walls.
    pub world: World,
}

/// The floor ids in `fp_json` (sorted).
pub fn floor_ids(fp_json: &str) -> Result<Vec<i64>, SimError> {
    let file: FpFile = parse(fp_json)?;
    Ok(file.floor.keys().filter_map(|k| k.parse().ok()).collect())
}

fn parse(fp_json: &str) -> Result<FpFile, SimError> {
    serde_json::from_str(fp_json).map_err(|e| SimError::Data {
        what: "fp.json".into(),
        reason: e.to_string(),
    })
}

/// A block from a rect's corners: centre = mean, axes along the first two edges.
fn rect_block(x: &[f64], y: &[f64]) -> Option<Block> {
    if x.len() != 4 || y.len() != 4 {
        return None;
    }
    let p: Vec<Point2<f64>> = x.iter().zip(y).map(|(&a, &b)| Point2::new(a, b)).collect();
    let e0: Vector2<f64> = p[1] - p[0];
    let e1: Vector2<f64> = p[2] - p[1];
    let centre = Point2::from((p[0].coords + p[1].coords + p[2].coords + p[3].coords) / 4.0);
    Some(Block {
        centre,
        half_m: Vector2::new(e0.norm() / 2.0, e1.norm() / 2.0),
        yaw_rad: e0.y.atan2(e0.x),
        z_min_m: 0.0,
        z_max_m: MLSTRUCTFP_HEIGHT_M,
        kind: BlockKind::Wall,
    })
}

/// The world of floor `floor_id` of `fp_json`.
pub fn real_floor(fp_json: &str, floor_id: i64) -> Result<RealFloor, SimError> {
    let file = parse(fp_json)?;
    let floor = file
        .floor
        .get(&floor_id.to_string())
        .cloned()
        .ok_or_else(|| SimError::UnknownName {
            what: "mlstructfp floor",
            name: floor_id.to_string(),
            choices: file.floor.keys().cloned().collect::<Vec<_>>().join(", "),
        })?;
    let blocks: Vec<Block> = file
        .rect
        .values()
        .filter(|r| r.floor_id == floor_id)
        .filter_map(|r| rect_block(&r.x, &r.y))
        .collect();
    let interior: Vec<Polygon> = file
        .slab
        .values()
        .filter(|s| s.floor_id == floor_id && s.x.len() == s.y.len() && s.x.len() >= 3)
        .map(|s| Polygon {
            vertices: s
                .x
                .iter()
                .zip(&s.y)
                .map(|(&a, &b)| Point2::new(a, b))
                .collect(),
        })
        .collect();
    if blocks.is_empty() || interior.is_empty() {
        return Err(SimError::Data {
            what: format!("fp.json floor {floor_id}"),
            reason: "no walls or no slab".into(),
        });
    }
    Ok(RealFloor {
        floor_id,
        floor,
        world: World {
            name: format!("mlstructfp-{floor_id}"),
            blocks,
            interior,
            ceiling_m: Some(MLSTRUCTFP_HEIGHT_M),
            doors: Vec::new(),
            labels: Vec::new(),
        },
    })
}
