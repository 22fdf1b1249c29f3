"""`floorplan_localizer walls` on real MLStructFP drawings, scored here with OpenCV.

A floor's drawing is reduced with OpenCV (INTER_AREA, as an image editor does) to 1920 px, the
binary writes its wall mask, and this test rasterises the floor's walls from `fp.json` on the
mask's raster (cv2.fillPoly of each wall rectangle) and scores the mask: precision = mask pixels
within 2 px of a wall, recall = wall outline pixels within 2 px of the mask. One floor of each
side of the split (748 train, 966 held-out); the same measure as `suite --name walls`, computed
independently of the Rust code.
"""

import json

import cv2
import numpy as np
import pytest

from conftest import REPO

DATA = REPO / "data" / "mlstructfp"
TOLERANCE_PX = 2


def floor(fid):
    fp = json.loads((DATA / "fp.json").read_text())
    meta = fp["floor"][str(fid)]
    rects = [r for r in fp["rect"].values() if r["floorID"] == fid]
    return meta, rects


def truth_mask(rects, px_per_m, shape):
    fill = np.zeros(shape, np.uint8)
    for r in rects:
        pts = np.array([[x * px_per_m, -y * px_per_m] for x, y in zip(r["x"], r["y"])])
        cv2.fillPoly(fill, [np.round(pts * 16).astype(np.int32)], 1, shift=4)
    return fill


def score(pred, fill):
    disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * TOLERANCE_PX + 1,) * 2)
    cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
    outline = (fill > 0) & (cv2.erode(fill, cross, borderValue=0) == 0)
    near_truth = cv2.dilate(fill, disc) > 0
    near_pred = cv2.dilate(pred.astype(np.uint8), disc) > 0
    precision = (pred & near_truth).sum() / max(pred.sum(), 1)
    recall = (outline & near_pred).sum() / max(outline.sum(), 1)
    return precision, recall, 2 * precision * recall / max(precision + recall, 1e-9)


@pytest.mark.parametrize("fid", [748, 966])
def test_the_mask_of_a_reduced_real_drawing_finds_its_walls(run_fpl, tmp_path, fid):
    meta, rects = floor(fid)
    full = cv2.imread(str(DATA / meta["image"]))
    factor = full.shape[1] / 1920
    small = cv2.resize(full, (1920, round(full.shape[0] / factor)), interpolation=cv2.INTER_AREA)
    plan = tmp_path / "plan.png"
    cv2.imwrite(str(plan), small)
    out = tmp_path / "walls"
    run_fpl("walls", "--floorplan", plan, "--out", out)
    summary = json.loads((out / "walls.json").read_text())
    mask = cv2.imread(str(out / "walls.png"), cv2.IMREAD_GRAYSCALE) > 127
    assert list(mask.shape[::-1]) == summary["mask_px"]
    px_per_m = meta["scale"] / factor / summary["drawing_px_per_mask_px"]
    precision, recall, f1 = score(mask, truth_mask(rects, px_per_m, mask.shape))
    assert f1 >= 0.9, (precision, recall, f1)
    assert summary["warnings"] == []
    # The overlay is red exactly where the mask is wall.
    overlay = cv2.imread(str(out / "overlay.png"))
    red = (overlay[..., 2] == 255) & (overlay[..., 1] == 0) & (overlay[..., 0] == 0)
    assert (red == mask).all()


def test_a_drawing_without_walls_is_refused_with_the_reason(run_fpl, tmp_path):
    plan = tmp_path / "blank.png"
    rng = np.random.default_rng(0)
    cv2.imwrite(str(plan), (245 + rng.integers(0, 8, (300, 400, 3))).astype(np.uint8))
    proc = run_fpl("walls", "--floorplan", plan, "--out", tmp_path / "out", check=False)
    assert proc.returncode != 0
    assert "no walls found" in proc.stderr


def test_a_cluttered_drawing_is_warned_about(run_fpl, tmp_path):
    # Dense crosshatching over the whole sheet: most of it reads as ink.
    img = np.full((400, 400, 3), 255, np.uint8)
    for k in range(-400, 400, 3):
        cv2.line(img, (k, 0), (k + 400, 400), (0, 0, 0), 1)
    plan = tmp_path / "hatch.png"
    cv2.imwrite(str(plan), img)
    proc = run_fpl("walls", "--floorplan", plan, "--out", tmp_path / "out")
    summary = json.loads((tmp_path / "out" / "walls.json").read_text())
    assert summary["wall_fraction"] > 0.25
    assert "read as walls" in proc.stderr


def test_the_cad_exports_green_layer_is_listed_and_keeping_it_raises_precision(run_fpl, tmp_path):
    # Floor 302 is a CAD export (coloured layers on a transparent sheet): every layer read as
    # wall scores about 0.25 precision; its walls are the green layer `walls` lists.
    meta, rects = floor(302)
    full = cv2.imread(str(DATA / meta["image"]))  # OpenCV drops the alpha: black sheet
    factor = full.shape[1] / 1900
    small = cv2.resize(full, (1900, round(full.shape[0] / factor)), interpolation=cv2.INTER_AREA)
    plan = tmp_path / "plan.png"
    cv2.imwrite(str(plan), small)
    scores, masks, lines = {}, {}, {}
    for colours in ("", "auto", "#00ff00"):
        out = tmp_path / f"walls{colours}"
        run_fpl("walls", "--floorplan", plan, "--out", out, "--wall-colours", colours)
        summary = json.loads((out / "walls.json").read_text())
        mask = cv2.imread(str(out / "walls.png"), cv2.IMREAD_GRAYSCALE) > 127
        px_per_m = meta["scale"] / factor / summary["drawing_px_per_mask_px"]
        scores[colours] = score(mask, truth_mask(rects, px_per_m, mask.shape))
        masks[colours], lines[colours] = mask, summary["wall_layers"]
        assert "#00ff00" in [layer["colour"] for layer in summary["colour_layers"][:3]]
    assert scores[""][0] < 0.3
    assert scores["#00ff00"][0] > 0.55 and scores["#00ff00"][2] > scores[""][2] + 0.2, scores
    # The automatic choice cannot tell this drawing's wall layer (its walls are broken into
    # room-sized pieces, and its facade and railing layers are the longest strokes): it says so
    # and keeps every ink.
    assert (masks["auto"] == masks[""]).all()
    assert lines["auto"].startswith("every ink read as walls: no colour layer"), lines["auto"]
    assert lines[""] is None


def test_auto_wall_colours_choose_a_cad_style_drawings_wall_layer(run_fpl, tmp_path):
    # A CAD-style sheet drawn here with OpenCV: white double-line walls of a row of rooms on a
    # dark screen, magenta furniture (boxes with a cross), cyan door swings and green labels,
    # each touching the walls. Every ink read as wall (the default) takes the clutter in;
    # `--wall-colours auto` keeps the white layer alone.
    img = np.full((500, 900, 3), (30, 20, 20), np.uint8)
    walls = np.zeros(img.shape[:2], np.uint8)
    white, magenta, cyan, green = (235, 235, 235), (200, 90, 200), (220, 200, 60), (120, 230, 120)
    def wall(p, q):
        for m, colour in ((walls, 1), (img, white)):
            cv2.line(m, p, q, colour, 2)
    for y in (60, 440):
        wall((40, y), (860, y))
    for x in range(40, 861, 164):
        wall((x, 60), (x, 440))
    wall((40, 240), (400, 240))
    wall((480, 240), (860, 240))
    for x in range(40, 860, 164):
        cv2.rectangle(img, (x + 2, 62), (x + 70, 130), magenta, 2)
        cv2.line(img, (x + 2, 62), (x + 70, 130), magenta, 2)
        cv2.line(img, (x + 70, 62), (x + 2, 130), magenta, 2)
        cv2.ellipse(img, (x + 120, 240), (30, 30), 0, 0, 90, cyan, 2)
        cv2.putText(img, "R%d" % x, (x + 60, 400), cv2.FONT_HERSHEY_SIMPLEX, 0.8, green, 2)
    plan = tmp_path / "cad.png"
    cv2.imwrite(str(plan), img)
    results = {}
    for colours in ("", "auto"):
        out = tmp_path / f"walls{colours}"
        run_fpl("walls", "--floorplan", plan, "--out", out, "--wall-colours", colours)
        summary = json.loads((out / "walls.json").read_text())
        mask = cv2.imread(str(out / "walls.png"), cv2.IMREAD_GRAYSCALE) > 127
        assert mask.shape == walls.shape
        results[colours] = (score(mask, walls), summary["wall_layers"])
        if colours == "":
            # The default keeps every ink and suggests what `auto` would keep.
            assert summary["auto_would"].startswith("colour layers read as walls: #ffffff")
    (p_all, _, _), _ = results[""]
    (p_auto, r_auto, _), line = results["auto"]
    assert p_all < 0.85, results
    assert p_auto > 0.98 and r_auto > 0.98, results
    assert line.startswith("colour layers read as walls: #ffffff"), line
