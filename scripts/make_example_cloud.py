#!/usr/bin/env python3
"""Regenerates tests/data/example_room.ply: a small furnished two-room flat as a point cloud.

Why: the README's first command (`floorplan_localizer density --points
tests/data/example_room.ply --gravity 0,1,0 ...`) needs a cloud that looks like what a
reconstruction backend produces and whose density map looks like a floorplan, small enough to
live in the repository (< 300 KB).

The cloud is in camera-0 axes (OpenCV: x right, y down, z forward), the camera 1.5 m above the
floor and level, so gravity (down) is +y: `--gravity 0,1,0`. Walls (with a door between the
rooms and a window gap), floor, ceiling, furniture (table, sofa, bed, shelves), sensor noise,
far outliers with low confidence. float32 x y z and float32 confidence, binary little endian.
Seeded: running it again gives the same bytes.

Usage: python3 scripts/make_example_cloud.py [OUT.ply]
"""

import pathlib
import sys

import numpy as np

SEED = 20240611
N_POINTS = 17_500
FLOOR_Y = 1.5  # camera height above the floor (y is down)
CEILING_Y = -1.1  # 2.6 m rooms
CAMERA_XZ = (2.0, 1.8)  # camera 0 stands in room A

# Wall segments (x0, z0, x1, z1) in metres, floorplan axes; gaps are doors and windows.
WALLS = [
    (0.0, 0.0, 9.0, 0.0),
    (0.0, 4.5, 3.0, 4.5),  # room A back wall, window gap 3.0..4.0
    (4.0, 4.5, 9.0, 4.5),
    (0.0, 0.0, 0.0, 4.5),
    (9.0, 0.0, 9.0, 4.5),
    (5.0, 0.0, 5.0, 1.6),  # dividing wall with a door 1.6..2.5
    (5.0, 2.5, 5.0, 4.5),
    (5.0, 3.0, 9.0, 3.0),  # room B split: a bathroom at the back, door 6.0..6.9
]
WALL_GAPS = [(6.0, 6.9)]  # along x for the last wall
# Furniture boxes (x0, z0, x1, z1, height_m).
BOXES = [
    (1.0, 2.6, 2.6, 3.6, 0.75),  # table
    (0.2, 0.3, 2.4, 1.2, 0.9),  # sofa
    (4.3, 0.2, 4.8, 1.4, 2.0),  # shelves along the dividing wall
    (6.2, 0.4, 8.6, 2.2, 0.6),  # bed
    (8.3, 3.3, 8.9, 4.3, 0.9),  # bathroom cabinet
]


def sample_walls(rng, n):
    lengths = np.array([np.hypot(x1 - x0, z1 - z0) for x0, z0, x1, z1 in WALLS])
    idx = rng.choice(len(WALLS), size=n, p=lengths / lengths.sum())
    seg = np.array(WALLS)[idx]
    t = rng.random(n)
    x = seg[:, 0] + t * (seg[:, 2] - seg[:, 0])
    z = seg[:, 1] + t * (seg[:, 3] - seg[:, 1])
    keep = np.ones(n, dtype=bool)
    last = idx == len(WALLS) - 1
    for lo, hi in WALL_GAPS:
        keep &= ~(last & (x > lo) & (x < hi))
    y = rng.uniform(CEILING_Y, FLOOR_Y, n)
    return np.stack([x, y, z], axis=1)[keep]


def sample_boxes(rng, n):
    out = []
    areas = np.array([(b[2] - b[0]) * (b[3] - b[1]) + 2 * b[4] * ((b[2] - b[0]) + (b[3] - b[1])) for b in BOXES])
    counts = rng.multinomial(n, areas / areas.sum())
    for (x0, z0, x1, z1, h), m in zip(BOXES, counts):
        top = rng.random(m) < (x1 - x0) * (z1 - z0) / ((x1 - x0) * (z1 - z0) + 2 * h * ((x1 - x0) + (z1 - z0)))
        x = rng.uniform(x0, x1, m)
        z = rng.uniform(z0, z1, m)
        y = np.full(m, FLOOR_Y - h)
        side = ~top
        # Side points: snap to one of the four faces, random height.
        face = rng.integers(0, 4, m)
        x = np.where(side & (face == 0), x0, np.where(side & (face == 1), x1, x))
        z = np.where(side & (face == 2), z0, np.where(side & (face == 3), z1, z))
        y = np.where(side, FLOOR_Y - rng.random(m) * h, y)
        out.append(np.stack([x, y, z], axis=1))
    return np.concatenate(out)


def sample_plane(rng, n, y):
    x = rng.uniform(0.0, 9.0, n)
    z = rng.uniform(0.0, 4.5, n)
    return np.stack([x, np.full(n, y), z], axis=1)


def make_cloud(seed=SEED, n=N_POINTS):
    rng = np.random.default_rng(seed)
    parts = {
        "walls": sample_walls(rng, int(n * 0.64)),
        "boxes": sample_boxes(rng, int(n * 0.14)),
        "floor": sample_plane(rng, int(n * 0.13), FLOOR_Y),
        "ceiling": sample_plane(rng, int(n * 0.04), CEILING_Y),
    }
    conf_parts = [rng.beta(5, 2, len(p)) for p in parts.values()]
    points = np.concatenate(list(parts.values()))
    points += rng.normal(0.0, 0.008, points.shape)  # reconstruction noise
    n_out = n - len(points)
    outliers = rng.uniform([-6, -4, -6], [15, 4, 11], (n_out, 3))
    points = np.concatenate([points, outliers])
    conf = np.concatenate(conf_parts + [rng.beta(1.2, 6, n_out)]).astype(np.float32)
    points[:, 0] -= CAMERA_XZ[0]
    points[:, 2] -= CAMERA_XZ[1]
    order = rng.permutation(len(points))
    return points[order].astype(np.float32), conf[order]


def write_ply(path, points, conf):
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        "comment example_room: two furnished rooms, camera 0 axes (y down), gravity 0,1,0\n"
        f"element vertex {len(points)}\n"
        "property float x\nproperty float y\nproperty float z\nproperty float confidence\n"
        "end_header\n"
    )
    rec = np.zeros(len(points), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("confidence", "<f4")])
    rec["x"], rec["y"], rec["z"] = points[:, 0], points[:, 1], points[:, 2]
    rec["confidence"] = conf
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(header.encode() + rec.tobytes())


def main():
    repo = pathlib.Path(__file__).resolve().parents[1]
    out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else repo / "tests" / "data" / "example_room.ply"
    points, conf = make_cloud()
    write_ply(out, points, conf)
    print(f"wrote {out}: {len(points)} points, {out.stat().st_size} bytes")


if __name__ == "__main__":
    main()
