#!/usr/bin/python3
"""What a million cylinders cost on their way into a cylcast.Scene: from numpy arrays
(float64 and float32, read where they lie) against cylcast.load of the same scene
written as a JSON file (the file's writing is not counted). A printout, not a test:

    PYTHONPATH=build/python bench/python_arrays.py [COUNT]
"""
import json
import os
import sys
import tempfile
import time

import numpy as np

import cylcast


def best_of(runs, work):
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return min(times)


def main():
    count = int(sys.argv[1]) if len(sys.argv) > 1 else 1_000_000
    rng = np.random.default_rng(1)
    base = rng.uniform(-100, 100, (count, 3))
    top = base + rng.uniform(-1, 1, (count, 3))
    radius = rng.uniform(0.05, 0.2, count)
    color = rng.uniform(0, 1, (count, 3))
    settings = dict(width=64, height=48)
    print(f"{count} cylinders into a cylcast.Scene, best of 3:")
    for dtype in (np.float64, np.float32):
        arrays = [a.astype(dtype) for a in (base, top, radius, color)]
        seconds = best_of(3, lambda: cylcast.Scene(*arrays, **settings))
        print(f"  numpy {np.dtype(dtype).name}: {seconds * 1000:8.1f} ms")
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "scene.json")
        cylinders = [dict(base=b, top=t, radius=r, color=c)
                     for b, t, r, c in zip(base.tolist(), top.tolist(), radius.tolist(), color.tolist())]
        with open(path, "w") as f:
            json.dump(dict(image=settings, cylinders=cylinders), f)
        megabytes = os.path.getsize(path) / 1e6
        seconds = best_of(3, lambda: cylcast.load(path))
        print(f"  cylcast.load of the JSON file ({megabytes:.0f} MB): {seconds * 1000:8.1f} ms")


if __name__ == "__main__":
    main()
