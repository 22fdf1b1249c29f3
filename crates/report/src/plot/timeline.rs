//! The timeline plot of localization over time: x is the view index in stamp order; two
//! panels show each view's first published pose error (position in metres up to
//! [`MAX_POSITION_M`], angle in degrees up to [`MAX_ANGLE_DEG`], larger errors on the top
//! edge); dots are green within (10 deg, 0.5 m), orange within (20 deg, 1 m), red beyond;
//! dashed lines mark the bounds. A band above the panels gives each chunk's state over the
//! views it closed, coloured by [`state_colour`].

use super::canvas::Canvas;
use super::font;
use crate::online::{OnlineMetrics, PRECISION_DEG, PRECISION_M, RECALL_DEG, RECALL_M};
use image::{Rgb, RgbImage};
use nalgebra::Point2;

const WIDTH_PX: u32 = 1000;
const HEIGHT_PX: u32 = 420;
const LEFT_PX: f64 = 70.0;
const RIGHT_PX: f64 = 20.0;
const BAND_TOP_PX: f64 = 10.0;
const BAND_PX: f64 = 24.0;
const PANEL_PX: f64 = 160.0;
const GAP_PX: f64 = 20.0;
/// Top of the position axis, metres.
pub(crate) const MAX_POSITION_M: f64 = 3.0;
/// Top of the angle axis, degrees.
pub(crate) const MAX_ANGLE_DEG: f64 = 45.0;

const BLACK: Rgb<u8> = Rgb([0, 0, 0]);
const GRID: Rgb<u8> = Rgb([200, 200, 200]);
const GOOD: Rgb<u8> = Rgb([0, 160, 0]);
const FAIR: Rgb<u8> = Rgb([230, 140, 0]);
const BAD: Rgb<u8> = Rgb([210, 0, 0]);

/// The band colour of a tracker state.
pub(crate) fn state_colour(state: &str) -> Rgb<u8> {
    use fpl_msgs::floorplan_localizer as names;
    match state.trim() {
        names::STATE_LOCALIZED => Rgb([120, 200, 120]),
        names::STATE_AMBIGUOUS => Rgb([250, 200, 90]),
        names::STATE_NOT_LOCALIZED => Rgb([190, 190, 190]),
        names::STATE_LOST => Rgb([240, 110, 110]),
        names::STATE_FLOORPLAN_MISMATCH => Rgb([170, 110, 210]),
        names::STATE_PER_CHUNK => Rgb([150, 190, 240]),
        _ => Rgb([235, 235, 235]),
    }
}

/// Draws the timeline of `m`.
pub(crate) fn timeline_plot(m: &OnlineMetrics) -> RgbImage {
    let mut c = Canvas::new(WIDTH_PX, HEIGHT_PX, Rgb([255; 3]));
    let n = m.view_rows.len().max(1);
    let plot_w = f64::from(WIDTH_PX) - LEFT_PX - RIGHT_PX;
    let x_of = |i: f64| LEFT_PX + plot_w * (i + 0.5) / n as f64;
    // State band: each chunk from the view after the previous chunk's stamp to its own.
    let mut from = 0usize;
    for row in &m.chunk_rows {
        let to = m.view_rows.partition_point(|v| v.stamp_ns <= row.stamp_ns);
        if to > from {
            let colour = state_colour(&row.state);
            let (x0, x1) = (x_of(from as f64 - 0.5), x_of(to as f64 - 0.5));
            for y in 0..BAND_PX as i64 {
                c.line(
                    Point2::new(x0, BAND_TOP_PX + y as f64 + 0.5),
                    Point2::new(x1, BAND_TOP_PX + y as f64 + 0.5),
                    1.0,
                    colour,
                );
            }
            from = to;
        }
    }
    let top_pos = BAND_TOP_PX + BAND_PX + GAP_PX;
    let top_ang = top_pos + PANEL_PX + GAP_PX;
    panel(
        &mut c,
        top_pos,
        MAX_POSITION_M,
        &[RECALL_M, PRECISION_M],
        "m",
    );
    panel(
        &mut c,
        top_ang,
        MAX_ANGLE_DEG,
        &[RECALL_DEG, PRECISION_DEG],
        "deg",
    );
    for (i, v) in m.view_rows.iter().enumerate() {
        let Some(e) = v.first_error else { continue };
        let colour = if e.within(RECALL_DEG, RECALL_M) {
            GOOD
        } else if e.within(PRECISION_DEG, PRECISION_M) {
            FAIR
        } else {
            BAD
        };
        let x = x_of(i as f64);
        let y_pos = top_pos + PANEL_PX * (1.0 - (e.position_m / MAX_POSITION_M).min(1.0));
        let y_ang = top_ang + PANEL_PX * (1.0 - (e.angular_deg / MAX_ANGLE_DEG).min(1.0));
        c.disc(Point2::new(x, y_pos), 2.5, colour);
        c.disc(Point2::new(x, y_ang), 2.5, colour);
    }
    // View index ticks.
    let bottom = top_ang + PANEL_PX;
    let step = tick_step(n);
    let mut k = 0;
    while k < n {
        let x = x_of(k as f64);
        c.line(
            Point2::new(x, bottom),
            Point2::new(x, bottom + 5.0),
            1.0,
            BLACK,
        );
        c.text(
            x as i64 - 4,
            (bottom + 8.0) as i64,
            &k.to_string(),
            1,
            BLACK,
        );
        k += step;
    }
    c.image
}

/// A tick every 1, 2, 5, 10, ... views, at most about 20 ticks.
fn tick_step(n: usize) -> usize {
    let mut step = 1;
    for s in [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000] {
        step = s;
        if n / s <= 20 {
            break;
        }
    }
    step
}

/// A panel frame from `top`, its axis up to `max` with labels, dashed bounds.
fn panel(c: &mut Canvas, top: f64, max: f64, bounds: &[f64], unit: &str) {
    let (l, r) = (LEFT_PX, f64::from(WIDTH_PX) - RIGHT_PX);
    let bottom = top + PANEL_PX;
    for (a, b) in [
        ((l, top), (r, top)),
        ((l, bottom), (r, bottom)),
        ((l, top), (l, bottom)),
        ((r, top), (r, bottom)),
    ] {
        c.line(Point2::new(a.0, a.1), Point2::new(b.0, b.1), 1.0, BLACK);
    }
    for &b in bounds {
        let y = bottom - PANEL_PX * b / max;
        c.dashed_line(Point2::new(l, y), Point2::new(r, y), 1.0, 6.0, GRID);
        c.text(4, y as i64 - font::HEIGHT / 2, &format!("{b}"), 1, BLACK);
    }
    c.text(4, top as i64, &format!("{max} {unit}"), 1, BLACK);
    c.text(4, bottom as i64 - font::HEIGHT, "0", 1, BLACK);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::online::{OnlineChunkRow, OnlineView, PoseError};

    fn metrics() -> OnlineMetrics {
        let view = |i: i64, e: Option<f64>| OnlineView {
            stamp_ns: i,
            first_chunk_id: e.map(|_| 0),
            first_error: e.map(|p| PoseError {
                angular_deg: 2.0,
                position_m: p,
            }),
        };
        let row = |id: u32, stamp_ns: i64, state: &str| OnlineChunkRow {
            chunk_id: id,
            stamp_ns,
            state: state.into(),
            published: true,
            median_error: None,
            correct: false,
            wrong: false,
        };
        OnlineMetrics {
            views: 4,
            views_published: 2,
            recall: 0.25,
            late_recall: None,
            precision: Some(0.5),
            chunks: 2,
            chunks_published: 2,
            chunks_wrong: 0,
            first_fix: None,
            wrong_episodes: 0,
            longest_wrong_episode: 0,
            kidnap: None,
            published_any: true,
            mismatch_reached: false,
            final_state: None,
            view_rows: vec![
                view(0, None),
                view(1, None),
                view(2, Some(0.1)),
                view(3, Some(5.0)),
            ],
            chunk_rows: vec![row(0, 1, "NOT_LOCALIZED"), row(1, 3, "LOCALIZED")],
        }
    }

    #[test]
    fn bands_follow_the_states_and_dots_their_errors() {
        let img = timeline_plot(&metrics());
        assert_eq!(img.dimensions(), (WIDTH_PX, HEIGHT_PX));
        let plot_w = f64::from(WIDTH_PX) - LEFT_PX - RIGHT_PX;
        let x = |i: f64| (LEFT_PX + plot_w * (i + 0.5) / 4.0) as u32;
        let band_y = (BAND_TOP_PX + BAND_PX / 2.0) as u32;
        assert_eq!(
            *img.get_pixel(x(0.0), band_y),
            state_colour("NOT_LOCALIZED")
        );
        assert_eq!(*img.get_pixel(x(3.0), band_y), state_colour("LOCALIZED"));
        let top_pos = BAND_TOP_PX + BAND_PX + GAP_PX;
        // View 2: 0.1 m, green; view 3: beyond the axis, red on the top edge.
        let y2 = (top_pos + PANEL_PX * (1.0 - 0.1 / MAX_POSITION_M)) as u32;
        assert_eq!(*img.get_pixel(x(2.0), y2), GOOD);
        assert_eq!(*img.get_pixel(x(3.0), top_pos as u32 + 1), BAD);
        assert_eq!(tick_step(150), 10);
    }
}
