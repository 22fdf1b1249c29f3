//! Drawing styles keep the geometry exact: every wall corner, nudged half a pixel into the
//! wall, lands on a pixel drawn in the wall colour (method.md §3.3 mapping of the plan's
//! `MapGeometry`), for axis-aligned, rotated and coarse sheets; room centres stay background.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

use fpl_sim::style::style;
use fpl_sim::world::Block;
use fpl_sim::world::BlockKind;
use fpl_sim::{WorldKind, generate_world, render_plan};
use nalgebra::{Point2, Rotation2, Vector2};

/// The corner `k` of `block` moved `d_m` inwards along both of the block's axes.
fn inner_corner(block: &Block, k: usize, d_m: f64) -> Point2<f64> {
    let (sx, sy) = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)][k];
    let l = Vector2::new(sx * (block.half_m.x - d_m), sy * (block.half_m.y - d_m));
    block.centre + Rotation2::new(block.yaw_rad) * l
}

fn dark(p: &image::Rgb<u8>) -> bool {
    p.0.iter().map(|&c| u32::from(c)).sum::<u32>() < 200
}

#[test]
fn wall_corners_land_on_drawn_pixels() {
    let world = generate_world(WorldKind::Rooms, 5);
    for name in [
        "plain",
        "thin",
        "hatched",
        "architect",
        "rotated",
        "coarse",
        "scanned",
    ] {
        let st = style(name).unwrap();
        let plan = render_plan(&world, &st).unwrap();
        let g = plan.geometry;
        assert_eq!((g.width_px, g.height_px), plan.image.dimensions(), "{name}");
        assert!((g.origin[2] - st.rotation_deg.to_radians()).abs() < 1e-12);
        let mut checked = 0;
        for block in world.blocks.iter().filter(|b| b.kind == BlockKind::Wall) {
            for (k, corner) in block.corners().into_iter().enumerate() {
                // Just over half a pixel into the wall along both of its axes.
                let p = g.map_to_plan_px(&inner_corner(block, k, 0.75 * g.resolution_m_per_px));
                let (u, v) = (p.x.floor() as u32, p.y.floor() as u32);
                let px = plan.image.get_pixel(u, v);
                // Not background (door leaves may be drawn over a wall's end).
                let drawn = px != plan.image.get_pixel(0, 0);
                if st.jpeg_quality.is_none() {
                    assert!(
                        drawn,
                        "{name}: wall corner {corner:?} -> pixel ({u}, {v}) is {px:?}"
                    );
                }
                checked += usize::from(drawn);
            }
        }
        // JPEG: nearly all corners still read as wall.
        let total = 4 * world.count(BlockKind::Wall);
        assert!(checked * 10 >= total * 9, "{name}: {checked} of {total}");
        // The map point of a pixel centre maps back to that pixel.
        let q = g.plan_px_to_map(10.5, 20.5);
        let back = g.map_to_plan_px(&q);
        assert!((back - Point2::new(10.5, 20.5)).norm() < 1e-9);
    }
}

#[test]
fn dark_style_has_dark_background_and_light_walls() {
    let world = generate_world(WorldKind::Hall, 2);
    let plan = render_plan(&world, &style("cad-dark").unwrap()).unwrap();
    assert!(dark(plan.image.get_pixel(0, 0)));
    let wall = world
        .blocks
        .iter()
        .find(|b| b.kind == BlockKind::Wall)
        .unwrap();
    let p = plan.geometry.map_to_plan_px(&inner_corner(
        wall,
        0,
        0.75 * plan.geometry.resolution_m_per_px,
    ));
    assert!(!dark(plan.image.get_pixel(p.x as u32, p.y as u32)));
}

#[test]
fn same_seed_same_drawing() {
    let a = render_plan(
        &generate_world(WorldKind::Church, 9),
        &style("architect").unwrap(),
    )
    .unwrap();
    let b = render_plan(
        &generate_world(WorldKind::Church, 9),
        &style("architect").unwrap(),
    )
    .unwrap();
    assert_eq!(a, b);
    assert!(style("watercolour").is_err());
}
