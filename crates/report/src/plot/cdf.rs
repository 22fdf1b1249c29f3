//! Error CDF plots: the fraction of evaluated views whose error is `<=` x, which is the
//! recall at threshold x (method.md §4). Views without a pose never reach the curve, so it tops at
//! the coverage. Threshold marks are dashed vertical lines with a dot at the recall.

use super::canvas::Canvas;
use super::font;
use image::{Rgb, RgbImage};
use nalgebra::Point2;

/// Plot width, pixels.
pub(crate) const WIDTH_PX: u32 = 800;
/// Plot height, pixels.
pub(crate) const HEIGHT_PX: u32 = 500;
const LEFT_PX: f64 = 70.0;
const RIGHT_PX: f64 = 30.0;
const TOP_PX: f64 = 25.0;
const BOTTOM_PX: f64 = 55.0;

const BLACK: Rgb<u8> = Rgb([0, 0, 0]);
const GRID: Rgb<u8> = Rgb([225, 225, 225]);
/// Colour of the curve.
pub(crate) const CURVE: Rgb<u8> = Rgb([31, 90, 200]);
/// Colour of the threshold marks.
pub(crate) const THRESHOLD: Rgb<u8> = Rgb([235, 130, 0]);
const COVERAGE: Rgb<u8> = Rgb([150, 150, 150]);

/// What to plot.
pub(crate) struct CdfSpec<'a> {
    /// One entry per evaluated view; `None` for a view without a pose.
    pub errors: &'a [Option<f64>],
    /// Thresholds to mark, in the unit of the errors.
    pub thresholds: &'a [f64],
    /// Tick labels show `value * label_scale` (100 for fractions shown as percent).
    pub label_scale: f64,
    /// Appended to each tick label (`°`, `%`, `m`).
    pub unit: &'a str,
}

/// The x axis range: 1.5 times the largest threshold (1 without thresholds).
pub(crate) fn x_max(thresholds: &[f64]) -> f64 {
    let largest = thresholds
        .iter()
        .copied()
        .filter(|t| t.is_finite() && *t > 0.0)
        .fold(0.0, f64::max);
    if largest > 0.0 { 1.5 * largest } else { 1.0 }
}

/// Maps data coordinates (error, fraction) to canvas pixels.
struct Frame {
    x_max: f64,
}

impl Frame {
    fn width(&self) -> f64 {
        f64::from(WIDTH_PX) - LEFT_PX - RIGHT_PX
    }

    fn height(&self) -> f64 {
        f64::from(HEIGHT_PX) - TOP_PX - BOTTOM_PX
    }

    fn px(&self, x: f64, fraction: f64) -> Point2<f64> {
        let x = x.clamp(0.0, self.x_max);
        Point2::new(
            LEFT_PX + x / self.x_max * self.width(),
            TOP_PX + (1.0 - fraction) * self.height(),
        )
    }
}

/// Draws the CDF plot.
pub(crate) fn cdf_plot(spec: &CdfSpec<'_>) -> RgbImage {
    let frame = Frame {
        x_max: x_max(spec.thresholds),
    };
    let mut canvas = Canvas::new(WIDTH_PX, HEIGHT_PX, Rgb([255; 3]));
    draw_grid_and_ticks(&mut canvas, &frame, spec);
    let n = spec.errors.len().max(1) as f64;
    let posed = spec.errors.iter().filter(|e| e.is_some()).count() as f64;
    let coverage_y = frame.px(0.0, posed / n).y;
    canvas.dashed_line(
        Point2::new(LEFT_PX, coverage_y),
        Point2::new(LEFT_PX + frame.width(), coverage_y),
        1.0,
        3.0,
        COVERAGE,
    );
    for &t in spec.thresholds {
        let top = frame.px(t, 1.0);
        canvas.dashed_line(top, frame.px(t, 0.0), 1.0, 6.0, THRESHOLD);
    }
    draw_curve(&mut canvas, &frame, spec.errors);
    for &t in spec.thresholds {
        let hits = spec
            .errors
            .iter()
            .filter(|e| e.is_some_and(|e| e <= t))
            .count();
        canvas.disc(frame.px(t, hits as f64 / n), 4.0, CURVE);
    }
    draw_axes(&mut canvas, &frame);
    canvas.image
}

/// The empirical CDF as a staircase, clipped at the right edge.
fn draw_curve(canvas: &mut Canvas, frame: &Frame, errors: &[Option<f64>]) {
    let n = errors.len().max(1) as f64;
    let mut sorted: Vec<f64> = errors
        .iter()
        .flatten()
        .copied()
        .filter(|e| e.is_finite())
        .collect();
    sorted.sort_by(f64::total_cmp);
    let (mut x, mut level) = (0.0, 0.0);
    for (i, &e) in sorted.iter().enumerate() {
        if e > frame.x_max {
            break;
        }
        let next = (i + 1) as f64 / n;
        canvas.line(frame.px(x, level), frame.px(e, level), 2.5, CURVE);
        canvas.line(frame.px(e, level), frame.px(e, next), 2.5, CURVE);
        (x, level) = (e, next);
    }
    canvas.line(frame.px(x, level), frame.px(frame.x_max, level), 2.5, CURVE);
}

fn draw_grid_and_ticks(canvas: &mut Canvas, frame: &Frame, spec: &CdfSpec<'_>) {
    for k in 0..=4 {
        let fraction = f64::from(k) / 4.0;
        let (a, b) = (frame.px(0.0, fraction), frame.px(frame.x_max, fraction));
        canvas.line(a, b, 1.0, GRID);
        canvas.line(a, a - nalgebra::Vector2::new(6.0, 0.0), 1.0, BLACK);
        let label = format!("{}%", k * 25);
        let x = (a.x - 10.0) as i64 - font::text_width(&label, 2);
        canvas.text(x, a.y as i64 - font::HEIGHT, &label, 2, BLACK);
    }
    let step = nice_step(frame.x_max / 6.0);
    let decimals = decimals_of(step * spec.label_scale);
    let mut k = 0u32;
    loop {
        let value = f64::from(k) * step;
        if value > frame.x_max * (1.0 + 1e-9) {
            break;
        }
        let (a, b) = (frame.px(value, 0.0), frame.px(value, 1.0));
        canvas.line(a, b, 1.0, GRID);
        canvas.line(a, a + nalgebra::Vector2::new(0.0, 6.0), 1.0, BLACK);
        let label = format!("{:.*}{}", decimals, value * spec.label_scale, spec.unit);
        let x = a.x as i64 - font::text_width(&label, 2) / 2;
        canvas.text(x, (a.y + 12.0) as i64, &label, 2, BLACK);
        k += 1;
    }
}

fn draw_axes(canvas: &mut Canvas, frame: &Frame) {
    let origin = frame.px(0.0, 0.0);
    canvas.line(origin, frame.px(frame.x_max, 0.0), 1.5, BLACK);
    canvas.line(origin, frame.px(0.0, 1.0), 1.5, BLACK);
}

/// A step of 1, 2, 2.5 or 5 times a power of ten, at least `raw`.
pub(crate) fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let magnitude = 10f64.powf(raw.log10().floor());
    let normalised = raw / magnitude;
    let factor = [1.0, 2.0, 2.5, 5.0, 10.0]
        .into_iter()
        .find(|f| *f >= normalised - 1e-9)
        .unwrap_or(10.0);
    factor * magnitude
}

/// Decimals needed to print multiples of `step` exactly (up to 3).
fn decimals_of(step: f64) -> usize {
    (0..3)
        .find(|&d| {
            let scaled = step * 10f64.powi(d as i32);
            (scaled - scaled.round()).abs() < 1e-6
        })
        .unwrap_or(3)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_are_nice() {
        assert_eq!(nice_step(7.5), 10.0);
        assert_eq!(nice_step(0.05), 0.05);
        assert_eq!(nice_step(0.25), 0.25);
        assert_eq!(nice_step(0.3), 0.5);
        assert_eq!(nice_step(f64::NAN), 1.0);
        assert_eq!(decimals_of(5.0), 0);
        assert_eq!(decimals_of(0.25), 2);
        assert_eq!(x_max(&[5.0, 30.0, 10.0]), 45.0);
        assert_eq!(x_max(&[]), 1.0);
    }

    #[test]
    fn curve_height_at_a_threshold_is_the_recall() {
        // 4 views: errors 1, 2, miss, 50 (off the right edge). Recall @ 10 = 0.5.
        let errors = [Some(1.0), Some(2.0), None, Some(50.0)];
        let image = cdf_plot(&CdfSpec {
            errors: &errors,
            thresholds: &[10.0, 20.0],
            label_scale: 1.0,
            unit: "°",
        });
        assert_eq!(image.dimensions(), (WIDTH_PX, HEIGHT_PX));
        let frame = Frame { x_max: 30.0 };
        // Halfway between 2 and the right edge the curve is at 0.5.
        let p = frame.px(16.0, 0.5);
        assert_eq!(*image.get_pixel(p.x as u32, p.y as u32), CURVE);
        let above = frame.px(16.0, 0.75);
        assert_ne!(*image.get_pixel(above.x as u32, above.y as u32), CURVE);
        // The threshold mark at 20 runs from 0 to 1 (dashes start at the top).
        let mark = frame.px(20.0, 1.0);
        assert_eq!(
            *image.get_pixel(mark.x as u32, mark.y as u32 + 2),
            THRESHOLD
        );
    }
}
