//! The trajectory plot: true camera centres in green and estimated ones in red on the
//! floorplan, each camera's heading a short tick, a grey line from each true centre to its
//! estimate. Positions go map -> plan pixels through `MapGeometry::map_to_plan_px` (method.md §3.3),
//! then to the canvas: the floorplan downscaled to at most [`MAX_SIDE_PX`] keeping its lines
//! (`downscale`), in light grey, or,
//! without a floorplan, a white canvas fitted to the trajectories with the plan's outline.

use super::canvas::Canvas;
use super::downscale::{Downscaled, downscale_keeping_lines};
use crate::{ReportInput, ReportView};
use fpl_core::frames::Rigid3;
use fpl_core::poses::{MapGeometry, camera_heading};
use image::{Rgb, RgbImage};
use nalgebra::{Point2, Vector2};

/// Longest side of the plot with a floorplan, pixels.
pub(crate) const MAX_SIDE_PX: u32 = 1600;
/// Longest side of the plot without a floorplan, pixels.
pub(crate) const FITTED_SIDE_PX: u32 = 800;
/// Colour of the true trajectory.
pub(crate) const TRUTH: Rgb<u8> = Rgb([0, 170, 0]);
/// Colour of the estimated trajectory.
pub(crate) const ESTIMATE: Rgb<u8> = Rgb([220, 0, 0]);
const LINK: Rgb<u8> = Rgb([160, 160, 160]);
const OUTLINE: Rgb<u8> = Rgb([120, 120, 120]);
const TICK_PX: f64 = 14.0;
/// Most markers drawn per track.
const MAX_MARKERS: usize = 300;
const LINE_PX: f64 = 2.0;
const ESTIMATE_LINE_PX: f64 = 1.0;
const DOT_RADIUS_PX: f64 = 3.0;

/// Plan pixels -> canvas pixels: `((u - u0) sx, (v - v0) sy)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PlanToCanvas {
    /// Plan pixel at the canvas' top-left corner.
    pub corner: Point2<f64>,
    /// Canvas pixels per plan pixel along u and v.
    pub scale: Vector2<f64>,
}

impl PlanToCanvas {
    /// The canvas point of a plan pixel.
    pub fn apply(&self, plan: &Point2<f64>) -> Point2<f64> {
        let d = plan - self.corner;
        Point2::new(d.x * self.scale.x, d.y * self.scale.y)
    }
}

/// A camera drawn on the plot: centre and heading in plan pixels.
#[derive(Debug, Clone, Copy)]
struct PlanCamera {
    centre: Point2<f64>,
    heading: Option<Vector2<f64>>,
}

/// Draws the trajectory plot; also returns where plan pixels land on it.
pub(crate) fn trajectory_plot(input: &ReportInput) -> (RgbImage, PlanToCanvas) {
    let mut views: Vec<&ReportView> = input.views.iter().collect();
    views.sort_by_key(|v| v.stamp_ns);
    let g = &input.geometry;
    let truth: Vec<Option<PlanCamera>> = views
        .iter()
        .map(|v| {
            v.truth_map_from_camera
                .as_ref()
                .and_then(|p| plan_camera(p, g))
        })
        .collect();
    let estimate: Vec<Option<PlanCamera>> = views
        .iter()
        .map(|v| {
            v.estimate_map_from_camera
                .as_ref()
                .and_then(|p| plan_camera(p, g))
        })
        .collect();
    let (mut canvas, to_canvas) = match &input.floorplan {
        Some(plan) => floorplan_canvas(plan, g),
        None => fitted_canvas(truth.iter().chain(&estimate).flatten(), g),
    };
    let pairs: Vec<(&PlanCamera, &PlanCamera)> = truth
        .iter()
        .zip(&estimate)
        .filter_map(|(t, e)| t.as_ref().zip(e.as_ref()))
        .collect();
    for (t, e) in pairs.iter().step_by(marker_stride(pairs.len())) {
        let (a, b) = (to_canvas.apply(&t.centre), to_canvas.apply(&e.centre));
        canvas.line(a, b, 1.0, LINK);
    }
    // Layers: the estimate's polyline under the truth's (which is smooth and thin), then
    // every marker, estimates last, so neither track hides the other.
    let (truth, estimate) = (
        canvas_points(&truth, &to_canvas),
        canvas_points(&estimate, &to_canvas),
    );
    draw_polyline(&mut canvas, &estimate, ESTIMATE_LINE_PX, ESTIMATE);
    draw_polyline(&mut canvas, &truth, LINE_PX, TRUTH);
    draw_markers(&mut canvas, &truth, TRUTH);
    draw_markers(&mut canvas, &estimate, ESTIMATE);
    (canvas.image, to_canvas)
}

/// The camera's centre and heading in plan pixels; `None` for a non-finite pose.
fn plan_camera(map_from_camera: &Rigid3, g: &MapGeometry) -> Option<PlanCamera> {
    let t = map_from_camera.translation.vector;
    let centre_map = Point2::new(t.x, t.y);
    if !(centre_map.x.is_finite() && centre_map.y.is_finite()) {
        return None;
    }
    let centre = g.map_to_plan_px(&centre_map);
    let heading = camera_heading(map_from_camera).ok().and_then(|h| {
        let ahead = g.map_to_plan_px(&(centre_map + h.into_inner())) - centre;
        let n = ahead.norm();
        (n.is_finite() && n > 0.0).then(|| ahead / n)
    });
    Some(PlanCamera { centre, heading })
}

/// Every how many cameras a marker (dot, tick, link) is drawn, so that at most
/// [`MAX_MARKERS`] are: a long replay would otherwise bury its tracks under them.
fn marker_stride(num_cameras: usize) -> usize {
    num_cameras.div_ceil(MAX_MARKERS).max(1)
}

/// The cameras' canvas points and unit canvas headings.
fn canvas_points(
    cameras: &[Option<PlanCamera>],
    to_canvas: &PlanToCanvas,
) -> Vec<(Point2<f64>, Option<Vector2<f64>>)> {
    cameras
        .iter()
        .flatten()
        .map(|c| {
            let heading = c.heading.map(|h| canvas_direction(h, to_canvas));
            (to_canvas.apply(&c.centre), heading)
        })
        .collect()
}

/// The polyline through the cameras in stamp order.
fn draw_polyline(
    canvas: &mut Canvas,
    points: &[(Point2<f64>, Option<Vector2<f64>>)],
    width_px: f64,
    colour: Rgb<u8>,
) {
    for pair in points.windows(2) {
        if let [(a, _), (b, _)] = pair {
            canvas.line(*a, *b, width_px, colour);
        }
    }
}

/// A dot at a camera and a tick along its heading, for every [`marker_stride`]-th camera.
fn draw_markers(
    canvas: &mut Canvas,
    points: &[(Point2<f64>, Option<Vector2<f64>>)],
    colour: Rgb<u8>,
) {
    for (p, heading) in points.iter().step_by(marker_stride(points.len())) {
        canvas.disc(*p, DOT_RADIUS_PX, colour);
        if let Some(h) = heading {
            canvas.line(*p, p + h * TICK_PX, LINE_PX, colour);
        }
    }
}

/// A plan-pixel direction on the canvas (axes may scale differently), unit length.
fn canvas_direction(h: Vector2<f64>, to_canvas: &PlanToCanvas) -> Vector2<f64> {
    let d = h.component_mul(&to_canvas.scale);
    let n = d.norm();
    if n > 0.0 { d / n } else { h }
}

/// The floorplan, downscaled to fit [`MAX_SIDE_PX`] and lightened so the tracks stand out.
fn floorplan_canvas(plan: &RgbImage, g: &MapGeometry) -> (Canvas, PlanToCanvas) {
    let Downscaled { mut image, factor } = downscale_keeping_lines(plan, MAX_SIDE_PX);
    // Grey and light, so that only the tracks are coloured.
    for p in image.pixels_mut() {
        let [r, g, b] = p.0.map(u32::from);
        let luminance = (299 * r + 587 * g + 114 * b) / 1000;
        p.0 = [(255 - (255 - luminance) / 2) as u8; 3];
    }
    // Image pixels per plan pixel (1 unless the image and the geometry disagree), then the
    // downscale factor.
    let per_plan_px = |image_px: u32, plan_px: u32| {
        f64::from(image_px) / f64::from(plan_px.max(1)) / f64::from(factor)
    };
    let to_canvas = PlanToCanvas {
        corner: Point2::origin(),
        scale: Vector2::new(
            per_plan_px(plan.width(), g.width_px),
            per_plan_px(plan.height(), g.height_px),
        ),
    };
    (Canvas { image }, to_canvas)
}

/// A white canvas around the cameras (the plan's rectangle when there are none), with a 5 %
/// margin, longest side [`FITTED_SIDE_PX`], and the plan's outline.
fn fitted_canvas<'a>(
    cameras: impl Iterator<Item = &'a PlanCamera>,
    g: &MapGeometry,
) -> (Canvas, PlanToCanvas) {
    let (mut lo, mut hi) = (
        Point2::new(f64::MAX, f64::MAX),
        Point2::new(f64::MIN, f64::MIN),
    );
    for c in cameras {
        lo = lo.inf(&c.centre);
        hi = hi.sup(&c.centre);
    }
    if lo.x > hi.x {
        (lo, hi) = (
            Point2::origin(),
            Point2::new(f64::from(g.width_px), f64::from(g.height_px)),
        );
    }
    let extent = (hi - lo).max().max(1.0);
    let margin = 0.05 * extent + TICK_PX;
    let (lo, hi) = (lo - Vector2::repeat(margin), hi + Vector2::repeat(margin));
    let span = hi - lo;
    let scale = f64::from(FITTED_SIDE_PX) / span.max();
    let size = |s: f64| ((s * scale).round() as u32).clamp(1, FITTED_SIDE_PX);
    let mut canvas = Canvas::new(size(span.x), size(span.y), Rgb([255; 3]));
    let to_canvas = PlanToCanvas {
        corner: lo,
        scale: Vector2::repeat(scale),
    };
    let (w, h) = (f64::from(g.width_px), f64::from(g.height_px));
    let corners = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h), (0.0, 0.0)]
        .map(|(u, v)| to_canvas.apply(&Point2::new(u, v)));
    for pair in corners.windows(2) {
        if let [a, b] = pair {
            canvas.dashed_line(*a, *b, 1.0, 5.0, OUTLINE);
        }
    }
    (canvas, to_canvas)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Vector3};

    /// A level camera at map (x, y), optical axis along map +x.
    fn camera(x: f64, y: f64) -> Rigid3 {
        // Rotating camera z (forward) onto map +x and camera y (down) onto map -z.
        let r = nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::new(
            0.0, 0.0, 1.0, //
            -1.0, 0.0, 0.0, //
            0.0, -1.0, 0.0,
        ));
        Isometry3::from_parts(
            Vector3::new(x, y, 1.2).into(),
            nalgebra::UnitQuaternion::from_rotation_matrix(&r),
        )
    }

    fn input(floorplan: Option<RgbImage>, views: Vec<ReportView>) -> ReportInput {
        ReportInput {
            scene_name: "t".into(),
            floorplan,
            geometry: MapGeometry {
                width_px: 200,
                height_px: 100,
                resolution_m_per_px: 0.1,
                origin: [0.0, 0.0, 0.0],
            },
            views,
            chunks: vec![],
            notes: vec![],
        }
    }

    fn view(stamp_ns: i64, truth: (f64, f64), estimate: Option<(f64, f64)>) -> ReportView {
        ReportView {
            stamp_ns,
            chunk_id: None,
            truth_map_from_camera: Some(camera(truth.0, truth.1)),
            estimate_map_from_camera: estimate.map(|(x, y)| camera(x, y)),
        }
    }

    #[test]
    fn tracks_are_drawn_where_the_plan_pixels_are() {
        let plan = RgbImage::from_pixel(200, 100, Rgb([0, 0, 0]));
        let views = vec![
            view(0, (2.0, 5.0), Some((2.0, 2.0))),
            view(1, (12.0, 5.0), Some((12.0, 2.0))),
        ];
        let (image, to_canvas) = trajectory_plot(&input(Some(plan), views));
        assert_eq!(image.dimensions(), (200, 100));
        assert_eq!(to_canvas.scale, Vector2::new(1.0, 1.0));
        // Map (7, 5) m is plan pixel (70, 50), on the green segment; (7, 2) m is (70, 80).
        assert_eq!(*image.get_pixel(70, 50), TRUTH);
        assert_eq!(*image.get_pixel(70, 80), ESTIMATE);
        // The heading tick of the last camera points along +u from (120, 50).
        assert_eq!(*image.get_pixel(130, 50), TRUTH);
        // Black drawing is lightened to mid grey.
        assert_eq!(*image.get_pixel(5, 5), Rgb([128; 3]));
    }

    #[test]
    fn large_floorplans_are_downscaled() {
        let plan = RgbImage::from_pixel(3200, 1000, Rgb([255; 3]));
        let mut i = input(Some(plan), vec![view(0, (2.0, 5.0), None)]);
        i.geometry.width_px = 3200;
        i.geometry.height_px = 1000;
        let (image, to_canvas) = trajectory_plot(&i);
        assert_eq!(image.dimensions(), (1600, 500));
        let p = to_canvas.apply(&Point2::new(20.0, 950.0));
        assert_eq!(*image.get_pixel(p.x as u32, p.y as u32), TRUTH);
    }

    #[test]
    fn without_a_floorplan_the_canvas_fits_the_tracks() {
        let views = vec![
            view(0, (0.0, 0.0), Some((1.0, 0.5))),
            view(1, (3.0, 1.0), None),
        ];
        let (image, to_canvas) = trajectory_plot(&input(None, views));
        assert_eq!(image.width().max(image.height()), FITTED_SIDE_PX);
        let g = input(None, vec![]).geometry;
        for (x, y, colour) in [(0.0, 0.0, TRUTH), (3.0, 1.0, TRUTH), (1.0, 0.5, ESTIMATE)] {
            let p = to_canvas.apply(&g.map_to_plan_px(&Point2::new(x, y)));
            assert!(p.x > 0.0 && p.y > 0.0 && p.x < f64::from(image.width()));
            assert_eq!(*image.get_pixel(p.x as u32, p.y as u32), colour);
        }
        // No camera at all: the plan's rectangle.
        let (empty, _) = trajectory_plot(&input(None, vec![]));
        assert_eq!(empty.width(), FITTED_SIDE_PX);
    }
}
