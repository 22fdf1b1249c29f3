//! Test scenes: a drawn building in several styles and a point cloud of the same walls.

use fpl_core::cloud::PointCloud;
use fpl_core::density::{DensityMap, DensityParams, density_map};
use fpl_core::frames::Sim2;
use fpl_core::ground_frame::GroundFrame;
use fpl_core::poses::MapGeometry;
use image::{Rgb, RgbImage};
use nalgebra::{Point2, Point3, Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// An axis-aligned wall in plan metres (x right, y down): from `a` to `b`.
#[derive(Debug, Clone, Copy)]
pub struct Wall {
    pub a: (f64, f64),
    pub b: (f64, f64),
}

fn w(a: (f64, f64), b: (f64, f64)) -> Wall {
    Wall { a, b }
}

/// A 30 x 20 m office floor: rooms of different widths on both sides of a corridor, with doors.
pub fn office() -> Vec<Wall> {
    let mut v = vec![
        w((0.0, 0.0), (30.0, 0.0)),
        w((0.0, 20.0), (30.0, 20.0)),
        w((0.0, 0.0), (0.0, 20.0)),
        w((30.0, 0.0), (30.0, 20.0)),
    ];
    // Corridor walls with doors (1 m gaps).
    let top_doors = [2.0, 9.0, 15.0, 22.5, 27.5];
    let bottom_doors = [2.0, 8.0, 15.5, 20.0, 27.0];
    for (y, doors) in [(8.0, top_doors), (10.0, bottom_doors)] {
        let mut x = 0.0;
        for d in doors {
            v.push(w((x, y), (d, y)));
            x = d + 1.0;
        }
        v.push(w((x, y), (30.0, y)));
    }
    for x in [7.0, 12.0, 20.0, 26.0] {
        v.push(w((x, 0.0), (x, 8.0)));
    }
    for x in [5.0, 14.0, 18.0, 24.0] {
        v.push(w((x, 10.0), (x, 20.0)));
    }
    v.push(w((14.0, 15.0), (16.5, 15.0)));
    v.push(w((24.0, 14.0), (30.0, 14.0)));
    v.push(w((7.0, 4.5), (9.5, 4.5)));
    v
}

/// A plan symmetric under a half turn: 20 x 10 m, one central wall with a central door.
pub fn symmetric() -> Vec<Wall> {
    vec![
        w((0.0, 0.0), (20.0, 0.0)),
        w((0.0, 10.0), (20.0, 10.0)),
        w((0.0, 0.0), (0.0, 10.0)),
        w((20.0, 0.0), (20.0, 10.0)),
        w((10.0, 0.0), (10.0, 4.5)),
        w((10.0, 5.5), (10.0, 10.0)),
        w((0.0, 3.0), (4.0, 3.0)),
        w((16.0, 7.0), (20.0, 7.0)),
    ]
}

/// A different building: a 24 x 24 m grid of equal rooms.
pub fn grid_building() -> Vec<Wall> {
    let mut v = Vec::new();
    for i in 0..=4 {
        let c = f64::from(i) * 6.0;
        v.push(w((c, 0.0), (c, 24.0)));
        v.push(w((0.0, c), (24.0, c)));
    }
    v
}

/// How a plan is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    /// 2 px black lines on white.
    ThinBlack,
    /// 0.25 m filled dark gray walls on white.
    Filled,
    /// 2 px white lines on black.
    WhiteOnBlack,
    /// 3 px blue lines on cream.
    Coloured,
}

/// Margin around the building in the drawing, metres.
pub const MARGIN_M: f64 = 1.5;

/// Plan px of plan metres.
pub fn plan_px(res: f64, p: (f64, f64)) -> Point2<f64> {
    Point2::new((p.0 + MARGIN_M) / res, (p.1 + MARGIN_M) / res)
}

/// Draws `walls` at `res` m/px in `style`, with text blobs and furniture boxes.
pub fn draw(walls: &[Wall], res: f64, style: Style, seed: u64) -> RgbImage {
    let (max_x, max_y) = walls.iter().fold((0.0f64, 0.0f64), |m, wl| {
        (m.0.max(wl.a.0).max(wl.b.0), m.1.max(wl.a.1).max(wl.b.1))
    });
    let width = ((max_x + 2.0 * MARGIN_M) / res).ceil() as u32;
    let height = ((max_y + 2.0 * MARGIN_M) / res).ceil() as u32;
    let (bg, ink, half_px) = match style {
        Style::ThinBlack => ([255, 255, 255], [0, 0, 0], 1.0),
        Style::Filled => ([255, 255, 255], [60, 60, 60], 0.125 / res),
        Style::WhiteOnBlack => ([0, 0, 0], [255, 255, 255], 1.0),
        Style::Coloured => ([250, 245, 225], [30, 60, 200], 1.5),
    };
    let mut img = RgbImage::from_pixel(width, height, Rgb(bg));
    let mut rect = |x0: f64, y0: f64, x1: f64, y1: f64, colour: [u8; 3]| {
        for y in (y0.floor().max(0.0) as u32)..(y1.ceil().max(0.0) as u32).min(height) {
            for x in (x0.floor().max(0.0) as u32)..(x1.ceil().max(0.0) as u32).min(width) {
                img.put_pixel(x, y, Rgb(colour));
            }
        }
    };
    for wl in walls {
        let (a, b) = (plan_px(res, wl.a), plan_px(res, wl.b));
        rect(
            a.x.min(b.x) - half_px,
            a.y.min(b.y) - half_px,
            a.x.max(b.x) + half_px,
            a.y.max(b.y) + half_px,
            ink,
        );
    }
    // Text blobs (room labels) and furniture boxes (1.2 x 0.6 m outlines).
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let ink_text = if style == Style::Coloured {
        [200, 30, 30]
    } else {
        ink
    };
    for _ in 0..12 {
        let p = plan_px(
            res,
            (
                rng.random_range(1.0..max_x - 2.0),
                rng.random_range(1.0..max_y - 1.0),
            ),
        );
        for k in 0..4 {
            let x = p.x + f64::from(k) * 6.0;
            rect(x, p.y, x + 3.0, p.y + 5.0, ink_text);
        }
    }
    for _ in 0..6 {
        let p = plan_px(
            res,
            (
                rng.random_range(1.0..max_x - 2.0),
                rng.random_range(1.0..max_y - 1.0),
            ),
        );
        let (bw, bh) = (1.2 / res, 0.6 / res);
        rect(p.x, p.y, p.x + bw, p.y + 1.0, ink);
        rect(p.x, p.y + bh, p.x + bw, p.y + bh + 1.0, ink);
        rect(p.x, p.y, p.x + 1.0, p.y + bh, ink);
        rect(p.x + bw, p.y, p.x + bw + 1.0, p.y + bh + 1.0, ink);
    }
    img
}

/// A window of the building the robot saw, plan metres.
#[derive(Debug, Clone, Copy)]
pub struct Window {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

/// A reconstruction of the walls inside `window`: walls 0..2.6 m, floor and ceiling, some
/// clutter boxes; `ground_flipped_from_plan_m` takes plan metres to ground `(x, -z)`.
pub fn cloud(
    walls: &[Wall],
    window: &Window,
    ground_flipped_from_plan_m: &Sim2,
    seed: u64,
) -> PointCloud {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut pts = Vec::new();
    let inside =
        |x: f64, y: f64| x >= window.x0 && x <= window.x1 && y >= window.y0 && y <= window.y1;
    let push = |pts: &mut Vec<Point3<f64>>, x: f64, y: f64, h: f64, rng: &mut ChaCha8Rng| {
        let g = ground_flipped_from_plan_m.apply(&Point2::new(x, y));
        let n = Vector3::new(
            rng.random_range(-0.01..0.01),
            rng.random_range(-0.01..0.01),
            rng.random_range(-0.01..0.01),
        );
        pts.push(Point3::new(g.x, -h, -g.y) + n);
    };
    for wl in walls {
        let len = ((wl.b.0 - wl.a.0).powi(2) + (wl.b.1 - wl.a.1).powi(2)).sqrt();
        let steps = (len / 0.03).ceil() as usize;
        let normal = ((wl.b.1 - wl.a.1) / len, -(wl.b.0 - wl.a.0) / len);
        for i in 0..=steps {
            let t = i as f64 / steps as f64;
            let (x, y) = (
                wl.a.0 + t * (wl.b.0 - wl.a.0),
                wl.a.1 + t * (wl.b.1 - wl.a.1),
            );
            if !inside(x, y) {
                continue;
            }
            for side in [-0.06, 0.06] {
                for k in 0..10 {
                    let h = 0.1 + 0.25 * f64::from(k);
                    push(
                        &mut pts,
                        x + side * normal.0,
                        y + side * normal.1,
                        h,
                        &mut rng,
                    );
                }
            }
        }
    }
    let mut y = window.y0;
    while y <= window.y1 {
        let mut x = window.x0;
        while x <= window.x1 {
            push(&mut pts, x, y, 0.0, &mut rng);
            push(&mut pts, x, y, 2.6, &mut rng);
            x += 0.08;
        }
        y += 0.08;
    }
    for _ in 0..5 {
        let (cx, cy) = (
            rng.random_range(window.x0..window.x1),
            rng.random_range(window.y0..window.y1),
        );
        for _ in 0..600 {
            let (x, y) = (
                cx + rng.random_range(0.0..0.8),
                cy + rng.random_range(0.0..0.5),
            );
            push(&mut pts, x, y, rng.random_range(0.0..0.8), &mut rng);
        }
    }
    PointCloud {
        points: pts,
        confidence: None,
    }
}

/// A chunk: density map and the true `plan_from_density` (original plan px).
pub struct Chunk {
    pub density: DensityMap,
    pub truth: Sim2,
}

/// The density map of `walls` in `window`, seen with yaw `yaw_rad` and an offset, and the truth
/// for a plan drawn at `res` m/px.
pub fn chunk(walls: &[Wall], window: &Window, res: f64, yaw_rad: f64, seed: u64) -> Chunk {
    let ground_from_plan_m = Sim2::new(1.0, yaw_rad, Vector2::new(3.0, -7.0));
    let cloud = cloud(walls, window, &ground_from_plan_m, seed);
    let ground = GroundFrame::from_gravity(Vector3::new(0.0, 1.0, 0.0)).unwrap();
    let density = density_map(&cloud, &ground, &DensityParams::default()).unwrap();
    // plan px = (m + margin) / res; ground_flipped = G(m); density = D(ground_flipped).
    let plan_px_from_m = Sim2::new(1.0 / res, 0.0, Vector2::repeat(MARGIN_M / res));
    let density_from_plan = density.projection.density_from_ground_flipped()
        * ground_from_plan_m
        * plan_px_from_m.inverse().unwrap();
    Chunk {
        truth: density_from_plan.inverse().unwrap(),
        density,
    }
}

/// The map geometry of a drawing.
pub fn geometry(img: &RgbImage, res: f64) -> MapGeometry {
    MapGeometry {
        width_px: img.width(),
        height_px: img.height(),
        resolution_m_per_px: res,
        origin: [0.0, 0.0, 0.0],
    }
}
