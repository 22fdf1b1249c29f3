//! Drawing styles of the simulated floorplans (method.md §1.4: real drawings
//! vary): background, wall rendering, colour layers, door swings, labels, furniture, title
//! block, JPEG artefacts, and the sheet's rotation and resolution.

use super::SimError;

/// How walls are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WallFill {
    /// Solid.
    Filled,
    /// Their outline only (thin lines).
    Outline,
    /// Outline and diagonal hatching.
    Hatched,
}

/// One drawing style.
#[derive(Debug, Clone, PartialEq)]
pub struct Style {
    /// The name.
    pub name: &'static str,
    /// Dark background, light lines (CAD screen style).
    pub dark: bool,
    /// Wall rendering.
    pub walls: WallFill,
    /// Walls, columns, doors, furniture and text in different colours.
    pub colour_layers: bool,
    /// Door swings (leaf line and quarter arc).
    pub door_arcs: bool,
    /// Room labels as text-like marks.
    pub labels: bool,
    /// Furniture symbols for clutter.
    pub furniture: bool,
    /// A title block on the right of the sheet, pixels wide (0 = none).
    pub title_block_px: u32,
    /// Re-encode as JPEG at this quality.
    pub jpeg_quality: Option<u8>,
    /// The sheet's rotation: the origin yaw, degrees.
    pub rotation_deg: f64,
    /// Metres per pixel.
    pub resolution_m_per_px: f64,
    /// Margin around the building, metres.
    pub margin_m: f64,
}

impl Default for Style {
    fn default() -> Self {
        Self {
            name: "plain",
            dark: false,
            walls: WallFill::Filled,
            colour_layers: false,
            door_arcs: false,
            labels: false,
            furniture: false,
            title_block_px: 0,
            jpeg_quality: None,
            rotation_deg: 0.0,
            resolution_m_per_px: 0.04,
            margin_m: 1.0,
        }
    }
}

/// The style names.
pub const STYLE_NAMES: [&str; 8] = [
    "plain",
    "thin",
    "hatched",
    "cad-dark",
    "architect",
    "scanned",
    "rotated",
    "coarse",
];

/// The style called `name`.
pub fn style(name: &str) -> Result<Style, SimError> {
    let d = Style::default();
    let s = match name {
        "plain" => d,
        "thin" => Style {
            name: "thin",
            walls: WallFill::Outline,
            door_arcs: true,
            ..d
        },
        "hatched" => Style {
            name: "hatched",
            walls: WallFill::Hatched,
            labels: true,
            ..d
        },
        "cad-dark" => Style {
            name: "cad-dark",
            dark: true,
            colour_layers: true,
            walls: WallFill::Outline,
            door_arcs: true,
            labels: true,
            furniture: true,
            ..d
        },
        "architect" => Style {
            name: "architect",
            walls: WallFill::Filled,
            door_arcs: true,
            labels: true,
            furniture: true,
            title_block_px: 120,
            resolution_m_per_px: 0.03,
            ..d
        },
        "scanned" => Style {
            name: "scanned",
            jpeg_quality: Some(35),
            rotation_deg: 90.0,
            door_arcs: true,
            ..d
        },
        "rotated" => Style {
            name: "rotated",
            colour_layers: true,
            rotation_deg: 27.0,
            furniture: true,
            ..d
        },
        "coarse" => Style {
            name: "coarse",
            resolution_m_per_px: 0.06,
            walls: WallFill::Hatched,
            ..d
        },
        other => {
            return Err(SimError::UnknownName {
                what: "style",
                name: other.into(),
                choices: STYLE_NAMES.join(", "),
            });
        }
    };
    Ok(s)
}
