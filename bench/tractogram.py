#!/usr/bin/python3
"""Tractograms at scale: load, build, render and peak memory of `cylcast render` on
synthetic .tck files of 10^6 and 10^7 segments (bench/make_tractogram.py: streamlines of
51 points, 2 x 10^4 and 2 x 10^5 of them), at 1920x1080 with the import settings
(4 samples a pixel, 8 occlusion rays a sample, shadows), on each backend; and the
reader alone on a warm file (cylcast_import_bench --tractogram), in MB/s.

    bench/tractogram.py                     # 10^6 and 10^7, both backends
    bench/tractogram.py --segments 1000000 --backends cpu

The files are written once into build/bench-tractograms/ and kept. Needs numpy.
"""
import argparse
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILD = os.path.join(ROOT, "build")
STATS = re.compile(r"stats: load ([\d.]+) ms, build ([\d.]+) ms, render ([\d.]+) ms, write ([\d.]+) ms, peak (\d+) MB")
READ = re.compile(r"read ([\d.]+) s \((\d+) MB/s\), draw ([\d.]+) s")
POINTS = 51


def tractogram(segments):
    folder = os.path.join(BUILD, "bench-tractograms")
    os.makedirs(folder, exist_ok=True)
    path = os.path.join(folder, f"{segments}.tck")
    if not os.path.exists(path):
        subprocess.run([sys.executable, os.path.join(ROOT, "bench", "make_tractogram.py"), "--streamlines",
                        str(segments // (POINTS - 1)), "--points", str(POINTS), "-o", path], check=True)
    return path


def reader(path):
    out = subprocess.run([os.path.join(BUILD, "cylcast_import_bench"), "--tractogram", path], check=True,
                         capture_output=True, text=True).stdout
    m = READ.search(out)
    return float(m[1]), int(m[2]), float(m[3])


def render(path, backend):
    r = subprocess.run([os.path.join(BUILD, "cylcast"), "render", path, "--width", "1920", "--height", "1080",
                        "--backend", backend, "--stats", "-q", "-o", os.path.join(os.path.dirname(path), "out.png")],
                       capture_output=True, text=True)
    m = STATS.search(r.stderr)
    if r.returncode != 0 or not m:
        sys.exit(f"tractogram.py: cylcast render {path} --backend {backend} failed:\n{r.stderr}")
    return [float(m[k]) / 1000 for k in range(1, 5)] + [int(m[5])]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--segments", type=int, nargs="+", default=[10**6, 10**7])
    parser.add_argument("--backends", nargs="+", default=["cpu", "vulkan"])
    args = parser.parse_args()
    # --stats gives the peak resident set in MiB (its "MB"); a segment's bytes are counted from it.
    print("| segments | file MB | read (MB/s) | draw | backend | load | build | render | write | peak MiB | bytes/segment |")
    print("|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|")
    for segments in args.segments:
        path = tractogram(segments)
        megabytes = os.path.getsize(path) / 1e6
        read, rate, draw = reader(path)
        for backend in args.backends:
            load, build, draw_s, write, peak = render(path, backend)
            print(f"| {segments:.0e} | {megabytes:.0f} | {read:.3f} s ({rate}) | {draw:.2f} s | {backend} | {load:.2f} s "
                  f"| {build:.2f} s | {draw_s:.2f} s | {write:.2f} s | {peak} | {peak * 2**20 / segments:.0f} |",
                  flush=True)


if __name__ == "__main__":
    main()
