#!/usr/bin/python3
"""The memory estimate against the measured peak.

cylcast refuses a render that would not fit in memory (src/render/resource_limits.h),
so its estimate must never fall short of what a run really holds, and should not be
far above it either. For each cylinder count this writes bench/peers.py's random scene,
runs `cylcast render` on each backend and `cylcast check` at image sizes up to
8192x8192, every AOV to PNG and PFM and a transparent colour, and prints the estimate
(`--stats`) against the peak resident memory that GNU time measures. It exits 1 if
any estimate is below the peak or more than 25% above it.

    bench/memory.py                          # N = 1, 10^4, 10^6
    bench/memory.py --counts 1,10000         # quick
    bench/memory.py --counts 16777215        # the largest scene, at the smaller sizes

Python 3 standard library only; needs GNU time (scripts/setup-debian.sh --bench).
"""

import argparse
import importlib.util
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
spec = importlib.util.spec_from_file_location("peers", os.path.join(ROOT, "bench", "peers.py"))
peers = importlib.util.module_from_spec(spec)
spec.loader.exec_module(peers)

STATS = re.compile(r"peak (\d+) MB, estimate (\d+) MB")
# (command, backend, width, height, output, flags)
RUNS = []
for backend in ("cpu", "vulkan"):
    RUNS += [("render", backend, w, h, "png", []) for w, h in ((320, 180), (1920, 1080), (4096, 4096), (8192, 8192))]
    RUNS += [("render", backend, 4096, 4096, "png", ["--transparent"])]
    RUNS += [("render", backend, 4096, 4096, fmt, ["--aov", aov])
             for aov, fmt in (("id", "png"), ("depth", "png"), ("depth", "pfm"), ("normal", "png"), ("normal", "pfm"))]
RUNS += [("render", "cpu", 1920, 1080, "pfm", []), ("check", "both", 320, 180, None, []),
         ("check", "both", 1920, 1080, None, [])]
# Scenes of a million cylinders and more render up to 4096x4096 (their colour at
# 8192x8192 would take minutes a run); the largest at 1920x1080 and below, where the
# load dominates anyway.
MILLION = 1 << 20
LARGE = 1 << 22


def write_scene(n, path):
    """bench/peers.py's random scene, written a cylinder at a time: 16.7 million as a
    Python list would take gigabytes."""
    scene = peers.make_scene(1, 1920, 1080, 2026)  # everything but the cylinders
    rng = peers.random.Random("2026/%d" % n)
    s = peers.size_scale(n)
    with open(path + ".part", "w") as out:
        out.write('{"version": 1, "camera": {"eye": %s, "target": %s, "fov": %s}, "image": {"width": 1920, '
                  '"height": 1080}, "background": %s, "lights": [{"direction": %s}], "cylinders": [\n'
                  % (peers.vec(scene["eye"]), peers.vec(scene["target"]), peers.num(scene["fov"]),
                     peers.vec(scene["background"]), peers.vec(scene["light"])))
        for i in range(n):
            b, t, r, c = peers.random_cylinder(rng, s)
            out.write('%s{"base": %s, "top": %s, "radius": %s, "color": %s}\n'
                      % ("," if i else " ", peers.vec(b), peers.vec(t), peers.num(r), peers.vec(c)))
        out.write("]}\n")
    os.rename(path + ".part", path)


def run(cmd, env):
    rss_file = "/tmp/cylcast_memory_rss"
    out = subprocess.run(["/usr/bin/time", "-f", "%M", "-o", rss_file] + cmd, capture_output=True, text=True, env=env)
    if out.returncode not in (0, 1):  # check exits 1 where the backends differ; still measured
        raise RuntimeError("%s failed (exit %d): %s" % (" ".join(cmd), out.returncode, out.stderr[-1000:]))
    with open(rss_file) as f:
        peak_mib = int(f.read().split()[-1]) / 1024.0
    m = STATS.search(out.stderr)
    if not m:
        raise RuntimeError("no stats line from %s:\n%s" % (" ".join(cmd), out.stderr[-1000:]))
    return peak_mib, float(m.group(2))


def main(argv):
    p = argparse.ArgumentParser(description="cylcast's memory estimate against the measured peak")
    p.add_argument("--counts", default="1,10000,1000000")
    p.add_argument("--workdir", default=os.path.join(ROOT, "build", "memory"))
    p.add_argument("--cylcast", default=os.path.join(ROOT, "build", "cylcast"))
    p.add_argument("--low", type=float, default=1.0, help="least estimate / peak allowed")
    p.add_argument("--high", type=float, default=1.25, help="largest estimate / peak allowed")
    args = p.parse_args(argv)
    os.makedirs(args.workdir, exist_ok=True)
    env = dict(os.environ, LP_NUM_THREADS="2")
    print("%9s %-7s %-7s %10s %-4s %-13s %9s %9s %6s" % ("N", "command", "backend", "image", "out", "flags",
                                                        "peak MiB", "estimate", "ratio"))
    bad = 0
    for n in [int(c) for c in args.counts.split(",")]:
        scene_path = os.path.join(args.workdir, "N%d.json" % n)
        if not os.path.exists(scene_path):
            print("  writing %s ..." % scene_path, flush=True)
            write_scene(n, scene_path)
        for command, backend, w, h, fmt, flags in RUNS:
            if (n >= LARGE and w * h > 1920 * 1080) or (n >= MILLION and w * h > 4096 * 4096):
                continue
            cmd = [args.cylcast, command, scene_path, "--width", str(w), "--height", str(h), "--threads", "2",
                   "--quiet", "--stats"]
            if command == "render":
                cmd += ["--backend", backend, "-o", os.path.join(args.workdir, "out." + fmt)] + flags
                if fmt == "pfm" and not flags:
                    cmd += ["--aov", "depth"]
            peak, estimate = run(cmd, env)
            ratio = estimate / peak
            ok = args.low <= ratio <= args.high
            bad += not ok
            shown = " ".join(flags).replace("--aov ", "") or "-"
            print("%9d %-7s %-7s %10s %-4s %-13s %9.0f %9.0f %6.2f%s" % (n, command, backend, "%dx%d" % (w, h),
                                                                        fmt or "-", shown, peak, estimate, ratio,
                                                                        "" if ok else "  OUTSIDE"), flush=True)
    if bad:
        print("memory.py: %d estimate(s) outside [%.2f, %.2f] of the peak" % (bad, args.low, args.high), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
