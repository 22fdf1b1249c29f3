"""DXF floorplans written by the Python `ezdxf` package (independent of the Rust `dxf` crate),
and SVG floorplans written by `svgwrite` (independent of the Rust `usvg` crate).

The building of `sim_bag.py` is written as a DXF in metres: each wall a closed LWPOLYLINE on
layer A-WALL, furniture circles on A-FURN, labels on A-TEXT. Checked:
- `walls --wall-layers A-WALL` draws the walls where OpenCV rasterises the same rectangles
  (mask F1 >= 0.9 at 2 px) and leaves the furniture out; with every layer the furniture is in;
- an unknown layer is refused with the layers the file has;
- `replay` with `floorplan.path: plan.dxf` and the weight-free matcher (classical) localizes
  the bag's views on the DXF's own coordinates (the bag carries no floorplan image): each
  published view pose within 0.15 m and 3 deg of the truth, checked with numpy from the output
  bag read by `rosbags`;
- polyline bulges are drawn as ezdxf's arcs; blocks (INSERT, rotated, scaled, arrays, nested,
  layer 0 taking the insert's layer), splines and ellipses where ezdxf places and flattens them.
The same building as an SVG (one user unit = 0.1 m, y down, walls as rects in group `walls`,
furniture circles in group `furniture`, labels as text): `walls --wall-layers walls` matches
OpenCV's rectangles (F1 >= 0.9) without the furniture, and `replay` with `floorplan.path:
plan.svg` localizes the views within 0.15 m and 3 deg with the classical matcher; walls drawn
as one thick stroke each keep their thickness. `walls.json` counts what was not drawn, per
layer and kind, for both formats.
"""

from __future__ import annotations

import json
import math
import re

import cv2
import ezdxf
import numpy as np
import pytest
import svgwrite

import sim_bag as sb
from test_replay_e2e import heading_error_deg, posed_views, replay, views_by_stamp
from test_walls import score

RESOLUTION_M = 0.05


def write_dxf(world: sb.World, path):
    doc = ezdxf.new("R2013", units=6)  # $INSUNITS 6: metres
    for name in ("A-WALL", "A-FURN", "A-TEXT"):
        doc.layers.add(name)
    msp = doc.modelspace()
    for b in world.walls:
        (x0, y0, _), (x1, y1, _) = b.lo, b.hi
        msp.add_lwpolyline([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], close=True,
                           dxfattribs={"layer": "A-WALL"})
    for b in world.clutter:
        cx, cy = (b.lo[0] + b.hi[0]) / 2, (b.lo[1] + b.hi[1]) / 2
        msp.add_circle((cx, cy), 0.3, dxfattribs={"layer": "A-FURN"})
        msp.add_text("CHAIR", dxfattribs={"layer": "A-TEXT", "height": 0.2}).set_placement((cx, cy))
    doc.saveas(path)


SVG_UNIT_M = 0.1  # metres per SVG user unit (floorplan.resolution for an SVG)


def svg_frame(world: sb.World):
    """The SVG canvas: the walls' extent plus 1 m, as (origin x, origin y, width, height) in
    metres; map (x, y) is user unit ((x - ox) / u, (H - (y - oy)) / u)."""
    xs = [v for b in world.walls for v in (b.lo[0], b.hi[0])]
    ys = [v for b in world.walls for v in (b.lo[1], b.hi[1])]
    return min(xs) - 1.0, min(ys) - 1.0, max(xs) - min(xs) + 2.0, max(ys) - min(ys) + 2.0


def write_svg(world: sb.World, path):
    ox, oy, w, h = svg_frame(world)
    u = SVG_UNIT_M
    dwg = svgwrite.Drawing(str(path), size=(w / u, h / u))
    walls = dwg.add(dwg.g(id="walls", fill="black", stroke="black"))
    furniture = dwg.add(dwg.g(id="furniture", fill="none", stroke="black"))
    for b in world.walls:
        (x0, y0, _), (x1, y1, _) = b.lo, b.hi
        walls.add(dwg.rect(insert=((x0 - ox) / u, (h - (y1 - oy)) / u),
                           size=((x1 - x0) / u, (y1 - y0) / u)))
    for b in world.clutter:
        cx, cy = (b.lo[0] + b.hi[0]) / 2, (b.lo[1] + b.hi[1]) / 2
        furniture.add(dwg.circle(center=((cx - ox) / u, (h - (cy - oy)) / u), r=0.3 / u))
        dwg.add(dwg.text("CHAIR", insert=((cx - ox) / u, (h - (cy - oy)) / u)))
    dwg.save()


@pytest.fixture(scope="module")
def sim(tmp_path_factory):
    folder = tmp_path_factory.mktemp("dxf")
    sim = sb.write_bag(folder, "mcap", sb.SimConfig(floorplan=False, num_views=30, max_views=10))
    write_dxf(sim.world, folder / "plan.dxf")
    write_svg(sim.world, folder / "plan.svg")
    return sim


def walls_of(run_fpl, sim, out, layers):
    plan = sim.bag.parent / "plan.dxf"
    proc = run_fpl("walls", "--floorplan", plan, "--out", out, "--resolution", RESOLUTION_M,
                   "--wall-layers", layers)
    summary = json.loads((out / "walls.json").read_text())
    mask = cv2.imread(str(out / "walls.png"), cv2.IMREAD_GRAYSCALE) > 127
    return proc, summary, mask


def truth_raster(boxes, origin, shape):
    """The boxes filled on the plan raster: pixel (u, v) covers x = ox + u r, y = oy + (H - v) r."""
    fill = np.zeros(shape, np.uint8)
    for b in boxes:
        (x0, y0, _), (x1, y1, _) = b.lo, b.hi
        corners = [(x0, y0), (x1, y1)]
        (u0, v1), (u1, v0) = [((x - origin[0]) / RESOLUTION_M,
                               shape[0] - (y - origin[1]) / RESOLUTION_M) for x, y in corners]
        cv2.rectangle(fill, (round(u0), round(v0)), (round(u1), round(v1)), 1, -1)
    return fill


def furniture_away_from_walls(world: sb.World, origin, shape) -> np.ndarray:
    """The chairs' circles (0.3 m, drawn 0.35 m) on the plan raster, less what lies near a
    wall (clutter may stand 0.2 m from one)."""
    walls = truth_raster(world.walls, origin, shape)
    furniture = np.zeros(shape, np.uint8)
    for b in world.clutter:
        cx, cy = (b.lo[0] + b.hi[0]) / 2, (b.lo[1] + b.hi[1]) / 2
        u, v = (cx - origin[0]) / RESOLUTION_M, shape[0] - (cy - origin[1]) / RESOLUTION_M
        cv2.circle(furniture, (round(u), round(v)), round(0.35 / RESOLUTION_M), 1, -1)
    disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (7, 7))
    return (furniture > 0) & ~(cv2.dilate(walls, disc) > 0)


def replay_is_within_truth(run_fpl, sim, params: str, name: str, tmp_path, kind: str) -> None:
    """`replay` of the bag with `params` (written as NAME.params.yaml beside it): the log names
    the drawing's `kind`, and at least 10 published view poses lie within 0.15 m and 3 deg of
    the truth."""
    sim_params = sim.bag.parent / f"{name}.params.yaml"
    sim_params.write_text(params)
    run = sb.SimBag(sim.config, sim.bag, sim.storage_file, sim_params, sim.world,
                    sim.floorplan, sim.views, sim.intrinsics)
    out = replay(run_fpl, run, tmp_path / "out")
    assert kind in out.proc.stderr
    truth = views_by_stamp(sim)
    posed = list(posed_views(out))
    assert len(posed) >= 10, out.proc.stderr
    for stamp, estimate in posed:
        true = truth[stamp].map_from_optical
        assert np.linalg.norm(estimate[:2, 3] - true[:2, 3]) < 0.15, stamp
        assert heading_error_deg(estimate, true) < 3.0, stamp


def test_the_wall_layer_is_drawn_where_its_rectangles_are(run_fpl, sim, tmp_path):
    proc, summary, mask = walls_of(run_fpl, sim, tmp_path / "walls", "A-WALL")
    assert "A-WALL: %d" % len(sim.world.walls) in proc.stdout
    plan = cv2.imread(str(tmp_path / "walls" / "plan.png"))
    assert summary["drawing_px_per_mask_px"] == 1.0 and mask.shape == plan.shape[:2]
    xs = [v for b in sim.world.walls for v in (b.lo[0], b.hi[0])]
    ys = [v for b in sim.world.walls for v in (b.lo[1], b.hi[1])]
    origin = (min(xs) - 1.0, min(ys) - 1.0)  # the loader's 1 m margin
    assert mask.shape == (math.ceil((max(ys) - min(ys) + 2) / RESOLUTION_M - 1e-6),
                          math.ceil((max(xs) - min(xs) + 2) / RESOLUTION_M - 1e-6))
    precision, recall, f1 = score(mask, truth_raster(sim.world.walls, origin, mask.shape))
    assert f1 >= 0.9, (precision, recall, f1)
    furniture = furniture_away_from_walls(sim.world, origin, mask.shape)
    assert not (mask & furniture).any()
    # What was left out is counted, per layer, in walls.json and in the printed source.
    n = len(sim.world.clutter)
    assert summary["vector"]["drawn"] == {"A-WALL": len(sim.world.walls)}
    assert summary["vector"]["skipped"] == {"layer A-FURN": n, "layer A-TEXT": n}
    assert f"not drawn: {n} on layer A-FURN, {n} on layer A-TEXT" in proc.stdout
    _, every_summary, every = walls_of(run_fpl, sim, tmp_path / "every", "")
    assert (every & furniture).sum() > 20
    # Every layer: the circles are drawn, the labels are a kind that is not.
    assert every_summary["vector"]["drawn"]["A-FURN"] == n
    assert every_summary["vector"]["skipped"] == {"TEXT": n}


def test_an_unknown_layer_is_refused_with_the_files_layers(run_fpl, sim, tmp_path):
    proc = run_fpl("walls", "--floorplan", sim.bag.parent / "plan.dxf", "--out", tmp_path,
                   "--wall-layers", "WALLS", check=False)
    assert proc.returncode != 0
    assert "A-WALL (%d)" % len(sim.world.walls) in proc.stderr and "A-FURN" in proc.stderr


def test_replay_localizes_on_the_dxf_with_the_classical_matcher(run_fpl, sim, tmp_path):
    params = sim.params.read_text()
    params = params.replace("      resolution:", "      path: plan.dxf\n      wall_layers: A-WALL\n"
                            "      resolution:", 1)
    params = params.replace("backend: ground_truth", "backend: classical", 1)
    replay_is_within_truth(run_fpl, sim, params, "dxf", tmp_path, "DXF")


def test_the_svg_wall_group_is_drawn_where_its_rectangles_are(run_fpl, sim, tmp_path):
    out = tmp_path / "svg"
    proc = run_fpl("walls", "--floorplan", sim.bag.parent / "plan.svg", "--out", out,
                   "--resolution", SVG_UNIT_M, "--wall-layers", "walls")
    assert "walls: %d" % len(sim.world.walls) in proc.stdout, proc.stdout
    mask = cv2.imread(str(out / "walls.png"), cv2.IMREAD_GRAYSCALE) > 127
    ox, oy, w, h = svg_frame(sim.world)
    assert mask.shape == (math.ceil(h / RESOLUTION_M - 1e-6), math.ceil(w / RESOLUTION_M - 1e-6))
    precision, recall, f1 = score(mask, truth_raster(sim.world.walls, (ox, oy), mask.shape))
    assert f1 >= 0.9, (precision, recall, f1)
    assert not (mask & furniture_away_from_walls(sim.world, (ox, oy), mask.shape)).any()
    skipped = json.loads((out / "walls.json").read_text())["vector"]["skipped"]
    n = len(sim.world.clutter)
    assert skipped == {"layer furniture": n, "text": n}, skipped


def test_svg_walls_drawn_as_thick_strokes_keep_their_thickness(run_fpl, sim, tmp_path):
    """Each wall as one `<line>` along its long side, `stroke-width` its thickness: the mask
    covers the rectangles OpenCV fills (F1 >= 0.9), as the outlined rectangles do."""
    ox, oy, w, h = svg_frame(sim.world)
    u = SVG_UNIT_M
    path = tmp_path / "strokes.svg"
    dwg = svgwrite.Drawing(str(path), size=(w / u, h / u))
    walls = dwg.add(dwg.g(id="walls", stroke="black"))
    for b in sim.world.walls:
        (x0, y0, _), (x1, y1, _) = b.lo, b.hi
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        if x1 - x0 >= y1 - y0:
            a, e, t = (x0, cy), (x1, cy), y1 - y0
        else:
            a, e, t = (cx, y0), (cx, y1), x1 - x0
        walls.add(dwg.line(start=((a[0] - ox) / u, (h - (a[1] - oy)) / u),
                           end=((e[0] - ox) / u, (h - (e[1] - oy)) / u),
                           stroke_width=t / u))
    dwg.save()
    out = tmp_path / "walls"
    run_fpl("walls", "--floorplan", path, "--out", out, "--resolution", u,
            "--wall-layers", "walls")
    mask = cv2.imread(str(out / "walls.png"), cv2.IMREAD_GRAYSCALE) > 127
    truth = truth_raster(sim.world.walls, (ox, oy), mask.shape)
    precision, recall, f1 = score(mask, truth)
    assert f1 >= 0.9, (precision, recall, f1)
    # The thickness itself: the walls' inside is drawn, not only their centre lines.
    inside = cv2.erode(truth, cv2.getStructuringElement(cv2.MORPH_RECT, (3, 3))) > 0
    assert inside.sum() > 100 and (mask & inside).sum() >= 0.9 * inside.sum()


def test_replay_localizes_on_the_svg_with_the_classical_matcher(run_fpl, sim, tmp_path):
    ox, oy, _, _ = svg_frame(sim.world)
    params = sim.params.read_text()
    params = re.sub(r"\n      resolution: [^\n]*", f"\n      resolution: {SVG_UNIT_M}", params, 1)
    params = re.sub(r"\n      origin: [^\n]*", f"\n      origin: [{ox}, {oy}, 0.0]", params, 1)
    params = params.replace("      resolution:", "      path: plan.svg\n      wall_layers: walls\n"
                            "      resolution:", 1)
    params = params.replace("backend: ground_truth", "backend: classical", 1)
    assert f"origin: [{ox}" in params, params
    replay_is_within_truth(run_fpl, sim, params, "svg", tmp_path, "SVG")


def test_polyline_bulges_are_drawn_as_the_arcs_ezdxf_computes(run_fpl, tmp_path):
    """A rounded room: an LWPOLYLINE with two bulged segments (a half circle and a quarter
    arc the other way) on A-WALL. The arcs' centres and angles come from ezdxf's own
    `bulge_to_arc`; OpenCV draws them (cv2.ellipse) on the raster and the mask matches that
    drawing (F1 >= 0.9 at 2 px), where chords would miss the half circle's far side by 2 m."""
    from ezdxf.math import bulge_to_arc
    points = [(0.0, 0.0, 0.0), (4.0, 0.0, 1.0), (4.0, 4.0, -0.4142135623730951),
              (2.0, 6.0, 0.0), (0.0, 6.0, 0.0)]  # (x, y, bulge of the segment to the next)
    doc = ezdxf.new("R2013", units=6)
    doc.layers.add("A-WALL")
    doc.modelspace().add_lwpolyline(points, format="xyb", close=True,
                                    dxfattribs={"layer": "A-WALL"})
    path = tmp_path / "round.dxf"
    doc.saveas(path)
    out = tmp_path / "walls"
    run_fpl("walls", "--floorplan", path, "--out", out, "--resolution", RESOLUTION_M)
    mask = cv2.imread(str(out / "walls.png"), cv2.IMREAD_GRAYSCALE) > 127
    # The extent: x from 0 to 6 (the half circle about (4, 2) reaches x = 6), y from 0 to 6.
    origin = (-1.0, -1.0)

    def px(x, y):
        return (x - origin[0]) / RESOLUTION_M, mask.shape[0] - (y - origin[1]) / RESOLUTION_M

    truth = np.zeros(mask.shape, np.uint8)
    for (x0, y0, b), (x1, y1, _) in zip(points, points[1:] + points[:1]):
        if b == 0.0:
            cv2.line(truth, [round(v) for v in px(x0, y0)], [round(v) for v in px(x1, y1)],
                     1, 2)
            continue
        centre, start, end, radius = bulge_to_arc((x0, y0), (x1, y1), b)
        sweep = math.degrees((end - start) % (2 * math.pi))
        # Image rows grow downwards: the counter-clockwise map angle a is -a in the image.
        cv2.ellipse(truth, [round(v) for v in px(centre.x, centre.y)],
                    (round(radius / RESOLUTION_M),) * 2, 0.0, -math.degrees(start),
                    -math.degrees(start) - sweep, 1, 2)
    precision, recall, f1 = score(mask, truth)
    assert f1 >= 0.9, (precision, recall, f1)
    # The half circle's far point (6, 2) is drawn; the chord alone stops at x = 4.
    u, v = px(6.0, 2.0)
    assert mask[round(v) - 2:round(v) + 3, round(u) - 3:round(u) + 2].any()


def pixel_of(mask, chains):
    """The pixel (u, v) of map point (x, y) on the `walls` raster of a drawing whose wall
    geometry is `chains` (lists of (x, y)): the raster spans their extent plus the 1 m margin,
    row 0 at the top."""
    xs = [x for c in chains for x, _ in c]
    ys = [y for c in chains for _, y in c]
    origin = (min(xs) - 1.0, min(ys) - 1.0)

    def px(x, y):
        return (round((x - origin[0]) / RESOLUTION_M),
                round(mask.shape[0] - (y - origin[1]) / RESOLUTION_M))

    return px


def test_multiline_walls_are_drawn_as_ezdxf_explodes_them(run_fpl, tmp_path):
    """Walls drawn as MLINEs (a wall's two faces from one centre line and a multiline style): a
    closed room with the faces 0.1 m either side of its vertices (Middle justification) and an
    open partition at 1.5 x a style's offsets from its top face (Top). ezdxf explodes each one
    into its element lines itself (`virtual_entities`, from the miters and parameters it wrote);
    OpenCV draws those lines and `walls` matches that drawing (F1 >= 0.9 at 2 px), with no MLINE
    among what was not drawn."""
    doc = ezdxf.new("R2013", units=6)
    doc.layers.add("A-WALL")
    style = doc.mline_styles.new("WALL")
    style.elements.append(0.1)
    style.elements.append(-0.1)
    msp = doc.modelspace()
    msp.add_mline([(0, 0), (6, 0), (6, 4), (0, 4)], close=True,
                  dxfattribs={"layer": "A-WALL", "style_name": "WALL", "justification": 1})
    msp.add_mline([(2, 0), (2, 4)], dxfattribs={"layer": "A-WALL", "style_name": "WALL",
                                                "scale_factor": 1.5, "justification": 0})
    lines = [[(e.dxf.start.x, e.dxf.start.y), (e.dxf.end.x, e.dxf.end.y)]
             for m in msp.query("MLINE") for e in m.virtual_entities() if e.dxftype() == "LINE"]
    assert len(lines) == 2 * 4 + 2
    path = tmp_path / "mline.dxf"
    doc.saveas(path)
    out = tmp_path / "walls"
    proc = run_fpl("walls", "--floorplan", path, "--out", out, "--resolution", RESOLUTION_M)
    assert "MLINE" not in proc.stdout, proc.stdout
    mask = cv2.imread(str(out / "walls.png"), cv2.IMREAD_GRAYSCALE) > 127
    px = pixel_of(mask, lines)
    truth = np.zeros(mask.shape, np.uint8)
    for a, b in lines:
        cv2.line(truth, px(*a), px(*b), 1, 2)
    precision, recall, f1 = score(mask, truth)
    assert f1 >= 0.9, (precision, recall, f1, proc.stdout)
    # The partition's faces are 0.3 m apart (x = 2 and 2.3): two lines, not one.
    u0, v = px(2.0, 2.0)
    u1, _ = px(2.3, 2.0)
    u_mid, _ = px(2.15, 2.0)
    assert mask[v, u0 - 1:u0 + 2].any() and mask[v, u1 - 1:u1 + 2].any()
    assert not mask[v, u_mid - 1:u_mid + 2].any()


def test_hatched_walls_are_drawn_as_ezdxf_traces_their_boundaries(run_fpl, tmp_path):
    """Walls drawn as hatches (the dxf crate does not read HATCH; the file's text is parsed):
    a solid hatch with a polyline boundary (a bulged end), a pattern hatch whose edge boundary
    has lines and a clockwise arc, a hatch inside a block inserted twice, and a furniture hatch
    on A-FURN. ezdxf traces every boundary itself (`ezdxf.path.from_hatch`, flattened; the
    block's placed by `virtual_entities`); OpenCV draws those outlines and
    `walls --wall-layers A-WALL` matches that drawing (F1 >= 0.9 at 2 px). The furniture hatch
    is counted as not drawn, and each wall hatch as drawn on A-WALL."""
    from ezdxf import path as ezpath
    doc = ezdxf.new("R2013", units=6)
    for layer in ("A-WALL", "A-FURN"):
        doc.layers.add(layer)
    msp = doc.modelspace()
    solid = msp.add_hatch(color=1, dxfattribs={"layer": "A-WALL"})
    solid.paths.add_polyline_path([(0, 0, 0), (8, 0, 0.5), (8, 0.3, 0), (0, 0.3, 0)],
                                  is_closed=True)
    pattern = msp.add_hatch(dxfattribs={"layer": "A-WALL"})
    pattern.set_pattern_fill("ANSI31", scale=0.05)
    edges = pattern.paths.add_edge_path()
    edges.add_line((0, 5), (5, 5))
    edges.add_arc((5, 4), 1.0, 90, 270, ccw=False)
    edges.add_line((5, 3), (0, 3))
    edges.add_line((0, 3), (0, 5))
    column = doc.blocks.new("COLUMN")
    column.add_hatch(dxfattribs={"layer": "0"}).paths.add_polyline_path(
        [(0, 0), (0.4, 0), (0.4, 0.4), (0, 0.4)], is_closed=True)
    for x in (2.0, 6.0):
        msp.add_blockref("COLUMN", (x, 1.5), dxfattribs={"layer": "A-WALL", "rotation": 30})
    furniture = msp.add_hatch(dxfattribs={"layer": "A-FURN"})
    furniture.paths.add_polyline_path([(2, 1), (3, 1), (3, 2), (2, 2)], is_closed=True)
    outlines = [[(v.x, v.y) for v in p.flattening(0.005)]
                for h in (solid, pattern) for p in ezpath.from_hatch(h)]
    for ref in msp.query("INSERT"):
        for h in ref.virtual_entities():
            outlines += [[(v.x, v.y) for v in p.flattening(0.005)] for p in ezpath.from_hatch(h)]
    assert len(outlines) == 4
    path = tmp_path / "hatch.dxf"
    doc.saveas(path)
    out = tmp_path / "walls"
    proc = run_fpl("walls", "--floorplan", path, "--out", out, "--resolution", RESOLUTION_M,
                   "--wall-layers", "A-WALL")
    vector = json.loads((out / "walls.json").read_text())["vector"]
    assert vector["drawn"] == {"A-WALL": 4}, vector
    assert vector["skipped"] == {"layer A-FURN": 1}, vector
    mask = cv2.imread(str(out / "walls.png"), cv2.IMREAD_GRAYSCALE) > 127
    px = pixel_of(mask, outlines)
    truth = np.zeros(mask.shape, np.uint8)
    for o in outlines:
        cv2.polylines(truth, [np.array([px(x, y) for x, y in o], np.int32)], True, 1, 2)
    precision, recall, f1 = score(mask, truth)
    assert f1 >= 0.9, (precision, recall, f1, proc.stdout)
    # The clockwise arc bulges to x = 4 (through (4, 4)), as ezdxf traces it, not to x = 6.
    u, v = px(4.0, 4.0)
    assert mask[v - 2:v + 3, u - 2:u + 3].any()
    u, v = px(6.0, 4.0)
    assert not mask[v - 2:v + 3, u - 2:u + 3].any()


def test_blocks_splines_and_ellipses_are_drawn_where_ezdxf_places_them(run_fpl, tmp_path):
    """CAD drawings keep repeated parts in blocks: a block of wall lines (on layer 0, which
    takes the layer of each insert) with a furniture line on A-FURN, inserted on A-WALL
    rotated and scaled, as a 3 x 2 array (MINSERT), and nested inside a second block; plus a
    cubic and a rational SPLINE, an ELLIPSE and an elliptical arc on A-WALL. ezdxf places and flattens every one of them itself
    (`virtual_entities`, `multi_insert`, `ezdxf.path`); OpenCV draws those polylines and
    `walls --wall-layers A-WALL` matches that drawing (F1 >= 0.9 at 2 px). The furniture line
    inside the block is left out."""
    from ezdxf import path as ezpath
    doc = ezdxf.new("R2013", units=6)
    for layer in ("A-WALL", "A-FURN"):
        doc.layers.add(layer)
    unit = doc.blocks.new("WALLS", base_point=(0.5, 0.0))
    unit.add_line((0.0, 0.0), (3.0, 0.0))
    unit.add_lwpolyline([(0.0, 0.5), (3.0, 0.5), (3.0, 2.5), (0.0, 2.5)], close=True)
    unit.add_line((1.0, 1.2), (2.0, 1.2), dxfattribs={"layer": "A-FURN"})
    pair = doc.blocks.new("PAIR")
    pair.add_blockref("WALLS", (0.0, 0.0))
    pair.add_blockref("WALLS", (0.0, 4.0), dxfattribs={"rotation": 15.0})
    msp = doc.modelspace()
    on_wall = {"layer": "A-WALL"}
    msp.add_blockref("WALLS", (2.0, 1.0), dxfattribs={**on_wall, "rotation": 30.0,
                                                       "xscale": 1.5, "yscale": 0.8})
    grid = msp.add_blockref("WALLS", (14.0, 0.0), dxfattribs={**on_wall, "rotation": 90.0})
    grid.dxf.column_count, grid.dxf.row_count = 3, 2
    grid.dxf.column_spacing, grid.dxf.row_spacing = 3.5, 4.0
    msp.add_blockref("PAIR", (0.0, 12.0), dxfattribs={**on_wall, "rotation": -20.0})
    msp.add_open_spline([(0, 20), (3, 24), (6, 18), (9, 23), (12, 20)], degree=3,
                        dxfattribs=on_wall)
    msp.add_rational_spline([(14, 14), (16, 20), (20, 14), (22, 19)], [1.0, 3.0, 0.5, 1.0],
                            degree=2, dxfattribs=on_wall)
    msp.add_ellipse((26, 6), major_axis=(3, 1.5), ratio=0.4, dxfattribs=on_wall)
    msp.add_ellipse((26, 14), major_axis=(0, 2.5), ratio=0.6, start_param=0.5,
                    end_param=4.0, dxfattribs=on_wall)
    path = tmp_path / "blocks.dxf"
    doc.saveas(path)

    # ezdxf's own placement: inserts exploded recursively (arrays cell by cell), everything
    # flattened to polylines within 1 cm.
    polylines, furniture = [], []

    def collect(entity):
        if entity.dxftype() == "INSERT":
            for cell in entity.multi_insert():
                for child in cell.virtual_entities():
                    collect(child)
            return
        points = [(v.x, v.y) for v in ezpath.make_path(entity).flattening(0.01)]
        (furniture if entity.dxf.layer == "A-FURN" else polylines).append(points)

    for entity in msp:
        collect(entity)
    # Two wall lines per placed block: 1 insert, 6 array cells, 2 nested; 2 splines, 2 ellipses.
    assert len(polylines) == 2 * (1 + 6 + 2) + 4 and len(furniture) == 9

    out = tmp_path / "walls"
    proc = run_fpl("walls", "--floorplan", path, "--out", out, "--resolution", RESOLUTION_M,
                   "--wall-layers", "A-WALL")
    mask = cv2.imread(str(out / "walls.png"), cv2.IMREAD_GRAYSCALE) > 127
    px = pixel_of(mask, polylines)
    xs = [x for p in polylines for x, _ in p]
    # The raster spans the walls' extent plus the 1 m margin.
    assert abs(mask.shape[1] - ((max(xs) - min(xs)) + 2.0) / RESOLUTION_M) <= 2, mask.shape
    truth = np.zeros(mask.shape, np.uint8)
    for points in polylines:
        cv2.polylines(truth, [np.array([px(x, y) for x, y in points], np.int32)], False, 1, 2)
    precision, recall, f1 = score(mask, truth)
    assert f1 >= 0.9, (precision, recall, f1, proc.stdout)
    for points in furniture:
        (x0, y0), (x1, y1) = points[0], points[-1]
        u, v = px((x0 + x1) / 2, (y0 + y1) / 2)
        assert not mask[v - 1:v + 2, u - 1:u + 2].any(), (u, v)
