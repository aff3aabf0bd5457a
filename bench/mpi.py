#!/usr/bin/python3
"""cylcast-mpi's splits at P = 1 and 2 ranks, one thread a rank: the whole time, each
rank's peak memory and the bytes each rank sends a frame (both from --stats), on a
turntable of bench/memory.py's random scene. The targets (issue 19): the frames split of
a 16-frame turntable of 10^5 cylinders at P = 2 in at most 0.55x the time at P = 1; the
scene split of 10^6 cylinders at P = 4, from the scene file and from its HDF5 table
(cylcast convert), each rank's peak at most 0.45x one process's (`cylcast render`'s).

    bench/mpi.py                          # 10^5 cylinders, 16 frames of 1280x720
    bench/mpi.py --cylinders 10000 --frames 4 --width 320 --height 180   # quick

Python 3 standard library only; needs build/cylcast-mpi (-DCYLCAST_MPI=ON) and mpirun.
As root, set OMPI_ALLOW_RUN_AS_ROOT=1 and OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1.
"""

import argparse
import importlib.util
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
spec = importlib.util.spec_from_file_location("memory", os.path.join(ROOT, "bench", "memory.py"))
memory = importlib.util.module_from_spec(spec)
spec.loader.exec_module(memory)

PEAK = re.compile(r"^(?:rank (\d+): )?stats: .* peak (\d+) MB", re.MULTILINE)  # one rank: as cylcast
SENT = re.compile(r"^rank (\d+): sent (\d+) bytes", re.MULTILINE)


def run(args, ranks, split, scene, out, frames=None, program=None):
    frames = args.frames if frames is None else frames
    # --bind-to none: Open MPI pins each rank to one core otherwise.
    launch = [program] if program else [args.mpirun, "--oversubscribe", "--bind-to", "none", "-np", str(ranks),
                                        args.cylcast_mpi]
    turntable = ["--frames", str(frames)] if frames > 0 else []
    cmd = [*launch, "render", scene, "-o", os.path.join(out, "f_%02d.png" if turntable else "f.png"), *turntable,
           "--width", str(args.width), "--height", str(args.height), "--backend", "cpu", "--threads", "1",
           *(["--split", split] if not program else []), "--quiet", "--stats"]
    start = time.monotonic()
    cpu = resource.getrusage(resource.RUSAGE_CHILDREN)
    done = subprocess.run(cmd, capture_output=True, text=True)
    seconds = time.monotonic() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu_seconds = after.ru_utime + after.ru_stime - cpu.ru_utime - cpu.ru_stime
    if done.returncode != 0:
        raise RuntimeError("%s failed (exit %d): %s" % (" ".join(cmd), done.returncode, done.stderr[-2000:]))
    peaks = {int(r or 0): int(mb) for r, mb in PEAK.findall(done.stderr)}
    sent = {int(r): int(b) for r, b in SENT.findall(done.stderr)} or {0: 0}
    sent = [sent.get(r, 0) / max(1, frames) for r in range(ranks)]
    return seconds, cpu_seconds, [peaks[r] for r in range(ranks)], sent


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cylinders", type=int, default=100000)
    parser.add_argument("--frames", type=int, default=16)
    parser.add_argument("--width", type=int, default=1280)
    parser.add_argument("--height", type=int, default=720)
    parser.add_argument("--repeat", type=int, default=1,
                        help="rounds of every run in turn; each row is its fastest, so that a spell of load from "
                             "other programs falls on all runs rather than on one")
    parser.add_argument("--cylcast-mpi", default=os.path.join(ROOT, "build", "cylcast-mpi"))
    parser.add_argument("--cylcast", default=os.path.join(ROOT, "build", "cylcast"))
    parser.add_argument("--scene-cylinders", type=int, default=1000000,
                        help="the scene split's memory runs (0: none)")
    parser.add_argument("--mpirun", default="mpirun")
    parser.add_argument("--workdir", default=os.path.join(tempfile.gettempdir(), "cylcast_mpi_bench"))
    args = parser.parse_args(argv)
    os.makedirs(args.workdir, exist_ok=True)
    scene = os.path.join(args.workdir, "N%d.json" % args.cylinders)
    if not os.path.exists(scene):
        memory.write_scene(args.cylinders, scene)
    print("%d-frame turntable of %d cylinders at %dx%d, cpu backend, one thread a rank"
          % (args.frames, args.cylinders, args.width, args.height))
    print("| split | P | time (s) | vs P = 1 | CPU (s), all ranks | peak MB by rank | bytes sent a frame by rank |")
    print("|---|---|---|---|---|---|---|")
    runs = [(split, ranks) for split in ("frames", "rows") for ranks in (1, 2)]
    best = {}
    for _ in range(args.repeat):
        for split, ranks in runs:
            out = tempfile.mkdtemp(dir=args.workdir)
            result = run(args, ranks, split, scene, out)
            shutil.rmtree(out)
            if (split, ranks) not in best or result[0] < best[split, ranks][0]:
                best[split, ranks] = result
    for split, ranks in runs:
        seconds, cpu, peaks, sent = best[split, ranks]
        print("| %s | %d | %.2f | %.2fx | %.1f | %s | %s |" % (split, ranks, seconds, seconds / best[split, 1][0], cpu,
                                                               ", ".join(str(p) for p in peaks),
                                                               ", ".join("%.0f" % s for s in sent)))
    scene_split(args, scene, best)
    if args.scene_cylinders > 0:
        scene_memory(args)
    return 0


def scene_split(args, scene, best):
    """The scene split of the same turntable at P = 1 and 2, beside the rows above."""
    pixels = args.width * args.height
    print("\n| scene split | P | time (s) | vs P = 1 | CPU (s), all ranks | peak MB by rank | "
          "bytes sent a frame by rank | bytes a pixel and rank |")
    print("|---|---|---|---|---|---|---|---|")
    first = None
    for ranks in (1, 2):
        out = tempfile.mkdtemp(dir=args.workdir)
        seconds, cpu, peaks, sent = run(args, ranks, "scene", scene, out)
        shutil.rmtree(out)
        first = first or seconds
        print("| scene | %d | %.2f | %.2fx | %.1f | %s | %s | %s |" % (
            ranks, seconds, seconds / first, cpu, ", ".join(str(p) for p in peaks),
            ", ".join("%.0f" % s for s in sent), ", ".join("%.1f" % (s / pixels) for s in sent)))


def scene_memory(args):
    """Each rank's peak at P = 4 against one process's, from the scene file and the table."""
    n = args.scene_cylinders
    scene = os.path.join(args.workdir, "N%d.json" % n)
    if not os.path.exists(scene):
        memory.write_scene(n, scene)
    table = os.path.join(args.workdir, "N%d.h5" % n)
    if not os.path.exists(table):
        subprocess.run([args.cylcast, "convert", scene, "-o", table], check=True, capture_output=True)
    print("\n%d cylinders, one %dx%d image, cpu backend, one thread a rank" % (n, args.width, args.height))
    print("| input | one process's peak MB | P = 4: peak MB by rank | largest / one process's | time (s) |")
    print("|---|---|---|---|---|")
    for path in (scene, table):
        out = tempfile.mkdtemp(dir=args.workdir)
        alone = run(args, 1, "scene", path, out, frames=0, program=args.cylcast)
        split = run(args, 4, "scene", path, out, frames=0)
        shutil.rmtree(out)
        print("| %s | %d | %s | %.2fx | %.1f, %.1f |" % (
            os.path.basename(path), alone[2][0], ", ".join(str(p) for p in split[2]), max(split[2]) / alone[2][0],
            alone[0], split[0]))


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
