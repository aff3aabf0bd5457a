#!/usr/bin/python3
"""Writes a synthetic tractogram for the benchmarks: streamlines of equal length in
bundles through a brain-sized volume (about 150 x 180 x 130 mm), as MRtrix .tck
(Float32LE) or TrackVis .trk, with numpy alone. Deterministic for a given --seed.

  bench/make_tractogram.py --streamlines 200000 --points 50 -o build/brain.tck
"""
import argparse
import sys

import numpy as np

HALF_AXES = np.array([75.0, 90.0, 65.0])


def bundles(rng, count):
    """count quadratic Bezier paths (start, middle, end) in mm, of three families as a
    brain's: left-right arcs over the middle, bottom-to-top fans, front-to-back runs."""
    paths = []
    for b in range(count):
        kind, side = b % 3, (-1.0 if (b // 3) % 2 else 1.0)
        y, z = rng.uniform(-50, 50), rng.uniform(-20, 30)
        if kind == 0:
            paths.append([[-60, y, z], [0, y, z + 35], [60, y, z]])
        elif kind == 1:
            x = side * rng.uniform(15, 40)
            paths.append([[side * 10, y * 0.3, -55], [x, y * 0.5, 0], [x * 1.4, y, 50]])
        else:
            x = side * rng.uniform(20, 45)
            paths.append([[x, -75, z * 0.5], [x * 1.2, 0, z + 15], [x, 75, z * 0.5]])
    return np.array(paths)


def streamlines(count, points, seed):
    """count x points x 3 float32: each follows one of 24 bundles, a few mm off its path."""
    rng = np.random.default_rng(seed)
    paths = bundles(rng, 24)
    which = rng.integers(0, len(paths), count)
    t = np.linspace(0.0, 1.0, points)[None, :, None]
    p0, p1, p2 = (paths[which, k][:, None, :] for k in range(3))
    centre = (1 - t) ** 2 * p0 + 2 * t * (1 - t) * p1 + t ** 2 * p2
    # Fibres fan out from their bundle's middle, and wander a little.
    spread = rng.normal(scale=5.0, size=(count, 1, 3)) * (0.5 + np.sin(np.pi * t))
    wander = np.cumsum(rng.normal(scale=0.15, size=(count, points, 3)), axis=1)
    return (centre + spread + wander).astype(np.float32)


def write_tck(path, lines):
    count, points, _ = lines.shape
    header = f"mrtrix tracks\ndatatype: Float32LE\ncount: {count}\nfile: . {{}}\nEND\n"
    offset = len(header.format(0))
    offset = len(header.format(offset))  # the offset's own digits
    body = np.full((count, points + 1, 3), np.nan, "<f4")
    body[:, :points] = lines
    with open(path, "wb") as f:
        f.write(header.format(offset).encode())
        f.write(body.tobytes())
        f.write(np.full(3, np.inf, "<f4").tobytes())


def write_trk(path, lines):
    count, points, _ = lines.shape
    header = np.zeros(1000, np.uint8)
    h = header.view(np.uint8)
    h[:6] = np.frombuffer(b"TRACK\0", np.uint8)
    dims = np.array([150, 180, 130], "<i2")
    sizes = np.array([1.0, 1.0, 1.0], "<f4")
    h[6:12] = np.frombuffer(dims.tobytes(), np.uint8)
    h[12:24] = np.frombuffer(sizes.tobytes(), np.uint8)
    affine = np.eye(4, dtype="<f4")
    affine[:3, 3] = -HALF_AXES
    h[440:504] = np.frombuffer(affine.tobytes(), np.uint8)
    h[948:951] = np.frombuffer(b"RAS", np.uint8)
    h[988:992] = np.frombuffer(np.array([count], "<i4").tobytes(), np.uint8)
    h[992:996] = np.frombuffer(np.array([2], "<i4").tobytes(), np.uint8)
    h[996:1000] = np.frombuffer(np.array([1000], "<i4").tobytes(), np.uint8)
    # voxel-mm from the corner: world + half axes, plus half a voxel.
    voxmm = (lines + HALF_AXES + 0.5).astype("<f4")
    record = np.empty(count, dtype=[("n", "<i4"), ("p", "<f4", (points, 3))])
    record["n"] = points
    record["p"] = voxmm
    with open(path, "wb") as f:
        f.write(header.tobytes())
        f.write(record.tobytes())


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--streamlines", type=int, default=200000)
    parser.add_argument("--points", type=int, default=50)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("-o", "--output", required=True, help="a .tck or .trk path")
    args = parser.parse_args()
    if args.streamlines < 1 or args.points < 1:
        sys.exit("make_tractogram: --streamlines and --points must be >= 1")
    lines = streamlines(args.streamlines, args.points, args.seed)
    if args.output.endswith(".trk"):
        write_trk(args.output, lines)
    elif args.output.endswith(".tck"):
        write_tck(args.output, lines)
    else:
        sys.exit(f"make_tractogram: {args.output}: the name must end in .tck or .trk")


if __name__ == "__main__":
    main()
