//! PNG plots of the report, drawn with the `image` crate alone: no plotting or font
//! dependency. Tick labels use a built-in bitmap font; legends and titles are in `report.md`.

mod canvas;
mod cdf;
mod downscale;
mod font;
mod timeline;
mod trajectory;

pub(crate) use cdf::{CdfSpec, cdf_plot};
pub(crate) use timeline::timeline_plot;
pub(crate) use trajectory::trajectory_plot;
