//! A small raster canvas: clipped thick lines, dashes, discs and bitmap text on an
//! [`RgbImage`]. Coordinates are continuous pixels, the centre of pixel `(i, j)` at
//! `(i + 0.5, j + 0.5)` (the project's convention, `core` module doc).

use super::font;
use image::{Rgb, RgbImage};
use nalgebra::Point2;

/// Lines are drawn as discs stamped this far apart, pixels.
const STEP_PX: f64 = 0.5;

/// An image being drawn on.
pub(crate) struct Canvas {
    /// The pixels.
    pub image: RgbImage,
}

impl Canvas {
    /// A canvas of one colour.
    pub fn new(width_px: u32, height_px: u32, colour: Rgb<u8>) -> Self {
        Self {
            image: RgbImage::from_pixel(width_px, height_px, colour),
        }
    }

    /// Sets a pixel; coordinates outside the image are ignored.
    pub fn put(&mut self, x: i64, y: i64, colour: Rgb<u8>) {
        let (Ok(x), Ok(y)) = (u32::try_from(x), u32::try_from(y)) else {
            return;
        };
        if let Some(p) = self.image.get_pixel_mut_checked(x, y) {
            *p = colour;
        }
    }

    /// A filled disc; a radius below 0.75 px sets the one pixel under the centre.
    pub fn disc(&mut self, centre: Point2<f64>, radius_px: f64, colour: Rgb<u8>) {
        if !(centre.x.is_finite() && centre.y.is_finite()) {
            return;
        }
        if radius_px < 0.75 {
            self.put(centre.x.floor() as i64, centre.y.floor() as i64, colour);
            return;
        }
        let r2 = radius_px * radius_px;
        let (y0, y1) = (
            (centre.y - radius_px).floor() as i64,
            (centre.y + radius_px).ceil() as i64,
        );
        let (x0, x1) = (
            (centre.x - radius_px).floor() as i64,
            (centre.x + radius_px).ceil() as i64,
        );
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (dx, dy) = (x as f64 + 0.5 - centre.x, y as f64 + 0.5 - centre.y);
                if dx * dx + dy * dy <= r2 {
                    self.put(x, y, colour);
                }
            }
        }
    }

    /// A line of the given width, clipped to the canvas.
    pub fn line(&mut self, a: Point2<f64>, b: Point2<f64>, width_px: f64, colour: Rgb<u8>) {
        let Some((a, b)) = self.clip(a, b, width_px) else {
            return;
        };
        let steps = ((b - a).norm() / STEP_PX).ceil().max(1.0) as usize;
        for k in 0..=steps {
            let t = k as f64 / steps as f64;
            self.disc(a + (b - a) * t, width_px / 2.0, colour);
        }
    }

    /// A dashed line: `dash_px` drawn, `dash_px` left out, from `a`.
    pub fn dashed_line(
        &mut self,
        a: Point2<f64>,
        b: Point2<f64>,
        width_px: f64,
        dash_px: f64,
        colour: Rgb<u8>,
    ) {
        let length = (b - a).norm();
        if !(length.is_finite() && length > 0.0 && dash_px > 0.0) {
            return;
        }
        let direction = (b - a) / length;
        let mut start = 0.0;
        while start < length {
            let end = (start + dash_px).min(length);
            self.line(a + direction * start, a + direction * end, width_px, colour);
            start += 2.0 * dash_px;
        }
    }

    /// Text with its top-left corner at `(x, y)`, glyphs `scale` times the font's size.
    pub fn text(&mut self, x: i64, y: i64, text: &str, scale: u32, colour: Rgb<u8>) {
        let s = i64::from(scale.max(1));
        for (index, c) in text.chars().enumerate() {
            let left = x + index as i64 * font::ADVANCE * s;
            for (row, bits) in font::glyph(c).iter().enumerate() {
                for col in 0..font::WIDTH {
                    if bits & (1 << (font::WIDTH - 1 - col)) != 0 {
                        self.block(left + col * s, y + row as i64 * s, s, colour);
                    }
                }
            }
        }
    }

    /// An `s` x `s` block of pixels.
    fn block(&mut self, x: i64, y: i64, s: i64, colour: Rgb<u8>) {
        for dy in 0..s {
            for dx in 0..s {
                self.put(x + dx, y + dy, colour);
            }
        }
    }

    /// Liang-Barsky clipping of the segment to the canvas grown by the line width; `None`
    /// when nothing of it is visible or an end is not finite.
    fn clip(
        &self,
        a: Point2<f64>,
        b: Point2<f64>,
        width_px: f64,
    ) -> Option<(Point2<f64>, Point2<f64>)> {
        if !(a.iter().chain(b.iter()).all(|v| v.is_finite())) {
            return None;
        }
        let pad = width_px.max(1.0);
        let max = [
            f64::from(self.image.width()) + pad,
            f64::from(self.image.height()) + pad,
        ];
        let d = b - a;
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for axis in 0..2 {
            for (p, q) in [(-d[axis], a[axis] + pad), (d[axis], max[axis] - a[axis])] {
                if p == 0.0 {
                    if q < 0.0 {
                        return None;
                    }
                } else if p < 0.0 {
                    t0 = t0.max(q / p);
                } else {
                    t1 = t1.min(q / p);
                }
            }
        }
        (t0 <= t1).then(|| (a + d * t0, a + d * t1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const WHITE: Rgb<u8> = Rgb([255; 3]);
    const RED: Rgb<u8> = Rgb([255, 0, 0]);

    fn count(c: &Canvas, colour: Rgb<u8>) -> usize {
        c.image.pixels().filter(|p| **p == colour).count()
    }

    #[test]
    fn horizontal_line_covers_its_pixels() {
        let mut c = Canvas::new(20, 10, WHITE);
        c.line(Point2::new(2.5, 4.5), Point2::new(12.5, 4.5), 1.0, RED);
        for x in 2..=12 {
            assert_eq!(*c.image.get_pixel(x, 4), RED, "x = {x}");
        }
        assert_eq!(count(&c, RED), 11);
    }

    #[test]
    fn far_away_and_non_finite_lines_are_clipped_cheaply() {
        let mut c = Canvas::new(10, 10, WHITE);
        c.line(Point2::new(-1e12, 5.0), Point2::new(1e12, 5.0), 1.0, RED);
        assert_eq!(count(&c, RED), 10);
        c.line(
            Point2::new(-1e12, -50.0),
            Point2::new(1e12, -50.0),
            3.0,
            WHITE,
        );
        c.line(
            Point2::new(f64::NAN, 0.0),
            Point2::new(5.0, 5.0),
            3.0,
            WHITE,
        );
        assert_eq!(count(&c, RED), 10);
    }

    #[test]
    fn dashes_leave_gaps_and_discs_are_round() {
        let mut c = Canvas::new(40, 5, WHITE);
        c.dashed_line(Point2::new(0.5, 2.5), Point2::new(39.5, 2.5), 1.0, 5.0, RED);
        assert_eq!(*c.image.get_pixel(2, 2), RED);
        assert_eq!(*c.image.get_pixel(8, 2), WHITE);
        let mut d = Canvas::new(11, 11, WHITE);
        d.disc(Point2::new(5.5, 5.5), 3.0, RED);
        assert_eq!(*d.image.get_pixel(5, 5), RED);
        assert_eq!(*d.image.get_pixel(2, 2), WHITE);
        assert_eq!(count(&d, RED), 29);
    }

    #[test]
    fn text_draws_glyph_pixels() {
        let mut c = Canvas::new(30, 10, WHITE);
        c.text(1, 1, "1", 1, RED);
        // The glyph "1" has a 3-pixel foot on its last row.
        let foot: Vec<bool> = (2..5).map(|x| *c.image.get_pixel(x, 7) == RED).collect();
        assert_eq!(foot, vec![true; 3]);
        c.text(-100, -100, "888", 3, RED); // off the canvas: ignored
    }
}
